#pragma once
// Helpers for the io tests: a scratch folder per test and small file writers.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "tmls/core/feedback.hpp"
#include "tmls/io/byte_order.hpp"
#include "tmls/io/las.hpp"

namespace tmls::test {

namespace fs = std::filesystem;

// The small survey of the outside generator, copied into tests/data.
inline const fs::path kSample40 = fs::path(TMLS_TEST_DATA_DIR) / "samples/sample40/survey";

// A fresh folder for the running test, removed afterwards.
class ScratchDir {
 public:
  ScratchDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() /
            (std::string("tmls-io-") + info->test_suite_name() + "-" + info->name() + "-" + std::to_string(::getpid()));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }
  fs::path operator/(const std::string& name) const { return path_ / name; }

 private:
  fs::path path_;
};

// Feedback that keeps the warnings, for tests that check them.
class RecordingFeedback : public Feedback {
 public:
  void warn(const std::string& message) override { warnings.push_back(message); }
  std::vector<std::string> warnings;
};

inline fs::path write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  return path;
}

inline std::vector<std::uint8_t> read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<std::uint8_t>(std::istreambuf_iterator<char>(in), {});
}

inline void write_bytes(const fs::path& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

// The little-endian T at `offset` of a file's bytes.
template <typename T>
T at(const std::vector<std::uint8_t>& b, std::size_t offset) {
  return bytes::get<T>(b.data() + offset);
}

// Every point of a LAS or LAZ file, read in batches of a size no chunk divides.
inline std::vector<LasPoint> read_all(const fs::path& path) {
  LasReader reader(path);
  std::vector<LasPoint> all, batch;
  while (reader.read(batch, 4099) > 0) all.insert(all.end(), batch.begin(), batch.end());
  return all;
}

inline std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// Runs `f`, expecting an InputError whose text contains every one of `parts`.
#define EXPECT_INPUT_ERROR(statement, ...)                                             \
  do {                                                                                 \
    try {                                                                              \
      statement;                                                                       \
      ADD_FAILURE() << "no InputError from " #statement;                               \
    } catch (const ::tmls::InputError& input_error_) {                                 \
      for (const std::string& part : std::initializer_list<std::string>{__VA_ARGS__}) {                               \
        EXPECT_NE(std::string(input_error_.what()).find(part), std::string::npos)       \
            << "message \"" << input_error_.what() << "\" lacks \"" << part << "\"";    \
      }                                                                                \
    }                                                                                  \
  } while (0)

}  // namespace tmls::test

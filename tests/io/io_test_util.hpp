#pragma once
// Helpers for the io tests: a scratch folder per test and small file writers.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "tmls/io/byte_order.hpp"

namespace tmls::test {

namespace fs = std::filesystem;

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
    } catch (const ::tmls::InputError& e) {                                            \
      for (const std::string& part : std::initializer_list<std::string>{__VA_ARGS__}) {                               \
        EXPECT_NE(std::string(e.what()).find(part), std::string::npos)                 \
            << "message \"" << e.what() << "\" lacks \"" << part << "\"";              \
      }                                                                                \
    }                                                                                  \
  } while (0)

}  // namespace tmls::test

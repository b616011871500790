// The test data under tests/data/ are copies of the project's shared data folder
// (tests/data/README.md). When that folder sits beside the checkout, every copied
// folder must hold exactly the same files with exactly the same bytes.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

namespace tmls {
namespace {

namespace fs = std::filesystem;

const fs::path kTestData = TMLS_TEST_DATA_DIR;
const fs::path kShared = TMLS_SHARED_DIR;

// The folders copied, relative to both roots.
const char* const kCopied[] = {"samples/sample40", "samples/sample40-rail", "golden/rts-robot"};

std::set<std::string> files_under(const fs::path& root) {
  std::set<std::string> names;
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    if (entry.is_regular_file()) names.insert(fs::relative(entry.path(), root).generic_string());
  }
  return names;
}

// Empty when the two files hold the same bytes, otherwise where they first differ.
std::string first_difference(const fs::path& a, const fs::path& b) {
  std::ifstream in_a(a, std::ios::binary), in_b(b, std::ios::binary);
  if (!in_a || !in_b) return "cannot open";
  std::vector<char> buf_a(1 << 20), buf_b(1 << 20);
  std::size_t offset = 0;
  while (true) {
    in_a.read(buf_a.data(), static_cast<std::streamsize>(buf_a.size()));
    in_b.read(buf_b.data(), static_cast<std::streamsize>(buf_b.size()));
    const auto n_a = static_cast<std::size_t>(in_a.gcount());
    const auto n_b = static_cast<std::size_t>(in_b.gcount());
    const std::size_t n = std::min(n_a, n_b);
    const auto mismatch = std::mismatch(buf_a.begin(), buf_a.begin() + static_cast<std::ptrdiff_t>(n), buf_b.begin());
    if (mismatch.first != buf_a.begin() + static_cast<std::ptrdiff_t>(n)) {
      return "differ at byte " + std::to_string(offset + static_cast<std::size_t>(mismatch.first - buf_a.begin()));
    }
    if (n_a != n_b) return "sizes differ (" + std::to_string(fs::file_size(a)) + " and " + std::to_string(fs::file_size(b)) + " bytes)";
    if (n_a == 0) return "";
    offset += n;
  }
}

TEST(TestData, CopiesArePresent) {
  for (const char* folder : kCopied) {
    ASSERT_TRUE(fs::is_directory(kTestData / folder)) << (kTestData / folder);
    EXPECT_FALSE(files_under(kTestData / folder).empty()) << folder;
  }
}

TEST(TestData, CopiesAreIdenticalToTheSharedFolder) {
  if (!fs::is_directory(kShared)) GTEST_SKIP() << "no shared data folder beside the checkout (" << kShared << ")";
  for (const char* folder : kCopied) {
    const fs::path original = kShared / folder, copy = kTestData / folder;
    ASSERT_TRUE(fs::is_directory(original)) << original;
    const std::set<std::string> original_files = files_under(original);
    EXPECT_EQ(files_under(copy), original_files) << folder << ": the copy and the original hold different files";
    for (const std::string& name : original_files) {
      if (!fs::exists(copy / name)) continue;  // reported above
      EXPECT_EQ(first_difference(original / name, copy / name), "") << folder << "/" << name;
    }
  }
}

}  // namespace
}  // namespace tmls

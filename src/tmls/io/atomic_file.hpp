#pragma once
// Output written under a temporary name in the destination folder and renamed into
// place on commit(), so a crash or an error never leaves a half-written file under
// the final name. Not committed = removed.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string_view>

namespace tmls {

class AtomicFile {
 public:
  explicit AtomicFile(const std::filesystem::path& final_path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  void write(const void* data, std::size_t size);
  void write(std::string_view text) { write(text.data(), text.size()); }
  void seek(std::uint64_t offset);
  std::uint64_t tell() const;
  // Flush, close and rename onto the final path. Throws OutputError (path, reason) on I/O failure.
  void commit();

  const std::filesystem::path& final_path() const { return final_path_; }
  const std::filesystem::path& temp_path() const { return temp_path_; }

 private:
  std::filesystem::path final_path_;
  std::filesystem::path temp_path_;
  std::FILE* file_ = nullptr;
  bool committed_ = false;
};

// Whole small text files (reports, CSVs built in memory).
void write_file_atomically(const std::filesystem::path& path, std::string_view content);

}  // namespace tmls

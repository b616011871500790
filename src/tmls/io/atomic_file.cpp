#include "tmls/io/atomic_file.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <system_error>

#include "tmls/core/error.hpp"

namespace tmls {
namespace {
std::filesystem::path make_temp_name(const std::filesystem::path& final_path) {
  static std::atomic<unsigned> counter{0};
  auto name = fmt::format(".{}.tmp-{}-{}", final_path.filename().string(), ::getpid(), counter++);
  return final_path.parent_path() / name;
}
constexpr std::size_t kBufferBytes = 1 << 20;
}  // namespace

AtomicFile::AtomicFile(const std::filesystem::path& final_path)
    : final_path_(final_path), temp_path_(make_temp_name(final_path)) {
  if (!final_path_.parent_path().empty()) {
    std::error_code ec;
    std::filesystem::create_directories(final_path_.parent_path(), ec);
  }
  file_ = std::fopen(temp_path_.c_str(), "wb+");
  if (!file_) {
    throw OutputError(final_path_.string(), std::strerror(errno));
  }
  std::setvbuf(file_, nullptr, _IOFBF, kBufferBytes);
}

AtomicFile::~AtomicFile() {
  if (file_) std::fclose(file_);
  if (!committed_) {
    std::error_code ec;
    std::filesystem::remove(temp_path_, ec);
  }
}

void AtomicFile::write(const void* data, std::size_t size) {
  if (size == 0) return;
  if (!file_ || std::fwrite(data, 1, size, file_) != size) {
    throw OutputError(final_path_.string(), std::strerror(errno));
  }
}

void AtomicFile::seek(std::uint64_t offset) {
  if (!file_ || std::fseek(file_, static_cast<long>(offset), SEEK_SET) != 0) {
    throw OutputError(final_path_.string(), "cannot seek");
  }
}

std::uint64_t AtomicFile::tell() const {
  return file_ ? static_cast<std::uint64_t>(std::ftell(file_)) : 0;
}

void AtomicFile::commit() {
  if (committed_) return;
  if (!file_) throw std::runtime_error(fmt::format("{} is closed", final_path_.string()));
  const bool ok = std::fflush(file_) == 0;
  const bool closed = std::fclose(file_) == 0;
  file_ = nullptr;
  if (!ok || !closed) {
    throw OutputError(final_path_.string(), std::strerror(errno));
  }
  std::error_code ec;
  std::filesystem::rename(temp_path_, final_path_, ec);
  if (ec) {
    throw OutputError(final_path_.string(), fmt::format("cannot rename {} onto it: {}", temp_path_.string(), ec.message()));
  }
  committed_ = true;
}

void write_file_atomically(const std::filesystem::path& path, std::string_view content) {
  AtomicFile file(path);
  file.write(content);
  file.commit();
}

}  // namespace tmls

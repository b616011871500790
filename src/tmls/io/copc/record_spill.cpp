// Scratch file of point records (record_spill.hpp).
#include "tmls/io/copc/record_spill.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "tmls/core/error.hpp"

namespace tmls::copc {

RecordSpill::RecordSpill(const std::filesystem::path& path, std::size_t record_length, std::string error_path)
    : record_length_(record_length), error_path_(std::move(error_path)) {
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd_ < 0) throw OutputError(error_path_, std::string("cannot create a scratch file: ") + std::strerror(errno));
  ::unlink(path.c_str());
}

RecordSpill::~RecordSpill() {
  if (fd_ >= 0) ::close(fd_);
}

void RecordSpill::append(Run& run, const std::uint8_t* record) {
  if (run.tail.empty()) run.tail.reserve(kBlockRecords * record_length_);
  run.tail.insert(run.tail.end(), record, record + record_length_);
  ++run.count;
  if (run.tail.size() == kBlockRecords * record_length_) flush(run);
}

void RecordSpill::flush(Run& run) {
  const std::size_t size = run.tail.size();
  std::size_t done = 0;
  while (done < size) {
    const ssize_t n = ::pwrite(fd_, run.tail.data() + done, size - done, static_cast<off_t>(end_ + done));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw OutputError(error_path_, std::string("cannot write its scratch file: ") + std::strerror(errno));
    done += static_cast<std::size_t>(n);
  }
  run.blocks.emplace_back(end_, static_cast<std::uint32_t>(size / record_length_));
  end_ += size;
  run.tail.clear();
}

void RecordSpill::read(const Run& run, const std::function<void(const std::uint8_t*, std::size_t)>& f) {
  for (const auto& [offset, records] : run.blocks) {
    const std::size_t size = records * record_length_;
    buffer_.resize(size);
    std::size_t done = 0;
    while (done < size) {
      const ssize_t n = ::pread(fd_, buffer_.data() + done, size - done, static_cast<off_t>(offset + done));
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) throw OutputError(error_path_, std::string("cannot read back its scratch file: ") + std::strerror(errno));
      done += static_cast<std::size_t>(n);
    }
    f(buffer_.data(), records);
  }
  if (!run.tail.empty()) f(run.tail.data(), run.tail.size() / record_length_);
}

void RecordSpill::release(Run& run) {
  for (const auto& [offset, records] : run.blocks) {
    // Best effort: a file system without hole punching keeps the bytes until the end.
    (void)::fallocate(fd_, FALLOC_FL_PUNCH_HOLE | FALLOC_FL_KEEP_SIZE, static_cast<off_t>(offset),
                      static_cast<off_t>(records * record_length_));
  }
  run = Run{};
}

}  // namespace tmls::copc

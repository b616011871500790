#include "tmls/io/trajectory_spill.hpp"

#include <fmt/format.h>
#include <stdlib.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <system_error>

#include "tmls/core/error.hpp"

namespace tmls {
namespace {

constexpr char kMagic[8] = {'T', 'M', 'L', 'S', 'S', 'P', 'L', '1'};
constexpr std::size_t kHeaderBytes = 32;
constexpr std::size_t kFields = 11;
constexpr std::size_t kBlockEpochs = 4096;  // 352 KiB a block

struct Header {
  char magic[8];
  std::uint64_t epochs;
  std::uint8_t chainage, sigma;
  std::uint8_t unused[14];
};
static_assert(sizeof(Header) == kHeaderBytes);

std::string errno_text() { return errno != 0 ? std::strerror(errno) : "write failed"; }

}  // namespace

TrajectorySpill::TrajectorySpill(const std::filesystem::path& folder) {
  std::error_code ec;
  const std::filesystem::path dir = folder.empty() ? std::filesystem::temp_directory_path(ec) : folder;
  std::string name = (dir / "tmls-trajectory-XXXXXX").string();
  fd_ = ::mkstemp(name.data());
  if (fd_ < 0) throw OutputError(name, fmt::format("cannot make the trajectory's spill file: {}", std::strerror(errno)));
  path_ = name;
  // Its name goes at once: the open descriptor keeps the file, and nothing is left in
  // the folder however the process ends.
  ::unlink(name.c_str());
  const int writer = ::dup(fd_);
  file_ = writer >= 0 ? ::fdopen(writer, "wb") : nullptr;
  if (!file_) {
    const std::string why = std::strerror(errno);
    if (writer >= 0) ::close(writer);
    ::close(fd_);
    throw OutputError(path_.string(), why);
  }
  block_.reserve(kBlockEpochs * kFields);
  const Header blank{};
  if (std::fwrite(&blank, sizeof blank, 1, file_) != 1) {
    std::fclose(file_);
    ::close(fd_);
    throw OutputError(path_.string(), errno_text());
  }
}

TrajectorySpill::~TrajectorySpill() {
  if (file_) std::fclose(file_);
  if (fd_ >= 0) ::close(fd_);
}

std::filesystem::path TrajectorySpill::open_path() const { return fmt::format("/proc/self/fd/{}", fd_); }

void TrajectorySpill::start(const TrajectoryLayout& layout, std::size_t) { ends_.layout = layout; }

void TrajectorySpill::push(const TrajectoryEpoch& e) {
  if (finished_) throw std::logic_error("TrajectorySpill::push after finish");
  if (ends_.size == 0) ends_.first = e;
  ends_.last = e;
  ++ends_.size;
  const double fields[kFields] = {e.time_s,           e.chainage_m,       e.position_nav.x(), e.position_nav.y(),
                                  e.position_nav.z(), e.attitude.heading, e.attitude.pitch,   e.attitude.roll,
                                  e.sigma_nav.x(),    e.sigma_nav.y(),    e.sigma_nav.z()};
  block_.insert(block_.end(), fields, fields + kFields);
  if (block_.size() == kBlockEpochs * kFields) flush_block();
}

void TrajectorySpill::flush_block() {
  errno = 0;
  if (!block_.empty() && std::fwrite(block_.data(), sizeof(double), block_.size(), file_) != block_.size())
    throw OutputError(path_.string(), fmt::format("spill file of the trajectory: {}", errno_text()));
  block_.clear();
}

void TrajectorySpill::finish() {
  if (finished_) return;
  flush_block();
  Header h{};
  std::memcpy(h.magic, kMagic, sizeof kMagic);
  h.epochs = ends_.size;
  h.chainage = ends_.layout.chainage ? 1 : 0;
  h.sigma = ends_.layout.sigma ? 1 : 0;
  errno = 0;
  const bool ok = std::fseek(file_, 0, SEEK_SET) == 0 && std::fwrite(&h, sizeof h, 1, file_) == 1 &&
                  std::fflush(file_) == 0;
  const bool closed = std::fclose(file_) == 0;
  file_ = nullptr;
  if (!ok || !closed) throw OutputError(path_.string(), fmt::format("spill file of the trajectory: {}", errno_text()));
  finished_ = true;
}

std::unique_ptr<TrajectorySpillReader> TrajectorySpill::open() const {
  if (!finished_) throw std::logic_error("TrajectorySpill::open before finish");
  return std::make_unique<TrajectorySpillReader>(fd_, path_, ends_.size);
}

std::unique_ptr<TrajectorySpillReader> TrajectorySpill::open(const Vec3& position_offset_nav) const {
  auto reader = open();
  reader->add_position_offset(position_offset_nav);
  return reader;
}

TrajectorySpillReader::TrajectorySpillReader(int fd, const std::filesystem::path& shown_path, std::size_t expected_size)
    : fd_(fd), path_(shown_path) {
  Header h{};
  if (!read_at(&h, sizeof h) || std::memcmp(h.magic, kMagic, sizeof kMagic) != 0 || h.epochs != expected_size)
    throw OutputError(path_.string(), fmt::format("the trajectory's spill file is not the {} epochs written", expected_size));
  size_ = static_cast<std::size_t>(h.epochs);
  layout_ = TrajectoryLayout{h.chainage != 0, h.sigma != 0};
  block_.resize(kBlockEpochs * kFields);
}

bool TrajectorySpillReader::read_at(void* out, std::size_t bytes) {
  auto* p = static_cast<char*>(out);
  while (bytes > 0) {
    const ssize_t got = ::pread(fd_, p, bytes, static_cast<off_t>(file_offset_));
    if (got < 0 && errno == EINTR) continue;
    if (got < 0) throw OutputError(path_.string(), fmt::format("cannot read the trajectory's spill file: {}", std::strerror(errno)));
    if (got == 0) return false;
    p += got;
    file_offset_ += static_cast<std::uint64_t>(got);
    bytes -= static_cast<std::size_t>(got);
  }
  return true;
}

void TrajectorySpillReader::add_position_offset(const Vec3& offset_nav) {
  has_offset_ = true;
  offset_ = offset_nav;
}

bool TrajectorySpillReader::fill_block() {
  const std::size_t want = std::min(kBlockEpochs, size_ - read_);
  if (want == 0) return false;
  const std::uint64_t start = file_offset_;
  if (!read_at(block_.data(), want * kFields * sizeof(double))) {
    const std::size_t got = static_cast<std::size_t>((file_offset_ - start) / (kFields * sizeof(double)));
    throw OutputError(path_.string(), fmt::format("the trajectory's spill file ends after {} of its {} epochs",
                                                  read_ + got, size_));
  }
  block_pos_ = 0;
  block_epochs_ = want;
  return true;
}

std::size_t TrajectorySpillReader::read(TrajectoryEpoch* out, std::size_t max) {
  std::size_t n = 0;
  while (n < max) {
    if (block_pos_ == block_epochs_ && !fill_block()) break;
    const double* f = block_.data() + block_pos_ * kFields;
    TrajectoryEpoch& e = out[n];
    e.time_s = f[0];
    e.chainage_m = f[1];
    e.position_nav = Vec3(f[2], f[3], f[4]);
    if (has_offset_) e.position_nav += offset_;
    e.attitude = Attitude{f[5], f[6], f[7]};
    e.sigma_nav = Vec3(f[8], f[9], f[10]);
    ++block_pos_;
    ++read_;
    ++n;
  }
  return n;
}

}  // namespace tmls

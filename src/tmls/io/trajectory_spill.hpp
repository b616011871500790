#pragma once
// A trajectory stream kept on disk (core/trajectory_stream.hpp): the estimator's
// full-rate trajectory and dead reckoning are written here as they are produced and
// read back, in order, by each consumer (docs/architecture.md "Memory"). The file is
// written and read sequentially in blocks, in the temporary folder ($TMPDIR); its name
// is removed as soon as it is made, so it lives only as long as the TrajectorySpill's
// descriptor and nothing is left behind, however the process ends. Layout (host byte order, never kept): a 32-byte
// header (magic "TMLSSPL1", epoch count, chainage and sigma flags), then 11 doubles an
// epoch: time, chainage, position E/N/U, heading, pitch, roll, sigma E/N/U.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <vector>

#include "tmls/core/trajectory_stream.hpp"

namespace tmls {

class TrajectorySpillReader;

class TrajectorySpill : public TrajectorySink {
 public:
  // A new file in `folder` (empty: std::filesystem::temp_directory_path()); OutputError
  // when it cannot be made.
  explicit TrajectorySpill(const std::filesystem::path& folder = {});
  ~TrajectorySpill() override;
  TrajectorySpill(const TrajectorySpill&) = delete;
  TrajectorySpill& operator=(const TrajectorySpill&) = delete;

  void start(const TrajectoryLayout& layout, std::size_t size_hint) override;
  // OutputError when the file cannot take the epoch.
  void push(const TrajectoryEpoch& epoch) override;
  // Writes what is buffered and the header, and closes the file (OutputError on any
  // failure); no push after it.
  void finish();

  bool finished() const { return finished_; }
  std::size_t size() const { return ends_.size; }
  const TrajectoryEnds& ends() const { return ends_; }
  // The name the file was made with (gone from its folder; for messages).
  const std::filesystem::path& path() const { return path_; }
  // A path that opens the file while the spill lives (/proc/self/fd/N).
  std::filesystem::path open_path() const;
  // A reader from the first epoch, after finish(); several may read side by side, each
  // at its own offset. The spill must outlive its readers.
  std::unique_ptr<TrajectorySpillReader> open() const;
  // The same, `position_offset_nav` added to every position read (p + offset).
  std::unique_ptr<TrajectorySpillReader> open(const Vec3& position_offset_nav) const;

 private:
  void flush_block();
  std::filesystem::path path_;
  int fd_ = -1;                 // the file, for the readers
  std::FILE* file_ = nullptr;   // the writer, on a duplicate of fd_
  std::vector<double> block_;
  TrajectoryEnds ends_;
  bool finished_ = false;
};

class TrajectorySpillReader : public TrajectorySource {
 public:
  // Reads the spill open on `fd` (not taken over) from its start; `shown_path` names it
  // in messages. OutputError when the file is not a finished spill of `expected_size`
  // epochs.
  TrajectorySpillReader(int fd, const std::filesystem::path& shown_path, std::size_t expected_size);
  // Adds `offset` to every position read from here on.
  void add_position_offset(const Vec3& offset_nav);
  ~TrajectorySpillReader() override = default;
  TrajectorySpillReader(const TrajectorySpillReader&) = delete;
  TrajectorySpillReader& operator=(const TrajectorySpillReader&) = delete;

  TrajectoryLayout layout() const override { return layout_; }
  std::size_t size() const override { return size_; }
  // OutputError when the file ends before its epochs do.
  std::size_t read(TrajectoryEpoch* out, std::size_t max) override;

 private:
  bool fill_block();
  // `bytes` at the reader's offset, which moves past them; false at the end of the file.
  bool read_at(void* out, std::size_t bytes);
  int fd_ = -1;
  std::filesystem::path path_;
  std::uint64_t file_offset_ = 0;  // of the next byte to read
  TrajectoryLayout layout_;
  std::size_t size_ = 0;
  std::size_t read_ = 0;  // epochs handed out
  bool has_offset_ = false;
  Vec3 offset_ = Vec3::Zero();
  std::vector<double> block_;
  std::size_t block_pos_ = 0, block_epochs_ = 0;
};

}  // namespace tmls

#pragma once
// A scratch file for point records while the octree is built (docs/formats.md#copc):
// each run (the points bound for one octree node) collects its records in a small
// buffer and appends it to the file as a block when full; reading a run gives its
// records in the order they were appended. The file is unlinked as soon as it is
// opened (nothing is left behind by a crash), and the blocks of a run that has been
// read are punched out of it, so the disk holds about the points not yet placed.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace tmls::copc {

class RecordSpill {
 public:
  struct Run {
    std::vector<std::pair<std::uint64_t, std::uint32_t>> blocks;  // file offset, records
    std::vector<std::uint8_t> tail;                               // not yet written
    std::uint64_t count = 0;
  };

  // `path`: where the scratch file is created (beside the output); `error_path`: the
  // path an OutputError names.
  RecordSpill(const std::filesystem::path& path, std::size_t record_length, std::string error_path);
  ~RecordSpill();
  RecordSpill(const RecordSpill&) = delete;
  RecordSpill& operator=(const RecordSpill&) = delete;

  void append(Run& run, const std::uint8_t* record);
  // Calls `f(records, n)` for the run's records, a block at a time, in order.
  void read(const Run& run, const std::function<void(const std::uint8_t*, std::size_t)>& f);
  // Frees the run's blocks (in the file too) and empties it.
  void release(Run& run);
  std::uint64_t bytes_written() const { return end_; }

  static constexpr std::size_t kBlockRecords = 2048;

 private:
  void flush(Run& run);
  int fd_ = -1;
  std::size_t record_length_;
  std::string error_path_;
  std::uint64_t end_ = 0;
  std::vector<std::uint8_t> buffer_;
};

}  // namespace tmls::copc

#pragma once
// Reads LASzip-compressed point data (docs/formats.md#laz) as raw point records:
// checks the chunk table against the header and the file at construction, then
// decompresses chunk by chunk as records are asked for. The plain point-wise
// compressor has no chunk table: its point data is one chunk. Damage gives
// InputError naming the file and the chunk.
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "tmls/io/laz/chunk_decoder.hpp"
#include "tmls/io/laz/chunk_table.hpp"
#include "tmls/io/laz/laszip_vlr.hpp"

namespace tmls::laz {

struct LazPointData {
  std::uint64_t point_count = 0;
  std::size_t record_length = 0;
  std::uint64_t start = 0;  // LAS offset to point data
  std::uint64_t end = 0;    // start of the EVLRs, or the file size
  unsigned point_format = 6;  // the items must be those of its kind (0-5 or 6-10)
};

class LazPointReader {
 public:
  LazPointReader(const std::filesystem::path& path, const LaszipVlr& vlr, const LazPointData& data);
  ~LazPointReader();
  LazPointReader(const LazPointReader&) = delete;
  LazPointReader& operator=(const LazPointReader&) = delete;

  // The next `n` records (n <= points left) into `out`, back to back.
  void read(std::uint8_t* out, std::size_t n);
  void rewind();
  // The next read() starts at record `point_index` (<= the point count): its chunk is
  // opened and the records before it in the chunk decoded and dropped.
  void seek(std::uint64_t point_index);
  // Entries: the chunks that hold points, in file order (a file of variable chunks may
  // also hold empty ones, which have no record to start at).
  std::size_t entry_count() const { return entries_.size(); }
  std::uint64_t entry_first_point(std::size_t e) const { return chunk_first_point_[entries_[e]]; }
  // The first record of entry e's chunk, which every chunk holds raw (layered and
  // point-wise compressors alike), read without decoding the chunk; the read position
  // is kept.
  void read_entry_first_record(std::size_t e, std::uint8_t* out);

 private:
  [[noreturn]] void fail(const std::string& what) const;
  void read_bytes(std::uint64_t at, void* out, std::size_t n, const char* what);
  void open_chunk(std::size_t k);
  void read_chunk_table();

  std::filesystem::path path_;
  std::string file_;
  std::FILE* fp_ = nullptr;
  LaszipVlr vlr_;
  LazPointData data_;
  std::vector<ChunkEntry> chunks_;
  std::vector<std::uint64_t> chunk_offsets_, chunk_first_point_;
  std::vector<std::size_t> entries_;  // indices of the chunks with points
  std::unique_ptr<ChunkDecoder> decoder_;
  std::vector<std::uint8_t> chunk_bytes_;
  std::uint64_t table_at_ = 0;      // file offset of the chunk table
  std::size_t chunk_ = 0;           // chunk being decoded
  std::uint64_t left_in_chunk_ = 0;
};

}  // namespace tmls::laz

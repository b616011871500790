#pragma once
// Writes LASzip-compressed point data (docs/formats.md#laz), given the raw records:
// an 8-byte offset to the chunk table, chunks of the VLR's chunk size (the layered
// compressor for format 6, the point-wise one for formats 0 to 3), then the chunk
// table. The LAS header and VLRs around it, including the LASzip VLR
// (LaszipVlr::for_format), are the caller's.
#include <cstdint>
#include <memory>
#include <vector>

#include "tmls/io/atomic_file.hpp"
#include "tmls/io/laz/chunk_table.hpp"
#include "tmls/io/laz/chunk_encoder.hpp"
#include "tmls/io/laz/laszip_vlr.hpp"

namespace tmls::laz {

class LazPointWriter {
 public:
  // Starts at the file's current position, the LAS offset to point data. `vlr` as
  // LaszipVlr::for_format makes it, with a fixed chunk size; else std::invalid_argument.
  LazPointWriter(AtomicFile& file, const LaszipVlr& vlr);
  // `n` records of the VLR's record length, back to back.
  void write(const std::uint8_t* records, std::size_t n);
  // The last chunk and the chunk table; the file position is then at its end.
  void finish();

 private:
  void flush_chunk();
  AtomicFile& file_;
  std::size_t record_length_;
  std::uint32_t chunk_size_;
  std::uint64_t table_offset_at_;
  std::uint64_t position_;
  std::unique_ptr<ChunkEncoder> encoder_;
  std::vector<std::uint8_t> chunk_bytes_;
  std::vector<ChunkEntry> chunks_;
};

}  // namespace tmls::laz

#pragma once
// Writes LASzip-compressed point data of format 6 (docs/formats.md#laz), given the
// raw records: an 8-byte offset to the chunk table, chunks of `chunk_size` points
// (layered compressor), then the chunk table. The LAS header and VLRs around it,
// including the LASzip VLR (LaszipVlr::for_format6), are the LAS writer's.
#include <cstdint>
#include <vector>

#include "tmls/io/atomic_file.hpp"
#include "tmls/io/laz/chunk_table.hpp"
#include "tmls/io/laz/layered_chunk.hpp"
#include "tmls/io/laz/laszip_vlr.hpp"

namespace tmls::laz {

class LazPointWriter {
 public:
  // Starts at the file's current position, the LAS offset to point data.
  LazPointWriter(AtomicFile& file, std::uint16_t extra_bytes, std::uint32_t chunk_size = kDefaultChunkSize);
  // `n` records of 30 + extra_bytes bytes each, back to back.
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
  LayeredChunkEncoder encoder_;
  std::vector<std::uint8_t> chunk_bytes_;
  std::vector<ChunkEntry> chunks_;
};

}  // namespace tmls::laz

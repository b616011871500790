#pragma once
// The LASzip chunk table (docs/formats.md#laz): after the last chunk, a version
// (u32, 0) and the number of chunks (u32), then per chunk its byte count (and, for
// variable chunks, its point count), each coded against the previous entry with the
// integer compressor (32 bits, context 0 = points, 1 = bytes). The 8 bytes at the
// start of the point data give the table's file offset.
#include <cstdint>
#include <span>
#include <vector>

namespace tmls::laz {

struct ChunkEntry {
  std::uint64_t point_count = 0;
  std::uint64_t byte_count = 0;
};

std::vector<std::uint8_t> serialize_chunk_table(std::span<const ChunkEntry> chunks, bool with_point_counts);

// `bytes` from the table's offset to the end of the region it may occupy. Throws
// std::invalid_argument when the table is cut short or claims more chunks than
// `max_chunks`.
std::vector<ChunkEntry> parse_chunk_table(std::span<const std::uint8_t> bytes, bool with_point_counts,
                                          std::uint64_t max_chunks);

}  // namespace tmls::laz

// The LASzip chunk table (chunk_table.hpp).
#include "tmls/io/laz/chunk_table.hpp"

#include <fmt/format.h>

#include <cstring>
#include <stdexcept>

#include "tmls/io/laz/integer_compressor.hpp"

namespace tmls::laz {

std::vector<std::uint8_t> serialize_chunk_table(std::span<const ChunkEntry> chunks, bool with_point_counts) {
  std::vector<std::uint8_t> out(8, 0);
  const auto n = static_cast<std::uint32_t>(chunks.size());
  std::memcpy(out.data() + 4, &n, 4);  // version 0, then the count
  if (chunks.empty()) return out;
  ArithmeticEncoder enc;
  IntegerCompressor ic(32, 2);
  ChunkEntry previous;
  for (const ChunkEntry& c : chunks) {
    if (with_point_counts) {
      ic.compress(enc, static_cast<std::int32_t>(previous.point_count), static_cast<std::int32_t>(c.point_count), 0);
    }
    ic.compress(enc, static_cast<std::int32_t>(previous.byte_count), static_cast<std::int32_t>(c.byte_count), 1);
    previous = c;
  }
  enc.done();
  out.insert(out.end(), enc.bytes().begin(), enc.bytes().end());
  return out;
}

std::vector<ChunkEntry> parse_chunk_table(std::span<const std::uint8_t> bytes, bool with_point_counts,
                                          std::uint64_t max_chunks) {
  if (bytes.size() < 8) throw std::invalid_argument(fmt::format("the chunk table is cut short ({} bytes)", bytes.size()));
  std::uint32_t version, n;
  std::memcpy(&version, bytes.data(), 4);
  std::memcpy(&n, bytes.data() + 4, 4);
  if (version != 0) throw std::invalid_argument(fmt::format("unknown chunk table version {}", version));
  if (n > max_chunks) {
    throw std::invalid_argument(fmt::format("the chunk table lists {} chunks, more than the file can hold ({})", n, max_chunks));
  }
  std::vector<ChunkEntry> chunks;
  if (n == 0) return chunks;
  chunks.reserve(n);
  ArithmeticDecoder dec;
  dec.start(bytes.subspan(8));
  IntegerDecompressor ic(32, 2);
  ChunkEntry previous;
  for (std::uint32_t k = 0; k < n; ++k) {
    ChunkEntry c;
    if (with_point_counts) {
      c.point_count = static_cast<std::uint32_t>(ic.decompress(dec, static_cast<std::int32_t>(previous.point_count), 0));
    }
    c.byte_count = static_cast<std::uint32_t>(ic.decompress(dec, static_cast<std::int32_t>(previous.byte_count), 1));
    chunks.push_back(c);
    previous = c;
  }
  if (dec.overrun() > 0) throw std::invalid_argument("the chunk table is cut short");
  return chunks;
}

}  // namespace tmls::laz

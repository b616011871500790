#pragma once
// One chunk of LASzip's layered compressor (docs/formats.md#laz):
//   first record, raw | u32 point count | u32 size of every layer of every item |
//   the layers, in the same order
// Items follow the record's order (POINT14, then RGB14 / RGBNIR14, then BYTE14), and
// the first item's scanner channel is the context the others code with.
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "tmls/io/laz/chunk_decoder.hpp"
#include "tmls/io/laz/chunk_encoder.hpp"
#include "tmls/io/laz/laszip_vlr.hpp"

namespace tmls::laz {

// Compresses records of point format 6 with `extra_bytes` extra bytes.
class LayeredChunkEncoder : public ChunkEncoder {
 public:
  explicit LayeredChunkEncoder(std::size_t extra_bytes);
  ~LayeredChunkEncoder() override;
  void add(const std::uint8_t* record) override;
  void add_records(const std::uint8_t* records, std::size_t n) override;
  std::uint32_t count() const override { return count_; }
  // Appends the chunk to `out` and starts the next one (nothing when empty).
  void finish(std::vector<std::uint8_t>& out) override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::uint32_t count_ = 0;
};

// Decompresses a chunk of the layered compressor for the items of `vlr`.
class LayeredChunkDecoder : public ChunkDecoder {
 public:
  explicit LayeredChunkDecoder(const LaszipVlr& vlr);  // throws std::invalid_argument for unknown items
  ~LayeredChunkDecoder() override;
  // Checks the chunk's structure against `points` and prepares to decode it; throws
  // std::invalid_argument saying what does not fit.
  void start(std::span<const std::uint8_t> chunk, std::uint64_t points) override;
  // The next record of the chunk.
  void next(std::uint8_t* record) override;
  // After the last record: throws std::invalid_argument when a layer was read past
  // its end (the chunk is damaged).
  void check_end() const override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tmls::laz

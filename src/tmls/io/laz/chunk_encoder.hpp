#pragma once
// What the LAZ writer asks of a chunk encoder, whichever compressor it uses.
#include <cstdint>
#include <memory>
#include <vector>

#include "tmls/io/laz/laszip_vlr.hpp"

namespace tmls::laz {

class ChunkEncoder {
 public:
  virtual ~ChunkEncoder() = default;
  // One record of the VLR's record length.
  virtual void add(const std::uint8_t* record) = 0;
  // `n` records back to back: the same as add() on each, in one call.
  virtual void add_records(const std::uint8_t* records, std::size_t n) = 0;
  // Records added since the last finish().
  virtual std::uint32_t count() const = 0;
  // Appends the chunk to `out` and starts the next one (nothing when empty).
  virtual void finish(std::vector<std::uint8_t>& out) = 0;
};

// For the compressor and items of `vlr` (as LaszipVlr::for_format makes them); throws
// std::invalid_argument for others.
std::unique_ptr<ChunkEncoder> make_chunk_encoder(const LaszipVlr& vlr);

}  // namespace tmls::laz

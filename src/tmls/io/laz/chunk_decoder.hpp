#pragma once
// What the LAZ reader asks of a chunk decoder, whichever compressor wrote the chunk.
#include <cstdint>
#include <memory>
#include <span>

#include "tmls/io/laz/laszip_vlr.hpp"

namespace tmls::laz {

class ChunkDecoder {
 public:
  virtual ~ChunkDecoder() = default;
  // Checks the chunk's structure for `points` points; throws std::invalid_argument.
  virtual void start(std::span<const std::uint8_t> chunk, std::uint64_t points) = 0;
  virtual void next(std::uint8_t* record) = 0;
  // After the chunk's last point: throws std::invalid_argument if it was damaged.
  virtual void check_end() const = 0;
};

// For the compressor and items of `vlr`; throws std::invalid_argument if unsupported.
std::unique_ptr<ChunkDecoder> make_chunk_decoder(const LaszipVlr& vlr);

}  // namespace tmls::laz

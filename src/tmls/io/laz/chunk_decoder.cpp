// Chunk decoder for the compressor a LASzip VLR names (chunk_decoder.hpp).
#include "tmls/io/laz/chunk_decoder.hpp"

#include <fmt/format.h>

#include <stdexcept>

#include "tmls/io/laz/layered_chunk.hpp"
#include "tmls/io/laz/pointwise_chunk.hpp"

namespace tmls::laz {

std::unique_ptr<ChunkDecoder> make_chunk_decoder(const LaszipVlr& vlr) {
  switch (vlr.compressor) {
    case Compressor::kLayeredChunked: return std::make_unique<LayeredChunkDecoder>(vlr);
    case Compressor::kPointWise:
    case Compressor::kPointWiseChunked: return std::make_unique<PointWiseChunkDecoder>(vlr);
    default:
      throw std::invalid_argument(fmt::format("compressor {} (TMLS reads 1 and 2, point-wise, and 3, layered chunked)",
                                              static_cast<unsigned>(vlr.compressor)));
  }
}

}  // namespace tmls::laz

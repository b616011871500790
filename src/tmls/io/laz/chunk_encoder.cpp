// Chunk encoder for the compressor a LASzip VLR names (chunk_encoder.hpp).
#include "tmls/io/laz/chunk_encoder.hpp"

#include <fmt/format.h>

#include <stdexcept>

#include "tmls/io/laz/layered_chunk.hpp"
#include "tmls/io/laz/point14.hpp"
#include "tmls/io/laz/pointwise_chunk.hpp"

namespace tmls::laz {

std::unique_ptr<ChunkEncoder> make_chunk_encoder(const LaszipVlr& vlr) {
  switch (vlr.compressor) {
    case Compressor::kLayeredChunked: {
      // The items the layered encoder writes: POINT14 v3, then BYTE14 v3.
      const auto& items = vlr.items;
      const bool point = !items.empty() && items[0].type == ItemType::kPoint14 && items[0].version == 3 &&
                         items[0].size == kPoint14Size;
      const bool bytes = items.size() == 1 ||
                         (items.size() == 2 && items[1].type == ItemType::kByte14 && items[1].version == 3);
      if (!point || !bytes) throw std::invalid_argument("the layered encoder writes POINT14 v3 and BYTE14 v3 only");
      return std::make_unique<LayeredChunkEncoder>(vlr.record_length() - kPoint14Size);
    }
    case Compressor::kPointWiseChunked: return std::make_unique<PointWiseChunkEncoder>(vlr);
    default:
      throw std::invalid_argument(fmt::format("no encoder for compressor {}", static_cast<unsigned>(vlr.compressor)));
  }
}

}  // namespace tmls::laz

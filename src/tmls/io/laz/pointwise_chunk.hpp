#pragma once
// One chunk of LASzip's point-wise compressor, the one of point formats 0 to 5
// (docs/formats.md#laz):
//   first record, raw | one arithmetic stream holding every other record
// Each record is coded item after item, in the record's order: POINT10, then
// GPSTIME11, RGB12, WAVEPACKET13 and BYTE (the extra bytes) as the format has them:
// version 2 as LASzip 2 and later write them, or version 1 as LASzip 1.x did
// (items_v1.hpp); WAVEPACKET13 has version 1 only.
// The point-wise chunked compressor (2) writes a chunk per chunk-size points and the
// chunk table; the plain point-wise one (1) the whole point data as one chunk.
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "tmls/io/laz/chunk_decoder.hpp"
#include "tmls/io/laz/chunk_encoder.hpp"
#include "tmls/io/laz/laszip_vlr.hpp"

namespace tmls::laz {

class PointWiseChunkEncoder : public ChunkEncoder {
 public:
  // Throws std::invalid_argument when the items are not those above.
  explicit PointWiseChunkEncoder(const LaszipVlr& vlr);
  ~PointWiseChunkEncoder() override;
  void add(const std::uint8_t* record) override;
  void add_records(const std::uint8_t* records, std::size_t n) override;
  std::uint32_t count() const override { return count_; }
  void finish(std::vector<std::uint8_t>& out) override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::uint32_t count_ = 0;
};

class PointWiseChunkDecoder : public ChunkDecoder {
 public:
  explicit PointWiseChunkDecoder(const LaszipVlr& vlr);  // throws std::invalid_argument
  ~PointWiseChunkDecoder() override;
  // Throws std::invalid_argument when the chunk cannot hold its first record.
  void start(std::span<const std::uint8_t> chunk, std::uint64_t points) override;
  void next(std::uint8_t* record) override;
  // After the chunk's last record: throws std::invalid_argument unless the stream was
  // used up exactly (read neither past its end nor short of it).
  void check_end() const override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tmls::laz

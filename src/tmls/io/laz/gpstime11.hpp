#pragma once
// LASzip "GPSTIME11" item, version 2: the GPS time of formats 1 and 3 to 5, coded into
// the arithmetic stream of a point-wise chunk (docs/formats.md#laz). The time is
// handled as the 64-bit integer of the double's bits. Up to four time sequences are
// followed (interleaved flight lines); a time is coded against the current sequence
// as "unchanged", as a multiple of its last difference plus a corrector, or, when
// no 32-bit difference reaches it, as a switch to another sequence or a new sequence
// sent whole (high 32 bits against the last time's, low 32 bits raw).
#include <array>
#include <cstdint>
#include <memory>

#include "tmls/io/laz/arithmetic_decoder.hpp"
#include "tmls/io/laz/arithmetic_encoder.hpp"

namespace tmls::laz {

inline constexpr std::size_t kGpsTime11Size = 8;

class GpsTime11Encoder {
 public:
  GpsTime11Encoder();
  ~GpsTime11Encoder();
  void init(const std::uint8_t* time);  // the chunk's first point, stored raw
  void encode(ArithmeticEncoder& enc, const std::uint8_t* time);

 private:
  struct State;
  std::unique_ptr<State> state_;
};

class GpsTime11Decoder {
 public:
  GpsTime11Decoder();
  ~GpsTime11Decoder();
  void init(const std::uint8_t* time);
  void decode(ArithmeticDecoder& dec, std::uint8_t* time);

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace tmls::laz

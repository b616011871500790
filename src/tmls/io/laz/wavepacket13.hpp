#pragma once
// LASzip "WAVEPACKET13" item, version 1 (the only one LASzip writes): the 29 wave
// packet bytes of point formats 4 and 5 (LAS 1.4 R15 table 13), coded into the
// arithmetic stream of a point-wise chunk (docs/formats.md#laz):
//   descriptor index (u8)  a symbol, one model
//   byte offset to the waveform data (u64)  a symbol says how it follows the last
//       point's: the same, the last offset plus the last packet size, the last plus
//       a 32-bit difference (coded against the last such difference), or sent whole;
//       the symbol's model is chosen by the last point's symbol
//   packet size (u32), return point location (f32 bits), X(t), Y(t), Z(t) (f32 bits)
//       each against the last point's (the three parametric values one integer
//       compressor, contexts 0 to 2)
#include <cstdint>
#include <memory>

#include "tmls/io/laz/arithmetic_decoder.hpp"
#include "tmls/io/laz/arithmetic_encoder.hpp"

namespace tmls::laz {

inline constexpr std::size_t kWavepacket13Size = 29;

class Wavepacket13Encoder {
 public:
  Wavepacket13Encoder();
  ~Wavepacket13Encoder();
  void init(const std::uint8_t* item);  // the chunk's first point, stored raw
  void encode(ArithmeticEncoder& enc, const std::uint8_t* item);

 private:
  struct State;
  std::unique_ptr<State> state_;
};

class Wavepacket13Decoder {
 public:
  Wavepacket13Decoder();
  ~Wavepacket13Decoder();
  void init(const std::uint8_t* item);
  void decode(ArithmeticDecoder& dec, std::uint8_t* item);

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace tmls::laz

#pragma once
// LASzip "POINT10" item, version 2: the first 20 bytes of a point data record of
// formats 0 to 5, coded into the one arithmetic stream of a point-wise chunk
// (docs/formats.md#laz). Per point, a 6-bit symbol says which of the return byte,
// intensity, classification, scan angle rank, user data and point source ID changed;
// each changed byte is coded with a model chosen by its last value, the intensity and
// the point source ID against their last values. X and Y are coded as their
// difference from the last point against the median of the last five differences of
// the same return type (the return map), Z against the last Z of the same return
// level. The intensity and Z predictors start each chunk at 0.
#include <array>
#include <cstdint>
#include <memory>

#include "tmls/io/laz/arithmetic_decoder.hpp"
#include "tmls/io/laz/arithmetic_encoder.hpp"

namespace tmls::laz {

inline constexpr std::size_t kPoint10Size = 20;

// POINT10 record bytes (LAS 1.4 R15 table 7): X, Y, Z (int32), intensity (uint16), the
// return byte (return number 3 bits, number of returns 3, scan direction, edge of
// flight line), classification, scan angle rank (int8), user data, point source ID
// (uint16).
inline constexpr std::size_t kAtX = 0, kAtY = 4, kAtZ = 8, kAtIntensity = 12, kAtReturnByte = 14, kAtClass = 15,
                             kAtScanAngle = 16, kAtUserData = 17, kAtSource = 18;

class Point10Encoder {
 public:
  Point10Encoder();
  ~Point10Encoder();
  // The first point of a chunk, which the caller stores raw.
  void init(const std::uint8_t* record);
  void encode(ArithmeticEncoder& enc, const std::uint8_t* record);

 private:
  struct State;
  std::unique_ptr<State> state_;
};

class Point10Decoder {
 public:
  Point10Decoder();
  ~Point10Decoder();
  void init(const std::uint8_t* record);
  void decode(ArithmeticDecoder& dec, std::uint8_t* record);

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace tmls::laz

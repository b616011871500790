#pragma once
// Version 1 of LASzip's point-wise items, as LASzip 1.x (2011) wrote them
// (docs/formats.md#laz), each coded into the arithmetic stream of a point-wise chunk
// after the chunk's first record, stored raw:
// - POINT10 v1: X and Y against the median of the last three differences, Z against
//   the last Z (contexts from the number of corrector bits of X and Y); then a symbol
//   for which of intensity, the return byte, classification, scan angle rank, user
//   data and point source ID changed, and each changed one against the last point's;
// - GPSTIME11 v1: one time sequence; a time is unchanged, its difference a multiple
//   (0 to 509) of the last difference plus a corrector, or sent whole;
// - RGB12 v1: a symbol for which of the six colour bytes changed, then each changed
//   byte against the last point's;
// - BYTE v1: each extra byte against the last point's (an 8-bit integer compressor,
//   a context per byte).
#include <cstdint>
#include <memory>

#include "tmls/io/laz/arithmetic_decoder.hpp"
#include "tmls/io/laz/arithmetic_encoder.hpp"

namespace tmls::laz {

class Point10V1Encoder {
 public:
  Point10V1Encoder();
  ~Point10V1Encoder();
  void init(const std::uint8_t* item);
  void encode(ArithmeticEncoder& enc, const std::uint8_t* item);

 private:
  struct State;
  std::unique_ptr<State> state_;
};

class Point10V1Decoder {
 public:
  Point10V1Decoder();
  ~Point10V1Decoder();
  void init(const std::uint8_t* item);
  void decode(ArithmeticDecoder& dec, std::uint8_t* item);

 private:
  struct State;
  std::unique_ptr<State> state_;
};

class GpsTime11V1Encoder {
 public:
  GpsTime11V1Encoder();
  ~GpsTime11V1Encoder();
  void init(const std::uint8_t* item);
  void encode(ArithmeticEncoder& enc, const std::uint8_t* item);

 private:
  struct State;
  std::unique_ptr<State> state_;
};

class GpsTime11V1Decoder {
 public:
  GpsTime11V1Decoder();
  ~GpsTime11V1Decoder();
  void init(const std::uint8_t* item);
  void decode(ArithmeticDecoder& dec, std::uint8_t* item);

 private:
  struct State;
  std::unique_ptr<State> state_;
};

class Rgb12V1Encoder {
 public:
  Rgb12V1Encoder();
  ~Rgb12V1Encoder();
  void init(const std::uint8_t* item);
  void encode(ArithmeticEncoder& enc, const std::uint8_t* item);

 private:
  struct State;
  std::unique_ptr<State> state_;
};

class Rgb12V1Decoder {
 public:
  Rgb12V1Decoder();
  ~Rgb12V1Decoder();
  void init(const std::uint8_t* item);
  void decode(ArithmeticDecoder& dec, std::uint8_t* item);

 private:
  struct State;
  std::unique_ptr<State> state_;
};

class BytesV1Encoder {
 public:
  BytesV1Encoder();
  ~BytesV1Encoder();
  void init(const std::uint8_t* item, std::size_t count);
  void encode(ArithmeticEncoder& enc, const std::uint8_t* item);

 private:
  struct State;
  std::unique_ptr<State> state_;
};

class BytesV1Decoder {
 public:
  BytesV1Decoder();
  ~BytesV1Decoder();
  void init(const std::uint8_t* item, std::size_t count);
  void decode(ArithmeticDecoder& dec, std::uint8_t* item);

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace tmls::laz

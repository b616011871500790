#pragma once
// LASzip "POINT14" item, version 3 (and 4, which differs only when the scanner channel
// changes): the 30 bytes of a point data record of formats 6 to 10, coded in nine
// layers so that a reader may skip fields (docs/formats.md#laz):
//   0 channel, returns and X/Y   1 Z   2 classification   3 flags   4 intensity
//   5 scan angle   6 user data   7 point source ID   8 GPS time
// Each of the up to four scanner channels has its own context (last point, models,
// predictors). X and Y are predicted by the median of the last five differences for
// the same return type, Z by the last Z of the same return level, the GPS time by the
// last time difference of up to four interleaved sequences.
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "tmls/io/laz/arithmetic_decoder.hpp"
#include "tmls/io/laz/arithmetic_encoder.hpp"
#include "tmls/io/laz/deferred_symbols.hpp"
#include "tmls/io/laz/integer_compressor.hpp"

namespace tmls::laz {

inline constexpr std::size_t kPoint14Size = 30;
inline constexpr std::size_t kPoint14Layers = 9;

// The record fields, as stored (integers in file units).
struct Point14 {
  std::int32_t x = 0, y = 0, z = 0;
  std::uint16_t intensity = 0;
  std::uint8_t return_number = 0, number_of_returns = 0;
  std::uint8_t classification_flags = 0;  // 4 bits
  std::uint8_t scanner_channel = 0;       // 2 bits
  std::uint8_t scan_direction = 0, edge_of_flight_line = 0;
  std::uint8_t classification = 0, user_data = 0;
  std::int16_t scan_angle = 0;
  std::uint16_t point_source_id = 0;
  std::uint64_t gps_time_bits = 0;        // the double's bit pattern
  bool gps_time_changed = false;          // coder state: the time changed at this point

  static Point14 unpack(const std::uint8_t* record);
  void pack(std::uint8_t* record) const;
};

class Point14Encoder {
 public:
  Point14Encoder();
  ~Point14Encoder();
  // The first point of a chunk is stored raw by the caller; this sets the context.
  void init(const std::uint8_t* record, unsigned& context) { init(Point14::unpack(record), context); }
  void init(const Point14& p, unsigned& context);
  void encode(const std::uint8_t* record, unsigned& context) { encode(Point14::unpack(record), context); }
  void encode(const Point14& p, unsigned& context);
  // The `n` records of a chunk, `stride` bytes apart, that all have the scanner channel
  // of the first, which was given to init() already: each layer in a pass of its own
  // over the records, which it reads in place (its models and coder stay in cache, and
  // a layer whose field never changes is not coded at all). The same bytes as encode()
  // on each point after the first; the context stays the first point's channel.
  void encode_single_channel(const std::uint8_t* records, std::size_t n, std::size_t stride);
  // Closes the layers; sizes (0 for a layer whose field never changed) and bytes.
  void done();
  std::array<std::uint32_t, kPoint14Layers> layer_sizes() const;
  std::span<const std::uint8_t> layer(std::size_t k) const;

 private:
  struct Context;
  void encode_gps_time(Context& c, std::uint64_t t);
  // A symbol of a layer left out until its field changes (deferred_symbols.hpp).
  void encode_droppable(std::size_t layer, bool field_changed, SymbolModel& model, std::uint32_t symbol);
  std::array<ArithmeticEncoder, kPoint14Layers> enc_;
  std::array<bool, kPoint14Layers> changed_{};
  std::array<DeferredSymbols, kPoint14Layers> deferred_;
  std::array<std::unique_ptr<Context>, 4> contexts_;
  std::array<Point14, 4> last_{};
  unsigned current_ = 0;
  // encode_single_channel: each point's context for Z (a reused buffer).
  std::vector<std::uint8_t> z_context_;
};

class Point14Decoder {
 public:
  explicit Point14Decoder(unsigned version = 3);
  ~Point14Decoder();
  void init(const std::uint8_t* record, unsigned& context);
  // Layers in the order above, each the bytes its size says (empty = not coded).
  void start_layers(const std::array<std::span<const std::uint8_t>, kPoint14Layers>& layers);
  void decode(std::uint8_t* record, unsigned& context);
  // Bytes read past the end of any layer (a damaged chunk).
  std::size_t overrun() const;

 private:
  struct Context;
  void decode_gps_time(Context& c);
  unsigned version_;
  std::array<ArithmeticDecoder, kPoint14Layers> dec_;
  std::array<bool, kPoint14Layers> present_{};
  std::array<std::unique_ptr<Context>, 4> contexts_;
  unsigned current_ = 0;
};

}  // namespace tmls::laz

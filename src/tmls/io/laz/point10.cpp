// LASzip POINT10 v2 coder (point10.hpp). The encoder and the decoder mirror each
// other step by step.
#include "tmls/io/laz/point10.hpp"

#include <algorithm>
#include <cstring>
#include <type_traits>

#include "tmls/io/laz/integer_compressor.hpp"
#include "tmls/io/laz/streaming_median.hpp"
#include "tmls/io/laz/wrapping_integers.hpp"

namespace tmls::laz {
namespace {

// The return type of (number of returns n, return number r): the context of the X/Y
// medians and the intensity. Combinations a valid file never has get contexts too.
constexpr std::uint8_t kReturnMap[8][8] = {
    {15, 14, 13, 12, 11, 10, 9, 8},   {14, 0, 1, 3, 6, 10, 10, 9},    {13, 1, 2, 4, 7, 11, 11, 10},
    {12, 3, 4, 5, 8, 12, 12, 11},     {11, 6, 7, 8, 9, 13, 13, 12},   {10, 10, 11, 12, 13, 14, 14, 13},
    {9, 10, 11, 12, 13, 14, 15, 14},  {8, 9, 10, 11, 12, 13, 14, 15}};
// The return level |n - r|: the context of the Z prediction.
constexpr std::uint8_t point10_return_level(unsigned n, unsigned r) { return static_cast<std::uint8_t>(n > r ? n - r : r - n); }

// Changed-values bits of the first symbol.
constexpr unsigned kChangedReturnByte = 32, kChangedIntensity = 16, kChangedClass = 8, kChangedScanAngle = 4,
                   kChangedUserData = 2, kChangedSource = 1;

template <typename T>
T load(const std::uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
template <typename T>
void store(std::uint8_t* p, T v) {
  std::memcpy(p, &v, sizeof v);
}

// Context of the Y and Z correctors: whether the pulse has one return, and the bits
// of the X (for Z: the mean of X's and Y's) corrector, even, capped.
std::uint32_t y_context(bool single, std::uint32_t k_x) { return (single ? 1u : 0u) + (k_x < 20 ? k_x & ~1u : 20u); }
std::uint32_t z_context(bool single, std::uint32_t k_xy) { return (single ? 1u : 0u) + (k_xy < 18 ? k_xy & ~1u : 18u); }

// Models and predictors, fresh at the start of every chunk.
template <typename Ic>
struct Point10StateT {
  static constexpr bool kDecoder = std::is_same_v<Ic, IntegerDecompressor>;
  std::array<std::uint8_t, kPoint10Size> last{};
  SymbolModel changed_values{64, kDecoder};
  Ic intensity{16, 4};
  std::array<SymbolModel, 2> scan_angle{SymbolModel(256, kDecoder), SymbolModel(256, kDecoder)};  // by scan direction
  Ic source{16, 1};
  // By the last value; built when first used (pointers keep the state small).
  std::array<std::unique_ptr<SymbolModel>, 256> return_byte, classification, user_data;
  Ic dx{32, 2}, dy{32, 22}, z{32, 20};
  std::array<StreamingMedian5, 16> median_dx, median_dy;
  std::array<std::uint16_t, 16> last_intensity{};
  std::array<std::int32_t, 8> last_z{};

  SymbolModel& model(std::array<std::unique_ptr<SymbolModel>, 256>& models, std::uint8_t last_value) {
    std::unique_ptr<SymbolModel>& m = models[last_value];
    if (!m) m = std::make_unique<SymbolModel>(256, kDecoder);
    return *m;
  }
};

}  // namespace

struct Point10Encoder::State : Point10StateT<IntegerCompressor> {};
struct Point10Decoder::State : Point10StateT<IntegerDecompressor> {};

Point10Encoder::Point10Encoder() = default;
Point10Encoder::~Point10Encoder() = default;

void Point10Encoder::init(const std::uint8_t* record) {
  state_ = std::make_unique<State>();
  std::memcpy(state_->last.data(), record, kPoint10Size);
}

void Point10Encoder::encode(ArithmeticEncoder& enc, const std::uint8_t* p) {
  State& s = *state_;
  const std::uint8_t* last = s.last.data();
  const unsigned r = p[kAtReturnByte] & 7u, n = (p[kAtReturnByte] >> 3) & 7u;
  const unsigned m = kReturnMap[n][r];
  const unsigned l = point10_return_level(n, r);
  const auto intensity = load<std::uint16_t>(p + kAtIntensity);
  const auto source = load<std::uint16_t>(p + kAtSource);

  const unsigned changed = (last[kAtReturnByte] != p[kAtReturnByte] ? kChangedReturnByte : 0) |
                           (s.last_intensity[m] != intensity ? kChangedIntensity : 0) |
                           (last[kAtClass] != p[kAtClass] ? kChangedClass : 0) |
                           (last[kAtScanAngle] != p[kAtScanAngle] ? kChangedScanAngle : 0) |
                           (last[kAtUserData] != p[kAtUserData] ? kChangedUserData : 0) |
                           (load<std::uint16_t>(last + kAtSource) != source ? kChangedSource : 0);
  enc.encode_symbol(s.changed_values, changed);
  if (changed & kChangedReturnByte) enc.encode_symbol(s.model(s.return_byte, last[kAtReturnByte]), p[kAtReturnByte]);
  if (changed & kChangedIntensity) {
    s.intensity.compress(enc, s.last_intensity[m], intensity, std::min(m, 3u));
    s.last_intensity[m] = intensity;
  }
  if (changed & kChangedClass) enc.encode_symbol(s.model(s.classification, last[kAtClass]), p[kAtClass]);
  if (changed & kChangedScanAngle) {
    const unsigned direction = (p[kAtReturnByte] >> 6) & 1u;
    enc.encode_symbol(s.scan_angle[direction], static_cast<std::uint8_t>(p[kAtScanAngle] - last[kAtScanAngle]));
  }
  if (changed & kChangedUserData) enc.encode_symbol(s.model(s.user_data, last[kAtUserData]), p[kAtUserData]);
  if (changed & kChangedSource) s.source.compress(enc, load<std::uint16_t>(last + kAtSource), source);

  const bool single = n == 1;
  const std::int32_t dx = wrap_sub(load<std::int32_t>(p + kAtX), load<std::int32_t>(last + kAtX));
  s.dx.compress(enc, s.median_dx[m].get(), dx, single ? 1u : 0u);
  s.median_dx[m].add(dx);
  const std::int32_t dy = wrap_sub(load<std::int32_t>(p + kAtY), load<std::int32_t>(last + kAtY));
  s.dy.compress(enc, s.median_dy[m].get(), dy, y_context(single, s.dx.k()));
  s.median_dy[m].add(dy);
  const auto z = load<std::int32_t>(p + kAtZ);
  s.z.compress(enc, s.last_z[l], z, z_context(single, (s.dx.k() + s.dy.k()) / 2));
  s.last_z[l] = z;

  std::memcpy(s.last.data(), p, kPoint10Size);
}

Point10Decoder::Point10Decoder() = default;
Point10Decoder::~Point10Decoder() = default;

void Point10Decoder::init(const std::uint8_t* record) {
  state_ = std::make_unique<State>();
  std::memcpy(state_->last.data(), record, kPoint10Size);
}

void Point10Decoder::decode(ArithmeticDecoder& dec, std::uint8_t* out) {
  State& s = *state_;
  std::uint8_t* p = s.last.data();  // rebuilt in place from the last point
  const unsigned changed = dec.decode_symbol(s.changed_values);
  if (changed & kChangedReturnByte) {
    p[kAtReturnByte] = static_cast<std::uint8_t>(dec.decode_symbol(s.model(s.return_byte, p[kAtReturnByte])));
  }
  const unsigned r = p[kAtReturnByte] & 7u, n = (p[kAtReturnByte] >> 3) & 7u;
  const unsigned m = kReturnMap[n][r];
  const unsigned l = point10_return_level(n, r);
  if (changed & kChangedIntensity) {
    s.last_intensity[m] = static_cast<std::uint16_t>(s.intensity.decompress(dec, s.last_intensity[m], std::min(m, 3u)));
  }
  store<std::uint16_t>(p + kAtIntensity, s.last_intensity[m]);
  if (changed & kChangedClass) {
    p[kAtClass] = static_cast<std::uint8_t>(dec.decode_symbol(s.model(s.classification, p[kAtClass])));
  }
  if (changed & kChangedScanAngle) {
    const unsigned direction = (p[kAtReturnByte] >> 6) & 1u;
    p[kAtScanAngle] = static_cast<std::uint8_t>(dec.decode_symbol(s.scan_angle[direction]) + p[kAtScanAngle]);
  }
  if (changed & kChangedUserData) {
    p[kAtUserData] = static_cast<std::uint8_t>(dec.decode_symbol(s.model(s.user_data, p[kAtUserData])));
  }
  if (changed & kChangedSource) {
    store<std::uint16_t>(p + kAtSource,
                         static_cast<std::uint16_t>(s.source.decompress(dec, load<std::uint16_t>(p + kAtSource))));
  }

  const bool single = n == 1;
  const std::int32_t dx = s.dx.decompress(dec, s.median_dx[m].get(), single ? 1u : 0u);
  store<std::int32_t>(p + kAtX, wrap_add(load<std::int32_t>(p + kAtX), dx));
  s.median_dx[m].add(dx);
  const std::int32_t dy = s.dy.decompress(dec, s.median_dy[m].get(), y_context(single, s.dx.k()));
  store<std::int32_t>(p + kAtY, wrap_add(load<std::int32_t>(p + kAtY), dy));
  s.median_dy[m].add(dy);
  const std::int32_t z = s.z.decompress(dec, s.last_z[l], z_context(single, (s.dx.k() + s.dy.k()) / 2));
  store<std::int32_t>(p + kAtZ, z);
  s.last_z[l] = z;

  std::memcpy(out, p, kPoint10Size);
}

}  // namespace tmls::laz

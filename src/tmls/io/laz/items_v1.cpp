// LASzip's version 1 point-wise items (items_v1.hpp). Both directions keep the last
// item's bytes and the same models; integers wrap as the format computes them.
#include "tmls/io/laz/items_v1.hpp"

#include <array>
#include <cstring>
#include <optional>
#include <vector>

#include "tmls/io/byte_order.hpp"
#include "tmls/io/laz/integer_compressor.hpp"
#include "tmls/io/laz/point10.hpp"
#include "tmls/io/laz/wrapping_integers.hpp"

namespace tmls::laz {
namespace {

// The median of three, with the format's comparisons (equal values give equal results
// whichever is taken).
std::int32_t median3(const std::array<std::int32_t, 3>& v) {
  if (v[0] < v[1]) {
    if (v[1] < v[2]) return v[1];
    if (v[0] < v[2]) return v[2];
    return v[0];
  }
  if (v[0] < v[2]) return v[0];
  if (v[1] < v[2]) return v[2];
  return v[1];
}

template <typename Ic>
struct Point10V1Models {
  static constexpr bool kDecoder = std::is_same_v<Ic, IntegerDecompressor>;
  Ic dx{32}, dy{32, 20}, z{32, 20}, intensity{16}, scan_angle{8, 2}, source{16};
  SymbolModel changed{64, kDecoder};
  // Built the first time the last point's byte picks them.
  std::array<std::optional<SymbolModel>, 256> return_byte, classification, user_data;
  std::array<std::int32_t, 3> last_dx{}, last_dy{};
  unsigned next = 0;  // the slot of last_dx / last_dy the next difference goes to
  std::array<std::uint8_t, 20> last{};

  SymbolModel& model(std::array<std::optional<SymbolModel>, 256>& models, std::uint8_t last_byte) {
    std::optional<SymbolModel>& m = models[last_byte];
    if (!m) m.emplace(256, kDecoder);
    return *m;
  }
  void record(std::int32_t dx_value, std::int32_t dy_value) {
    last_dx[next] = dx_value;
    last_dy[next] = dy_value;
    next = next == 2 ? 0 : next + 1;
  }
};

// GPSTIME11 v1: multipliers 0 to 509 of the last difference; 510 the time sent whole;
// 511 the time unchanged.
constexpr std::int32_t kV1MultiMax = 512;
constexpr std::int32_t kV1MultiLargest = kV1MultiMax - 3;  // 509
constexpr std::uint32_t kV1Whole = kV1MultiMax - 2;
constexpr std::uint32_t kV1Unchanged = kV1MultiMax - 1;

template <typename Ic>
struct GpsTime11V1Models {
  static constexpr bool kDecoder = std::is_same_v<Ic, IntegerDecompressor>;
  SymbolModel multi{kV1MultiMax, kDecoder};
  SymbolModel zero_diff{3, kDecoder};  // last difference 0: 0 unchanged, 1 a 32-bit difference, 2 whole
  Ic time{32, 6};
  std::int64_t last = 0;
  std::int32_t last_diff = 0;
  int extreme = 0;  // multipliers 0 or 509 in a row; the 4th makes its difference the last one
  void count_extreme(std::int32_t diff) {
    if (++extreme > 3) {
      last_diff = diff;
      extreme = 0;
    }
  }
};

template <typename Ic>
struct Rgb12V1Models {
  static constexpr bool kDecoder = std::is_same_v<Ic, IntegerDecompressor>;
  SymbolModel used{64, kDecoder};  // bit b: colour byte b changed
  Ic rgb{8, 6};
  std::array<std::uint8_t, 6> last{};
};

template <typename Ic>
struct BytesV1Models {
  explicit BytesV1Models(std::size_t n) : bytes(8, static_cast<std::uint32_t>(n)), last(n) {}
  Ic bytes;
  std::vector<std::uint8_t> last;
};

}  // namespace

// ---------------------------------------------------------------------------------
// POINT10 v1

struct Point10V1Encoder::State : Point10V1Models<IntegerCompressor> {};
struct Point10V1Decoder::State : Point10V1Models<IntegerDecompressor> {};
Point10V1Encoder::Point10V1Encoder() = default;
Point10V1Encoder::~Point10V1Encoder() = default;
Point10V1Decoder::Point10V1Decoder() = default;
Point10V1Decoder::~Point10V1Decoder() = default;

void Point10V1Encoder::init(const std::uint8_t* item) {
  state_ = std::make_unique<State>();
  std::memcpy(state_->last.data(), item, 20);
}

void Point10V1Encoder::encode(ArithmeticEncoder& enc, const std::uint8_t* item) {
  State& s = *state_;
  const std::uint8_t* last = s.last.data();
  const std::int32_t dx = wrap_sub(bytes::get<std::int32_t>(item + kAtX), bytes::get<std::int32_t>(last + kAtX));
  const std::int32_t dy = wrap_sub(bytes::get<std::int32_t>(item + kAtY), bytes::get<std::int32_t>(last + kAtY));
  s.dx.compress(enc, median3(s.last_dx), dx);
  std::uint32_t k = s.dx.k();
  s.dy.compress(enc, median3(s.last_dy), dy, k < 19 ? k : 19);
  k = (k + s.dy.k()) / 2;
  s.z.compress(enc, bytes::get<std::int32_t>(last + kAtZ), bytes::get<std::int32_t>(item + kAtZ), k < 19 ? k : 19);

  const auto intensity = bytes::get<std::uint16_t>(item + kAtIntensity), last_intensity = bytes::get<std::uint16_t>(last + kAtIntensity);
  const auto source = bytes::get<std::uint16_t>(item + kAtSource), last_source = bytes::get<std::uint16_t>(last + kAtSource);
  const unsigned changed = (intensity != last_intensity ? 32u : 0u) | (item[kAtReturnByte] != last[kAtReturnByte] ? 16u : 0u) |
                           (item[kAtClass] != last[kAtClass] ? 8u : 0u) | (item[kAtScanAngle] != last[kAtScanAngle] ? 4u : 0u) |
                           (item[kAtUserData] != last[kAtUserData] ? 2u : 0u) | (source != last_source ? 1u : 0u);
  enc.encode_symbol(s.changed, changed);
  if (changed & 32) s.intensity.compress(enc, last_intensity, intensity);
  if (changed & 16) enc.encode_symbol(s.model(s.return_byte, last[kAtReturnByte]), item[kAtReturnByte]);
  if (changed & 8) enc.encode_symbol(s.model(s.classification, last[kAtClass]), item[kAtClass]);
  if (changed & 4) s.scan_angle.compress(enc, last[kAtScanAngle], item[kAtScanAngle], k < 3 ? 1u : 0u);
  if (changed & 2) enc.encode_symbol(s.model(s.user_data, last[kAtUserData]), item[kAtUserData]);
  if (changed & 1) s.source.compress(enc, last_source, source);
  s.record(dx, dy);
  std::memcpy(s.last.data(), item, 20);
}

void Point10V1Decoder::init(const std::uint8_t* item) {
  state_ = std::make_unique<State>();
  std::memcpy(state_->last.data(), item, 20);
}

void Point10V1Decoder::decode(ArithmeticDecoder& dec, std::uint8_t* item) {
  State& s = *state_;
  std::uint8_t* last = s.last.data();
  const std::int32_t dx = s.dx.decompress(dec, median3(s.last_dx));
  bytes::put<std::int32_t>(last + kAtX, wrap_add(bytes::get<std::int32_t>(last + kAtX), dx));
  std::uint32_t k = s.dx.k();
  const std::int32_t dy = s.dy.decompress(dec, median3(s.last_dy), k < 19 ? k : 19);
  bytes::put<std::int32_t>(last + kAtY, wrap_add(bytes::get<std::int32_t>(last + kAtY), dy));
  k = (k + s.dy.k()) / 2;
  bytes::put<std::int32_t>(last + kAtZ, s.z.decompress(dec, bytes::get<std::int32_t>(last + kAtZ), k < 19 ? k : 19));

  const std::uint32_t changed = dec.decode_symbol(s.changed);
  if (changed & 32) {
    bytes::put<std::uint16_t>(last + kAtIntensity,
                         static_cast<std::uint16_t>(s.intensity.decompress(dec, bytes::get<std::uint16_t>(last + kAtIntensity))));
  }
  if (changed & 16) last[kAtReturnByte] = static_cast<std::uint8_t>(dec.decode_symbol(s.model(s.return_byte, last[kAtReturnByte])));
  if (changed & 8) last[kAtClass] = static_cast<std::uint8_t>(dec.decode_symbol(s.model(s.classification, last[kAtClass])));
  if (changed & 4) last[kAtScanAngle] = static_cast<std::uint8_t>(s.scan_angle.decompress(dec, last[kAtScanAngle], k < 3 ? 1u : 0u));
  if (changed & 2) last[kAtUserData] = static_cast<std::uint8_t>(dec.decode_symbol(s.model(s.user_data, last[kAtUserData])));
  if (changed & 1) {
    bytes::put<std::uint16_t>(last + kAtSource,
                         static_cast<std::uint16_t>(s.source.decompress(dec, bytes::get<std::uint16_t>(last + kAtSource))));
  }
  s.record(dx, dy);
  std::memcpy(item, last, 20);
}

// ---------------------------------------------------------------------------------
// GPSTIME11 v1

struct GpsTime11V1Encoder::State : GpsTime11V1Models<IntegerCompressor> {};
struct GpsTime11V1Decoder::State : GpsTime11V1Models<IntegerDecompressor> {};
GpsTime11V1Encoder::GpsTime11V1Encoder() = default;
GpsTime11V1Encoder::~GpsTime11V1Encoder() = default;
GpsTime11V1Decoder::GpsTime11V1Decoder() = default;
GpsTime11V1Decoder::~GpsTime11V1Decoder() = default;

void GpsTime11V1Encoder::init(const std::uint8_t* item) {
  state_ = std::make_unique<State>();
  state_->last = bytes::get<std::int64_t>(item);
}

void GpsTime11V1Encoder::encode(ArithmeticEncoder& enc, const std::uint8_t* item) {
  State& s = *state_;
  const auto t = bytes::get<std::int64_t>(item);
  const std::int64_t diff64 = wrap_sub64(t, s.last);
  const auto diff = static_cast<std::int32_t>(diff64);
  auto send_whole = [&](SymbolModel& model, std::uint32_t code) {
    enc.encode_symbol(model, code);
    enc.write_int(static_cast<std::uint32_t>(static_cast<std::uint64_t>(t)));
    enc.write_int(static_cast<std::uint32_t>(static_cast<std::uint64_t>(t) >> 32));
  };
  if (s.last_diff == 0) {
    if (t == s.last) {
      enc.encode_symbol(s.zero_diff, 0);
      return;
    }
    if (fits_i32(diff64)) {
      enc.encode_symbol(s.zero_diff, 1);
      s.time.compress(enc, 0, diff, 0);
      s.last_diff = diff;
    } else {
      send_whole(s.zero_diff, 2);
    }
    s.last = t;
    return;
  }
  if (t == s.last) {
    enc.encode_symbol(s.multi, kV1Unchanged);
    return;
  }
  if (!fits_i32(diff64)) {
    send_whole(s.multi, kV1Whole);
    s.last = t;
    return;
  }
  // The nearest multiple, in single precision as the format rounds it; clamped first
  // so that the conversion to an integer is defined.
  float ratio = static_cast<float>(diff) / static_cast<float>(s.last_diff) + 0.5f;
  ratio = ratio > 1e6f ? 1e6f : ratio < -1e6f ? -1e6f : ratio;
  std::int32_t multi = static_cast<std::int32_t>(ratio);
  multi = multi >= kV1MultiLargest ? kV1MultiLargest : multi <= 0 ? 0 : multi;
  enc.encode_symbol(s.multi, static_cast<std::uint32_t>(multi));
  if (multi == 1) {
    s.time.compress(enc, s.last_diff, diff, 1);
    s.last_diff = diff;
    s.extreme = 0;
  } else if (multi == 0) {
    s.time.compress(enc, s.last_diff / 4, diff, 2);
    s.count_extreme(diff);
  } else {
    s.time.compress(enc, wrap_mul(multi, s.last_diff), diff, multi < 10 ? 3 : multi < 50 ? 4 : 5);
    if (multi == kV1MultiLargest) s.count_extreme(diff);
  }
  s.last = t;
}

void GpsTime11V1Decoder::init(const std::uint8_t* item) {
  state_ = std::make_unique<State>();
  state_->last = bytes::get<std::int64_t>(item);
}

void GpsTime11V1Decoder::decode(ArithmeticDecoder& dec, std::uint8_t* item) {
  State& s = *state_;
  auto read_whole = [&]() {
    const std::uint64_t low = dec.read_int();
    s.last = static_cast<std::int64_t>((static_cast<std::uint64_t>(dec.read_int()) << 32) | low);
  };
  if (s.last_diff == 0) {
    const std::uint32_t code = dec.decode_symbol(s.zero_diff);
    if (code == 1) {
      s.last_diff = s.time.decompress(dec, 0, 0);
      s.last = wrap_add64(s.last, s.last_diff);
    } else if (code == 2) {
      read_whole();
    }
  } else {
    const auto multi = static_cast<std::int32_t>(dec.decode_symbol(s.multi));
    if (multi <= kV1MultiLargest) {
      std::int32_t diff;
      if (multi == 1) {
        diff = s.time.decompress(dec, s.last_diff, 1);
        s.last_diff = diff;
        s.extreme = 0;
      } else if (multi == 0) {
        diff = s.time.decompress(dec, s.last_diff / 4, 2);
        s.count_extreme(diff);
      } else {
        diff = s.time.decompress(dec, wrap_mul(multi, s.last_diff), multi < 10 ? 3 : multi < 50 ? 4 : 5);
        if (multi == kV1MultiLargest) s.count_extreme(diff);
      }
      s.last = wrap_add64(s.last, diff);
    } else if (multi == static_cast<std::int32_t>(kV1Whole)) {
      read_whole();
    }
  }
  bytes::put<std::int64_t>(item, s.last);
}

// ---------------------------------------------------------------------------------
// RGB12 v1: bytes 0-5 are R low, R high, G low, G high, B low, B high.

struct Rgb12V1Encoder::State : Rgb12V1Models<IntegerCompressor> {};
struct Rgb12V1Decoder::State : Rgb12V1Models<IntegerDecompressor> {};
Rgb12V1Encoder::Rgb12V1Encoder() = default;
Rgb12V1Encoder::~Rgb12V1Encoder() = default;
Rgb12V1Decoder::Rgb12V1Decoder() = default;
Rgb12V1Decoder::~Rgb12V1Decoder() = default;

void Rgb12V1Encoder::init(const std::uint8_t* item) {
  state_ = std::make_unique<State>();
  std::memcpy(state_->last.data(), item, 6);
}

void Rgb12V1Encoder::encode(ArithmeticEncoder& enc, const std::uint8_t* item) {
  State& s = *state_;
  unsigned used = 0;
  for (unsigned b = 0; b < 6; ++b) used |= (item[b] != s.last[b] ? 1u : 0u) << b;
  enc.encode_symbol(s.used, used);
  for (unsigned b = 0; b < 6; ++b) {
    if (used & (1u << b)) s.rgb.compress(enc, s.last[b], item[b], b);
  }
  std::memcpy(s.last.data(), item, 6);
}

void Rgb12V1Decoder::init(const std::uint8_t* item) {
  state_ = std::make_unique<State>();
  std::memcpy(state_->last.data(), item, 6);
}

void Rgb12V1Decoder::decode(ArithmeticDecoder& dec, std::uint8_t* item) {
  State& s = *state_;
  const std::uint32_t used = dec.decode_symbol(s.used);
  for (unsigned b = 0; b < 6; ++b) {
    if (used & (1u << b)) s.last[b] = static_cast<std::uint8_t>(s.rgb.decompress(dec, s.last[b], b));
  }
  std::memcpy(item, s.last.data(), 6);
}

// ---------------------------------------------------------------------------------
// BYTE v1

struct BytesV1Encoder::State : BytesV1Models<IntegerCompressor> {
  using BytesV1Models::BytesV1Models;
};
struct BytesV1Decoder::State : BytesV1Models<IntegerDecompressor> {
  using BytesV1Models::BytesV1Models;
};
BytesV1Encoder::BytesV1Encoder() = default;
BytesV1Encoder::~BytesV1Encoder() = default;
BytesV1Decoder::BytesV1Decoder() = default;
BytesV1Decoder::~BytesV1Decoder() = default;

void BytesV1Encoder::init(const std::uint8_t* item, std::size_t count) {
  state_ = std::make_unique<State>(count);
  std::memcpy(state_->last.data(), item, count);
}

void BytesV1Encoder::encode(ArithmeticEncoder& enc, const std::uint8_t* item) {
  State& s = *state_;
  for (std::size_t k = 0; k < s.last.size(); ++k) {
    s.bytes.compress(enc, s.last[k], item[k], static_cast<std::uint32_t>(k));
    s.last[k] = item[k];
  }
}

void BytesV1Decoder::init(const std::uint8_t* item, std::size_t count) {
  state_ = std::make_unique<State>(count);
  std::memcpy(state_->last.data(), item, count);
}

void BytesV1Decoder::decode(ArithmeticDecoder& dec, std::uint8_t* item) {
  State& s = *state_;
  for (std::size_t k = 0; k < s.last.size(); ++k) {
    s.last[k] = static_cast<std::uint8_t>(s.bytes.decompress(dec, s.last[k], static_cast<std::uint32_t>(k)));
    item[k] = s.last[k];
  }
}

}  // namespace tmls::laz

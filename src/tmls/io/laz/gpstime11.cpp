// LASzip GPSTIME11 v2 coder (gpstime11.hpp). The encoder and the decoder mirror each
// other; the symbols of the two models are:
//   no-difference model (the sequence's last difference is 0), 6 symbols:
//     0 unchanged, 1 a 32-bit difference, 2 a new sequence, 3 to 5 switch by 1 to 3
//   multiplier model (otherwise), 516 symbols:
//     0 to 499 the difference is about that multiple of the last one, 500 a larger
//     multiple, 501 to 509 a negative multiple -1 to -9, 510 a smaller one,
//     511 unchanged, 512 a new sequence, 513 to 515 switch by 1 to 3
#include "tmls/io/laz/gpstime11.hpp"

#include <cstring>
#include <type_traits>

#include "tmls/io/laz/integer_compressor.hpp"
#include "tmls/io/laz/wrapping_integers.hpp"

namespace tmls::laz {
namespace {

constexpr std::int32_t kMulti = 500;
constexpr std::int32_t kMultiMinus = -10;
constexpr std::uint32_t kMultiUnchanged = kMulti - kMultiMinus + 1;  // 511
constexpr std::uint32_t kMultiCodeFull = kMulti - kMultiMinus + 2;   // 512
constexpr std::uint32_t kMultiTotal = kMulti - kMultiMinus + 6;      // 516
constexpr std::uint32_t kNoDiffUnchanged = 0, kNoDiffFits = 1, kNoDiffCodeFull = 2, kNoDiffSymbols = 6;

// Corrector contexts of the time's integer compressor.
enum TimeContext : std::uint32_t {
  kAfterNoDiff = 0, kMultiOne = 1, kMultiSmall = 2, kMultiLarge = 3, kMultiMax = 4, kMultiNegative = 5,
  kMultiMin = 6, kMultiZero = 7, kFullHigh = 8, kTimeContexts = 9
};

template <typename Ic>
struct GpsTime11StateT {
  static constexpr bool kDecoder = std::is_same_v<Ic, IntegerDecompressor>;
  SymbolModel multi{kMultiTotal, kDecoder};
  SymbolModel no_diff{kNoDiffSymbols, kDecoder};
  Ic time{32, kTimeContexts};
  unsigned last = 0, next = 0;               // current sequence, the one a new time takes
  std::array<std::int64_t, 4> times{};       // last time of each sequence (the double's bits)
  std::array<std::int32_t, 4> diffs{};       // its last difference
  std::array<std::int32_t, 4> extreme{};     // multiples out of range in a row

  explicit GpsTime11StateT(const std::uint8_t* first) { std::memcpy(&times[0], first, 8); }

  // A new sequence takes the next slot.
  void start_sequence(std::int64_t t) {
    next = (next + 1) & 3;
    last = next;
    diffs[last] = 0;
    extreme[last] = 0;
    times[last] = t;
  }
  // Out-of-range multiples: after four in a row the difference becomes the new one.
  void count_extreme(std::int32_t diff) {
    if (++extreme[last] > 3) {
      diffs[last] = diff;
      extreme[last] = 0;
    }
  }
};

}  // namespace

struct GpsTime11Encoder::State : GpsTime11StateT<IntegerCompressor> {
  using GpsTime11StateT::GpsTime11StateT;
};
struct GpsTime11Decoder::State : GpsTime11StateT<IntegerDecompressor> {
  using GpsTime11StateT::GpsTime11StateT;
};

GpsTime11Encoder::GpsTime11Encoder() = default;
GpsTime11Encoder::~GpsTime11Encoder() = default;

void GpsTime11Encoder::init(const std::uint8_t* time) { state_ = std::make_unique<State>(time); }

void GpsTime11Encoder::encode(ArithmeticEncoder& enc, const std::uint8_t* time) {
  State& s = *state_;
  std::int64_t t;
  std::memcpy(&t, time, 8);
  // Another sequence that a 32-bit difference reaches: 1 to 3 slots on, 0 if none.
  auto other_sequence = [&]() -> unsigned {
    for (unsigned i = 1; i < 4; ++i) {
      if (fits_i32(wrap_sub64(t, s.times[(s.last + i) & 3]))) return i;
    }
    return 0;
  };
  auto send_full = [&]() {
    s.time.compress(enc, static_cast<std::int32_t>(s.times[s.last] >> 32), static_cast<std::int32_t>(t >> 32), kFullHigh);
    enc.write_int(static_cast<std::uint32_t>(t));
    s.start_sequence(t);
  };
  // At most one switch: the sequence switched to is within reach.
  for (;;) {
    if (t == s.times[s.last]) {
      if (s.diffs[s.last] == 0) enc.encode_symbol(s.no_diff, kNoDiffUnchanged);
      else enc.encode_symbol(s.multi, kMultiUnchanged);
      return;
    }
    const std::int64_t diff64 = wrap_sub64(t, s.times[s.last]);
    if (!fits_i32(diff64)) {
      const unsigned i = other_sequence();
      if (s.diffs[s.last] == 0) enc.encode_symbol(s.no_diff, i == 0 ? kNoDiffCodeFull : kNoDiffCodeFull + i);
      else enc.encode_symbol(s.multi, kMultiCodeFull + i);
      if (i == 0) {
        send_full();
        return;
      }
      s.last = (s.last + i) & 3;
      continue;
    }
    const auto diff = static_cast<std::int32_t>(diff64);
    if (s.diffs[s.last] == 0) {
      enc.encode_symbol(s.no_diff, kNoDiffFits);
      s.time.compress(enc, 0, diff, kAfterNoDiff);
      s.diffs[s.last] = diff;
      s.extreme[s.last] = 0;
    } else {
      const std::int32_t last_diff = s.diffs[s.last];
      // The multiple, rounded to the nearest integer in single precision as the
      // format does; clamped, as beyond the codes' range only its sign matters.
      float multi_f = static_cast<float>(diff) / static_cast<float>(last_diff);
      multi_f = multi_f > 1e6f ? 1e6f : multi_f < -1e6f ? -1e6f : multi_f;
      const auto multi = static_cast<std::int32_t>(multi_f >= 0.0f ? multi_f + 0.5f : multi_f - 0.5f);
      if (multi == 1) {
        enc.encode_symbol(s.multi, 1);
        s.time.compress(enc, last_diff, diff, kMultiOne);
        s.extreme[s.last] = 0;
      } else if (multi > 0 && multi < kMulti) {
        enc.encode_symbol(s.multi, static_cast<std::uint32_t>(multi));
        s.time.compress(enc, wrap_mul(multi, last_diff), diff, multi < 10 ? kMultiSmall : kMultiLarge);
      } else if (multi >= kMulti) {
        enc.encode_symbol(s.multi, kMulti);
        s.time.compress(enc, wrap_mul(kMulti, last_diff), diff, kMultiMax);
        s.count_extreme(diff);
      } else if (multi < 0 && multi > kMultiMinus) {
        enc.encode_symbol(s.multi, static_cast<std::uint32_t>(kMulti - multi));
        s.time.compress(enc, wrap_mul(multi, last_diff), diff, kMultiNegative);
      } else if (multi < 0) {
        enc.encode_symbol(s.multi, static_cast<std::uint32_t>(kMulti - kMultiMinus));
        s.time.compress(enc, wrap_mul(kMultiMinus, last_diff), diff, kMultiMin);
        s.count_extreme(diff);
      } else {
        enc.encode_symbol(s.multi, 0);
        s.time.compress(enc, 0, diff, kMultiZero);
        s.count_extreme(diff);
      }
    }
    s.times[s.last] = t;
    return;
  }
}

GpsTime11Decoder::GpsTime11Decoder() = default;
GpsTime11Decoder::~GpsTime11Decoder() = default;

void GpsTime11Decoder::init(const std::uint8_t* time) { state_ = std::make_unique<State>(time); }

void GpsTime11Decoder::decode(ArithmeticDecoder& dec, std::uint8_t* time) {
  State& s = *state_;
  auto read_full = [&]() {
    const auto high = static_cast<std::uint32_t>(
        s.time.decompress(dec, static_cast<std::int32_t>(s.times[s.last] >> 32), kFullHigh));
    const std::uint32_t low = dec.read_int();
    s.start_sequence(static_cast<std::int64_t>((static_cast<std::uint64_t>(high) << 32) | low));
  };
  // A valid stream switches sequence at most once per point; a damaged one is cut off
  // after as many switches as there are sequences.
  for (int switches = 0; switches < 4; ++switches) {
    if (s.diffs[s.last] == 0) {
      const std::uint32_t code = dec.decode_symbol(s.no_diff);
      if (code == kNoDiffUnchanged) break;
      if (code == kNoDiffFits) {
        s.diffs[s.last] = s.time.decompress(dec, 0, kAfterNoDiff);
        s.times[s.last] = wrap_add64(s.times[s.last], s.diffs[s.last]);
        s.extreme[s.last] = 0;
        break;
      }
      if (code == kNoDiffCodeFull) {
        read_full();
        break;
      }
      s.last = (s.last + code - kNoDiffCodeFull) & 3;
      continue;
    }
    const std::uint32_t code = dec.decode_symbol(s.multi);
    const std::int32_t last_diff = s.diffs[s.last];
    std::int32_t diff;
    if (code == 1) {
      diff = s.time.decompress(dec, last_diff, kMultiOne);
      s.extreme[s.last] = 0;
    } else if (code == 0) {
      diff = s.time.decompress(dec, 0, kMultiZero);
      s.count_extreme(diff);
    } else if (code < static_cast<std::uint32_t>(kMulti)) {
      const auto multi = static_cast<std::int32_t>(code);
      diff = s.time.decompress(dec, wrap_mul(multi, last_diff), multi < 10 ? kMultiSmall : kMultiLarge);
    } else if (code == static_cast<std::uint32_t>(kMulti)) {
      diff = s.time.decompress(dec, wrap_mul(kMulti, last_diff), kMultiMax);
      s.count_extreme(diff);
    } else if (code < kMultiUnchanged) {
      const std::int32_t multi = kMulti - static_cast<std::int32_t>(code);
      if (multi > kMultiMinus) {
        diff = s.time.decompress(dec, wrap_mul(multi, last_diff), kMultiNegative);
      } else {
        diff = s.time.decompress(dec, wrap_mul(kMultiMinus, last_diff), kMultiMin);
        s.count_extreme(diff);
      }
    } else if (code == kMultiUnchanged) {
      break;
    } else if (code == kMultiCodeFull) {
      read_full();
      break;
    } else {
      s.last = (s.last + code - kMultiCodeFull) & 3;
      continue;
    }
    s.times[s.last] = wrap_add64(s.times[s.last], diff);
    break;
  }
  std::memcpy(time, &s.times[s.last], 8);
}

}  // namespace tmls::laz

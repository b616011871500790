// LASzip POINT14 v3/v4 layered coder (point14.hpp). The encoder and the decoder mirror
// each other step by step; the comments name the layer each value goes to.
#include "tmls/io/laz/point14.hpp"

#include <cstring>

#include "tmls/io/laz/streaming_median.hpp"
#include "tmls/io/laz/wrapping_integers.hpp"

namespace tmls::laz {
namespace {

enum Layer : std::size_t { kXY = 0, kZ, kClass, kFlags, kIntensity, kScanAngle, kUserData, kSource, kTime };

// Context of the X and Y medians from (number of returns, return number), format data.
constexpr std::uint8_t kReturnMap6[16][16] = {
    {0, 1, 2, 3, 4, 5, 3, 4, 4, 5, 5, 5, 5, 5, 5, 5}, {1, 0, 1, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3},
    {2, 1, 2, 4, 4, 4, 4, 4, 4, 4, 4, 3, 3, 3, 3, 3}, {3, 3, 4, 5, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4},
    {4, 3, 4, 4, 5, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4}, {5, 3, 4, 4, 4, 5, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4},
    {3, 3, 4, 4, 4, 4, 5, 4, 4, 4, 4, 4, 4, 4, 4, 4}, {4, 3, 4, 4, 4, 4, 4, 5, 4, 4, 4, 4, 4, 4, 4, 4},
    {4, 3, 4, 4, 4, 4, 4, 4, 5, 4, 4, 4, 4, 4, 4, 4}, {5, 3, 4, 4, 4, 4, 4, 4, 4, 5, 4, 4, 4, 4, 4, 4},
    {5, 3, 4, 4, 4, 4, 4, 4, 4, 4, 5, 4, 4, 4, 4, 4}, {5, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 5, 5, 4, 4, 4},
    {5, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 5, 5, 5, 4, 4}, {5, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 4, 5, 5, 5, 4},
    {5, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 5, 5, 5}, {5, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 5, 5}};
// Z level: how far the return is from the middle, at most 7.
constexpr unsigned return_level(unsigned n, unsigned r) {
  const unsigned d = n > r ? n - r : r - n;
  return d < 7 ? d : 7;
}

// GPS time: a difference is coded as a multiple of the last one; these codes frame it.
constexpr std::int32_t kTimeMulti = 500;
constexpr std::int32_t kTimeMultiMinus = -10;
constexpr std::int32_t kTimeMultiCodeFull = kTimeMulti - kTimeMultiMinus + 1;   // 511
constexpr std::uint32_t kTimeMultiTotal = kTimeMulti - kTimeMultiMinus + 5;     // 515

// Last point's return type: first (1), last (2), time changed (4).
unsigned last_point_return(const Point14& p) {
  return (p.return_number == 1 ? 1u : 0u) + (p.return_number >= p.number_of_returns ? 2u : 0u) +
         (p.gps_time_changed ? 4u : 0u);
}

template <typename Model>
Model& lazy(std::optional<Model>& m, std::uint32_t symbols, bool decoder) {
  if (!m) m.emplace(symbols, decoder);
  return *m;
}

// A time difference as a multiple of the last one (not 0), in single precision and
// rounded half away from zero as the format's code does; beyond +-10^6 only the sign
// matters to the coder.
std::int32_t time_multiple(std::int32_t diff, std::int32_t last_diff) {
  float multi_f = static_cast<float>(diff) / static_cast<float>(last_diff);
  multi_f = multi_f > 1e6f ? 1e6f : multi_f < -1e6f ? -1e6f : multi_f;
  return static_cast<std::int32_t>(multi_f >= 0.0f ? multi_f + 0.5f : multi_f - 0.5f);
}

struct TimeSequences {
  unsigned last = 0, next = 0;
  std::array<std::int64_t, 4> times{};
  std::array<std::int32_t, 4> diffs{};
  std::array<std::int32_t, 4> extreme{};
};

template <typename Ic>
struct ContextT {
  static constexpr bool kDecoder = std::is_same_v<Ic, IntegerDecompressor>;
  bool unused = true;
  Point14 last;  // decoder: the point being rebuilt
  std::array<SymbolModel, 8> changed_values{SymbolModel(128, kDecoder), SymbolModel(128, kDecoder),
                                            SymbolModel(128, kDecoder), SymbolModel(128, kDecoder),
                                            SymbolModel(128, kDecoder), SymbolModel(128, kDecoder),
                                            SymbolModel(128, kDecoder), SymbolModel(128, kDecoder)};
  SymbolModel scanner_channel{3, kDecoder};
  std::array<std::optional<SymbolModel>, 16> number_of_returns, return_number;
  SymbolModel return_number_gps_same{13, kDecoder};
  std::array<std::optional<SymbolModel>, 64> classification, flags, user_data;
  SymbolModel time_multi{kTimeMultiTotal, kDecoder};
  SymbolModel time_no_diff{5, kDecoder};
  Ic dx{32, 2}, dy{32, 22}, z{32, 20}, intensity{16, 4}, scan_angle{16, 2}, source{16, 1}, time{32, 9};
  std::array<StreamingMedian5, 12> median_dx, median_dy;
  std::array<std::int32_t, 8> last_z{};
  std::array<std::uint16_t, 8> last_intensity{};
  TimeSequences seq;

  void start_from(const Point14& p) {
    unused = false;
    last = p;
    last.gps_time_changed = false;
    last_z.fill(p.z);
    last_intensity.fill(p.intensity);
    seq = TimeSequences{};
    seq.times[0] = static_cast<std::int64_t>(p.gps_time_bits);
  }
};

}  // namespace

Point14 Point14::unpack(const std::uint8_t* r) {
  Point14 p;
  std::memcpy(&p.x, r + 0, 4);
  std::memcpy(&p.y, r + 4, 4);
  std::memcpy(&p.z, r + 8, 4);
  std::memcpy(&p.intensity, r + 12, 2);
  p.return_number = r[14] & 0x0F;
  p.number_of_returns = r[14] >> 4;
  p.classification_flags = r[15] & 0x0F;
  p.scanner_channel = (r[15] >> 4) & 0x03;
  p.scan_direction = (r[15] >> 6) & 1;
  p.edge_of_flight_line = r[15] >> 7;
  p.classification = r[16];
  p.user_data = r[17];
  std::memcpy(&p.scan_angle, r + 18, 2);
  std::memcpy(&p.point_source_id, r + 20, 2);
  std::memcpy(&p.gps_time_bits, r + 22, 8);
  return p;
}

void Point14::pack(std::uint8_t* r) const {
  std::memcpy(r + 0, &x, 4);
  std::memcpy(r + 4, &y, 4);
  std::memcpy(r + 8, &z, 4);
  std::memcpy(r + 12, &intensity, 2);
  r[14] = static_cast<std::uint8_t>((return_number & 0x0F) | (number_of_returns << 4));
  r[15] = static_cast<std::uint8_t>((classification_flags & 0x0F) | ((scanner_channel & 3) << 4) |
                                    ((scan_direction & 1) << 6) | ((edge_of_flight_line & 1) << 7));
  r[16] = classification;
  r[17] = user_data;
  std::memcpy(r + 18, &scan_angle, 2);
  std::memcpy(r + 20, &point_source_id, 2);
  std::memcpy(r + 22, &gps_time_bits, 8);
}

// ---------------------------------------------------------------------------------
// Encoder

struct Point14Encoder::Context : ContextT<IntegerCompressor> {};

namespace {

// Bits 0 and 1 of layer 0's change symbol: the return number went up by one (1), down
// by one (2) or elsewhere (3), modulo 16.
unsigned return_number_change(unsigned r, unsigned last_r) {
  if (r == last_r) return 0;
  return r == ((last_r + 1) & 15) ? 1 : r == ((last_r + 15) & 15) ? 2 : 3;
}

// Layer 0's return fields after its change symbol: the number of returns when it
// changed (bit 2), the return number when it moved other than by one (bits 0 and 1),
// coded against the last point's when the GPS time is the same.
template <typename Context>
[[gnu::noinline]] void encode_returns_changed(ArithmeticEncoder& xy, Context& c, unsigned changed, unsigned n, unsigned r,
                                             unsigned last_n, unsigned last_r, bool time_changed) {
  if (changed & (1u << 2)) xy.encode_symbol(lazy(c.number_of_returns[last_n], 16, false), n);
  if ((changed & 3) != 3) return;
  if (time_changed) {
    xy.encode_symbol(lazy(c.return_number[last_r], 16, false), r);
  } else {
    const int diff = static_cast<int>(r) - static_cast<int>(last_r);
    xy.encode_symbol(c.return_number_gps_same, static_cast<std::uint32_t>(diff > 1 ? diff - 2 : diff + 14));
  }
}

// Nothing to code unless the number of returns changed or the return number moved
// other than by one: the common case is a test, not a call.
template <typename Context>
[[gnu::always_inline]] inline void encode_returns(ArithmeticEncoder& xy, Context& c, unsigned changed, unsigned n, unsigned r,
                                                  unsigned last_n, unsigned last_r, bool time_changed) {
  if ((changed & (1u << 2)) == 0 && (changed & 3u) != 3u) return;
  encode_returns_changed(xy, c, changed, n, r, last_n, last_r, time_changed);
}

}  // namespace

Point14Encoder::Point14Encoder() = default;
Point14Encoder::~Point14Encoder() = default;

void Point14Encoder::init(const Point14& p, unsigned& context) {
  for (auto& e : enc_) e.reset();
  changed_.fill(false);
  for (auto& d : deferred_) d.clear();
  for (auto& c : contexts_) c.reset();
  current_ = p.scanner_channel;
  context = current_;
  contexts_[current_] = std::make_unique<Context>();
  contexts_[current_]->start_from(p);
  last_[current_] = p;
  last_[current_].gps_time_changed = false;
}

[[gnu::always_inline]] inline void Point14Encoder::encode_droppable(std::size_t layer, bool field_changed, SymbolModel& model,
                                      std::uint32_t symbol) {
  if (!changed_[layer]) {
    if (!field_changed) {
      deferred_[layer].add(model, symbol);
      return;
    }
    changed_[layer] = true;
    deferred_[layer].flush(enc_[layer]);
  }
  enc_[layer].encode_symbol(model, symbol);
}

void Point14Encoder::encode(const Point14& p, unsigned& context) {
  Point14* last = &last_[current_];
  const unsigned lpr = last_point_return(*last);
  const unsigned channel = p.scanner_channel;
  const bool channel_changed = channel != current_;
  if (channel_changed && contexts_[channel]) last = &last_[channel];

  const bool source_changed = last->point_source_id != p.point_source_id;
  const bool time_changed = last->gps_time_bits != p.gps_time_bits;
  const bool angle_changed = last->scan_angle != p.scan_angle;
  const unsigned last_n = last->number_of_returns, last_r = last->return_number;
  const unsigned n = p.number_of_returns, r = p.return_number;

  // Layer 0: what changed since the last point of this channel.
  unsigned changed = (channel_changed ? 1u << 6 : 0) | (source_changed ? 1u << 5 : 0) | (time_changed ? 1u << 4 : 0) |
                     (angle_changed ? 1u << 3 : 0) | (n != last_n ? 1u << 2 : 0);
  changed |= return_number_change(r, last_r);
  ArithmeticEncoder& xy = enc_[kXY];
  xy.encode_symbol(contexts_[current_]->changed_values[lpr], changed);

  if (channel_changed) {
    const int diff = static_cast<int>(channel) - static_cast<int>(current_);
    xy.encode_symbol(contexts_[current_]->scanner_channel, static_cast<std::uint32_t>(diff > 0 ? diff - 1 : diff + 3));
    if (!contexts_[channel]) {
      contexts_[channel] = std::make_unique<Context>();
      contexts_[channel]->start_from(*last);
      last_[channel] = *last;
      last = &last_[channel];
    }
    current_ = channel;
    context = current_;  // v3: only a change of channel passes the context on
  }
  Context& c = *contexts_[current_];

  encode_returns(xy, c, changed, n, r, last_n, last_r, time_changed);

  const unsigned m = kReturnMap6[n][r];
  const unsigned l = return_level(n, r);
  const unsigned cpr = (r == 1 ? 2u : 0u) + (r >= n ? 1u : 0u);
  const unsigned idx = (m << 1) | (time_changed ? 1u : 0u);
  const std::uint32_t single = n == 1 ? 1u : 0u;

  const std::int32_t dx = static_cast<std::int32_t>(static_cast<std::uint32_t>(p.x) - static_cast<std::uint32_t>(last->x));
  c.dx.compress(xy, c.median_dx[idx].get(), dx, single);
  c.median_dx[idx].add(dx);
  const std::uint32_t kx = c.dx.k();
  const std::int32_t dy = static_cast<std::int32_t>(static_cast<std::uint32_t>(p.y) - static_cast<std::uint32_t>(last->y));
  c.dy.compress(xy, c.median_dy[idx].get(), dy, single + (kx < 20 ? kx & ~1u : 20u));
  c.median_dy[idx].add(dy);

  // Layer 1: Z against the last Z of the same return level.
  const std::uint32_t kxy = (c.dx.k() + c.dy.k()) / 2;
  c.z.compress(enc_[kZ], c.last_z[l], p.z, single + (kxy < 18 ? kxy & ~1u : 18u));
  c.last_z[l] = p.z;

  // Layers 2 and 3: classification and flags, each given its last value.
  encode_droppable(kClass, p.classification != last->classification,
                   lazy(c.classification[((last->classification & 0x1Fu) << 1) + (cpr == 3 ? 1u : 0u)], 256, false),
                   p.classification);
  const unsigned last_flags = last->classification_flags | (last->scan_direction << 4) | (last->edge_of_flight_line << 5);
  const unsigned flags = p.classification_flags | (p.scan_direction << 4) | (p.edge_of_flight_line << 5);
  encode_droppable(kFlags, flags != last_flags, lazy(c.flags[last_flags], 64, false), flags);

  // Layer 4: intensity against the last of the same return type.
  if (p.intensity != last->intensity) changed_[kIntensity] = true;
  const unsigned ii = (cpr << 1) | (time_changed ? 1u : 0u);
  c.intensity.compress(enc_[kIntensity], c.last_intensity[ii], p.intensity, cpr);
  c.last_intensity[ii] = p.intensity;

  // Layers 5 to 7.
  if (angle_changed) {
    changed_[kScanAngle] = true;
    c.scan_angle.compress(enc_[kScanAngle], last->scan_angle, p.scan_angle, time_changed ? 1u : 0u);
  }
  encode_droppable(kUserData, p.user_data != last->user_data, lazy(c.user_data[last->user_data / 4], 256, false),
                   p.user_data);
  if (source_changed) {
    changed_[kSource] = true;
    c.source.compress(enc_[kSource], last->point_source_id, p.point_source_id, 0);
  }

  *last = p;
  last->gps_time_changed = time_changed;
  // Layer 8.
  if (time_changed) {
    changed_[kTime] = true;
    encode_gps_time(c, p.gps_time_bits);
  }
}

namespace {

// A record of point format 6 read in place (R15 table 13, the bytes Point14::unpack
// reads): the layer passes read only the fields they code.
class Point14Record {
 public:
  explicit Point14Record(const std::uint8_t* r) : r_(r) {}
  std::int32_t x() const { return load<std::int32_t>(0); }
  std::int32_t y() const { return load<std::int32_t>(4); }
  std::int32_t z() const { return load<std::int32_t>(8); }
  std::uint16_t intensity() const { return load<std::uint16_t>(12); }
  unsigned return_number() const { return r_[14] & 0x0Fu; }
  unsigned number_of_returns() const { return static_cast<unsigned>(r_[14] >> 4); }
  // Classification flags (bits 0 to 3), scan direction (4), edge of flight line (5).
  unsigned flags() const { return (r_[15] & 0x0Fu) | ((static_cast<unsigned>(r_[15]) >> 2) & 0x30u); }
  unsigned classification() const { return r_[16]; }
  unsigned user_data() const { return r_[17]; }
  std::int16_t scan_angle() const { return load<std::int16_t>(18); }
  std::uint16_t point_source_id() const { return load<std::uint16_t>(20); }
  std::uint64_t gps_time_bits() const { return load<std::uint64_t>(22); }
  // Bytes 12 to 19: intensity (bits 0 to 15), returns (16 to 23), flags and channel
  // (24 to 31), classification (32 to 39), user data (40 to 47), scan angle (48 to 63).
  std::uint64_t middle() const { return load<std::uint64_t>(12); }
  // The return type: first (2), last (1).
  unsigned cpr() const {
    return (return_number() == 1 ? 2u : 0u) + (return_number() >= number_of_returns() ? 1u : 0u);
  }

 private:
  template <typename T>
  T load(std::size_t at) const {
    T v;
    std::memcpy(&v, r_ + at, sizeof v);
    return v;
  }
  const std::uint8_t* r_;
};

}  // namespace

void Point14Encoder::encode_single_channel(const std::uint8_t* records, std::size_t n, std::size_t stride) {
  if (n < 2) return;
  Context& c = *contexts_[current_];
  z_context_.resize(n);
  auto at = [records, stride](std::size_t i) { return Point14Record(records + i * stride); };
  // The time changed at point i (the first point's time counts as unchanged).
  auto time_changed_at = [&](std::size_t i) { return i > 0 && at(i).gps_time_bits() != at(i - 1).gps_time_bits(); };
  // Whether a field changes anywhere in the chunk: a layer whose field never does is
  // left out, and its symbols need not be coded. The bits that differ between
  // neighbours, gathered over the chunk.
  std::uint64_t middle_changes = 0, time_changes = 0;
  unsigned source_changes = 0;
  for (std::size_t i = 1; i < n; ++i) {
    const Point14Record p = at(i), last = at(i - 1);
    middle_changes |= p.middle() ^ last.middle();
    source_changes |= static_cast<unsigned>(p.point_source_id() ^ last.point_source_id());
    time_changes |= p.gps_time_bits() ^ last.gps_time_bits();
  }
  const bool intensity_changes = (middle_changes & 0xFFFFu) != 0;
  const bool flags_changes = ((middle_changes >> 24) & 0xCFu) != 0;  // not the channel's bits 4 and 5
  const bool class_changes = ((middle_changes >> 32) & 0xFFu) != 0;
  const bool user_changes = ((middle_changes >> 40) & 0xFFu) != 0;
  const bool angle_changes = (middle_changes >> 48) != 0;

  // Layer 0: what changed since the last point, returns, X and Y.
  {
    ArithmeticEncoder& xy = enc_[kXY];
    bool last_time_changed = false;
    for (std::size_t i = 1; i < n; ++i) {
      const Point14Record p = at(i), last = at(i - 1);
      const unsigned last_n = last.number_of_returns(), last_r = last.return_number();
      const unsigned rn = p.number_of_returns(), r = p.return_number();
      const bool time_changed = p.gps_time_bits() != last.gps_time_bits();
      // The last point's return type: first (1), last (2), time changed (4).
      const unsigned lpr = (last_r == 1 ? 1u : 0u) + (last_r >= last_n ? 2u : 0u) + (last_time_changed ? 4u : 0u);
      last_time_changed = time_changed;
      unsigned changed = (last.point_source_id() != p.point_source_id() ? 1u << 5 : 0) | (time_changed ? 1u << 4 : 0) |
                         (last.scan_angle() != p.scan_angle() ? 1u << 3 : 0) | (rn != last_n ? 1u << 2 : 0);
      changed |= return_number_change(r, last_r);
      // One channel: bit 6 is clear, so `changed` < 64 is not the last of 128 symbols.
      xy.encode_symbol_not_last(c.changed_values[lpr], changed);
      encode_returns(xy, c, changed, rn, r, last_n, last_r, time_changed);
      const unsigned idx = (static_cast<unsigned>(kReturnMap6[rn][r]) << 1) | (time_changed ? 1u : 0u);
      const std::uint32_t single = rn == 1 ? 1u : 0u;
      const std::int32_t dx = wrap_sub(p.x(), last.x());
      c.dx.compress32(xy, c.median_dx[idx].get(), dx, single);
      c.median_dx[idx].add(dx);
      const std::uint32_t kx = c.dx.k();
      const std::int32_t dy = wrap_sub(p.y(), last.y());
      c.dy.compress32(xy, c.median_dy[idx].get(), dy, single + (kx < 20 ? kx & ~1u : 20u));
      c.median_dy[idx].add(dy);
      const std::uint32_t kxy = (c.dx.k() + c.dy.k()) / 2;
      z_context_[i] = static_cast<std::uint8_t>(single + (kxy < 18 ? kxy & ~1u : 18u));
    }
  }
  // Layer 1: Z against the last Z of the same return level.
  {
    ArithmeticEncoder& e = enc_[kZ];
    for (std::size_t i = 1; i < n; ++i) {
      const Point14Record p = at(i);
      const unsigned l = return_level(p.number_of_returns(), p.return_number());
      c.z.compress32(e, c.last_z[l], p.z(), z_context_[i]);
      c.last_z[l] = p.z();
    }
  }
  // Layers 2 and 3: classification and flags, each given its last value.
  if (class_changes) {
    changed_[kClass] = true;
    ArithmeticEncoder& e = enc_[kClass];
    for (std::size_t i = 1; i < n; ++i) {
      const unsigned k = ((at(i - 1).classification() & 0x1Fu) << 1) + (at(i).cpr() == 3 ? 1u : 0u);
      e.encode_symbol(lazy(c.classification[k], 256, false), at(i).classification());
    }
  }
  if (flags_changes) {
    changed_[kFlags] = true;
    ArithmeticEncoder& e = enc_[kFlags];
    for (std::size_t i = 1; i < n; ++i) e.encode_symbol(lazy(c.flags[at(i - 1).flags()], 64, false), at(i).flags());
  }
  // Layer 4: intensity against the last of the same return type.
  if (intensity_changes) {
    changed_[kIntensity] = true;
    ArithmeticEncoder& e = enc_[kIntensity];
    for (std::size_t i = 1; i < n; ++i) {
      const Point14Record p = at(i);
      const unsigned cpr = p.cpr();
      const unsigned ii = (cpr << 1) | (time_changed_at(i) ? 1u : 0u);
      c.intensity.compress(e, c.last_intensity[ii], p.intensity(), cpr);
      c.last_intensity[ii] = p.intensity();
    }
  }
  // Layers 5 to 7.
  if (angle_changes) {
    changed_[kScanAngle] = true;
    ArithmeticEncoder& e = enc_[kScanAngle];
    for (std::size_t i = 1; i < n; ++i) {
      const Point14Record p = at(i), last = at(i - 1);
      if (p.scan_angle() != last.scan_angle()) {
        c.scan_angle.compress(e, last.scan_angle(), p.scan_angle(), time_changed_at(i) ? 1u : 0u);
      }
    }
  }
  if (user_changes) {
    changed_[kUserData] = true;
    ArithmeticEncoder& e = enc_[kUserData];
    for (std::size_t i = 1; i < n; ++i) {
      e.encode_symbol(lazy(c.user_data[at(i - 1).user_data() / 4], 256, false), at(i).user_data());
    }
  }
  if (source_changes != 0) {
    changed_[kSource] = true;
    ArithmeticEncoder& e = enc_[kSource];
    for (std::size_t i = 1; i < n; ++i) {
      const Point14Record p = at(i), last = at(i - 1);
      if (p.point_source_id() != last.point_source_id()) c.source.compress(e, last.point_source_id(), p.point_source_id(), 0);
    }
  }
  // Layer 8.
  if (time_changes != 0) {
    changed_[kTime] = true;
    ArithmeticEncoder& e = enc_[kTime];
    TimeSequences& s = c.seq;
    for (std::size_t i = 1; i < n; ++i) {
      const std::uint64_t t = at(i).gps_time_bits();
      if (t == at(i - 1).gps_time_bits()) continue;
      // A scanner's usual step, inline: the difference is that of the sequence's last
      // step, give or take (multiple 1); encode_gps_time() does the same and the rest.
      const std::int64_t diff64 = wrap_sub64(static_cast<std::int64_t>(t), s.times[s.last]);
      const std::int32_t last_diff = s.diffs[s.last];
      if (last_diff != 0 && fits_i32(diff64)) {
        const auto diff = static_cast<std::int32_t>(diff64);
        if (time_multiple(diff, last_diff) == 1) {
          e.encode_symbol_not_last(c.time_multi, 1);
          c.time.compress32(e, last_diff, diff, 1);
          s.extreme[s.last] = 0;
          s.times[s.last] = static_cast<std::int64_t>(t);
          continue;
        }
      }
      encode_gps_time(c, t);
    }
  }
  last_[current_] = Point14::unpack(records + (n - 1) * stride);
  last_[current_].gps_time_changed = time_changed_at(n - 1);
}

void Point14Encoder::encode_gps_time(Context& c, std::uint64_t time_bits) {
  TimeSequences& s = c.seq;
  ArithmeticEncoder& e = enc_[kTime];
  const auto t = static_cast<std::int64_t>(time_bits);
  // A time no sequence can reach with a 32-bit difference is sent whole, as a new one.
  auto send_full = [&](SymbolModel& model, std::uint32_t code) {
    e.encode_symbol(model, code);
    c.time.compress(e, static_cast<std::int32_t>(s.times[s.last] >> 32), static_cast<std::int32_t>(t >> 32), 8);
    e.write_int(static_cast<std::uint32_t>(time_bits));
    s.next = (s.next + 1) & 3;
    s.last = s.next;
    s.diffs[s.last] = 0;
    s.extreme[s.last] = 0;
  };
  // Another sequence within reach: say which, then code against it.
  auto other_sequence = [&]() -> unsigned {
    for (unsigned i = 1; i < 4; ++i) {
      if (fits_i32(static_cast<std::int64_t>(static_cast<std::uint64_t>(t) - static_cast<std::uint64_t>(s.times[(s.last + i) & 3])))) return i;
    }
    return 0;
  };
  const std::int64_t diff64 = static_cast<std::int64_t>(static_cast<std::uint64_t>(t) - static_cast<std::uint64_t>(s.times[s.last]));
  const auto diff = static_cast<std::int32_t>(diff64);
  if (s.diffs[s.last] == 0) {
    if (fits_i32(diff64)) {
      e.encode_symbol(c.time_no_diff, 0);
      c.time.compress(e, 0, diff, 0);
      s.diffs[s.last] = diff;
      s.extreme[s.last] = 0;
    } else if (const unsigned i = other_sequence(); i != 0) {
      e.encode_symbol(c.time_no_diff, i + 1);
      s.last = (s.last + i) & 3;
      encode_gps_time(c, time_bits);
      return;
    } else {
      send_full(c.time_no_diff, 1);
    }
  } else if (fits_i32(diff64)) {
    const std::int32_t last_diff = s.diffs[s.last];
    const std::int32_t multi = time_multiple(diff, last_diff);
    auto extreme = [&]() {
      if (++s.extreme[s.last] > 3) {
        s.diffs[s.last] = diff;
        s.extreme[s.last] = 0;
      }
    };
    if (multi == 1) {
      e.encode_symbol(c.time_multi, 1);
      c.time.compress(e, last_diff, diff, 1);
      s.extreme[s.last] = 0;
    } else if (multi > 0) {
      if (multi < kTimeMulti) {
        e.encode_symbol(c.time_multi, static_cast<std::uint32_t>(multi));
        c.time.compress(e, wrap_mul(multi, last_diff), diff, multi < 10 ? 2 : 3);
      } else {
        e.encode_symbol(c.time_multi, kTimeMulti);
        c.time.compress(e, wrap_mul(kTimeMulti, last_diff), diff, 4);
        extreme();
      }
    } else if (multi < 0) {
      if (multi > kTimeMultiMinus) {
        e.encode_symbol(c.time_multi, static_cast<std::uint32_t>(kTimeMulti - multi));
        c.time.compress(e, wrap_mul(multi, last_diff), diff, 5);
      } else {
        e.encode_symbol(c.time_multi, kTimeMulti - kTimeMultiMinus);
        c.time.compress(e, wrap_mul(kTimeMultiMinus, last_diff), diff, 6);
        extreme();
      }
    } else {
      e.encode_symbol(c.time_multi, 0);
      c.time.compress(e, 0, diff, 7);
      extreme();
    }
  } else if (const unsigned i = other_sequence(); i != 0) {
    e.encode_symbol(c.time_multi, static_cast<std::uint32_t>(kTimeMultiCodeFull) + i);
    s.last = (s.last + i) & 3;
    encode_gps_time(c, time_bits);
    return;
  } else {
    send_full(c.time_multi, kTimeMultiCodeFull);
  }
  s.times[s.last] = t;
}

void Point14Encoder::done() {
  for (std::size_t k = 0; k < kPoint14Layers; ++k) {
    if (k <= kZ || changed_[k]) enc_[k].done();
  }
}

std::array<std::uint32_t, kPoint14Layers> Point14Encoder::layer_sizes() const {
  std::array<std::uint32_t, kPoint14Layers> sizes{};
  for (std::size_t k = 0; k < kPoint14Layers; ++k) {
    sizes[k] = (k <= kZ || changed_[k]) ? static_cast<std::uint32_t>(enc_[k].bytes().size()) : 0;
  }
  return sizes;
}

std::span<const std::uint8_t> Point14Encoder::layer(std::size_t k) const {
  if (k > kZ && !changed_[k]) return {};
  return enc_[k].bytes();
}

// ---------------------------------------------------------------------------------
// Decoder

struct Point14Decoder::Context : ContextT<IntegerDecompressor> {};

Point14Decoder::Point14Decoder(unsigned version) : version_(version) {}
Point14Decoder::~Point14Decoder() = default;

void Point14Decoder::init(const std::uint8_t* record, unsigned& context) {
  for (auto& c : contexts_) c.reset();
  const Point14 p = Point14::unpack(record);
  current_ = p.scanner_channel;
  context = current_;
  contexts_[current_] = std::make_unique<Context>();
  contexts_[current_]->start_from(p);
}

void Point14Decoder::start_layers(const std::array<std::span<const std::uint8_t>, kPoint14Layers>& layers) {
  for (std::size_t k = 0; k < kPoint14Layers; ++k) {
    present_[k] = !layers[k].empty();
    if (present_[k] || k == kXY) dec_[k].start(layers[k]);
  }
}

std::size_t Point14Decoder::overrun() const {
  std::size_t total = 0;
  for (std::size_t k = 0; k < kPoint14Layers; ++k) {
    if (present_[k] || k == kXY) total += dec_[k].overrun();
  }
  return total;
}

void Point14Decoder::decode(std::uint8_t* record, unsigned& context) {
  ArithmeticDecoder& xy = dec_[kXY];
  const unsigned changed = xy.decode_symbol(contexts_[current_]->changed_values[last_point_return(contexts_[current_]->last)]);
  if (changed & (1u << 6)) {
    const unsigned diff = xy.decode_symbol(contexts_[current_]->scanner_channel);
    const unsigned channel = (current_ + diff + 1) & 3;
    if (!contexts_[channel]) {
      contexts_[channel] = std::make_unique<Context>();
      contexts_[channel]->start_from(contexts_[current_]->last);
    }
    current_ = channel;
    if (version_ == 3) context = current_;
    contexts_[current_]->last.scanner_channel = static_cast<std::uint8_t>(channel);
  }
  if (version_ != 3) context = current_;
  Context& c = *contexts_[current_];
  Point14& p = c.last;

  const bool source_changed = changed & (1u << 5);
  const bool time_changed = changed & (1u << 4);
  const bool angle_changed = changed & (1u << 3);
  const unsigned last_n = p.number_of_returns, last_r = p.return_number;
  const unsigned n = (changed & (1u << 2)) ? xy.decode_symbol(lazy(c.number_of_returns[last_n], 16, true)) : last_n;
  unsigned r;
  switch (changed & 3) {
    case 0: r = last_r; break;
    case 1: r = (last_r + 1) & 15; break;
    case 2: r = (last_r + 15) & 15; break;
    default:
      r = time_changed ? xy.decode_symbol(lazy(c.return_number[last_r], 16, true))
                       : (last_r + xy.decode_symbol(c.return_number_gps_same) + 2) & 15;
  }
  p.number_of_returns = static_cast<std::uint8_t>(n);
  p.return_number = static_cast<std::uint8_t>(r);

  const unsigned m = kReturnMap6[n][r];
  const unsigned l = return_level(n, r);
  const unsigned cpr = (r == 1 ? 2u : 0u) + (r >= n ? 1u : 0u);
  const unsigned idx = (m << 1) | (time_changed ? 1u : 0u);
  const std::uint32_t single = n == 1 ? 1u : 0u;

  std::int32_t d = c.dx.decompress(xy, c.median_dx[idx].get(), single);
  p.x = static_cast<std::int32_t>(static_cast<std::uint32_t>(p.x) + static_cast<std::uint32_t>(d));
  c.median_dx[idx].add(d);
  const std::uint32_t kx = c.dx.k();
  d = c.dy.decompress(xy, c.median_dy[idx].get(), single + (kx < 20 ? kx & ~1u : 20u));
  p.y = static_cast<std::int32_t>(static_cast<std::uint32_t>(p.y) + static_cast<std::uint32_t>(d));
  c.median_dy[idx].add(d);

  if (present_[kZ]) {
    const std::uint32_t kxy = (c.dx.k() + c.dy.k()) / 2;
    p.z = c.z.decompress(dec_[kZ], c.last_z[l], single + (kxy < 18 ? kxy & ~1u : 18u));
    c.last_z[l] = p.z;
  }
  if (present_[kClass]) {
    p.classification = static_cast<std::uint8_t>(dec_[kClass].decode_symbol(
        lazy(c.classification[((p.classification & 0x1Fu) << 1) + (cpr == 3 ? 1u : 0u)], 256, true)));
  }
  if (present_[kFlags]) {
    const unsigned last_flags = p.classification_flags | (p.scan_direction << 4) | (p.edge_of_flight_line << 5);
    const unsigned flags = dec_[kFlags].decode_symbol(lazy(c.flags[last_flags], 64, true));
    p.classification_flags = flags & 0x0F;
    p.scan_direction = (flags >> 4) & 1;
    p.edge_of_flight_line = (flags >> 5) & 1;
  }
  if (present_[kIntensity]) {
    const unsigned ii = (cpr << 1) | (time_changed ? 1u : 0u);
    p.intensity = static_cast<std::uint16_t>(c.intensity.decompress(dec_[kIntensity], c.last_intensity[ii], cpr));
    c.last_intensity[ii] = p.intensity;
  }
  if (present_[kScanAngle] && angle_changed) {
    p.scan_angle = static_cast<std::int16_t>(c.scan_angle.decompress(dec_[kScanAngle], p.scan_angle, time_changed ? 1u : 0u));
  }
  if (present_[kUserData]) {
    p.user_data = static_cast<std::uint8_t>(dec_[kUserData].decode_symbol(lazy(c.user_data[p.user_data / 4], 256, true)));
  }
  if (present_[kSource] && source_changed) {
    p.point_source_id = static_cast<std::uint16_t>(c.source.decompress(dec_[kSource], p.point_source_id, 0));
  }
  if (present_[kTime] && time_changed) {
    decode_gps_time(c);
    p.gps_time_bits = static_cast<std::uint64_t>(c.seq.times[c.seq.last]);
  }
  p.gps_time_changed = time_changed;
  p.pack(record);
}

void Point14Decoder::decode_gps_time(Context& c) {
  TimeSequences& s = c.seq;
  ArithmeticDecoder& d = dec_[kTime];
  auto read_full = [&]() {
    s.next = (s.next + 1) & 3;
    const std::int32_t high = c.time.decompress(d, static_cast<std::int32_t>(s.times[s.last] >> 32), 8);
    s.times[s.next] = static_cast<std::int64_t>((static_cast<std::uint64_t>(static_cast<std::uint32_t>(high)) << 32) |
                                                d.read_int());
    s.last = s.next;
    s.diffs[s.last] = 0;
    s.extreme[s.last] = 0;
  };
  auto add = [&](std::int32_t diff) {
    s.times[s.last] = static_cast<std::int64_t>(static_cast<std::uint64_t>(s.times[s.last]) +
                                                static_cast<std::uint64_t>(static_cast<std::int64_t>(diff)));
  };
  // A corrupt stream could switch sequences forever; a valid one switches once.
  for (int hops = 0; hops < 8; ++hops) {
    if (s.diffs[s.last] == 0) {
      const std::uint32_t multi = d.decode_symbol(c.time_no_diff);
      if (multi == 0) {
        s.diffs[s.last] = c.time.decompress(d, 0, 0);
        add(s.diffs[s.last]);
        s.extreme[s.last] = 0;
      } else if (multi == 1) {
        read_full();
      } else {
        s.last = (s.last + multi - 1) & 3;
        continue;
      }
      return;
    }
    const auto multi = static_cast<std::int32_t>(d.decode_symbol(c.time_multi));
    const std::int32_t last_diff = s.diffs[s.last];
    auto extreme = [&](std::int32_t diff) {
      if (++s.extreme[s.last] > 3) {
        s.diffs[s.last] = diff;
        s.extreme[s.last] = 0;
      }
    };
    if (multi == 1) {
      add(c.time.decompress(d, last_diff, 1));
      s.extreme[s.last] = 0;
    } else if (multi < kTimeMultiCodeFull) {
      std::int32_t diff;
      if (multi == 0) {
        diff = c.time.decompress(d, 0, 7);
        extreme(diff);
      } else if (multi < kTimeMulti) {
        diff = c.time.decompress(d, wrap_mul(multi, last_diff), multi < 10 ? 2 : 3);
      } else if (multi == kTimeMulti) {
        diff = c.time.decompress(d, wrap_mul(kTimeMulti, last_diff), 4);
        extreme(diff);
      } else {
        const std::int32_t neg = kTimeMulti - multi;
        if (neg > kTimeMultiMinus) {
          diff = c.time.decompress(d, wrap_mul(neg, last_diff), 5);
        } else {
          diff = c.time.decompress(d, wrap_mul(kTimeMultiMinus, last_diff), 6);
          extreme(diff);
        }
      }
      add(diff);
    } else if (multi == kTimeMultiCodeFull) {
      read_full();
    } else {
      s.last = (s.last + static_cast<unsigned>(multi - kTimeMultiCodeFull)) & 3;
      continue;
    }
    return;
  }
}

}  // namespace tmls::laz

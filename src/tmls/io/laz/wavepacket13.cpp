// LASzip WAVEPACKET13 v1 (wavepacket13.hpp). Offsets wrap modulo 2^64 as the format
// computes them in unsigned 64-bit arithmetic.
#include "tmls/io/laz/wavepacket13.hpp"

#include <cstring>
#include <optional>

#include "tmls/io/laz/integer_compressor.hpp"
#include "tmls/io/laz/wrapping_integers.hpp"

namespace tmls::laz {
namespace {

// The 28 bytes after the descriptor index.
struct WavePacket {
  std::uint64_t offset = 0;
  std::uint32_t packet_size = 0;
  std::int32_t return_point = 0, x = 0, y = 0, z = 0;  // the floats' bits

  static WavePacket unpack(const std::uint8_t* b) {
    WavePacket w;
    std::memcpy(&w.offset, b + 0, 8);
    std::memcpy(&w.packet_size, b + 8, 4);
    std::memcpy(&w.return_point, b + 12, 4);
    std::memcpy(&w.x, b + 16, 4);
    std::memcpy(&w.y, b + 20, 4);
    std::memcpy(&w.z, b + 24, 4);
    return w;
  }
  void pack(std::uint8_t* b) const {
    std::memcpy(b + 0, &offset, 8);
    std::memcpy(b + 8, &packet_size, 4);
    std::memcpy(b + 12, &return_point, 4);
    std::memcpy(b + 16, &x, 4);
    std::memcpy(b + 20, &y, 4);
    std::memcpy(b + 24, &z, 4);
  }
};

// How the offset follows the last point's (the symbol of the offset models).
enum OffsetCode : std::uint32_t { kSameOffset = 0, kAfterLastPacket = 1, kOffsetDiff32 = 2, kOffsetWhole = 3 };

template <typename Ic>
struct WaveModels {
  static constexpr bool kDecoder = std::is_same_v<Ic, IntegerDecompressor>;
  SymbolModel packet_index{256, kDecoder};
  std::array<SymbolModel, 4> offset_code{SymbolModel(4, kDecoder), SymbolModel(4, kDecoder), SymbolModel(4, kDecoder),
                                         SymbolModel(4, kDecoder)};
  Ic offset_diff{32}, packet_size{32}, return_point{32}, xyz{32, 3};
  WavePacket last;
  std::uint32_t last_code = kSameOffset;
  std::int32_t last_diff = 0;
};

}  // namespace

struct Wavepacket13Encoder::State : WaveModels<IntegerCompressor> {};
struct Wavepacket13Decoder::State : WaveModels<IntegerDecompressor> {};

Wavepacket13Encoder::Wavepacket13Encoder() = default;
Wavepacket13Encoder::~Wavepacket13Encoder() = default;
Wavepacket13Decoder::Wavepacket13Decoder() = default;
Wavepacket13Decoder::~Wavepacket13Decoder() = default;

void Wavepacket13Encoder::init(const std::uint8_t* item) {
  state_ = std::make_unique<State>();
  state_->last = WavePacket::unpack(item + 1);
}

void Wavepacket13Encoder::encode(ArithmeticEncoder& enc, const std::uint8_t* item) {
  State& s = *state_;
  enc.encode_symbol(s.packet_index, item[0]);
  const WavePacket w = WavePacket::unpack(item + 1);
  const auto diff64 = static_cast<std::int64_t>(w.offset - s.last.offset);
  const auto diff = static_cast<std::int32_t>(diff64);
  std::uint32_t code;
  if (!fits_i32(diff64)) code = kOffsetWhole;
  else if (diff == 0) code = kSameOffset;
  else if (diff == static_cast<std::int32_t>(s.last.packet_size)) code = kAfterLastPacket;
  else code = kOffsetDiff32;
  enc.encode_symbol(s.offset_code[s.last_code], code);
  s.last_code = code;
  if (code == kOffsetDiff32) {
    s.offset_diff.compress(enc, s.last_diff, diff);
    s.last_diff = diff;
  } else if (code == kOffsetWhole) {
    enc.write_int(static_cast<std::uint32_t>(w.offset));
    enc.write_int(static_cast<std::uint32_t>(w.offset >> 32));
  }
  s.packet_size.compress(enc, static_cast<std::int32_t>(s.last.packet_size), static_cast<std::int32_t>(w.packet_size));
  s.return_point.compress(enc, s.last.return_point, w.return_point);
  s.xyz.compress(enc, s.last.x, w.x, 0);
  s.xyz.compress(enc, s.last.y, w.y, 1);
  s.xyz.compress(enc, s.last.z, w.z, 2);
  s.last = w;
}

void Wavepacket13Decoder::init(const std::uint8_t* item) {
  state_ = std::make_unique<State>();
  state_->last = WavePacket::unpack(item + 1);
}

void Wavepacket13Decoder::decode(ArithmeticDecoder& dec, std::uint8_t* item) {
  State& s = *state_;
  item[0] = static_cast<std::uint8_t>(dec.decode_symbol(s.packet_index));
  WavePacket w;
  s.last_code = dec.decode_symbol(s.offset_code[s.last_code]);
  switch (s.last_code) {
    case kSameOffset: w.offset = s.last.offset; break;
    case kAfterLastPacket: w.offset = s.last.offset + s.last.packet_size; break;
    case kOffsetDiff32:
      s.last_diff = s.offset_diff.decompress(dec, s.last_diff);
      w.offset = s.last.offset + static_cast<std::uint64_t>(static_cast<std::int64_t>(s.last_diff));
      break;
    default: {
      const std::uint64_t low = dec.read_int();
      w.offset = (static_cast<std::uint64_t>(dec.read_int()) << 32) | low;
    }
  }
  w.packet_size = static_cast<std::uint32_t>(s.packet_size.decompress(dec, static_cast<std::int32_t>(s.last.packet_size)));
  w.return_point = s.return_point.decompress(dec, s.last.return_point);
  w.x = s.xyz.decompress(dec, s.last.x, 0);
  w.y = s.xyz.decompress(dec, s.last.y, 1);
  w.z = s.xyz.decompress(dec, s.last.z, 2);
  w.pack(item + 1);
  s.last = w;
}

}  // namespace tmls::laz

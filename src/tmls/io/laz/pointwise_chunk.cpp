// LASzip point-wise chunks (pointwise_chunk.hpp). The RGB12 and BYTE items of version
// 2, a few lines each on top of rgb_coder.hpp and the symbol model, are coded here.
#include "tmls/io/laz/pointwise_chunk.hpp"

#include <fmt/format.h>

#include <cstring>
#include <optional>
#include <stdexcept>

#include "tmls/io/laz/gpstime11.hpp"
#include "tmls/io/laz/items_v1.hpp"
#include "tmls/io/laz/point10.hpp"
#include "tmls/io/laz/rgb_coder.hpp"
#include "tmls/io/laz/wavepacket13.hpp"

namespace tmls::laz {
namespace {

// Where the items lie in a record; checked against the order LASzip writes them in.
struct PointWiseLayout {
  std::size_t record_length = 0;
  bool gps_time = false, rgb = false, wave = false;
  // Version 1 (LASzip 1.x, items_v1.hpp) rather than 2, per item.
  bool point_v1 = false, gps_time_v1 = false, rgb_v1 = false, bytes_v1 = false;
  std::size_t gps_time_at = 0, rgb_at = 0, wave_at = 0, bytes_at = 0, byte_count = 0;
};

PointWiseLayout layout_of(const LaszipVlr& vlr) {
  PointWiseLayout out;
  int stage = 0;  // 0 nothing yet, 1 POINT10, 2 GPSTIME11, 3 RGB12, 4 WAVEPACKET13, 5 BYTE
  auto need = [](bool ok, const LaszipItem& item, const char* what) {
    if (!ok) throw std::invalid_argument(fmt::format("{} of {} bytes {}", item_name(item.type), item.size, what));
  };
  for (const LaszipItem& item : vlr.items) {
    // LASzip has only version 1 of WAVEPACKET13; of the others, version 2 since
    // LASzip 2 and version 1 before.
    const bool wave = item.type == ItemType::kWavepacket13;
    if (wave ? item.version != 1 : (item.version != 1 && item.version != 2)) {
      throw std::invalid_argument(fmt::format("{} version {} in a point-wise chunk (TMLS reads version {})",
                                              item_name(item.type), item.version, wave ? "1" : "1 or 2"));
    }
    const bool v1 = item.version == 1;
    switch (item.type) {
      case ItemType::kPoint10:
        need(stage == 0 && item.size == kPoint10Size, item, "must be the first item, of 20 bytes");
        out.point_v1 = v1;
        stage = 1;
        break;
      case ItemType::kGpsTime11:
        need(stage == 1 && item.size == kGpsTime11Size, item, "must follow POINT10, of 8 bytes");
        out.gps_time = true;
        out.gps_time_v1 = v1;
        out.gps_time_at = out.record_length;
        stage = 2;
        break;
      case ItemType::kRgb12:
        need((stage == 1 || stage == 2) && item.size == 6, item, "must follow POINT10 or GPSTIME11, of 6 bytes");
        out.rgb = true;
        out.rgb_v1 = v1;
        out.rgb_at = out.record_length;
        stage = 3;
        break;
      case ItemType::kWavepacket13:
        need(stage == 2 || stage == 3, item, "must follow GPSTIME11 or RGB12");
        need(item.size == kWavepacket13Size, item, "(29 expected)");
        out.wave = true;
        out.wave_at = out.record_length;
        stage = 4;
        break;
      case ItemType::kByte:
        need(stage >= 1 && stage < 5 && item.size > 0, item, "must be the last item, not empty");
        out.bytes_at = out.record_length;
        out.byte_count = item.size;
        out.bytes_v1 = v1;
        stage = 5;
        break;
      default:
        throw std::invalid_argument(fmt::format("{} in a point-wise chunk is not supported", item_name(item.type)));
    }
    out.record_length += item.size;
  }
  if (stage == 0) throw std::invalid_argument("a point-wise chunk without a POINT10 item");
  return out;
}

// RGB12 v2: the colour against the last point's (rgb_coder.hpp).
// BYTE v2: each extra byte as its difference (mod 256) from the last point's, a model
// per byte.
template <bool Decoder>
struct ItemModels {
  std::optional<RgbModels> rgb;
  Rgb last_rgb{};
  std::vector<SymbolModel> bytes;
  std::vector<std::uint8_t> last_bytes;

  void start(const PointWiseLayout& layout, const std::uint8_t* first) {
    if (layout.rgb) {
      rgb.emplace(Decoder);
      last_rgb = unpack_rgb(first + layout.rgb_at);
    }
    bytes.clear();
    bytes.reserve(layout.byte_count);
    for (std::size_t k = 0; k < layout.byte_count; ++k) bytes.emplace_back(256, Decoder);
    last_bytes.assign(first + layout.bytes_at, first + layout.bytes_at + layout.byte_count);
  }
};

// Every item coder of a chunk starts from its first record, raw (the encoder's and the
// decoder's Impl hold the same members).
template <typename Impl>
void init_items(Impl& m, const PointWiseLayout& l, const std::uint8_t* record) {
  if (l.point_v1) m.point_v1.init(record);
  else m.point.init(record);
  if (l.gps_time && l.gps_time_v1) m.time_v1.init(record + l.gps_time_at);
  else if (l.gps_time) m.time.init(record + l.gps_time_at);
  if (l.rgb_v1) m.rgb_v1.init(record + l.rgb_at);
  if (l.wave) m.wave.init(record + l.wave_at);
  if (l.bytes_v1) m.bytes_v1.init(record + l.bytes_at, l.byte_count);
  m.items.start(l, record);
}

}  // namespace

// ---------------------------------------------------------------------------------

struct PointWiseChunkEncoder::Impl {
  PointWiseLayout layout;
  Point10Encoder point;
  GpsTime11Encoder time;
  Wavepacket13Encoder wave;
  ItemModels<false> items;
  Point10V1Encoder point_v1;
  GpsTime11V1Encoder time_v1;
  Rgb12V1Encoder rgb_v1;
  BytesV1Encoder bytes_v1;
  ArithmeticEncoder enc;
  std::vector<std::uint8_t> first;
};

PointWiseChunkEncoder::PointWiseChunkEncoder(const LaszipVlr& vlr) : impl_(std::make_unique<Impl>()) {
  impl_->layout = layout_of(vlr);
}
PointWiseChunkEncoder::~PointWiseChunkEncoder() = default;

void PointWiseChunkEncoder::add(const std::uint8_t* record) {
  Impl& m = *impl_;
  const PointWiseLayout& l = m.layout;
  if (count_ == 0) {
    m.first.assign(record, record + l.record_length);
    m.enc.reset();
    init_items(m, l, record);
  } else {
    if (l.point_v1) m.point_v1.encode(m.enc, record);
    else m.point.encode(m.enc, record);
    if (l.gps_time && l.gps_time_v1) m.time_v1.encode(m.enc, record + l.gps_time_at);
    else if (l.gps_time) m.time.encode(m.enc, record + l.gps_time_at);
    if (l.rgb && l.rgb_v1) {
      m.rgb_v1.encode(m.enc, record + l.rgb_at);
    } else if (l.rgb) {
      const Rgb rgb = unpack_rgb(record + l.rgb_at);
      encode_rgb(m.enc, *m.items.rgb, m.items.last_rgb, rgb);
      m.items.last_rgb = rgb;
    }
    if (l.wave) m.wave.encode(m.enc, record + l.wave_at);
    const std::uint8_t* bytes = record + l.bytes_at;
    if (l.bytes_v1) {
      m.bytes_v1.encode(m.enc, bytes);
    } else {
      for (std::size_t k = 0; k < l.byte_count; ++k) {
        m.enc.encode_symbol(m.items.bytes[k], static_cast<std::uint8_t>(bytes[k] - m.items.last_bytes[k]));
        m.items.last_bytes[k] = bytes[k];
      }
    }
  }
  ++count_;
}

void PointWiseChunkEncoder::add_records(const std::uint8_t* records, std::size_t n) {
  const std::size_t rl = impl_->layout.record_length;
  for (std::size_t i = 0; i < n; ++i) add(records + i * rl);
}

void PointWiseChunkEncoder::finish(std::vector<std::uint8_t>& out) {
  if (count_ == 0) return;
  Impl& m = *impl_;
  m.enc.done();
  out.insert(out.end(), m.first.begin(), m.first.end());
  out.insert(out.end(), m.enc.bytes().begin(), m.enc.bytes().end());
  count_ = 0;
}

// ---------------------------------------------------------------------------------

struct PointWiseChunkDecoder::Impl {
  PointWiseLayout layout;
  Point10Decoder point;
  GpsTime11Decoder time;
  Wavepacket13Decoder wave;
  ItemModels<true> items;
  Point10V1Decoder point_v1;
  GpsTime11V1Decoder time_v1;
  Rgb12V1Decoder rgb_v1;
  BytesV1Decoder bytes_v1;
  ArithmeticDecoder dec;
  std::span<const std::uint8_t> chunk;
  bool first = true;
  std::uint64_t remaining = 0;
};

PointWiseChunkDecoder::PointWiseChunkDecoder(const LaszipVlr& vlr) : impl_(std::make_unique<Impl>()) {
  impl_->layout = layout_of(vlr);
}
PointWiseChunkDecoder::~PointWiseChunkDecoder() = default;

void PointWiseChunkDecoder::start(std::span<const std::uint8_t> chunk, std::uint64_t points) {
  Impl& m = *impl_;
  m.chunk = chunk;
  m.first = true;
  m.remaining = points;
  if (points == 0) return;
  if (chunk.size() < m.layout.record_length) {
    throw std::invalid_argument(
        fmt::format("{} bytes, fewer than its first point needs ({})", chunk.size(), m.layout.record_length));
  }
}

void PointWiseChunkDecoder::next(std::uint8_t* record) {
  Impl& m = *impl_;
  const PointWiseLayout& l = m.layout;
  if (m.remaining == 0) throw std::logic_error("PointWiseChunkDecoder::next past the chunk");
  --m.remaining;
  if (m.first) {
    std::memcpy(record, m.chunk.data(), l.record_length);
    init_items(m, l, record);
    m.dec.start(m.chunk.subspan(l.record_length));
    m.first = false;
    return;
  }
  if (l.point_v1) m.point_v1.decode(m.dec, record);
  else m.point.decode(m.dec, record);
  if (l.gps_time && l.gps_time_v1) m.time_v1.decode(m.dec, record + l.gps_time_at);
  else if (l.gps_time) m.time.decode(m.dec, record + l.gps_time_at);
  if (l.rgb && l.rgb_v1) {
    m.rgb_v1.decode(m.dec, record + l.rgb_at);
  } else if (l.rgb) {
    m.items.last_rgb = decode_rgb(m.dec, *m.items.rgb, m.items.last_rgb);
    pack_rgb(m.items.last_rgb, record + l.rgb_at);
  }
  if (l.wave) m.wave.decode(m.dec, record + l.wave_at);
  std::uint8_t* bytes = record + l.bytes_at;
  if (l.bytes_v1) {
    m.bytes_v1.decode(m.dec, bytes);
    return;
  }
  for (std::size_t k = 0; k < l.byte_count; ++k) {
    m.items.last_bytes[k] = static_cast<std::uint8_t>(m.items.last_bytes[k] + m.dec.decode_symbol(m.items.bytes[k]));
    bytes[k] = m.items.last_bytes[k];
  }
}

void PointWiseChunkDecoder::check_end() const {
  const Impl& m = *impl_;
  // An intact stream is used up exactly (arithmetic_decoder.hpp: unread), as LASzip
  // checks that a chunk ends where the next begins.
  if (m.first) return;  // no record decoded: nothing to check
  if (m.dec.overrun() > 0) {
    throw std::invalid_argument(fmt::format("decoding its points ran {} bytes past its end", m.dec.overrun()));
  }
  if (m.dec.unread() > 0) {
    throw std::invalid_argument(fmt::format("its last point decoded {} bytes before its end", m.dec.unread()));
  }
}

}  // namespace tmls::laz

// LASzip layered chunks (layered_chunk.hpp).
#include "tmls/io/laz/layered_chunk.hpp"

#include <fmt/format.h>

#include <cstring>
#include <optional>
#include <stdexcept>

#include "tmls/io/laz/byte14.hpp"
#include "tmls/io/laz/point14.hpp"
#include "tmls/io/laz/rgb14.hpp"

namespace tmls::laz {
namespace {

void put_u32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  std::uint8_t b[4];
  std::memcpy(b, &v, 4);
  out.insert(out.end(), b, b + 4);
}

}  // namespace

// ---------------------------------------------------------------------------------

// The records are kept as they come until finish(): a chunk whose points all have one
// scanner channel (a single scanner's) is coded layer by layer from them
// (Point14Encoder::encode_single_channel), others point by point.
struct LayeredChunkEncoder::Impl {
  std::size_t extra;
  std::size_t record_length;
  Point14Encoder point;
  Byte14Encoder bytes;
  std::vector<std::uint8_t> records;  // count_ records, back to back
  explicit Impl(std::size_t e) : extra(e), record_length(kPoint14Size + e), bytes(e) {}
};

LayeredChunkEncoder::LayeredChunkEncoder(std::size_t extra_bytes) : impl_(std::make_unique<Impl>(extra_bytes)) {}
LayeredChunkEncoder::~LayeredChunkEncoder() = default;

void LayeredChunkEncoder::add(const std::uint8_t* record) { add_records(record, 1); }

void LayeredChunkEncoder::add_records(const std::uint8_t* records, std::size_t n) {
  Impl& m = *impl_;
  if (count_ == 0) m.records.clear();
  m.records.insert(m.records.end(), records, records + n * m.record_length);
  count_ += static_cast<std::uint32_t>(n);
}

void LayeredChunkEncoder::finish(std::vector<std::uint8_t>& out) {
  if (count_ == 0) return;
  Impl& m = *impl_;
  const std::size_t extra = m.extra, rl = m.record_length;
  const std::uint8_t* const records = m.records.data();
  // The scanner channel is bits 4 and 5 of byte 15.
  bool one_channel = true;
  for (std::size_t i = 1; i < count_; ++i) one_channel &= ((records[i * rl + 15] ^ records[15]) & 0x30u) == 0;
  // The context the items pass on: the first point's channel, then 0 for each point
  // unless its channel changed there (LASzip's, which the format's bytes depend on).
  unsigned first_context = 0;
  m.point.init(Point14::unpack(records), first_context);
  if (extra > 0) m.bytes.init(records + kPoint14Size, first_context);
  if (one_channel) {
    m.point.encode_single_channel(records, count_, rl);
    if (extra > 0) m.bytes.encode_points(records + rl + kPoint14Size, count_ - 1, rl);
  } else {
    for (std::size_t i = 1; i < count_; ++i) {
      unsigned context = 0;
      m.point.encode(Point14::unpack(records + i * rl), context);
      if (extra > 0) m.bytes.encode(records + i * rl + kPoint14Size, context);
    }
  }
  out.insert(out.end(), records, records + rl);
  put_u32(out, count_);
  m.point.done();
  if (extra > 0) m.bytes.done();
  for (std::uint32_t s : m.point.layer_sizes()) put_u32(out, s);
  for (std::size_t k = 0; k < extra; ++k) put_u32(out, m.bytes.layer_size(k));
  for (std::size_t k = 0; k < kPoint14Layers; ++k) {
    const auto layer = m.point.layer(k);
    out.insert(out.end(), layer.begin(), layer.end());
  }
  for (std::size_t k = 0; k < extra; ++k) {
    const auto layer = m.bytes.layer(k);
    out.insert(out.end(), layer.begin(), layer.end());
  }
  count_ = 0;
}

// ---------------------------------------------------------------------------------

struct LayeredChunkDecoder::Impl {
  std::size_t record_length = 0;
  unsigned version = 3;
  std::optional<Point14Decoder> point;
  std::optional<Rgb14Decoder> rgb;
  bool nir = false;
  std::optional<Byte14Decoder> bytes;
  std::size_t rgb_at = 0, bytes_at = 0;
  std::span<const std::uint8_t> chunk;
  bool first = true;
  std::uint64_t remaining = 0;
};

LayeredChunkDecoder::LayeredChunkDecoder(const LaszipVlr& vlr) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  std::size_t at = 0;
  for (std::size_t k = 0; k < vlr.items.size(); ++k) {
    const LaszipItem& item = vlr.items[k];
    if (item.version != 3 && item.version != 4) {
      throw std::invalid_argument(fmt::format("{} version {} in a layered chunk (3 or 4 expected)", item_name(item.type), item.version));
    }
    const bool first_item = k == 0;
    switch (item.type) {
      case ItemType::kPoint14:
        if (!first_item || item.size != kPoint14Size) throw std::invalid_argument("POINT14 must be the first item, of 30 bytes");
        m.point.emplace(item.version);
        m.version = item.version;
        break;
      case ItemType::kRgb14:
      case ItemType::kRgbNir14:
        if (first_item || m.rgb || m.bytes || item.size != (item.type == ItemType::kRgb14 ? 6 : 8)) {
          throw std::invalid_argument(fmt::format("{} out of place or of size {}", item_name(item.type), item.size));
        }
        m.nir = item.type == ItemType::kRgbNir14;
        m.rgb.emplace(m.nir, item.version);
        m.rgb_at = at;
        break;
      case ItemType::kByte14:
        if (first_item || m.bytes || item.size == 0) throw std::invalid_argument("BYTE14 out of place or empty");
        m.bytes.emplace(item.size, item.version);
        m.bytes_at = at;
        break;
      default:
        throw std::invalid_argument(fmt::format("{} in a layered chunk is not supported", item_name(item.type)));
    }
    at += item.size;
  }
  if (!m.point) throw std::invalid_argument("a layered chunk without a POINT14 item");
  m.record_length = at;
}

LayeredChunkDecoder::~LayeredChunkDecoder() = default;

void LayeredChunkDecoder::start(std::span<const std::uint8_t> chunk, std::uint64_t points) {
  Impl& m = *impl_;
  m.chunk = chunk;
  m.first = true;
  m.remaining = points;
  if (points == 0) return;
  const std::size_t layers = kPoint14Layers + (m.rgb ? (m.nir ? 2 : 1) : 0) + (m.bytes ? m.bytes->count() : 0);
  const std::size_t head = m.record_length + 4 + 4 * layers;
  if (chunk.size() < head) {
    throw std::invalid_argument(fmt::format("{} bytes, fewer than its first point and layer sizes need ({})", chunk.size(), head));
  }
  std::uint32_t count;
  std::memcpy(&count, chunk.data() + m.record_length, 4);
  if (count != points) {
    throw std::invalid_argument(fmt::format("it says {} points, the chunk table and header {}", count, points));
  }
  std::vector<std::uint32_t> sizes(layers);
  std::memcpy(sizes.data(), chunk.data() + m.record_length + 4, 4 * layers);
  std::uint64_t total = head;
  for (std::uint32_t s : sizes) total += s;
  if (total != chunk.size()) {
    throw std::invalid_argument(fmt::format("its layers end at byte {}, the chunk has {}", total, chunk.size()));
  }
  std::size_t at = head, k = 0;
  auto take = [&]() {
    auto s = chunk.subspan(at, sizes[k]);
    at += sizes[k++];
    return s;
  };
  std::array<std::span<const std::uint8_t>, kPoint14Layers> point_layers;
  for (auto& s : point_layers) s = take();
  if (point_layers[0].empty()) throw std::invalid_argument("its X/Y layer is empty");
  m.point->start_layers(point_layers);
  if (m.rgb) {
    std::array<std::span<const std::uint8_t>, 2> rgb_layers;
    rgb_layers[0] = take();
    if (m.nir) rgb_layers[1] = take();
    m.rgb->start_layers(rgb_layers);
  }
  if (m.bytes) {
    std::vector<std::span<const std::uint8_t>> byte_layers(m.bytes->count());
    for (auto& s : byte_layers) s = take();
    m.bytes->start_layers(byte_layers);
  }
}

void LayeredChunkDecoder::next(std::uint8_t* record) {
  Impl& m = *impl_;
  if (m.remaining == 0) throw std::logic_error("LayeredChunkDecoder::next past the chunk");
  unsigned context = 0;
  if (m.first) {
    std::memcpy(record, m.chunk.data(), m.record_length);
    m.point->init(record, context);
    if (m.rgb) m.rgb->init(record + m.rgb_at, context);
    if (m.bytes) m.bytes->init(record + m.bytes_at, context);
    m.first = false;
  } else {
    m.point->decode(record, context);
    if (m.rgb) m.rgb->decode(record + m.rgb_at, context);
    if (m.bytes) m.bytes->decode(record + m.bytes_at, context);
  }
  --m.remaining;
}

void LayeredChunkDecoder::check_end() const {
  const Impl& m = *impl_;
  std::size_t over = m.point->overrun();
  if (m.rgb) over += m.rgb->overrun();
  if (m.bytes) over += m.bytes->overrun();
  if (over > 0) throw std::invalid_argument(fmt::format("its layers are damaged (decoding ran {} bytes past them)", over));
}

}  // namespace tmls::laz

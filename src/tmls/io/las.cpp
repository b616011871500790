// ASPRS LAS 1.4 R15 (docs/formats.md). Little-endian on disk; every field is copied
// with memcpy (records are packed, fields unaligned), so this builds clean under UBSan.
#include "tmls/io/las.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <tuple>

#include <unistd.h>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "tmls/core/error.hpp"
#include "tmls/io/atomic_file.hpp"
#include "tmls/io/byte_order.hpp"
#include "tmls/io/las_record.hpp"
#include "tmls/io/laz/laszip_vlr.hpp"
#include "tmls/io/laz/laz_point_reader.hpp"
#include "tmls/io/laz/laz_point_writer.hpp"

namespace tmls {
namespace {

using las_record::kFormat6Length;
using las_record::kScanAngleUnitDeg;
using las_record::round_even;

using bytes::get;
using bytes::put;

// The header's creation day and year (docs/formats.md#las): from SOURCE_DATE_EPOCH
// (seconds since 1970, the reproducible-builds convention) when it is set, else 0 and 0
// ("not given"), so that the same input gives the same bytes on any day.
std::pair<std::uint16_t, std::uint16_t> creation_day_and_year() {
  using namespace std::chrono;
  const char* env = std::getenv("SOURCE_DATE_EPOCH");
  if (!env || !*env) return {0, 0};
  char* end = nullptr;
  const long long seconds = std::strtoll(env, &end, 10);
  if (*end != '\0' || seconds < 0 || seconds > 253402300799LL) return {0, 0};  // not a date before year 10000
  const auto day = floor<days>(sys_seconds{std::chrono::seconds{seconds}});
  const year_month_day ymd{day};
  const auto jan1 = sys_days{ymd.year() / January / 1};
  return {static_cast<std::uint16_t>((day - jan1).count() + 1),
          static_cast<std::uint16_t>(static_cast<int>(ymd.year()))};
}

}  // namespace

// ---------------------------------------------------------------------------------
// Writer

bool LasWriterOptions::is_valid(std::string* error) const {
  auto fail = [&](std::string why) {
    if (error) *error = std::move(why);
    return false;
  };
  for (int k = 0; k < 3; ++k) {
    if (!(scale[k] > 0.0) || !std::isfinite(scale[k])) return fail(fmt::format("scale {} is not positive", scale[k]));
    if (offset_given && !std::isfinite(offset[k])) return fail(fmt::format("offset {} is not finite", offset[k]));
  }
  if (wkt.size() + 1 > 0xFFFF) return fail(fmt::format("WKT of {} bytes does not fit one VLR", wkt.size()));
  return true;
}

struct LasWriter::Impl {
  std::filesystem::path path;
  LasWriterOptions options;
  AtomicFile file;
  bool closed = false;
  std::size_t record_length = kFormat6Length;
  std::uint32_t offset_to_points = 0;
  std::uint32_t vlr_count = 0;
  Vec3 inv_scale;
  bool offset_set = false;
  Vec3 offset = Vec3::Zero();
  std::uint64_t count = 0;
  std::array<std::uint64_t, 15> by_return{};
  std::array<std::int32_t, 3> lo{}, hi{};
  std::vector<std::uint8_t> buffer;
  std::unique_ptr<laz::LazPointWriter> laz_points;  // options.laz

  Impl(const std::filesystem::path& p, LasWriterOptions o) : path(p), options(std::move(o)), file(p) {}

  // The records of `points` (record_length bytes: with the chainage when `Chainage`),
  // packed a buffer at a time and written.
  template <bool Chainage>
  void write_chunks(std::span<const LasPoint> points);
};

template <bool Chainage>
void LasWriter::Impl::write_chunks(std::span<const LasPoint> points) {
  Impl& m = *this;
  constexpr std::size_t rl = kFormat6Length + (Chainage ? sizeof(double) : 0);
  const std::size_t per_chunk = m.buffer.size() / rl;
  const double ox = m.offset.x(), oy = m.offset.y(), oz = m.offset.z();
  const double sx = m.inv_scale.x(), sy = m.inv_scale.y(), sz = m.inv_scale.z();
  constexpr double kMaxInt = 2147483647.0, kMinInt = -2147483648.0;
  constexpr double kMagic = las_record::kRoundMagic;
  constexpr double kInf = std::numeric_limits<double>::infinity();

  for (std::size_t first = 0; first < points.size(); first += per_chunk) {
    const std::size_t n = std::min(per_chunk, points.size() - first);
    std::uint8_t* out = m.buffer.data();
    // Each coordinate as u = M + k, k = round_even((p - offset) / scale) (round_even's
    // first step, exact for |k| < 2^51): k is the low 32 bits of u (two's complement),
    // and the chunk's bounds and range check are of u. `sum` stays finite while every
    // u is within the int32 range (NaN or infinite after a NaN or an infinity).
    double ulo0 = kInf, ulo1 = kInf, ulo2 = kInf, uhi0 = -kInf, uhi1 = -kInf, uhi2 = -kInf;
    double sum = 0.0;
    std::array<std::uint64_t, 15> chunk_by_return{};
    for (std::size_t i = 0; i < n; ++i, out += rl) {
      const LasPoint& p = points[first + i];
      const double ux = (p.x - ox) * sx + kMagic;
      const double uy = (p.y - oy) * sy + kMagic;
      const double uz = (p.z - oz) * sz + kMagic;
      ulo0 = std::min(ux, ulo0), uhi0 = std::max(ux, uhi0);
      ulo1 = std::min(uy, ulo1), uhi1 = std::max(uy, uhi1);
      ulo2 = std::min(uz, ulo2), uhi2 = std::max(uz, uhi2);
      sum += (ux + uy) + uz;
      const auto ix = static_cast<std::int32_t>(std::bit_cast<std::uint64_t>(ux));
      const auto iy = static_cast<std::int32_t>(std::bit_cast<std::uint64_t>(uy));
      const auto iz = static_cast<std::int32_t>(std::bit_cast<std::uint64_t>(uz));
      ++chunk_by_return[las_record::pack_format6<Chainage>(p, ix, iy, iz, out) - 1];
    }
    // Also false for NaN.
    const bool stored = sum - sum == 0.0 && ulo0 - kMagic >= kMinInt && uhi0 - kMagic <= kMaxInt &&
                        ulo1 - kMagic >= kMinInt && uhi1 - kMagic <= kMaxInt && ulo2 - kMagic >= kMinInt &&
                        uhi2 - kMagic <= kMaxInt;
    if (!stored) {
      // The first point that cannot be stored (round_even(v) within int32, not NaN).
      for (std::size_t i = 0; i < n; ++i) {
        const LasPoint& p = points[first + i];
        const double fx = round_even((p.x - ox) * sx);
        const double fy = round_even((p.y - oy) * sy);
        const double fz = round_even((p.z - oz) * sz);
        if (!(fx >= kMinInt && fx <= kMaxInt && fy >= kMinInt && fy <= kMaxInt && fz >= kMinInt && fz <= kMaxInt)) {
          throw InputError(m.path.string(), 0, "",
                           fmt::format("point {} at ({}, {}, {}) cannot be stored: more than 214 km from the "
                                       "offset ({}, {}, {}) at 0.1 mm, or not finite",
                                       m.count + first + i, p.x, p.y, p.z, ox, oy, oz));
        }
      }
    }
    m.lo = {std::min(m.lo[0], static_cast<std::int32_t>(ulo0 - kMagic)),
            std::min(m.lo[1], static_cast<std::int32_t>(ulo1 - kMagic)),
            std::min(m.lo[2], static_cast<std::int32_t>(ulo2 - kMagic))};
    m.hi = {std::max(m.hi[0], static_cast<std::int32_t>(uhi0 - kMagic)),
            std::max(m.hi[1], static_cast<std::int32_t>(uhi1 - kMagic)),
            std::max(m.hi[2], static_cast<std::int32_t>(uhi2 - kMagic))};
    for (std::size_t r = 0; r < m.by_return.size(); ++r) m.by_return[r] += chunk_by_return[r];
    if (m.laz_points) m.laz_points->write(m.buffer.data(), n);
    else m.file.write(m.buffer.data(), n * rl);
  }
}

LasWriter::LasWriter(const std::filesystem::path& path, LasWriterOptions options)
    : impl_(std::make_unique<Impl>(path, std::move(options))) {
  Impl& m = *impl_;
  if (std::string why; !m.options.is_valid(&why)) {
    throw std::invalid_argument(fmt::format("LasWriter {}: {}", path.string(), why));
  }
  m.inv_scale = m.options.scale.cwiseInverse();
  m.offset_set = m.options.offset_given;
  m.offset = m.options.offset;
  m.record_length = kFormat6Length + (m.options.chainage_extra_bytes ? sizeof(double) : 0);
  m.lo.fill(std::numeric_limits<std::int32_t>::max());
  m.hi.fill(std::numeric_limits<std::int32_t>::min());

  // Header placeholder, then the VLRs; close() rewrites the header with the totals.
  std::vector<std::uint8_t> head(las_hdr::kSize14, 0);
  if (!m.options.wkt.empty()) {
    std::vector<std::uint8_t> wkt(m.options.wkt.begin(), m.options.wkt.end());
    wkt.push_back(0);  // R15: null-terminated string
    LasRecord::make(kLasProjectionUserId, kLasWktRecordId, "OGC WKT coordinate system", std::move(wkt)).serialize(head);
    ++m.vlr_count;
  }
  if (m.options.chainage_extra_bytes) {
    LasRecord::make(kLasSpecUserId, kLasExtraBytesRecordId, "Extra Bytes",
                    LasExtraBytesField::descriptor("chainage", las_extra::kDouble, "chainage of the trolley, m"))
        .serialize(head);
    ++m.vlr_count;
  }
  const auto extra_bytes = static_cast<std::uint16_t>(m.record_length - kFormat6Length);
  const laz::LaszipVlr laszip = laz::LaszipVlr::for_format(6, extra_bytes);
  if (m.options.laz) {
    LasRecord::make(laz::kLaszipUserId, laz::kLaszipRecordId, "LASzip layered chunks, TMLS", laszip.serialize())
        .serialize(head);
    ++m.vlr_count;
  }
  m.offset_to_points = static_cast<std::uint32_t>(head.size());
  m.file.write(head.data(), head.size());
  if (m.options.laz) m.laz_points = std::make_unique<laz::LazPointWriter>(m.file, laszip);
  // 16 K records (~600 KB): written in few calls, and small enough to stay in the
  // cache from the encoding to the write(2) copy.
  m.buffer.resize((std::size_t{1} << 14) * m.record_length);
}

LasWriter::~LasWriter() = default;

void LasWriter::write(std::span<const LasPoint> points) {
  Impl& m = *impl_;
  if (m.closed) throw std::logic_error("LasWriter::write after close");
  if (points.empty()) return;
  if (!m.offset_set) {
    // las.hpp: whole kilometres near the first point keep 0.1 mm within +-214 km of it.
    const LasPoint& p = points.front();
    m.offset = Vec3(std::round(p.x / 1000.0) * 1000.0, std::round(p.y / 1000.0) * 1000.0,
                    std::round(p.z / 1000.0) * 1000.0);
    if (!m.offset.allFinite()) m.offset = Vec3::Zero();
    m.offset_set = true;
  }
  if (m.record_length > kFormat6Length) m.write_chunks<true>(points);
  else m.write_chunks<false>(points);
  m.count += points.size();
}

std::uint64_t LasWriter::count() const { return impl_->count; }

void LasWriter::close() {
  Impl& m = *impl_;
  if (m.closed) return;
  if (m.laz_points) m.laz_points->finish();
  LasHeader h;
  h.file_source_id = m.options.file_source_id;
  // R15: the WKT bit must be set for point formats 6-10.
  h.global_encoding = kLasWkt | (m.options.adjusted_standard_gps_time ? kLasAdjustedStandardGpsTime : 0);
  h.system_identifier = m.options.system_identifier;
  h.generating_software = m.options.generating_software;
  std::tie(h.creation_day, h.creation_year) = creation_day_and_year();
  h.offset_to_point_data = m.offset_to_points;
  h.vlr_count = m.vlr_count;
  h.point_format = 6;
  h.compressed = m.laz_points != nullptr;  // format byte bit 7: LASzip point data
  h.point_record_length = static_cast<std::uint16_t>(m.record_length);
  h.point_count = m.count;
  h.points_by_return = m.by_return;
  h.scale = m.options.scale;
  h.offset = m.offset;
  if (m.count > 0) {
    for (int k = 0; k < 3; ++k) {
      h.min[k] = m.lo[k] * m.options.scale[k] + m.offset[k];
      h.max[k] = m.hi[k] * m.options.scale[k] + m.offset[k];
    }
  }
  const std::vector<std::uint8_t> bytes = h.serialize();
  m.file.seek(0);
  m.file.write(bytes.data(), bytes.size());
  m.file.commit();
  m.closed = true;
}

// ---------------------------------------------------------------------------------
// Reader

namespace {

// Decodes records into points: formats 6-10 (Modern: the first 30 bytes of R15 tables
// 13 to 17 are the same) or 0-5 (legacy: the first 20 bytes of tables 7 to 12 are,
// with the GPS time at byte 20 in formats 1, 3, 4 and 5). The legacy 8-bit scan angle
// rank (whole degrees, -90 to 90) and the format 6-10 scan angle (0.006 degree units)
// mean the same angle: 0 at nadir, positive to the right of the direction of travel.
// The points' time bounds are kept beside (LasTimeBounds): one compare each on a time
// already in a register, where a pass of its own would read the points again.
template <bool Modern, bool HasTime, bool HasChainage>
void decode_points(const std::uint8_t* r, std::size_t rl, std::ptrdiff_t chainage_at, const LasHeaderInfo& info,
                   std::span<LasPoint> out, LasTimeBounds& times) {
  double t_min = times.min_s, t_max = times.max_s;
  const double sx = info.scale.x(), sy = info.scale.y(), sz = info.scale.z();
  const double ox = info.offset.x(), oy = info.offset.y(), oz = info.offset.z();
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
#if defined(__SSE2__)
  // X and Y in the two lanes of one register (one conversion, multiply and add for
  // both): the same doubles as one at a time.
  static_assert(offsetof(LasPoint, y) == offsetof(LasPoint, x) + sizeof(double));
  const __m128d s_xy = _mm_set_pd(sy, sx);
  const __m128d o_xy = _mm_set_pd(oy, ox);
#endif
  for (LasPoint& p : out) {
#if defined(__SSE2__)
    const __m128d k_xy = _mm_cvtepi32_pd(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(r)));
    _mm_storeu_pd(&p.x, _mm_add_pd(_mm_mul_pd(k_xy, s_xy), o_xy));
#else
    p.x = get<std::int32_t>(r + 0) * sx + ox;
    p.y = get<std::int32_t>(r + 4) * sy + oy;
#endif
    p.z = get<std::int32_t>(r + 8) * sz + oz;
    p.intensity = get<std::uint16_t>(r + 12);
    if constexpr (Modern) {
      const std::uint8_t returns = r[14];  // read once: the stores below may alias r
      p.return_number = returns & 0x0F;
      p.number_of_returns = returns >> 4;
      // Classification and user data: bytes 16 and 17, side by side in LasPoint too.
      static_assert(offsetof(LasPoint, user_data) == offsetof(LasPoint, classification) + 1);
      std::memcpy(&p.classification, r + 16, 2);
      p.scan_angle_deg = static_cast<float>(get<std::int16_t>(r + 18) * kScanAngleUnitDeg);
      p.point_source_id = get<std::uint16_t>(r + 20);
      const double t = get<double>(r + 22);
      p.gps_time = t;
      // As std::min / std::max: a NaN time leaves the bounds as they are.
      t_min = t < t_min ? t : t_min;
      t_max = t_max < t ? t : t_max;
    } else {
      p.return_number = r[14] & 0x07;
      p.number_of_returns = (r[14] >> 3) & 0x07;
      p.classification = r[15] & 0x1F;
      p.scan_angle_deg = static_cast<float>(static_cast<std::int8_t>(r[16]));
      p.user_data = r[17];
      p.point_source_id = get<std::uint16_t>(r + 18);
      const double t = HasTime ? get<double>(r + 20) : 0.0;
      p.gps_time = t;
      t_min = t < t_min ? t : t_min;
      t_max = t_max < t ? t : t_max;
    }
    p.chainage_m = HasChainage ? get<double>(r + chainage_at) : kNaN;
    r += rl;
  }
  times.min_s = t_min;
  times.max_s = t_max;
}

}  // namespace

struct LasReader::Impl {
  std::filesystem::path path;
  std::string file;
  std::FILE* fp = nullptr;
  LasHeaderInfo info;
  std::size_t base_length = 0;
  std::ptrdiff_t chainage_at = -1;  // byte offset of the chainage double in a record
  std::uint64_t read_count = 0;
  std::vector<std::uint8_t> buffer;
  std::vector<std::uint8_t> laszip_vlr;        // payload of the "laszip encoded" VLR
  std::unique_ptr<laz::LazPointReader> laz_points;

  ~Impl() {
    if (fp) std::fclose(fp);
  }
  [[noreturn]] void fail(const std::string& what) const { throw InputError(file, 0, "", what); }

  void read_at(std::uint64_t pos, void* out, std::size_t n, const char* what) {
    if (std::fseek(fp, static_cast<long>(pos), SEEK_SET) != 0 || std::fread(out, 1, n, fp) != n) {
      fail(fmt::format("cannot read the {} ({} bytes at offset {})", what, n, pos));
    }
  }

  // The next k records as stored (LAZ decompressed) into `to`; the first of them is
  // point `first` (0-based) of the file, named when the file ends early.
  void read_records(std::uint8_t* to, std::size_t k, std::uint64_t first) {
    const std::size_t rl = info.point_record_length;
    const std::size_t got = laz_points ? (laz_points->read(to, k), k * rl) : std::fread(to, 1, k * rl, fp);
    if (got != k * rl) {
      fail(fmt::format("truncated point data: point {} of {} cannot be read (the file changed while read?)",
                       first + got / rl + 1, info.point_count));
    }
  }

  void parse_record(const LasRecordHeader& record, const std::vector<std::uint8_t>& payload) {
    if (record.is(kLasProjectionUserId, kLasWktRecordId)) {
      info.wkt.assign(payload.begin(), std::find(payload.begin(), payload.end(), std::uint8_t{0}));
    } else if (record.is(kLasSpecUserId, kLasExtraBytesRecordId)) {
      for (const LasExtraBytesField& f : LasExtraBytesField::parse(payload, base_length)) {
        if (f.name == "chainage" && f.data_type == las_extra::kDouble &&
            f.record_offset + sizeof(double) <= info.point_record_length) {
          chainage_at = static_cast<std::ptrdiff_t>(f.record_offset);
          info.has_chainage = true;
        }
      }
    } else if (record.is(laz::kLaszipUserId, laz::kLaszipRecordId)) {
      laszip_vlr = payload;
    }
  }

  // (E)VLRs from `pos` on, `count` of them, ending by `end`; keeps the ones TMLS uses.
  void read_records(std::uint64_t pos, std::uint32_t count, std::uint64_t end, bool extended) {
    const char* kind = extended ? "EVLR" : "VLR";
    const std::size_t head_size = extended ? las_evlr::kHeaderSize : las_vlr::kHeaderSize;
    for (std::uint32_t v = 0; v < count; ++v) {
      const std::string limit =
          extended ? std::string("the end of the file") : fmt::format("the offset to point data {}", end);
      if (head_size > end || pos > end - head_size) fail(fmt::format("{} {} of {} runs past {}", kind, v + 1, count, limit));
      std::uint8_t head[las_evlr::kHeaderSize];
      read_at(pos, head, head_size, extended ? "EVLR header" : "VLR header");
      const LasRecordHeader record = LasRecordHeader::parse({head, head_size}, extended);
      if (record.length > end - pos - head_size) {
        fail(fmt::format("{} {} of {} ({} bytes) runs past {}", kind, v + 1, count, record.length, limit));
      }
      const bool wanted = record.is(kLasProjectionUserId, kLasWktRecordId) ||
                          (!extended && record.is(kLasSpecUserId, kLasExtraBytesRecordId)) ||
                          (!extended && record.is(laz::kLaszipUserId, laz::kLaszipRecordId));
      if (wanted) {
        std::vector<std::uint8_t> payload(record.length);
        if (record.length > 0) read_at(pos + head_size, payload.data(), payload.size(), kind);
        parse_record(record, payload);
      }
      pos += head_size + record.length;
    }
  }
};

LasReader::LasReader(const std::filesystem::path& path) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.path = path;
  m.file = path.string();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) m.fail("file not found");
  const std::uint64_t file_size = std::filesystem::file_size(path, ec);
  if (ec) m.fail(fmt::format("cannot read: {}", ec.message()));
  m.fp = std::fopen(m.file.c_str(), "rb");
  if (!m.fp) m.fail(fmt::format("cannot open: {}", std::strerror(errno)));

  std::uint8_t h[las_hdr::kSize14] = {};
  const std::size_t got = std::fread(h, 1, sizeof h, m.fp);
  static_cast<LasHeader&>(m.info) = LasHeader::parse({h, got}, file_size, m.file);
  LasHeaderInfo& info = m.info;
  info.validate(file_size, m.file, /*allow_compressed=*/true);  // LAZ: needs its VLR, below
  m.base_length = las_point_format_length(info.point_format);

  // VLRs lie between the header and the point data.
  m.read_records(info.header_size, info.vlr_count, info.offset_to_point_data, false);

  // The point data must fill exactly the space up to the EVLRs / waveform data, or
  // the end of the file.
  const std::uint64_t data_end = info.point_data_end(file_size);
  if (info.compressed) {
    // LAZ: the chunk table accounts for the point data (laz/laz_point_reader.hpp).
    if (m.laszip_vlr.empty()) m.fail("compressed point data (format byte bit 7) without the LASzip VLR");
    laz::LaszipVlr vlr;
    try {
      vlr = laz::LaszipVlr::parse(m.laszip_vlr);
    } catch (const std::invalid_argument& e) {
      m.fail(fmt::format("invalid LASzip VLR: {}", e.what()));
    }
    m.laz_points = std::make_unique<laz::LazPointReader>(
        path, vlr, laz::LazPointData{info.point_count, info.point_record_length, info.offset_to_point_data, data_end,
                                info.point_format});
  } else {
    const std::uint64_t available = data_end - info.offset_to_point_data;
    const std::uint64_t rl = info.point_record_length;
    const std::uint64_t complete = available / rl;
    if (info.point_count > complete) {
      m.fail(fmt::format("truncated point data: the header says {} points of {} bytes from offset {}, the file "
                         "holds {} complete ({} missing)",
                         info.point_count, rl, info.offset_to_point_data, complete, info.point_count - complete));
    }
    if (info.point_count * rl != available) {
      m.fail(fmt::format("the header disagrees with the file size: {} points of {} bytes from offset {} end at "
                         "byte {}, the point data ends at byte {}",
                         info.point_count, rl, info.offset_to_point_data,
                         info.offset_to_point_data + info.point_count * rl, data_end));
    }
  }

  // EVLRs (LAS 1.4) may carry the WKT too.
  if (info.evlr_count > 0 && info.evlr_start >= info.offset_to_point_data) {
    m.read_records(info.evlr_start, info.evlr_count, file_size, true);
  }
  rewind();
}

LasReader::~LasReader() = default;

const LasHeaderInfo& LasReader::header() const { return impl_->info; }
const std::filesystem::path& LasReader::path() const { return impl_->path; }
std::uint64_t LasReader::points_read() const { return impl_->read_count; }

void LasReader::rewind() {
  Impl& m = *impl_;
  m.read_count = 0;
  if (m.laz_points) {
    m.laz_points->rewind();
    return;
  }
  if (std::fseek(m.fp, static_cast<long>(m.info.offset_to_point_data), SEEK_SET) != 0) {
    m.fail("cannot seek to the point data");
  }
  m.read_count = 0;
}

std::uint64_t LasReader::entry_count() const {
  const Impl& m = *impl_;
  return m.laz_points ? m.laz_points->entry_count() : m.info.point_count;
}

std::uint64_t LasReader::entry_point(std::uint64_t entry) const {
  const Impl& m = *impl_;
  return m.laz_points ? m.laz_points->entry_first_point(static_cast<std::size_t>(entry)) : entry;
}

double LasReader::entry_gps_time(std::uint64_t entry) {
  Impl& m = *impl_;
  const unsigned f = m.info.point_format;
  // R15 tables 8 to 17: the GPS time follows the 20 common bytes in formats 1, 3, 4
  // and 5, and lies at byte 22 in formats 6 to 10.
  const std::size_t time_at = f >= 6 ? 22 : 20;
  if (!(f == 1 || f >= 3)) return std::numeric_limits<double>::quiet_NaN();
  if (entry >= entry_count()) m.fail(fmt::format("entry {} of {} read", entry, entry_count()));
  std::vector<std::uint8_t> record(m.info.point_record_length);
  if (m.laz_points) {
    m.laz_points->read_entry_first_record(static_cast<std::size_t>(entry), record.data());
  } else {
    const std::uint64_t rl = m.info.point_record_length;
    m.read_at(m.info.offset_to_point_data + entry * rl, record.data(), record.size(), "point record");
    // Back to where the sequential read is.
    if (std::fseek(m.fp, static_cast<long>(m.info.offset_to_point_data + m.read_count * rl), SEEK_SET) != 0) {
      m.fail("cannot seek in the point data");
    }
  }
  return get<double>(record.data() + time_at);
}

void LasReader::seek(std::uint64_t point_index) {
  Impl& m = *impl_;
  if (point_index > m.info.point_count) {
    m.fail(fmt::format("seek to point {} of {}", point_index, m.info.point_count));
  }
  if (m.laz_points) {
    m.laz_points->seek(point_index);
  } else if (std::fseek(m.fp, static_cast<long>(m.info.offset_to_point_data + point_index * m.info.point_record_length),
                        SEEK_SET) != 0) {
    m.fail("cannot seek in the point data");
  }
  m.read_count = point_index;
}

namespace {
// Records as stored to points, one loop per layout, so that the per-point work has no
// format branches.
void decode_layout(const LasHeaderInfo& info, std::ptrdiff_t chainage_at, const std::uint8_t* r,
                   std::span<LasPoint> block, LasTimeBounds& times) {
  const std::size_t rl = info.point_record_length;
  const bool modern = info.point_format >= 6;
  const unsigned f = info.point_format;
  const bool has_time = f == 1 || f >= 3;
  const bool chainage = chainage_at >= 0;
  const std::ptrdiff_t at = chainage_at;
  if (modern) {
    if (chainage) decode_points<true, true, true>(r, rl, at, info, block, times);
    else decode_points<true, true, false>(r, rl, 0, info, block, times);
  } else if (has_time) {
    if (chainage) decode_points<false, true, true>(r, rl, at, info, block, times);
    else decode_points<false, true, false>(r, rl, 0, info, block, times);
  } else {
    if (chainage) decode_points<false, false, true>(r, rl, at, info, block, times);
    else decode_points<false, false, false>(r, rl, 0, info, block, times);
  }
}
}  // namespace

std::size_t LasReader::read(std::vector<LasPoint>& out, std::size_t max_points) {
  LasTimeBounds times;
  return read(out, max_points, times);
}

std::size_t LasReader::read(std::vector<LasPoint>& out, std::size_t max_points, LasTimeBounds& times) {
  times = LasTimeBounds{};
  Impl& m = *impl_;
  const LasHeaderInfo& info = m.info;
  const std::size_t n = static_cast<std::size_t>(
      std::min<std::uint64_t>(std::max<std::size_t>(max_points, 1), info.point_count - m.read_count));
  out.resize(n);
  if (n == 0) return 0;
  const std::size_t rl = info.point_record_length;
  // The records are read and decoded a block at a time: the block's bytes are still in
  // the cache when decoded, and a large read does not touch (and fault in) a raw buffer
  // of its whole size.
  constexpr std::size_t kBlock = std::size_t{1} << 14;
  if (m.buffer.size() < std::min(n, kBlock) * rl) m.buffer.resize(std::min(n, kBlock) * rl);
  for (std::size_t done = 0; done < n;) {
    const std::size_t k = std::min(kBlock, n - done);
    m.read_records(m.buffer.data(), k, m.read_count + done);
    decode_layout(info, m.chainage_at, m.buffer.data(), std::span<LasPoint>(out.data() + done, k), times);
    done += k;
  }
  m.read_count += n;
  return n;
}

std::size_t LasReader::read_raw(std::vector<std::uint8_t>& bytes, std::size_t max_points) {
  Impl& m = *impl_;
  const LasHeaderInfo& info = m.info;
  const std::size_t n = static_cast<std::size_t>(
      std::min<std::uint64_t>(std::max<std::size_t>(max_points, 1), info.point_count - m.read_count));
  const std::size_t rl = info.point_record_length;
  bytes.resize(n * rl);
  if (n == 0) return 0;
  m.read_records(bytes.data(), n, m.read_count);
  m.read_count += n;
  return n;
}

bool LasReader::reads_at_place() const { return !impl_->laz_points; }

void LasReader::read_raw_at(std::uint64_t first, std::size_t count, std::uint8_t* to) const {
  const Impl& m = *impl_;
  if (m.laz_points) throw std::logic_error("LasReader::read_raw_at on LAZ");
  if (first > m.info.point_count || count > m.info.point_count - first) {
    m.fail(fmt::format("records {} to {} of {} read", first + 1, first + count, m.info.point_count));
  }
  const std::size_t rl = m.info.point_record_length;
  const std::size_t size = count * rl;
  std::size_t got = 0;
  while (got < size) {
    const ssize_t n = ::pread(::fileno(m.fp), to + got, size - got,
                              static_cast<off_t>(m.info.offset_to_point_data + first * rl + got));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    got += static_cast<std::size_t>(n);
  }
  if (got != size) {
    m.fail(fmt::format("truncated point data: point {} of {} cannot be read (the file changed while read?)",
                       first + got / rl + 1, m.info.point_count));
  }
}

void LasReader::decode(std::span<const std::uint8_t> bytes, std::vector<LasPoint>& out) const {
  const Impl& m = *impl_;
  const std::size_t n = bytes.size() / m.info.point_record_length;
  out.resize(n);
  LasTimeBounds times;
  decode_layout(m.info, m.chainage_at, bytes.data(), std::span<LasPoint>(out.data(), n), times);
}

LasPoint LasReader::decode_record(const std::uint8_t* record) const {
  const Impl& m = *impl_;
  LasPoint point;
  LasTimeBounds times;
  decode_layout(m.info, m.chainage_at, record, std::span<LasPoint>(&point, 1), times);
  return point;
}

}  // namespace tmls

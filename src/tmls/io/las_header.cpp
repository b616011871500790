// LAS public header block and (E)VLR headers, LAS 1.4 R15 tables 3 to 6 and 24.
#include "tmls/io/las_header.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "tmls/core/error.hpp"
#include "tmls/io/byte_order.hpp"

namespace tmls {
namespace {

using bytes::get;
using bytes::put;

std::string get_text(const std::uint8_t* p, std::size_t n) {
  const auto* c = reinterpret_cast<const char*>(p);
  return std::string(c, std::find(c, c + n, '\0'));
}
// NUL padded; with `terminated` at least one NUL is kept at the end.
void put_text(std::uint8_t* p, std::size_t n, const std::string& s, bool terminated = true) {
  std::memset(p, 0, n);
  std::memcpy(p, s.data(), std::min(s.size(), terminated ? n - 1 : n));
}

[[noreturn]] void fail(const std::string& file, const std::string& what) { throw InputError(file, 0, "", what); }


}  // namespace

std::size_t las_point_format_length(unsigned format) {
  static constexpr std::size_t kLengths[] = {20, 28, 26, 34, 57, 63, 30, 36, 38, 59, 67};
  return format < std::size(kLengths) ? kLengths[format] : 0;
}

std::size_t las_gps_time_offset(unsigned format) {
  switch (format) {
    case 1: case 3: case 4: case 5: return 20;
    case 6: case 7: case 8: case 9: case 10: return 22;
    default: return 0;
  }
}

std::size_t las_extra_bytes_size(unsigned data_type, unsigned options) {
  static constexpr std::size_t kSizes[] = {0, 1, 1, 2, 2, 4, 4, 8, 8, 4, 8};
  if (data_type == 0) return options;  // undocumented bytes: options holds the count
  if (data_type <= 10) return kSizes[data_type];
  if (data_type <= 20) return 2 * kSizes[data_type - 10];  // deprecated arrays of 2
  if (data_type <= 30) return 3 * kSizes[data_type - 20];  // deprecated arrays of 3
  return 0;
}

// ---------------------------------------------------------------------------------
// Public header block

std::size_t LasHeader::minimum_size(unsigned version_minor) {
  return version_minor <= 2 ? las_hdr::kSize12 : version_minor == 3 ? las_hdr::kSize13 : las_hdr::kSize14;
}

LasHeader LasHeader::parse(std::span<const std::uint8_t> bytes, std::uint64_t file_size, const std::string& file) {
  using namespace las_hdr;
  const std::uint8_t* h = bytes.data();
  if (bytes.size() < 4) {
    fail(file, fmt::format("file of {} bytes is too short to be LAS (no 'LASF' signature)", file_size));
  }
  if (std::memcmp(h, "LASF", 4) != 0) {
    std::string sig;
    for (std::size_t k = 0; k < std::min<std::size_t>(bytes.size(), 4); ++k) {
      sig += std::isprint(h[k]) ? static_cast<char>(h[k]) : '?';
    }
    fail(file, fmt::format("not a LAS file: the signature is '{}', expected 'LASF'", sig));
  }
  LasHeader out;
  if (bytes.size() <= kVersionMinor) {
    fail(file, fmt::format("file of {} bytes is too short to be LAS", file_size));
  }
  out.version_major = h[kVersionMajor];
  out.version_minor = h[kVersionMinor];
  if (out.version_major != 1 || out.version_minor > 4) {
    fail(file, fmt::format("unsupported LAS version {}.{} (TMLS reads 1.0 to 1.4)", out.version_major,
                           out.version_minor));
  }
  const std::size_t min_header = minimum_size(out.version_minor);
  if (bytes.size() < min_header) {
    fail(file, fmt::format("file of {} bytes is shorter than a LAS {}.{} header ({} bytes)", file_size,
                           out.version_major, out.version_minor, min_header));
  }
  out.file_source_id = get<std::uint16_t>(h + kFileSourceId);
  // LAS 1.0 and 1.1 have reserved bytes here: their GPS time is GPS week time.
  out.global_encoding = out.version_minor >= 2 ? get<std::uint16_t>(h + kGlobalEncoding) : 0;
  std::memcpy(out.project_guid.data(), h + kProjectGuid, kGuidLength);
  out.system_identifier = get_text(h + kSystemId, kSystemIdLength);
  out.generating_software = get_text(h + kSoftware, kSoftwareLength);
  out.creation_day = get<std::uint16_t>(h + kDay);
  out.creation_year = get<std::uint16_t>(h + kYear);
  out.header_size = get<std::uint16_t>(h + kHeaderSize);
  out.offset_to_point_data = get<std::uint32_t>(h + kOffsetToPoints);
  out.vlr_count = get<std::uint32_t>(h + kVlrCount);
  const std::uint8_t format_byte = h[kFormat];
  out.compressed = (format_byte & (kLasCompressedBit | kLasOldCompressedBit)) != 0;
  out.point_format = format_byte & kLasFormatMask;
  out.point_record_length = get<std::uint16_t>(h + kRecordLength);
  for (int k = 0; k < 3; ++k) {
    out.scale[k] = get<double>(h + kScale + 8 * k);
    out.offset[k] = get<double>(h + kOffset + 8 * k);
  }
  out.max = Vec3(get<double>(h + kMaxX), get<double>(h + kMaxY), get<double>(h + kMaxZ));
  out.min = Vec3(get<double>(h + kMinX), get<double>(h + kMinY), get<double>(h + kMinZ));

  // Counts: LAS 1.4 has 64-bit ones (the legacy ones are 0 for formats 6-10).
  const std::uint32_t legacy_count = get<std::uint32_t>(h + kLegacyCount);
  out.point_count = legacy_count;
  for (int k = 0; k < 5; ++k) out.points_by_return[k] = get<std::uint32_t>(h + kLegacyByReturn + 4 * k);
  if (out.version_minor >= 3) out.waveform_start = get<std::uint64_t>(h + kWaveformStart);
  if (out.version_minor >= 4) {
    const std::uint64_t count64 = get<std::uint64_t>(h + kCount);
    if (count64 != 0 || legacy_count == 0) {
      out.point_count = count64;
      for (int k = 0; k < 15; ++k) out.points_by_return[k] = get<std::uint64_t>(h + kByReturn + 8 * k);
    }
    out.evlr_start = get<std::uint64_t>(h + kEvlrStart);
    out.evlr_count = get<std::uint32_t>(h + kEvlrCount);
  }
  return out;
}

void LasHeader::validate(std::uint64_t file_size, const std::string& file, bool allow_compressed) const {
  const std::size_t min_header = minimum_size(version_minor);
  if (header_size < min_header) {
    fail(file, fmt::format("header size {} is too small for LAS {}.{} (at least {} bytes)", header_size,
                           version_major, version_minor, min_header));
  }
  if (offset_to_point_data < header_size || offset_to_point_data > file_size) {
    fail(file, fmt::format("offset to point data {} disagrees with the header size {} and the file size {}",
                           offset_to_point_data, header_size, file_size));
  }
  if (compressed && !allow_compressed) {
    fail(file, fmt::format("compressed (LAZ) point data, format {}, is not supported", point_format));
  }
  const std::size_t base_length = las_point_format_length(point_format);
  if (base_length == 0) {
    fail(file, fmt::format("unsupported point data record format {} (TMLS reads 0 to 10)", point_format));
  }
  if (point_format >= 6 && version_minor < 4) {
    fail(file, fmt::format("point format {} needs LAS 1.4, the file says {}.{}", point_format, version_major,
                           version_minor));
  }
  if (point_record_length < base_length) {
    fail(file, fmt::format("point record length {} is shorter than format {} needs ({} bytes)", point_record_length,
                           point_format, base_length));
  }
  for (int k = 0; k < 3; ++k) {
    if (!(scale[k] > 0.0) || !std::isfinite(scale[k]) || !std::isfinite(offset[k])) {
      fail(file, fmt::format("invalid scale {} or offset {} for {}", scale[k], offset[k], "XYZ"[k]));
    }
  }
}

std::uint64_t LasHeader::point_data_end(std::uint64_t file_size) const {
  std::uint64_t end = file_size;
  if (evlr_count > 0 && evlr_start >= offset_to_point_data && evlr_start <= file_size) end = evlr_start;
  if (waveform_start > 0 && waveform_start >= offset_to_point_data && waveform_start < end) end = waveform_start;
  return end;
}

std::vector<std::uint8_t> LasHeader::serialize() const {
  using namespace las_hdr;
  std::vector<std::uint8_t> bytes(std::max<std::size_t>(header_size, minimum_size(version_minor)), 0);
  std::uint8_t* h = bytes.data();
  std::memcpy(h + kSignature, "LASF", 4);
  put<std::uint16_t>(h + kFileSourceId, file_source_id);
  put<std::uint16_t>(h + kGlobalEncoding, global_encoding);
  std::memcpy(h + kProjectGuid, project_guid.data(), kGuidLength);
  h[kVersionMajor] = version_major;
  h[kVersionMinor] = version_minor;
  put_text(h + kSystemId, kSystemIdLength, system_identifier);
  put_text(h + kSoftware, kSoftwareLength, generating_software);
  put<std::uint16_t>(h + kDay, creation_day);
  put<std::uint16_t>(h + kYear, creation_year);
  put<std::uint16_t>(h + kHeaderSize, header_size);
  put<std::uint32_t>(h + kOffsetToPoints, offset_to_point_data);
  put<std::uint32_t>(h + kVlrCount, vlr_count);
  h[kFormat] = static_cast<std::uint8_t>(point_format | (compressed ? kLasCompressedBit : 0));
  put<std::uint16_t>(h + kRecordLength, point_record_length);
  // Legacy counts: required for formats 0-5, 0 for formats 6-10 (R15 section 2.4).
  const bool legacy = point_format <= 5 && point_count <= std::numeric_limits<std::uint32_t>::max();
  if (legacy) {
    put<std::uint32_t>(h + kLegacyCount, static_cast<std::uint32_t>(point_count));
    for (int k = 0; k < 5; ++k) {
      put<std::uint32_t>(h + kLegacyByReturn + 4 * k, static_cast<std::uint32_t>(std::min<std::uint64_t>(
                                                          points_by_return[k], std::numeric_limits<std::uint32_t>::max())));
    }
  }
  for (int k = 0; k < 3; ++k) {
    put<double>(h + kScale + 8 * k, scale[k]);
    put<double>(h + kOffset + 8 * k, offset[k]);
  }
  put<double>(h + kMaxX, max.x());
  put<double>(h + kMinX, min.x());
  put<double>(h + kMaxY, max.y());
  put<double>(h + kMinY, min.y());
  put<double>(h + kMaxZ, max.z());
  put<double>(h + kMinZ, min.z());
  if (version_minor >= 3) put<std::uint64_t>(h + kWaveformStart, waveform_start);
  if (version_minor >= 4) {
    put<std::uint64_t>(h + kEvlrStart, evlr_start);
    put<std::uint32_t>(h + kEvlrCount, evlr_count);
    put<std::uint64_t>(h + kCount, point_count);
    for (int k = 0; k < 15; ++k) put<std::uint64_t>(h + kByReturn + 8 * k, points_by_return[k]);
  }
  return bytes;
}

// ---------------------------------------------------------------------------------
// (E)VLR headers

LasRecordHeader LasRecordHeader::parse(std::span<const std::uint8_t> bytes, bool extended) {
  LasRecordHeader out;
  out.extended = extended;
  if (bytes.size() < out.header_size()) throw std::invalid_argument("LasRecordHeader::parse: too few bytes");
  const std::uint8_t* v = bytes.data();
  if (extended) {
    out.user_id = get_text(v + las_evlr::kUserId, las_vlr::kUserIdLength);
    out.record_id = get<std::uint16_t>(v + las_evlr::kRecordId);
    out.length = get<std::uint64_t>(v + las_evlr::kLength);
    out.description = get_text(v + las_evlr::kDescription, las_vlr::kDescriptionLength);
  } else {
    out.user_id = get_text(v + las_vlr::kUserId, las_vlr::kUserIdLength);
    out.record_id = get<std::uint16_t>(v + las_vlr::kRecordId);
    out.length = get<std::uint16_t>(v + las_vlr::kLength);
    out.description = get_text(v + las_vlr::kDescription, las_vlr::kDescriptionLength);
  }
  return out;
}

std::vector<std::uint8_t> LasRecordHeader::serialize() const {
  std::vector<std::uint8_t> bytes(header_size(), 0);
  std::uint8_t* v = bytes.data();
  // User id: char[16], NUL padded, no terminator needed; description terminated.
  if (extended) {
    put_text(v + las_evlr::kUserId, las_vlr::kUserIdLength, user_id, false);
    put<std::uint16_t>(v + las_evlr::kRecordId, record_id);
    put<std::uint64_t>(v + las_evlr::kLength, length);
    put_text(v + las_evlr::kDescription, las_vlr::kDescriptionLength, description);
  } else {
    if (length > las_vlr::kMaxPayload) {
      throw std::invalid_argument(fmt::format("VLR {}/{}: payload of {} bytes is over 65535", user_id, record_id, length));
    }
    put_text(v + las_vlr::kUserId, las_vlr::kUserIdLength, user_id, false);
    put<std::uint16_t>(v + las_vlr::kRecordId, record_id);
    put<std::uint16_t>(v + las_vlr::kLength, static_cast<std::uint16_t>(length));
    put_text(v + las_vlr::kDescription, las_vlr::kDescriptionLength, description);
  }
  return bytes;
}

LasRecord LasRecord::make(const char* user_id, std::uint16_t record_id, const char* description,
                          std::vector<std::uint8_t> payload, bool extended) {
  LasRecord r;
  r.header.user_id = user_id;
  r.header.record_id = record_id;
  r.header.description = description;
  r.header.extended = extended;
  r.header.length = payload.size();
  r.payload = std::move(payload);
  return r;
}

void LasRecord::serialize(std::vector<std::uint8_t>& out) const {
  LasRecordHeader h = header;
  h.length = payload.size();
  const auto head = h.serialize();
  out.insert(out.end(), head.begin(), head.end());
  out.insert(out.end(), payload.begin(), payload.end());
}

// ---------------------------------------------------------------------------------
// Extra bytes

std::vector<LasExtraBytesField> LasExtraBytesField::parse(std::span<const std::uint8_t> payload,
                                                          std::size_t base_length) {
  using namespace las_extra;
  std::vector<LasExtraBytesField> out;
  std::size_t at = base_length;
  for (std::size_t d = 0; d + kDescriptorSize <= payload.size(); d += kDescriptorSize) {
    const std::uint8_t* e = payload.data() + d;
    LasExtraBytesField f;
    f.data_type = e[kDataType];
    f.options = e[kOptions];
    f.name = get_text(e + kName, kNameLength);
    f.description = get_text(e + kDescription, kDescriptionLength);
    f.size = las_extra_bytes_size(f.data_type, f.options);
    f.record_offset = at;
    at += f.size;
    out.push_back(std::move(f));
  }
  return out;
}

std::vector<std::uint8_t> LasExtraBytesField::descriptor(const std::string& name, std::uint8_t data_type,
                                                         const std::string& description) {
  using namespace las_extra;
  std::vector<std::uint8_t> d(kDescriptorSize, 0);
  d[kDataType] = data_type;
  d[kOptions] = 0;  // no no_data, min, max, scale or offset
  put_text(d.data() + kName, kNameLength, name);
  put_text(d.data() + kDescription, kDescriptionLength, description);
  return d;
}

}  // namespace tmls

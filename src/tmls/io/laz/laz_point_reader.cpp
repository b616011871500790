// LASzip point data reader (laz_point_reader.hpp).
#include "tmls/io/laz/laz_point_reader.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "tmls/core/error.hpp"

namespace tmls::laz {

LazPointReader::LazPointReader(const std::filesystem::path& path, const LaszipVlr& vlr, const LazPointData& data)
    : path_(path), file_(path.string()), vlr_(vlr), data_(data) {
  try {
    decoder_ = make_chunk_decoder(vlr_);
  } catch (const std::invalid_argument& e) {
    fail(fmt::format("LAZ compression not supported: {}", e.what()));
  }
  if (vlr_.record_length() != data_.record_length) {
    fail(fmt::format("the LASzip VLR items make {}-byte records, the header says {}", vlr_.record_length(),
                     data_.record_length));
  }
  const bool legacy_format = data_.point_format <= 5;
  if (!vlr_.items.empty() && (vlr_.items[0].type == ItemType::kPoint10) != legacy_format) {
    fail(fmt::format("the LASzip VLR's first item {} does not fit point format {}", item_name(vlr_.items[0].type),
                     data_.point_format));
  }
  fp_ = std::fopen(file_.c_str(), "rb");
  if (!fp_) fail(fmt::format("cannot open: {}", std::strerror(errno)));
  std::uint64_t chunks_start = data_.start;
  if (vlr_.compressor == Compressor::kPointWise) {
    // No chunk table: all points in one chunk that fills the point data, read into
    // memory at once (LASzip has written chunks since version 2, so such files are
    // old and small).
    constexpr std::uint64_t kMaxUnchunkedBytes = std::uint64_t{1} << 30;
    if (data_.end - data_.start > kMaxUnchunkedBytes) {
      fail(fmt::format("LAZ without chunks (compressor 1) of {} bytes: TMLS reads at most {} bytes of it; "
                       "recompress it with chunks (laszip, PDAL)", data_.end - data_.start, kMaxUnchunkedBytes));
    }
    chunks_.push_back({data_.point_count, data_.end - data_.start});
  } else {
    read_chunk_table();
    chunks_start += 8;
  }
  std::uint64_t at = chunks_start, first = 0;
  for (const ChunkEntry& c : chunks_) {
    if (c.point_count > 0) entries_.push_back(chunk_offsets_.size());
    chunk_offsets_.push_back(at);
    chunk_first_point_.push_back(first);
    at += c.byte_count;
    first += c.point_count;
  }
  if (first != data_.point_count) {
    fail(fmt::format("broken LAZ chunk table: its chunks hold {} points, the header says {}", first, data_.point_count));
  }
  if (vlr_.compressor != Compressor::kPointWise && at != table_at_) {
    fail(fmt::format("broken LAZ chunk table: its chunks end at byte {}, the table starts at byte {}", at, table_at_));
  }
  rewind();
}

void LazPointReader::read_chunk_table() {
  if (data_.end < data_.start + 8) fail("LAZ point data too short for its chunk table offset");

  // The table's offset: at the start of the point data, or (streamed writers) in the
  // last 8 bytes of the point data when the first 8 are not a valid offset.
  std::int64_t table_at = 0;
  read_bytes(data_.start, &table_at, 8, "LAZ chunk table offset");
  auto valid = [&](std::int64_t at) {
    return at >= static_cast<std::int64_t>(data_.start + 8) && at < static_cast<std::int64_t>(data_.end);
  };
  if (!valid(table_at)) {
    std::int64_t tail = 0;
    read_bytes(data_.end - 8, &tail, 8, "LAZ chunk table offset");
    if (!valid(tail)) {
      fail(fmt::format("broken LAZ chunk table: its offset {} lies outside the point data (bytes {} to {})", table_at,
                       data_.start + 8, data_.end));
    }
    table_at = tail;
  }
  std::vector<std::uint8_t> table(data_.end - static_cast<std::uint64_t>(table_at));
  read_bytes(static_cast<std::uint64_t>(table_at), table.data(), table.size(), "LAZ chunk table");
  const std::uint64_t data_bytes = static_cast<std::uint64_t>(table_at) - (data_.start + 8);
  try {
    // Every chunk takes at least a few bytes, which bounds a damaged count.
    chunks_ = parse_chunk_table(table, vlr_.variable_chunks(), data_bytes / 4 + 1);
  } catch (const std::invalid_argument& e) {
    fail(fmt::format("broken LAZ chunk table at offset {}: {}", table_at, e.what()));
  }
  if (!vlr_.variable_chunks()) {
    const std::uint64_t expected = (data_.point_count + vlr_.chunk_size - 1) / vlr_.chunk_size;
    if (chunks_.size() != expected) {
      fail(fmt::format("broken LAZ chunk table: {} chunks for {} points of {} per chunk ({} expected)", chunks_.size(),
                       data_.point_count, vlr_.chunk_size, expected));
    }
    for (std::size_t k = 0; k < chunks_.size(); ++k) {
      chunks_[k].point_count = std::min<std::uint64_t>(vlr_.chunk_size, data_.point_count - k * vlr_.chunk_size);
    }
  }
  table_at_ = static_cast<std::uint64_t>(table_at);
}

LazPointReader::~LazPointReader() {
  if (fp_) std::fclose(fp_);
}

void LazPointReader::fail(const std::string& what) const { throw InputError(file_, 0, "", what); }

void LazPointReader::read_bytes(std::uint64_t at, void* out, std::size_t n, const char* what) {
  if (std::fseek(fp_, static_cast<long>(at), SEEK_SET) != 0 || std::fread(out, 1, n, fp_) != n) {
    fail(fmt::format("cannot read the {} ({} bytes at offset {})", what, n, at));
  }
}

void LazPointReader::rewind() {
  chunk_ = 0;
  left_in_chunk_ = 0;
}

void LazPointReader::seek(std::uint64_t point_index) {
  if (point_index > data_.point_count) fail(fmt::format("seek to point {} of {}", point_index, data_.point_count));
  rewind();
  if (point_index == data_.point_count) {
    chunk_ = chunks_.size();
    return;
  }
  // The chunk holding the record: the last one that starts at or before it.
  const auto after = std::upper_bound(chunk_first_point_.begin(), chunk_first_point_.end(), point_index);
  const auto k = static_cast<std::size_t>(after - chunk_first_point_.begin()) - 1;
  open_chunk(k);
  chunk_ = k + 1;
  std::uint64_t skip = point_index - chunk_first_point_[k];
  std::vector<std::uint8_t> dropped(data_.record_length);
  for (; skip > 0; --skip) read(dropped.data(), 1);
}

void LazPointReader::read_entry_first_record(std::size_t e, std::uint8_t* out) {
  if (e >= entries_.size()) fail(fmt::format("LAZ entry {} of {} read", e + 1, entries_.size()));
  const std::size_t k = entries_[e];
  if (chunks_[k].byte_count < data_.record_length) {
    fail(fmt::format("LAZ chunk {} of {} ({} bytes) is too short for its first record", k + 1, chunks_.size(),
                     chunks_[k].byte_count));
  }
  read_bytes(chunk_offsets_[k], out, data_.record_length, "first record of a LAZ chunk");
}

void LazPointReader::open_chunk(std::size_t k) {
  const ChunkEntry& c = chunks_[k];
  const std::string where = fmt::format("LAZ chunk {} of {} (points {} to {}, {} bytes at offset {})", k + 1,
                                        chunks_.size(), chunk_first_point_[k] + 1, chunk_first_point_[k] + c.point_count,
                                        c.byte_count, chunk_offsets_[k]);
  chunk_bytes_.resize(c.byte_count);
  if (c.byte_count > 0) read_bytes(chunk_offsets_[k], chunk_bytes_.data(), chunk_bytes_.size(), "LAZ chunk");
  try {
    decoder_->start(chunk_bytes_, c.point_count);
  } catch (const std::invalid_argument& e) {
    fail(fmt::format("{} is damaged: {}", where, e.what()));
  }
  left_in_chunk_ = c.point_count;
}

void LazPointReader::read(std::uint8_t* out, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i, out += data_.record_length) {
    while (left_in_chunk_ == 0) {
      if (chunk_ >= chunks_.size()) fail("LAZ read past the last point");
      open_chunk(chunk_++);
    }
    decoder_->next(out);
    if (--left_in_chunk_ == 0) {
      try {
        decoder_->check_end();
      } catch (const std::invalid_argument& e) {
        const std::size_t k = chunk_ - 1;
        fail(fmt::format("LAZ chunk {} of {} (points {} to {}) is damaged: {}", k + 1, chunks_.size(),
                         chunk_first_point_[k] + 1, chunk_first_point_[k] + chunks_[k].point_count, e.what()));
      }
    }
  }
}

}  // namespace tmls::laz

// LASzip point data writer (laz_point_writer.hpp).
#include "tmls/io/laz/laz_point_writer.hpp"

#include <algorithm>
#include <stdexcept>

namespace tmls::laz {

LazPointWriter::LazPointWriter(AtomicFile& file, const LaszipVlr& vlr)
    : file_(file),
      record_length_(vlr.record_length()),
      chunk_size_(vlr.chunk_size),
      table_offset_at_(file.tell()),
      position_(table_offset_at_ + 8),
      encoder_(make_chunk_encoder(vlr)) {
  if (chunk_size_ == 0 || chunk_size_ == kVariableChunkSize) throw std::invalid_argument("LazPointWriter: fixed chunk size > 0");
  const std::int64_t placeholder = -1;  // filled in by finish()
  file_.write(&placeholder, 8);
  chunk_bytes_.reserve(std::size_t{1} << 20);
}

void LazPointWriter::write(const std::uint8_t* records, std::size_t n) {
  while (n > 0) {
    // Up to the end of the chunk, in one call.
    const std::size_t m = std::min<std::size_t>(n, chunk_size_ - encoder_->count());
    encoder_->add_records(records, m);
    records += m * record_length_;
    n -= m;
    if (encoder_->count() == chunk_size_) flush_chunk();
  }
}

void LazPointWriter::flush_chunk() {
  const std::uint32_t points = encoder_->count();
  if (points == 0) return;
  chunk_bytes_.clear();
  encoder_->finish(chunk_bytes_);
  file_.write(chunk_bytes_.data(), chunk_bytes_.size());
  chunks_.push_back({points, chunk_bytes_.size()});
  position_ += chunk_bytes_.size();
}

void LazPointWriter::finish() {
  flush_chunk();
  const std::vector<std::uint8_t> table = serialize_chunk_table(chunks_, false);
  file_.write(table.data(), table.size());
  const std::uint64_t end = position_ + table.size();
  const auto table_at = static_cast<std::int64_t>(position_);
  file_.seek(table_offset_at_);
  file_.write(&table_at, 8);
  file_.seek(end);
}

}  // namespace tmls::laz

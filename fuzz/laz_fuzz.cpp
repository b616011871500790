// libFuzzer harness: the LAZ reader. The input is read twice:
//  - as a file, through LasReader (header, LASzip VLR, chunk table, every point);
//  - as one chunk, straight into the chunk decoders (point-wise of formats 0 to 5
//    with the items of version 2 or of version 1, and layered of format 6, with 0 to
//    3 extra bytes, chosen by the first byte), so that mutations reach the item
//    decoders without first having to keep a valid header and chunk table.
// Damage must give InputError (file) or std::invalid_argument (chunk), nothing else.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <stdexcept>
#include <vector>

#include "fuzz_input.hpp"
#include "tmls/core/error.hpp"
#include "tmls/io/las.hpp"
#include "tmls/io/laz/chunk_decoder.hpp"
#include "tmls/io/laz/laszip_vlr.hpp"

namespace {

void decode_as_chunk(const std::uint8_t* data, std::size_t size) {
  if (size < 3) return;
  constexpr unsigned kFormats[] = {0, 1, 2, 3, 4, 5, 6};
  const unsigned format = kFormats[data[0] % 7];
  const auto extra = static_cast<std::uint16_t>(data[0] / 7 % 4);
  const bool version1 = data[0] / 28 % 2 == 1;  // LASzip 1.x's items in the point-wise formats
  const std::uint64_t points = 1 + data[1] % 64 * 32;  // up to 2017
  tmls::laz::LaszipVlr vlr = tmls::laz::LaszipVlr::for_format(format, extra);
  if (version1 && vlr.compressor != tmls::laz::Compressor::kLayeredChunked) {
    for (tmls::laz::LaszipItem& item : vlr.items) item.version = 1;
  }
  const std::unique_ptr<tmls::laz::ChunkDecoder> decoder = tmls::laz::make_chunk_decoder(vlr);
  std::vector<std::uint8_t> record(vlr.record_length());
  try {
    decoder->start(std::span(data + 2, size - 2), points);
    for (std::uint64_t i = 0; i < points; ++i) decoder->next(record.data());
    decoder->check_end();
  } catch (const std::invalid_argument&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = tmls::fuzz::write_input("scan.laz", data, size);
  try {
    tmls::LasReader reader(path);
    std::vector<tmls::LasPoint> points;
    while (reader.read(points, 256) > 0) {
    }
  } catch (const tmls::InputError&) {
  }
  decode_as_chunk(data, size);
  return 0;
}

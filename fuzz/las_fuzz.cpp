// libFuzzer harness: the LAS reader (header, VLRs, every point) and the scan time
// span (first and last point's GPS time).
#include <cstddef>
#include <cstdint>
#include <vector>

#include "fuzz_input.hpp"
#include "tmls/core/error.hpp"
#include "tmls/io/las.hpp"
#include "tmls/io/scan_time_span.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = tmls::fuzz::write_input("scan.las", data, size);
  try {
    tmls::LasReader reader(path);
    std::vector<tmls::LasPoint> points;
    while (reader.read(points, 64) > 0) {
    }
  } catch (const tmls::InputError&) {
  }
  try {
    (void)tmls::read_scan_time_span(path);
  } catch (const tmls::InputError&) {
  }
  return 0;
}

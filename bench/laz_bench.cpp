// LAZ throughput beside LAS (docs/formats.md#laz): write and read in points/s on one
// core, and the size of the LAZ against the LAS, on scanner-like points (profiles of
// a tunnel ring, time rising, chainage per profile). Files go to $TMLS_BENCH_DIR
// (default: a temporary folder).
#include <benchmark/benchmark.h>
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <span>

#include "tmls/io/las.hpp"
#include "tmls/io/laz/layered_chunk.hpp"

#include "bench_dir.hpp"

namespace {

namespace fs = std::filesystem;
using namespace tmls;

// $TMLS_BENCH_DIR or a temporary folder (bench_dir.hpp).
const fs::path& bench_dir() { return bench::bench_dir("tmls-laz-bench"); }

constexpr std::size_t kPoints = 4'000'000;

// A profile scanner in a 5.4 m tunnel at 1 M points/s and 200 profiles/s, the
// trolley at 1 m/s: 5000 points a profile, 5 mm between profiles.
std::vector<LasPoint> scan_points(std::size_t n) {
  std::vector<LasPoint> points(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double a = 2 * M_PI * static_cast<double>(i % 5000) / 5000.0;
    const double along = 0.005 * static_cast<double>(i / 5000);
    const double r = 2.7 + 0.0003 * std::sin(37 * a) + 0.0002 * static_cast<double>((i * 7919) % 5);
    LasPoint& p = points[i];
    p.x = 500000.0 + along * 0.8 + 0.6 * r * std::cos(a);
    p.y = 4400000.0 + along * 0.6 - 0.8 * r * std::cos(a);
    p.z = 50.0 + r * std::sin(a);
    p.gps_time = 1000.0 + 1e-6 * static_cast<double>(i);
    p.intensity = static_cast<std::uint16_t>(1800 + 400 * std::cos(2 * a) + static_cast<double>((i * 31) % 17));
    p.scan_angle_deg = static_cast<float>(std::remainder(360.0 * static_cast<double>(i % 5000) / 5000.0, 360.0));
    p.point_source_id = 1;
    p.chainage_m = 100.0 + along;
  }
  return points;
}

const std::vector<LasPoint>& points() {
  static const std::vector<LasPoint> p = scan_points(1 << 20);
  return p;
}

fs::path file(bool laz) { return bench_dir() / (laz ? "scan.laz" : "scan.las"); }

void write_file(bool laz) {
  LasWriterOptions options;
  options.chainage_extra_bytes = true;
  options.laz = laz;
  LasWriter writer(file(laz), options);
  // kPoints exactly: whole copies of the points, then the part left.
  for (std::size_t written = 0; written < kPoints;) {
    const std::size_t n = std::min(points().size(), kPoints - written);
    writer.write(std::span(points()).first(n));
    written += n;
  }
  writer.close();
}

// Writing a whole file, LAS or LAZ (format 6 + chainage, 38-byte records).
void BM_Write(benchmark::State& state) {
  const bool laz = state.range(0) != 0;
  points();
  for (auto _ : state) write_file(laz);
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * kPoints));
  state.counters["bytes_per_point"] = static_cast<double>(fs::file_size(file(laz))) / kPoints;
  if (laz && fs::exists(file(false))) {
    state.counters["size_of_las_pct"] = 100.0 * static_cast<double>(fs::file_size(file(true))) /
                                        static_cast<double>(fs::file_size(file(false)));
  }
}
BENCHMARK(BM_Write)->Arg(0)->Arg(1)->ArgName("laz")->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Read(benchmark::State& state) {
  const bool laz = state.range(0) != 0;
  if (!fs::exists(file(laz))) write_file(laz);
  std::vector<LasPoint> chunk;
  for (auto _ : state) {
    LasReader reader(file(laz));
    double sum = 0.0;
    while (reader.read(chunk, 1 << 18) > 0) sum += chunk.back().x;
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * kPoints));
}
BENCHMARK(BM_Read)->Arg(0)->Arg(1)->ArgName("laz")->Unit(benchmark::kMillisecond)->UseRealTime();

// The codec alone: records already built, one chunk of 50 000 points compressed.
void BM_CompressChunk(benchmark::State& state) {
  const std::size_t n = 50000;
  std::vector<std::uint8_t> records(n * 38);
  {
    const fs::path p = bench_dir() / "chunk.las";
    LasWriterOptions options;
    options.chainage_extra_bytes = true;
    LasWriter writer(p, options);
    writer.write(std::span(points()).first(n));
    writer.close();
    std::FILE* f = std::fopen(p.c_str(), "rb");
    std::fseek(f, -static_cast<long>(records.size()), SEEK_END);
    if (std::fread(records.data(), 1, records.size(), f) != records.size()) state.SkipWithError("read");
    std::fclose(f);
  }
  std::vector<std::uint8_t> out;
  for (auto _ : state) {
    laz::LayeredChunkEncoder enc(8);
    for (std::size_t i = 0; i < n; ++i) enc.add(&records[i * 38]);
    out.clear();
    enc.finish(out);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * n));
  state.counters["bytes_per_point"] = static_cast<double>(out.size()) / n;
}
BENCHMARK(BM_CompressChunk)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();

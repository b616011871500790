// io throughput: CSV rows/s, LAS write and read in points/s. The files go
// to $TMLS_BENCH_DIR (default: the temp folder); bench/io_compare.sh times `cp` of
// the same LAS file beside these figures.
#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "tmls/io/csv.hpp"
#include "tmls/io/las.hpp"
#include "tmls/io/survey.hpp"
#include "tmls/io/trajectory_csv.hpp"

#include "bench_dir.hpp"

namespace {

namespace fs = std::filesystem;
using namespace tmls;

// $TMLS_BENCH_DIR (io_compare.sh copies the LAS from it) or a temporary folder (bench_dir.hpp).
const fs::path& bench_dir() { return bench::bench_dir("tmls-io-bench"); }

constexpr std::size_t kCsvRows = 1'000'000;
constexpr std::size_t kLasPoints = 4'000'000;

// A 2000 Hz imu.csv as an INS would write it.
const fs::path& imu_csv() {
  static const fs::path path = [] {
    const fs::path p = bench_dir() / "imu.csv";
    std::ofstream out(p);
    out << "# bench\ntime_s,heading_deg,pitch_deg,roll_deg\n";
    std::string buf;
    for (std::size_t i = 0; i < kCsvRows; ++i) {
      const double t = 0.0005 * static_cast<double>(i);
      buf += fmt::format("{:.4f},{:.6f},{:.6f},{:.6f}\n", t, 10.0 + 1e-4 * std::sin(t), 0.15 + 1e-3 * std::cos(t),
                         -0.12 + 1e-3 * std::sin(3 * t));
      if (buf.size() > (1 << 20)) out << buf, buf.clear();
    }
    out << buf;
    return p;
  }();
  return path;
}

std::vector<LasPoint> scan_points(std::size_t n) {
  std::vector<LasPoint> points(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double a = 0.0137 * static_cast<double>(i);
    LasPoint& p = points[i];
    p.x = 500000.0 + 1e-4 * static_cast<double>(i) + 2.7 * std::cos(a);
    p.y = 4400000.0 + 2e-4 * static_cast<double>(i);
    p.z = 50.0 + 2.7 * std::sin(a);
    p.gps_time = 1e-5 * static_cast<double>(i);
    p.intensity = static_cast<std::uint16_t>(i * 7919);
    p.scan_angle_deg = static_cast<float>(std::fmod(0.45 * static_cast<double>(i), 360.0) - 180.0);
  }
  return points;
}

fs::path las_path() { return bench_dir() / "scan.las"; }

void BM_CsvReaderRows(benchmark::State& state) {
  const fs::path& path = imu_csv();
  for (auto _ : state) {
    CsvReader csv(path, {"time_s", "heading_deg", "pitch_deg", "roll_deg"});
    double sum = 0.0;
    while (csv.next()) sum += csv.number(0) + csv.number(1) + csv.number(2) + csv.number(3);
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * kCsvRows));
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * fs::file_size(path)));
}
BENCHMARK(BM_CsvReaderRows)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_ReadImuCsv(benchmark::State& state) {
  const fs::path& path = imu_csv();
  for (auto _ : state) benchmark::DoNotOptimize(read_imu_csv(path).size());
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * kCsvRows));
}
BENCHMARK(BM_ReadImuCsv)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_LasWrite(benchmark::State& state) {
  const auto points = scan_points(1 << 20);  // written 4 times: 4 M points per file
  const bool chainage = state.range(0) != 0;
  for (auto _ : state) {
    LasWriterOptions options;
    options.chainage_extra_bytes = chainage;
    LasWriter writer(chainage ? bench_dir() / "scan-chainage.las" : las_path(), options);
    for (std::size_t k = 0; k < kLasPoints / points.size(); ++k) writer.write(points);
    writer.close();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * kLasPoints));
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * kLasPoints * (chainage ? 38 : 30)));
}
BENCHMARK(BM_LasWrite)->Arg(0)->Arg(1)->ArgName("chainage")->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_LasRead(benchmark::State& state) {
  if (!fs::exists(las_path())) {
    LasWriter writer(las_path());
    const auto points = scan_points(1 << 20);
    for (std::size_t k = 0; k < kLasPoints / points.size(); ++k) writer.write(points);
    writer.close();
  }
  std::vector<LasPoint> chunk;
  for (auto _ : state) {
    LasReader reader(las_path());
    double sum = 0.0;
    while (reader.read(chunk, 1 << 18) > 0) sum += chunk.back().x;
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * kLasPoints));
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * fs::file_size(las_path())));
}
BENCHMARK(BM_LasRead)->Unit(benchmark::kMillisecond)->UseRealTime();

// trajectory.csv of a 1 M epoch trajectory with sigmas (13 columns), rows per second.
void BM_WriteTrajectoryCsv(benchmark::State& state) {
  Trajectory t;
  const std::size_t n = 1'000'000;
  for (std::size_t i = 0; i < n; ++i) {
    const double s = static_cast<double>(i);
    t.time_s.push_back(1000.0 + 0.005 * s);
    t.chainage_m.push_back(0.0049 * s);
    t.position_nav.emplace_back(500000.0 + 0.003 * s, 4400000.0 + 0.004 * s, 50.0 + 1e-5 * s);
    t.attitude.push_back(Attitude{0.6 + 1e-7 * s, 0.01 * std::sin(1e-4 * s), 0.02 * std::cos(1e-4 * s)});
    t.sigma_nav.emplace_back(0.001 + 1e-9 * s, 0.002, 0.003);
  }
  const fs::path path = bench_dir() / "trajectory.csv";
  for (auto _ : state) {
    // A run writes trajectory.csv into a new folder: the previous copy is removed
    // outside the timing, so that freeing its pages is not counted as writing.
    state.PauseTiming();
    fs::remove(path);
    state.ResumeTiming();
    write_trajectory_csv(path, t);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(n));
}
BENCHMARK(BM_WriteTrajectoryCsv)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();

// Point-stage benchmarks of the scan layer (docs/pointcloud.md).
//
//   scan_bench [google benchmark flags]   the kernels in memory, and the whole point
//                                          cloud stage when TMLS_SCAN_BENCH_DIR holds a
//                                          survey made by `scan_bench prepare`
//   scan_bench prepare DIR [POINTS_PER_PROFILE]
//                                          simulates paper-260m into DIR (survey/, truth/)
//                                          and writes DIR/scan.ply + DIR/matrix.txt for
//                                          the CloudCompare comparison
//   scan_bench cloud DIR [OUT]             times write_point_cloud on DIR/survey (the
//                                          dead reckoning as trajectory, computed before
//                                          the clock starts); prints one line of figures
//   scan_bench extract DIR                 times extract_targets the same way, reading the
//                                          whole scan, then only near the targets
//   scan_bench process DIR [html]          times pipeline::run_process (the whole chain,
//                                          the lead's) on DIR/survey and prints its stages
//
// bench/cloudcompare_compare.sh runs prepare, cloud, CloudCompare and cp side by side.
#include <benchmark/benchmark.h>
#include <fmt/format.h>
#include <sys/resource.h>
#include <tbb/parallel_for.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>

#include "tmls/core/angles.hpp"
#include "tmls/io/las.hpp"
#include "tmls/io/survey.hpp"
#include "tmls/nav/dead_reckoning.hpp"
#include "tmls/pipeline/process.hpp"
#include "tmls/scan/cloud.hpp"
#include "tmls/scan/georeference.hpp"
#include "tmls/scan/targets.hpp"
#include "tmls/sim/simulator.hpp"

namespace fs = std::filesystem;
using namespace tmls;

namespace {

Trajectory bench_trajectory(double seconds, double rate_hz) {
  Trajectory t;
  const int n = static_cast<int>(seconds * rate_hz) + 1;
  for (int k = 0; k < n; ++k) {
    const double time = k / rate_hz;
    t.time_s.push_back(time);
    t.chainage_m.push_back(time);
    t.position_nav.push_back(Vec3(1000.0 + 0.6 * time, 2000.0 + 0.8 * time, 30.0 + 0.01 * time));
    t.attitude.push_back({0.6435 + 0.001 * time, 0.01, 0.02 * std::sin(time)});
  }
  return t;
}

std::vector<LasPoint> bench_points(std::size_t n, double duration_s) {
  std::vector<LasPoint> pts(n);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> angle(-kPi, kPi);
  for (std::size_t k = 0; k < n; ++k) {
    const double a = angle(rng);
    pts[k].gps_time = duration_s * static_cast<double>(k) / static_cast<double>(n);
    pts[k].y = -2.7 * std::sin(a);
    pts[k].z = -2.7 * std::cos(a);
  }
  return pts;
}

// The per-point kernel alone, one thread (SPEC 1 as in Georeferencer::transform).
void BM_GeoreferenceKernel(benchmark::State& state) {
  const Trajectory t = bench_trajectory(20.0, 1000.0);
  Calibration cal;
  const scan::Georeferencer geo(t, cal);
  const std::vector<LasPoint> source = bench_points(1 << 20, 19.0);
  std::vector<LasPoint> pts = source;
  for (auto _ : state) {
    state.PauseTiming();
    pts = source;
    state.ResumeTiming();
    scan::Georeferencer::Cursor c;
    benchmark::DoNotOptimize(geo.transform(pts, c));
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(source.size()));
}
BENCHMARK(BM_GeoreferenceKernel)->Unit(benchmark::kMillisecond);

// The kernel over blocks on every core.
void BM_GeoreferenceKernelParallel(benchmark::State& state) {
  const Trajectory t = bench_trajectory(20.0, 1000.0);
  Calibration cal;
  const scan::Georeferencer geo(t, cal);
  const std::vector<LasPoint> source = bench_points(1 << 22, 19.0);
  std::vector<LasPoint> pts = source;
  for (auto _ : state) {
    state.PauseTiming();
    pts = source;
    state.ResumeTiming();
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, pts.size(), 1 << 14), [&](const auto& r) {
      scan::Georeferencer::Cursor c;
      geo.transform(std::span<LasPoint>(pts.data() + r.begin(), r.size()), c);
    });
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(source.size()));
}
BENCHMARK(BM_GeoreferenceKernelParallel)->Unit(benchmark::kMillisecond)->UseRealTime();

struct PreparedSurvey {
  SurveyConfig config;
  SurveyData data;
  Trajectory trajectory;
};

PreparedSurvey load(const fs::path& dir) {
  PreparedSurvey p;
  p.config = read_survey_config(dir / "survey");
  p.data = read_survey_data(p.config);
  p.trajectory = nav::dead_reckon(p.config, p.data);
  return p;
}

// The whole point-cloud stage on a prepared survey: read, georeference, tile, write.
void BM_PointCloud(benchmark::State& state) {
  const char* env = std::getenv("TMLS_SCAN_BENCH_DIR");
  if (!env || !fs::exists(fs::path(env) / "survey" / "survey.toml")) {
    state.SkipWithError("set TMLS_SCAN_BENCH_DIR to a folder made by `scan_bench prepare`");
    return;
  }
  const PreparedSurvey p = load(env);
  scan::CloudOptions options;
  options.out_dir = fs::path(env) / "bench-out";
  std::uint64_t points = 0;
  for (auto _ : state) {
    const scan::CloudResult r = scan::write_point_cloud(p.config, p.trajectory, options);
    points += r.points_in;
  }
  fs::remove_all(options.out_dir);
  state.SetItemsProcessed(static_cast<std::int64_t>(points));
}
BENCHMARK(BM_PointCloud)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);

double peak_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;  // KiB on Linux
}

// Binary PLY of the scan points (scanner frame) for CloudCompare: x, y, z float,
// intensity ushort, gps_time double.
void write_ply(const fs::path& las_path, const fs::path& ply_path) {
  LasReader reader(las_path);
  std::FILE* f = std::fopen(ply_path.c_str(), "wb");
  if (!f) throw std::runtime_error("cannot write " + ply_path.string());
  const std::string header = fmt::format(
      "ply\nformat binary_little_endian 1.0\ncomment tmls scan_bench: scan points in the scanner frame\n"
      "element vertex {}\nproperty float x\nproperty float y\nproperty float z\nproperty ushort intensity\n"
      "property double gps_time\nend_header\n",
      reader.header().point_count);
  std::fwrite(header.data(), 1, header.size(), f);
  std::vector<LasPoint> chunk;
  std::vector<unsigned char> buf;
  while (reader.read(chunk, 1 << 18) > 0) {
    buf.resize(chunk.size() * 22);
    unsigned char* o = buf.data();
    for (const LasPoint& p : chunk) {
      const float xyz[3] = {static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z)};
      std::memcpy(o, xyz, 12);
      std::memcpy(o + 12, &p.intensity, 2);
      std::memcpy(o + 14, &p.gps_time, 8);
      o += 22;
    }
    std::fwrite(buf.data(), 1, buf.size(), f);
  }
  std::fclose(f);
}

int prepare(const fs::path& dir, int points_per_profile) {
  sim::ScenarioConfig c = sim::make_scenario("paper-260m", 1);
  c.scan_points_per_profile = points_per_profile;
  c.write_calibration_files = false;
  c.write_target_observations = false;  // the chain then extracts the targets from the scan
  const sim::SimulationSummary s = sim::simulate_survey(c, dir);
  write_ply(s.survey_dir / "scan.las", dir / "scan.ply");
  // A static rigid transform of the size of the survey's: scanner frame at mid-survey.
  const PreparedSurvey p = load(dir);
  const std::size_t mid = p.trajectory.size() / 2;
  const Mat3 R = R_nav_from_attitude(p.trajectory.attitude[mid]);
  const Vec3 t = p.trajectory.position_nav[mid] + R * p.config.calibration.scanner_lever_arm_body;
  std::FILE* m = std::fopen((dir / "matrix.txt").c_str(), "w");
  for (int r = 0; r < 3; ++r) std::fprintf(m, "%.12f %.12f %.12f %.6f\n", R(r, 0), R(r, 1), R(r, 2), t[r]);
  std::fprintf(m, "0 0 0 1\n");
  std::fclose(m);
  fmt::print("prepared {}: {} scan points, {:.0f} m, {:.0f} s\n", dir.string(), s.scan_points, s.length_m,
             s.duration_s);
  return 0;
}

int time_cloud(const fs::path& dir, const fs::path& out) {
  const PreparedSurvey p = load(dir);
  scan::CloudOptions options;
  options.out_dir = out;
  const auto t0 = std::chrono::steady_clock::now();
  const scan::CloudResult r = scan::write_point_cloud(p.config, p.trajectory, options);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::uint64_t bytes = 0;
  for (const auto& tile : r.tiles) bytes += fs::file_size(tile);
  fmt::print("points {} seconds {:.3f} points_per_s {:.0f} tiles {} bytes_out {} peak_rss_mb {:.0f}\n", r.points_in,
             s, r.points_in / s, r.tiles.size(), bytes, peak_rss_mb());
  return r.points_out == r.points_in ? 0 : 1;
}

int time_extract(const fs::path& dir) {
  const PreparedSurvey p = load(dir);
  // The whole scan, then only the spans near the targets (docs/pointcloud.md).
  for (const bool windows : {false, true}) {
    scan::ExtractionOptions options;
    options.windows.enabled = windows;
    const auto t0 = std::chrono::steady_clock::now();
    const scan::ExtractionResult r = scan::extract_targets(p.config, p.data, p.trajectory, options);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    fmt::print("{} points {} of {} windows {} seconds {:.3f} points_per_s {:.0f} found {} unmatched {} "
               "peak_rss_mb {:.0f}\n",
               windows ? "near-targets" : "whole-scan", r.points_read, r.scan_points, r.windows, s,
               r.points_read / s, r.found.size(), r.unmatched.size(), peak_rss_mb());
  }
  return 0;
}

int time_process(const fs::path& dir, bool html) {
  pipeline::ProcessOptions options;
  options.survey = dir / "survey";
  options.out_dir = dir / "process-out";
  options.write_html = html;
  const auto t0 = std::chrono::steady_clock::now();
  const pipeline::ProcessSummary s = pipeline::run_process(options);
  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (const pipeline::StageTiming& st : s.stages) {
    fmt::print("  stage {:24} {:7.3f} s  {:12.0f} items/s\n", st.name, st.seconds, st.items_per_s);
  }
  fmt::print("process seconds {:.3f} points {} checks {}/{} horizontal_mean_m {:.4f} vertical_mean_m {:.4f} "
             "peak_rss_mb {:.0f}\n",
             total, s.points_out, s.checks_found, s.checks_total, s.check_horizontal_mean_m,
             s.check_vertical_mean_m, peak_rss_mb());
  fs::remove_all(options.out_dir);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    if (argc >= 3 && std::string(argv[1]) == "prepare") {
      return prepare(argv[2], argc >= 4 ? std::atoi(argv[3]) : 1800);
    }
    if (argc >= 3 && std::string(argv[1]) == "cloud") {
      return time_cloud(argv[2], argc >= 4 ? fs::path(argv[3]) : fs::path(argv[2]) / "out");
    }
    if (argc >= 3 && std::string(argv[1]) == "extract") return time_extract(argv[2]);
    if (argc >= 3 && std::string(argv[1]) == "process") {
      return time_process(argv[2], argc >= 4 && std::string(argv[3]) == "html");
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "scan_bench: %s\n", e.what());
    return 1;
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

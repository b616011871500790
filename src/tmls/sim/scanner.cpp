#include "tmls/sim/scanner.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <memory>
#include <thread>

#include <tbb/parallel_pipeline.h>

#include "tmls/core/angles.hpp"

namespace tmls::sim {
namespace {

struct GridPose {
  Vec3 origin_nav;     // scanner origin r + C_b^n l_b (SPEC 1)
  Mat3 R_nav_scanner;  // C_b^n C_s^b
};

constexpr std::uint64_t kProfilesPerChunk = 8;
constexpr std::int64_t kFrameStride = 8;

Vec3 beam_direction(double angle_rad) { return {0.0, -std::sin(angle_rad), -std::cos(angle_rad)}; }
Vec3 beam_direction_rate(double angle_rad) { return {0.0, -std::cos(angle_rad), std::sin(angle_rad)}; }

// A cheap near-normal deviate (Irwin-Hall: four 16-bit uniforms of one 64-bit draw,
// variance scaled to 1) for the angle and intensity noise; the range noise, which
// the accuracy tests look at, uses std::normal_distribution.
double quick_normal(std::mt19937_64& rng) {
  const std::uint64_t r = rng();
  double sum = 0.0;
  for (int k = 0; k < 4; ++k) sum += static_cast<double>((r >> (16 * k)) & 0xFFFF);
  constexpr double kMean = 4.0 * 65535.0 / 2.0;
  constexpr double kScale = 1.7320508075688772 / 65536.0;  // sqrt(12 / 4) / 2^16
  return (sum - kMean) * kScale;
}

}  // namespace

ScanSimulator::ScanSimulator(const ScenarioConfig& config, const TruthModel& truth, const Tunnel& tunnel,
                             const std::vector<MeasuredTarget>& targets, Span span)
    : config_(config), truth_(truth), tunnel_(tunnel) {
  for (const MeasuredTarget& t : targets) targets_.push_back(&t.truth);
  std::sort(targets_.begin(), targets_.end(), [](const WallTarget* a, const WallTarget* b) { return a->s < b->s; });
  R_body_scanner_ = R_parent_from_mounting(config.calibration.scanner_boresight);
  const int n = config.scan_points_per_profile;
  const double half_gap = 0.5 * (kTwoPi - config.scanner.field_of_view_rad);
  for (int j = 0; j < n; ++j) {
    const double a = -kPi + kTwoPi * j / n;  // begins straight up, where the angle wraps
    if (std::abs(a) < half_gap) continue;
    beams_.push_back({j, a, beam_direction(a), beam_direction_rate(a)});
  }
  profile_dt_ = 1.0 / config.scan_profiles_per_s;
  point_dt_ = profile_dt_ / n;
  pose_dt_ = std::min(config.truth.trajectory_interval_s, 0.001);
  // SPEC 2: survey time = scanner time + offset (the true offset here).
  scan_begin_scanner_s_ = span.begin_s - config.calibration.scanner_time_offset_s;
  const double length = std::max(0.0, span.end_s - span.begin_s);
  profiles_ = static_cast<std::uint64_t>(std::floor(length / profile_dt_ + 1e-9));
}

RayHit ScanSimulator::cast_true(double t, double angle) const {
  const Pose p = truth_.pose(t);
  const Vec3 origin = p.position_nav + p.R_nav_body * config_.calibration.scanner_lever_arm_body;
  const Vec3 dir = p.R_nav_body * R_body_scanner_ * beam_direction(angle);
  const TunnelFrame frame = tunnel_.frame(truth_.alignment_s(t) + config_.calibration.scanner_lever_arm_body.x());
  std::vector<const WallTarget*> near;
  for (const WallTarget* w : targets_) {
    if (std::abs(w->s - frame.s) < 1.0) near.push_back(w);
  }
  return tunnel_.cast(frame, origin, dir, near, 0.5 * 0.15);
}

void ScanSimulator::simulate(std::uint64_t first, std::uint64_t count, std::vector<LasPoint>& out) const {
  if (count == 0 || beams_.empty()) return;
  const double offset = config_.calibration.scanner_time_offset_s;
  const double t0 = scan_begin_scanner_s_ + static_cast<double>(first) * profile_dt_ + offset;
  const double t1 = t0 + static_cast<double>(count) * profile_dt_;
  const auto k0 = static_cast<std::int64_t>(std::floor(t0 / pose_dt_));
  const auto k1 = static_cast<std::int64_t>(std::ceil(t1 / pose_dt_)) + 1;
  std::vector<GridPose> grid;
  std::vector<TunnelFrame> frames;
  grid.reserve(static_cast<std::size_t>(k1 - k0 + 1));
  frames.reserve(grid.capacity());
  const Vec3& lever = config_.calibration.scanner_lever_arm_body;
  for (std::int64_t k = k0; k <= k1; ++k) {
    const double t = static_cast<double>(k) * pose_dt_;
    const Pose p = truth_.pose(t);
    grid.push_back({p.position_nav + p.R_nav_body * lever, p.R_nav_body * R_body_scanner_});
    // A cross-section every kFrameStride poses (a few mm of travel): the cast bends the
    // axis through it, so the hit may lie a few cm away along the tunnel.
    if ((k - k0) % kFrameStride == 0) frames.push_back(tunnel_.frame(truth_.alignment_s(t) + lever.x()));
  }
  std::vector<const WallTarget*> near;
  for (const WallTarget* w : targets_) {
    if (w->s > frames.front().s - 1.0 && w->s < frames.back().s + 1.0) near.push_back(w);
  }
  const TunnelConfig& tc = tunnel_.config();
  const ScannerConfig& sc = config_.scanner;
  // The noise of a chunk depends only on the seed and its first profile: the same
  // points whatever the number of threads.
  std::mt19937_64 rng(stream_seed(config_.seed, Stream::Scan, first));
  std::normal_distribution<double> n(0.0, 1.0);
  const double target_radius = 0.075;
  out.reserve(out.size() + count * beams_.size());
  for (std::uint64_t prof = first; prof < first + count; ++prof) {
    const double t_profile_scanner = scan_begin_scanner_s_ + static_cast<double>(prof) * profile_dt_;
    for (const Beam& beam : beams_) {
      const double t_scanner = t_profile_scanner + beam.index * point_dt_;
      const double t = t_scanner + offset;
      const double kf = t / pose_dt_;
      std::int64_t k = static_cast<std::int64_t>(std::floor(kf));
      k = std::clamp<std::int64_t>(k, k0, k1 - 1);
      const double w = kf - static_cast<double>(k);
      const std::size_t i = static_cast<std::size_t>(k - k0);
      const GridPose& a = grid[i];
      const GridPose& b = grid[i + 1];
      const Vec3 origin = a.origin_nav + w * (b.origin_nav - a.origin_nav);
      const Mat3 R = a.R_nav_scanner + w * (b.R_nav_scanner - a.R_nav_scanner);
      const Vec3 dir = R * beam.direction_scanner;
      const RayHit hit = tunnel_.cast(frames[i / kFrameStride], origin, dir, near, target_radius);
      const double range_noise = sc.range_noise_m * n(rng);
      const double angle_noise = sc.angle_noise_rad * quick_normal(rng);
      const double intensity_noise = tc.intensity_noise * quick_normal(rng);
      if (hit.surface == Surface::None) continue;
      const double range = hit.range_m + range_noise;
      if (range < sc.min_range_m || range > sc.max_range_m) continue;
      double intensity = 0.0;
      switch (hit.surface) {
        case Surface::Target:
          intensity = std::clamp(tc.target_intensity * (0.95 + 0.05 * hit.cos_incidence) + intensity_noise, 52000.0,
                                 65535.0);
          break;
        case Surface::Bed:
          intensity = tc.bed_intensity * (0.3 + 0.7 * hit.cos_incidence) + intensity_noise;
          break;
        case Surface::Joint:
          intensity = tc.joint_intensity * (0.3 + 0.7 * hit.cos_incidence) + intensity_noise;
          break;
        default:
          intensity = tc.wall_intensity * (0.3 + 0.7 * hit.cos_incidence) + intensity_noise;
          break;
      }
      if (hit.surface != Surface::Target) intensity = std::clamp(intensity, 1.0, 45000.0);
      // The angle encoder error: first order in the (1e-5 rad) noise, error below 1e-9 m.
      const Vec3 p = range * (beam.direction_scanner + angle_noise * beam.direction_rate);
      LasPoint pt;
      pt.x = p.x();
      pt.y = p.y();
      pt.z = p.z();
      pt.gps_time = t_scanner;
      pt.intensity = static_cast<std::uint16_t>(std::lround(intensity));
      pt.scan_angle_deg = static_cast<float>(rad_to_deg(beam.angle_rad));
      out.push_back(pt);
    }
  }
}

LasWriterOptions scan_writer_options() {
  LasWriterOptions options;
  options.offset_given = true;  // scanner frame: small coordinates around 0
  options.offset = Vec3::Zero();
  options.generating_software = "tmls simulate";
  return options;
}

std::uint64_t write_scan_las(const ScenarioConfig& c, const TruthModel& truth, const Tunnel& tunnel,
                             const std::vector<MeasuredTarget>& targets, Span span, const std::filesystem::path& path,
                             Feedback& feedback) {
  const ScanSimulator scanner(c, truth, tunnel, targets, span);
  LasWriter writer(path, scan_writer_options());
  const std::uint64_t profiles = scanner.profile_count();
  const std::uint64_t chunks = (profiles + kProfilesPerChunk - 1) / kProfilesPerChunk;
  ProgressScope progress(feedback, "scan", profiles * scanner.beams_per_profile());
  std::uint64_t next = 0;
  const unsigned threads = std::max(2u, std::thread::hardware_concurrency());
  // Chunks are simulated in parallel and written in order; at most 2 per thread in
  // flight, so memory stays at a few tens of MB whatever the length.
  tbb::parallel_pipeline(
      2 * threads,
      tbb::make_filter<void, std::uint64_t>(tbb::filter_mode::serial_in_order,
                                            [&](tbb::flow_control& fc) -> std::uint64_t {
                                              if (next >= chunks) {
                                                fc.stop();
                                                return 0;
                                              }
                                              return next++;
                                            }) &
          tbb::make_filter<std::uint64_t, std::shared_ptr<std::vector<LasPoint>>>(
              tbb::filter_mode::parallel,
              [&](std::uint64_t chunk) {
                auto points = std::make_shared<std::vector<LasPoint>>();
                const std::uint64_t first = chunk * kProfilesPerChunk;
                scanner.simulate(first, std::min(kProfilesPerChunk, profiles - first), *points);
                return points;
              }) &
          tbb::make_filter<std::shared_ptr<std::vector<LasPoint>>, void>(
              tbb::filter_mode::serial_in_order, [&](const std::shared_ptr<std::vector<LasPoint>>& points) {
                writer.write(std::span<const LasPoint>(points->data(), points->size()));
                progress.update(writer.count());
              }));
  const std::uint64_t n = writer.count();
  writer.close();
  return n;
}

}  // namespace tmls::sim

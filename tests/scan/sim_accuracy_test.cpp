// Accuracy on the simulator's paper-260m survey against its
// truth (SPEC 4): extracted target centres, check targets found in the cloud, and the
// per-point error. Figures are printed for the closing note (docs/pointcloud.md).
//
// The scan is thinned to 2000 beams per turn (0.18 deg, ~8 mm on the wall; the
// scenario has 10000) to keep the suite near a minute; 55 profiles/s as the scenario.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>

#include "tmls/core/angles.hpp"
#include "tmls/io/las.hpp"
#include "tmls/io/survey.hpp"
#include "tmls/nav/dead_reckoning.hpp"
#include "tmls/nav/solver.hpp"
#include "tmls/scan/cloud.hpp"
#include "tmls/scan/georeference.hpp"
#include "tmls/scan/targets.hpp"
#include "tmls/sim/simulator.hpp"
#include "synthetic_tunnel.hpp"

namespace tmls::scan {
namespace {

struct TruthTarget {
  Vec3 centre_nav;
  double crossing_time_s;
};

std::map<std::string, TruthTarget> read_truth_targets(const std::filesystem::path& path) {
  // truth/targets.csv: id, east_m, north_m, height_m, role, chainage_m, side, crossing_time_s
  std::map<std::string, TruthTarget> out;
  const std::vector<Target> targets = read_targets_csv(path);
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line.starts_with("id,")) continue;
    std::vector<std::string> f;
    std::size_t a = 0;
    for (std::size_t b; (b = line.find(',', a)) != std::string::npos; a = b + 1) f.push_back(line.substr(a, b - a));
    f.push_back(line.substr(a));
    out[f[0]] = {Vec3(std::stod(f[1]), std::stod(f[2]), std::stod(f[3])), std::stod(f[7])};
  }
  EXPECT_EQ(out.size(), targets.size());
  return out;
}

class SimAccuracySlow : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::filesystem::path(testing::test_dir("paper260"));
    scenario_ = new sim::ScenarioConfig(sim::make_scenario("paper-260m", 1));
    scenario_->scan_points_per_profile = 2000;
    scenario_->write_calibration_files = false;
    summary_ = new sim::SimulationSummary(sim::simulate_survey(*scenario_, *dir_));
    config_ = new SurveyConfig(read_survey_config(summary_->survey_dir));
    data_ = new SurveyData(read_survey_data(*config_));
    truth_ = new Trajectory(read_reference_csv(summary_->truth_dir / "trajectory.csv"));
    truth_targets_ = new std::map<std::string, TruthTarget>(read_truth_targets(summary_->truth_dir / "targets.csv"));
    coarse_ = new Trajectory(nav::dead_reckon(*config_, *data_));
    extraction_ = new ExtractionResult(extract_targets(*config_, *data_, *coarse_));
  }
  static void TearDownTestSuite() {
    std::filesystem::remove_all(*dir_);
    delete extraction_;
    delete coarse_;
    delete truth_targets_;
    delete truth_;
    delete data_;
    delete config_;
    delete summary_;
    delete scenario_;
    delete dir_;
  }

  // The calibration the simulator's sensors obey (params.toml [calibration]).
  static Calibration true_calibration() {
    Calibration c = config_->calibration;
    c.scanner_lever_arm_body = scenario_->calibration.scanner_lever_arm_body;
    c.scanner_boresight = scenario_->calibration.scanner_boresight;
    c.scanner_time_offset_s = scenario_->calibration.scanner_time_offset_s;
    return c;
  }

  static std::filesystem::path* dir_;
  static sim::ScenarioConfig* scenario_;
  static sim::SimulationSummary* summary_;
  static SurveyConfig* config_;
  static SurveyData* data_;
  static Trajectory* truth_;
  static std::map<std::string, TruthTarget>* truth_targets_;
  static Trajectory* coarse_;
  static ExtractionResult* extraction_;
};
std::filesystem::path* SimAccuracySlow::dir_ = nullptr;
sim::ScenarioConfig* SimAccuracySlow::scenario_ = nullptr;
sim::SimulationSummary* SimAccuracySlow::summary_ = nullptr;
SurveyConfig* SimAccuracySlow::config_ = nullptr;
SurveyData* SimAccuracySlow::data_ = nullptr;
Trajectory* SimAccuracySlow::truth_ = nullptr;
std::map<std::string, TruthTarget>* SimAccuracySlow::truth_targets_ = nullptr;
Trajectory* SimAccuracySlow::coarse_ = nullptr;
ExtractionResult* SimAccuracySlow::extraction_ = nullptr;




// Per-point error: our position of every scan point minus its position from the exact
// trajectory and calibration (the same measured range and angle).
struct PointErrorStats {
  std::uint64_t n = 0;
  double sum = 0, sum2 = 0, max = 0;
  void add(double e) {
    ++n;
    sum += e;
    sum2 += e * e;
    max = std::max(max, e);
  }
  double mean() const { return n ? sum / n : 0.0; }
  double rms() const { return n ? std::sqrt(sum2 / n) : 0.0; }
};

PointErrorStats per_point_error(const SurveyConfig& config, const Trajectory& ours, const Calibration& ours_cal,
                                const Trajectory& truth, const Calibration& true_cal) {
  const Georeferencer a(ours, ours_cal), b(truth, true_cal);
  Georeferencer::Cursor ca, cb;
  PointErrorStats s;
  LasReader reader(config.files.scan.front());
  std::vector<LasPoint> chunk;
  while (reader.read(chunk, 1 << 18) > 0) {
    for (const LasPoint& p : chunk) {
      const Vec3 ps(p.x, p.y, p.z);
      s.add((a.to_nav(p.gps_time, ps, ca) - b.to_nav(p.gps_time, ps, cb)).norm());
    }
  }
  return s;
}



// One test case: ctest runs each case in its own process, and each would simulate
// the survey again.
TEST_F(SimAccuracySlow, Paper260m) {
  {  // EveryTargetExtractedAndMatchedFromTheDeadReckoning
    SCOPED_TRACE("EveryTargetExtractedAndMatchedFromTheDeadReckoning");

  // The dead reckoning starts at (0, 0, 0): the matching has to find the offset.
  std::map<std::string, int> seen;
  for (const ExtractedTarget& f : extraction_->found) ++seen[f.id];
  for (const Target& t : data_->targets) EXPECT_EQ(seen[t.id], 1) << t.id;
  EXPECT_EQ(extraction_->found.size(), data_->targets.size());
  for (const ExtractedTarget& u : extraction_->unmatched) {
    ADD_FAILURE() << "unmatched cluster at t = " << u.time_s << " (" << u.problem << "), " << u.points << " points";
  }
  fmt::print("extraction: {} points read, {} bright, {} found, {} unmatched, {} noise clusters\n",
             extraction_->points_read, extraction_->bright_points, extraction_->found.size(),
             extraction_->unmatched.size(), extraction_->small_clusters);
  }
  {  // ExtractedCentresWithinTwoMillimetresOfTruth
    SCOPED_TRACE("ExtractedCentresWithinTwoMillimetresOfTruth");

  // Issue 5 item 1: the centre within 2 mm of the truth (1 sigma). Placed with the
  // true trajectory and the true calibration, so only the extraction's error is left.
  const Calibration cal = true_calibration();
  double ss[3] = {0, 0, 0};
  int n = 0;
  for (const ExtractedTarget& f : extraction_->found) {
    const TruthTarget& truth = truth_targets_->at(f.id);
    const Vec3 found = georeference_point(*truth_, cal, f.time_s, f.position_scanner);
    const Vec3 d = found - truth.centre_nav;
    fmt::print("  {:4} d = ({:+.4f}, {:+.4f}, {:+.4f}) m, {} points, {} profiles, fit rms {:.4f} m, crossing {:+.4f} s\n",
               f.id, d.x(), d.y(), d.z(), f.points, f.profiles, f.fit_residual_m,
               f.time_s + cal.scanner_time_offset_s - truth.crossing_time_s);
    EXPECT_LT(d.norm(), 0.006) << f.id;
    // The crossing time: the along-track error at 1 m/s.
    EXPECT_NEAR(f.time_s + cal.scanner_time_offset_s, truth.crossing_time_s, 0.006) << f.id;
    for (int a = 0; a < 3; ++a) ss[a] += d[a] * d[a];
    ++n;
  }
  ASSERT_GT(n, 0);
  for (int a = 0; a < 3; ++a) {
    const double rms = std::sqrt(ss[a] / n);
    fmt::print("extracted centre error RMS axis {}: {:.4f} m\n", "ENU"[a], rms);
    EXPECT_LT(rms, 0.002);
  }
  }
  {  // CheckTargetsInTheCloudWithinFiveMillimetres
    SCOPED_TRACE("CheckTargetsInTheCloudWithinFiveMillimetres");

  // Issue 5 item 6, the pipeline's path: the estimator's trajectory from the extracted
  // control observations, nominal calibration (survey.toml), centres placed like
  // every cloud point.
  std::vector<TargetObservation> controls;
  for (const TargetObservation& o : extraction_->observations) {
    for (const Target& t : data_->targets) {
      if (t.id == o.id && t.role == TargetRole::Control) controls.push_back(o);
    }
  }
  const nav::SolverResult solved = nav::solve_trajectory(*config_, *data_, controls, nav::SolverOptions{});
  ASSERT_FALSE(solved.trajectory.empty());
  double h_sum = 0, v_sum = 0, h_max = 0, v_max = 0;
  int n = 0;
  for (const ExtractedTarget& f : extraction_->found) {
    const Target* target = nullptr;
    for (const Target& t : data_->targets) {
      if (t.id == f.id) target = &t;
    }
    ASSERT_NE(target, nullptr);
    if (target->role != TargetRole::Check) continue;
    const Vec3 found = georeference_point(solved.trajectory, config_->calibration, f.time_s, f.position_scanner);
    const Vec3 d = found - truth_targets_->at(f.id).centre_nav;
    const double h = std::hypot(d.x(), d.y()), v = std::fabs(d.z());
    fmt::print("  check {:4} horizontal {:.4f} m vertical {:.4f} m\n", f.id, h, v);
    h_sum += h;
    v_sum += v;
    h_max = std::max(h_max, h);
    v_max = std::max(v_max, v);
    ++n;
  }
  ASSERT_EQ(n, 4);
  fmt::print("check targets: horizontal mean {:.4f} m (max {:.4f}), vertical mean {:.4f} m (max {:.4f})\n",
             h_sum / n, h_max, v_sum / n, v_max);
  EXPECT_LT(h_sum / n, 0.005);
  EXPECT_LT(v_sum / n, 0.005);
  }
  {  // PerPointErrorAgainstTruth
    SCOPED_TRACE("PerPointErrorAgainstTruth");

  const Calibration true_cal = true_calibration();
  // The estimator's trajectory and the nominal calibration: the figure for the note.
  std::vector<TargetObservation> controls;
  for (const TargetObservation& o : extraction_->observations) {
    for (const Target& t : data_->targets) {
      if (t.id == o.id && t.role == TargetRole::Control) controls.push_back(o);
    }
  }
  const nav::SolverResult solved = nav::solve_trajectory(*config_, *data_, controls, nav::SolverOptions{});
  const PointErrorStats cal_only = per_point_error(*config_, *truth_, config_->calibration, *truth_, true_cal);
  const PointErrorStats full = per_point_error(*config_, solved.trajectory, config_->calibration, *truth_, true_cal);
  fmt::print("per-point error, {} points: calibration only mean {:.4f} rms {:.4f} max {:.4f} m; "
             "estimated trajectory + nominal calibration mean {:.4f} rms {:.4f} max {:.4f} m\n",
             full.n, cal_only.mean(), cal_only.rms(), cal_only.max, full.mean(), full.rms(), full.max);
  EXPECT_EQ(full.n, summary_->scan_points);
  EXPECT_LT(full.rms(), 0.05);
  }
  {  // CloudKeepsEveryPoint
    SCOPED_TRACE("CloudKeepsEveryPoint");

  CloudOptions options;
  options.out_dir = *dir_ / "out";
  const CloudResult r = write_point_cloud(*config_, *truth_, options);
  EXPECT_EQ(r.points_in, summary_->scan_points);
  EXPECT_EQ(r.points_out, r.points_in);
  std::uint64_t sum = 0;
  for (std::uint64_t n : r.tile_points) sum += n;
  EXPECT_EQ(sum, r.points_in);
  ASSERT_GE(r.tiles.size(), 6u);  // 260 m in 50 m tiles
  EXPECT_EQ(r.tiles.front().filename(), "K0+000.las");
  fmt::print("cloud: {} points in {} tiles, {:.2f} s, {:.1f} M points/s\n", r.points_out, r.tiles.size(), r.seconds,
             r.points_in / r.seconds * 1e-6);
  }
}

}  // namespace
}  // namespace tmls::scan

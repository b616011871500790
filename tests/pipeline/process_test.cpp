// End-to-end: simulate a survey, process it, check the output folder against SPEC 3
// and the accuracy against the simulator's truth.
#include "tmls/pipeline/process.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <unistd.h>

#include "tmls/core/error.hpp"
#include "tmls/io/csv.hpp"
#include "tmls/io/las.hpp"
#include "tmls/io/survey.hpp"
#include "tmls/io/trajectory_csv.hpp"
#include "tmls/sim/simulator.hpp"

namespace tmls {
namespace {

namespace fs = std::filesystem;

// Per process: ctest runs each case in its own process, several at once.
fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::path(TMLS_BINARY_DIR) / "test-output" / (name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

nlohmann::json read_json(const fs::path& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

// One simulated paper-260m survey with a light scan, processed once for all the
// checks below. ctest runs every case in a process of its own, so the checks are
// sections of one case rather than cases of a fixture: the survey (about 300 MB)
// is made once, and removed at the end unless TMLS_KEEP_TEST_OUTPUT is set.
class ProcessPaper260Slow : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = new fs::path(fresh_dir("process-paper260"));
    sim::ScenarioConfig scenario = sim::make_scenario("paper-260m", 3);
    scenario.scan_profiles_per_s = 55.0;
    scenario.scan_points_per_profile = 800;
    scenario.write_target_observations = false;  // targets come from the scan
    sim::simulate_survey(scenario, *root_);
    pipeline::ProcessOptions options;
    options.survey = *root_ / "survey";
    options.out_dir = *root_ / "out";
    options.write_html = false;
    summary_ = new pipeline::ProcessSummary(pipeline::run_process(options));
  }
  static void TearDownTestSuite() {
    if (!std::getenv("TMLS_KEEP_TEST_OUTPUT")) fs::remove_all(*root_);
    delete summary_;
    delete root_;
  }
  void WritesTheSpecFiles();
  void NothingLost();
  void ReportJsonHasTheSpecFields();
  void ControlTargetsAreUsedAndChecksWithheld();
  void CheckTargetsAgreeWithTruth();
  void TrajectoryAgreesWithTruth();
  static fs::path* root_;
  static pipeline::ProcessSummary* summary_;
};
fs::path* ProcessPaper260Slow::root_ = nullptr;
pipeline::ProcessSummary* ProcessPaper260Slow::summary_ = nullptr;

void ProcessPaper260Slow::WritesTheSpecFiles() {
  const fs::path out = *root_ / "out";
  for (const char* f : {"trajectory.csv", "targets.csv", "report.json", "diagnostics/dead_reckoning.csv"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
  }
  EXPECT_TRUE(fs::exists(out / "cloud" / "K0+000.las"));
  // No temporary file is left behind.
  for (const auto& e : fs::recursive_directory_iterator(out)) {
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
  }
}

void ProcessPaper260Slow::NothingLost() {
  EXPECT_GT(summary_->points_in, 0u);
  EXPECT_EQ(summary_->points_in, summary_->points_out);
  std::uint64_t in_tiles = 0;
  for (const auto& e : fs::directory_iterator(*root_ / "out" / "cloud")) {
    LasReader reader(e.path());
    EXPECT_EQ(reader.header().point_format, 6);
    EXPECT_EQ(reader.header().version_minor, 4);
    in_tiles += reader.header().point_count;
  }
  EXPECT_EQ(in_tiles, summary_->points_out);
}

void ProcessPaper260Slow::ReportJsonHasTheSpecFields() {
  const auto j = read_json(*root_ / "out" / "report.json");
  for (const char* k : {"lateral_mean_abs_m", "lateral_max_abs_m", "vertical_mean_abs_m", "vertical_max_abs_m"}) {
    EXPECT_TRUE(j["trajectory"].contains(k)) << k;
  }
  EXPECT_TRUE(j["targets"]["control"]["used"].is_array());
  EXPECT_TRUE(j["targets"]["control"]["rejected"].is_array());
  for (const char* k : {"horizontal_mean_m", "vertical_mean_m", "found", "total"}) {
    EXPECT_TRUE(j["targets"]["check"].contains(k)) << k;
  }
  EXPECT_EQ(j["points"]["in"].get<std::uint64_t>(), summary_->points_in);
  EXPECT_EQ(j["points"]["out"].get<std::uint64_t>(), summary_->points_out);
  ASSERT_TRUE(j["stages"].is_array());
  std::set<std::string> names;
  for (const auto& s : j["stages"]) {
    names.insert(s["name"].get<std::string>());
    EXPECT_GE(s["seconds"].get<double>(), 0.0);
  }
  EXPECT_TRUE(names.count("trajectory estimation"));
  EXPECT_TRUE(names.count("point cloud"));
}

void ProcessPaper260Slow::ControlTargetsAreUsedAndChecksWithheld() {
  const std::vector<Target> targets = read_targets_csv(*root_ / "survey" / "targets.csv");
  std::set<std::string> controls, checks;
  for (const Target& t : targets) (t.role == TargetRole::Control ? controls : checks).insert(t.id);
  EXPECT_GE(summary_->controls_used.size(), 2u);
  for (const std::string& id : summary_->controls_used) {
    EXPECT_TRUE(controls.count(id)) << id << " is not a control target";
    EXPECT_FALSE(checks.count(id)) << "check target " << id << " entered the estimation";
  }
}

// Issue 5 item 6: check-target centres found in the generated cloud within 5 mm mean
// horizontal and 5 mm mean vertical of their true positions.
void ProcessPaper260Slow::CheckTargetsAgreeWithTruth() {
  std::map<std::string, Vec3> truth;
  {
    CsvReader csv(*root_ / "truth" / "targets.csv", {"id", "east_m", "north_m", "height_m"});
    while (csv.next()) truth[std::string(csv.text(0))] = Vec3(csv.number(1), csv.number(2), csv.number(3));
  }
  CsvReader csv(*root_ / "out" / "targets.csv", {"id", "role", "status", "east_m", "north_m", "height_m"});
  double h_sum = 0, v_sum = 0;
  int n = 0;
  while (csv.next()) {
    if (csv.text(2) != "check") continue;
    const Vec3 found(csv.number(3), csv.number(4), csv.number(5));
    const Vec3 d = found - truth.at(std::string(csv.text(0)));
    h_sum += std::hypot(d.x(), d.y());
    v_sum += std::fabs(d.z());
    ++n;
  }
  ASSERT_GT(n, 0);
  EXPECT_LT(h_sum / n, 0.005);
  EXPECT_LT(v_sum / n, 0.005);
}

void ProcessPaper260Slow::TrajectoryAgreesWithTruth() {
  const Trajectory estimate = read_trajectory_csv(*root_ / "out" / "trajectory.csv");
  const Trajectory truth = read_reference_csv(*root_ / "truth" / "trajectory.csv");
  ASSERT_TRUE(estimate.has_sigma());
  double lateral_sum = 0, vertical_sum = 0;
  int n = 0;
  std::size_t hint = 0;
  for (std::size_t k = 0; k < estimate.size(); k += 50) {
    const Pose ref = interpolate_pose(truth, estimate.time_s[k], &hint);
    const Vec3 d = estimate.position_nav[k] - ref.position_nav;
    Vec3 left = ref.R_nav_body.col(1);
    left.z() = 0;
    left.normalize();
    lateral_sum += std::fabs(d.dot(left));
    vertical_sum += std::fabs(d.z());
    ++n;
  }
  EXPECT_LT(lateral_sum / n, 0.005);
  EXPECT_LT(vertical_sum / n, 0.005);
}

TEST_F(ProcessPaper260Slow, OutputFolderMeetsSpecAndTruth) {
  {
    SCOPED_TRACE("spec files");
    WritesTheSpecFiles();
  }
  {
    SCOPED_TRACE("nothing lost");
    NothingLost();
  }
  {
    SCOPED_TRACE("report.json");
    ReportJsonHasTheSpecFields();
  }
  {
    SCOPED_TRACE("controls and checks");
    ControlTargetsAreUsedAndChecksWithheld();
  }
  {
    SCOPED_TRACE("check targets against truth");
    CheckTargetsAgreeWithTruth();
  }
  {
    SCOPED_TRACE("trajectory against truth");
    TrajectoryAgreesWithTruth();
  }
}

// A survey whose INS re-aligns mid-way (scenarios/heading-step.toml: 0.1 deg at
// chainage 132.5 m), without a scan: report.json names the heading step in
// adjustment.steps with its chainage and size, and a warning names it in K notation;
// the odometer's wheel slips are there too.
TEST(ProcessSlow, HeadingStepInReportJson) {
  const fs::path root = fresh_dir("process-heading-step");
  sim::ScenarioConfig scenario = sim::make_scenario("paper-260m", 1);
  sim::apply_scenario_file(scenario, fs::path(TMLS_SOURCE_DIR) / "scenarios" / "heading-step.toml");
  scenario.write_scan = false;
  scenario.write_target_observations = true;
  scenario.write_calibration_files = false;
  sim::simulate_survey(scenario, root);
  pipeline::ProcessOptions options;
  options.survey = root / "survey";
  options.out_dir = root / "out";
  options.write_html = false;
  pipeline::run_process(options);
  const auto j = read_json(root / "out" / "report.json");
  const auto& steps = j["adjustment"]["steps"];
  ASSERT_TRUE(steps.is_array());
  int found = 0;
  for (const auto& st : steps) {
    if (st["kind"] != "heading_step") continue;
    ++found;
    EXPECT_NEAR(st["chainage_m"].get<double>(), 132.5, 0.3);  // dead-reckoning chainage
    EXPECT_NEAR(st["size_deg"].get<double>(), 0.1, 3.0 * st["sigma_deg"].get<double>());
    EXPECT_GT(st["time_s"].get<double>(), 0.0);
  }
  EXPECT_EQ(found, 1);
  // The realistic trolley's wheel slips (a spin at the start, a skid at the stop, one
  // on a wet rail), found in the odometer (docs/estimator.md section 15).
  int slips = 0;
  for (const auto& st : steps) {
    if (st["kind"] != "odometer_slip") continue;
    ++slips;
    EXPECT_GE(std::abs(st["size_m"].get<double>()), 0.005);
    EXPECT_GT(st["sigma_m"].get<double>(), 0.0);
    EXPECT_LT(st["sigma_m"].get<double>(), 0.0005);
  }
  EXPECT_EQ(slips, 3);
  EXPECT_TRUE(j["targets"]["control"]["rejected"].empty());
  bool named = false;
  for (const auto& w : j["warnings"])
    named = named || (w.get<std::string>().find("INS heading step") != std::string::npos &&
                      w.get<std::string>().find("K0+13") != std::string::npos);
  EXPECT_TRUE(named);
  if (!std::getenv("TMLS_KEEP_TEST_OUTPUT")) fs::remove_all(root);
}

TEST(Process, MissingSurveyIsBadInput) {
  pipeline::ProcessOptions options;
  options.survey = fresh_dir("process-missing") / "nothing-here";
  options.out_dir = fresh_dir("process-missing-out");
  EXPECT_THROW(pipeline::run_process(options), InputError);
}

TEST(Process, OptionsValidate) {
  pipeline::ProcessOptions options;
  std::string error;
  EXPECT_FALSE(options.validate(&error));
  options.survey = "s";
  options.out_dir = "o";
  options.tile_length_m = -1;
  EXPECT_FALSE(options.validate(&error));
  EXPECT_NE(error.find("tile"), std::string::npos);
}

}  // namespace
}  // namespace tmls

// The odometer lever arm against a survey from an outside generator (SPEC 2:
// ds = ds_wheel - y d(heading)): sample40-rail has its wheel on the left rail
// (odometer_lever_arm_m = [0, 0.75, 0]) through a curve to the left, where the wheel
// counts about 49 mm less than the track centre.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "tmls/io/survey.hpp"
#include "tmls/nav/dead_reckoning.hpp"

namespace tmls::nav {
namespace {

namespace fs = std::filesystem;

const fs::path kSample = fs::path(TMLS_TEST_DATA_DIR) / "samples" / "sample40-rail";

// Length of the true track-centre path (the truth trajectory at 1 kHz).
double truth_length(const Trajectory& truth) {
  double s = 0.0;
  for (std::size_t i = 1; i < truth.size(); ++i) s += (truth.position_nav[i] - truth.position_nav[i - 1]).norm();
  return s;
}

// The generator's odometer scale error (truth/params.toml): its odometer reads long,
// measured = (1 + k) true.
double truth_scale_error() {
  std::ifstream in(kSample / "truth" / "params.toml");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("odometer_scale_error", 0) == 0) return std::stod(line.substr(line.find('=') + 1));
  ADD_FAILURE() << "no odometer_scale_error in params.toml";
  return 0.0;
}

TEST(Sample40Rail, DeadReckoningCountsTheTrackCentreFromTheWheelOnTheLeftRail) {
  const SurveyConfig config = read_survey_config(kSample / "survey");
  ASSERT_DOUBLE_EQ(config.calibration.odometer_lever_arm_body.y(), 0.75);
  const SurveyData data = read_survey_data(config);
  const Trajectory truth = read_reference_csv(kSample / "truth" / "trajectory.csv");
  const double k = truth_scale_error();
  const double length = truth_length(truth);
  auto dr_length = [&](const SurveyConfig& c) {
    const Trajectory dr = dead_reckon(c, data);
    return (dr.chainage_m.back() - dr.chainage_m.front()) / (1.0 + k);
  };
  // With the lever arm the dead reckoning's distance is the track centre's (the INS
  // attitude errors and the odometer's steps leave under 2 mm over 42 m).
  EXPECT_NEAR(dr_length(config), length, 0.0025);
  // The wheel alone counts ~49 mm less; the opposite sign would give ~49 mm more.
  SurveyConfig wheel = config;
  wheel.calibration.odometer_lever_arm_body = Vec3::Zero();
  EXPECT_NEAR(dr_length(wheel) - length, -0.049, 0.005);
  SurveyConfig flipped = config;
  flipped.calibration.odometer_lever_arm_body.y() = -0.75;
  EXPECT_NEAR(dr_length(flipped) - length, -0.098, 0.008);
}

}  // namespace
}  // namespace tmls::nav

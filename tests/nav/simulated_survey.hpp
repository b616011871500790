#pragma once
// A simulated survey for the estimator's tests: the simulator writes it (no scan; the
// target observations as manual picks) into a scratch folder of the running test,
// which is read back and removed (hundreds of MB for metro-2km). ctest runs the tests
// of a file side by side, so each test has its own folder.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "tmls/io/survey.hpp"
#include "tmls/sim/simulator.hpp"

namespace tmls::nav::testing {

struct SimulatedSurvey {
  SurveyConfig config;
  SurveyData data;
  Trajectory truth;
};

// `folder` names the scratch folder under TMLS_BINARY_DIR; `tag` tells the runs of one
// test apart (scenario and seed, say).
inline SimulatedSurvey simulate_for_test(sim::ScenarioConfig c, const std::string& folder, const std::string& tag) {
  const std::string test = ::testing::UnitTest::GetInstance()->current_test_info()->name();
  const std::filesystem::path out = std::filesystem::path(TMLS_BINARY_DIR) / folder / (test + "-" + tag);
  c.write_scan = false;
  c.write_target_observations = true;
  c.write_calibration_files = false;
  const sim::SimulationSummary sum = sim::simulate_survey(c, out);
  SimulatedSurvey r;
  r.config = read_survey_config(sum.survey_dir);
  r.data = read_survey_data(r.config);
  r.truth = read_reference_csv(sum.truth_dir / "trajectory.csv");
  std::filesystem::remove_all(out);
  return r;
}

}  // namespace tmls::nav::testing

// Target extraction end to end on the synthetic tunnel (tests/scan/synthetic_tunnel.hpp):
// scan.las in, matched observations out, against exact truth.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "synthetic_tunnel.hpp"
#include "tmls/core/angles.hpp"
#include "tmls/core/error.hpp"
#include "tmls/io/las.hpp"
#include "tmls/scan/targets.hpp"

namespace tmls::scan {
namespace {

using testing::SyntheticTunnel;
using testing::WallDisc;

SyntheticTunnel tunnel_with_targets() {
  SyntheticTunnel t;
  t.discs = {{"T1", 1.5, deg_to_rad(-75.0), 0.15},   // left wall
             {"T2", 1.9, deg_to_rad(70.0), 0.15},    // right wall
             {"T3", 3.6, deg_to_rad(-100.0), 0.15},  // left, above the axis
             {"SIGN", 4.6, deg_to_rad(95.0), 0.45}}; // a reflective sign: bright, not a target
  return t;
}

// A coarse trajectory in another frame: turned by `turn` about Up around the start and
// shifted, as a dead reckoning that started at an arbitrary origin and heading.
Trajectory moved(const Trajectory& t, double turn, const Vec3& shift) {
  Trajectory out = t;
  const Mat3 R = rot_z(-turn);  // clockwise seen from Up: heading grows by `turn`
  for (std::size_t k = 0; k < t.size(); ++k) {
    out.position_nav[k] = R * (t.position_nav[k] - t.position_nav[0]) + shift;
    out.attitude[k].heading = wrap_two_pi(t.attitude[k].heading + turn);
  }
  return out;
}

class Extraction : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::filesystem::path(testing::test_dir("extraction"));
    tunnel_ = new SyntheticTunnel(tunnel_with_targets());
    tunnel_->write_scan(*dir_ / "scan.las");
  }
  static void TearDownTestSuite() {
    std::filesystem::remove_all(*dir_);
    delete dir_;
    delete tunnel_;
  }
  static std::filesystem::path* dir_;
  static SyntheticTunnel* tunnel_;

  SurveyData data() const {
    SurveyData d;
    std::vector<Target> all = tunnel_->targets();
    all.pop_back();  // SIGN is not in targets.csv
    all[1].role = TargetRole::Check;
    d.targets = all;
    return d;
  }

  void expect_truth(const ExtractionResult& r) const {
    ASSERT_EQ(r.found.size(), 3u);
    ASSERT_EQ(r.observations.size(), 3u);
    for (const ExtractedTarget& f : r.found) {
      const WallDisc* d = nullptr;
      for (const WallDisc& w : tunnel_->discs) {
        if (w.id == f.id) d = &w;
      }
      ASSERT_NE(d, nullptr) << f.id;
      const Vec3 truth = tunnel_->disc_centre_scanner(*d);
      EXPECT_LT((f.position_scanner - truth).norm(), 0.002) << f.id << ": " << f.position_scanner.transpose()
                                                            << " vs " << truth.transpose();
      EXPECT_NEAR(f.position_scanner.x(), 0.0, 1e-5) << "SPEC 2: the profile plane contains the centre";
      // The crossing time: along-track error / speed.
      EXPECT_NEAR(f.time_s, tunnel_->crossing_scanner_time(*d), 0.002 / tunnel_->speed_m_s) << f.id;
      EXPECT_GT(f.points, 100);
      EXPECT_GE(f.profiles, 6);
      EXPECT_GT(f.fit_residual_m, 0.0);
      EXPECT_LT(f.fit_residual_m, 0.004);
    }
    // The sign: a bright cluster that matches nothing, listed.
    ASSERT_EQ(r.unmatched.size(), 1u);
    EXPECT_TRUE(r.unmatched[0].id.empty());
    EXPECT_FALSE(r.unmatched[0].problem.empty());
  }
};
std::filesystem::path* Extraction::dir_ = nullptr;
SyntheticTunnel* Extraction::tunnel_ = nullptr;

TEST_F(Extraction, CentresWithinTwoMillimetresWithTheTrueTrajectory) {
  const SurveyConfig config = tunnel_->config(*dir_ / "scan.las");
  const ExtractionResult r = extract_targets(config, data(), tunnel_->trajectory());
  expect_truth(r);
}

TEST_F(Extraction, CoarseTrajectoryWithArbitraryOriginAndHeading) {
  // Dead reckoning started at (0, 0, 0) heading 0 while the trolley pointed at 30 deg:
  // the centres in s are the same, the ids found through the matching.
  const SurveyConfig config = tunnel_->config(*dir_ / "scan.las");
  const Trajectory coarse = moved(tunnel_->trajectory(), deg_to_rad(-30.0), Vec3::Zero());
  const ExtractionResult r = extract_targets(config, data(), coarse);
  expect_truth(r);
  EXPECT_NEAR(wrap_pi(r.coarse_to_control.rotation_rad), deg_to_rad(-30.0), 0.01);
}

TEST_F(Extraction, NoTargetAboveTheThresholdFindsNothing) {
  SurveyConfig config = tunnel_->config(*dir_ / "scan.las");
  config.targets.min_intensity = 65000;
  const ExtractionResult r = extract_targets(config, data(), tunnel_->trajectory());
  EXPECT_TRUE(r.found.empty());
  EXPECT_TRUE(r.unmatched.empty());
  EXPECT_EQ(r.bright_points, 0u);
  EXPECT_GT(r.points_read, 1'000'000u);
}

// Scans as exporters write them: blocks out of time order, over two files listed in
// the wrong order. Blocks of a prime size split profiles anywhere; blocks of whole
// profiles split them where the angle wraps, as a tile-wise export does. Either way
// the same clusters, so the same centres as from the time-ordered scan.
TEST_F(Extraction, PointsInAnyOrderGiveTheSameTargets) {
  const SurveyConfig ordered = tunnel_->config(*dir_ / "scan.las");
  const ExtractionResult reference = extract_targets(ordered, data(), tunnel_->trajectory());
  const std::vector<LasPoint> all = testing::read_scan(*dir_ / "scan.las");
  for (const std::size_t block : {std::size_t{7919}, static_cast<std::size_t>(3 * tunnel_->points_per_profile)}) {
    SCOPED_TRACE(block);
    const std::filesystem::path a = *dir_ / "odd.las", b = *dir_ / "even.las";
    testing::write_blocks_back_to_front(all, block, a, b);
    SurveyConfig shuffled = ordered;
    shuffled.files.scan = {a, b};
    const ExtractionResult r = extract_targets(shuffled, data(), tunnel_->trajectory());
    expect_truth(r);
    EXPECT_EQ(r.bright_points, reference.bright_points);
    // Every record decoded counts: the time-ordered pass up to the first step back in
    // time, then the whole scan.
    EXPECT_GT(r.points_read, reference.points_read);
    EXPECT_LT(r.points_read, 2 * reference.points_read);
    EXPECT_EQ(r.windows, 0);
    ASSERT_EQ(r.found.size(), reference.found.size());
    for (std::size_t k = 0; k < r.found.size(); ++k) {
      EXPECT_EQ(r.found[k].id, reference.found[k].id);
      EXPECT_EQ(r.found[k].points, reference.found[k].points);
      EXPECT_EQ(r.found[k].profiles, reference.found[k].profiles);
      EXPECT_LT((r.found[k].position_scanner - reference.found[k].position_scanner).norm(), 1e-9);
    }
  }
}

TEST_F(Extraction, ScanTimesMissingTheInsNameBothSpansAndTheCause) {
  SurveyConfig config = tunnel_->config(*dir_ / "scan.las");
  config.calibration.scanner_time_offset_s += 86400.0;  // a day off
  SurveyData d = data();
  d.imu.time_s = DecimalColumn{};
  for (double t : tunnel_->trajectory().time_s) d.imu.time_s.push_back(t);
  try {
    extract_targets(config, d, tunnel_->trajectory());
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_THAT(m, ::testing::HasSubstr("scan.las"));
    EXPECT_THAT(m, ::testing::HasSubstr("do not overlap the INS's ["));
    EXPECT_THAT(m, ::testing::HasSubstr("wrong scanner_time_offset_s"));
  }
}

}  // namespace
}  // namespace tmls::scan

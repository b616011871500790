// Target extraction reading only near the targets (docs/pointcloud.md "Reading only
// near the targets"), on a 40 m synthetic tunnel: the same result as the whole scan
// from a fraction of its points; out of time order, the whole scan and still the
// targets; the window planning itself on a straight track.
#include <gtest/gtest.h>

#include <cmath>

#include "synthetic_tunnel.hpp"
#include "tmls/core/angles.hpp"
#include "tmls/io/las.hpp"
#include "tmls/scan/target_windows.hpp"
#include "tmls/scan/targets.hpp"

namespace tmls::scan {
namespace {

using testing::SyntheticTunnel;

// Three targets close to the start (the lead-in ends after them), three far apart.
SyntheticTunnel long_tunnel(bool with_sign) {
  SyntheticTunnel t;
  t.length_m = 40.0;
  t.points_per_profile = 1500;
  t.discs = {{"T1", 1.5, deg_to_rad(-75.0), 0.15}, {"T2", 2.5, deg_to_rad(70.0), 0.15},
             {"T3", 4.0, deg_to_rad(-100.0), 0.15}, {"T4", 16.0, deg_to_rad(80.0), 0.15},
             {"T5", 27.0, deg_to_rad(-80.0), 0.15}, {"T6", 36.0, deg_to_rad(75.0), 0.15}};
  // A reflective sign between the targets: bright, in no target's window.
  if (with_sign) t.discs.push_back({"SIGN", 10.0, deg_to_rad(95.0), 0.45});
  return t;
}

// Dead reckoning from (0, 0, 0), turned by 20 degrees: the windows need the alignment.
Trajectory coarse_of(const SyntheticTunnel& t, double turn_deg = 20.0) {
  Trajectory out = t.trajectory();
  const double turn = deg_to_rad(turn_deg);
  const Mat3 R = rot_z(-turn);
  const Vec3 p0 = out.position_nav[0];
  for (std::size_t k = 0; k < out.size(); ++k) {
    out.position_nav[k] = R * (out.position_nav[k] - p0);
    out.attitude[k].heading = wrap_two_pi(out.attitude[k].heading + turn);
  }
  return out;
}

class ExtractionWindows : public ::testing::Test {
 protected:
  // ctest runs each test in a process of its own: each scan is written when a test
  // first asks for it (plain_scan(), sign_scan()), not both for every test.
  static void SetUpTestSuite() {
    dir_ = new std::filesystem::path(testing::test_dir("extraction-windows"));
    plain_ = new SyntheticTunnel(long_tunnel(false));
    signed_ = new SyntheticTunnel(long_tunnel(true));
  }
  static std::filesystem::path plain_scan() { return written(*plain_, "scan.las"); }
  static std::filesystem::path sign_scan() { return written(*signed_, "sign.las"); }
  static std::filesystem::path written(const SyntheticTunnel& t, const char* name) {
    const std::filesystem::path path = *dir_ / name;
    if (!std::filesystem::exists(path)) t.write_scan(path);
    return path;
  }
  static void TearDownTestSuite() {
    std::filesystem::remove_all(*dir_);
    delete dir_;
    delete plain_;
    delete signed_;
  }
  static SurveyData data(const SyntheticTunnel& t) {
    SurveyData d;
    for (const Target& target : t.targets()) {
      if (target.id != "SIGN") d.targets.push_back(target);
    }
    d.targets[3].role = TargetRole::Check;
    return d;
  }
  static ExtractionResult extract(const SyntheticTunnel& t, const std::filesystem::path& scan, bool windows) {
    ExtractionOptions options;
    options.windows.enabled = windows;
    return extract_targets(t.config(scan), data(t), coarse_of(t), options);
  }
  static std::filesystem::path* dir_;
  static SyntheticTunnel* plain_;
  static SyntheticTunnel* signed_;
};
std::filesystem::path* ExtractionWindows::dir_ = nullptr;
SyntheticTunnel* ExtractionWindows::plain_ = nullptr;
SyntheticTunnel* ExtractionWindows::signed_ = nullptr;

void expect_same_targets(const ExtractionResult& a, const ExtractionResult& b) {
  ASSERT_EQ(a.found.size(), b.found.size());
  ASSERT_EQ(a.observations.size(), b.observations.size());
  for (std::size_t k = 0; k < a.found.size(); ++k) {
    SCOPED_TRACE(a.found[k].id);
    EXPECT_EQ(a.found[k].id, b.found[k].id);
    EXPECT_EQ(a.found[k].points, b.found[k].points);
    EXPECT_EQ(a.found[k].profiles, b.found[k].profiles);
    // Bit for bit: the same points in the same order give the same fit.
    EXPECT_EQ(a.found[k].time_s, b.found[k].time_s);
    EXPECT_EQ(a.found[k].position_scanner, b.found[k].position_scanner);
    EXPECT_EQ(a.found[k].fit_residual_m, b.found[k].fit_residual_m);
    EXPECT_EQ(a.found[k].match_distance_m, b.found[k].match_distance_m);
    EXPECT_EQ(a.observations[k].id, b.observations[k].id);
    EXPECT_EQ(a.observations[k].time_s, b.observations[k].time_s);
    EXPECT_EQ(a.observations[k].position_scanner, b.observations[k].position_scanner);
  }
}

TEST_F(ExtractionWindows, SameResultAsTheWholeScanFromAFractionOfIt) {
  const ExtractionResult whole = extract(*plain_, plain_scan(), false);
  const ExtractionResult windows = extract(*plain_, plain_scan(), true);
  ASSERT_EQ(whole.found.size(), 6u);
  EXPECT_EQ(whole.windows, 0);
  EXPECT_EQ(whole.points_read, whole.scan_points);
  expect_same_targets(windows, whole);
  EXPECT_EQ(windows.unmatched.size(), whole.unmatched.size());
  EXPECT_EQ(windows.bright_points, whole.bright_points);
  EXPECT_EQ(windows.small_clusters, whole.small_clusters);
  EXPECT_EQ(windows.coarse_to_control.rotation_rad, whole.coarse_to_control.rotation_rad);
  // The lead-in to ~7 m (T3 + 3 m) and the rest of its last chunk (256 K points, 3.1 m
  // here), then T4, T5 and T6 each +-3 m: about 28 of 40 m.
  EXPECT_EQ(windows.windows, 3);
  EXPECT_EQ(windows.scan_points, whole.scan_points);
  EXPECT_LT(windows.points_read, 0.75 * static_cast<double>(whole.points_read));
  EXPECT_GT(windows.points_read, 0.4 * static_cast<double>(whole.points_read));
}

TEST_F(ExtractionWindows, ThresholdOnTheTargetsIntensityAsTheWholeScan) {
  // The reading near the targets looks at the stored intensity of every record and
  // decodes the bright ones: a threshold at the targets' intensity (60000) itself, or
  // just below it, takes the same points as the whole scan's decode does.
  for (const double min_intensity : {60000.0, 59999.5, 60000.5}) {
    SCOPED_TRACE(min_intensity);
    SurveyConfig config = plain_->config(plain_scan());
    config.targets.min_intensity = min_intensity;
    ExtractionOptions whole_scan, near_targets;
    whole_scan.windows.enabled = false;
    const ExtractionResult whole = extract_targets(config, data(*plain_), coarse_of(*plain_), whole_scan);
    const ExtractionResult windows = extract_targets(config, data(*plain_), coarse_of(*plain_), near_targets);
    EXPECT_EQ(whole.found.size(), min_intensity <= 60000.0 ? 6u : 0u);
    expect_same_targets(windows, whole);
    EXPECT_EQ(windows.bright_points, min_intensity <= 60000.0 ? whole.bright_points : 0u);
  }
}

TEST_F(ExtractionWindows, BrightThingsAwayFromTheTargetsAreNotRead) {
  // docs/pointcloud.md: unmatched clusters are found only where the extraction read.
  const ExtractionResult whole = extract(*signed_, sign_scan(), false);
  const ExtractionResult windows = extract(*signed_, sign_scan(), true);
  expect_same_targets(windows, whole);
  EXPECT_EQ(whole.unmatched.size(), 1u);
  EXPECT_TRUE(windows.unmatched.empty());
  EXPECT_LT(windows.bright_points, whole.bright_points);
}

TEST_F(ExtractionWindows, OutOfTimeOrderTheWholeScanStillFindsTheTargets) {
  // Blocks of whole profiles written back to front over two files, as a tile-wise
  // export: no time order to search, so the whole scan is read and sorted.
  const std::vector<LasPoint> all = testing::read_scan(plain_scan());
  const std::size_t block = 40 * static_cast<std::size_t>(plain_->points_per_profile);
  const std::filesystem::path a = *dir_ / "odd.las", b = *dir_ / "even.las";
  testing::write_blocks_back_to_front(all, block, a, b);
  SurveyConfig config = plain_->config(plain_scan());
  config.files.scan = {a, b};
  ExtractionOptions options;
  const ExtractionResult shuffled = extract_targets(config, data(*plain_), coarse_of(*plain_), options);
  const ExtractionResult windows = extract(*plain_, plain_scan(), true);
  EXPECT_EQ(shuffled.windows, 0);
  EXPECT_GE(shuffled.points_read, all.size());
  ASSERT_EQ(shuffled.found.size(), 6u);
  for (std::size_t k = 0; k < shuffled.found.size(); ++k) {
    EXPECT_EQ(shuffled.found[k].id, windows.found[k].id);
    EXPECT_EQ(shuffled.found[k].points, windows.found[k].points);
    EXPECT_LT((shuffled.found[k].position_scanner - windows.found[k].position_scanner).norm(), 1e-9);
  }
  std::filesystem::remove(a);
  std::filesystem::remove(b);
}

// A 50 m tunnel with these discs.
SyntheticTunnel pair_tunnel(std::vector<testing::WallDisc> discs) {
  SyntheticTunnel t;
  t.length_m = 50.0;
  t.points_per_profile = 1000;
  t.discs = std::move(discs);
  return t;
}

// The discs' targets but those named X (a disc that is no surveyed target).
SurveyData surveyed(const SyntheticTunnel& t) {
  SurveyData d;
  for (const Target& target : t.targets()) {
    if (target.id != "X") d.targets.push_back(target);
  }
  return d;
}

// The tunnel's scan extracted with the INS heading 0.05 degrees off (the dead
// reckoning's frame the control's but for its origin): the whole scan, the windows
// (two fitted centres may plan them) and the windows from three matched targets only.
struct PairRuns {
  ExtractionResult whole, windows, three;
};
PairRuns pair_runs(const SyntheticTunnel& t, const std::string& name) {
  const std::filesystem::path dir = testing::test_dir("extraction-pair-" + name);
  const std::filesystem::path scan = dir / "scan.las";
  t.write_scan(scan);
  const Trajectory coarse = coarse_of(t, 0.05);
  ExtractionOptions whole, windows, three;
  whole.windows.enabled = false;
  three.windows.pair_max_rotation_deg = 0.0;
  PairRuns out{extract_targets(t.config(scan), surveyed(t), coarse, whole),
               extract_targets(t.config(scan), surveyed(t), coarse, windows),
               extract_targets(t.config(scan), surveyed(t), coarse, three)};
  std::filesystem::remove_all(dir);
  return out;
}

TEST(ExtractionPairLeadIn, TwoTargetsAndTheInsHeadingPlanTheWindows) {
  // T1 and T2 fix the alignment with the heading: the lead-in ends ~3 m after T2
  // (+ the rest of its 256 K point chunk, 4.7 m here), not after T3 at 22 m.
  const SyntheticTunnel t = pair_tunnel({{"T1", 1.5, deg_to_rad(-75.0), 0.15},
                                         {"T2", 4.0, deg_to_rad(70.0), 0.15},
                                         {"T3", 22.0, deg_to_rad(-100.0), 0.15},
                                         {"T4", 34.0, deg_to_rad(80.0), 0.15},
                                         {"T5", 46.0, deg_to_rad(-80.0), 0.15}});
  const PairRuns r = pair_runs(t, "heading");
  ASSERT_EQ(r.whole.found.size(), 5u);
  expect_same_targets(r.windows, r.whole);
  expect_same_targets(r.three, r.whole);
  EXPECT_EQ(r.windows.bright_points, r.whole.bright_points);
  EXPECT_EQ(r.windows.windows, 3);  // T3, T4, T5
  EXPECT_EQ(r.three.windows, 2);    // T4, T5
  EXPECT_LT(r.windows.points_read, 0.8 * static_cast<double>(r.three.points_read));
}

TEST(ExtractionPairLeadIn, TwoTargetsAsFarApartAsTwoOthersWaitForAThird) {
  // T1 -> T2 is the same step as T3 -> T4: the pair does not say which it is.
  const SyntheticTunnel t = pair_tunnel({{"T1", 1.5, deg_to_rad(-75.0), 0.15},
                                         {"T2", 4.0, deg_to_rad(70.0), 0.15},
                                         {"T3", 22.0, deg_to_rad(-75.0), 0.15},
                                         {"T4", 24.5, deg_to_rad(70.0), 0.15},
                                         {"T5", 46.0, deg_to_rad(-80.0), 0.15}});
  const PairRuns r = pair_runs(t, "same-step");
  ASSERT_EQ(r.whole.found.size(), 5u);
  expect_same_targets(r.windows, r.whole);
  EXPECT_EQ(r.windows.points_read, r.three.points_read);
  EXPECT_EQ(r.windows.windows, r.three.windows);
  EXPECT_GT(r.windows.windows, 0);
}

TEST(ExtractionPairLeadIn, AWrongPairIsNotBorneOutAndTheWholeScanIsRead) {
  // X, a disc that is no surveyed target, then T1: the same step as T3 -> T4, and no
  // other pair's: the windows planned from it lie 18 m off. The final matching keeps
  // neither of its matches: the whole scan is read, and every target found.
  const SyntheticTunnel t = pair_tunnel({{"X", 2.0, deg_to_rad(95.0), 0.15},
                                         {"T1", 3.5, deg_to_rad(-75.0), 0.15},
                                         {"T2", 12.0, deg_to_rad(80.0), 0.15},
                                         {"T3", 20.0, deg_to_rad(95.0), 0.15},
                                         {"T4", 21.5, deg_to_rad(-75.0), 0.15},
                                         {"T5", 30.0, deg_to_rad(-80.0), 0.15},
                                         {"T6", 46.0, deg_to_rad(75.0), 0.15}});
  const PairRuns r = pair_runs(t, "wrong");
  ASSERT_EQ(r.whole.found.size(), 6u);
  EXPECT_EQ(r.whole.unmatched.size(), 1u);  // X
  expect_same_targets(r.windows, r.whole);
  expect_same_targets(r.three, r.whole);
  EXPECT_EQ(r.windows.windows, 0);
  EXPECT_GT(r.windows.points_read, r.windows.scan_points);  // the attempt, then all of it
  EXPECT_EQ(r.windows.unmatched.size(), 1u);
}

TEST(TargetWindows, APairOfCentresFitsOnePairOfTargetsWithTheHeading) {
  const Vec3 shift(500.0, 1000.0, 40.0);  // control = coarse + shift
  // A -> B is the step C -> D, A -> C the step B -> D; A -> D is no other pair's.
  const std::vector<Target> targets = {{"A", shift + Vec3(2.7, 10.0, 1.0)},
                                       {"B", shift + Vec3(-2.7, 14.0, 1.5)},
                                       {"C", shift + Vec3(2.7, 40.0, 1.0)},
                                       {"D", shift + Vec3(-2.7, 44.0, 1.5)}};
  auto coarse = [&](std::size_t j) -> Vec3 { return targets[j].position_nav - shift; };
  const MatchOptions match;
  TargetWindowOptions options;
  const auto ad = pair_with_heading(targets, coarse(0), coarse(3), match, options);
  ASSERT_TRUE(ad.has_value());
  EXPECT_EQ((*ad)[0], 0u);
  EXPECT_EQ((*ad)[1], 3u);
  EXPECT_FALSE(pair_with_heading(targets, coarse(0), coarse(1), match, options).has_value());
  EXPECT_FALSE(pair_with_heading(targets, coarse(0), coarse(2), match, options).has_value());
  // D turned about A by 0.5 degrees: still A -> D (within 1 degree); by 2 degrees: no
  // pair lies in that direction.
  auto turned = [&](double deg) -> Vec3 {
    const Vec3 d = coarse(3) - coarse(0);
    const double h = deg_to_rad(deg);
    return coarse(0) + Vec3(std::cos(h) * d.x() - std::sin(h) * d.y(), std::sin(h) * d.x() + std::cos(h) * d.y(),
                            d.z());
  };
  EXPECT_TRUE(pair_with_heading(targets, coarse(0), turned(0.5), match, options).has_value());
  EXPECT_FALSE(pair_with_heading(targets, coarse(0), turned(2.0), match, options).has_value());
  // Without the heading (angle 0), or closer than min_pair_distance_m: nothing.
  EXPECT_FALSE(pair_with_heading(targets, coarse(0), coarse(0) + Vec3(0.5, 0.0, 0.0), match, options).has_value());
  options.pair_max_rotation_deg = 0.0;
  EXPECT_FALSE(pair_with_heading(targets, coarse(0), coarse(3), match, options).has_value());
}

// A straight track heading north at 1 m/s from (0, 0), 200 Hz; targets 2.7 m to the side.
Trajectory straight_north(double length_m) {
  Trajectory t;
  for (int k = 0; k <= static_cast<int>(length_m * 200.0); ++k) {
    const double time = k / 200.0;
    t.time_s.push_back(time);
    t.chainage_m.push_back(time);
    t.position_nav.push_back(Vec3(0.0, time, 0.0));
    t.attitude.push_back({0.0, 0.0, 0.0});
  }
  return t;
}

TEST(TargetWindows, AroundEachTargetGrowingAwayFromTheMatchedOnes) {
  const Trajectory coarse = straight_north(100.0);
  // Control frame = coarse + (500, 1000, 40).
  const Vec3 shift(500.0, 1000.0, 40.0);
  std::vector<Target> targets = {{"A", shift + Vec3(2.7, 10.0, 1.0)},
                                 {"B", shift + Vec3(-2.7, 12.0, 1.5)},
                                 {"C", shift + Vec3(2.7, 14.0, 0.5)},
                                 {"D", shift + Vec3(-2.7, 60.0, 1.0)}};
  std::vector<MatchedTarget> matched;
  for (std::size_t j = 0; j < 3; ++j) matched.push_back({j, targets[j].position_nav - shift});
  TargetWindowOptions options;
  const double offset = 0.25;  // scanner time = survey time - offset
  const auto spans = plan_target_windows(coarse, offset, targets, matched, HorizontalRigid{}, options);
  ASSERT_EQ(spans.size(), 2u);
  // A, B, C merged: 10 - 3 to 14 + 3 m, widened to the epochs either side.
  EXPECT_NEAR(spans[0].begin_s, 7.0 - offset, 0.006);
  EXPECT_NEAR(spans[0].end_s, 17.0 - offset, 0.006);
  // D, 46 m from C, its nearest matched one: 3 + 0.005 * 46 m either side.
  const double half = 3.0 + 0.005 * std::hypot(5.4, 46.0);
  EXPECT_NEAR(spans[1].begin_s, 60.0 - half - offset, 0.006);
  EXPECT_NEAR(spans[1].end_s, 60.0 + half - offset, 0.006);

  // A target off to the side of the track farther than max_target_offset_m: no window.
  targets.push_back({"FAR", shift + Vec3(40.0, 80.0, 0.0)});
  EXPECT_EQ(plan_target_windows(coarse, offset, targets, matched, HorizontalRigid{}, options).size(), 2u);
}

TEST(TargetWindows, MergeAndCover) {
  const auto merged = merge_spans({{5.0, 6.0}, {1.0, 2.0}, {1.5, 3.0}, {3.0, 4.0}});
  ASSERT_EQ(merged.size(), 2u);
  EXPECT_EQ(merged[0].begin_s, 1.0);
  EXPECT_EQ(merged[0].end_s, 4.0);
  EXPECT_TRUE(spans_cover(merged, {{1.5, 3.5}, {5.0, 6.0}}));
  EXPECT_FALSE(spans_cover(merged, {{3.5, 5.5}}));  // across a gap
  EXPECT_FALSE(spans_cover(merged, {{0.5, 1.5}}));
}

}  // namespace
}  // namespace tmls::scan

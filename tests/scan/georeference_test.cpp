#include "tmls/scan/georeference.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "tmls/core/angles.hpp"
#include "tmls/scan/cloud.hpp"

namespace tmls::scan {
namespace {

// A curving, pitching, rolling trajectory at 100 Hz.
Trajectory wiggly_trajectory() {
  Trajectory t;
  for (int k = 0; k <= 1000; ++k) {
    const double time = 100.0 + 0.01 * k;
    const double s = 1.2 * (time - 100.0);
    t.time_s.push_back(time);
    t.chainage_m.push_back(500.0 + s);
    t.position_nav.push_back(Vec3(10.0 + s * 0.8, 20.0 + s * 0.6 + 0.01 * s * s, 3.0 + 0.02 * s));
    t.attitude.push_back({wrap_two_pi(deg_to_rad(359.0) + 0.02 * s), deg_to_rad(1.1) + 0.001 * std::sin(s),
                          deg_to_rad(2.0) * std::sin(0.7 * s)});
  }
  return t;
}

Calibration test_calibration() {
  Calibration c;
  c.scanner_lever_arm_body = Vec3(0.05, -0.02, 0.95);
  c.scanner_boresight = {deg_to_rad(0.3), deg_to_rad(-0.2), deg_to_rad(0.5)};
  c.scanner_time_offset_s = 0.013;
  return c;
}

TEST(Georeference, SpecTestVectorHeadingEast) {
  // SPEC 1: heading 90 deg -> forward East, left North, up Up.
  Trajectory t;
  t.time_s = {0.0, 1.0};
  t.chainage_m = {0.0, 1.0};
  t.position_nav = {Vec3(100, 200, 10), Vec3(101, 200, 10)};
  t.attitude = {{deg_to_rad(90.0), 0, 0}, {deg_to_rad(90.0), 0, 0}};
  Calibration c;
  c.scanner_lever_arm_body = Vec3(0, 0, 0.9);
  const Vec3 p = georeference_point(t, c, 0.5, Vec3(0.0, 1.0, 0.0));  // 1 m to the scanner's left
  EXPECT_NEAR(p.x(), 100.5, 1e-12);
  EXPECT_NEAR(p.y(), 201.0, 1e-12);
  EXPECT_NEAR(p.z(), 10.9, 1e-12);
  const Georeferencer geo(t, c);
  Georeferencer::Cursor cur;
  double ch = 0;
  const Vec3 q = geo.to_nav(0.5, Vec3(0.0, 1.0, 0.0), cur, &ch);
  EXPECT_NEAR((q - p).norm(), 0.0, 1e-12);
  EXPECT_NEAR(ch, 0.5, 1e-12);
}

TEST(Georeference, TimeOffsetIsAddedToScannerTime) {
  // SPEC 2: survey time = scanner time + offset: a point at scanner time 0.5 with
  // offset 0.25 is placed with the pose at 0.75.
  Trajectory t;
  t.time_s = {0.0, 1.0};
  t.chainage_m = {0.0, 2.0};
  t.position_nav = {Vec3(0, 0, 0), Vec3(0, 2, 0)};  // heading 0: North
  t.attitude = {{0, 0, 0}, {0, 0, 0}};
  Calibration c;
  c.scanner_lever_arm_body = Vec3::Zero();
  c.scanner_time_offset_s = 0.25;
  EXPECT_NEAR(georeference_point(t, c, 0.5, Vec3::Zero()).y(), 1.5, 1e-12);
  const Georeferencer geo(t, c);
  std::vector<LasPoint> pts(1);
  pts[0].gps_time = 0.5;
  Georeferencer::Cursor cur;
  geo.transform(pts, cur);
  EXPECT_NEAR(pts[0].y, 1.5, 1e-12);
  EXPECT_NEAR(pts[0].gps_time, 0.75, 1e-12);
  EXPECT_NEAR(pts[0].chainage_m, 1.5, 1e-12);
}

TEST(Georeference, StreamingKernelMatchesReferenceEquation) {
  const Trajectory t = wiggly_trajectory();
  const Calibration c = test_calibration();
  const Georeferencer geo(t, c);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> angle(-kPi, kPi), range(1.0, 8.0);
  std::vector<LasPoint> pts;
  std::vector<Vec3> expected;
  std::size_t expected_outside = 0;
  for (int k = 0; k < 20000; ++k) {
    LasPoint p;
    p.gps_time = 99.98 + 0.0005 * k;  // scanner time; the span's ends are crossed
    const double t_survey = p.gps_time + c.scanner_time_offset_s;
    expected_outside += (t_survey < t.time_s.front() || t_survey > t.time_s.back()) ? 1 : 0;
    const double a = angle(rng), r = range(rng);
    p.x = 0.001 * (k % 7);
    p.y = -r * std::sin(a);
    p.z = -r * std::cos(a);
    expected.push_back(georeference_point(t, c, p.gps_time, Vec3(p.x, p.y, p.z)));
    pts.push_back(p);
  }
  Georeferencer::Cursor cur;
  std::vector<Vec3> unrolled(pts.size());
  const std::size_t outside = geo.transform(pts, cur, unrolled);
  double worst = 0.0;
  for (std::size_t k = 0; k < pts.size(); ++k) {
    worst = std::max(worst, (Vec3(pts[k].x, pts[k].y, pts[k].z) - expected[k]).norm());
  }
  EXPECT_LT(worst, 1e-6) << "elementwise interpolation of R must agree with interpolate_pose";
  EXPECT_GT(expected_outside, 0u);
  EXPECT_EQ(outside, expected_outside);
}

TEST(Georeference, BlockKernelGivesTheBitsOfThePoseExpression) {
  // transform() works element by element; to_nav() and pose_at() keep the Mat3/Vec3
  // expression of eq. 33. The same operations in the same order: the same doubles,
  // in n and in the level frame, backing up (a cursor moved back) included.
  const Trajectory t = wiggly_trajectory();
  const Calibration c = test_calibration();
  const Georeferencer geo(t, c, 500.0, -1);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> angle(-kPi, kPi), range(0.5, 9.0), time(99.99, 110.02);
  std::vector<LasPoint> pts(4000);
  for (std::size_t k = 0; k < pts.size(); ++k) {
    const double a = angle(rng), r = range(rng);
    pts[k].gps_time = k < 3000 ? 99.99 + 0.0034 * static_cast<double>(k) : time(rng);  // in order, then anywhere
    pts[k].x = 0.002 * static_cast<double>(k % 5) - 0.004;
    pts[k].y = -r * std::sin(a);
    pts[k].z = -r * std::cos(a);
  }
  const std::vector<LasPoint> scanner = pts;
  std::vector<Vec3> unrolled(pts.size());
  Georeferencer::Cursor block_cursor, point_cursor;
  geo.transform(pts, block_cursor, unrolled);
  int differing = 0;
  for (std::size_t k = 0; k < pts.size(); ++k) {
    const Vec3 p_s(scanner[k].x, scanner[k].y, scanner[k].z);
    double chainage = 0.0;
    const Vec3 p_n = geo.to_nav(scanner[k].gps_time, p_s, point_cursor, &chainage);
    const ScannerPose pose = geo.pose_at(scanner[k].gps_time);
    const Vec3 p_level = pose.origin_level + pose.R_level_scanner * p_s;
    const Vec3 u(pose.chainage_m + geo.chainage_direction() * p_level.x(), p_level.y(), p_level.z());
    const bool same = pts[k].x == p_n.x() && pts[k].y == p_n.y() && pts[k].z == p_n.z() &&
                      pts[k].chainage_m == chainage && unrolled[k] == u;
    differing += same ? 0 : 1;
  }
  EXPECT_EQ(differing, 0);
}

// Each point's tile from the runs of `result` (empty if the runs do not cover the
// kept points exactly or two adjacent runs have the same tile).
std::vector<std::int64_t> tiles_of_runs(const std::vector<Georeferencer::TileRun>& runs, std::size_t kept) {
  std::vector<std::int64_t> tile;
  for (std::size_t r = 0; r < runs.size(); ++r) {
    if (runs[r].end <= tile.size() || (r > 0 && runs[r].index == runs[r - 1].index)) return {};
    tile.resize(runs[r].end, runs[r].index);
  }
  if (tile.size() != kept) return {};
  return tile;
}

TEST(Georeference, TileRunsGiveEachPointTheTileOfItsChainage) {
  // transform() with tiles finds an interval's tile once when both its ends lie in one
  // tile: every point must still get tile_index of its own chainage, the points the
  // same bits as without tiles, across tile edges, backing up (chainage falling), at
  // epoch times and outside the span; dropping the points outside keeps the others in
  // order, the same bits as placing them alone.
  Trajectory t = wiggly_trajectory();
  for (std::size_t k = 0; k < t.size(); ++k) {
    const double s = 0.012 * static_cast<double>(k);
    t.chainage_m[k] = 500.0 + (k < 600 ? s : 2 * 0.012 * 600 - s);  // forward, then back
  }
  const Calibration c = test_calibration();
  const Georeferencer geo(t, c);
  std::vector<LasPoint> pts;
  for (int k = 0; k < 30000; ++k) {
    LasPoint p;
    p.gps_time = k % 97 == 0 ? 100.0 + 0.01 * (k / 97) - c.scanner_time_offset_s  // on an epoch
                             : 99.95 + 0.00037 * k;                               // past both ends
    p.x = 0.1;
    p.y = 1.0 + 0.001 * (k % 11);
    p.z = -2.0;
    pts.push_back(p);
  }
  std::sort(pts.begin(), pts.end(), [](const LasPoint& a, const LasPoint& b) { return a.gps_time < b.gps_time; });
  std::vector<LasPoint> inside;
  for (const LasPoint& p : pts) {
    const double time = p.gps_time + c.scanner_time_offset_s;
    if (time >= t.time_s.front() && time <= t.time_s.back()) inside.push_back(p);
  }
  ASSERT_LT(inside.size(), pts.size());
  for (const bool drop : {false, true}) {
    for (const double length : {0.05, 1.0, 50.0}) {
      std::vector<LasPoint> with = pts, without = drop ? inside : pts;
      std::vector<Vec3> unrolled(pts.size()), unrolled_without(without.size());
      std::vector<Georeferencer::TileRun> runs;
      Georeferencer::Cursor a, b;
      Georeferencer::TransformOptions options;
      options.unrolled = unrolled;
      options.tile_length_m = length;
      options.tile_runs = &runs;
      options.drop_outside = drop;
      const Georeferencer::TransformResult result = geo.transform(with, a, options);
      EXPECT_EQ(result.outside, pts.size() - inside.size());
      EXPECT_EQ(geo.transform(without, b, unrolled_without), drop ? 0u : result.outside);
      ASSERT_EQ(result.kept, without.size());
      const std::vector<std::int64_t> tile = tiles_of_runs(runs, result.kept);
      ASSERT_EQ(tile.size(), result.kept) << "runs do not cover the points, or are not as long as they can be";
      int wrong = 0, different = 0;
      for (std::size_t k = 0; k < result.kept; ++k) {
        wrong += tile[k] == tile_index(with[k].chainage_m, length) ? 0 : 1;
        different += (with[k].x == without[k].x && with[k].y == without[k].y && with[k].z == without[k].z &&
                      with[k].chainage_m == without[k].chainage_m && with[k].gps_time == without[k].gps_time &&
                      unrolled[k] == unrolled_without[k])
                         ? 0
                         : 1;
      }
      EXPECT_EQ(wrong, 0) << "tile length " << length << (drop ? ", outside dropped" : "");
      EXPECT_EQ(different, 0) << "tile length " << length << (drop ? ", outside dropped" : "");
    }
  }
}

TEST(Georeference, OneEpochTrajectoryPlacesEveryPointWithIt) {
  Trajectory t;
  t.time_s = {-5.0};
  t.chainage_m = {12.0};
  t.position_nav = {Vec3(1, 2, 3)};
  t.attitude = {{0, 0, 0}};
  Calibration c;
  c.scanner_lever_arm_body = Vec3::Zero();
  const Georeferencer geo(t, c);
  std::vector<LasPoint> pts(3);
  pts[0].gps_time = -6.0;
  pts[1].gps_time = -5.0;
  pts[2].gps_time = -1.0;
  std::vector<Georeferencer::TileRun> runs;
  Georeferencer::Cursor cur;
  Georeferencer::TransformOptions options;
  options.tile_length_m = 10.0;
  options.tile_runs = &runs;
  const Georeferencer::TransformResult result = geo.transform(pts, cur, options);
  EXPECT_EQ(result.outside, 2u);
  EXPECT_EQ(result.kept, 3u);
  for (const LasPoint& p : pts) {
    EXPECT_EQ(p.x, 1.0);
    EXPECT_EQ(p.y, 2.0);
    EXPECT_EQ(p.z, 3.0);
    EXPECT_EQ(p.chainage_m, 12.0);
  }
  ASSERT_EQ(runs.size(), 1u);
  EXPECT_EQ(runs[0].index, 1);
  EXPECT_EQ(runs[0].end, 3u);
}

TEST(Georeference, UnrolledFrameKeepsTheCrossSectionLevel) {
  // Rolled trolley (cant), a point straight above the track centre in the level frame
  // must come out at y = 0, z = height, x = chainage.
  Trajectory t;
  t.time_s = {0.0, 1.0};
  t.chainage_m = {10.0, 11.0};
  t.position_nav = {Vec3(0, 0, 0), Vec3(0, 1, 0)};
  const double roll = deg_to_rad(4.0);
  t.attitude = {{0, 0, roll}, {0, 0, roll}};
  Calibration c;
  c.scanner_lever_arm_body = Vec3(0, 0, 0.9);
  const Georeferencer geo(t, c);
  // The point 3 m above the track centre in the level frame, expressed in s (= b here).
  const Vec3 p_level(0.0, 0.0, 3.0);
  const Vec3 p_body = rot_x(roll).transpose() * p_level;
  std::vector<LasPoint> pts(1);
  const Vec3 p_s = p_body - c.scanner_lever_arm_body;
  pts[0].x = p_s.x();
  pts[0].y = p_s.y();
  pts[0].z = p_s.z();
  pts[0].gps_time = 0.5;
  std::vector<Vec3> unrolled(1);
  Georeferencer::Cursor cur;
  geo.transform(pts, cur, unrolled);
  EXPECT_NEAR(unrolled[0].x(), 10.5, 1e-12);
  EXPECT_NEAR(unrolled[0].y(), 0.0, 1e-12);
  EXPECT_NEAR(unrolled[0].z(), 3.0, 1e-12);
  // Heading 0, no pitch: the level frame's up is n's Up.
  EXPECT_NEAR(pts[0].x, 0.0, 1e-12);
  EXPECT_NEAR(pts[0].z, 3.0, 1e-12);
}

TEST(Georeference, PathChainageIsSignedAndFollowsDirection) {
  Trajectory t;
  t.time_s = {0, 1, 2, 3};
  t.position_nav = {Vec3(0, 0, 0), Vec3(0, 3, 4), Vec3(0, 6, 8), Vec3(0, 3, 4)};  // 5 m, 5 m, back 5 m
  const double pitch = std::atan2(4.0, 3.0);
  t.attitude = {{0, pitch, 0}, {0, pitch, 0}, {0, pitch, 0}, {0, pitch, 0}};
  const std::vector<double> ch = path_chainage(t, 100.0, 1);
  EXPECT_NEAR(ch[1], 105.0, 1e-12);
  EXPECT_NEAR(ch[2], 110.0, 1e-12);
  EXPECT_NEAR(ch[3], 105.0, 1e-12);
  const std::vector<double> down = path_chainage(t, 100.0, -1);
  EXPECT_NEAR(down[2], 90.0, 1e-12);
}

TEST(Tiles, IndexAndNameFollowSpec3) {
  EXPECT_EQ(tile_index(0.0, 50.0), 0);
  EXPECT_EQ(tile_index(49.9999, 50.0), 0);
  EXPECT_EQ(tile_index(50.0, 50.0), 1);
  EXPECT_EQ(tile_index(-0.001, 50.0), -1);
  EXPECT_EQ(tile_file_name(1, 50.0), "K0+050.las");
  EXPECT_EQ(tile_file_name(25, 50.0), "K1+250.las");
  EXPECT_EQ(tile_file_name(-1, 50.0), "-K0+050.las");
  EXPECT_EQ(tile_file_name(3, 12.5), "K0+037.500.las");
}

TEST(CloudOptions, ValidateRejectsBadValues) {
  CloudOptions o;
  std::string e;
  EXPECT_FALSE(o.validate(&e));  // no folder
  o.out_dir = "x";
  EXPECT_TRUE(o.validate(&e));
  o.tile_length_m = 0.0;
  EXPECT_FALSE(o.validate(&e));
  o.tile_length_m = 50.0;
  o.min_range_m = -1.0;
  EXPECT_FALSE(o.validate(&e));
}

}  // namespace
}  // namespace tmls::scan

namespace tmls::scan {
namespace {

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// Every placed field of two point blocks, the same bits (NaN too).
int different_points(const std::vector<LasPoint>& a, const std::vector<LasPoint>& b, std::size_t n) {
  int different = 0;
  for (std::size_t k = 0; k < n; ++k) {
    different += (same_bits(a[k].x, b[k].x) && same_bits(a[k].y, b[k].y) && same_bits(a[k].z, b[k].z) &&
                  same_bits(a[k].chainage_m, b[k].chainage_m) && same_bits(a[k].gps_time, b[k].gps_time))
                     ? 0
                     : 1;
  }
  return different;
}

TEST(TrajectoryWindow, WindowsMovingForwardGiveTheWholeTrajectorysPlacesBitForBit) {
  // Batches of points in time order (any order within a batch), each placed over the
  // window of its time range, must come out as over the whole trajectory: the same
  // interval, the same epochs. Irregular epoch times, points on epochs and past both
  // ends, the stream's chainage and path_chainage()'s summed as the epochs are read
  // (backwards, from 500 m).
  Trajectory t = wiggly_trajectory();
  for (std::size_t k = 0; k < t.size(); ++k) t.time_s[k] += 0.004 * std::sin(1.7 * static_cast<double>(k));
  const Calibration c = test_calibration();
  std::vector<LasPoint> pts;
  for (int k = 0; k < 20000; ++k) {
    LasPoint p;
    p.gps_time = k % 89 == 0 ? t.time_s[static_cast<std::size_t>(k / 89) * 3] - c.scanner_time_offset_s
                             : 99.9 + 0.00051 * k;
    p.x = 0.2 * std::sin(0.01 * k);
    p.y = 1.5;
    p.z = -2.0 + 0.001 * (k % 13);
    pts.push_back(p);
  }
  std::sort(pts.begin(), pts.end(), [](const LasPoint& a, const LasPoint& b) { return a.gps_time < b.gps_time; });
  std::mt19937 random(7);
  for (const bool own_chainage : {false, true}) {
    Trajectory whole_t = t;
    if (own_chainage) whole_t.chainage_m.clear();
    const Georeferencer whole(whole_t, c, 500.0, -1);
    TrajectoryView view(whole_t);
    TrajectoryWindow windows(view, 500.0, -1);
    ASSERT_EQ(windows.size(), t.size());
    std::size_t begin = 0, batches = 0;
    std::size_t outside = 0;
    for (std::size_t length = 1; begin < pts.size(); length = length * 3 % 1597 + 1, ++batches) {
      const std::size_t end = std::min(pts.size(), begin + length);
      std::vector<LasPoint> batch(pts.begin() + static_cast<std::ptrdiff_t>(begin),
                                  pts.begin() + static_cast<std::ptrdiff_t>(end));
      if (batches % 2 == 1) std::shuffle(batch.begin(), batch.end(), random);
      const auto [lo, hi] = std::minmax_element(batch.begin(), batch.end(), [](const LasPoint& a, const LasPoint& b) {
        return a.gps_time < b.gps_time;
      });
      Trajectory window;
      Georeferencer::WindowEnds ends;
      ASSERT_TRUE(windows.cover(lo->gps_time + c.scanner_time_offset_s, hi->gps_time + c.scanner_time_offset_s,
                                window, ends));
      const Georeferencer over_window(window, c, -1, ends);
      std::vector<LasPoint> expected = batch, got = batch;
      std::vector<Vec3> expected_unrolled(batch.size()), got_unrolled(batch.size());
      std::vector<Georeferencer::TileRun> expected_runs, got_runs;
      Georeferencer::Cursor a, b;
      Georeferencer::TransformOptions options;
      options.tile_length_m = 0.5;
      options.tile_runs = &expected_runs;
      options.unrolled = expected_unrolled;
      const Georeferencer::TransformResult e = whole.transform(expected, a, options);
      options.tile_runs = &got_runs;
      options.unrolled = got_unrolled;
      const Georeferencer::TransformResult g = over_window.transform(got, b, options);
      ASSERT_EQ(g.outside, e.outside);
      ASSERT_EQ(g.kept, e.kept);
      ASSERT_EQ(different_points(expected, got, e.kept), 0) << "batch " << batches << " from point " << begin;
      ASSERT_TRUE(expected_unrolled == got_unrolled) << "batch " << batches;
      ASSERT_EQ(expected_runs.size(), got_runs.size());
      for (std::size_t r = 0; r < got_runs.size(); ++r) {
        ASSERT_EQ(expected_runs[r].index, got_runs[r].index);
        ASSERT_EQ(expected_runs[r].end, got_runs[r].end);
      }
      outside += g.outside;
      begin = end;
    }
    EXPECT_GT(outside, 0u) << "points before the first epoch and after the last";
    EXPECT_GT(batches, 20u);
  }
}

TEST(TrajectoryWindow, HoldsTheWindowAndABlockReadAhead) {
  // 100 k epochs at 100 Hz, windows of 2 s moving forward: the epochs behind are let
  // go, the stream is read a block (4096 epochs) at a time.
  Trajectory t;
  for (int k = 0; k < 100000; ++k) {
    t.time_s.push_back(0.01 * k);
    t.chainage_m.push_back(0.01 * k);
    t.position_nav.push_back(Vec3(0.01 * k, 0.0, 0.0));
    t.attitude.push_back({deg_to_rad(90.0), 0.0, 0.0});
  }
  TrajectoryView view(t);
  TrajectoryWindow windows(view, 0.0, 1);
  Trajectory window;
  Georeferencer::WindowEnds ends;
  std::size_t held_max = 0;
  for (double from = -1.0; from < 1001.0; from += 2.0) {
    ASSERT_TRUE(windows.cover(from, from + 2.0, window, ends)) << from;
    EXPECT_LE(window.size(), 202u);
    EXPECT_EQ(ends.first, from < 0.0);
    EXPECT_EQ(ends.last, from + 2.0 >= t.time_s.back());
    held_max = std::max(held_max, windows.held());
  }
  EXPECT_LE(held_max, 4096u + 202u);
}

TEST(TrajectoryWindow, AWindowBeforeTheEpochsStillHeldIsRefused) {
  const Trajectory t = wiggly_trajectory();  // 100 s to 110 s at 100 Hz
  TrajectoryView view(t);
  TrajectoryWindow windows(view, 0.0, 1);
  Trajectory window;
  Georeferencer::WindowEnds ends;
  ASSERT_TRUE(windows.cover(99.0, 100.5, window, ends));
  EXPECT_TRUE(ends.first);
  EXPECT_FALSE(ends.last);
  EXPECT_EQ(window.time_s.front(), 100.0);
  EXPECT_GT(window.time_s.back(), 100.5);
  ASSERT_TRUE(windows.cover(105.004, 105.205, window, ends));
  EXPECT_FALSE(ends.first);
  EXPECT_EQ(window.time_s.front(), t.time_s[500]) << "the epoch at or before the first time";
  EXPECT_EQ(window.time_s.back(), t.time_s[521]) << "the first epoch after the last time";
  // Back into the interval of the last time is fine; before it, the epochs are gone.
  EXPECT_TRUE(windows.cover(105.201, 105.3, window, ends));
  const Trajectory before = window;
  EXPECT_FALSE(windows.cover(105.1, 105.4, window, ends));
  EXPECT_EQ(window.time_s, before.time_s) << "a refused window changes nothing";
  ASSERT_TRUE(windows.cover(109.5, 200.0, window, ends));
  EXPECT_TRUE(ends.last);
  EXPECT_EQ(window.time_s.back(), t.time_s.back());
}

TEST(TrajectoryWindow, OneAndTwoEpochTrajectories) {
  const Calibration c = test_calibration();
  for (const std::size_t n : {1u, 2u}) {
    Trajectory t = wiggly_trajectory();
    t.time_s.resize(n);
    t.chainage_m.resize(n);
    t.position_nav.resize(n);
    t.attitude.resize(n);
    const Georeferencer whole(t, c);
    TrajectoryView view(t);
    TrajectoryWindow windows(view, 0.0, 1);
    std::vector<LasPoint> pts(3);
    pts[0].gps_time = 99.0;
    pts[1].gps_time = 100.005;
    pts[2].gps_time = 101.0;
    for (LasPoint& p : pts) p.y = 2.0;
    Trajectory window;
    Georeferencer::WindowEnds ends;
    ASSERT_TRUE(windows.cover(99.0 + c.scanner_time_offset_s, 101.0 + c.scanner_time_offset_s, window, ends));
    EXPECT_EQ(window.size(), n);
    EXPECT_TRUE(ends.first && ends.last);
    std::vector<LasPoint> expected = pts, got = pts;
    Georeferencer::Cursor a, b;
    const std::size_t outside = whole.transform(expected, a);
    EXPECT_GE(outside, 2u);
    EXPECT_EQ(Georeferencer(window, c, 1, ends).transform(got, b), outside);
    EXPECT_EQ(different_points(expected, got, pts.size()), 0) << n << " epochs";
  }
}

}  // namespace
}  // namespace tmls::scan

namespace tmls::scan {
namespace {

TEST(TrajectoryWindow, ANaNTimeIsPlacedAtNaNAsOverTheWholeTrajectory) {
  // A point time that is not a number: NaN coordinates and chainage, over a window as
  // over the whole trajectory, and the points around it placed as without it.
  const Trajectory t = wiggly_trajectory();
  const Calibration c = test_calibration();
  std::vector<LasPoint> pts(5);
  for (std::size_t k = 0; k < pts.size(); ++k) {
    pts[k].gps_time = 104.0 + 0.013 * static_cast<double>(k);
    pts[k].y = 2.0;
  }
  pts[2].gps_time = std::numeric_limits<double>::quiet_NaN();
  const Georeferencer whole(t, c);
  TrajectoryView view(t);
  TrajectoryWindow windows(view, 0.0, 1);
  Trajectory window;
  Georeferencer::WindowEnds ends;
  ASSERT_TRUE(windows.cover(104.0 + c.scanner_time_offset_s, 104.052 + c.scanner_time_offset_s, window, ends));
  ASSERT_LT(window.size(), 10u);
  std::vector<LasPoint> expected = pts, got = pts;
  Georeferencer::Cursor a, b;
  whole.transform(expected, a);
  Georeferencer(window, c, 1, ends).transform(got, b);
  EXPECT_EQ(different_points(expected, got, pts.size()), 0);
  EXPECT_TRUE(std::isnan(got[2].x) && std::isnan(got[2].chainage_m));
  for (const std::size_t k : {0u, 1u, 3u, 4u}) EXPECT_TRUE(std::isfinite(got[k].x)) << k;
}

}  // namespace
}  // namespace tmls::scan

// write_point_cloud end to end on the synthetic tunnel: tiles written, read back.
#include "tmls/scan/cloud.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <string>

#include "synthetic_tunnel.hpp"
#include "tmls/core/angles.hpp"
#include "tmls/io/las.hpp"

namespace tmls::scan {
namespace {

using testing::SyntheticTunnel;

struct Tile {
  std::filesystem::path path;
  LasHeaderInfo header;
  std::vector<LasPoint> points;
};

Tile read_all(const std::filesystem::path& path) {
  Tile t;
  t.path = path;
  LasReader reader(path);
  t.header = reader.header();
  std::vector<LasPoint> chunk;
  while (reader.read(chunk, 100000) > 0) t.points.insert(t.points.end(), chunk.begin(), chunk.end());
  return t;
}

class Cloud : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::filesystem::path(testing::test_dir("cloud"));
    tunnel_ = new SyntheticTunnel();
    tunnel_->length_m = 3.0;
    tunnel_->points_per_profile = 1000;
    tunnel_->range_noise_m = 0.0;
    truth_ = new std::vector<Vec3>();
    count_ = tunnel_->write_scan(*dir_ / "scan.las", truth_);
  }
  static void TearDownTestSuite() {
    std::filesystem::remove_all(*dir_);
    delete dir_;
    delete tunnel_;
    delete truth_;
  }
  static std::filesystem::path* dir_;
  static SyntheticTunnel* tunnel_;
  static std::vector<Vec3>* truth_;
  static std::uint64_t count_;
};
std::filesystem::path* Cloud::dir_ = nullptr;
SyntheticTunnel* Cloud::tunnel_ = nullptr;
std::vector<Vec3>* Cloud::truth_ = nullptr;
std::uint64_t Cloud::count_ = 0;

TEST_F(Cloud, EveryPointGeoreferencedIntoChainageTiles) {
  SurveyConfig config = tunnel_->config(*dir_ / "scan.las");
  config.survey.start_chainage_m = 48.0;  // tiles K0+000 (48..50), K0+050 (50..51): SPEC 3 names
  config.survey.crs = "EPSG:4547";
  Trajectory trajectory = tunnel_->trajectory();
  for (double& c : trajectory.chainage_m) c += 48.0;
  CloudOptions options;
  options.out_dir = *dir_ / "out";
  options.point_source_id = 7;
  options.chunk_points = 5000;  // many chunks through the pipeline
  const CloudResult r = write_point_cloud(config, trajectory, options);
  EXPECT_EQ(r.points_in, count_);
  EXPECT_EQ(r.points_out, count_) << "nothing lost without a filter";
  EXPECT_TRUE(r.filtered.empty());
  ASSERT_EQ(r.tiles.size(), 2u);
  EXPECT_EQ(r.tiles[0].filename(), "K0+000.las");
  EXPECT_EQ(r.tiles[1].filename(), "K0+050.las");

  // Read back: the points of all tiles, by time, are the truth (noise-free scan).
  std::uint64_t total = 0;
  double worst = 0.0;
  for (std::size_t k = 0; k < r.tiles.size(); ++k) {
    const Tile tile = read_all(r.tiles[k]);
    EXPECT_EQ(tile.header.point_format, 6);
    EXPECT_EQ(tile.header.version_minor, 4);
    EXPECT_TRUE(tile.header.has_chainage) << "extra-bytes field chainage";
    EXPECT_EQ(tile.header.file_source_id, 7);
    EXPECT_EQ(tile.points.size(), r.tile_points[k]);
    total += tile.points.size();
    for (const LasPoint& p : tile.points) {
      // SPEC 3: chainage of the trolley at the point's time, within the tile.
      EXPECT_GE(p.chainage_m, 50.0 * static_cast<double>(k));
      EXPECT_LT(p.chainage_m, 50.0 * static_cast<double>(k + 1));
      EXPECT_EQ(p.point_source_id, 7);
      // GPS time in survey time: the scan's index follows from it.
      const double t_survey = p.gps_time;
      const double index_f = t_survey * tunnel_->profiles_per_s * tunnel_->points_per_profile;
      const auto index = static_cast<std::size_t>(std::llround(index_f));
      ASSERT_LT(index, truth_->size());
      worst = std::max(worst, (Vec3(p.x, p.y, p.z) - (*truth_)[index]).norm());
      EXPECT_NEAR(p.chainage_m, 48.0 + t_survey * tunnel_->speed_m_s, 1e-6);
    }
  }
  EXPECT_EQ(total, count_);
  EXPECT_LT(worst, 2e-4) << "0.1 mm LAS quantisation of scanner and output coordinates";
}

TEST_F(Cloud, IntensityAndScanAngleCarriedOver) {
  const SurveyConfig config = tunnel_->config(*dir_ / "scan.las");
  CloudOptions options;
  options.out_dir = *dir_ / "out2";
  const CloudResult r = write_point_cloud(config, tunnel_->trajectory(), options);
  ASSERT_EQ(r.tiles.size(), 1u);
  const Tile out = read_all(r.tiles[0]);
  const Tile in = read_all(*dir_ / "scan.las");
  ASSERT_EQ(out.points.size(), in.points.size());
  for (std::size_t k = 0; k < in.points.size(); k += 97) {
    EXPECT_EQ(out.points[k].intensity, in.points[k].intensity);
    EXPECT_NEAR(out.points[k].scan_angle_deg, in.points[k].scan_angle_deg, 1e-6);
    EXPECT_NEAR(out.points[k].gps_time, in.points[k].gps_time + tunnel_->time_offset_s, 1e-9);
  }
}

TEST_F(Cloud, FiltersCountTheirReasons) {
  const SurveyConfig config = tunnel_->config(*dir_ / "scan.las");
  // A trajectory covering only the first half: with the filter, the rest is dropped.
  Trajectory half = tunnel_->trajectory();
  const std::size_t keep = half.size() / 2;
  half.time_s.resize(keep);
  half.chainage_m.resize(keep);
  half.position_nav.resize(keep);
  half.attitude.resize(keep);
  CloudOptions options;
  options.out_dir = *dir_ / "out3";
  options.min_range_m = 2.0;  // the floor below the scanner is closer than 2 m
  options.drop_outside_trajectory = true;
  const CloudResult r = write_point_cloud(config, half, options);
  ASSERT_TRUE(r.filtered.count("min_range"));
  ASSERT_TRUE(r.filtered.count("outside_trajectory"));
  EXPECT_GT(r.filtered.at("min_range"), 0u);
  EXPECT_GT(r.filtered.at("outside_trajectory"), 0u);
  EXPECT_EQ(r.points_in, count_);
  EXPECT_EQ(r.points_out + r.filtered.at("min_range") + r.filtered.at("outside_trajectory"), r.points_in);
  std::uint64_t in_tiles = 0;
  for (std::uint64_t n : r.tile_points) in_tiles += n;
  EXPECT_EQ(in_tiles, r.points_out);
}

TEST_F(Cloud, UnrolledCloudHasChainageAndProfileCoordinates) {
  const SurveyConfig config = tunnel_->config(*dir_ / "scan.las");
  CloudOptions options;
  options.out_dir = *dir_ / "out4";
  options.unrolled = true;
  const CloudResult r = write_point_cloud(config, tunnel_->trajectory(), options);
  ASSERT_EQ(r.unrolled_tiles.size(), 1u);
  EXPECT_EQ(r.unrolled_tiles[0].parent_path().filename(), "cloud_unrolled");
  const Tile u = read_all(r.unrolled_tiles[0]);
  ASSERT_EQ(u.points.size(), count_);
  for (std::size_t k = 0; k < u.points.size(); k += 101) {
    const LasPoint& p = u.points[k];
    EXPECT_NEAR(p.x, p.chainage_m, 2e-4);  // zero boresight: points in the profile plane
    // On the tunnel wall: radius 2.7 about the axis 1.8 m above the track centre.
    EXPECT_NEAR(std::hypot(p.y, p.z - tunnel_->axis_height_m), tunnel_->tunnel_radius_m, 2e-4);
  }
}

}  // namespace
}  // namespace tmls::scan

namespace tmls::scan {
namespace {

TEST_F(Cloud, TileEnteredAgainStaysOneFileInTimeOrder) {
  // Out and back: chainage up to the middle of the run, then down again; tiles of
  // 1 m and a single open writer force every re-entry through a closed file.
  const SurveyConfig config = tunnel_->config(*dir_ / "scan.las");
  Trajectory t = tunnel_->trajectory();
  const double t_mid = 0.5 * (t.time_s.front() + t.time_s.back());
  for (std::size_t k = 0; k < t.size(); ++k) {
    t.chainage_m[k] = t.time_s[k] < t_mid ? t.time_s[k] : 2.0 * t_mid - t.time_s[k];
  }
  CloudOptions options;
  options.out_dir = *dir_ / "out5";
  options.tile_length_m = 1.0;
  options.max_open_tiles = 1;
  options.chunk_points = 3000;
  const CloudResult r = write_point_cloud(config, t, options);
  EXPECT_GT(r.tiles_reopened, 0u);
  EXPECT_EQ(r.points_out, count_);
  std::uint64_t total = 0;
  for (std::size_t k = 0; k < r.tiles.size(); ++k) {
    const Tile tile = read_all(r.tiles[k]);
    ASSERT_EQ(tile.points.size(), r.tile_points[k]) << r.tiles[k];
    total += tile.points.size();
    for (std::size_t j = 1; j < tile.points.size(); ++j) {
      ASSERT_LE(tile.points[j - 1].gps_time, tile.points[j].gps_time) << r.tiles[k] << " point " << j;
    }
    for (const LasPoint& p : tile.points) {
      ASSERT_GE(p.chainage_m, static_cast<double>(k));
      ASSERT_LT(p.chainage_m, static_cast<double>(k + 1));
    }
  }
  EXPECT_EQ(total, count_);
}

}  // namespace
}  // namespace tmls::scan

namespace tmls::scan {
namespace {

std::string file_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

class Warnings : public Feedback {
 public:
  void warn(const std::string& message) override { list.push_back(message); }
  std::vector<std::string> list;
};

// Every tile (and unrolled tile) of two runs, the same bytes.
void expect_same_tiles(const CloudResult& a, const CloudResult& b) {
  ASSERT_EQ(a.tiles.size(), b.tiles.size());
  ASSERT_EQ(a.unrolled_tiles.size(), b.unrolled_tiles.size());
  EXPECT_EQ(a.points_out, b.points_out);
  EXPECT_EQ(a.outside_trajectory, b.outside_trajectory);
  EXPECT_EQ(a.filtered, b.filtered);
  for (std::size_t k = 0; k < a.tiles.size(); ++k) {
    EXPECT_EQ(a.tiles[k].filename(), b.tiles[k].filename());
    EXPECT_TRUE(file_bytes(a.tiles[k]) == file_bytes(b.tiles[k])) << a.tiles[k] << " and " << b.tiles[k];
  }
  for (std::size_t k = 0; k < a.unrolled_tiles.size(); ++k) {
    EXPECT_TRUE(file_bytes(a.unrolled_tiles[k]) == file_bytes(b.unrolled_tiles[k])) << a.unrolled_tiles[k];
  }
}

TEST_F(Cloud, StreamedTrajectoryGivesTheTilesOfTheWholeOne) {
  // The poses from a stream read once beside the scan (a window of epochs a batch) must
  // give the same files as the whole trajectory in memory: with the stream's chainage
  // and with path chainage, the unrolled cloud, and points past the trajectory's end
  // dropped; the window holds a small part of the trajectory.
  const SurveyConfig config = tunnel_->config(*dir_ / "scan.las");
  for (const bool chainage : {true, false}) {
    Trajectory t = tunnel_->trajectory();
    const std::size_t keep = t.size() * 3 / 4;
    t.time_s.resize(keep);
    t.chainage_m.resize(keep);
    t.position_nav.resize(keep);
    t.attitude.resize(keep);
    if (!chainage) t.chainage_m.clear();
    CloudOptions options;
    options.unrolled = true;
    options.tile_length_m = 0.5;
    options.chunk_points = 1024;
    options.drop_outside_trajectory = true;
    options.out_dir = *dir_ / (chainage ? "stream_a" : "stream_c");
    const TrajectoryOpener open = [&t] { return std::make_unique<TrajectoryView>(t); };
    const CloudResult streamed = write_point_cloud(config, open, options);
    options.out_dir = *dir_ / (chainage ? "stream_b" : "stream_d");
    options.whole_trajectory = true;
    const CloudResult whole = write_point_cloud(config, open, options);
    EXPECT_FALSE(streamed.whole_trajectory);
    EXPECT_TRUE(whole.whole_trajectory);
    EXPECT_GT(streamed.window_epochs_max, 1u);
    EXPECT_LT(streamed.window_epochs_max, t.size() / 10);
    ASSERT_TRUE(streamed.filtered.count("outside_trajectory"));
    EXPECT_GT(streamed.tiles.size(), 4u);
    expect_same_tiles(streamed, whole);
  }
}

TEST_F(Cloud, ScanWhoseTimesGoBackTakesTheWholeTrajectoryWithAWarning) {
  // The same scan file twice: the second goes back to the start. The poses then come
  // from the whole trajectory (read again from a second stream), with a warning that
  // says why, and the cloud is the one the whole trajectory gives from the start.
  SurveyConfig config = tunnel_->config(*dir_ / "scan.las");
  config.files.scan.push_back(config.files.scan.front());
  const Trajectory t = tunnel_->trajectory();
  int opened = 0;
  const TrajectoryOpener open = [&] {
    ++opened;
    return std::make_unique<TrajectoryView>(t);
  };
  CloudOptions options;
  options.chunk_points = 4096;
  options.tile_length_m = 1.0;
  options.out_dir = *dir_ / "back_a";
  Warnings warnings;
  const CloudResult streamed = write_point_cloud(config, open, options, warnings);
  EXPECT_EQ(opened, 2);
  EXPECT_TRUE(streamed.whole_trajectory);
  ASSERT_EQ(warnings.list.size(), 1u);
  EXPECT_NE(warnings.list[0].find("go back"), std::string::npos) << warnings.list[0];
  EXPECT_NE(warnings.list[0].find("whole trajectory in memory"), std::string::npos) << warnings.list[0];
  EXPECT_EQ(streamed.points_out, 2 * count_);
  options.out_dir = *dir_ / "back_b";
  options.whole_trajectory = true;
  const CloudResult whole = write_point_cloud(config, t, options);
  expect_same_tiles(streamed, whole);
}

}  // namespace
}  // namespace tmls::scan

#pragma once
// Georeferencing every scan point and writing chainage tiles (SPEC 3,
// docs/pointcloud.md). The per-point kernel is in scan/georeference.hpp.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "tmls/core/feedback.hpp"
#include "tmls/core/trajectory.hpp"
#include "tmls/core/trajectory_stream.hpp"
#include "tmls/io/las.hpp"
#include "tmls/io/survey.hpp"

namespace tmls::scan {

// p_n = r_n(t) + C_b^n(t) (l_b + C_s^b p_s), t = scanner time + offset (SPEC 1, Han 2022 eq. 33).
Vec3 georeference_point(const Trajectory& trajectory, const Calibration& calibration,
                        double scanner_time_s, const Vec3& position_scanner);
// The same with the pose at the point's survey time already found.
Vec3 georeference_point(const Pose& pose, const Calibration& calibration, const Vec3& position_scanner);

// Sees every georeferenced point once, during the point stage's single pass, in scan
// order (n frame, survey time, chainage_m set; filtered points left out): what else
// needs the whole cloud (the report's views) gathers it here instead of reading the
// tiles again. Called from one thread at a time, batch after batch.
class PointObserver {
 public:
  virtual ~PointObserver() = default;
  virtual void observe(std::span<const LasPoint> points) = 0;
};

struct CloudOptions {
  std::filesystem::path out_dir;       // tiles go to out_dir/cloud/
  double tile_length_m = 50.0;
  bool unrolled = false;               // also write the unrolled cloud (x = chainage) to out_dir/cloud_unrolled/
  std::uint16_t point_source_id = 0;   // survey number
  // Filters: off by default, so that points out = points in. Each
  // dropped point is counted under its reason in CloudResult::filtered.
  double min_range_m = 0.0;            // "min_range": closer than this to the scanner (trolley, operator)
  bool drop_outside_trajectory = false;  // "outside_trajectory": time outside the trajectory span
  // Streaming: points per chunk and chunks in flight bound the memory
  // (about chunk_points x chunks_in_flight x 70 bytes, x2 with unrolled). A chunk
  // small enough to stay in the cache between the stages (16 K points, ~1 MB) is
  // read, placed and written without going out to memory in between
  // (docs/pointcloud.md "Performance design").
  std::size_t chunk_points = std::size_t{1} << 14;
  int chunks_in_flight = 8;
  // Tile writers open at once (~2.5 MB each); a closed tile that is entered again
  // (backing up, out and back) is copied into a new writer (CloudResult::tiles_reopened).
  int max_open_tiles = 8;
  bool laz = false;                    // tiles as LAZ (.laz, docs/formats.md#laz) instead of LAS
  // Take every pose from the whole trajectory held in memory, as when the scan's times
  // go back; the same cloud as the moving window gives.
  bool whole_trajectory = false;
  PointObserver* observer = nullptr;   // optional; must outlive the call
  bool validate(std::string* error) const;
};

struct CloudResult {
  std::uint64_t points_in = 0;
  std::uint64_t points_out = 0;
  std::map<std::string, std::uint64_t> filtered;   // reason -> count (empty: none)
  std::vector<std::filesystem::path> tiles;        // in chainage order
  std::vector<std::uint64_t> tile_points;          // points per tile, as `tiles`
  std::vector<std::filesystem::path> unrolled_tiles;
  std::uint64_t tiles_reopened = 0;
  std::uint64_t outside_trajectory = 0;            // points whose time lies outside the trajectory
                                                   // (kept with the end pose unless filtered)
  bool whole_trajectory = false;                   // the trajectory was held whole (the scan's times
                                                   // went back, or CloudOptions::whole_trajectory)
  std::size_t window_epochs_max = 0;               // the most epochs of one batch's window
  double seconds = 0.0;
};

// Tile k holds chainage [k L, (k+1) L) (SPEC 3): index and file name (K0+050.las).
std::int64_t tile_index(double chainage_m, double tile_length_m);
std::string tile_file_name(std::int64_t index, double tile_length_m);

// Opens the trajectory as a stream from its first epoch, a new reader each call.
using TrajectoryOpener = std::function<std::unique_ptr<TrajectorySource>()>;

// The poses come from one stream of the trajectory read alongside the scan: each batch
// of points takes the epochs around its times (TrajectoryWindow, scan/georeference.hpp),
// so that the trajectory is not held whole. The scan's points must then come in time
// order across batches and files (within a batch any order does); where the times go
// back, the trajectory is read whole from a second stream and held from there on, with
// a warning: the cloud is the same either way.
CloudResult write_point_cloud(const SurveyConfig& config, const TrajectoryOpener& open_trajectory,
                              const CloudOptions& options, Feedback& feedback = null_feedback());
// The same from a trajectory in memory (which the fallback then takes as it is).
CloudResult write_point_cloud(const SurveyConfig& config, const Trajectory& trajectory,
                              const CloudOptions& options, Feedback& feedback = null_feedback());

}  // namespace tmls::scan

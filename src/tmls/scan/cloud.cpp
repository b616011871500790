#include "tmls/scan/cloud.hpp"

#include <fmt/format.h>
#include <tbb/parallel_pipeline.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>

#include "tmls/core/chainage.hpp"
#include "tmls/core/error.hpp"
#include "tmls/io/las.hpp"
#include "tmls/scan/georeference.hpp"

namespace tmls::scan {

Vec3 georeference_point(const Trajectory& trajectory, const Calibration& calibration, double scanner_time_s,
                        const Vec3& position_scanner) {
  // The reference form, straight from SPEC 1 with interpolate_pose (angle by angle);
  // the streaming kernel (Georeferencer) is tested against it.
  return georeference_point(interpolate_pose(trajectory, scanner_time_s + calibration.scanner_time_offset_s),
                            calibration, position_scanner);
}

Vec3 georeference_point(const Pose& pose, const Calibration& calibration, const Vec3& position_scanner) {
  const Mat3 R_body_scanner = R_parent_from_mounting(calibration.scanner_boresight);
  return pose.position_nav +
         pose.R_nav_body * (calibration.scanner_lever_arm_body + R_body_scanner * position_scanner);
}

bool CloudOptions::validate(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (out_dir.empty()) return fail("point cloud: no output folder");
  if (!(tile_length_m > 0.0) || !std::isfinite(tile_length_m)) {
    return fail(fmt::format("point cloud: tile length must be a positive number of metres, not {}", tile_length_m));
  }
  if (!(min_range_m >= 0.0) || !std::isfinite(min_range_m)) {
    return fail(fmt::format("point cloud: minimum range must be >= 0 m, not {}", min_range_m));
  }
  if (chunk_points < 1024) return fail("point cloud: chunk_points must be at least 1024");
  if (chunks_in_flight < 1) return fail("point cloud: chunks_in_flight must be at least 1");
  if (max_open_tiles < 1) return fail("point cloud: max_open_tiles must be at least 1");
  return true;
}

std::int64_t tile_index(double chainage_m, double tile_length_m) {
  return static_cast<std::int64_t>(std::floor(chainage_m / tile_length_m));
}

std::string tile_file_name(std::int64_t index, double tile_length_m) {
  const double start = static_cast<double>(index) * tile_length_m;
  // Whole metres as in SPEC 3 (K0+050.las); a fractional tile length keeps millimetres.
  const bool whole = std::fabs(start - std::round(start)) < 1e-9;
  return format_chainage(start, whole ? 0 : 3) + ".las";
}

namespace {

// One chunk of the stream: read, transformed in place, then written out.
struct Batch {
  std::vector<LasPoint> points;
  LasTimeBounds times;  // of `points` as read (scanner time)
  std::vector<Vec3> unrolled_xyz;
  std::vector<LasPoint> unrolled;
  std::vector<Georeferencer::TileRun> runs;  // of `points` (and `unrolled`)
  // The poses: the whole trajectory's Georeferencer, or else the epochs around the
  // points' times (BatchPoses).
  const Georeferencer* whole = nullptr;
  Trajectory window;
  Georeferencer::WindowEnds ends;
  std::string warning;  // given out in the write stage (Feedback is not for threads)
  std::uint64_t read = 0;
  std::uint64_t outside = 0;
  std::uint64_t dropped_range = 0;
  std::uint64_t dropped_outside = 0;
};

class BatchPool {
 public:
  Batch* get() {
    std::lock_guard lock(mutex_);
    if (free_.empty()) {
      all_.push_back(std::make_unique<Batch>());
      return all_.back().get();
    }
    Batch* b = free_.back();
    free_.pop_back();
    return b;
  }
  void put(Batch* b) {
    std::lock_guard lock(mutex_);
    free_.push_back(b);
  }

 private:
  std::mutex mutex_;
  std::vector<std::unique_ptr<Batch>> all_;
  std::vector<Batch*> free_;
};

// Tiles open on first use. At most `max_open` stay open (each writer holds a buffer,
// so a 10 km survey must not keep 200 open): the least recently written is closed.
// A trolley that backs up, or a survey out and back, re-enters a closed tile: its
// file is then copied into a new writer first, so that each tile stays one file with
// its points in time order.
class TileSet {
 public:
  TileSet(std::filesystem::path folder, LasWriterOptions options, double tile_length_m, std::size_t max_open)
      : folder_(std::move(folder)),
        options_(std::move(options)),
        tile_length_m_(tile_length_m),
        max_open_(std::max<std::size_t>(1, max_open)) {}

  void write(std::int64_t index, std::span<const LasPoint> points) {
    Tile& tile = tiles_[index];
    tile.last_use = ++clock_;
    if (!tile.writer) open(index, tile);
    tile.writer->write(points);
  }

  // Closes every tile (renames into place) in chainage order.
  void close(std::vector<std::filesystem::path>& files, std::vector<std::uint64_t>* counts) {
    for (auto& [index, tile] : tiles_) {
      if (tile.writer) {
        tile.count = tile.writer->count();
        tile.writer->close();
        tile.writer.reset();
      }
      files.push_back(path(index));
      if (counts) counts->push_back(tile.count);
    }
    tiles_.clear();
    open_ = 0;
  }

  std::uint64_t reopened() const { return reopened_; }

 private:
  struct Tile {
    std::unique_ptr<LasWriter> writer;
    std::uint64_t count = 0;      // when closed
    std::uint64_t last_use = 0;
    bool on_disk = false;
  };

  std::filesystem::path path(std::int64_t index) const {
    std::filesystem::path p = folder_ / tile_file_name(index, tile_length_m_);
    if (options_.laz) p.replace_extension(".laz");
    return p;
  }

  void open(std::int64_t index, Tile& tile) {
    if (open_ >= max_open_) {
      Tile* lru = nullptr;
      for (auto& [i, t] : tiles_) {
        if (t.writer && (!lru || t.last_use < lru->last_use)) lru = &t;
      }
      lru->count = lru->writer->count();
      lru->writer->close();
      lru->writer.reset();
      lru->on_disk = true;
      --open_;
    }
    tile.writer = std::make_unique<LasWriter>(path(index), options_);
    ++open_;
    if (tile.on_disk) {
      // Re-entered: the points written before come first.
      ++reopened_;
      LasReader previous(path(index));
      std::vector<LasPoint> chunk;
      while (previous.read(chunk, std::size_t{1} << 16) > 0) tile.writer->write(chunk);
    }
  }

  std::filesystem::path folder_;
  LasWriterOptions options_;
  double tile_length_m_;
  std::size_t max_open_;
  std::size_t open_ = 0;
  std::uint64_t clock_ = 0;
  std::uint64_t reopened_ = 0;
  std::map<std::int64_t, Tile> tiles_;
};

// Writes the runs of one tile of one batch.
void write_runs(TileSet& tiles, const std::vector<LasPoint>& points, const std::vector<Georeferencer::TileRun>& runs) {
  std::size_t begin = 0;
  for (const Georeferencer::TileRun& run : runs) {
    tiles.write(run.index, std::span<const LasPoint>(points.data() + begin, run.end - begin));
    begin = run.end;
  }
}

// Where each batch takes its poses from, decided in the read stage batch after batch:
// a window of the one trajectory stream read alongside the scan, or, from the first
// batch whose times go back before the epochs still held (or are not numbers), the
// whole trajectory held in memory.
class BatchPoses {
 public:
  BatchPoses(const SurveyConfig& config, const TrajectoryOpener& open, const Trajectory* in_memory, bool whole)
      : config_(config), open_(open), in_memory_(in_memory) {
    stream_ = open_();
    if (!stream_ || stream_->size() == 0) throw std::invalid_argument("point cloud: empty trajectory");
    if (whole) {
      hold_whole();
    } else {
      window_.emplace(*stream_, config.survey.start_chainage_m, config.survey.chainage_direction);
    }
  }

  void assign(Batch& b, const std::filesystem::path& file, std::uint64_t first_point) {
    b.warning.clear();
    if (!whole_geo_) {
      // The earliest and latest time, as the reader decoded them. A NaN time is passed
      // over there and placed as over the whole trajectory (Georeferencer: NaN coordinates).
      const double t_lo = b.times.min_s, t_hi = b.times.max_s;
      const double most = std::numeric_limits<double>::max();
      const bool finite = t_lo >= -most && t_hi <= most;  // also false when every time is NaN
      // The survey times of the points (as transform() forms them) lie in [lo, hi] + offset.
      const double offset = config_.calibration.scanner_time_offset_s;
      if (finite && window_->cover(t_lo + offset, t_hi + offset, b.window, b.ends)) {
        b.whole = nullptr;
        window_epochs_max_ = std::max(window_epochs_max_, b.window.size());
        return;
      }
      const TrajectoryLayout layout = stream_->layout();
      const double epoch_bytes = 64.0 + (layout.sigma ? 24.0 : 0.0);
      b.warning = fmt::format(
          "{}, from point {}: {}; the point stage holds the whole trajectory in memory from here on ({} epochs, "
          "about {:.0f} MB) instead of the epochs around each batch of points",
          file.string(), first_point,
          finite ? fmt::format("the point times go back to {:.6f} s (survey time), before the epochs still held",
                               t_lo + offset)
                 : std::string("a point time is infinite, or every time is not a number"),
          stream_->size(), epoch_bytes * static_cast<double>(stream_->size()) / 1e6);
      window_.reset();
      stream_.reset();
      hold_whole();
    }
    b.whole = &*whole_geo_;
    b.window = Trajectory{};
  }

  bool whole() const { return whole_geo_.has_value(); }
  std::size_t window_epochs_max() const { return window_epochs_max_; }

 private:
  void hold_whole() {
    if (!in_memory_) {
      stream_ = open_();
      owned_ = collect(*stream_);
      stream_.reset();
      in_memory_ = &owned_;
    }
    whole_geo_.emplace(*in_memory_, config_.calibration, config_.survey.start_chainage_m,
                       config_.survey.chainage_direction);
  }

  const SurveyConfig& config_;
  const TrajectoryOpener& open_;
  const Trajectory* in_memory_;
  std::unique_ptr<TrajectorySource> stream_;
  std::optional<TrajectoryWindow> window_;
  Trajectory owned_;
  std::optional<Georeferencer> whole_geo_;
  std::size_t window_epochs_max_ = 0;
};

CloudResult write_cloud(const SurveyConfig& config, const TrajectoryOpener& open_trajectory,
                        const Trajectory* in_memory, const CloudOptions& options, Feedback& feedback) {
  const auto t_start = std::chrono::steady_clock::now();
  std::string error;
  if (!options.validate(&error)) throw std::invalid_argument(error);
  BatchPoses poses(config, open_trajectory, in_memory, options.whole_trajectory);

  // Open every scan first: a bad file fails before anything is written.
  std::vector<std::unique_ptr<LasReader>> readers;
  std::uint64_t total = 0;
  for (const auto& path : config.files.scan) {
    readers.push_back(std::make_unique<LasReader>(path));
    total += readers.back()->header().point_count;
  }

  LasWriterOptions writer_options;
  writer_options.file_source_id = options.point_source_id;
  writer_options.wkt = config.survey.crs_wkt;  // OGC WKT 1 from PROJ (io/survey_crs.hpp)
  writer_options.chainage_extra_bytes = true;
  writer_options.generating_software = "TMLS";
  writer_options.laz = options.laz;
  const std::filesystem::path cloud_dir = options.out_dir / "cloud";
  std::filesystem::create_directories(cloud_dir);
  TileSet tiles(cloud_dir, writer_options, options.tile_length_m, static_cast<std::size_t>(options.max_open_tiles));
  std::unique_ptr<TileSet> unrolled_tiles;
  if (options.unrolled) {
    const std::filesystem::path dir = options.out_dir / "cloud_unrolled";
    std::filesystem::create_directories(dir);
    LasWriterOptions u = writer_options;
    u.wkt.clear();  // chainage / offsets: not a map projection
    unrolled_tiles =
        std::make_unique<TileSet>(dir, u, options.tile_length_m, static_cast<std::size_t>(options.max_open_tiles));
  }

  CloudResult result;
  BatchPool pool;
  std::size_t reader_index = 0;
  std::uint64_t read_in_file = 0;  // points read from readers[reader_index]
  std::uint64_t written = 0;
  ProgressScope progress(feedback, "point cloud", total);
  const double min_range2 = options.min_range_m * options.min_range_m;

  tbb::parallel_pipeline(
      static_cast<std::size_t>(options.chunks_in_flight),
      // 1. Read (serial, in order).
      tbb::make_filter<void, Batch*>(tbb::filter_mode::serial_in_order,
                                     [&](tbb::flow_control& fc) -> Batch* {
                                       while (reader_index < readers.size()) {
                                         Batch* b = pool.get();
                                         const std::size_t n =
                                             readers[reader_index]->read(b->points, options.chunk_points, b->times);
                                         if (n > 0) {
                                           b->read = n;
                                           poses.assign(*b, config.files.scan[reader_index], read_in_file);
                                           read_in_file += n;
                                           return b;
                                         }
                                         pool.put(b);
                                         readers[reader_index].reset();  // release its buffers
                                         ++reader_index;
                                         read_in_file = 0;
                                       }
                                       fc.stop();
                                       return nullptr;
                                     }) &
          // 2. Georeference, tile, filter (parallel).
          tbb::make_filter<Batch*, Batch*>(
              tbb::filter_mode::parallel,
              [&](Batch* b) -> Batch* {
                std::vector<LasPoint>& pts = b->points;
                b->dropped_range = 0;
                b->dropped_outside = 0;
                if (min_range2 > 0.0) {
                  const auto keep_end = std::remove_if(pts.begin(), pts.end(), [&](const LasPoint& p) {
                    return p.x * p.x + p.y * p.y + p.z * p.z < min_range2;
                  });
                  b->dropped_range = static_cast<std::uint64_t>(pts.end() - keep_end);
                  pts.erase(keep_end, pts.end());
                }
                // Placed in place, the tile runs found, the points outside the
                // trajectory dropped where they are met (drop_outside_trajectory).
                std::optional<Georeferencer> own;
                const Georeferencer& geo =
                    b->whole ? *b->whole
                             : own.emplace(b->window, config.calibration, config.survey.chainage_direction, b->ends);
                Georeferencer::Cursor cursor;
                if (options.unrolled) b->unrolled_xyz.resize(pts.size());
                Georeferencer::TransformOptions place;
                if (options.unrolled) place.unrolled = b->unrolled_xyz;
                place.tile_length_m = options.tile_length_m;
                place.tile_runs = &b->runs;
                place.drop_outside = options.drop_outside_trajectory;
                const Georeferencer::TransformResult placed = geo.transform(pts, cursor, place);
                pts.resize(placed.kept);
                if (options.unrolled) b->unrolled_xyz.resize(placed.kept);
                if (options.drop_outside_trajectory) {
                  b->dropped_outside = placed.outside;
                  b->outside = 0;
                } else {
                  b->outside = placed.outside;
                }
                for (LasPoint& p : pts) p.point_source_id = options.point_source_id;
                if (options.unrolled) {
                  b->unrolled = pts;
                  for (std::size_t j = 0; j < pts.size(); ++j) {
                    b->unrolled[j].x = b->unrolled_xyz[j].x();
                    b->unrolled[j].y = b->unrolled_xyz[j].y();
                    b->unrolled[j].z = b->unrolled_xyz[j].z();
                  }
                }
                return b;
              }) &
          // 3. Write (serial, in order: tiles keep time order).
          tbb::make_filter<Batch*, Batch*>(tbb::filter_mode::serial_in_order,
                                           [&](Batch* b) -> Batch* {
                                             if (!b->warning.empty()) feedback.warn(b->warning);
                                             write_runs(tiles, b->points, b->runs);
                                             if (unrolled_tiles) write_runs(*unrolled_tiles, b->unrolled, b->runs);
                                             result.points_in += b->read;
                                             result.points_out += b->points.size();
                                             result.outside_trajectory += b->outside + b->dropped_outside;
                                             if (b->dropped_range) result.filtered["min_range"] += b->dropped_range;
                                             if (b->dropped_outside) {
                                               result.filtered["outside_trajectory"] += b->dropped_outside;
                                             }
                                             written += b->read;
                                             progress.update(written);
                                             return b;
                                           }) &
          // 4. Observe (serial, in order), beside the writing of the next batch.
          tbb::make_filter<Batch*, void>(tbb::filter_mode::serial_in_order, [&](Batch* b) {
            if (options.observer) options.observer->observe(b->points);
            pool.put(b);
          }));

  result.tiles_reopened = tiles.reopened();
  result.whole_trajectory = poses.whole();
  result.window_epochs_max = poses.window_epochs_max();
  tiles.close(result.tiles, &result.tile_points);
  if (unrolled_tiles) unrolled_tiles->close(result.unrolled_tiles, nullptr);
  if (result.outside_trajectory > 0 && !options.drop_outside_trajectory) {
    feedback.warn(fmt::format("{} scan points lie outside the trajectory's time span; they were placed with "
                              "the pose of its nearest end",
                              result.outside_trajectory));
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return result;
}

}  // namespace

CloudResult write_point_cloud(const SurveyConfig& config, const TrajectoryOpener& open_trajectory,
                              const CloudOptions& options, Feedback& feedback) {
  return write_cloud(config, open_trajectory, nullptr, options, feedback);
}

CloudResult write_point_cloud(const SurveyConfig& config, const Trajectory& trajectory, const CloudOptions& options,
                              Feedback& feedback) {
  if (trajectory.empty()) throw std::invalid_argument("point cloud: empty trajectory");
  const TrajectoryOpener open = [&trajectory] { return std::make_unique<TrajectoryView>(trajectory); };
  return write_cloud(config, open, &trajectory, options, feedback);
}

}  // namespace tmls::scan

#pragma once
// Views of the point cloud for the report: an unrolled intensity image of the lining
// (chainage across, angle round the tunnel up), a zoom of it around a target, a few
// cross-sections, and where each target sits in the image.
//
// They are gathered while the points stream past once (CloudViewBuilder, never the
// whole cloud in memory): `tmls process` feeds the builder during the point stage and
// stores the result as diagnostics/cloud_views.json (docs/formats.md#cloud-views), so
// that the report does not read the tiles again; build_cloud_views reads the LAS
// tiles of a folder that has no stored views.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "tmls/core/feedback.hpp"
#include "tmls/io/las.hpp"

namespace tmls::report {

// A regular grid of values; NaN = no point fell there. Cell (i, j) covers
// x in [x0 + i dx, x0 + (i+1) dx), y likewise; row-major, row j = y.
struct Raster {
  int width = 0, height = 0;
  double x0 = 0.0, dx = 1.0, y0 = 0.0, dy = 1.0;
  std::vector<float> value;
  bool empty() const { return width == 0 || height == 0; }
  float at(int i, int j) const { return value[static_cast<std::size_t>(j) * width + i]; }
};

// The trajectory pieces the views need (columns of trajectory.csv, rising time).
struct TrackLine {
  std::vector<double> time_s, chainage_m, east_m, north_m, height_m, heading_deg;
  bool usable() const { return time_s.size() >= 2 && chainage_m.size() == time_s.size(); }
};

struct TargetRow;

struct TargetSpot {
  std::string id, role, status;
  double east_m = 0.0, north_m = 0.0, height_m = 0.0, chainage_m = 0.0;  // as found
};

struct CloudViewRequest {
  TrackLine track;
  std::vector<TargetSpot> targets;
  std::vector<double> section_chainages_m;   // cross-sections to cut
  double section_thickness_m = 0.10;
  double zoom_from_m = 0.0, zoom_to_m = 0.0;  // zoom window of the unrolled image (empty: none)
  int overview_columns = 1100;               // at most; 1 column >= 0.05 m
  double angle_step_deg = 2.0;
  std::uint64_t max_points = 60'000'000;     // more: every k-th point is used
};

struct TargetMark {
  std::string id, role, status;
  double chainage_m = 0.0;
  double angle_deg = 0.0;   // unrolled angle of the nearest cloud point
  double distance_m = 0.0;  // from the found centre to that point
};

struct CrossSection {
  double chainage_m = 0.0;
  double thickness_m = 0.10;  // of the slice the points were taken from
  Raster image;             // x = offset right of the track centre, y = height above it
  std::uint64_t points = 0;
};

struct CloudViews {
  bool available = false;
  bool gathered_in_stream = false;     // by the point stage (stored), not by reading the tiles
  std::vector<std::string> notes;      // what could not be read, and why
  std::uint64_t points_read = 0;       // all points in the tiles
  std::uint64_t points_used = 0;       // after subsampling
  std::size_t tiles_read = 0;
  bool chainage_from_tiles = false;    // the "chainage" extra bytes were used
  double seconds = 0.0;
  Raster overview;                     // mean intensity, 0..65535
  Raster zoom;
  std::vector<CrossSection> sections;
  std::vector<TargetMark> marks;
};

// Unrolled angle: 0 at the crown, +90 the left wall, -90 the right wall (looking up
// chainage), +-180 the invert. From the LAS scan angle (SPEC 2: 0 = straight down,
// positive toward -y, the right).
double unrolled_angle_deg(double scan_angle_deg);

// The views the report shows for a survey: a cross-section at the first found check
// target (else the first found target) with a zoom of 12 m around it, and sections at
// 30 % and 70 % (or 50 %) of the chainage span. `targets`: rows of targets.csv.
CloudViewRequest plan_cloud_views(TrackLine track, const std::vector<TargetRow>& targets);

// Accumulates the views over points given in chunks, in time order (SPEC 3 point
// order within the stream). `total_points` sets the subsampling (request.max_points);
// `points_have_chainage`: the points carry chainage_m (else it is taken from the
// track at each point's time).
class CloudViewBuilder {
 public:
  CloudViewBuilder(CloudViewRequest request, std::uint64_t total_points, bool points_have_chainage);
  void add(std::span<const LasPoint> points);
  // Rasters and marks; call once.
  CloudViews finish();

 private:
  struct State;
  std::shared_ptr<State> state_;
};

// Reads the LAS tiles in one streaming pass (io LasReader, chunks).
CloudViews build_cloud_views(const std::vector<std::filesystem::path>& tiles, const CloudViewRequest& request,
                             Feedback& feedback = null_feedback());

// diagnostics/cloud_views.json (docs/formats.md#cloud-views), written atomically;
// the reader throws InputError (file, what) on a file it cannot use.
void write_cloud_views_json(const std::filesystem::path& path, const CloudViews& views);
CloudViews read_cloud_views_json(const std::filesystem::path& path);

// The views as read_cloud_views_json gives them back from that file (raster values
// in whole intensity units, gathered_in_stream set), without reading it: what
// `tmls process` hands its report, so that the page is the one the file gives.
CloudViews as_stored(CloudViews views);

}  // namespace tmls::report

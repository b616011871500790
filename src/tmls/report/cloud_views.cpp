#include "tmls/report/cloud_views.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <fstream>
#include <nlohmann/json.hpp>

#include "tmls/core/angles.hpp"
#include "tmls/core/error.hpp"
#include "tmls/io/atomic_file.hpp"
#include "tmls/io/las.hpp"
#include "tmls/report/output_folder.hpp"

namespace tmls::report {
namespace {

constexpr float kEmpty = std::numeric_limits<float>::quiet_NaN();

// Sums and counts on a grid, turned into a mean raster at the end. They are held
// column by column (cell (i, j) at i * height + j): the points of one profile share a
// chainage column and sweep its angles, so they stay within a few kB instead of
// touching a new row (and page) at every point; the raster itself is row by row.
struct Accumulator {
  Raster r;
  std::vector<double> sum;
  std::vector<std::uint32_t> count;
  double inv_dx = 1.0, inv_dy = 1.0;

  void init(double x0, double x1, int width, double y0, double y1, int height) {
    r.width = std::max(1, width);
    r.height = std::max(1, height);
    r.x0 = x0;
    r.y0 = y0;
    r.dx = (x1 - x0) / r.width;
    r.dy = (y1 - y0) / r.height;
    inv_dx = 1.0 / r.dx;
    inv_dy = 1.0 / r.dy;
    sum.assign(static_cast<std::size_t>(r.width) * r.height, 0.0);
    count.assign(sum.size(), 0);
  }
  // The grid as the per-point loop uses it, copied out of the accumulator: a sum or
  // count written per point could alias the accumulator's own fields (a double, an
  // int), which the compiler would then reload for every point.
  struct Cells {
    double x0, inv_dx, y0, inv_dy, width, height;
    std::size_t rows;
    double* sum;
    std::uint32_t* count;
    // The cell row of y (the angle), or -1 outside the grid.
    double row(double y) const {
      const double fj = (y - y0) * inv_dy;
      return fj >= 0 && fj < height ? fj : -1.0;  // also -1 for NaN
    }
    // Adds v at (x, the row `fj` from row()).
    void add(double x, double fj, double v) const {
      const double fi = (x - x0) * inv_dx;
      // Also false for NaN; truncation is floor for the non-negative values left.
      if (!(fi >= 0 && fi < width && fj >= 0)) return;
      // Through a signed integer: the cells are far below 2^63, and the signed
      // conversion is one instruction (the unsigned one tests for 2^63 first).
      const auto k = static_cast<std::size_t>(static_cast<std::int64_t>(fi)) * rows +
                     static_cast<std::size_t>(static_cast<std::int64_t>(fj));
      sum[k] += v;
      ++count[k];
    }
  };
  // None when the raster is empty (every point misses it).
  Cells cells() {
    if (r.empty()) return {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0, nullptr, nullptr};
    return {r.x0, inv_dx, r.y0, inv_dy, static_cast<double>(r.width), static_cast<double>(r.height),
            static_cast<std::size_t>(r.height), sum.data(), count.data()};
  }
  // Mean per cell; an empty cell takes the nearest filled one within `fill` cells
  // along x in its row (profiles sparser than the cells leave regular gaps).
  Raster finish(int fill) {
    r.value.assign(sum.size(), kEmpty);
    const auto width = static_cast<std::size_t>(r.width), height = static_cast<std::size_t>(r.height);
    for (std::size_t i = 0; i < width; ++i) {
      for (std::size_t j = 0; j < height; ++j) {
        const std::size_t k = i * height + j;
        if (count[k]) r.value[j * width + i] = static_cast<float>(sum[k] / count[k]);
      }
    }
    if (fill <= 0) return r;
    const std::vector<float> src = r.value;
    for (int j = 0; j < r.height; ++j) {
      const std::size_t row = static_cast<std::size_t>(j) * r.width;
      for (int i = 0; i < r.width; ++i) {
        if (!std::isnan(src[row + i])) continue;
        for (int d = 1; d <= fill; ++d) {
          if (i - d >= 0 && !std::isnan(src[row + i - d])) {
            r.value[row + i] = src[row + i - d];
            break;
          }
          if (i + d < r.width && !std::isnan(src[row + i + d])) {
            r.value[row + i] = src[row + i + d];
            break;
          }
        }
      }
    }
    return r;
  }
};

struct SectionWork {
  double chainage_m = 0.0;
  double east = 0.0, north = 0.0, height = 0.0;
  double fwd_e = 0.0, fwd_n = 1.0;   // horizontal forward axis
  std::vector<float> right, up, intensity;
  std::uint64_t seen = 0;
};

constexpr std::size_t kSectionCap = 300000;

// Index of the first epoch whose chainage reaches c (trajectory order), or none.
std::size_t epoch_at_chainage(const TrackLine& t, double c) {
  for (std::size_t i = 1; i < t.chainage_m.size(); ++i) {
    const double a = t.chainage_m[i - 1], b = t.chainage_m[i];
    if ((a <= c && c <= b) || (b <= c && c <= a)) return i;
  }
  return t.chainage_m.size();
}

Raster rasterise_section(const SectionWork& s) {
  Raster r;
  if (s.right.empty()) return r;
  auto [xmin, xmax] = std::minmax_element(s.right.begin(), s.right.end());
  auto [ymin, ymax] = std::minmax_element(s.up.begin(), s.up.end());
  const double x0 = std::max(-20.0, static_cast<double>(*xmin)) - 0.1;
  const double x1 = std::min(20.0, static_cast<double>(*xmax)) + 0.1;
  const double y0 = std::max(-5.0, static_cast<double>(*ymin)) - 0.1;
  const double y1 = std::min(20.0, static_cast<double>(*ymax)) + 0.1;
  const double cell = std::max(0.02, std::max(x1 - x0, y1 - y0) / 300.0);
  r.x0 = x0;
  r.y0 = y0;
  r.dx = r.dy = cell;
  r.width = static_cast<int>(std::ceil((x1 - x0) / cell));
  r.height = static_cast<int>(std::ceil((y1 - y0) / cell));
  r.value.assign(static_cast<std::size_t>(r.width) * r.height, kEmpty);
  for (std::size_t k = 0; k < s.right.size(); ++k) {
    const double fi = std::floor((s.right[k] - x0) / cell);
    const double fj = std::floor((s.up[k] - y0) / cell);
    if (!(fi >= 0 && fi < r.width && fj >= 0 && fj < r.height)) continue;
    // Brightest return per cell, each point drawn 3 x 3 cells so that it shows at
    // page scale: targets stand out, the lining stays continuous.
    const int ci = static_cast<int>(fi), cj = static_cast<int>(fj);
    for (int j = std::max(0, cj - 1); j <= std::min(r.height - 1, cj + 1); ++j) {
      for (int i = std::max(0, ci - 1); i <= std::min(r.width - 1, ci + 1); ++i) {
        float& v = r.value[static_cast<std::size_t>(j) * r.width + static_cast<std::size_t>(i)];
        if (std::isnan(v) || s.intensity[k] > v) v = s.intensity[k];
      }
    }
  }
  return r;
}

}  // namespace

double unrolled_angle_deg(double scan_angle_deg) {
  // scan angle 180 (up) -> 0; +90 (the right wall, toward -y) -> -90; 0 (down) -> 180;
  // wrapped into (-180, 180] in degrees (the point stage calls this for every point).
  const double a = scan_angle_deg + 180.0;
  if (a > -180.0 && a <= 180.0) return a;
  if (a > 180.0 && a <= 540.0) return a - 360.0;
  double w = std::fmod(a + 180.0, 360.0);
  if (w <= 0.0) w += 360.0;
  return w - 180.0;
}

CloudViewRequest plan_cloud_views(TrackLine track, const std::vector<TargetRow>& targets) {
  CloudViewRequest req;
  req.track = std::move(track);
  const TargetRow* focus = nullptr;
  for (const auto& t : targets) {
    if (!t.found() || !std::isfinite(t.chainage_m)) continue;
    req.targets.push_back({t.id, t.role, t.status, t.east_m, t.north_m, t.height_m, t.chainage_m});
    if (!focus || (t.role == "check" && focus->role != "check")) focus = &t;
  }
  double c0 = std::numeric_limits<double>::quiet_NaN(), c1 = c0;
  if (req.track.usable()) {
    const auto [lo, hi] = std::minmax_element(req.track.chainage_m.begin(), req.track.chainage_m.end());
    c0 = *lo;
    c1 = *hi;
  }
  if (focus) {
    req.section_chainages_m.push_back(focus->chainage_m);
    req.zoom_from_m = focus->chainage_m - 6.0;
    req.zoom_to_m = focus->chainage_m + 6.0;
  }
  if (std::isfinite(c0)) {
    for (double q : {0.3, 0.7, 0.5}) {
      if (req.section_chainages_m.size() >= 3) break;
      const double c = c0 + q * (c1 - c0);
      bool near = false;
      for (double s : req.section_chainages_m) near = near || std::fabs(s - c) < 10.0;
      if (!near) req.section_chainages_m.push_back(c);
    }
    std::sort(req.section_chainages_m.begin(), req.section_chainages_m.end());
    if (!focus) {
      req.zoom_from_m = 0.5 * (c0 + c1) - 6.0;
      req.zoom_to_m = 0.5 * (c0 + c1) + 6.0;
    }
  }
  return req;
}

namespace {
struct MarkWork {
  TargetMark mark;
  double east = 0.0, north = 0.0, height = 0.0;
  double best = 0.25;  // only points closer than this count
  bool hit = false;
};
}  // namespace

struct CloudViewBuilder::State {
  CloudViewRequest req;
  bool all_chainage = true;
  bool have_track = false;
  std::uint64_t stride = 1;
  std::uint64_t index = 0;
  std::size_t hint = 0;
  bool want_zoom = false;
  Accumulator overview, zoom;
  std::vector<SectionWork> sections;
  std::vector<MarkWork> marks;
  CloudViews views;
  // Which chainage cells lie near a section (kNearSection) or a mark (kNearMark): a
  // point in any other cell skips their loops, which would find nothing for it.
  double near_c0 = 0.0;
  std::vector<std::uint8_t> near;
  bool all_near = false;
  // The near map as the point loop reads it (locals, not reloaded after each store).
  struct NearMap {
    const std::uint8_t* cells;
    double c0, size;
    bool all;
    std::uint8_t at(double c) const {
      if (all) return kNearSection | kNearMark;
      // Cell floor(k); for k >= 0 (the only cells there are) that is its truncation,
      // and floor(k) lies in [0, size) exactly when k does.
      const double k = (c - c0) * (1.0 / kNearCell_m);
      // Also false for NaN: such a point goes through the loops, as before.
      if (k >= 0.0 && k < size) return cells[static_cast<std::int64_t>(k)];
      return std::isnan(k) ? kNearSection | kNearMark : 0;
    }
  };
  NearMap near_map() const { return {near.data(), near_c0, static_cast<double>(near.size()), all_near}; }
  static constexpr double kNearCell_m = 0.5;
  static constexpr std::uint8_t kNearSection = 1, kNearMark = 2;
  static constexpr double kSectionReach_m = 3.0, kMarkReach_m = 1.0;  // as in add()
};

CloudViewBuilder::CloudViewBuilder(CloudViewRequest request, std::uint64_t total, bool points_have_chainage)
    : state_(std::make_shared<State>()) {
  State& st = *state_;
  st.req = std::move(request);
  const CloudViewRequest& req = st.req;
  const TrackLine& track = req.track;
  st.have_track = track.usable();
  st.all_chainage = points_have_chainage;
  st.views.chainage_from_tiles = points_have_chainage;
  st.stride = std::max<std::uint64_t>(1, (total + req.max_points - 1) / std::max<std::uint64_t>(1, req.max_points));

  // Chainage span from the trajectory; without one, 50 m per 100 k points is a guess
  // that only sets the image's width.
  double c_min = 0.0, c_max = 0.0;
  if (st.have_track) {
    const auto [lo, hi] = std::minmax_element(track.chainage_m.begin(), track.chainage_m.end());
    c_min = *lo;
    c_max = *hi;
  }
  if (!(c_max > c_min)) {
    c_min = 0.0;
    c_max = std::max(50.0, 50.0 * static_cast<double>(total) / 1e5);
  }
  const double step = req.angle_step_deg > 0 ? req.angle_step_deg : 1.0;
  const int rows = static_cast<int>(std::lround(360.0 / step));
  const int columns =
      std::clamp(static_cast<int>(std::ceil((c_max - c_min) / 0.05)), 1, std::max(1, req.overview_columns));
  st.overview.init(c_min, c_max, columns, -180.0, 180.0, rows);
  st.want_zoom = req.zoom_to_m > req.zoom_from_m;
  if (st.want_zoom) {
    const int zc = std::clamp(static_cast<int>(std::ceil((req.zoom_to_m - req.zoom_from_m) / 0.02)), 1, 2000);
    st.zoom.init(req.zoom_from_m, req.zoom_to_m, zc, -180.0, 180.0, rows);
  }

  if (st.have_track) {
    for (double c : req.section_chainages_m) {
      const std::size_t i = epoch_at_chainage(track, c);
      if (i >= track.chainage_m.size()) continue;
      SectionWork s;
      s.chainage_m = c;
      const double a = track.chainage_m[i - 1], b = track.chainage_m[i];
      const double f = b != a ? (c - a) / (b - a) : 0.0;
      auto lerp = [&](const std::vector<double>& v) { return v[i - 1] + f * (v[i] - v[i - 1]); };
      s.east = lerp(track.east_m);
      s.north = lerp(track.north_m);
      s.height = lerp(track.height_m);
      const double heading = deg_to_rad(track.heading_deg[i]);
      s.fwd_e = std::sin(heading);
      s.fwd_n = std::cos(heading);
      st.sections.push_back(std::move(s));
    }
  }
  // The cells of the near map: every cell that meets [c - reach, c + reach] of a
  // section or a mark, and one more on either side against rounding.
  {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    bool finite = true;
    for (const auto& sw : st.sections) {
      finite = finite && std::isfinite(sw.chainage_m);
      lo = std::min(lo, sw.chainage_m - State::kSectionReach_m);
      hi = std::max(hi, sw.chainage_m + State::kSectionReach_m);
    }
    for (const auto& t : req.targets) {
      finite = finite && std::isfinite(t.chainage_m);
      lo = std::min(lo, t.chainage_m - State::kMarkReach_m);
      hi = std::max(hi, t.chainage_m + State::kMarkReach_m);
    }
    if (!finite || (lo <= hi && hi - lo >= 1e6)) {
      st.all_near = true;  // not a number, or a span too long for a map: every point through the loops
    } else if (lo <= hi) {
      st.near_c0 = lo - 2.0 * State::kNearCell_m;
      const auto cells = static_cast<long long>(std::ceil((hi - st.near_c0) / State::kNearCell_m)) + 3;
      st.near.assign(static_cast<std::size_t>(cells), 0);
      auto flag = [&](double c, double reach, std::uint8_t bit) {
        const auto k0 = static_cast<long long>(std::floor((c - reach - st.near_c0) / State::kNearCell_m)) - 1;
        const auto k1 = static_cast<long long>(std::floor((c + reach - st.near_c0) / State::kNearCell_m)) + 1;
        for (long long k = std::max(0LL, k0); k <= std::min(cells - 1, k1); ++k) st.near[static_cast<std::size_t>(k)] |= bit;
      };
      for (const auto& sw : st.sections) flag(sw.chainage_m, State::kSectionReach_m, State::kNearSection);
      for (const auto& t : req.targets) flag(t.chainage_m, State::kMarkReach_m, State::kNearMark);
    }
  }
  for (const auto& t : req.targets) {
    MarkWork m;
    m.mark.id = t.id;
    m.mark.role = t.role;
    m.mark.status = t.status;
    m.mark.chainage_m = t.chainage_m;
    m.east = t.east_m;
    m.north = t.north_m;
    m.height = t.height_m;
    st.marks.push_back(std::move(m));
  }
}

void CloudViewBuilder::add(std::span<const LasPoint> points) {
  State& st = *state_;
  const CloudViewRequest& req = st.req;
  const TrackLine& track = req.track;
  const double half_thickness = 0.5 * req.section_thickness_m;
  const Accumulator::Cells overview = st.overview.cells();
  const Accumulator::Cells zoom =
      st.want_zoom ? st.zoom.cells() : Accumulator::Cells{0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0, nullptr, nullptr};
  // The zoom shares the overview's rows (the same angles and step): one row for both.
  const bool same_rows = zoom.y0 == overview.y0 && zoom.inv_dy == overview.inv_dy && zoom.height == overview.height;
  const State::NearMap near_map = st.near_map();
  const std::uint64_t stride = st.stride;
  const bool all_chainage = st.all_chainage;
  std::uint64_t used = 0;
  for (const LasPoint& p : points) {
    if (stride > 1 && (st.index++ % stride) != 0) continue;
    double c = p.chainage_m;
    if (!all_chainage || !std::isfinite(c)) {
      if (!st.have_track) continue;
      // Points are in time order: walk the trajectory with a hint.
      const auto& ts = track.time_s;
      std::size_t& hint = st.hint;
      if (hint + 1 >= ts.size() || p.gps_time < ts[hint]) hint = 0;
      while (hint + 2 < ts.size() && ts[hint + 1] <= p.gps_time) ++hint;
      const double t0 = ts[hint], t1 = ts[hint + 1];
      const double f = std::clamp(t1 > t0 ? (p.gps_time - t0) / (t1 - t0) : 0.0, 0.0, 1.0);
      c = track.chainage_m[hint] + f * (track.chainage_m[hint + 1] - track.chainage_m[hint]);
    }
    ++used;
    const double angle = unrolled_angle_deg(p.scan_angle_deg);
    const double value = p.intensity;
    const double row = overview.row(angle);
    if (row >= 0) overview.add(c, row, value);
    if (zoom.sum) {
      const double zoom_row = same_rows ? row : zoom.row(angle);
      if (zoom_row >= 0) zoom.add(c, zoom_row, value);
    }
    const std::uint8_t near = near_map.at(c);
    if (!near) continue;
    for (auto& s : st.sections) {
      if (!(near & State::kNearSection)) break;  // none near this point
      if (std::fabs(c - s.chainage_m) > State::kSectionReach_m) continue;
      const double de = p.x - s.east, dn = p.y - s.north;
      const double along = de * s.fwd_e + dn * s.fwd_n;
      if (std::fabs(along) > half_thickness) continue;
      ++s.seen;
      if (s.right.size() >= kSectionCap) continue;
      s.right.push_back(static_cast<float>(de * s.fwd_n - dn * s.fwd_e));
      s.up.push_back(static_cast<float>(p.z - s.height));
      s.intensity.push_back(static_cast<float>(p.intensity));
    }
    for (auto& m : st.marks) {
      if (!(near & State::kNearMark)) break;  // none near this point
      if (std::fabs(c - m.mark.chainage_m) > State::kMarkReach_m) continue;
      const double d = std::sqrt((p.x - m.east) * (p.x - m.east) + (p.y - m.north) * (p.y - m.north) +
                                 (p.z - m.height) * (p.z - m.height));
      if (d < m.best) {
        m.best = d;
        m.hit = true;
        m.mark.angle_deg = angle;
        m.mark.distance_m = d;
      }
    }
  }
  st.views.points_used += used;
  st.views.points_read += points.size();
}

CloudViews CloudViewBuilder::finish() {
  State& st = *state_;
  CloudViews views = std::move(st.views);
  views.overview = st.overview.finish(4);
  if (st.want_zoom) views.zoom = st.zoom.finish(6);
  for (const auto& s : st.sections) {
    CrossSection cs;
    cs.chainage_m = s.chainage_m;
    cs.thickness_m = st.req.section_thickness_m;
    cs.points = s.seen;
    cs.image = rasterise_section(s);
    if (!cs.image.empty()) views.sections.push_back(std::move(cs));
  }
  for (const auto& m : st.marks) {
    if (m.hit) views.marks.push_back(m.mark);
  }
  views.available = views.points_used > 0;
  if (!views.available) views.notes.push_back("no points could be placed along the tunnel");
  return views;
}

CloudViews build_cloud_views(const std::vector<std::filesystem::path>& tiles, const CloudViewRequest& req,
                             Feedback& feedback) {
  const auto start = std::chrono::steady_clock::now();
  CloudViews views;
  if (tiles.empty()) {
    views.notes.push_back("no LAS tiles in cloud/");
    return views;
  }
  // Headers first: point counts and whether tiles carry chainage.
  std::uint64_t total = 0;
  bool all_chainage = true;
  std::vector<std::filesystem::path> readable;
  std::vector<std::string> notes;
  for (const auto& path : tiles) {
    try {
      LasReader reader(path);
      total += reader.header().point_count;
      all_chainage = all_chainage && reader.header().has_chainage;
      readable.push_back(path);
    } catch (const std::exception& e) {
      notes.push_back(fmt::format("{}: {}", path.filename().string(), e.what()));
    }
  }
  if (readable.empty()) {
    views.notes = std::move(notes);
    return views;
  }
  if (!all_chainage && !req.track.usable()) {
    views.notes = std::move(notes);
    views.notes.push_back("tiles without chainage and no trajectory.csv: cannot place points along the tunnel");
    return views;
  }

  CloudViewBuilder builder(req, total, all_chainage);
  ProgressScope progress(feedback, "report: reading the cloud", total);
  std::vector<LasPoint> chunk;
  std::uint64_t read = 0;
  std::size_t tiles_read = 0;
  for (const auto& path : readable) {
    try {
      LasReader reader(path);
      while (reader.read(chunk, 1 << 18) > 0) {
        builder.add(chunk);
        read += chunk.size();
        progress.update(read);
      }
      ++tiles_read;
    } catch (const std::exception& e) {
      notes.push_back(fmt::format("{}: {}", path.filename().string(), e.what()));
    }
  }
  views = builder.finish();
  views.tiles_read = tiles_read;
  views.notes.insert(views.notes.begin(), notes.begin(), notes.end());
  views.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return views;
}

// diagnostics/cloud_views.json ------------------------------------------------------

namespace {

constexpr int kViewsFormat = 1;

// A raster's header, its values left to raster_values_text: `values` holds the
// stand-in number `values_mark` until the document is dumped.
nlohmann::json raster_json(const Raster& r, std::int64_t values_mark) {
  nlohmann::json j;
  j["width"] = r.width;
  j["height"] = r.height;
  j["x0"] = r.x0;
  j["dx"] = r.dx;
  j["y0"] = r.y0;
  j["dy"] = r.dy;
  j["values"] = values_mark;
  return j;
}

// The values as nlohmann's dump writes an array of integers and nulls: whole
// intensity units (0..65535), row-major, row j = y; null = no point. Written
// directly, a few MB of them without a JSON node each.
void append_raster_values(std::string& out, const Raster& r) {
  out += '[';
  bool first = true;
  for (float v : r.value) {
    if (!first) out += ',';
    first = false;
    if (std::isnan(v)) {
      out += "null";
    } else {
      const std::int64_t n = static_cast<std::int64_t>(std::lround(v));
      char digits[24];
      const auto end = std::to_chars(digits, digits + sizeof digits, n).ptr;
      out.append(digits, end);
    }
  }
  out += ']';
}

Raster raster_from_json(const nlohmann::json& j, const std::string& file, const std::string& what) {
  Raster r;
  if (j.is_null()) return r;
  r.width = j.at("width").get<int>();
  r.height = j.at("height").get<int>();
  r.x0 = j.at("x0").get<double>();
  r.dx = j.at("dx").get<double>();
  r.y0 = j.at("y0").get<double>();
  r.dy = j.at("dy").get<double>();
  const auto& values = j.at("values");
  if (r.width < 0 || r.height < 0 || !values.is_array() ||
      values.size() != static_cast<std::size_t>(r.width) * static_cast<std::size_t>(r.height) ||
      !(r.dx > 0.0) || !(r.dy > 0.0)) {
    throw InputError(file, 0, what, "raster size does not match its values");
  }
  r.value.reserve(values.size());
  for (const auto& v : values) {
    r.value.push_back(v.is_null() ? kEmpty : v.get<float>());
  }
  return r;
}

}  // namespace

void write_cloud_views_json(const std::filesystem::path& path, const CloudViews& views) {
  // Each raster's values stand as a number no raster holds ("values":-1000000000000000000-k,
  // a key and number no string can show unescaped), replaced after the dump by the
  // values' own text: the bytes of the whole document dumped with the values in it.
  std::vector<const Raster*> rasters;
  auto mark = [&](const Raster& r) {
    rasters.push_back(&r);
    return -1000000000000000000 - static_cast<std::int64_t>(rasters.size() - 1);
  };
  nlohmann::json j;
  j["format"] = kViewsFormat;
  j["available"] = views.available;
  j["points_read"] = views.points_read;
  j["points_used"] = views.points_used;
  j["tiles"] = views.tiles_read;
  j["chainage_from_points"] = views.chainage_from_tiles;
  j["notes"] = views.notes;
  j["overview"] = views.overview.empty() ? nlohmann::json() : raster_json(views.overview, mark(views.overview));
  j["zoom"] = views.zoom.empty() ? nlohmann::json() : raster_json(views.zoom, mark(views.zoom));
  j["sections"] = nlohmann::json::array();
  for (const CrossSection& s : views.sections) {
    j["sections"].push_back({{"chainage_m", s.chainage_m},
                             {"thickness_m", s.thickness_m},
                             {"points", s.points},
                             {"image", raster_json(s.image, mark(s.image))}});
  }
  j["marks"] = nlohmann::json::array();
  for (const TargetMark& m : views.marks) {
    j["marks"].push_back({{"id", m.id},
                          {"role", m.role},
                          {"status", m.status},
                          {"chainage_m", m.chainage_m},
                          {"angle_deg", m.angle_deg},
                          {"distance_m", m.distance_m}});
  }
  const std::string skeleton = j.dump();
  std::size_t values_chars = 0;
  for (const Raster* r : rasters) values_chars += 6 * r->value.size() + 2;
  std::string text;
  text.reserve(skeleton.size() + values_chars + 1);
  // The marks in the order the dump placed them (its keys sorted).
  std::vector<std::pair<std::size_t, std::size_t>> places;  // (where, which raster)
  for (std::size_t k = 0; k < rasters.size(); ++k) {
    const std::string key = "\"values\":" + std::to_string(-1000000000000000000 - static_cast<std::int64_t>(k));
    const std::size_t at = skeleton.find(key);
    if (at == std::string::npos) throw std::logic_error("write_cloud_views_json: a raster's values mark is missing");
    places.emplace_back(at, k);
  }
  std::sort(places.begin(), places.end());
  std::size_t from = 0;
  for (const auto& [at, k] : places) {
    constexpr std::size_t kKeyChars = 9;  // "values":
    text.append(skeleton, from, at + kKeyChars - from);
    append_raster_values(text, *rasters[k]);
    from = skeleton.find_first_of(",}", at + kKeyChars);
  }
  text.append(skeleton, from, std::string::npos);
  text += '\n';
  write_file_atomically(path, text);
}

CloudViews as_stored(CloudViews views) {
  auto round_values = [](Raster& r) {
    for (float& v : r.value) {
      if (!std::isnan(v)) v = static_cast<float>(std::lround(v));  // raster_json
    }
  };
  // An empty overview or zoom is written as null and read back as no raster.
  for (Raster* r : {&views.overview, &views.zoom}) {
    if (r->empty()) *r = Raster{};
    round_values(*r);
  }
  for (CrossSection& s : views.sections) round_values(s.image);
  views.gathered_in_stream = true;
  views.seconds = 0.0;
  return views;
}

CloudViews read_cloud_views_json(const std::filesystem::path& path) {
  const std::string file = path.string();
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(file, 0, "", "cannot open");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(file, 0, "", fmt::format("not JSON ({})", e.what()));
  }
  CloudViews v;
  try {
    if (j.at("format").get<int>() != kViewsFormat) {
      throw InputError(file, 0, "format", fmt::format("format {} is not {}", j.at("format").dump(), kViewsFormat));
    }
    v.available = j.at("available").get<bool>();
    v.gathered_in_stream = true;
    v.points_read = j.at("points_read").get<std::uint64_t>();
    v.points_used = j.at("points_used").get<std::uint64_t>();
    v.tiles_read = j.at("tiles").get<std::size_t>();
    v.chainage_from_tiles = j.at("chainage_from_points").get<bool>();
    v.notes = j.at("notes").get<std::vector<std::string>>();
    v.overview = raster_from_json(j.at("overview"), file, "overview");
    v.zoom = raster_from_json(j.at("zoom"), file, "zoom");
    for (const auto& s : j.at("sections")) {
      CrossSection cs;
      cs.chainage_m = s.at("chainage_m").get<double>();
      cs.thickness_m = s.value("thickness_m", cs.thickness_m);
      cs.points = s.at("points").get<std::uint64_t>();
      cs.image = raster_from_json(s.at("image"), file, "sections");
      v.sections.push_back(std::move(cs));
    }
    for (const auto& m : j.at("marks")) {
      TargetMark mark;
      mark.id = m.at("id").get<std::string>();
      mark.role = m.at("role").get<std::string>();
      mark.status = m.at("status").get<std::string>();
      mark.chainage_m = m.at("chainage_m").get<double>();
      mark.angle_deg = m.at("angle_deg").get<double>();
      mark.distance_m = m.at("distance_m").get<double>();
      v.marks.push_back(std::move(mark));
    }
  } catch (const nlohmann::json::exception& e) {
    throw InputError(file, 0, "", fmt::format("unexpected content ({})", e.what()));
  }
  return v;
}

}  // namespace tmls::report

#include "tmls/report/cloud_views.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <charconv>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <type_traits>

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
// The sums are whole numbers (intensities 0..65535, fewer than 2^32 points a cell),
// exact in the double of the mean.
struct Accumulator {
  Raster r;
  std::vector<std::uint64_t> sum;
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
    sum.assign(static_cast<std::size_t>(r.width) * r.height, 0);
    count.assign(sum.size(), 0);
  }
  // The grid as the per-point loop uses it, copied out of the accumulator: a sum or
  // count written per point could alias the accumulator's own fields, which the
  // compiler would then reload for every point.
  struct Cells {
    double x0, inv_dx, y0, inv_dy, width, height;
    std::size_t rows;
    std::uint64_t* sum;
    std::uint32_t* count;
    // The cell row of y (the angle), or -1 outside the grid.
    double row(double y) const {
      const double fj = (y - y0) * inv_dy;
      return fj >= 0 && fj < height ? fj : -1.0;  // also -1 for NaN
    }
    // Adds v at (x, the row `fj` from row()).
    void add(double x, double fj, std::uint16_t v) const {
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
        if (count[k]) {
          r.value[j * width + i] = static_cast<float>(static_cast<double>(sum[k]) / static_cast<double>(count[k]));
        }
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
  static constexpr double kSectionReach_m = 3.0, kMarkReach_m = 1.0;  // as in near_point()

  // The point loop by runs. Every cell a point goes to is a step function of its
  // chainage (the overview's and the zoom's column; whether it is within reach of each
  // section and mark, below, within or above it) and of its scan angle (the row): each
  // is non-decreasing in the value (a difference and a product by a positive constant,
  // rounded: rounding keeps the order), the row on each of the two pieces where
  // unrolled_angle_deg does not wrap. So the values cut into runs over which every cell
  // stays the same, their ends found exactly (steps(): the first double, or float,
  // where the cell changes, by halving over the values in order); a point whose
  // chainage and angle lie in the runs of the point before takes their cells, the same
  // ones the cells' own arithmetic gives. Points come a profile at a time: chainage
  // changes column every few profiles, the angle row every few points; most points
  // are within reach of no section or mark.
  struct ChainageRun {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;  // [lo, hi)
    // The column's first cell: sums and counts of the overview and the zoom; none: null.
    std::uint64_t* overview_sum = nullptr;
    std::uint32_t* overview_count = nullptr;
    std::uint64_t* zoom_sum = nullptr;
    std::uint32_t* zoom_count = nullptr;
    // reach[first, sections_end): the sections within reach, [sections_end, end) the marks.
    std::uint32_t first = 0, sections_end = 0, end = 0;
    std::size_t index = std::numeric_limits<std::size_t>::max();  // in chainage_runs; none: max
    // More than the overview to do for a point in this run.
    bool more() const { return zoom_sum || first != end; }
  };
  struct AngleRun {
    float lo = std::numeric_limits<float>::infinity(), hi = -lo;  // [lo, hi)
    std::int64_t row = -1;
    std::size_t index = std::numeric_limits<std::size_t>::max();  // in angle_runs; none: max
  };
  bool by_runs = false;
  double half_thickness = 0.0;             // of the sections' slice
  std::vector<ChainageRun> chainage_runs;  // rising, over all finite doubles
  std::vector<std::uint32_t> reach;        // indices into sections and marks
  std::vector<AngleRun> angle_runs;        // rising, over [-180, 180]
  const ChainageRun no_chainage_run{};     // no value lies in these
  const AngleRun no_angle_run{};
  const ChainageRun* chainage_now = &no_chainage_run;  // the runs of the last point
  const AngleRun* angle_now = &no_angle_run;
  AngleRun lone_angle;                     // an angle outside the runs: its row alone

  void build_runs();
  // The run holding c (finite), looked for beside run `now` first.
  const ChainageRun& chainage_run(double c, std::size_t now) const;
  // The run holding scan angle f, looked for beside run `now` first; for an angle
  // outside [-180, 180] (or NaN) lone_angle, with f's row (-1: none) and no values.
  const AngleRun& angle_run(float f, std::size_t now);
  // Point by point, for any stride and chainage source; the points used.
  std::uint64_t add_each(std::span<const LasPoint> points);
  // A point in a near-map cell `near` (kNearSection, kNearMark bits) at chainage c.
  void near_point(const LasPoint& p, double c, std::uint8_t near);
  // The zoom (at `row`, -1: none), the sections and the marks for a point of run r.
  void more_point(const ChainageRun& r, std::int64_t row, const LasPoint& p);
  // A point within reach of section s, of mark m (by chainage).
  void section_point(SectionWork& s, const LasPoint& p) const;
  static void mark_point(MarkWork& m, const LasPoint& p);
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
  st.half_thickness = 0.5 * req.section_thickness_m;
  st.build_runs();
}

namespace {

// Keys in the order of the values: a < b exactly when key(a) < key(b), for all values
// but NaN (-0 and +0 share the key of +0), and every key between two keys of finite
// values is a finite value's.
std::int64_t order_key(double v) {
  const auto b = std::bit_cast<std::int64_t>(v);
  return b >= 0 ? b : std::numeric_limits<std::int64_t>::min() - b;
}
double from_order_key(std::int64_t k) {
  return std::bit_cast<double>(k >= 0 ? k : std::numeric_limits<std::int64_t>::min() - k);
}
std::int32_t order_key(float v) {
  const auto b = std::bit_cast<std::int32_t>(v);
  return b >= 0 ? b : std::numeric_limits<std::int32_t>::min() - b;
}
float from_order_key(std::int32_t k) {
  return std::bit_cast<float>(k >= 0 ? k : std::numeric_limits<std::int32_t>::min() - k);
}

// Appends to `starts` each key in (lo, hi] where `cell` (non-decreasing over the keys)
// rises: the first key of each new cell, found by halving.
template <class Key, class Cell>
void steps(Key lo, Key hi, const Cell& cell, std::vector<Key>& starts) {
  using U = std::make_unsigned_t<Key>;
  std::int64_t now = cell(lo);
  const std::int64_t last = cell(hi);
  while (now < last) {
    Key a = lo, b = hi;  // cell(a) <= now < cell(b)
    while (static_cast<U>(static_cast<U>(b) - static_cast<U>(a)) > 1) {
      const Key m = static_cast<Key>(static_cast<U>(a) + static_cast<U>(static_cast<U>(b) - static_cast<U>(a)) / 2);
      (cell(m) > now ? b : a) = m;
    }
    starts.push_back(b);
    lo = b;
    now = cell(b);
  }
}

// The column of chainage c on a grid as Accumulator::Cells::add finds it; below the
// grid -1, above it (and for NaN) its width.
std::int64_t column_of(const Accumulator::Cells& g, double c) {
  const double fi = (c - g.x0) * g.inv_dx;
  if (fi >= 0 && fi < g.width) return static_cast<std::int64_t>(fi);
  return fi < 0 ? -1 : static_cast<std::int64_t>(g.width);
}

// The row of scan angle f as Cells::row finds it for the point loop; below -1, above
// (and for NaN) the height.
std::int64_t row_index(const Accumulator::Cells& g, float f) {
  const double fj = (unrolled_angle_deg(f) - g.y0) * g.inv_dy;
  if (fj >= 0 && fj < g.height) return static_cast<std::int64_t>(fj);
  return fj < 0 ? -1 : static_cast<std::int64_t>(g.height);
}

bool regular(const Accumulator::Cells& g) {
  return std::isfinite(g.x0) && std::isfinite(g.inv_dx) && g.inv_dx > 0 && std::isfinite(g.y0) &&
         std::isfinite(g.inv_dy) && g.inv_dy > 0;
}

}  // namespace

void CloudViewBuilder::State::build_runs() {
  const Accumulator::Cells ov = overview.cells();
  const Accumulator::Cells zm =
      want_zoom ? zoom.cells() : Accumulator::Cells{0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0, nullptr, nullptr};
  const bool same_rows = zm.y0 == ov.y0 && zm.inv_dy == ov.inv_dy && zm.height == ov.height;
  // Otherwise (every k-th point, chainage from the track, grids that are not regular)
  // point by point.
  by_runs = stride == 1 && all_chainage && ov.sum && regular(ov) && (!zm.sum || (same_rows && regular(zm)));
  if (!by_runs) return;

  const std::int64_t c_lo = order_key(-std::numeric_limits<double>::max());
  const std::int64_t c_hi = order_key(std::numeric_limits<double>::max());
  std::vector<std::int64_t> starts{c_lo};
  steps(c_lo, c_hi, [&](std::int64_t k) { return column_of(ov, from_order_key(k)); }, starts);
  if (zm.sum) steps(c_lo, c_hi, [&](std::int64_t k) { return column_of(zm, from_order_key(k)); }, starts);
  // Below (0), within (1) or above (2) the reach of chainage at (near_point's test).
  auto within = [](double c, double at, double reach_m) -> std::int64_t {
    const double d = c - at;
    return d < -reach_m ? 0 : d > reach_m ? 2 : 1;
  };
  for (const auto& sw : sections) {
    steps(c_lo, c_hi, [&](std::int64_t k) { return within(from_order_key(k), sw.chainage_m, kSectionReach_m); },
          starts);
  }
  for (const auto& m : marks) {
    steps(c_lo, c_hi, [&](std::int64_t k) { return within(from_order_key(k), m.mark.chainage_m, kMarkReach_m); },
          starts);
  }
  std::sort(starts.begin(), starts.end());
  starts.erase(std::unique(starts.begin(), starts.end()), starts.end());
  for (std::size_t i = 0; i < starts.size(); ++i) {
    ChainageRun r;
    r.lo = from_order_key(starts[i]);
    r.hi = i + 1 < starts.size() ? from_order_key(starts[i + 1]) : std::numeric_limits<double>::infinity();
    const std::int64_t col = column_of(ov, r.lo);
    if (col >= 0 && col < static_cast<std::int64_t>(ov.width)) {
      r.overview_sum = ov.sum + col * static_cast<std::int64_t>(ov.rows);
      r.overview_count = ov.count + col * static_cast<std::int64_t>(ov.rows);
    }
    if (zm.sum) {
      const std::int64_t zcol = column_of(zm, r.lo);
      if (zcol >= 0 && zcol < static_cast<std::int64_t>(zm.width)) {
        r.zoom_sum = zm.sum + zcol * static_cast<std::int64_t>(zm.rows);
        r.zoom_count = zm.count + zcol * static_cast<std::int64_t>(zm.rows);
      }
    }
    r.first = static_cast<std::uint32_t>(reach.size());
    for (std::size_t k = 0; k < sections.size(); ++k) {
      if (within(r.lo, sections[k].chainage_m, kSectionReach_m) == 1) reach.push_back(static_cast<std::uint32_t>(k));
    }
    r.sections_end = static_cast<std::uint32_t>(reach.size());
    for (std::size_t k = 0; k < marks.size(); ++k) {
      if (within(r.lo, marks[k].mark.chainage_m, kMarkReach_m) == 1) reach.push_back(static_cast<std::uint32_t>(k));
    }
    r.end = static_cast<std::uint32_t>(reach.size());
    r.index = i;
    chainage_runs.push_back(r);
  }

  // Scan angles in [-180, 180]: a = angle + 180 up to 180 is the unrolled angle as it
  // is, above it wraps (a - 360); the row rises on either piece.
  const std::int32_t a_lo = order_key(-180.0f), a_hi = order_key(180.0f);
  std::int32_t wrap = a_lo, past = a_hi;  // the first key that wraps: in (wrap, past]
  while (std::int64_t{past} - wrap > 1) {
    const auto m = static_cast<std::int32_t>(wrap + (std::int64_t{past} - wrap) / 2);
    (static_cast<double>(from_order_key(m)) + 180.0 > 180.0 ? past : wrap) = m;
  }
  auto row = [&](std::int32_t k) { return row_index(ov, from_order_key(k)); };
  std::vector<std::int32_t> angle_starts{a_lo};
  steps(a_lo, past - 1, row, angle_starts);
  angle_starts.push_back(past);
  steps(past, a_hi, row, angle_starts);
  for (std::size_t i = 0; i < angle_starts.size(); ++i) {
    AngleRun r;
    r.lo = from_order_key(angle_starts[i]);
    r.hi = from_order_key(i + 1 < angle_starts.size() ? angle_starts[i + 1] : a_hi + 1);
    const std::int64_t j = row(angle_starts[i]);
    r.row = j >= 0 && j < static_cast<std::int64_t>(ov.height) ? j : -1;
    r.index = i;
    angle_runs.push_back(r);
  }
}

const CloudViewBuilder::State::ChainageRun& CloudViewBuilder::State::chainage_run(double c, std::size_t i) const {
  if (i < chainage_runs.size()) {
    if (i + 1 < chainage_runs.size() && c >= chainage_runs[i + 1].lo && c < chainage_runs[i + 1].hi) {
      return chainage_runs[i + 1];
    }
    if (i > 0 && c >= chainage_runs[i - 1].lo && c < chainage_runs[i - 1].hi) return chainage_runs[i - 1];
  }
  const auto it = std::upper_bound(chainage_runs.begin(), chainage_runs.end(), c,
                                   [](double v, const ChainageRun& r) { return v < r.lo; });
  return *(it - 1);  // c >= the first run's lo, the lowest finite double
}

const CloudViewBuilder::State::AngleRun& CloudViewBuilder::State::angle_run(float f, std::size_t i) {
  if (f >= angle_runs.front().lo && f < angle_runs.back().hi) {
    if (i < angle_runs.size()) {
      if (i + 1 < angle_runs.size() && f >= angle_runs[i + 1].lo && f < angle_runs[i + 1].hi) return angle_runs[i + 1];
      if (i > 0 && f >= angle_runs[i - 1].lo && f < angle_runs[i - 1].hi) return angle_runs[i - 1];
    }
    return *(std::upper_bound(angle_runs.begin(), angle_runs.end(), f,
                              [](float v, const AngleRun& r) { return v < r.lo; }) -
             1);
  }
  const double row = overview.cells().row(unrolled_angle_deg(f));
  lone_angle.row = row >= 0 ? static_cast<std::int64_t>(row) : -1;
  return lone_angle;
}

void CloudViewBuilder::State::more_point(const ChainageRun& r, std::int64_t row, const LasPoint& p) {
  if (row >= 0 && r.zoom_sum) {
    r.zoom_sum[row] += p.intensity;
    ++r.zoom_count[row];
  }
  for (std::uint32_t k = r.first; k < r.sections_end; ++k) section_point(sections[reach[k]], p);
  for (std::uint32_t k = r.sections_end; k < r.end; ++k) mark_point(marks[reach[k]], p);
}

void CloudViewBuilder::State::section_point(SectionWork& s, const LasPoint& p) const {
  const double de = p.x - s.east, dn = p.y - s.north;
  const double along = de * s.fwd_e + dn * s.fwd_n;
  if (std::fabs(along) > half_thickness) return;
  ++s.seen;
  if (s.right.size() >= kSectionCap) return;
  s.right.push_back(static_cast<float>(de * s.fwd_n - dn * s.fwd_e));
  s.up.push_back(static_cast<float>(p.z - s.height));
  s.intensity.push_back(static_cast<float>(p.intensity));
}

void CloudViewBuilder::State::mark_point(MarkWork& m, const LasPoint& p) {
  const double d = std::sqrt((p.x - m.east) * (p.x - m.east) + (p.y - m.north) * (p.y - m.north) +
                             (p.z - m.height) * (p.z - m.height));
  if (d < m.best) {
    m.best = d;
    m.hit = true;
    m.mark.angle_deg = unrolled_angle_deg(p.scan_angle_deg);
    m.mark.distance_m = d;
  }
}

void CloudViewBuilder::State::near_point(const LasPoint& p, double c, std::uint8_t near_bits) {
  // Each section and mark gathers on its own: which of them sees a point first does not
  // matter.
  if (near_bits & kNearSection) {
    for (auto& s : sections) {
      if (!(std::fabs(c - s.chainage_m) > kSectionReach_m)) section_point(s, p);
    }
  }
  if (near_bits & kNearMark) {
    for (auto& m : marks) {
      if (!(std::fabs(c - m.mark.chainage_m) > kMarkReach_m)) mark_point(m, p);
    }
  }
}

std::uint64_t CloudViewBuilder::State::add_each(std::span<const LasPoint> points) {
  const TrackLine& track = req.track;
  const Accumulator::Cells ov = overview.cells();
  const Accumulator::Cells zm =
      want_zoom ? zoom.cells() : Accumulator::Cells{0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0, nullptr, nullptr};
  // The zoom shares the overview's rows (the same angles and step): one row for both.
  const bool same_rows = zm.y0 == ov.y0 && zm.inv_dy == ov.inv_dy && zm.height == ov.height;
  const NearMap map = near_map();
  std::uint64_t used = 0;
  for (const LasPoint& p : points) {
    if (stride > 1 && (index++ % stride) != 0) continue;
    double c = p.chainage_m;
    if (!all_chainage || !std::isfinite(c)) {
      if (!have_track) continue;
      // Points are in time order: walk the trajectory with a hint.
      const auto& ts = track.time_s;
      if (hint + 1 >= ts.size() || p.gps_time < ts[hint]) hint = 0;
      while (hint + 2 < ts.size() && ts[hint + 1] <= p.gps_time) ++hint;
      const double t0 = ts[hint], t1 = ts[hint + 1];
      const double f = std::clamp(t1 > t0 ? (p.gps_time - t0) / (t1 - t0) : 0.0, 0.0, 1.0);
      c = track.chainage_m[hint] + f * (track.chainage_m[hint + 1] - track.chainage_m[hint]);
    }
    ++used;
    const double angle = unrolled_angle_deg(p.scan_angle_deg);
    const double row = ov.row(angle);
    if (row >= 0) ov.add(c, row, p.intensity);
    if (zm.sum) {
      const double zoom_row = same_rows ? row : zm.row(angle);
      if (zoom_row >= 0) zm.add(c, zoom_row, p.intensity);
    }
    const std::uint8_t near_bits = map.at(c);
    if (near_bits) near_point(p, c, near_bits);
  }
  return used;
}

void CloudViewBuilder::add(std::span<const LasPoint> points) {
  State& st = *state_;
  st.views.points_read += points.size();
  if (!st.by_runs) {
    st.views.points_used += st.add_each(points);
    return;
  }
  // By runs (State::build_runs). The runs of the point before, their fields as locals
  // (kept in registers: a sum or count stored per point could alias the state's
  // fields, which the compiler would then reload).
  const State::ChainageRun* c_run = st.chainage_now;
  double c_lo = c_run->lo, c_hi = c_run->hi;
  std::uint64_t* overview_sum = c_run->overview_sum;
  std::uint32_t* overview_count = c_run->overview_count;
  bool more = c_run->more();
  const State::AngleRun* a_run = st.angle_now;
  float a_lo = a_run->lo, a_hi = a_run->hi;
  std::int64_t row = a_run->row;
  const State::AngleRun* const angle_begin = st.angle_runs.data();
  const std::size_t angle_runs = st.angle_runs.size();
  std::uint64_t unused = 0;
  // The overview cell of the points since the cell last changed, and their sum and
  // count: added to the cell when it changes (the same integers as point by point,
  // without a store and a load of the same cell for every point).
  std::uint64_t* cell_sum = row >= 0 && overview_sum ? overview_sum + row : nullptr;
  std::uint32_t* cell_count = cell_sum ? overview_count + row : nullptr;
  std::uint64_t sum = 0;
  std::uint32_t count = 0;
  auto flush = [&] {
    if (count) {
      *cell_sum += sum;
      *cell_count += count;
      sum = 0;
      count = 0;
    }
  };
  for (const LasPoint& p : points) {
    const double c = p.chainage_m;
    const float f = p.scan_angle_deg;
    if (!(c >= c_lo && c < c_hi) || !(f >= a_lo && f < a_hi)) [[unlikely]] {
      flush();
      if (!(c >= c_lo && c < c_hi)) {
        if (!std::isfinite(c)) {  // placed from the track, alone
          unused += 1 - st.add_each(std::span<const LasPoint>(&p, 1));
          continue;
        }
        c_run = &st.chainage_run(c, c_run->index);
        c_lo = c_run->lo;
        c_hi = c_run->hi;
        overview_sum = c_run->overview_sum;
        overview_count = c_run->overview_count;
        more = c_run->more();
      }
      if (!(f >= a_lo && f < a_hi)) {
        // The sweep goes on into the next row (either way), else look it up.
        const std::size_t i = a_run->index;  // none: past the runs
        if (i < angle_runs && f >= a_hi && i + 1 < angle_runs && f < angle_begin[i + 1].hi) {
          a_run = angle_begin + i + 1;
        } else if (i < angle_runs && f < a_lo && i > 0 && f >= angle_begin[i - 1].lo) {
          a_run = angle_begin + i - 1;
        } else {
          a_run = &st.angle_run(f, i);
        }
        a_lo = a_run->lo;
        a_hi = a_run->hi;
        row = a_run->row;
      }
      cell_sum = row >= 0 && overview_sum ? overview_sum + row : nullptr;
      cell_count = cell_sum ? overview_count + row : nullptr;
    }
    if (cell_sum) {
      sum += p.intensity;
      ++count;
    }
    if (more) [[unlikely]] st.more_point(*c_run, row, p);
  }
  flush();
  st.chainage_now = c_run;
  st.angle_now = a_run;
  st.views.points_used += points.size() - unused;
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

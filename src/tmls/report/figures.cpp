#include "tmls/report/figures.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstdint>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include "tmls/core/angles.hpp"
#include "tmls/core/chainage.hpp"
#include "tmls/core/numbers.hpp"
#include "tmls/report/gnuplot.hpp"
#include "tmls/report/plot_style.hpp"
#include "tmls/report/png_image.hpp"

namespace tmls::report {
namespace {

const char* const kStyle = kPlotStyle;

// Colours shared with the HTML legend (docs/report.md).
const char* kBefore = "#9e9e9e";
const char* kAfter = kColourHorizontal;
const char* kVertical = kColourVertical;
const char* kControl = "#1f5fa8";
const char* kCheck = "#1a9641";
const char* kRejected = "#d7191c";

std::vector<double> pick(const std::vector<double>& v, const std::vector<std::size_t>& idx) {
  std::vector<double> out;
  out.reserve(idx.size());
  for (std::size_t i : idx) out.push_back(v[i]);
  return out;
}

std::vector<double> minus(std::vector<double> v, double offset) {
  for (double& x : v) x -= offset;
  return v;
}

double nice_step(double span, int ticks) {
  const double raw = span / std::max(1, ticks);
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0}) {
    if (m * p >= raw) return m * p;
  }
  return 10.0 * p;
}

// Where a target is: the surveyed point when report.json lists it, else found - d.
struct TargetPlace {
  const TargetRow* row = nullptr;
  double east = kNaN, north = kNaN;
};

std::vector<TargetPlace> target_places(const OutputFolder& f) {
  std::vector<TargetPlace> out;
  for (const auto& t : f.targets) {
    TargetPlace p;
    p.row = &t;
    if (t.found()) {
      p.east = t.east_m - t.d_east_m;
      p.north = t.north_m - t.d_north_m;
    }
    if (f.report.is_object()) {
      try {
        for (const auto& item : f.report.at("targets").at("list")) {
          if (item.value("id", "") == t.id && item.contains("surveyed_east_m") && item["surveyed_east_m"].is_number()) {
            p.east = item["surveyed_east_m"].get<double>();
            p.north = item["surveyed_north_m"].get<double>();
          }
        }
      } catch (const std::exception&) {
        // no list: keep found - d
      }
    }
    out.push_back(p);
  }
  return out;
}

enum class Kind { ControlUsed, Rejected, Check, NotFound };

Kind kind_of(const TargetRow& t) {
  if (t.status == "not_found") return Kind::NotFound;
  if (t.status == "rejected") return Kind::Rejected;
  if (t.role == "check" || t.status == "check") return Kind::Check;
  return Kind::ControlUsed;
}

std::string multiplot_title_free(int rows, int cols) {
  return fmt::format("set multiplot layout {},{} margins 0.09,0.97,0.08,0.96 spacing 0.08,0.10\n", rows, cols);
}

// Contrast of an intensity image: from the 1st percentile to the brightest cell, so
// that the retro-reflective targets stay the brightest thing and the lining grey.
std::pair<double, double> contrast(const Raster& r) {
  std::vector<float> v;
  v.reserve(r.value.size());
  for (float x : r.value) {
    if (std::isfinite(x)) v.push_back(x);
  }
  if (v.empty()) return {0.0, 1.0};
  const std::size_t k = static_cast<std::size_t>(0.01 * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  const double lo = v[k];
  const double hi = *std::max_element(v.begin(), v.end());
  return {lo, hi > lo ? hi : lo + 1.0};
}

// A colour ramp of the images: linear in RGB between stops at positions 0..1 of the
// scaled value; `empty` for cells without a point.
struct ColourRamp {
  Rgb8 empty;
  std::vector<std::pair<double, Rgb8>> stops;  // rising positions, first 0, last 1

  Rgb8 at(double t) const {
    std::size_t k = 1;
    while (k + 1 < stops.size() && t >= stops[k].first) ++k;
    const auto& [p0, c0] = stops[k - 1];
    const auto& [p1, c1] = stops[k];
    const double f = std::clamp((t - p0) / (p1 - p0), 0.0, 1.0);
    auto mix = [f](std::uint8_t a, std::uint8_t b) {
      return static_cast<std::uint8_t>(std::lround(a + f * (static_cast<double>(b) - a)));
    };
    return {mix(c0.r, c1.r), mix(c0.g, c1.g), mix(c0.b, c1.b)};
  }
};

// The lining: black to white; no return blue-grey.
const ColourRamp kLiningRamp{{0xdb, 0xe4, 0xee}, {{0.0, {0x00, 0x00, 0x00}}, {1.0, {0xff, 0xff, 0xff}}}};
// The cross-sections: dark blue through blue to orange; no point white.
const ColourRamp kSectionRamp{{0xff, 0xff, 0xff},
                              {{0.0, {0x2b, 0x3a, 0x67}}, {0.6, {0x3e, 0x8e, 0xd0}}, {1.0, {0xf2, 0x8e, 0x2b}}}};

// 64 grey levels: as many as the eye tells apart here, and a PNG a third the size.
constexpr int kImageLevels = 64;

// The raster as a PNG in the figure (FigureScript::images, its top row the largest y)
// and the plot source gnuplot draws in its place: a stand-in of 2 x 2 cells over the
// same rectangle, so that gnuplot places it, clips it and draws the axes over it as it
// would the raster, without turning every cell into colour itself.
std::string image_source(const std::string& file, const Raster& r, const ColourRamp& ramp, FigureScript& fig,
                         bool absolute_scale = false) {
  // Absolute: the LAS intensity range, so that several sections compare.
  const auto [lo, hi] = absolute_scale ? std::pair<double, double>(0.0, 65535.0) : contrast(r);
  std::vector<Rgb8> palette{ramp.empty};  // index 0: no point; 1 + level otherwise
  for (int level = 0; level < kImageLevels; ++level) {
    palette.push_back(ramp.at(static_cast<double>(level) / (kImageLevels - 1)));
  }
  std::vector<std::uint8_t> index(r.value.size());
  for (int j = 0; j < r.height; ++j) {
    for (int i = 0; i < r.width; ++i) {
      const float v = r.at(i, j);
      const std::size_t to = static_cast<std::size_t>(r.height - 1 - j) * static_cast<std::size_t>(r.width) +
                             static_cast<std::size_t>(i);
      index[to] = std::isfinite(v) ? static_cast<std::uint8_t>(
                                         1 + std::lround((kImageLevels - 1) * std::clamp((v - lo) / (hi - lo), 0.0, 1.0)))
                                   : 0;
    }
  }
  fig.images.push_back(encode_png_palette(r.width, r.height, index, palette));
  const float stand_in[4] = {0.0f, 0.0f, 0.0f, 0.0f};
  fig.files.emplace_back(file, std::string(reinterpret_cast<const char*>(stand_in), sizeof(stand_in)));
  const double dx = 0.5 * r.width * r.dx, dy = 0.5 * r.height * r.dy;
  return fmt::format("{} binary array=(2,2) format='%float32' origin=({:.10g},{:.10g}) dx={:.10g} dy={:.10g}",
                     gnuplot_quote(file), r.x0 + 0.5 * dx, r.y0 + 0.5 * dy, dx, dy);
}

}  // namespace

std::pair<double, double> finite_range(const std::vector<double>& v) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (double x : v) {
    if (std::isfinite(x)) {
      lo = std::min(lo, x);
      hi = std::max(hi, x);
    }
  }
  return {lo, hi};
}

std::vector<std::size_t> thin(std::size_t n, std::size_t max_points) {
  std::vector<std::size_t> idx;
  if (n == 0) return idx;
  const std::size_t stride = std::max<std::size_t>(1, (n + max_points - 1) / std::max<std::size_t>(1, max_points));
  for (std::size_t i = 0; i < n; i += stride) idx.push_back(i);
  if (idx.back() != n - 1) idx.push_back(n - 1);
  return idx;
}

double lateral_left_m(double d_east_m, double d_north_m, double heading_deg) {
  // SPEC 1: left axis of heading phi is (-cos phi, sin phi) in (E, N).
  const double h = deg_to_rad(heading_deg);
  return -d_east_m * std::cos(h) + d_north_m * std::sin(h);
}

std::string chainage_xtics(double c0, double c1, int ticks, const std::string& axis) {
  if (!(c1 > c0)) return "";
  const double step = nice_step(c1 - c0, ticks);
  std::string out = fmt::format("set {}tics (", axis);
  bool first = true;
  for (double c = std::ceil(c0 / step) * step; c <= c1 + 1e-9; c += step) {
    out += fmt::format("{}{} {:.6g}", first ? "" : ", ", gnuplot_quote(format_chainage(c, step < 1.0 ? 1 : 0)), c);
    first = false;
  }
  out += ")\n";
  return out;
}

FigureScript plan_view_figure(const OutputFolder& f) {
  FigureScript fig;
  fig.width = 960;
  fig.height = 520;
  const auto* e = f.trajectory.column("east_m");
  const auto* n = f.trajectory.column("north_m");
  if (!e || !n || e->empty()) {
    fig.missing = "no trajectory.csv";
    return fig;
  }
  const double e0 = std::fabs(e->front()) >= 10000.0 ? std::floor(e->front() / 1000.0) * 1000.0 : 0.0;
  const double n0 = std::fabs(n->front()) >= 10000.0 ? std::floor(n->front() / 1000.0) * 1000.0 : 0.0;
  const auto idx = thin(e->size(), 2000);
  std::string s = kStyle;
  s += gnuplot_datablock("traj", {minus(pick(*e, idx), e0), minus(pick(*n, idx), n0)});
  std::string plots = fmt::format("$traj using 1:2 with lines lw 2.5 lc rgb '{}' title 'trajectory (corrected)'", kAfter);
  const auto* de = f.dead_reckoning.column("east_m");
  const auto* dn = f.dead_reckoning.column("north_m");
  if (de && dn && !de->empty()) {
    const auto di = thin(de->size(), 2000);
    s += gnuplot_datablock("dr", {minus(pick(*de, di), e0), minus(pick(*dn, di), n0)});
    plots += fmt::format(", $dr using 1:2 with lines dt 2 lw 1.5 lc rgb '{}' title 'dead reckoning (before correction)'", kBefore);
  }
  // Targets by kind, each a block; ids as labels.
  const auto places = target_places(f);
  struct KindStyle {
    Kind kind;
    const char* name;
    const char* style;
  };
  const KindStyle kinds[] = {
      {Kind::ControlUsed, "control (used)", "pt 9 ps 1.8 lc rgb '#1f5fa8'"},
      {Kind::Check, "check", "pt 7 ps 1.6 lc rgb '#1a9641'"},
      {Kind::Rejected, "control (rejected)", "pt 2 ps 2.2 lw 2.5 lc rgb '#d7191c'"},
      {Kind::NotFound, "not found", "pt 6 ps 1.8 lw 1.5 lc rgb '#7f7f7f'"},
  };
  int label = 1;
  int block = 0;
  for (const auto& k : kinds) {
    std::vector<double> xs, ys;
    for (const auto& p : places) {
      if (kind_of(*p.row) != k.kind || !std::isfinite(p.east)) continue;
      xs.push_back(p.east - e0);
      ys.push_back(p.north - n0);
      s += fmt::format("set label {} {} at {:.10g},{:.10g} offset 0.8,0.8 font ',10' tc rgb '#303030' front\n", label++,
                       gnuplot_quote(p.row->id), p.east - e0, p.north - n0);
    }
    if (xs.empty()) continue;
    const std::string name = fmt::format("t{}", block++);
    s += gnuplot_datablock(name, {xs, ys});
    plots += fmt::format(", ${} using 1:2 with points {} title {}", name, k.style, gnuplot_quote(k.name));
  }
  s += fmt::format("set xlabel {}\n", gnuplot_quote(e0 != 0.0 ? fmt::format("East - {:.0f} (m)", e0) : "East (m)"));
  s += fmt::format("set ylabel {}\n", gnuplot_quote(n0 != 0.0 ? fmt::format("North - {:.0f} (m)", n0) : "North (m)"));
  // East tics: about 5 of them, since a tunnel plan is often narrow.
  const auto [ex0, ex1] = finite_range(minus(pick(*e, idx), e0));
  if (ex1 > ex0) s += fmt::format("set xtics {:.6g}\n", nice_step(std::max(ex1 - ex0, 10.0) * 1.3, 4));
  s += "set size ratio -1\nset key outside bottom center horizontal\nset offsets graph 0.05, graph 0.05, graph 0.08, graph 0.08\n";
  s += "plot " + plots + "\n";
  fig.body = s;
  return fig;
}

FigureScript deviation_figure(const OutputFolder& f, bool* against_reference) {
  FigureScript fig;
  fig.width = 960;
  const auto& d = f.deviations;
  const auto* c = d.column("chainage_m");
  const auto* lat = d.column("lateral_m");
  const auto* ver = d.column("vertical_m");
  std::string s = kStyle;
  if (c && lat && ver && !c->empty()) {
    if (against_reference) *against_reference = true;
    fig.height = 720;
    const auto idx = thin(c->size(), 1200);
    const auto* lb = d.column("lateral_before_m");
    const auto* vb = d.column("vertical_before_m");
    const std::vector<double> none(c->size(), kNaN);
    auto mm = [](std::vector<double> v) {
      for (double& x : v) x *= 1000.0;
      return v;
    };
    s += gnuplot_datablock("dev", {pick(*c, idx), pick(lb ? *lb : none, idx), pick(vb ? *vb : none, idx),
                                   pick(*lat, idx), pick(*ver, idx), mm(pick(*lat, idx)), mm(pick(*ver, idx))});
    const auto [c0, c1] = finite_range(*c);
    s += chainage_xtics(c0, c1);
    s += fmt::format("set xrange [{:.10g}:{:.10g}]\n", c0, c1);
    s += multiplot_title_free(3, 1);
    s += "set key inside top left\nset ylabel 'lateral (m)'\n";
    s += fmt::format(
        "plot $dev using 1:2 with lines lw 1.5 lc rgb '{}' title 'before correction (dead reckoning)', "
        "$dev using 1:4 with lines lw 2 lc rgb '{}' title 'after correction'\n",
        kBefore, kAfter);
    s += "set ylabel 'vertical (m)'\n";
    s += fmt::format(
        "plot $dev using 1:3 with lines lw 1.5 lc rgb '{}' title 'before correction (dead reckoning)', "
        "$dev using 1:5 with lines lw 2 lc rgb '{}' title 'after correction'\n",
        kBefore, kVertical);
    s += "set ylabel 'after correction (mm)'\nset xlabel 'chainage'\n";
    s += fmt::format(
        "plot $dev using 1:6 with lines lw 1.5 lc rgb '{}' title 'lateral (+ left)', "
        "$dev using 1:7 with lines lw 1.5 lc rgb '{}' title 'vertical (+ up)'\n",
        kAfter, kVertical);
    s += "unset multiplot\n";
    fig.body = s;
    return fig;
  }
  if (against_reference) *against_reference = false;
  // No reference: the correction the estimator applied, and the target residuals.
  const auto* t = f.trajectory.column("time_s");
  const auto* tc = f.trajectory.column("chainage_m");
  const auto* te = f.trajectory.column("east_m");
  const auto* tn = f.trajectory.column("north_m");
  const auto* th = f.trajectory.column("height_m");
  const auto* thd = f.trajectory.column("heading_deg");
  if (!t || !tc || !te || !tn || !th || !thd || t->empty()) {
    fig.missing = "no reference trajectory and no trajectory.csv";
    return fig;
  }
  fig.height = 560;
  const auto [c0, c1] = finite_range(*tc);
  s += chainage_xtics(c0, c1);
  s += fmt::format("set xrange [{:.10g}:{:.10g}]\n", c0, c1);
  const auto* dt = f.dead_reckoning.column("time_s");
  const auto* de = f.dead_reckoning.column("east_m");
  const auto* dn = f.dead_reckoning.column("north_m");
  const auto* dh = f.dead_reckoning.column("height_m");
  const bool have_dr = dt && de && dn && dh && !dt->empty();
  s += multiplot_title_free(have_dr ? 2 : 1, 1);
  if (have_dr) {
    const auto idx = thin(t->size(), 1200);
    std::vector<double> cc, corr_lat, corr_ver;
    for (std::size_t i : idx) {
      const double time = (*t)[i];
      cc.push_back((*tc)[i]);
      corr_lat.push_back(lateral_left_m(interpolate(*dt, *de, time) - (*te)[i], interpolate(*dt, *dn, time) - (*tn)[i], (*thd)[i]));
      corr_ver.push_back(interpolate(*dt, *dh, time) - (*th)[i]);
    }
    s += gnuplot_datablock("corr", {cc, corr_lat, corr_ver});
    s += "set key inside top left\nset ylabel 'dead reckoning - corrected (m)'\n";
    s += fmt::format(
        "plot $corr using 1:2 with lines lw 2 lc rgb '{}' title 'lateral (+ left)', "
        "$corr using 1:3 with lines lw 2 lc rgb '{}' title 'vertical (+ up)'\n",
        kAfter, kVertical);
  }
  // Residuals found - surveyed at the targets, lateral and vertical, in mm.
  std::vector<double> cu, lu, vu, cc2, lc2, vc2, cr, lr, vr;
  for (const auto& row : f.targets) {
    if (!row.found() || !std::isfinite(row.chainage_m)) continue;
    const double heading = interpolate(*t, *thd, row.time_s);
    const double l = 1000.0 * lateral_left_m(row.d_east_m, row.d_north_m, heading);
    const double v = 1000.0 * row.d_height_m;
    const Kind k = kind_of(row);
    auto& C = k == Kind::Check ? cc2 : k == Kind::Rejected ? cr : cu;
    auto& L = k == Kind::Check ? lc2 : k == Kind::Rejected ? lr : lu;
    auto& V = k == Kind::Check ? vc2 : k == Kind::Rejected ? vr : vu;
    C.push_back(row.chainage_m);
    L.push_back(l);
    V.push_back(v);
  }
  std::string plots;
  auto add = [&](const char* name, const std::vector<double>& C, const std::vector<double>& L, const std::vector<double>& V,
                 const char* colour, const char* what, int pt_lat, int pt_ver) {
    if (C.empty()) return;
    s += gnuplot_datablock(name, {C, L, V});
    if (!plots.empty()) plots += ", ";
    plots += fmt::format("${0} using 1:2 with points pt {1} ps 1.6 lc rgb '{2}' title '{3} lateral', "
                         "${0} using 1:3 with points pt {4} ps 1.6 lc rgb '{2}' title '{3} vertical'",
                         name, pt_lat, colour, what, pt_ver);
  };
  add("cu", cu, lu, vu, kControl, "control", 9, 8);
  add("cc", cc2, lc2, vc2, kCheck, "check", 7, 6);
  add("cr", cr, lr, vr, kRejected, "rejected", 2, 1);
  s += "set ylabel 'target found - surveyed (mm)'\nset xlabel 'chainage'\nset key inside top left horizontal\n";
  if (plots.empty()) {
    s += "set label 1 'no target found in the cloud' at graph 0.5,0.5 center\nplot NaN notitle\n";
  } else {
    s += "set xzeroaxis lt -1\nplot " + plots + "\n";
  }
  s += "unset multiplot\n";
  fig.body = s;
  return fig;
}

FigureScript roll_figure(const OutputFolder& f) {
  FigureScript fig;
  fig.height = 400;
  const auto& r = f.roll;
  const auto* t = r.column("time_s");
  const auto* imu = r.column("imu_roll_deg");
  const auto* inc = r.column("inclinometer_roll_deg");
  if (!t || !imu || t->empty()) {
    fig.missing = "no diagnostics/roll.csv";
    return fig;
  }
  const auto* cor = r.column("corrected_roll_deg");
  const auto* st = r.column("static");
  const double t0 = t->front();
  const auto idx = thin(t->size(), 1500);
  const std::vector<double> none(t->size(), kNaN);
  std::string s = kStyle;
  s += gnuplot_datablock("roll", {minus(pick(*t, idx), t0), pick(inc ? *inc : none, idx), pick(*imu, idx),
                                  pick(cor ? *cor : none, idx)});
  int obj = 1;
  if (st) {
    // Static spans from the full column (not the thinned one), as shaded bands.
    std::size_t i = 0;
    while (i < st->size()) {
      if ((*st)[i] > 0.5) {
        std::size_t j = i;
        while (j + 1 < st->size() && (*st)[j + 1] > 0.5) ++j;
        s += fmt::format("set object {} rect from {:.10g}, graph 0 to {:.10g}, graph 1 behind fc rgb '#fff2b3' fs solid 1.0 noborder\n",
                         obj++, (*t)[i] - t0, (*t)[j] - t0);
        i = j + 1;
      } else {
        ++i;
      }
    }
  }
  s += "set xlabel 'time since start (s)'\nset ylabel 'roll (deg)'\nset key top right\n";
  std::string plots = "$roll using 1:2 with lines lw 1 lc rgb '#b0b0b0' title 'inclinometer'";
  plots += fmt::format(", $roll using 1:3 with lines lw 1.5 lc rgb '{}' title 'IMU'", kVertical);
  if (cor) plots += fmt::format(", $roll using 1:4 with lines lw 2 lc rgb '{}' title 'corrected (eq. 32)'", kAfter);
  if (obj > 1) plots += ", NaN with boxes fs solid 1.0 fc rgb '#fff2b3' title 'standing still'";
  s += "plot " + plots + "\n";
  fig.body = s;
  return fig;
}

FigureScript smoothing_figure(const OutputFolder& f, double window_s) {
  FigureScript fig;
  fig.height = 640;
  const auto& a = f.attitude_smoothing;
  const auto* t = a.column("time_s");
  if (!t || t->size() < 3) {
    fig.missing = "no diagnostics/attitude_smoothing.csv";
    return fig;
  }
  const double mid = 0.5 * (t->front() + t->back());
  const double lo = std::max(t->front(), mid - 0.5 * window_s), hi = std::min(t->back(), mid + 0.5 * window_s);
  std::vector<std::size_t> idx;
  for (std::size_t i = 0; i < t->size(); ++i) {
    if ((*t)[i] >= lo && (*t)[i] <= hi) idx.push_back(i);
  }
  if (idx.size() > 4000) {
    std::vector<std::size_t> fewer;
    for (std::size_t k : thin(idx.size(), 4000)) fewer.push_back(idx[k]);
    idx = fewer;
  }
  std::string s = kStyle;
  const char* axes[] = {"heading", "pitch", "roll"};
  int panels = 0;
  std::string plots;
  for (const char* axis : axes) {
    const auto* raw = a.column(fmt::format("{}_raw_deg", axis));
    const auto* sm = a.column(fmt::format("{}_smoothed_deg", axis));
    if (!raw || !sm) continue;
    std::vector<double> r = pick(*raw, idx), m = pick(*sm, idx);
    if (std::string(axis) == "heading" && !r.empty()) {
      // Unwrap across 0/360 around the first sample.
      const double ref = r.front();
      for (double& x : r) x = ref + rad_to_deg(wrap_pi(deg_to_rad(x - ref)));
      for (double& x : m) x = ref + rad_to_deg(wrap_pi(deg_to_rad(x - ref)));
    }
    const std::string name = fmt::format("a{}", panels);
    s += gnuplot_datablock(name, {minus(pick(*t, idx), lo), r, m});
    plots += fmt::format("set ylabel '{} (deg)'\n", axis);
    if (std::string(axis) == "roll") plots += fmt::format("set xlabel {}\n", gnuplot_quote(fmt::format("seconds from t = {:.1f} s", lo)));
    plots += fmt::format(
        "plot ${0} using 1:2 with lines lw 1 lc rgb '{1}' title 'before smoothing', "
        "${0} using 1:3 with lines lw 2.2 lc rgb '{2}' title 'after smoothing'\n",
        name, kBefore, kAfter);
    ++panels;
  }
  if (!panels) {
    fig.missing = "diagnostics/attitude_smoothing.csv has no *_raw_deg / *_smoothed_deg columns";
    return fig;
  }
  fig.height = 60 + 200 * panels;
  s += "set format y '%.3f'\nset key top right\n";
  s += multiplot_title_free(panels, 1);
  s += "unset xlabel\n" + plots + "unset multiplot\n";
  fig.body = s;
  return fig;
}

FigureScript error_states_figure(const OutputFolder& f) {
  FigureScript fig;
  const auto& e = f.error_states;
  const auto* x = e.column("chainage_m");
  const bool by_chainage = x != nullptr;
  if (!x) x = e.column("time_s");
  if (!x || x->empty()) {
    fig.missing = "no diagnostics/error_states.csv";
    return fig;
  }
  std::vector<std::string> names;
  for (const auto& n : e.names) {
    if (n == "time_s" || n == "chainage_m" || n.rfind("sigma_", 0) == 0) continue;
    names.push_back(n);
  }
  if (names.empty()) {
    fig.missing = "diagnostics/error_states.csv holds no states";
    return fig;
  }
  const auto idx = thin(x->size(), 600);
  const int cols = names.size() > 1 ? 2 : 1;
  const int rows = static_cast<int>((names.size() + cols - 1) / cols);
  fig.height = 40 + 230 * rows;
  std::string s = kStyle;
  const auto [x0, x1] = finite_range(*x);
  if (by_chainage) s += chainage_xtics(x0, x1, 4);
  s += fmt::format("set xrange [{:.10g}:{:.10g}]\n", x0, x1);
  s += "set key top left font ',10'\nset format y '%.3g'\n";
  s += fmt::format("set multiplot layout {},{} margins 0.08,0.98,0.06,0.97 spacing 0.09,0.10\n", rows, cols);
  for (std::size_t k = 0; k < names.size(); ++k) {
    const auto* v = e.column(names[k]);
    const auto* sg = e.column("sigma_" + names[k]);
    const std::vector<double> none(x->size(), kNaN);
    const std::string block = fmt::format("e{}", k);
    s += gnuplot_datablock(block, {pick(*x, idx), pick(*v, idx), pick(sg ? *sg : none, idx)});
    s += fmt::format("set ylabel {}\n", gnuplot_quote(names[k]));
    std::string plots;
    if (sg) plots += fmt::format("${} using 1:($2-$3):($2+$3) with filledcurves fc rgb '#c6dbef' fs solid 1.0 title '+-1 sigma', ", block);
    plots += fmt::format("${} using 1:2 with lines lw 2 lc rgb '{}' title 'estimate'", block, kAfter);
    s += "plot " + plots + "\n";
  }
  s += "unset multiplot\n";
  fig.body = s;
  return fig;
}

FigureScript unrolled_figure(const Raster& image, const std::vector<TargetMark>& marks, const std::string& title,
                             int width, int height) {
  FigureScript fig;
  fig.width = width;
  fig.height = height;
  if (image.empty()) {
    fig.missing = "no points";
    return fig;
  }
  std::string s = kStyle;
  s += "unset grid\nset style textbox opaque fc rgb '#ffffff' noborder margins 1,1\n";
  const std::string source = image_source("lining.f32", image, kLiningRamp, fig);
  const double x0 = image.x0, x1 = image.x0 + image.width * image.dx;
  s += chainage_xtics(x0, x1, 10);
  s += fmt::format("set xrange [{:.10g}:{:.10g}]\nset yrange [-180:180]\n", x0, x1);
  s += "set ytics ('invert' -180, 'right' -90, 'crown' 0, 'left' 90, 'invert' 180)\n";
  s += "set cbrange [0:1]\nunset colorbox\n";
  s += fmt::format("set title {} font ',12'\n", gnuplot_quote(title));
  s += "set key outside bottom center horizontal\n";
  std::string plots = source + " with image notitle";
  int block = 0;
  for (const Kind k : {Kind::ControlUsed, Kind::Check, Kind::Rejected}) {
    std::vector<double> xs, ys;
    int label = 100 + block * 1000;
    for (const auto& m : marks) {
      TargetRow r;
      r.role = m.role;
      r.status = m.status;
      if (kind_of(r) != k || m.chainage_m < x0 || m.chainage_m > x1) continue;
      xs.push_back(m.chainage_m);
      ys.push_back(m.angle_deg);
      s += fmt::format("set label {} {} at {:.10g},{:.10g} offset 1.4,1.1 font ',10' tc rgb '#000000' boxed front\n", label++,
                       gnuplot_quote(m.id), m.chainage_m, m.angle_deg);
    }
    if (xs.empty()) continue;
    const std::string name = fmt::format("m{}", block++);
    s += gnuplot_datablock(name, {xs, ys});
    const char* colour = k == Kind::Check ? kCheck : k == Kind::Rejected ? kRejected : kControl;
    const char* what = k == Kind::Check ? "check target" : k == Kind::Rejected ? "rejected control" : "control target";
    plots += fmt::format(", ${} using 1:2 with points pt 6 ps 2.6 lw 2.5 lc rgb '{}' title '{}'", name, colour, what);
  }
  s += "plot " + plots + "\n";
  fig.body = s;
  return fig;
}

FigureScript section_figure(const CrossSection& section) {
  FigureScript fig;
  fig.width = 420;
  fig.height = 440;
  if (section.image.empty()) {
    fig.missing = "no points near this chainage";
    return fig;
  }
  const Raster& r = section.image;
  std::string s = kStyle;
  const std::string source = image_source("section.f32", r, kSectionRamp, fig, true);
  s += "set cbrange [0:1]\nunset colorbox\n";
  s += fmt::format("set xrange [{:.10g}:{:.10g}]\nset yrange [{:.10g}:{:.10g}]\n", r.x0, r.x0 + r.width * r.dx, r.y0,
                   r.y0 + r.height * r.dy);
  s += "unset key\nset size ratio -1\nset xlabel 'right of track centre (m), looking up-chainage'\nset ylabel 'above top of rail (m)'\n";
  s += fmt::format("set title {} font ',12'\n", gnuplot_quote(fmt::format("{}  ({} points)", format_chainage(section.chainage_m), section.points)));
  s += "plot " + source + " with image notitle\n";
  fig.body = s;
  return fig;
}

}  // namespace tmls::report

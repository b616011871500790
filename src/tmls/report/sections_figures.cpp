#include "tmls/report/sections_figures.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <numeric>
#include <sstream>

#include "tmls/core/chainage.hpp"
#include "tmls/core/numbers.hpp"
#include "tmls/io/atomic_file.hpp"
#include "tmls/report/figures.hpp"
#include "tmls/report/html_page.hpp"
#include "tmls/report/output_folder.hpp"
#include "tmls/report/plot_style.hpp"

namespace tmls::report {

namespace fs = std::filesystem;

namespace {

const char* kBad = "#c62828";

CsvTable table_or_empty(const fs::path& p) {
  if (!fs::exists(p)) return {};
  try {
    return read_csv_table(p);
  } catch (const std::exception&) {
    return {};
  }
}

std::vector<double> scaled(const std::vector<double>& v, double k) {
  std::vector<double> out(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) out[i] = v[i] * k;
  return out;
}

FigureScript convergence_figure(const CsvTable& s) {
  FigureScript fig;
  fig.height = 520;
  const auto* c = s.column("chainage_m");
  const auto* h = s.column("horizontal_diameter_m");
  const auto* v = s.column("vertical_diameter_m");
  const auto* o = s.column("ovality");
  if (!c || !h || !v || !o || c->empty()) {
    fig.missing = "no sections/sections.csv";
    return fig;
  }
  const auto [c0, c1] = finite_range(*c);
  std::string b = kPlotStyle;
  b += gnuplot_datablock("conv", {*c, *h, *v, scaled(*o, 1000.0)});
  b += "set multiplot layout 2,1\n";
  b += chainage_xtics(c0, c1 + 1e-6);
  b += "set ylabel 'diameter (m)'\nset key top right\nset format y '%.4f'\n";
  b += fmt::format("plot $conv using 1:2 with linespoints pt 7 ps 0.4 lw 1.5 lc rgb '{}' title 'horizontal', "
                   "$conv using 1:3 with linespoints pt 7 ps 0.4 lw 1.5 lc rgb '{}' title 'vertical'\n", kColourHorizontal, kColourVertical);
  b += "set ylabel 'ovality (per mille)'\nset format y '%.2f'\n";
  b += "plot $conv using 1:4 with linespoints pt 7 ps 0.4 lw 1.5 lc rgb '#404040' title '(a - b) / R'\n";
  b += "unset multiplot\n";
  fig.body = b;
  return fig;
}

FigureScript design_map_figure(const CsvTable& m, const std::string& what, const std::string& column) {
  FigureScript fig;
  fig.height = 420;
  const auto* c = m.column("chainage_m");
  const auto* a = m.column("angle_deg");
  const auto* d = m.column(column);
  if (!c || !a || !d || c->empty()) {
    fig.missing = "no " + what;
    return fig;
  }
  const auto [c0, c1] = finite_range(*c);
  const auto [d0, d1] = finite_range(*d);
  const double lim = std::max({std::abs(d0), std::abs(d1), 1e-4}) * 1000.0;
  std::string b = kPlotStyle;
  b += gnuplot_datablock("map", {*c, *a, scaled(*d, 1000.0)});
  b += chainage_xtics(c0, c1 + 1e-6);
  b += "set yrange [0:360]\nset ytics ('left' 0, 'crown' 90, 'right' 180, 'invert' 270, 'left' 360)\n";
  b += "set palette defined (-1 '#2166ac', -0.5 '#92c5de', 0 '#f7f7f7', 0.5 '#f4a582', 1 '#b2182b')\n";
  b += fmt::format("set cbrange [{:.4f}:{:.4f}]\nset cblabel 'mm'\n", -lim, lim);
  b += fmt::format("plot $map using 1:2:3 with points pt 5 ps {} palette notitle\n", c->size() > 20000 ? 0.35 : 0.7);
  fig.body = b;
  return fig;
}

FigureScript offsets_figure(const CsvTable& t, const std::string& x_name, const std::string& y_name, const std::string& title_x,
                            const std::string& title_y, const std::string& ylabel, const std::string& missing) {
  FigureScript fig;
  fig.height = 340;
  const auto* c = t.column("chainage_m");
  const auto* x = t.column(x_name);
  const auto* y = t.column(y_name);
  if (!c || !x || !y || c->empty()) {
    fig.missing = missing;
    return fig;
  }
  const auto [c0, c1] = finite_range(*c);
  std::string b = kPlotStyle;
  b += gnuplot_datablock("off", {*c, scaled(*x, 1000.0), scaled(*y, 1000.0)});
  b += chainage_xtics(c0, c1 + 1e-6);
  b += fmt::format("set ylabel '{}'\nset key top right\n", ylabel);
  b += fmt::format("plot $off using 1:2 with linespoints pt 7 ps 0.4 lw 1.5 lc rgb '{}' title {}, "
                   "$off using 1:3 with linespoints pt 7 ps 0.4 lw 1.5 lc rgb '{}' title {}\n",
                   kColourHorizontal, gnuplot_quote(title_x), kColourVertical, gnuplot_quote(title_y));
  fig.body = b;
  return fig;
}

FigureScript clearance_figure(const CsvTable& t) {
  FigureScript fig;
  fig.height = 340;
  const auto* c = t.column("chainage_m");
  const auto* m = t.column("min_clearance_m");
  const auto* v = t.column("violations");
  if (!c || !m || !v || c->empty()) {
    fig.missing = "no sections/clearance.csv (run `tmls sections` with --envelope)";
    return fig;
  }
  std::vector<double> bad(c->size(), kNaN);
  for (std::size_t i = 0; i < c->size(); ++i)
    if ((*v)[i] > 0) bad[i] = (*m)[i] * 1000.0;
  const auto [c0, c1] = finite_range(*c);
  std::string b = kPlotStyle;
  b += gnuplot_datablock("clr", {*c, scaled(*m, 1000.0), bad});
  b += chainage_xtics(c0, c1 + 1e-6);
  b += "set ylabel 'minimum clearance (mm)'\nset key top right\n";
  b += fmt::format("plot $clr using 1:2 with linespoints pt 7 ps 0.4 lw 1.5 lc rgb '{}' title 'minimum clearance', "
                   "$clr using 1:3 with points pt 7 ps 1.2 lc rgb '{}' title 'envelope violated', 0 with lines lw 1 lc rgb '#404040' notitle\n",
                   kColourHorizontal, kBad);
  fig.body = b;
  return fig;
}

// One section: its points (x = right of the track centre, looking up-chainage), the
// envelope rolled with the cant, the nearest point.
FigureScript worst_section_figure(const fs::path& dir, double chainage_m, double roll_deg, const CsvTable& envelope,
                                  double where_across, double where_up) {
  FigureScript fig;
  fig.width = 380;
  fig.height = 380;
  const CsvTable pts = table_or_empty(dir / "points" / (format_chainage(chainage_m) + ".csv"));
  const auto* x = pts.column("across_m");
  const auto* y = pts.column("up_m");
  if (!x || !y || x->empty()) {
    fig.missing = "no points file for " + format_chainage(chainage_m);
    return fig;
  }
  const auto idx = thin(x->size(), 4000);
  std::vector<double> px, py;
  for (std::size_t i : idx) {
    px.push_back(-(*x)[i]);
    py.push_back((*y)[i]);
  }
  std::string b = kPlotStyle;
  b += gnuplot_datablock("pts", {px, py});
  const auto* ea = envelope.column("across_m");
  const auto* eh = envelope.column("above_rail_m");
  if (ea && eh && !ea->empty()) {
    const double r = roll_deg * std::numbers::pi / 180.0, cr = std::cos(r), sr = std::sin(r);
    std::vector<double> ex, ey;
    for (std::size_t i = 0; i <= ea->size(); ++i) {
      const std::size_t k = i % ea->size();
      ex.push_back(-(cr * (*ea)[k] - sr * (*eh)[k]));
      ey.push_back(sr * (*ea)[k] + cr * (*eh)[k]);
    }
    b += gnuplot_datablock("env", {ex, ey});
  }
  b += gnuplot_datablock("near", {{-where_across}, {where_up}});
  b += "set size ratio -1\nset xlabel 'right of track centre (m)'\nset ylabel 'up (m)'\nset key bottom center font ',9'\n";
  b += fmt::format("set title {} font ',11'\n", gnuplot_quote(format_chainage(chainage_m)));
  std::string plot = "plot $pts using 1:2 with dots lc rgb '#707070' title 'points'";
  if (ea) plot += fmt::format(", $env using 1:2 with lines lw 2 lc rgb '{}' title 'envelope'", kBad);
  plot += ", $near using 1:2 with points pt 6 ps 2 lw 2 lc rgb '#000000' title 'nearest'\n";
  b += plot;
  fig.body = b;
  return fig;
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

double nan_max_abs(const std::vector<double>* v) {
  double m = kNaN;
  if (!v) return m;
  for (double x : *v)
    if (std::isfinite(x) && !(std::abs(x) <= m)) m = std::abs(x);
  return m;
}

}  // namespace

std::string figure_html(const Gnuplot& gp, const FigureScript& fig, const std::string& caption, FigureCounter& counter,
                        const std::string& css) {
  std::string html = fmt::format("<figure class=\"{}\">", css);
  if (fig.body.empty()) {
    html += fmt::format("<div class=\"nodata\">No plot: {}.</div>", html_escape(fig.missing));
    ++counter.missing;
  } else if (!gp.available()) {
    html += "<div class=\"nodata\">No plot: gnuplot is not installed (Debian package gnuplot-nox); the tables are complete.</div>";
    ++counter.missing;
  } else {
    std::string error;
    const std::string svg = gp.svg(fig.body, fig.width, fig.height, fmt::format("{}{}-", counter.prefix, ++counter.next_id), &error, fig.files);
    if (svg.empty()) {
      html += fmt::format("<div class=\"nodata\">No plot: {}.</div>", html_escape(error));
      ++counter.missing;
    } else {
      html += svg;
      ++counter.drawn;
    }
  }
  html += fmt::format("<figcaption>{}</figcaption></figure>\n", caption);
  return html;
}

std::string sections_report_html(const fs::path& out_dir, const Gnuplot& gp, FigureCounter& counter) {
  const fs::path dir = out_dir / "sections";
  const CsvTable sections = table_or_empty(dir / "sections.csv");
  if (!sections.loaded || sections.rows() == 0) return "";
  const CsvTable status = table_or_empty(dir / "section_status.csv");
  double thickness = kNaN;
  std::size_t fitted = 0;
  if (const auto* r = sections.column("radius_m"))
    for (double x : *r) fitted += std::isfinite(x);
  try {
    const auto j = nlohmann::json::parse(read_text(dir / "sections.json"));
    thickness = j.value("thickness_m", kNaN);
  } catch (const std::exception&) {
  }
  std::string h;
  h += fmt::format("<p>{} sections cut {} thick from the tiles, {} fitted (robust circle and ellipse; sections refused for too few "
                   "points or no lining are in <code>sections/section_status.csv</code>). Files: <code>sections/</code>.</p>\n",
                   sections.rows(), std::isfinite(thickness) ? fmt::format("{:.0f} mm", thickness * 1000.0) : "?", fitted);
  h += "<h3>Convergence</h3>\n";
  h += figure_html(gp, convergence_figure(sections),
                   "Tape diameters through the fitted centre, from the points: horizontal (across) and vertical (crown to "
                   "invert); below, the ovality (a - b) / R of the fitted ellipse, per mille.",
                   counter);
  const CsvTable design = table_or_empty(dir / "design.csv");
  if (design.loaded && design.rows() > 0) {
    h += "<h3>Deviation from the design</h3>\n";
    h += figure_html(gp, design_map_figure(table_or_empty(dir / "deviation_map.csv"), "sections/deviation_map.csv", "deviation_m"),
                     "Unrolled radial deviation of the lining from the design circle (mean per 2&deg; bin; red = outside, over-break; "
                     "blue = inside, under-break), chainage across, angle round the lining counter-clockwise from the left "
                     "spring line looking up-chainage.",
                     counter);
    h += figure_html(gp, offsets_figure(design, "axis_offset_across_m", "axis_offset_up_m", "across (+ left)", "up", "axis offset (mm)",
                                        "no sections/design.csv"),
                     "As-built axis (fitted circle centre) minus the design axis, in the section frame.", counter);
  }
  const CsvTable clearance = table_or_empty(dir / "clearance.csv");
  if (clearance.loaded && clearance.rows() > 0) {
    h += "<h3>Clearance of the kinematic envelope</h3>\n";
    h += figure_html(gp, clearance_figure(clearance),
                     "Smallest distance from the envelope (rolled with the measured cant) to a point of the section; negative = "
                     "inside the envelope. Every violating point: <code>sections/clearance_violations.csv</code>.",
                     counter);
    const auto* c = clearance.column("chainage_m");
    const auto* m = clearance.column("min_clearance_m");
    const auto* roll = clearance.column("roll_deg");
    const auto* wa = clearance.column("across_m");
    const auto* wu = clearance.column("up_m");
    if (c && m && roll && wa && wu) {
      std::vector<std::size_t> order(c->size());
      std::iota(order.begin(), order.end(), 0);
      order.erase(std::remove_if(order.begin(), order.end(), [&](std::size_t i) { return !std::isfinite((*m)[i]); }), order.end());
      std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return (*m)[a] < (*m)[b]; });
      const CsvTable envelope = table_or_empty(dir / "envelope.csv");
      for (std::size_t k = 0; k < std::min<std::size_t>(3, order.size()); ++k) {
        const std::size_t i = order[k];
        h += figure_html(gp, worst_section_figure(dir, (*c)[i], (*roll)[i], envelope, (*wa)[i], (*wu)[i]),
                         fmt::format("{}: minimum clearance {} mm, roll {:.3f}&deg;.", format_chainage((*c)[i]), mm((*m)[i]), (*roll)[i]),
                         counter, "small");
      }
    }
  }
  (void)status;
  return h;
}

void write_compare_html(const fs::path& dir, const std::string& gnuplot) {
  const Gnuplot gp(gnuplot);
  FigureCounter counter;
  counter.prefix = "c";
  const CsvTable t = table_or_empty(dir / "compare.csv");
  const CsvTable map = table_or_empty(dir / "compare_map.csv");
  std::string h = "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n"
                  "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<title>TMLS survey comparison</title>\n";
  h += report_error_hook();
  h += fmt::format("<style>{}</style>\n</head><body><main>\n", report_css());
  h += "<h1>Survey comparison</h1>\n";
  // The two folders from the comment lines of compare.csv.
  std::istringstream head(read_text(dir / "compare.csv"));
  std::string line;
  while (std::getline(head, line) && line.rfind("#", 0) == 0) h += "<p class=\"sub\">" + html_escape(line.substr(1)) + "</p>\n";
  const auto* c = t.column("chainage_m");
  std::size_t ok = 0;
  if (const auto* r = t.column("radius_change_m"))
    for (double x : *r) ok += std::isfinite(x);
  h += "<h2>1. Summary</h2>\n<div class=\"grid\">";
  auto kv = [&](const std::string& k, const std::string& v) { h += fmt::format("<div class=\"kv\"><span>{}</span><span>{}</span></div>", k, v); };
  kv("sections in A", c ? std::to_string(c->size()) : "0");
  kv("compared", std::to_string(ok));
  kv("largest |horizontal diameter change|", mm(nan_max_abs(t.column("horizontal_diameter_change_m"))) + " mm");
  kv("largest |vertical diameter change|", mm(nan_max_abs(t.column("vertical_diameter_change_m"))) + " mm");
  kv("largest |axis shift across|", mm(nan_max_abs(t.column("axis_shift_across_m"))) + " mm");
  kv("largest |axis shift up|", mm(nan_max_abs(t.column("axis_shift_up_m"))) + " mm");
  kv("largest |radial change|", mm(std::max(nan_max_abs(t.column("radial_change_min_m")), nan_max_abs(t.column("radial_change_max_m")))) + " mm");
  h += "</div>\n";
  h += "<h2>2. Diameter change</h2>\n";
  h += figure_html(gp, offsets_figure(t, "horizontal_diameter_change_m", "vertical_diameter_change_m", "horizontal", "vertical",
                                      "change B - A (mm)", "no compare.csv"),
                   "Change of the tape diameters from survey A to survey B (+ = larger in B).", counter);
  h += "<h2>3. Axis shift</h2>\n";
  h += figure_html(gp, offsets_figure(t, "axis_shift_across_m", "axis_shift_up_m", "across (+ left)", "up", "shift B - A (mm)", "no compare.csv"),
                   "Fitted centre of B minus that of A, in A's section frame.", counter);
  h += "<h2>4. Radial change</h2>\n";
  h += figure_html(gp, design_map_figure(map, "compare_map.csv", "radial_change_m"),
                   "Unrolled radial change of the lining round A's fitted centre (mean per 5&deg; bin; red = moved out, blue = "
                   "moved in), angle counter-clockwise from the left spring line looking up-chainage.",
                   counter);
  h += "<h2>5. Table</h2>\n<table><tr><th>chainage</th><th class=\"l\">status</th><th>&Delta; horizontal (mm)</th><th>&Delta; vertical (mm)</th>"
       "<th>&Delta; radius (mm)</th><th>axis shift across (mm)</th><th>axis shift up (mm)</th><th>radial change min / max (mm)</th></tr>\n";
  if (c) {
    const auto col = [&](const char* n, std::size_t i) {
      const auto* v = t.column(n);
      return v ? (*v)[i] : kNaN;
    };
    std::istringstream body(read_text(dir / "compare.csv"));
    std::vector<std::string> statuses;
    bool header = false;
    while (std::getline(body, line)) {
      if (line.empty() || line[0] == '#') continue;
      if (!header) {
        header = true;
        continue;
      }
      const auto a = line.find(','), b = line.find(',', a + 1);
      statuses.push_back(a == std::string::npos ? "" : line.substr(a + 1, b - a - 1));
    }
    for (std::size_t i = 0; i < c->size(); ++i) {
      h += fmt::format("<tr><td>{}</td><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{} / {}</td></tr>\n",
                       format_chainage((*c)[i]), html_escape(i < statuses.size() ? statuses[i] : ""),
                       mm(col("horizontal_diameter_change_m", i)), mm(col("vertical_diameter_change_m", i)), mm(col("radius_change_m", i)),
                       mm(col("axis_shift_across_m", i)), mm(col("axis_shift_up_m", i)), mm(col("radial_change_min_m", i)),
                       mm(col("radial_change_max_m", i)));
    }
  }
  h += "</table>\n";
  h += "<footer>Written by tmls compare from compare.csv and compare_map.csv of this folder (docs/formats.md#compare).</footer>\n";
  h += "</main></body></html>\n";
  write_file_atomically(dir / "compare.html", h);
}

}  // namespace tmls::report

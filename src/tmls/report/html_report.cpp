#include "tmls/report/html_report.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <future>
#include <limits>
#include <map>
#include <optional>
#include <stdexcept>

#include "tmls/core/chainage.hpp"
#include "tmls/core/numbers.hpp"
#include "tmls/io/atomic_file.hpp"
#include "tmls/report/adjustment_section.hpp"
#include "tmls/report/cloud_views.hpp"
#include "tmls/report/figures.hpp"
#include "tmls/report/gnuplot.hpp"
#include "tmls/report/html_page.hpp"
#include "tmls/report/output_folder.hpp"
#include "tmls/report/sections_figures.hpp"

namespace tmls::report {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// report.json number at a path of keys; NaN when absent or null.
double jnum(const json& j, std::initializer_list<const char*> path) {
  const json* at = &j;
  for (const char* key : path) {
    if (!at->is_object() || !at->contains(key)) return kNaN;
    at = &(*at)[key];
  }
  return at->is_number() ? at->get<double>() : kNaN;
}

std::string jstr(const json& j, std::initializer_list<const char*> path) {
  const json* at = &j;
  for (const char* key : path) {
    if (!at->is_object() || !at->contains(key)) return {};
    at = &(*at)[key];
  }
  return at->is_string() ? at->get<std::string>() : std::string();
}

const json& jat(const json& j, std::initializer_list<const char*> path) {
  static const json null_value;
  const json* at = &j;
  for (const char* key : path) {
    if (!at->is_object() || !at->contains(key)) return null_value;
    at = &(*at)[key];
  }
  return *at;
}

std::string chainage_or_dash(double c) { return std::isfinite(c) ? format_chainage(c) : "&ndash;"; }

std::string thousands(double v) {
  if (!std::isfinite(v)) return "&ndash;";
  std::string digits = fmt::format("{:.0f}", std::fabs(v));
  std::string out;
  for (std::size_t i = 0; i < digits.size(); ++i) {
    if (i && (digits.size() - i) % 3 == 0) out += "&#8239;";  // narrow no-break space
    out += digits[i];
  }
  return (v < 0 ? "-" : "") + out;
}

std::string duration_text(double s) {
  if (!std::isfinite(s)) return "&ndash;";
  const int total = static_cast<int>(std::lround(s));
  if (total >= 3600) return fmt::format("{} h {:02d} min ({:.0f} s)", total / 3600, (total / 60) % 60, s);
  if (total >= 60) return fmt::format("{} min {:02d} s ({:.0f} s)", total / 60, total % 60, s);
  return fmt::format("{:.1f} s", s);
}

struct Verdict {
  std::string word;         // GOOD, NOT GOOD, NOT PROVEN
  std::string css;          // good, bad, unproven
  std::string line;         // one sentence
  std::vector<std::string> remarks;
};

struct CheckFigures {
  int found = 0, total = 0;
  double h_mean = kNaN, h_max = kNaN, v_mean = kNaN, v_max = kNaN;
  std::string worst_id;
  std::vector<const TargetRow*> rows;
};

CheckFigures check_figures(const OutputFolder& f) {
  CheckFigures c;
  double hs = 0, vs = 0, worst = -1;
  for (const auto& t : f.targets) {
    if (t.role != "check") continue;
    ++c.total;
    if (!t.found()) continue;
    ++c.found;
    c.rows.push_back(&t);
    const double h = t.horizontal_m(), v = std::fabs(t.d_height_m);
    hs += h;
    vs += v;
    c.h_max = std::isfinite(c.h_max) ? std::max(c.h_max, h) : h;
    c.v_max = std::isfinite(c.v_max) ? std::max(c.v_max, v) : v;
    if (std::max(h, v) > worst) {
      worst = std::max(h, v);
      c.worst_id = t.id;
    }
  }
  if (c.found) {
    c.h_mean = hs / c.found;
    c.v_mean = vs / c.found;
  }
  return c;
}

bool has_reference(const OutputFolder& f) {
  return f.deviations.loaded || jat(f.report, {"trajectory", "reference"}) == json(true) ||
         std::isfinite(jnum(f.report, {"trajectory", "lateral_max_abs_m"}));
}

Verdict make_verdict(const OutputFolder& f, const ReportOptions& o) {
  Verdict v;
  const CheckFigures c = check_figures(f);
  const double th = o.tolerance_horizontal_m, tv = o.tolerance_vertical_m;
  std::vector<std::string> failures;
  for (const TargetRow* t : c.rows) {
    if (t->horizontal_m() > th || std::fabs(t->d_height_m) > tv) {
      failures.push_back(fmt::format("check target {} is off by {} mm horizontally and {} mm vertically", t->id,
                                     mm(t->horizontal_m()), mm(std::fabs(t->d_height_m))));
    }
  }
  if (has_reference(f)) {
    const double lat = jnum(f.report, {"trajectory", "lateral_max_abs_m"});
    const double ver = jnum(f.report, {"trajectory", "vertical_max_abs_m"});
    if (lat > th) failures.push_back(fmt::format("the trajectory is up to {} mm off the reference laterally", mm(lat)));
    if (ver > tv) failures.push_back(fmt::format("the trajectory is up to {} mm off the reference vertically", mm(ver)));
  }
  const std::string tol = fmt::format("&plusmn;{} mm horizontal, &plusmn;{} mm vertical", number_or_dash(th * 1000, 0),
                                      number_or_dash(tv * 1000, 0));
  // The adjustment's own findings (adjustment_section.hpp): a model that does not fit is
  // NOT GOOD even when the check targets happen to agree.
  std::vector<std::string> rejected_ids;
  for (const auto& t : f.targets) {
    if (t.status == "rejected") rejected_ids.push_back(t.id);
  }
  const AdjustmentVerdict adjustment = adjustment_verdict(f.report, rejected_ids);
  if (!failures.empty()) {
    v.word = "NOT GOOD";
    v.css = "bad";
    v.line = html_escape(failures.front()) + fmt::format(" (tolerance {})", tol);
    for (std::size_t i = 1; i < failures.size(); ++i) v.remarks.push_back(html_escape(failures[i]));
    if (adjustment.not_good) v.remarks.push_back(adjustment.line);
  } else if (adjustment.not_good) {
    v.word = "NOT GOOD";
    v.css = "bad";
    v.line = adjustment.line;
  } else if (c.found == 0) {
    v.word = "NOT PROVEN";
    v.css = "unproven";
    v.line = c.total == 0 ? std::string("no check target was surveyed, so nothing independent proves the accuracy")
                          : fmt::format("none of the {} check targets was found in the cloud, so nothing independent proves the accuracy", c.total);
  } else {
    v.word = "GOOD";
    v.css = "good";
    v.line = fmt::format("{} of {} check target{} within {} (worst {}: {} mm horizontal, {} mm vertical)", c.found, c.total,
                         c.total == 1 ? "" : "s", tol, html_escape(c.worst_id), mm(c.h_max), mm(c.v_max));
  }
  for (const std::string& r : adjustment.remarks) v.remarks.push_back(r);
  if (c.found < c.total && c.found > 0) {
    v.remarks.push_back(fmt::format("{} check target{} not found in the cloud", c.total - c.found, c.total - c.found == 1 ? "" : "s"));
  }
  int rejected = 0;
  std::string ids;
  for (const auto& t : f.targets) {
    if (t.status == "rejected") {
      ++rejected;
      ids += (ids.empty() ? "" : ", ") + t.id;
    }
  }
  if (rejected) v.remarks.push_back(fmt::format("{} control target{} rejected by the adjustment ({}): see the target table", rejected,
                                                rejected == 1 ? "" : "s", html_escape(ids)));
  const json& warnings = jat(f.report, {"warnings"});
  if (warnings.is_array() && !warnings.empty()) {
    v.remarks.push_back(fmt::format("{} processing warning{}: see below", warnings.size(), warnings.size() == 1 ? "" : "s"));
  }
  if (!f.problems.empty()) v.remarks.push_back(fmt::format("{} file{} missing or unreadable: the page is incomplete", f.problems.size(), f.problems.size() == 1 ? "" : "s"));
  return v;
}

// The plots of sections 2 to 7.
struct TrajectoryFigures {
  FigureScript plan, deviation, roll, smoothing, error_states;
  bool against_reference = false;
};

TrajectoryFigures trajectory_figures(const OutputFolder& f) {
  TrajectoryFigures t;
  t.plan = plan_view_figure(f);
  t.deviation = deviation_figure(f, &t.against_reference);
  t.roll = roll_figure(f);
  t.smoothing = smoothing_figure(f);
  t.error_states = error_states_figure(f);
  return t;
}

Gnuplot::Job figure_job(const FigureScript& fig, int number) {
  return {fig.body, fig.width, fig.height, fmt::format("f{}-", number), fig.files};
}

// The jobs drawn in one batch, each figure's own images put in (FigureScript::images).
std::vector<Gnuplot::Result> draw(const Gnuplot& gp, const std::vector<Gnuplot::Job>& jobs,
                                  const std::vector<std::vector<std::string>>& images) {
  std::vector<Gnuplot::Result> results = gp.svg_batch(jobs);
  for (std::size_t k = 0; k < results.size(); ++k) {
    if (!results[k].svg.empty() && !images[k].empty()) {
      results[k].svg = substitute_svg_images(results[k].svg, images[k], &results[k].error);
    }
  }
  return results;
}

class Page {
 public:
  Page(const Gnuplot& gp, ReportStats& stats) : gp_(gp), stats_(stats) {}
  std::string html;

  // The plot is drawn by render(): a placeholder marks its place in the page.
  void figure(const FigureScript& fig, const std::string& caption, const std::string& css = "fig") {
    html += fmt::format("<figure class=\"{}\">", css);
    if (fig.body.empty()) {
      html += fmt::format("<div class=\"nodata\">No plot: {}.</div>", html_escape(fig.missing));
      ++stats_.figures_missing;
    } else if (!gp_.available()) {
      html += "<div class=\"nodata\">No plot: gnuplot is not installed (Debian package gnuplot-nox); the tables are complete.</div>";
      ++stats_.figures_missing;
    } else {
      jobs_.push_back(figure_job(fig, ++count_));
      images_.push_back(fig.images);
      html += placeholder(jobs_.size() - 1);
    }
    html += fmt::format("<figcaption>{}</figcaption></figure>\n", caption);
  }

  // All plots added so far in one batch (Gnuplot::svg_batch), put in their places.
  void render() {
    if (jobs_.empty()) return;
    const std::vector<Gnuplot::Result> results = draw(gp_, jobs_, images_);
    std::string out;
    out.reserve(html.size());
    std::size_t from = 0;
    for (std::size_t k = 0; k < results.size(); ++k) {
      const std::string mark = placeholder(k);
      const std::size_t at = html.find(mark, from);
      if (at == std::string::npos) continue;
      out.append(html, from, at - from);
      if (results[k].svg.empty()) {
        out += fmt::format("<div class=\"nodata\">No plot: {}.</div>", html_escape(results[k].error));
        ++stats_.figures_missing;
      } else {
        out += results[k].svg;
        ++stats_.figures;
      }
      from = at + mark.size();
    }
    out.append(html, from, std::string::npos);
    html = std::move(out);
    jobs_.clear();
    images_.clear();
  }

 private:
  const Gnuplot& gp_;
  ReportStats& stats_;
  int count_ = 0;
  std::vector<Gnuplot::Job> jobs_;
  std::vector<std::vector<std::string>> images_;  // FigureScript::images of each job
  // Control characters cannot come from escaped text, so the mark is unique.
  static std::string placeholder(std::size_t k) { return fmt::format("\x01plot {}\x01", k); }
};

const char* kCss = R"(
:root{--good:#1a7f37;--bad:#c62828;--warn:#b26a00;--ink:#1d2733;--muted:#5b6675;--line:#d5dbe3}
*{box-sizing:border-box}
body{font:15px/1.45 "DejaVu Sans",Arial,sans-serif;color:var(--ink);margin:0;background:#f4f6f9}
main{max-width:1180px;margin:0 auto;padding:18px 22px 40px;background:#fff}
h1{font-size:24px;margin:4px 0 2px}
h2{font-size:19px;margin:30px 0 8px;padding-bottom:4px;border-bottom:2px solid var(--line)}
h3{font-size:16px;margin:18px 0 6px}
.sub{color:var(--muted);margin:0 0 12px}
.verdict{font-size:19px;padding:12px 16px;border-radius:6px;margin:12px 0;color:#fff}
.verdict b{font-size:22px;margin-right:10px;letter-spacing:.5px}
.verdict.good{background:var(--good)}.verdict.bad{background:var(--bad)}.verdict.unproven{background:var(--warn)}
ul.remarks{margin:4px 0 10px 0;padding-left:22px}
.grid{display:grid;grid-template-columns:repeat(auto-fill,minmax(250px,1fr));gap:6px 18px;margin:8px 0}
.kv{display:flex;justify-content:space-between;border-bottom:1px dotted var(--line);padding:3px 0}
.kv span:first-child{color:var(--muted)}.kv span:last-child{font-weight:600;text-align:right}
table{border-collapse:collapse;margin:8px 0;font-size:14px}
th,td{border:1px solid var(--line);padding:3px 8px;text-align:right}
th{background:#eef2f7;font-weight:600}
td.l,th.l{text-align:left}
tr.check td{background:#eef8f0}
tr.rejected td{background:#fdecec;color:#8a1c1c}
tr.rejected td:first-child::after{content:" \2716";}
tr.notfound td{color:#888;font-style:italic}
tr.avg td{font-weight:700;background:#f6f7f9}
.badge{display:inline-block;white-space:nowrap;padding:0 6px;border-radius:3px;font-size:12px;font-weight:700;color:#fff}
.badge.used{background:#1f5fa8}.badge.check{background:#1a9641}.badge.rejected{background:#d7191c}.badge.not_found{background:#888}
figure{margin:10px 0 18px}
figure svg{width:100%;height:auto;display:block}
figure.small{display:inline-block;width:32%;vertical-align:top;margin:0 0.5% 12px}
figcaption{color:var(--muted);font-size:13px;margin-top:2px}
.nodata{border:1px dashed #c9a227;background:#fff9e6;padding:14px;color:#6b5200}
.notice{border-left:4px solid var(--warn);background:#fff6e5;padding:8px 12px;margin:10px 0}
.note{color:var(--muted);font-size:13px}
ul.findings li.bad{color:#8a1c1c}ul.findings li.ok{color:var(--muted)}
footer{margin-top:30px;color:var(--muted);font-size:12px;border-top:1px solid var(--line);padding-top:8px}
@media print{body{background:#fff}main{padding:0}h2{break-after:avoid}figure{break-inside:avoid}}
)";

// Marks the page for the browser test (tests/report): any script or resource error
// is written into <html data-errors>; data-loaded="1" once everything has loaded.
const char* kErrorHook =
    "<script>(function(){var d=document.documentElement;"
    "function note(m){d.setAttribute('data-errors',(d.getAttribute('data-errors')||'')+'['+m+']');}"
    "window.addEventListener('error',function(e){note(e.message||('resource '+((e.target&&(e.target.src||e.target.href))||'?')));},true);"
    "window.addEventListener('unhandledrejection',function(){note('promise');});"
    "window.addEventListener('load',function(){d.setAttribute('data-loaded','1');});})();</script>\n";

std::string kv(const std::string& key, const std::string& value) {
  return fmt::format("<div class=\"kv\"><span>{}</span><span>{}</span></div>", key, value);
}

std::string target_badge(const TargetRow& t) {
  const std::string s = t.status.empty() ? "?" : t.status;
  const std::string cls = (s == "used" || s == "check" || s == "rejected" || s == "not_found") ? s : "not_found";
  return fmt::format("<span class=\"badge {}\">{}</span>", cls, html_escape(s == "not_found" ? "not found" : s));
}

// Table 4 rows: report.json's table, else every 25 m from deviations.csv.
struct DevRow {
  double chainage, lat_b, ver_b, lat, ver;
};

std::vector<DevRow> deviation_rows(const OutputFolder& f) {
  std::vector<DevRow> rows;
  const json& table = jat(f.report, {"trajectory", "table"});
  if (table.is_array() && !table.empty()) {
    for (const auto& r : table) {
      rows.push_back({jnum(r, {"chainage_m"}), jnum(r, {"lateral_before_m"}), jnum(r, {"vertical_before_m"}),
                      jnum(r, {"lateral_m"}), jnum(r, {"vertical_m"})});
    }
    return rows;
  }
  const auto& d = f.deviations;
  const auto* c = d.column("chainage_m");
  const auto* lat = d.column("lateral_m");
  const auto* ver = d.column("vertical_m");
  if (!c || !lat || !ver || c->empty()) return rows;
  const auto* lb = d.column("lateral_before_m");
  const auto* vb = d.column("vertical_before_m");
  double next = c->front();
  for (std::size_t i = 0; i < c->size(); ++i) {
    if ((*c)[i] + 1e-9 < next) continue;
    rows.push_back({(*c)[i], lb ? (*lb)[i] : kNaN, vb ? (*vb)[i] : kNaN, (*lat)[i], (*ver)[i]});
    next += 25.0;
  }
  return rows;
}

void summary_section(std::string& h, const OutputFolder& f, const Verdict& v, const CheckFigures& c) {
  const json& r = f.report;
  const auto* tc = f.trajectory.column("chainage_m");
  const auto* tt = f.trajectory.column("time_s");
  double c0 = jnum(r, {"survey", "start_chainage_m"}), c1 = jnum(r, {"survey", "end_chainage_m"});
  if (!std::isfinite(c0) && tc && !tc->empty()) c0 = tc->front();
  if (!std::isfinite(c1) && tc && !tc->empty()) c1 = tc->back();
  double length = jnum(r, {"survey", "length_m"});
  if (!std::isfinite(length) && std::isfinite(c0) && std::isfinite(c1)) length = std::fabs(c1 - c0);
  double duration = jnum(r, {"survey", "duration_s"});
  if (!std::isfinite(duration) && tt && !tt->empty()) duration = tt->back() - tt->front();

  h += fmt::format("<div class=\"verdict {}\"><b>{}</b>{}</div>\n", v.css, v.word, v.line);
  if (!v.remarks.empty()) {
    h += "<ul class=\"remarks\">";
    for (const auto& m : v.remarks) h += "<li>" + m + "</li>";
    h += "</ul>\n";
  }
  h += "<div class=\"grid\">";
  const std::string crs_name = jstr(r, {"survey", "crs_name"});
  const std::string crs = crs_name.empty() ? jstr(r, {"survey", "crs"}) : crs_name;
  h += kv("chainage", fmt::format("{} &ndash; {}", chainage_or_dash(c0), chainage_or_dash(c1)));
  h += kv("length", std::isfinite(length) ? fmt::format("{:.1f} m", length) : "&ndash;");
  h += kv("duration", duration_text(duration));
  h += kv("grid", crs.empty() ? "local grid" : html_escape(crs.size() > 40 ? crs.substr(0, 40) + "..." : crs));
  h += kv("points in / out", fmt::format("{} / {}", thousands(jnum(r, {"points", "in"})), thousands(jnum(r, {"points", "out"}))));
  h += kv("cloud tiles", fmt::format("{}", f.tiles.size()));
  int used = 0, rejected = 0, notfound = 0;
  for (const auto& t : f.targets) {
    if (t.role == "control" && t.status == "used") ++used;
    if (t.status == "rejected") ++rejected;
    if (t.role == "control" && t.status == "not_found") ++notfound;
  }
  h += kv("control targets used", fmt::format("{}", used));
  h += kv("control targets rejected", fmt::format("{}", rejected));
  if (notfound) h += kv("control targets not found", fmt::format("{}", notfound));
  h += kv("check targets found", fmt::format("{} of {}", c.found, c.total));
  const std::string method = jstr(r, {"method"});
  if (!method.empty()) h += kv("method", html_escape(method));
  h += "</div>\n";

  h += "<h3>Accuracy, proven by the check targets (not used in the adjustment)</h3>\n";
  if (c.found == 0) {
    h += "<p class=\"notice\">No check target found: the accuracy is not independently proven.</p>\n";
  } else {
    h += "<table><tr><th class=\"l\">found &minus; surveyed</th><th>mean (mm)</th><th>max (mm)</th></tr>";
    h += fmt::format("<tr><td class=\"l\">horizontal &radic;(dE&sup2;+dN&sup2;)</td><td>{}</td><td>{}</td></tr>", mm(c.h_mean), mm(c.h_max));
    h += fmt::format("<tr><td class=\"l\">vertical |dH|</td><td>{}</td><td>{}</td></tr></table>\n", mm(c.v_mean), mm(c.v_max));
    h += "<p class=\"note\">From check targets ";
    for (std::size_t i = 0; i < c.rows.size(); ++i) {
      const TargetRow& t = *c.rows[i];
      h += fmt::format("{}<b>{}</b> at {} ({} / {} mm)", i ? ", " : "", html_escape(t.id), chainage_or_dash(t.chainage_m),
                       mm(t.horizontal_m()), mm(std::fabs(t.d_height_m)));
    }
    h += " (horizontal / vertical).</p>\n";
  }
  if (has_reference(f)) {
    h += "<h3>Trajectory against the reference</h3>\n<table><tr><th class=\"l\"></th><th>lateral mean |.| (mm)</th><th>lateral max (mm)</th>"
         "<th>vertical mean |.| (mm)</th><th>vertical max (mm)</th></tr>";
    h += fmt::format("<tr><td class=\"l\">before correction</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                     mm(jnum(r, {"trajectory", "before", "lateral_mean_abs_m"})), mm(jnum(r, {"trajectory", "before", "lateral_max_abs_m"})),
                     mm(jnum(r, {"trajectory", "before", "vertical_mean_abs_m"})), mm(jnum(r, {"trajectory", "before", "vertical_max_abs_m"})));
    h += fmt::format("<tr><td class=\"l\">after correction</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr></table>\n",
                     mm(jnum(r, {"trajectory", "lateral_mean_abs_m"})), mm(jnum(r, {"trajectory", "lateral_max_abs_m"})),
                     mm(jnum(r, {"trajectory", "vertical_mean_abs_m"})), mm(jnum(r, {"trajectory", "vertical_max_abs_m"})));
  }
}

void deviation_table(std::string& h, const OutputFolder& f) {
  const auto rows = deviation_rows(f);
  if (rows.empty()) return;
  h += "<h3>Deviation from the reference every 25 m (as Table 4 of Han et al. 2022)</h3>\n"
       "<table><tr><th rowspan=\"2\">chainage</th><th colspan=\"2\">before correction</th><th colspan=\"2\">after correction</th></tr>"
       "<tr><th>lateral (mm)</th><th>vertical (mm)</th><th>lateral (mm)</th><th>vertical (mm)</th></tr>\n";
  double s[4] = {0, 0, 0, 0};
  int n[4] = {0, 0, 0, 0};
  for (const auto& r : rows) {
    h += fmt::format("<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n", chainage_or_dash(r.chainage), mm(r.lat_b),
                     mm(r.ver_b), mm(r.lat), mm(r.ver));
    const double vals[4] = {r.lat_b, r.ver_b, r.lat, r.ver};
    for (int k = 0; k < 4; ++k) {
      if (std::isfinite(vals[k])) {
        s[k] += std::fabs(vals[k]);
        ++n[k];
      }
    }
  }
  h += "<tr class=\"avg\"><td>mean |.|</td>";
  for (int k = 0; k < 4; ++k) h += "<td>" + mm(n[k] ? s[k] / n[k] : kNaN) + "</td>";
  h += "</tr></table>\n<p class=\"note\">Lateral: positive to the left of the reference; vertical: positive up (SPEC 1).</p>\n";
}

void target_table(std::string& h, const OutputFolder& f) {
  if (!f.has_targets) {
    h += "<p class=\"notice\">targets.csv is missing: no target table.</p>\n";
    return;
  }
  h += "<table><tr><th class=\"l\">target</th><th class=\"l\">role</th><th class=\"l\">status</th><th>chainage</th>"
       "<th>North error (mm)</th><th>East error (mm)</th><th>Height error (mm)</th><th>horizontal (mm)</th><th>elevation |dH| (mm)</th>"
       "<th>points</th><th class=\"l\">note</th></tr>\n";
  std::map<std::string, double> points;
  const json& list = jat(f.report, {"targets", "list"});
  if (list.is_array()) {
    for (const auto& item : list) points[item.value("id", "")] = jnum(item, {"points"});
  }
  struct Mean {
    double dn = 0, de = 0, dh = 0, hz = 0;
    int n = 0;
  } check, control;
  for (const auto& t : f.targets) {
    const std::string cls = t.status == "rejected" ? "rejected" : t.status == "not_found" ? "notfound" : t.role == "check" ? "check" : "";
    const auto p = points.find(t.id);
    std::string note = t.reason;
    if (t.status == "not_found" && note.empty()) note = "not found in the cloud";
    h += fmt::format("<tr class=\"{}\"><td class=\"l\">{}</td><td class=\"l\">{}</td><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{}</td>"
                     "<td>{}</td><td>{}</td><td>{}</td><td>{}</td><td class=\"l\">{}</td></tr>\n",
                     cls, html_escape(t.id), html_escape(t.role), target_badge(t), chainage_or_dash(t.chainage_m), mm(t.d_north_m),
                     mm(t.d_east_m), mm(t.d_height_m), t.found() ? mm(t.horizontal_m()) : "&ndash;", mm(std::fabs(t.d_height_m)),
                     p != points.end() && std::isfinite(p->second) ? fmt::format("{:.0f}", p->second) : "&ndash;", html_escape(note));
    if (!t.found()) continue;
    Mean* m = t.role == "check" ? &check : (t.status == "used" ? &control : nullptr);
    if (!m) continue;
    m->dn += std::fabs(t.d_north_m);
    m->de += std::fabs(t.d_east_m);
    m->dh += std::fabs(t.d_height_m);
    m->hz += t.horizontal_m();
    ++m->n;
  }
  for (const auto& [name, m] : {std::pair<const char*, Mean>{"mean |.| check", check}, {"mean |.| control (used)", control}}) {
    if (!m.n) continue;
    h += fmt::format("<tr class=\"avg\"><td class=\"l\" colspan=\"4\">{} ({})</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td></td><td></td></tr>\n",
                     name, m.n, mm(m.dn / m.n), mm(m.de / m.n), mm(m.dh / m.n), mm(m.hz / m.n), mm(m.dh / m.n));
  }
  h += "</table>\n<p class=\"note\">Errors are found in the generated cloud &minus; surveyed by total station. Control targets "
       "are used by the adjustment (their small errors show the fit, not the accuracy); check targets are withheld and prove the "
       "accuracy. Rejected controls (&#10006;) were dropped as outliers.</p>\n";
  const double unmatched = jnum(f.report, {"targets", "unmatched_clusters"});
  if (std::isfinite(unmatched) && unmatched > 0) {
    h += fmt::format("<p class=\"note\">{:.0f} bright cluster(s) in the scan matched no surveyed target.</p>\n", unmatched);
  }
}

void stage_table(std::string& h, const OutputFolder& f, double report_seconds) {
  const json& stages = jat(f.report, {"stages"});
  h += "<table><tr><th class=\"l\">stage</th><th>seconds</th><th>items/s (points/s for the cloud)</th></tr>\n";
  double total = 0;
  if (stages.is_array()) {
    for (const auto& s : stages) {
      if (s.value("name", "") == "report") continue;  // an earlier run of this report: shown below
      const double sec = jnum(s, {"seconds"});
      if (std::isfinite(sec)) total += sec;
      h += fmt::format("<tr><td class=\"l\">{}</td><td>{}</td><td>{}</td></tr>\n", html_escape(s.value("name", "?")),
                       number_or_dash(sec, 2), thousands(jnum(s, {"items_per_s"})));
    }
  }
  h += fmt::format("<tr><td class=\"l\">this report</td><td>{}</td><td></td></tr>\n", number_or_dash(report_seconds, 2));
  h += fmt::format("<tr class=\"avg\"><td class=\"l\">total</td><td>{}</td><td></td></tr></table>\n", number_or_dash(total + report_seconds, 2));
}

// diagnostics/cloud_views.json as read (on a thread of its own): the views, or why not.
struct StoredViews {
  bool present = false;
  CloudViews views;
  std::string error;     // what the reader threw
  double seconds = 0.0;
};

StoredViews read_stored_views(const std::filesystem::path& path) {
  StoredViews out;
  const auto start = std::chrono::steady_clock::now();
  std::error_code ec;
  out.present = std::filesystem::exists(path, ec);
  if (out.present) {
    try {
      out.views = read_cloud_views_json(path);
    } catch (const std::exception& e) {
      out.error = e.what();
    }
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace

TrackLine track_line(const CsvTable& t) {
  TrackLine line;
  const auto* time = t.column("time_s");
  const auto* c = t.column("chainage_m");
  const auto* e = t.column("east_m");
  const auto* n = t.column("north_m");
  const auto* h = t.column("height_m");
  const auto* hd = t.column("heading_deg");
  if (!time || !c || !e || !n || !h || !hd) return line;
  line.time_s = *time;
  line.chainage_m = *c;
  line.east_m = *e;
  line.north_m = *n;
  line.height_m = *h;
  line.heading_deg = *hd;
  return line;
}

// Shared with the compare page (sections_figures.cpp).
const char* report_css() { return kCss; }
const char* report_error_hook() { return kErrorHook; }

bool ReportOptions::validate(std::string* error) const {
  auto fail = [&](const char* m) {
    if (error) *error = m;
    return false;
  };
  if (!(tolerance_horizontal_m > 0.0) || !std::isfinite(tolerance_horizontal_m)) return fail("tolerance_horizontal_m must be > 0");
  if (!(tolerance_vertical_m > 0.0) || !std::isfinite(tolerance_vertical_m)) return fail("tolerance_vertical_m must be > 0");
  if (gnuplot.empty()) return fail("gnuplot must name a program");
  return true;
}

void write_html_report(const fs::path& out_dir, Feedback& feedback) { write_html_report(out_dir, ReportOptions{}, feedback); }

struct ReportAhead::State {
  fs::path out_dir;
  Gnuplot gp;
  std::future<OutputFolder> tables;  // the folder as read once its tables were written
  std::optional<CloudViews> views;
  std::promise<void> deviations;     // diagnostics/deviations.csv written, or none to come
  bool deviations_said = false;
};

ReportAhead::ReportAhead(fs::path out_dir, const ReportOptions& options) : ReportAhead(options) {
  read_tables(std::move(out_dir));
}

ReportAhead::ReportAhead(const ReportOptions& options)
    : state_(std::make_unique<State>(State{{}, Gnuplot(options.gnuplot), {}, {}, {}, false})) {
  state_->gp.start_ahead();
}

void ReportAhead::read_tables(fs::path out_dir, bool deviations_to_come) {
  // Only the reading, one table after the other, so that it takes one core at most:
  // drawing the plots here too, beside the point stage, took the processor from it and
  // made the whole run slower on two cores (docs/report.md#plots).
  state_->out_dir = std::move(out_dir);
  if (!deviations_to_come) deviations_written();
  state_->tables = std::async(std::launch::async, [dir = state_->out_dir, written = state_->deviations.get_future()] {
    return read_output_tables(dir, 20000, true, [&] { written.wait(); });
  });
}

void ReportAhead::deviations_written() {
  if (state_->deviations_said) return;
  state_->deviations_said = true;
  state_->deviations.set_value();
}

ReportAhead::~ReportAhead() {
  if (state_ && state_->tables.valid()) {
    deviations_written();
    state_->tables.wait();
  }
}

void ReportAhead::set_cloud_views(CloudViews views) { state_->views = std::move(views); }

ReportStats write_html_report(const fs::path& out_dir, const ReportOptions& options, Feedback& feedback, ReportAhead* ahead) {
  const auto start = std::chrono::steady_clock::now();
  std::string why;
  if (!options.validate(&why)) throw std::invalid_argument("ReportOptions: " + why);
  ReportStats stats;
  stats.html = out_dir / "report.html";

  // Three things at once, as they do not depend on each other: gnuplot's check that
  // it runs (a process start, in the background from its constructor), the views of
  // the cloud the point stage stored (one JSON file of rasters), and the CSV files.
  // With the work done ahead, the check has run, the views are in memory and the
  // tables are read.
  std::optional<Gnuplot> own_gnuplot;
  if (!ahead) own_gnuplot.emplace(options.gnuplot);
  const Gnuplot& gp = ahead ? ahead->state_->gp : *own_gnuplot;
  std::optional<OutputFolder> read_ahead;
  if (ahead && ahead->state_->tables.valid()) {
    ahead->deviations_written();  // the folder is complete
    read_ahead = ahead->state_->tables.get();
  }
  const bool views_ahead = ahead && ahead->state_->views.has_value();
  const std::filesystem::path stored_views = out_dir / "diagnostics" / "cloud_views.json";
  std::future<StoredViews> stored_views_read;
  if (options.read_cloud && !views_ahead) stored_views_read = std::async(std::launch::async, read_stored_views, stored_views);
  const OutputFolder f = read_output_folder(out_dir, 20000, read_ahead ? &*read_ahead : nullptr);
  for (const auto& p : f.problems) feedback.info("report: " + p);

  const Verdict verdict = make_verdict(f, options);
  stats.verdict = verdict.word;
  const CheckFigures checks = check_figures(f);

  // The cloud: the views the point stage gathered (diagnostics/cloud_views.json), else
  // one streaming pass over the tiles.
  CloudViews cloud;
  StoredViews stored;
  if (stored_views_read.valid()) stored = stored_views_read.get();
  if (views_ahead) {
    stored.present = true;
    stored.views = std::move(*ahead->state_->views);
    ahead->state_->views.reset();
  }
  if (options.read_cloud && !f.tiles.empty()) {
    bool have_stored = false;
    if (stored.present) {
      try {
        if (!stored.error.empty()) throw std::runtime_error(stored.error);
        cloud = std::move(stored.views);
        // Only for these tiles: the point counts in their headers must add up.
        std::uint64_t in_tiles = 0;
        for (const auto& tile : f.tiles) in_tiles += LasReader(tile).header().point_count;
        have_stored = in_tiles == cloud.points_read && cloud.tiles_read == f.tiles.size();
        if (!have_stored) feedback.info("report: diagnostics/cloud_views.json does not match cloud/; reading the tiles");
      } catch (const std::exception& e) {
        feedback.info(fmt::format("report: {}; reading the tiles", e.what()));
      }
      cloud.seconds = stored.seconds;
    }
    if (!have_stored) {
      const CloudViewRequest req = plan_cloud_views(track_line(f.trajectory), f.targets);
      try {
        cloud = build_cloud_views(f.tiles, req, feedback);
      } catch (const std::exception& e) {
        cloud = CloudViews{};
        cloud.notes.push_back(e.what());
      }
    }
    stats.cloud_seconds = cloud.seconds;
    stats.cloud_points = cloud.points_read;
  }

  if (!gp.available()) feedback.warn("report: gnuplot not found, report.html is written without plots (install gnuplot-nox)");

  Page page(gp, stats);
  std::string& h = page.html;
  const fs::path shown_dir = options.shown_out_dir.empty() ? out_dir : options.shown_out_dir;
  const std::string name = jstr(f.report, {"survey", "name"}).empty() ? shown_dir.filename().string() : jstr(f.report, {"survey", "name"});
  h += "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n"
       "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n";
  h += fmt::format("<title>TMLS survey report: {}</title>\n", html_escape(name));
  h += kErrorHook;
  h += fmt::format("<style>{}</style>\n</head><body><main>\n", kCss);
  h += fmt::format("<h1>Survey report: {}</h1>\n", html_escape(name));
  h += fmt::format("<p class=\"sub\">Output folder <code>{}</code> &middot; TMLS {}</p>\n", html_escape(shown_dir.string()),
                   html_escape(jstr(f.report, {"tmls_version"}).empty() ? "0.1.0" : jstr(f.report, {"tmls_version"})));
  if (!f.problems.empty()) {
    h += "<div class=\"notice\"><b>Incomplete output folder.</b> The page shows what is there; missing:<ul>";
    for (const auto& p : f.problems) h += "<li>" + html_escape(p) + "</li>";
    h += "</ul></div>\n";
  }

  h += "<h2>1. Summary</h2>\n";
  summary_section(h, f, verdict, checks);

  // The cloud's figures (their images encoded) are built beside the trajectory's.
  struct CloudFigures {
    FigureScript overview, zoom;
    std::vector<FigureScript> sections;
  };
  std::future<CloudFigures> cloud_figures;
  if (options.read_cloud && !f.tiles.empty() && cloud.available) {
    cloud_figures = std::async(std::launch::async, [&cloud] {
      CloudFigures c;
      c.overview = unrolled_figure(cloud.overview, cloud.marks, "whole survey", 1160, 400);
      if (!cloud.zoom.empty()) {
        c.zoom = unrolled_figure(cloud.zoom, cloud.marks,
                                 fmt::format("{} to {}", format_chainage(cloud.zoom.x0, 1),
                                             format_chainage(cloud.zoom.x0 + cloud.zoom.width * cloud.zoom.dx, 1)),
                                 1160, 400);
      }
      for (const auto& section : cloud.sections) c.sections.push_back(section_figure(section));
      return c;
    });
  }
  const TrajectoryFigures figures = trajectory_figures(f);
  h += "<h2>2. Plan view</h2>\n";
  page.figure(figures.plan,
              "Track centre after correction (solid) and by dead reckoning before correction (dashed), with the targets at their surveyed "
              "positions: control used (&#9650; blue), check (&#9679; green), rejected control (&times; red), not found (&#9675; grey).");

  const bool against_reference = figures.against_reference;
  h += against_reference ? "<h2>3. Trajectory deviation from the reference (as Fig. 21)</h2>\n"
                         : "<h2>3. Trajectory correction and target residuals (no reference trajectory)</h2>\n";
  page.figure(figures.deviation, against_reference
                       ? "Lateral (+ left) and vertical (+ up) deviation of the trajectory from the independent reference, before "
                         "correction (dead reckoning, grey) and after; the bottom panel repeats the corrected trajectory in mm."
                       : "Top: how far the estimator moved the dead-reckoning trajectory (lateral + left, vertical + up). Bottom: "
                         "target centres found in the cloud minus surveyed, lateral and vertical, in mm; check targets are the "
                         "independent proof.");
  if (against_reference) deviation_table(h, f);

  h += "<h2>4. Control and check targets (as Table 5)</h2>\n";
  target_table(h, f);
  adjustment_section(h, f.report);

  h += "<h2>5. Roll: IMU against inclinometer (as Fig. 15)</h2>\n";
  page.figure(figures.roll, "The inclinometer is accurate only while the trolley stands still (shaded spans); the IMU roll is "
                              "corrected there and the difference spread over the run (Han 2022 eq. 32).");
  h += "<h2>6. Attitude before and after smoothing (as Fig. 16)</h2>\n";
  page.figure(figures.smoothing, "A few seconds of motion at full rate: the recursive average removes the high-frequency "
                                   "jitter without shifting the attitude.");
  h += "<h2>7. Estimated error states</h2>\n";
  page.figure(figures.error_states, "Smoothed error states (unit in each name) with their &plusmn;1&sigma; band. A band that "
                                      "narrows at each control target, and estimates that stay inside plausible sensor "
                                      "specifications, show a healthy adjustment.");

  h += "<h2>8. Point cloud</h2>\n";
  if (!options.read_cloud) {
    h += "<p class=\"notice\">Cloud views switched off.</p>\n";
  } else if (f.tiles.empty()) {
    h += "<p class=\"notice\">No LAS tiles in cloud/: no cross-sections or lining image.</p>\n";
  } else {
    for (const auto& n : cloud.notes) h += "<p class=\"notice\">" + html_escape(n) + "</p>\n";
    if (cloud.available) {
      h += "<h3>Unrolled lining, mean intensity</h3>\n";
      const CloudFigures c = cloud_figures.get();
      page.figure(c.overview,
                  "Chainage across, angle round the tunnel up (crown in the middle, looking up-chainage). Circles: targets "
                  "as found in the cloud. Blue-grey: no return.");
      if (!cloud.zoom.empty()) {
        page.figure(c.zoom,
                    "Zoom at 2 cm across, around a check target: ring joints are the dark marks repeated across the lining at the ring length "
                    "(each profile crosses a joint over a short arc, so a sparse scan shows them as dashes), targets are the bright discs.");
      }
      h += "<h3>Cross-sections</h3>\n";
      if (cloud.sections.empty()) h += "<p class=\"notice\">No points near the chosen chainages.</p>\n";
      for (std::size_t k = 0; k < cloud.sections.size(); ++k) {
        const CrossSection& s = cloud.sections[k];
        page.figure(c.sections[k], fmt::format("{}: slice {:.0f} mm thick, brightest return per cell.", format_chainage(s.chainage_m), s.thickness_m * 1000.0), "small");
      }
      h += fmt::format("<p class=\"note\">{} {} points from {} tile(s){}{}; chainage {}.</p>\n",
                       cloud.gathered_in_stream ? "Gathered while the point stage wrote" : "Read",
                       thousands(static_cast<double>(cloud.points_read)), cloud.tiles_read,
                       cloud.gathered_in_stream ? "" : fmt::format(" in {:.1f} s", cloud.seconds),
                       cloud.points_used < cloud.points_read ? fmt::format(", {} used", thousands(static_cast<double>(cloud.points_used))) : "",
                       cloud.chainage_from_tiles ? "from the tiles' chainage field" : "from the trajectory at each point's time");
    }
  }

  page.render();
  h += "<h2>9. Processing time</h2>\n";
  const double before_stage_table = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  stage_table(h, f, before_stage_table);

  // OUT/sections, when `tmls sections` has been run (docs/report.md#tunnel-sections).
  FigureCounter section_figures;
  const std::string sections_html = sections_report_html(out_dir, gp, section_figures);
  if (!sections_html.empty()) {
    h += "<h2>10. Tunnel sections: convergence, design deviation, clearance</h2>\n" + sections_html;
    stats.figures += section_figures.drawn;
    stats.figures_missing += section_figures.missing;
  }

  const json& warnings = jat(f.report, {"warnings"});
  if (warnings.is_array() && !warnings.empty()) {
    h += "<h2>Warnings</h2>\n<ul>";
    for (const auto& w : warnings) h += "<li>" + html_escape(w.is_string() ? w.get<std::string>() : w.dump()) + "</li>";
    h += "</ul>\n";
  }
  h += fmt::format("<footer>Written by tmls from the files of this output folder (report.json is the machine-readable twin). "
                   "Plots: {}. How to read this page: docs/report.md. Report generated in {:.1f} s.</footer>\n",
                   gp.available() ? html_escape(gp.version()) : "none (gnuplot not installed)", before_stage_table);
  h += "</main></body></html>\n";
  page.render();  // plots added after section 9, if any

  write_file_atomically(stats.html, h);
  stats.bytes = h.size();
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return stats;
}

}  // namespace tmls::report

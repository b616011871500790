#include "tmls/report/adjustment_section.hpp"

#include <fmt/format.h>

#include <cmath>
#include <limits>

#include "tmls/core/chainage.hpp"
#include "tmls/core/numbers.hpp"
#include "tmls/report/html_page.hpp"

namespace tmls::report {
namespace {

using nlohmann::json;

double num(const json& j, const char* key) {
  if (!j.is_object() || !j.contains(key) || !j[key].is_number()) return kNaN;
  return j[key].get<double>();
}
bool flag(const json& j, const char* key) { return j.is_object() && j.contains(key) && j[key].is_boolean() && j[key].get<bool>(); }
std::string text(const json& j, const char* key) {
  return j.is_object() && j.contains(key) && j[key].is_string() ? j[key].get<std::string>() : std::string();
}

std::string fixed(double v, int decimals) { return number_or_dash(v, decimals); }

std::string chainage_text(double c) { return std::isfinite(c) ? format_chainage(c) : "&ndash;"; }

// One calibration row: the value in display units (scale), declared, estimated, sigma.
void quantity_row(std::string& h, const json& q, const char* name, const char* unit, double scale, int decimals) {
  if (!q.is_object()) return;
  const bool estimated = flag(q, "estimated");
  const double declared = num(q, "declared"), value = num(q, "value"), sigma = num(q, "sigma");
  const bool significant = flag(q, "significant");
  h += fmt::format("<tr class=\"{}\"><td class=\"l\">{} ({})</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td class=\"l\">{}</td></tr>\n",
                   significant ? "rejected" : "", name, unit, fixed(declared * scale, decimals),
                   estimated ? fixed(value * scale, decimals) : "&ndash;", estimated ? fixed(sigma * scale, decimals) : "&ndash;",
                   estimated ? fixed((value - declared) * scale, decimals) : "&ndash;",
                   !estimated ? "not observable on this survey (the declared value is used)"
                   : significant ? "differs from the declared value by more than 3&sigma;: check it"
                                 : "agrees with the declared value");
}

}  // namespace

AdjustmentVerdict adjustment_verdict(const json& report, const std::vector<std::string>& rejected) {
  AdjustmentVerdict v;
  const json adjustment = report.is_object() && report.contains("adjustment") ? report["adjustment"] : json();
  std::vector<std::string> bad;
  if (adjustment.is_object() && adjustment.contains("findings") && adjustment["findings"].is_array()) {
    for (const json& f : adjustment["findings"]) {
      if (flag(f, "bad") && !text(f, "words").empty()) bad.push_back(text(f, "words"));
    }
  }
  if (rejected.size() > 1) {
    std::string ids;
    for (const std::string& id : rejected) ids += (ids.empty() ? "" : ", ") + id;
    // The cause in words is the adjustment's own finding (nav::assess_adjustment reads
    // the residual pattern of all controls); the page does not infer one of its own.
    const std::string cause = bad.empty() ? std::string() : bad.front();
    v.not_good = true;
    v.line = fmt::format("{} controls rejected at once ({}): that points to a model error, not {} gross errors; ", rejected.size(),
                         html_escape(ids), rejected.size());
    v.line += cause.empty() ? "the residuals do not tell its cause: check [calibration] odometer_lever_arm_m, the odometer scale "
                              "and the INS heading"
                            : "likely cause: " + html_escape(cause);
    for (std::size_t i = bad.empty() ? 0 : 1; i < bad.size(); ++i) v.remarks.push_back(html_escape(bad[i]));
  } else if (!bad.empty()) {
    v.not_good = true;
    v.line = "the adjustment does not fit its controls: " + html_escape(bad.front());
    for (std::size_t i = 1; i < bad.size(); ++i) v.remarks.push_back(html_escape(bad[i]));
  }
  // Sections that rest on controls the others cannot check: not wrong, but unproven
  // by the adjustment (docs/estimator.md section 10, "Minimal detectable bias").
  if (adjustment.is_object() && adjustment.contains("findings") && adjustment["findings"].is_array()) {
    for (const json& f : adjustment["findings"]) {
      if (text(f, "cause") == "unchecked_controls" && !text(f, "words").empty()) v.remarks.push_back(html_escape(text(f, "words")));
    }
  }
  if (flag(adjustment, "sigmas_scaled")) {
    v.remarks.push_back(fmt::format("the sigmas in trajectory.csv are scaled by &radic;s<sub>0</sub>&sup2; = {} (the a-posteriori "
                                    "variance factor {} over {} degrees of freedom)",
                                    fixed(num(adjustment, "sigma_scale"), 2), fixed(num(adjustment, "variance_factor"), 2),
                                    fixed(num(adjustment, "degrees_of_freedom"), 0)));
  }
  return v;
}

void adjustment_section(std::string& h, const json& report) {
  h += "<h3 id=\"adjustment\">Adjustment statistics</h3>\n";
  const json adjustment = report.is_object() && report.contains("adjustment") ? report["adjustment"] : json();
  if (!adjustment.is_object()) {
    h += "<p class=\"notice\">report.json holds no adjustment statistics.</p>\n";
    return;
  }
  if (!flag(adjustment, "available")) {
    h += "<p class=\"notice\">No adjustment statistics: with fewer than two controls there is no redundancy to check the model "
         "against.</p>\n";
  } else {
    const double s02 = num(adjustment, "variance_factor"), lo = num(adjustment, "variance_factor_lower"),
                 hi = num(adjustment, "variance_factor_upper"), p = num(adjustment, "probability");
    const bool inside = flag(adjustment, "variance_factor_in_bounds");
    h += fmt::format("<p>A-posteriori variance factor s<sub>0</sub>&sup2; = <b>{}</b> with {} degrees of freedom; its {} % "
                     "chi-square bound is [{}, {}]: <b>{}</b>. ",
                     fixed(s02, 2), fixed(num(adjustment, "degrees_of_freedom"), 0), fixed(std::isfinite(p) ? 100.0 * p : kNaN, 0),
                     fixed(lo, 2), fixed(hi, 2),
                     inside ? "inside, the model and the a-priori sigmas agree with the controls"
                            : s02 > hi ? "above, the controls disagree with the model more than its sigmas allow"
                                       : "below, the a-priori sigmas are pessimistic");
    h += flag(adjustment, "sigmas_scaled")
             ? fmt::format("The sigmas in trajectory.csv are <b>scaled</b> by &radic;s<sub>0</sub>&sup2; = {}.</p>\n",
                           fixed(num(adjustment, "sigma_scale"), 2))
             : std::string("The sigmas in trajectory.csv are the a-priori ones (not scaled by the variance factor).</p>\n");
  }

  const json& controls = adjustment.contains("controls") ? adjustment["controls"] : json();
  if (controls.is_array() && !controls.empty()) {
    h += "<table><tr><th class=\"l\">control</th><th>chainage</th><th>along-track (mm)</th><th>lateral (mm)</th>"
         "<th>vertical (mm)</th><th>normalised residual</th><th>MDB along-track (mm)</th><th>MDB lateral (mm)</th>"
         "<th>MDB vertical (mm)</th><th class=\"l\">status</th></tr>\n";
    for (const json& c : controls) {
      const double n = num(c, "normalised");
      const bool rejected = flag(c, "rejected");
      // A control without the key (older report.json) counts as checked.
      const bool unchecked = c.is_object() && c.contains("checked") && !flag(c, "checked");
      h += fmt::format("<tr class=\"{}\"><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>"
                       "<td>{}</td><td>{}</td><td class=\"l\">{}</td></tr>\n",
                       rejected ? "rejected" : "", html_escape(text(c, "id")), chainage_text(num(c, "chainage_m")), mm(num(c, "along_m")),
                       mm(num(c, "lateral_m")), mm(num(c, "vertical_m")), fixed(n, 2), mm(num(c, "mdb_along_m")),
                       mm(num(c, "mdb_lateral_m")), mm(num(c, "mdb_vertical_m")),
                       rejected ? "rejected"
                       : std::isfinite(n) && n > 3.0 ? "used, large"
                       : unchecked                   ? "used, unchecked"
                                                     : "used");
    }
    h += fmt::format("</table>\n<p class=\"note\">Residual = surveyed &minus; predicted by the adjustment without that control, in "
                     "the track frame (lateral + left); normalised = &radic;(&chi;&sup2; / rows) with its covariance: about 1 is "
                     "typical, above 3 is suspect. MDB = minimal detectable bias: the smallest error of that control's "
                     "coordinates that its test finds with {} % probability; unchecked = an MDB above {} mm, an error of that "
                     "control up to its MDB would go unnoticed.</p>\n",
                     fixed(100.0 * num(adjustment, "detection_power"), 0), mm(num(adjustment, "mdb_limit_m")));
  }

  const json& cal = adjustment.contains("calibration") ? adjustment["calibration"] : json();
  if (cal.is_object() && !cal.empty()) {
    h += "<table><tr><th class=\"l\">calibration from the data</th><th>declared</th><th>estimated</th><th>&sigma;</th>"
         "<th>estimated &minus; declared</th><th class=\"l\"></th></tr>\n";
    quantity_row(h, cal.value("odometer_lever_arm_y_m", json()), "odometer lever arm y", "mm", 1000.0, 1);
    quantity_row(h, cal.value("odometer_time_offset_s", json()), "odometer time offset", "ms", 1000.0, 1);
    quantity_row(h, cal.value("scanner_time_offset_s", json()), "scanner time offset", "ms", 1000.0, 1);
    quantity_row(h, cal.value("crab_per_curvature_m", json()), "trolley crab per curvature", "mm", 1000.0, 0);
    quantity_row(h, cal.value("inclinometer_zero_pitch_deg", json()), "inclinometer zero, pitch", "deg", 1.0, 4);
    h += "</table>\n";
  }

  const json& steps = adjustment.contains("steps") ? adjustment["steps"] : json();
  if (steps.is_array() && !steps.empty()) {
    h += "<table><tr><th class=\"l\">step found in the data</th><th>time (s)</th><th>chainage</th><th>size</th><th>&sigma;</th></tr>\n";
    for (const json& s : steps) {
      const std::string kind = text(s, "kind");
      const bool slip = kind == "wheel_slip" || kind == "odometer_slip";
      h += fmt::format("<tr><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
                       kind == "wheel_slip"      ? "wheel slip (along-track)"
                       : kind == "odometer_slip" ? "wheel slip (in the odometer)"
                                                 : "INS heading step", fixed(num(s, "time_s"), 2), chainage_text(num(s, "chainage_m")),
                       slip ? mm(num(s, "size_m")) + " mm" : fixed(num(s, "size_deg"), 4) + "&deg;",
                       slip ? mm(num(s, "sigma_m")) + " mm" : fixed(num(s, "sigma_deg"), 4) + "&deg;");
    }
    h += "</table>\n";
  }

  const json& findings = adjustment.contains("findings") ? adjustment["findings"] : json();
  if (findings.is_array() && !findings.empty()) {
    h += "<ul class=\"findings\">";
    for (const json& f : findings) {
      h += fmt::format("<li class=\"{}\"><b>{}</b>: {}</li>", flag(f, "bad") ? "bad" : "ok", html_escape(text(f, "cause")),
                       html_escape(text(f, "words")));
    }
    h += "</ul>\n";
  }
}

}  // namespace tmls::report

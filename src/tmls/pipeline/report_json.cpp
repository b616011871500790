#include "tmls/pipeline/report_json.hpp"

#include <cmath>
#include <nlohmann/json.hpp>

#include "tmls/core/angles.hpp"
#include "tmls/io/atomic_file.hpp"

namespace tmls::pipeline {
namespace {

using nlohmann::json;

// SPEC 3: null where not known.
json number_or_null(double v, bool known = true) { return known && std::isfinite(v) ? json(v) : json(nullptr); }

json stats_json(const nav::DeviationStats& s, bool known) {
  return {{"lateral_mean_abs_m", number_or_null(s.lateral.mean_abs, known)},
          {"lateral_max_abs_m", number_or_null(s.lateral.max_abs, known)},
          {"lateral_rms_m", number_or_null(s.lateral.rms, known)},
          {"vertical_mean_abs_m", number_or_null(s.vertical.mean_abs, known)},
          {"vertical_max_abs_m", number_or_null(s.vertical.max_abs, known)},
          {"vertical_rms_m", number_or_null(s.vertical.rms, known)},
          {"along_mean_abs_m", number_or_null(s.along.mean_abs, known)},
          {"along_max_abs_m", number_or_null(s.along.max_abs, known)},
          {"count", s.count}};
}

json trajectory_json(const Evaluation& e) {
  const bool known = !e.after.empty();
  json j = stats_json(e.after_stats, known);
  j["reference"] = known;
  j["before"] = stats_json(e.before_stats, known && !e.before.empty());
  json table = json::array();
  for (const nav::EvaluationRow& r : e.table) {
    json row = {{"chainage_m", r.chainage_m}, {"time_s", r.time_s}, {"lateral_m", r.lateral_m},
                {"vertical_m", r.vertical_m}, {"along_m", r.along_m}};
    // The dead reckoning at the same epoch.
    const bool before = e.has_before && !e.before.empty();
    row["lateral_before_m"] = before ? json(r.lateral_before_m) : json(nullptr);
    row["vertical_before_m"] = before ? json(r.vertical_before_m) : json(nullptr);
    row["along_before_m"] = before ? json(r.along_before_m) : json(nullptr);
    table.push_back(row);
  }
  j["table"] = table;
  return j;
}

json targets_json(const TargetTable& t, const nav::SolverResult& nav, const scan::ExtractionResult& ex) {
  json used = json::array(), rejected = json::array(), list = json::array();
  for (const std::string& id : nav.used_controls) used.push_back(id);
  for (const nav::RejectedControl& r : nav.rejected_controls) rejected.push_back({{"id", r.id}, {"reason", r.reason}});
  for (const TargetRow& r : t.rows) {
    const Vec3 d = r.delta_nav();
    json row = {{"id", r.id},
                {"role", to_string(r.role)},
                {"status", r.status},
                {"surveyed_east_m", r.surveyed_nav.x()},
                {"surveyed_north_m", r.surveyed_nav.y()},
                {"surveyed_height_m", r.surveyed_nav.z()},
                {"time_s", number_or_null(r.time_s, r.found)},
                {"east_m", number_or_null(r.found_nav.x(), r.found)},
                {"north_m", number_or_null(r.found_nav.y(), r.found)},
                {"height_m", number_or_null(r.found_nav.z(), r.found)},
                {"d_east_m", number_or_null(d.x(), r.found)},
                {"d_north_m", number_or_null(d.y(), r.found)},
                {"d_height_m", number_or_null(d.z(), r.found)},
                {"d_horizontal_m", number_or_null(std::hypot(d.x(), d.y()), r.found)},
                {"observations", r.observations},
                {"points", r.points},
                {"fit_residual_m", number_or_null(r.fit_residual_m, r.fit_residual_m >= 0.0)}};
    if (!r.reason.empty()) row["reason"] = r.reason;
    list.push_back(row);
  }
  const bool checks = t.checks_found > 0;
  return {{"control",
           {{"used", used},
            {"rejected", rejected},
            {"horizontal_mean_m", number_or_null(t.control_horizontal_mean_m, t.control_horizontal_mean_m >= 0)},
            {"vertical_mean_m", number_or_null(t.control_vertical_mean_m, t.control_vertical_mean_m >= 0)}}},
          {"check",
           {{"horizontal_mean_m", number_or_null(t.check_horizontal_mean_m, checks)},
            {"vertical_mean_m", number_or_null(t.check_vertical_mean_m, checks)},
            {"horizontal_max_m", number_or_null(t.check_horizontal_max_m, checks)},
            {"vertical_max_m", number_or_null(t.check_vertical_max_m, checks)},
            {"found", t.checks_found},
            {"total", t.checks_total}}},
          {"list", list},
          {"unmatched_clusters", ex.unmatched.size()},
          {"extraction",
           {{"scan_points", ex.scan_points}, {"points_read", ex.points_read}, {"windows", ex.windows}}}};
}


// unit: the factor from the quantity's SI unit to the one in its name (degrees for an angle).
json estimated_json(const nav::EstimatedQuantity& q, double unit = 1.0) {
  return {{"estimated", q.estimated},
          {"declared", number_or_null(q.declared * unit)},
          {"value", number_or_null(q.value * unit)},
          {"sigma", number_or_null(q.sigma * unit, q.estimated)},
          {"significant", q.significant()}};
}

// docs/formats.md "report.json: adjustment"; docs/estimator.md section 10.
json adjustment_json(const nav::AdjustmentStatistics& st) {
  const bool a = st.available;
  const double dof = st.degrees_of_freedom > 0 ? static_cast<double>(st.degrees_of_freedom) : 0.0;
  json controls = json::array();
  for (const nav::ControlResidual& c : st.controls) {
    controls.push_back({{"id", c.id},
                        {"time_s", number_or_null(c.time_s)},
                        {"chainage_m", number_or_null(c.chainage_m)},
                        {"distance_m", number_or_null(c.distance_m)},
                        {"heading_change_rad", number_or_null(c.heading_change_rad)},
                        {"east_m", number_or_null(c.residual_nav.x())},
                        {"north_m", number_or_null(c.residual_nav.y())},
                        {"height_m", number_or_null(c.residual_nav.z())},
                        {"along_m", number_or_null(c.along_m)},
                        {"lateral_m", number_or_null(c.lateral_m)},
                        {"vertical_m", number_or_null(c.vertical_m)},
                        {"normalised", number_or_null(c.normalised)},
                        {"chi_square", number_or_null(c.chi_square)},
                        {"dof", c.dof},
                        {"rejected", c.rejected},
                        {"mdb_lateral_m", number_or_null(c.mdb_lateral_m, c.dof > 0)},
                        {"mdb_vertical_m", number_or_null(c.mdb_vertical_m, c.dof > 0)},
                        {"mdb_along_m", number_or_null(c.mdb_along_m, c.dof > 0)},
                        {"checked", c.checked}});
  }
  json unchecked = json::array();
  for (const nav::UncheckedSection& u : st.unchecked) {
    unchecked.push_back({{"at", u.at_start ? "start" : "end"},
                         {"checked_control", u.checked_control.empty() ? json(nullptr) : json(u.checked_control)},
                         {"chainage_m", number_or_null(u.chainage_m, !u.checked_control.empty())},
                         {"controls", u.controls}});
  }
  json steps = json::array();
  for (const nav::DetectedStep& s : st.steps) {
    const bool between = s.kind == nav::DetectedStep::Kind::WheelSlip;
    const bool slip = between || s.kind == nav::DetectedStep::Kind::OdometerSlip;
    json j = {{"kind", between ? "wheel_slip" : slip ? "odometer_slip" : "heading_step"},
              {"time_s", number_or_null(s.time_s)},
              {"chainage_m", number_or_null(s.chainage_m)}};
    if (slip) {
      if (between) j["from_chainage_m"] = number_or_null(s.from_chainage_m);
      j["size_m"] = number_or_null(s.size);
      j["sigma_m"] = number_or_null(s.sigma);
    } else {
      j["size_deg"] = number_or_null(rad_to_deg(s.size));
      j["sigma_deg"] = number_or_null(rad_to_deg(s.sigma));
    }
    steps.push_back(j);
  }
  json findings = json::array();
  for (const nav::Finding& f : st.findings)
    findings.push_back({{"cause", nav::to_string(f.cause)}, {"bad", f.bad}, {"words", f.words}});
  return {{"available", a},
          {"variance_factor", number_or_null(st.variance_factor, a)},
          {"degrees_of_freedom", st.degrees_of_freedom},
          {"probability", st.probability},
          {"chi_square_lower", number_or_null(st.chi_square_lower, a)},
          {"chi_square_upper", number_or_null(st.chi_square_upper, a)},
          {"variance_factor_lower", number_or_null(dof > 0 ? st.chi_square_lower / dof : 0.0, a && dof > 0)},
          {"variance_factor_upper", number_or_null(dof > 0 ? st.chi_square_upper / dof : 0.0, a && dof > 0)},
          {"variance_factor_in_bounds", st.variance_factor_in_bounds},
          {"sigmas_scaled", st.sigmas_scaled},
          {"sigma_scale", st.sigma_scale},
          {"controls", controls},
          {"detection_power", st.detection_power},
          {"mdb_limit_m", st.mdb_limit_m},
          {"unchecked", unchecked},
          {"calibration",
           {{"odometer_lever_arm_y_m", estimated_json(st.odometer_lever_arm_y_m)},
            {"odometer_time_offset_s", estimated_json(st.odometer_time_offset_s)},
            {"scanner_time_offset_s", estimated_json(st.scanner_time_offset_s)},
            {"crab_per_curvature_m", estimated_json(st.crab_per_curvature_m)},
            {"inclinometer_zero_pitch_deg", estimated_json(st.inclinometer_zero_pitch_rad, 180.0 / kPi)}}},
          {"steps", steps},
          {"findings", findings},
          {"good", st.good()}};
}

}  // namespace

void write_report_json(const std::filesystem::path& path, const ReportInputs& in, const ProcessOptions& options) {
  const TrajectoryEnds& tr = in.trajectory;
  const bool empty = tr.size == 0;
  json j;
  j["tmls_version"] = "0.1.0";
  j["survey"] = {{"name", in.config.survey.name},
                 {"folder", in.config.folder.string()},
                 {"crs", in.config.survey.crs},
                 {"crs_name", in.config.survey.crs_name},
                 {"grid_convergence_deg", rad_to_deg(in.config.survey.grid_convergence_rad)},
                 {"grid_scale_factor", in.config.survey.grid_scale_factor},
                 {"length_m", in.summary.length_m},
                 {"duration_s", in.summary.duration_s},
                 {"start_time_s", empty ? json(nullptr) : json(tr.first.time_s)},
                 {"end_time_s", empty ? json(nullptr) : json(tr.last.time_s)},
                 {"start_chainage_m", !empty && tr.layout.chainage ? json(tr.first.chainage_m) : json(nullptr)},
                 {"end_chainage_m", !empty && tr.layout.chainage ? json(tr.last.chainage_m) : json(nullptr)},
                 {"epochs", tr.size}};
  j["method"] = options.solver.method == nav::Method::Paper ? "paper" : "default";
  j["iterations"] = in.nav.iterations;
  j["trajectory"] = trajectory_json(in.evaluation);
  j["targets"] = targets_json(in.targets, in.nav, in.extraction);
  j["adjustment"] = adjustment_json(in.nav.statistics);
  json filtered = json::object();
  for (const auto& [reason, n] : in.cloud.filtered) filtered[reason] = n;
  j["points"] = {{"in", in.cloud.points_in}, {"out", in.cloud.points_out}, {"filtered", filtered}};
  json tiles = json::array();
  for (const auto& t : in.cloud.tiles) tiles.push_back({{"file", "cloud/" + t.filename().string()}});
  j["tiles"] = tiles;
  json stages = json::array();
  for (const StageTiming& s : in.summary.stages) {
    stages.push_back({{"name", s.name}, {"seconds", s.seconds}, {"items_per_s", number_or_null(s.items_per_s, s.items_per_s > 0)},
                      {"cpu_seconds", s.cpu_seconds}});
  }
  j["stages"] = stages;
  j["warnings"] = in.summary.warnings;
  write_file_atomically(path, j.dump(2) + "\n");
}

}  // namespace tmls::pipeline

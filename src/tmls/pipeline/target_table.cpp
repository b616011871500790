#include "tmls/pipeline/target_table.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "tmls/core/pose_cursor.hpp"
#include "tmls/io/atomic_file.hpp"
#include "tmls/scan/cloud.hpp"

namespace tmls::pipeline {

std::vector<TargetObservation> control_observations(const std::vector<Target>& targets,
                                                    const std::vector<TargetObservation>& observations) {
  std::set<std::string> controls;
  for (const Target& t : targets) {
    if (t.role == TargetRole::Control) controls.insert(t.id);
  }
  std::vector<TargetObservation> out;
  for (const TargetObservation& o : observations) {
    if (controls.count(o.id)) out.push_back(o);
  }
  return out;
}

TargetTable build_target_table(const SurveyConfig& config, const SurveyData& data,
                               const std::vector<TargetObservation>& observations,
                               const scan::ExtractionResult& extraction,
                               const nav::SolverResult& nav_result, TrajectorySource& trajectory) {
  std::map<std::string, std::vector<const TargetObservation*>> by_id;
  for (const TargetObservation& o : observations) by_id[o.id].push_back(&o);
  std::map<std::string, const scan::ExtractedTarget*> fits;
  for (const scan::ExtractedTarget& f : extraction.found) fits[f.id] = &f;
  std::set<std::string> used(nav_result.used_controls.begin(), nav_result.used_controls.end());
  std::map<std::string, std::string> rejected;
  for (const nav::RejectedControl& r : nav_result.rejected_controls) rejected[r.id] = r.reason;

  // The trajectory's poses at every observation, from one pass over it, in the order
  // of the loop below.
  std::vector<double> pose_times;
  for (const Target& target : data.targets)
    if (auto it = by_id.find(target.id); it != by_id.end())
      for (const TargetObservation* o : it->second) pose_times.push_back(o->time_s + config.calibration.scanner_time_offset_s);
  const std::vector<Pose> poses = trajectory.size() > 0 ? poses_at(trajectory, pose_times) : std::vector<Pose>{};
  std::size_t next_pose = 0;

  TargetTable table;
  double ch_sum = 0, cv_sum = 0, uh_sum = 0, uv_sum = 0;
  int n_used = 0;
  for (const Target& target : data.targets) {
    TargetRow row;
    row.id = target.id;
    row.role = target.role;
    row.surveyed_nav = target.position_nav;
    auto it = by_id.find(target.id);
    if (it != by_id.end() && !it->second.empty()) {
      // Several crossings of one target (a survey out and back): their mean.
      Vec3 sum = Vec3::Zero();
      double t_sum = 0.0;
      for (const TargetObservation* o : it->second) {
        sum += scan::georeference_point(poses.at(next_pose++), config.calibration, o->position_scanner);
        t_sum += o->time_s + config.calibration.scanner_time_offset_s;
      }
      const double n = static_cast<double>(it->second.size());
      row.found = true;
      row.found_nav = sum / n;
      row.time_s = t_sum / n;
      row.observations = static_cast<int>(it->second.size());
    }
    if (auto f = fits.find(target.id); f != fits.end()) {
      row.points = f->second->points;
      row.fit_residual_m = f->second->fit_residual_m;
    }
    if (target.role == TargetRole::Check) {
      ++table.checks_total;
      row.status = row.found ? "check" : "not_found";
      if (row.found) {
        ++table.checks_found;
        const Vec3 d = row.delta_nav();
        const double h = std::hypot(d.x(), d.y()), v = std::fabs(d.z());
        ch_sum += h;
        cv_sum += v;
        table.check_horizontal_max_m = std::max(table.check_horizontal_max_m, h);
        table.check_vertical_max_m = std::max(table.check_vertical_max_m, v);
      }
    } else if (auto r = rejected.find(target.id); r != rejected.end()) {
      row.status = "rejected";
      row.reason = r->second;
    } else if (used.count(target.id) && row.found) {
      row.status = "used";
      const Vec3 d = row.delta_nav();
      uh_sum += std::hypot(d.x(), d.y());
      uv_sum += std::fabs(d.z());
      ++n_used;
    } else {
      row.status = "not_found";
      row.found = false;
    }
    table.rows.push_back(std::move(row));
  }
  if (table.checks_found > 0) {
    table.check_horizontal_mean_m = ch_sum / table.checks_found;
    table.check_vertical_mean_m = cv_sum / table.checks_found;
  }
  if (n_used > 0) {
    table.control_horizontal_mean_m = uh_sum / n_used;
    table.control_vertical_mean_m = uv_sum / n_used;
  }
  return table;
}

void write_targets_csv(const std::filesystem::path& path, const TargetTable& table) {
  std::string out = "id,role,status,time_s,east_m,north_m,height_m,d_east_m,d_north_m,d_height_m\n";
  for (const TargetRow& r : table.rows) {
    if (r.found) {
      const Vec3 d = r.delta_nav();
      out += fmt::format("{},{},{},{:.6f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f}\n", r.id, to_string(r.role),
                         r.status, r.time_s, r.found_nav.x(), r.found_nav.y(), r.found_nav.z(), d.x(), d.y(), d.z());
    } else {
      // SPEC 3: not_found rows leave the numbers empty.
      out += fmt::format("{},{},{},,,,,,,\n", r.id, to_string(r.role), r.status);
    }
  }
  write_file_atomically(path, out);
}

}  // namespace tmls::pipeline

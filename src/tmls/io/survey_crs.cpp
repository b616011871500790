#include "tmls/io/survey_crs.hpp"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>

#include "tmls/core/angles.hpp"
#include "tmls/core/error.hpp"
#include "tmls/io/crs.hpp"

namespace tmls {

void apply_survey_crs(SurveyConfig& config, Feedback& feedback) {
  SurveyInfo& s = config.survey;
  if (s.crs.empty()) return;
  const Crs crs = Crs::resolve(s.crs, config.toml_path.string());
  s.crs_name = crs.name();
  s.crs_wkt = crs.wkt1();

  // Without targets.csv (read_survey_data reports it missing) there is no survey area.
  std::error_code ec;
  if (config.files.targets.empty() || !std::filesystem::is_regular_file(config.files.targets, ec)) return;
  const std::vector<Target> targets = read_targets_csv(config.files.targets);
  if (targets.empty()) return;
  double east = 0.0, north = 0.0;
  for (const Target& t : targets) {
    east += t.position_nav.x();
    north += t.position_nav.y();
  }
  east /= static_cast<double>(targets.size());
  north /= static_cast<double>(targets.size());
  const GridFactors f = crs.factors_at(east, north);
  if (!std::isfinite(f.convergence_rad) || !std::isfinite(f.scale_factor) || !(f.scale_factor > 0.0)) {
    throw InputError(config.toml_path.string(), 0, "crs",
                     fmt::format("the targets' mean position ({:.3f}, {:.3f}) lies outside the CRS {}: are "
                                 "targets.csv's coordinates in it?",
                                 east, north, s.crs_name));
  }
  const double proj_deg = rad_to_deg(f.convergence_rad);
  if (!s.grid_convergence_given) {
    s.grid_convergence_rad = f.convergence_rad;
  } else if (std::fabs(rad_to_deg(s.grid_convergence_rad) - proj_deg) > kConvergenceToleranceDeg) {
    feedback.warn(fmt::format("grid_convergence_deg = {:.6f} in survey.toml, PROJ gives {:.6f} for {} at the "
                              "targets' mean position ({:.3f}, {:.3f}); the survey.toml value is used",
                              rad_to_deg(s.grid_convergence_rad), proj_deg, s.crs_name, east, north));
  }
  if (!s.grid_scale_factor_given) {
    s.grid_scale_factor = f.scale_factor;
  } else if (std::fabs(s.grid_scale_factor - f.scale_factor) > kScaleTolerance) {
    feedback.warn(fmt::format("grid_scale_factor = {:.9f} in survey.toml, PROJ gives {:.9f} (point scale of {}) "
                              "at the targets' mean position ({:.3f}, {:.3f}); the survey.toml value is used",
                              s.grid_scale_factor, f.scale_factor, s.crs_name, east, north));
  }
  feedback.info(fmt::format("crs: {}; grid convergence {:.6f} deg, scale factor {:.9f}{}", s.crs_name,
                            rad_to_deg(s.grid_convergence_rad), s.grid_scale_factor,
                            s.grid_convergence_given && s.grid_scale_factor_given ? " (from survey.toml)" : " (PROJ)"));
}

}  // namespace tmls

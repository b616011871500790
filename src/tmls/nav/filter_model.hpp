#pragma once
// The filters of the two methods over subsets of the error state (docs/estimator.md
// section 6): which states each carries, their priors, and the observation rows of a
// site for it (section 4).
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "tmls/io/survey.hpp"
#include "tmls/nav/error_model.hpp"
#include "tmls/nav/kalman.hpp"
#include "tmls/nav/observation_sites.hpp"
#include "tmls/nav/solver.hpp"

namespace tmls::nav {

// Prior of the position error states after anchoring (m): uninformative against
// millimetre observations, so that every control acts with its own weight.
inline constexpr double kPositionPriorSigmaM = 1.0;
// Priors used when [sensors] gives 0 for a state's accuracy.
inline constexpr double kFallbackOdometerScale = 1e-3;
inline constexpr double kFallbackHeadingRad = 1e-3;
inline constexpr double kFallbackGyroBiasRadPerS = 1e-7;
inline constexpr double kFallbackHeadingScale = 1e-6;
inline constexpr double kFallbackPitchRad = 5e-4;

struct FilterModel {
  std::string name;
  std::vector<ErrorState> states;
  bool lever_arm_terms = false;   // observation H includes d(C l)/d(heading, pitch)
  bool static_pitch = false;      // inclinometer pitch observations, at rest and in motion
  Eigen::VectorXd prior_sigma;    // also the scaling D of the filter's internal state

  int size() const { return static_cast<int>(states.size()); }
  int col(ErrorState s) const;    // -1 when the model does not carry s
  bool has_state(ErrorState s) const { return col(s) >= 0; }
  // Position states carried (rows of a position observation); mask(a) = 1 for each.
  int position_rows(Vec3* mask) const;
  // The model's rows and columns of a full-state matrix.
  MatX select(const MatE& M) const;
};

// States that only the track's turns make observable, added to the joint filter.
struct TurnStates {
  bool lever_arm_y = false;  // the odometer lever arm's y
  bool crab = false;         // the crab per curvature
};

// Han 2022 eq. 24 (paper: horizontal and vertical) or the joint default filter;
// inclinometer_zero: the joint filter carries the inclinometer zero's error (there is
// an inclinometer and its zero has a sigma, docs/estimator.md section 16).
std::vector<FilterModel> make_models(Method method, const SurveyConfig& config, const SolverOptions& options,
                                     TurnStates turns = {}, bool inclinometer_zero = false);

// Continuous noise densities from survey.toml [sensors] (docs/estimator.md section 3).
NoiseDensities noise_densities(const SurveyConfig& config, const SolverOptions& options);

// Linearisation point of the observations: attitude errors at each site.
struct SiteLinearisation {
  std::vector<double> heading, pitch;
};

// Observation rows of site s for model m, with the anchor translation of the dead
// reckoning and the attitude errors (heading_lin, pitch_lin) at which to linearise:
// z = H x + v. Empty (0 rows) when the model does not observe the site.
void site_rows(const FilterModel& m, const Site& s, const Vec3& anchor, double heading_lin, double pitch_lin,
               MatX& H, VecX& z, MatX& R);

}  // namespace tmls::nav

// The accuracy table: simulated surveys (write_scan = false)
// against their truth, several seeds, dead reckoning alone and both methods.
//
//   nav_accuracy_bench [--scenario paper-260m|metro-2km] [--seeds 1,2,3] [--controls-every K]
//                      [--config FILE] [--heading-step CHAINAGE_M,SIZE_DEG]... [--where 1]
//                      [--odometer-slip-min M]
//
// --config FILE applies a scenario file on top of the scenario (the built-in scenarios
// run the realistic trolley; scenarios/ideal-trolley.toml gives the ideal one).
// --heading-step C,S adds an INS heading step of S degrees where the trolley passes
// chainage C m (a re-alignment, [[imu.heading_step]]); repeatable.
// --controls-every K keeps every K-th control target position and the last (K = 3 on
// metro-2km: pairs every 450 m instead of 150 m). Prints a Markdown table in millimetres; --where 1
// adds, under each row, the chainage of each axis's largest error, the chainages of
// the controls used, the smoother's largest lateral and vertical sigma and the mean
// |error| its sigmas predict (sqrt(2/pi) sigma over the nodes), and each control's minimal
// detectable bias on the three track axes (starred: unchecked, docs/estimator.md section 10). --odometer-slip-min M sets [sensors] odometer_slip_min_m (0: the
// odometer is not searched for wheel slips, as before that test existed).
// After the table, per method and axis: the spread of one seed's rms of error/sigma that
// the smoother's own error correlation implies, beside the seeds' (per_seed_spread).
// Uses $TMPDIR/tmls_nav_accuracy-PID/ as scratch for the simulator's output (removed after reading).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "tmls/core/trajectory.hpp"
#include "tmls/io/survey.hpp"
#include "tmls/nav/chi_square.hpp"
#include "tmls/nav/evaluation.hpp"
#include "tmls/nav/solver.hpp"
#include "tmls/sim/simulator.hpp"

namespace fs = std::filesystem;
using namespace tmls;

namespace {

struct Survey {
  SurveyConfig config;
  SurveyData data;
  Trajectory truth;
};

Survey simulate(const std::string& scenario, std::uint64_t seed, const std::string& config_file,
                const std::vector<sim::ImuHeadingStep>& heading_steps) {
  const fs::path out = fs::temp_directory_path() / ("tmls_nav_accuracy-" + std::to_string(::getpid())) /
                       (scenario + "-" + std::to_string(seed));
  sim::ScenarioConfig c = sim::make_scenario(scenario, seed);
  if (!config_file.empty()) {
    sim::apply_scenario_file(c, config_file);
    c.seed = seed;
  }
  c.imu.heading_steps.insert(c.imu.heading_steps.end(), heading_steps.begin(), heading_steps.end());
  c.write_scan = false;
  c.write_target_observations = true;
  c.write_calibration_files = false;
  const sim::SimulationSummary sum = sim::simulate_survey(c, out);
  Survey s;
  s.config = read_survey_config(sum.survey_dir);
  s.data = read_survey_data(s.config);
  s.truth = read_reference_csv(sum.truth_dir / "trajectory.csv");
  fs::remove_all(out);
  std::error_code ec;
  fs::remove(out.parent_path(), ec);  // when empty
  return s;
}

// Keeps the control observations of every k-th distinct control time, and those of
// the last one: a survey's controls hold both of its ends (with K = 2 on metro-2km the
// pairs are 300 m apart and the last 150 m; without the last pair the final 195 m
// would be extrapolated).
std::vector<TargetObservation> thin_controls(const Survey& s, int k) {
  std::map<std::string, TargetRole> role;
  for (const Target& t : s.data.targets) role[t.id] = t.role;
  std::vector<std::pair<int, const TargetObservation*>> controls;  // (group, observation)
  double last_time = -1e18;
  int group = -1;
  for (const TargetObservation& ob : s.data.target_observations) {
    if (role[ob.id] != TargetRole::Control) continue;
    if (ob.time_s - last_time > 5.0) ++group;  // a pair is seen within seconds
    last_time = ob.time_s;
    controls.emplace_back(group, &ob);
  }
  std::vector<TargetObservation> out;
  for (const auto& [g, ob] : controls)
    if (g % k == 0 || g == group) out.push_back(*ob);
  return out;
}

// What one run gives beside the deviations: rms of error / sigma on the lateral and
// vertical axes at the filter nodes (sigma from the smoothed position covariance on
// the truth's axes), rejected controls, the variance factor.
struct Extra {
  double z_lateral = 0.0, z_vertical = 0.0;
  std::vector<double> z_lateral_series, z_vertical_series;  // error / sigma at the nodes, in time
  int rejected = 0;
  int slips = 0;  // wheel slips named (in the odometer and between controls)
  int heading_steps = 0;  // INS heading steps named
  double variance_factor = 0.0;
};

Extra extra(const nav::SolverResult& r, const Trajectory& truth) {
  Extra x;
  x.rejected = static_cast<int>(r.rejected_controls.size());
  for (const nav::DetectedStep& st : r.statistics.steps)
    ++(st.kind == nav::DetectedStep::Kind::HeadingStep ? x.heading_steps : x.slips);
  x.variance_factor = r.statistics.variance_factor;
  const nav::NormalisedErrorRms z =
      nav::normalised_error_rms(r.trajectory, truth, r.state_time_s, r.position_covariance_nav);
  x.z_lateral = z.lateral;
  x.z_vertical = z.vertical;
  // The same normalised errors node by node (as normalised_error_rms forms them), for
  // their correlation along the track (per_seed_spread).
  std::size_t h1 = 0, h2 = 0;
  for (std::size_t k = 0; k < r.state_time_s.size() && k < r.position_covariance_nav.size(); ++k) {
    const Pose est = interpolate_pose(r.trajectory, r.state_time_s[k], &h1);
    const Pose ref = interpolate_pose(truth, r.state_time_s[k], &h2);
    const Vec3 left(-std::cos(ref.attitude.heading), std::sin(ref.attitude.heading), 0.0);
    const Vec3 e = est.position_nav - ref.position_nav;
    const Eigen::Matrix3d& P = r.position_covariance_nav[k];
    const double vl = left.dot(P * left), vv = P(2, 2);
    if (!(vl > 0.0) || !(vv > 0.0)) continue;
    x.z_lateral_series.push_back(e.dot(left) / std::sqrt(vl));
    x.z_vertical_series.push_back(e.z() / std::sqrt(vv));
  }
  return x;
}

// The spread of one seed's rms of error/sigma that an honest estimator shows
// (docs/estimator.md section 10, "The rms of error/sigma seed by seed"). With z at the
// N nodes Gaussian of unit variance and correlation rho(lag) along the track, the mean
// square m = sum z^2 / N has the variance 2 sum_jk rho_jk^2 / N^2 (Isserlis), that of
// chi-square with N_eff = N / (1 + 2 sum_l (1 - l/N) rho_l^2) degrees of freedom over
// N_eff; rho is pooled over the seeds (z z at lag l over z^2), summed up to its first
// lag <= 0. Prints N_eff, the 95 % range of the rms sqrt(chi2(N_eff)/N_eff), the chance
// that it lies in [0.8, 1.25], and the seeds' own rms beside it.
void per_seed_spread(const char* method, const char* axis, const std::vector<Extra>& xs, bool lateral) {
  std::vector<const std::vector<double>*> series;
  double n_mean = 0.0;
  for (const Extra& x : xs) {
    series.push_back(lateral ? &x.z_lateral_series : &x.z_vertical_series);
    n_mean += static_cast<double>(series.back()->size()) / static_cast<double>(xs.size());
  }
  double zz0 = 0.0;
  std::size_t n0 = 0, longest = 0;
  for (const auto* z : series) {
    for (double v : *z) zz0 += v * v;
    n0 += z->size();
    longest = std::max(longest, z->size());
  }
  if (n0 == 0 || xs.size() < 2) return;
  const double var0 = zz0 / static_cast<double>(n0);
  double sum_rho2 = 0.0;
  std::size_t lags = 0;
  for (std::size_t l = 1; l < longest; ++l) {
    double zz = 0.0;
    std::size_t n = 0;
    for (const auto* z : series)
      for (std::size_t k = 0; k + l < z->size(); ++k) {
        zz += (*z)[k] * (*z)[k + l];
        ++n;
      }
    if (n == 0) break;
    const double rho = zz / static_cast<double>(n) / var0;
    if (!(rho > 0.0)) break;
    sum_rho2 += (1.0 - static_cast<double>(l) / n_mean) * rho * rho;
    lags = l;
  }
  const double n_eff = n_mean / (1.0 + 2.0 * sum_rho2);
  // chi-square quantile with a real number of degrees of freedom (Wilson-Hilferty).
  auto quantile = [](double nu, double p) {
    const double a = 2.0 / (9.0 * nu), w = std::max(0.0, 1.0 - a + nav::normal_quantile(p) * std::sqrt(a));
    return nu * w * w * w;
  };
  const int nu = std::max(1, static_cast<int>(std::lround(n_eff)));
  const double inside = nav::chi_square_cdf(nu, 1.25 * 1.25 * nu) - nav::chi_square_cdf(nu, 0.8 * 0.8 * nu);
  double lo = 1e9, hi = 0.0, m2 = 0.0, m4 = 0.0;
  int in_band = 0;
  for (const Extra& x : xs) {
    const double r = lateral ? x.z_lateral : x.z_vertical;
    lo = std::min(lo, r);
    hi = std::max(hi, r);
    m2 += r * r / static_cast<double>(xs.size());
    m4 += r * r * r * r / static_cast<double>(xs.size());
    in_band += r >= 0.8 && r <= 1.25 ? 1 : 0;
  }
  const double sd_ms = std::sqrt(std::max(0.0, m4 - m2 * m2) * static_cast<double>(xs.size()) /
                                 static_cast<double>(xs.size() - 1));
  std::printf("%s, %s: %.0f nodes per seed, correlated over %zu nodes: N_eff = %.1f; an honest rms of error/sigma "
              "lies in [%.2f, %.2f] (95 %%) and in [0.8, 1.25] with probability %.2f; the %zu seeds: %.2f to %.2f, "
              "%d in [0.8, 1.25]; sd of the mean square %.2f (predicted sqrt(2/N_eff) = %.2f)\n",
              method, axis, n_mean, lags, n_eff, std::sqrt(quantile(n_eff, 0.025) / n_eff),
              std::sqrt(quantile(n_eff, 0.975) / n_eff), inside, xs.size(), lo, hi, in_band, sd_ms,
              std::sqrt(2.0 / n_eff));
}

void row(const char* scenario, std::uint64_t seed, const char* method, const nav::DeviationStats& d,
         const Extra* x = nullptr) {
  std::printf("| %s | %llu | %s | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f |", scenario,
              static_cast<unsigned long long>(seed), method, d.lateral.mean_abs * 1e3, d.lateral.max_abs * 1e3,
              d.vertical.mean_abs * 1e3, d.vertical.max_abs * 1e3, d.along.mean_abs * 1e3, d.along.max_abs * 1e3);
  if (x)
    std::printf(" %.2f | %.2f | %d | %d | %d | %.2f |\n", x->z_lateral, x->z_vertical, x->rejected, x->slips,
                x->heading_steps, x->variance_factor);
  else
    std::printf(" | | | | | |\n");
}

// Where the largest error of each axis lies, and the controls (--where).
void where(const std::vector<nav::DeviationSample>& dev, const nav::SolverResult& r) {
  const nav::DeviationSample* worst[3] = {nullptr, nullptr, nullptr};
  for (const nav::DeviationSample& d : dev) {
    const double v[3] = {d.lateral_m, d.vertical_m, d.along_m};
    for (int a = 0; a < 3; ++a) {
      const double w = worst[a] ? (a == 0 ? worst[a]->lateral_m : a == 1 ? worst[a]->vertical_m : worst[a]->along_m) : 0.0;
      if (!worst[a] || std::abs(v[a]) > std::abs(w)) worst[a] = &d;
    }
  }
  if (!worst[0]) return;
  std::printf("|   | | max at chainage (m): lateral %+.2f mm at %.1f, vertical %+.2f mm at %.1f, along %+.2f mm at %.1f; "
              "controls at",
              worst[0]->lateral_m * 1e3, worst[0]->chainage_m, worst[1]->vertical_m * 1e3, worst[1]->chainage_m,
              worst[2]->along_m * 1e3, worst[2]->chainage_m);
  for (const nav::ControlResidual& c : r.statistics.controls)
    std::printf(" %.1f%s", c.chainage_m, c.rejected ? "(rejected)" : "");
  // Each control's minimal detectable bias, lateral / vertical / along (mm), unchecked ones starred.
  std::printf("; MDB lat/vert/along mm:");
  for (const nav::ControlResidual& c : r.statistics.controls)
    std::printf(" %s %.0f/%.0f/%.0f%s", c.id.c_str(), c.mdb_lateral_m * 1e3, c.mdb_vertical_m * 1e3, c.mdb_along_m * 1e3,
                c.checked ? "" : "*");
  // The smoother's own largest lateral and vertical sigma along the track (its
  // position covariance on the trajectory's axes at the filter nodes).
  double worst_lat = 0.0, worst_vert = 0.0, at_lat = 0.0, at_vert = 0.0;
  // And the mean |error| those sigmas predict, sqrt(2/pi) sigma averaged over the nodes
  // (in time, as the deviations are): what an estimator with this error model can reach.
  double expect_lat = 0.0, expect_vert = 0.0;
  int nodes = 0;
  std::size_t hint = 0;
  for (std::size_t k = 0; k < r.state_time_s.size() && k < r.position_covariance_nav.size(); ++k) {
    const double t = r.state_time_s[k];
    if (t < r.trajectory.time_s.front() || t > r.trajectory.time_s.back()) continue;
    const Pose p = interpolate_pose(r.trajectory, t, &hint);
    const Vec3 left(-std::cos(p.attitude.heading), std::sin(p.attitude.heading), 0.0);
    const double lat = std::sqrt(std::max(0.0, left.dot(r.position_covariance_nav[k] * left)));
    const double vert = std::sqrt(std::max(0.0, r.position_covariance_nav[k](2, 2)));
    const double ch = r.trajectory.chainage_m[std::min(hint, r.trajectory.size() - 1)];
    expect_lat += lat;
    expect_vert += vert;
    ++nodes;
    if (lat > worst_lat) worst_lat = lat, at_lat = ch;
    if (vert > worst_vert) worst_vert = vert, at_vert = ch;
  }
  const double mean_abs_per_sigma = std::sqrt(2.0 / 3.141592653589793) / std::max(nodes, 1);
  std::printf("; largest sigma: lateral %.2f mm at %.1f, vertical %.2f mm at %.1f; mean |error| the sigmas predict: "
              "lateral %.2f mm, vertical %.2f mm | | | | | | | | | | | |\n",
              worst_lat * 1e3, at_lat, worst_vert * 1e3, at_vert, expect_lat * mean_abs_per_sigma * 1e3,
              expect_vert * mean_abs_per_sigma * 1e3);
}

}  // namespace

int main(int argc, char** argv) {
  std::string scenario = "paper-260m";
  std::vector<std::uint64_t> seeds = {1, 2, 3};
  int every = 1;
  std::string config_file;
  std::vector<sim::ImuHeadingStep> heading_steps;
  bool print_where = false;
  double slip_min_m = -1.0;  // < 0: as survey.toml says
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i], v = argv[i + 1];
    if (a == "--scenario") {
      scenario = v;
    } else if (a == "--seeds") {
      seeds.clear();
      std::stringstream ss(v);
      std::string x;
      while (std::getline(ss, x, ',')) seeds.push_back(std::stoull(x));
    } else if (a == "--config") {
      config_file = v;
    } else if (a == "--heading-step") {
      const std::size_t comma = v.find(',');
      if (comma == std::string::npos) {
        std::fprintf(stderr, "--heading-step wants CHAINAGE_M,SIZE_DEG\n");
        return 2;
      }
      sim::ImuHeadingStep h;
      h.chainage_m = std::stod(v.substr(0, comma));
      h.size_rad = deg_to_rad(std::stod(v.substr(comma + 1)));
      heading_steps.push_back(h);
    } else if (a == "--odometer-slip-min") {
      slip_min_m = std::stod(v);
    } else if (a == "--where") {
      print_where = v != "0";
    } else if (a == "--controls-every") {
      every = std::atoi(v.c_str());
    } else {
      std::fprintf(stderr, "unknown option %s\n", a.c_str());
      return 2;
    }
  }
  std::printf("| scenario | seed | method | lateral mean mm | lateral max mm | vertical mean mm | vertical max mm | "
              "along mean mm | along max mm | rms lat/sigma | rms vert/sigma | rejected | slips named | heading steps named | "
              "s0^2 |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  std::string label = every > 1 ? scenario + " (controls every " + std::to_string(every) + ")" : scenario;
  if (!config_file.empty()) label += " + " + fs::path(config_file).stem().string();
  for (const sim::ImuHeadingStep& h : heading_steps) {
    char text[96];
    std::snprintf(text, sizeof text, " + heading step %g deg at %g m", rad_to_deg(h.size_rad), *h.chainage_m);
    label += text;
  }
  std::map<std::string, std::vector<nav::DeviationStats>> all;
  std::map<std::string, std::vector<Extra>> extras;
  for (std::uint64_t seed : seeds) {
    Survey s = simulate(scenario, seed, config_file, heading_steps);
    if (slip_min_m >= 0.0) s.config.sensors.odometer_slip_min_m = slip_min_m;
    const std::vector<TargetObservation> obs = every > 1 ? thin_controls(s, every) : s.data.target_observations;
    for (nav::Method m : {nav::Method::Paper, nav::Method::Default}) {
      nav::SolverOptions o;
      o.method = m;
      const nav::SolverResult r = nav::solve_trajectory(s.config, s.data, obs, o);
      if (m == nav::Method::Paper) {
        const auto d = nav::summarize(nav::compute_deviations(r.dead_reckoning, s.truth));
        row(label.c_str(), seed, "dead reckoning", d);
        all["dead reckoning"].push_back(d);
      }
      const std::vector<nav::DeviationSample> dev = nav::compute_deviations(r.trajectory, s.truth);
      const auto d = nav::summarize(dev);
      const Extra x = extra(r, s.truth);
      row(label.c_str(), seed, nav::to_string(m), d, &x);
      if (print_where) where(dev, r);
      all[nav::to_string(m)].push_back(d);
      extras[nav::to_string(m)].push_back(x);
    }
  }
  for (const auto& [method, v] : all) {
    nav::DeviationStats mean;
    for (const auto& d : v) {
      mean.lateral.mean_abs += d.lateral.mean_abs / static_cast<double>(v.size());
      mean.vertical.mean_abs += d.vertical.mean_abs / static_cast<double>(v.size());
      mean.lateral.max_abs = std::max(mean.lateral.max_abs, d.lateral.max_abs);
      mean.vertical.max_abs = std::max(mean.vertical.max_abs, d.vertical.max_abs);
      mean.along.mean_abs += d.along.mean_abs / static_cast<double>(v.size());
      mean.along.max_abs = std::max(mean.along.max_abs, d.along.max_abs);
    }
    Extra mx;
    const auto& xs = extras[method];
    for (const Extra& x : xs) {
      mx.z_lateral += x.z_lateral / static_cast<double>(xs.size());
      mx.z_vertical += x.z_vertical / static_cast<double>(xs.size());
      mx.rejected += x.rejected;
      mx.slips += x.slips;
      mx.heading_steps += x.heading_steps;
      mx.variance_factor += x.variance_factor / static_cast<double>(xs.size());
    }
    row(label.c_str(), 0, (method + " (all seeds: mean of means, max of max, totals of rejected and steps)").c_str(), mean,
        xs.empty() ? nullptr : &mx);
  }
  std::printf("\n");
  for (const auto& [method, xs] : extras) {
    per_seed_spread(method.c_str(), "lateral", xs, true);
    per_seed_spread(method.c_str(), "vertical", xs, false);
  }
  return 0;
}

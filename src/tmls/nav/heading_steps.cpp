#include "tmls/nav/heading_steps.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include <Eigen/Dense>

#include "tmls/core/angles.hpp"
#include "tmls/core/trajectory.hpp"

namespace tmls::nav {

bool HeadingStepBounds::validate(const char** error) const {
  auto fail = [&](const char* m) {
    if (error) *error = m;
    return false;
  };
  if (!(max_curvature_per_m >= 0.0)) return fail("heading step: max_curvature_per_m must be >= 0");
  if (!(min_step_rad > 0.0)) return fail("heading step: min_step_rad must be > 0");
  if (!(noise_sigmas >= 0.0)) return fail("heading step: noise_sigmas must be >= 0");
  if (!(window_s > 0.0)) return fail("heading step: window_s must be > 0");
  if (!(min_significance > 0.0)) return fail("heading step: min_significance must be > 0");
  if (!(merge_s >= 0.0)) return fail("heading step: merge_s must be >= 0");
  return true;
}

namespace {

// Odometer distance at survey time t (grid scale applied), linear between samples,
// held outside them.
class OdometerAt {
 public:
  OdometerAt(const OdometerSeries& o, double offset_s, double scale) : o_(o), offset_s_(offset_s), scale_(scale) {}
  double operator()(double t_survey) {
    const double t = t_survey - offset_s_;
    const auto& ot = o_.time_s;
    if (ot.empty()) return 0.0;
    if (ot.size() == 1 || t <= ot.front()) return scale_ * o_.distance_m.front();
    if (t >= ot.back()) return scale_ * o_.distance_m.back();
    hint_ = find_interval(ot, t, hint_);
    const double w = (t - ot[hint_]) / (ot[hint_ + 1] - ot[hint_]);
    return scale_ * (o_.distance_m[hint_] + w * (o_.distance_m[hint_ + 1] - o_.distance_m[hint_]));
  }

 private:
  const OdometerSeries& o_;
  double offset_s_, scale_;
  std::size_t hint_ = 0;
};

// At most this many heading differences enter the noise estimate of eq. 13.1 (evenly
// spread over the survey): its median is then good to a fraction of a per cent.
constexpr std::size_t kNoiseSampleMax = 200000;

// sigma_d of eq. 13.1: 1.4826 times the median absolute deviation of the differences
// wrap(h(j) - h(j-1)), robust against the steps themselves and the turns.
double difference_scatter(const ImuSeries& imu) {
  const std::size_t n = imu.size();
  const std::size_t stride = std::max<std::size_t>(1, (n - 1) / kNoiseSampleMax);
  std::vector<double> d;
  d.reserve((n - 1) / stride + 1);
  for (std::size_t j = 1; j < n; j += stride)
    d.push_back(wrap_pi(imu.heading_rad(j) - imu.heading_rad(j - 1)));
  auto median = [](std::vector<double>& v) {
    const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
    std::nth_element(v.begin(), mid, v.end());
    return *mid;
  };
  const double m = median(d);
  for (double& x : d) x = std::abs(x - m);
  return 1.4826 * median(d);
}

// A run of consecutive jumps beyond eq. 13.1: the heading jumps into `first` and
// into `last` (first <= last); the samples first..last-1 are in transition.
struct Event {
  std::size_t first = 0, last = 0;
  double bound_rad = 0.0;
};

}  // namespace

std::vector<HeadingStep> find_heading_steps(const ImuSeries& imu, const OdometerSeries& odometer,
                                            double odometer_time_offset_s, double grid_scale_factor,
                                            double heading_walk_rad2_per_s, const HeadingStepBounds& bounds) {
  const std::size_t n = imu.size();
  std::vector<HeadingStep> steps;
  if (n < 3) return steps;
  auto heading = [&](std::size_t k) { return imu.heading_rad(k); };
  OdometerAt distance(odometer, odometer_time_offset_s, grid_scale_factor);
  const double W = bounds.window_s;
  const double allowance = std::max(bounds.min_step_rad, bounds.noise_sigmas * difference_scatter(imu));

  // Eq. 13.1: the speed is only looked up where the jump alone exceeds the noise.
  std::vector<Event> events;
  double heading_before = heading(0);
  for (std::size_t j = 1; j < n; ++j) {
    const double heading_here = heading(j);
    const double jump = std::abs(wrap_pi(heading_here - heading_before));
    heading_before = heading_here;
    if (!(jump > allowance)) continue;
    const double t = imu.time_s[j], dt = t - imu.time_s[j - 1];
    const double v = std::abs(distance(t + W) - distance(t - W)) / (2.0 * W);
    const double bound = v * bounds.max_curvature_per_m * dt + allowance;
    if (!(jump > bound)) continue;
    if (!events.empty() && t - imu.time_s[events.back().last] <= bounds.merge_s) {
      events.back().last = j;
      events.back().bound_rad = std::max(events.back().bound_rad, bound);
    } else {
      events.push_back({j, j, bound});
    }
  }

  // Eq. 13.2 on each event, its windows ending at the neighbouring events.
  for (std::size_t e = 0; e < events.size(); ++e) {
    const Event& ev = events[e];
    const double t_step = imu.time_s[ev.first];
    const std::size_t lo_limit = e > 0 ? events[e - 1].last : 0;
    const std::size_t hi_limit = e + 1 < events.size() ? events[e + 1].first - 1 : n - 1;
    std::size_t lo = ev.first - 1, hi = ev.last;
    // The windows reach W from the samples either side of the jump (across a gap too).
    const double t_before = imu.time_s[ev.first - 1];
    while (lo > lo_limit && imu.time_s[lo - 1] >= t_before - W) --lo;
    while (hi < hi_limit && imu.time_s[hi + 1] <= imu.time_s[ev.last] + W) ++hi;
    const double h_ref = heading(ev.first - 1);
    Eigen::Matrix3d AtA = Eigen::Matrix3d::Zero();
    Eigen::Vector3d Aty = Eigen::Vector3d::Zero();
    int rows = 0;
    auto each = [&](auto&& f) {
      for (std::size_t k = lo; k <= hi; ++k) {
        if (k >= ev.first && k < ev.last) continue;  // in transition
        const Eigen::Vector3d a(1.0, imu.time_s[k] - t_step, k >= ev.last ? 1.0 : 0.0);
        f(a, wrap_pi(heading(k) - h_ref));
      }
    };
    each([&](const Eigen::Vector3d& a, double y) {
      AtA += a * a.transpose();
      Aty += a * y;
      ++rows;
    });
    if (rows < 6 || ev.first - lo < 2 || hi - ev.last < 1) continue;  // too few samples on a side to measure it
    const Eigen::LDLT<Eigen::Matrix3d> ldlt(AtA);
    const Eigen::Vector3d x = ldlt.solve(Aty);
    double rss = 0.0;
    each([&](const Eigen::Vector3d& a, double y) { rss += (y - a.dot(x)) * (y - a.dot(x)); });
    const double var_fit = rss / static_cast<double>(rows - 3) * ldlt.solve(Eigen::Vector3d::UnitZ())(2);
    const double window = (t_before - imu.time_s[lo]) + (imu.time_s[hi] - imu.time_s[ev.last]);
    const double sigma = std::sqrt(var_fit + heading_walk_rad2_per_s * window / 3.0);
    const double s = x(2);
    if (!(std::abs(s) > allowance) || !(std::abs(s) > bounds.min_significance * sigma)) continue;
    HeadingStep step;
    step.epoch = ev.first;
    step.time_s = t_step;
    step.size_rad = s;
    step.sigma_rad = sigma;
    step.bound_rad = ev.bound_rad;
    steps.push_back(step);
  }
  return steps;
}

std::vector<HeadingCorrection> heading_corrections(const std::vector<HeadingStep>& steps) {
  std::vector<HeadingCorrection> c;
  c.reserve(steps.size());
  for (const HeadingStep& s : steps) c.push_back({s.epoch, s.size_rad});
  return c;
}

}  // namespace tmls::nav

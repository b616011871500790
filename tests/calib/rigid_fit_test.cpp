#include "tmls/calib/rigid_fit.hpp"

#include <gtest/gtest.h>

#include <random>
#include <stdexcept>

#include "tmls/calib/rotation_jacobians.hpp"
#include "tmls/core/angles.hpp"

namespace tmls::calib {
namespace {

const Mat3 kR = R_parent_from_mounting({deg_to_rad(10.0), deg_to_rad(-20.0), deg_to_rad(130.0)});
const Vec3 kT(4.0, -2.0, 1.5);

RigidFitInput exact_input(const std::vector<Vec3>& source, double sigma_source, double sigma_target) {
  RigidFitInput in;
  for (const Vec3& p : source) {
    in.p_source.push_back(p);
    in.p_target.push_back(kR * p + kT);
    in.noise.push_back({sigma_source, sigma_target});
  }
  return in;
}

const std::vector<Vec3> kBox = {{0.6, 0.45, 0.35}, {0.6, -0.45, 0.55}, {-0.6, -0.45, 0.30}, {-0.6, 0.45, 0.50},
                                {0.1, 0.2, 1.2}};

void add_noise(RigidFitInput& in, std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  for (std::size_t k = 0; k < in.p_source.size(); ++k) {
    in.p_source[k] += in.noise[k].sigma_source_m * Vec3(g(rng), g(rng), g(rng));
    in.p_target[k] += in.noise[k].sigma_target_m * Vec3(g(rng), g(rng), g(rng));
  }
}

Eigen::Matrix<double, 6, 1> param_difference(const RigidFit& from, const RigidFit& to) {
  Eigen::Matrix<double, 6, 1> d;
  d.head<3>() = log_so3(from.R_target_source.transpose() * to.R_target_source);  // right perturbation
  d.tail<3>() = to.t_target_source - from.t_target_source;
  return d;
}

TEST(RigidFit, RecoversExactTransform) {
  const RigidFit fit = fit_rigid(exact_input(kBox, 0.0005, 0.001));
  EXPECT_LT((fit.R_target_source - kR).norm(), 1e-12);
  EXPECT_LT((fit.t_target_source - kT).norm(), 1e-12);
  EXPECT_LT(fit.rms_m, 1e-12);
  EXPECT_FALSE(fit.reflection_corrected);
  EXPECT_EQ(fit.redundancy, 9);
}

// Three points are coplanar: the SVD's third singular value is 0 and the sign of its
// vector arbitrary; the proper rotation must still come out.
TEST(RigidFit, ThreePointsGiveAProperRotation) {
  const RigidFit fit = fit_rigid(exact_input({kBox[0], kBox[1], kBox[2]}, 0.0, 0.001));
  EXPECT_NEAR(fit.R_target_source.determinant(), 1.0, 1e-12);
  EXPECT_LT((fit.R_target_source - kR).norm(), 1e-10);
}

// Mirror image: the unconstrained best fit is a reflection (det -1); the fit must return
// the best proper rotation, say that it corrected, and report the mirror fit as better.
TEST(RigidFit, ReflectionIsCorrectedAndReported) {
  RigidFitInput in = exact_input(kBox, 0.0, 0.001);
  for (Vec3& p : in.p_target) p.x() = -p.x();  // a left-handed target frame
  const RigidFit fit = fit_rigid(in);
  EXPECT_TRUE(fit.reflection_corrected);
  EXPECT_NEAR(fit.R_target_source.determinant(), 1.0, 1e-12);
  EXPECT_LT(fit.mirror_rms_m, 1e-9);
  EXPECT_GT(fit.rms_m, 0.05);
  EXPECT_GT(fit.sigma0, 10.0);
}

TEST(RigidFit, TooFewOrMismatchedPointsThrow) {
  EXPECT_THROW(fit_rigid(exact_input({kBox[0], kBox[1]}, 0.0, 0.001)), std::invalid_argument);
  RigidFitInput in = exact_input(kBox, 0.0, 0.001);
  in.p_target.pop_back();
  EXPECT_THROW(fit_rigid(in), std::invalid_argument);
  EXPECT_THROW(fit_rigid(exact_input(kBox, 0.0, 0.0)), std::invalid_argument);  // no sigma, no weights
  // Points on one line: the rotation about it is not determined.
  EXPECT_THROW(fit_rigid(exact_input({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}}, 0.0, 0.001)), std::invalid_argument);
}

TEST(RigidFit, TinyWeightSilencesABlunder) {
  RigidFitInput in = exact_input(kBox, 0.0, 0.001);
  in.weights = {1, 1, 1, 1, 1e-12};
  in.p_target[4] += Vec3(0.05, 0.0, 0.0);
  const RigidFit fit = fit_rigid(in);
  EXPECT_LT((fit.R_target_source - kR).norm(), 1e-9);
  EXPECT_NEAR(fit.residuals_target[4].x(), 0.05, 1e-9);
}

// d params / d measurements against refitting with one coordinate moved (central
// differences). At exact data the linearisation is exact; with mm noise the fit's
// curvature adds a relative term of about residual / extent.
void check_measurement_jacobian(const RigidFitInput& in, double tol) {
  const RigidFit fit = fit_rigid(in);
  const Eigen::MatrixXd J = J_params_measurements(in, fit);
  const double h = 1e-6;
  for (std::size_t k = 0; k < in.p_source.size(); ++k)
    for (int side = 0; side < 2; ++side)
      for (int a = 0; a < 3; ++a) {
        RigidFitInput p = in, q = in;
        (side == 0 ? p.p_source : p.p_target)[k][a] += h;
        (side == 0 ? q.p_source : q.p_target)[k][a] -= h;
        const Eigen::Matrix<double, 6, 1> num =
            (param_difference(fit, fit_rigid(p)) - param_difference(fit, fit_rigid(q))) / (2 * h);
        const Eigen::Matrix<double, 6, 1> ana = J.col(static_cast<Eigen::Index>(6 * k + 3 * side + a));
        EXPECT_LT((num - ana).norm(), tol * (1.0 + ana.norm())) << "point " << k << " side " << side << " axis " << a;
      }
}

TEST(RigidFit, MeasurementJacobianMatchesNumericalAtExactData) {
  check_measurement_jacobian(exact_input(kBox, 0.0005, 0.001), 1e-6);
}

TEST(RigidFit, MeasurementJacobianMatchesNumericalAtNoisyData) {
  RigidFitInput in = exact_input(kBox, 0.0005, 0.001);
  std::mt19937_64 rng(7);
  add_noise(in, rng);
  check_measurement_jacobian(in, 1e-2);
}

// The propagated covariance against the scatter of fits over many noise draws.
// "Slow": about 16 s under AddressSanitizer (make test-asan), 20 ms in Release.
TEST(RigidFitSlow, CovarianceMatchesMonteCarlo) {
  const RigidFitInput exact = exact_input(kBox, 0.0005, 0.001);
  const RigidFit reference = fit_rigid(exact);
  std::mt19937_64 rng(11);
  Mat6 scatter = Mat6::Zero();
  const int runs = 4000;
  double sum_chi2 = 0.0;
  for (int r = 0; r < runs; ++r) {
    RigidFitInput in = exact;
    add_noise(in, rng);
    const RigidFit fit = fit_rigid(in);
    const Eigen::Matrix<double, 6, 1> d = param_difference(reference, fit);
    scatter += d * d.transpose();
    sum_chi2 += fit.chi2;
  }
  scatter /= runs;
  for (int k = 0; k < 6; ++k) {
    const double ratio = std::sqrt(scatter(k, k) / reference.covariance(k, k));
    EXPECT_GT(ratio, 0.95) << "parameter " << k;
    EXPECT_LT(ratio, 1.05) << "parameter " << k;
  }
  EXPECT_NEAR(sum_chi2 / runs / reference.redundancy, 1.0, 0.05);  // E[chi2] = redundancy
}

// The residual sigmas: normalised residuals have unit variance.
TEST(RigidFitSlow, ResidualSigmasMatchMonteCarlo) {
  const RigidFitInput exact = exact_input(kBox, 0.0005, 0.001);
  std::mt19937_64 rng(13);
  double sum_sq = 0.0;
  int count = 0;
  for (int r = 0; r < 2000; ++r) {
    RigidFitInput in = exact;
    add_noise(in, rng);
    const RigidFit fit = fit_rigid(in);
    for (std::size_t k = 0; k < in.p_source.size(); ++k)
      for (int a = 0; a < 3; ++a) {
        const double z = fit.residuals_target[k][a] / fit.residual_sigmas[k][a];
        sum_sq += z * z;
        ++count;
      }
  }
  EXPECT_NEAR(sum_sq / count, 1.0, 0.05);
}

TEST(PointSpread, FindsLinesAndClosePairs) {
  const PointSpread line = point_spread({{0, 0, 0}, {1, 0, 0}, {2, 0.001, 0}, {3, 0, 0}});
  EXPECT_LT(line.off_line_m, 0.001);
  EXPECT_NEAR(line.extent_m, 3.0, 1e-6);
  const PointSpread box = point_spread(kBox);
  EXPECT_GT(box.off_line_m, 0.3);
  const PointSpread close = point_spread({{0, 0, 0}, {1, 0, 0}, {1.01, 0, 0}, {0, 1, 0}});
  EXPECT_NEAR(close.min_pair_distance_m, 0.01, 1e-9);
  EXPECT_EQ(close.closest_a, 1u);
  EXPECT_EQ(close.closest_b, 2u);
}

}  // namespace
}  // namespace tmls::calib

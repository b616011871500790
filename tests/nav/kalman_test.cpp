// Generic KF + RTS against the golden robot model (tests/data/golden/rts-robot/README.md).
#include "tmls/nav/kalman.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <stdexcept>
#include <sstream>
#include <string>
#include <vector>

namespace tmls::nav {
namespace {

const std::string kGolden = std::string(TMLS_TEST_DATA_DIR) + "/golden/rts-robot/";

// Rows of numbers; a first line that does not start with a number is a header.
std::vector<std::vector<double>> read_rows(const std::string& name) {
  std::ifstream in(kGolden + name);
  EXPECT_TRUE(in.good()) << name;
  std::vector<std::vector<double>> rows;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    const char c = line[0];
    if (!(std::isdigit(static_cast<unsigned char>(c)) || c == '-' || c == '+' || c == '.')) continue;
    std::vector<double> row;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) row.push_back(std::stod(cell));
    rows.push_back(row);
  }
  return rows;
}

MatX to_matrix(const std::vector<std::vector<double>>& rows) {
  // A missing golden file fails the test (gtest reports the exception), not a crash.
  if (rows.empty()) throw std::runtime_error("golden file is missing or empty: " + kGolden);
  MatX m(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(rows.front().size()));
  for (std::size_t r = 0; r < rows.size(); ++r)
    for (std::size_t c = 0; c < rows[r].size(); ++c)
      m(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = rows[r][c];
  return m;
}

TEST(KalmanGolden, FilterAndSmootherMatchRobotReferenceTo1e7) {
  const MatX A = to_matrix(read_rows("A.csv"));
  const MatX C = to_matrix(read_rows("C.csv"));
  const VecX d = to_matrix(read_rows("d.csv")).transpose();
  const MatX Q = to_matrix(read_rows("Q.csv"));
  const MatX R = to_matrix(read_rows("R.csv"));
  const VecX x0 = to_matrix(read_rows("x0.csv")).transpose();
  const MatX P0 = to_matrix(read_rows("P0.csv"));
  const auto step_rows = read_rows("steps.csv");
  ASSERT_EQ(step_rows.size(), 500u);

  std::vector<KalmanStep> steps(501);
  for (std::size_t t = 1; t <= 500; ++t) {
    const auto& row = step_rows[t - 1];
    ASSERT_EQ(static_cast<std::size_t>(row[0]), t);
    KalmanStep& s = steps[t];
    s.F = A;
    s.Q = Q;
    s.b = VecX(5);
    for (int k = 0; k < 5; ++k) s.b(k) = row[static_cast<std::size_t>(3 + k)];
    s.has_observation = true;
    s.H = C;
    s.R = R;
    s.d = d;
    s.z = VecX(2);
    s.z << row[1], row[2];
  }
  steps[0].F = A;  // unused
  const KalmanPass pass = run_kalman_rts(x0, P0, steps);

  const auto filtered = read_rows("expected_filtered.csv");
  const auto smoothed = read_rows("expected_smoothed.csv");
  ASSERT_EQ(filtered.size(), 500u);
  ASSERT_EQ(smoothed.size(), 500u);
  double worst = 0.0;
  for (std::size_t t = 0; t < 500; ++t) {
    for (int i = 0; i < 5; ++i) {
      const auto ii = static_cast<std::size_t>(1 + i);
      worst = std::max(worst, std::abs(pass.x_filt[t](i) - filtered[t][ii]));
      worst = std::max(worst, std::abs(pass.x_smooth[t](i) - smoothed[t][ii]));
      for (int j = 0; j < 5; ++j) {
        const auto jj = static_cast<std::size_t>(6 + 5 * i + j);
        worst = std::max(worst, std::abs(pass.P_filt[t](i, j) - filtered[t][jj]));
        worst = std::max(worst, std::abs(pass.P_smooth[t](i, j) - smoothed[t][jj]));
      }
    }
  }
  EXPECT_LT(worst, 1e-7);
}

TEST(Kalman, ScalarUpdateIsTheWeightedMean) {
  VecX x(1);
  x << 0.0;
  MatX P(1, 1);
  P << 4.0;
  MatX H(1, 1);
  H << 1.0;
  VecX z(1);
  z << 1.0;
  MatX R(1, 1);
  R << 1.0;
  const Innovation in = kf_update(x, P, H, z, R);
  EXPECT_NEAR(x(0), 0.8, 1e-15);
  EXPECT_NEAR(P(0, 0), 0.8, 1e-15);
  EXPECT_NEAR(in.nis, 1.0 / 5.0, 1e-15);
}

}  // namespace
}  // namespace tmls::nav

#include "vibrobed/analysis/stats.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

namespace va = vibrobed::analysis;

TEST(Stats, MeanStddevStandardError) {
  const std::vector<double> x{2, 4, 4, 4, 5, 5, 7, 9};
  EXPECT_DOUBLE_EQ(va::mean(x), 5.0);
  // sum of squared deviations 32, n - 1 = 7
  EXPECT_DOUBLE_EQ(va::sample_stddev(x), std::sqrt(32.0 / 7.0));
  EXPECT_DOUBLE_EQ(va::standard_error(x), std::sqrt(32.0 / 7.0) / std::sqrt(8.0));
  EXPECT_TRUE(std::isnan(va::mean({})));
  EXPECT_TRUE(std::isnan(va::sample_stddev({1.0})));
  EXPECT_TRUE(std::isnan(va::standard_error({1.0})));
}

TEST(Stats, RunningStatsIsStableForLargeOffsets) {
  va::RunningStats s;
  for (double v : {1e9 + 4, 1e9 + 7, 1e9 + 13, 1e9 + 16}) s.add(v);
  EXPECT_DOUBLE_EQ(s.mean(), 1e9 + 10);
  EXPECT_DOUBLE_EQ(s.variance(), 30.0);
  EXPECT_EQ(s.count(), 4u);
}

TEST(Stats, ExactLineAndTextbookErrors) {
  // y = 3 - 2x exactly: zero residuals, zero errors.
  std::vector<double> x{0, 1, 2, 3, 4}, y;
  for (double v : x) y.push_back(3.0 - 2.0 * v);
  va::LineFit f = va::fit_line(x, y);
  EXPECT_NEAR(f.slope, -2.0, 1e-14);
  EXPECT_NEAR(f.intercept, 3.0, 1e-14);
  EXPECT_NEAR(f.slope_stderr, 0.0, 1e-14);
  EXPECT_NEAR(f.r_squared, 1.0, 1e-14);

  // Known small data set: x = 1..5, y = 2, 4, 5, 4, 5 -> slope 0.6, intercept 2.2,
  // RSS = 2.4, s^2 = 0.8, Sxx = 10 -> se(slope) = sqrt(0.08), se(icpt) = sqrt(0.8 (1/5 + 9/10)).
  f = va::fit_line({1, 2, 3, 4, 5}, {2, 4, 5, 4, 5});
  EXPECT_NEAR(f.slope, 0.6, 1e-13);
  EXPECT_NEAR(f.intercept, 2.2, 1e-13);
  EXPECT_NEAR(f.slope_stderr, std::sqrt(0.08), 1e-13);
  EXPECT_NEAR(f.intercept_stderr, std::sqrt(0.8 * (0.2 + 0.9)), 1e-13);
  EXPECT_NEAR(f.r_squared, 1.0 - 2.4 / 6.0, 1e-13);
  EXPECT_EQ(f.n, 5);
}

TEST(Stats, WeightedLeastSquaresMatchesNormalEquations) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> N01;
  const int n = 30;
  Eigen::MatrixXd X(n, 3);
  Eigen::VectorXd y(n), w(n);
  for (int i = 0; i < n; ++i) {
    X(i, 0) = 1.0;
    X(i, 1) = i * 0.1;
    X(i, 2) = std::sin(i);
    w[i] = 0.5 + (i % 4);
    y[i] = 1.0 + 2.0 * X(i, 1) - X(i, 2) + N01(rng) / std::sqrt(w[i]);
  }
  const Eigen::MatrixXd XtWX = X.transpose() * w.asDiagonal() * X;
  const Eigen::VectorXd b = XtWX.ldlt().solve(X.transpose() * w.asDiagonal() * y);
  const Eigen::MatrixXd inv = XtWX.inverse();

  const va::LeastSquaresFit abs = va::least_squares(X, y, w, va::CovarianceScaling::kAbsolute);
  EXPECT_LT((abs.coefficients - b).norm(), 1e-12);
  EXPECT_LT((abs.covariance - inv).norm(), 1e-12);
  const va::LeastSquaresFit scaled = va::least_squares(X, y, w);
  const Eigen::VectorXd r = y - X * b;
  const double chi2 = (w.array() * r.array().square()).sum();
  EXPECT_NEAR(scaled.rss, chi2, 1e-12);
  EXPECT_NEAR(scaled.residual_variance, chi2 / (n - 3), 1e-12);
  EXPECT_LT((scaled.covariance - chi2 / (n - 3) * inv).norm(), 1e-12);
  EXPECT_EQ(scaled.dof, n - 3);
}

TEST(Stats, RejectsBadInput) {
  EXPECT_THROW(va::fit_line({1.0}, {1.0}), std::invalid_argument);
  EXPECT_THROW(va::fit_line({1.0, 2.0}, {1.0}), std::invalid_argument);
  EXPECT_THROW(va::fit_line({2.0, 2.0, 2.0}, {1.0, 2.0, 3.0}), std::invalid_argument);  // rank 1
  Eigen::MatrixXd X = Eigen::MatrixXd::Ones(3, 1);
  Eigen::VectorXd y = Eigen::VectorXd::Ones(3);
  EXPECT_THROW(va::least_squares(X, y, Eigen::Vector3d(1, 0, 1)), std::invalid_argument);
  // Two points, two coefficients: exact, errors undefined.
  const va::LineFit f = va::fit_line({0.0, 1.0}, {1.0, 3.0});
  EXPECT_DOUBLE_EQ(f.slope, 2.0);
  EXPECT_TRUE(std::isnan(f.slope_stderr));
}

#include "vibrobed/analysis/stats.hpp"

#include <Eigen/QR>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace vibrobed::analysis {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

void RunningStats::add(double x) {
  ++n_;
  const double delta = x - mean_;
  mean_ += delta / static_cast<double>(n_);
  m2_ += delta * (x - mean_);
}

double RunningStats::mean() const {
  return n_ == 0 ? kNaN : mean_;
}

double RunningStats::variance() const {
  return n_ < 2 ? kNaN : m2_ / static_cast<double>(n_ - 1);
}

double RunningStats::stddev() const {
  return std::sqrt(variance());
}

double RunningStats::standard_error() const {
  return n_ < 2 ? kNaN : stddev() / std::sqrt(static_cast<double>(n_));
}

namespace {
RunningStats accumulate(const std::vector<double>& x) {
  RunningStats s;
  for (double v : x) s.add(v);
  return s;
}
}  // namespace

double mean(const std::vector<double>& x) {
  return accumulate(x).mean();
}
double sample_stddev(const std::vector<double>& x) {
  return accumulate(x).stddev();
}
double standard_error(const std::vector<double>& x) {
  return accumulate(x).standard_error();
}

LeastSquaresFit least_squares(const Eigen::MatrixXd& X, const Eigen::VectorXd& y,
                              const Eigen::VectorXd& weights, CovarianceScaling scaling) {
  const Eigen::Index n = X.rows();
  const Eigen::Index p = X.cols();
  if (y.size() != n) {
    throw std::invalid_argument("least_squares: X has " + std::to_string(n) + " rows but y has " +
                                std::to_string(y.size()) + " entries");
  }
  if (p < 1 || n < p) {
    throw std::invalid_argument("least_squares: need at least as many observations (" +
                                std::to_string(n) + ") as coefficients (" + std::to_string(p) +
                                ")");
  }
  Eigen::VectorXd w = Eigen::VectorXd::Ones(n);
  if (weights.size() != 0) {
    if (weights.size() != n) {
      throw std::invalid_argument("least_squares: " + std::to_string(weights.size()) +
                                  " weights for " + std::to_string(n) + " observations");
    }
    for (Eigen::Index i = 0; i < n; ++i) {
      if (!(weights[i] > 0.0) || !std::isfinite(weights[i])) {
        throw std::invalid_argument("least_squares: weight " + std::to_string(i) + " = " +
                                    std::to_string(weights[i]) + " is not positive and finite");
      }
    }
    w = weights;
  }
  if (!X.allFinite() || !y.allFinite()) {
    throw std::invalid_argument("least_squares: X or y contains a non-finite value");
  }

  const Eigen::VectorXd sw = w.cwiseSqrt();
  const Eigen::MatrixXd A = sw.asDiagonal() * X;
  const Eigen::VectorXd b = sw.cwiseProduct(y);
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A);
  if (qr.rank() < p) {
    throw std::invalid_argument("least_squares: design matrix is rank deficient (rank " +
                                std::to_string(qr.rank()) + " < " + std::to_string(p) + ")");
  }

  LeastSquaresFit fit;
  fit.n = static_cast<int>(n);
  fit.dof = static_cast<int>(n - p);
  fit.coefficients = qr.solve(b);

  // (A^T A)^-1 = P R^-1 R^-T P^T for A P = Q R.
  const Eigen::MatrixXd R = qr.matrixR().topLeftCorner(p, p).triangularView<Eigen::Upper>();
  const Eigen::MatrixXd R_inv =
      R.triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(p, p));
  const Eigen::MatrixXd P = qr.colsPermutation();
  const Eigen::MatrixXd unscaled = P * R_inv * R_inv.transpose() * P.transpose();

  const Eigen::VectorXd residuals = y - X * fit.coefficients;
  fit.rss = (w.array() * residuals.array().square()).sum();
  fit.residual_variance = fit.dof > 0 ? fit.rss / fit.dof : kNaN;
  const double s2 = scaling == CovarianceScaling::kAbsolute ? 1.0 : fit.residual_variance;
  fit.covariance = s2 * unscaled;
  fit.stderrs = fit.covariance.diagonal().cwiseSqrt();

  const double y_mean = w.dot(y) / w.sum();
  const double tss = (w.array() * (y.array() - y_mean).square()).sum();
  fit.r_squared = tss > 0.0 ? 1.0 - fit.rss / tss : kNaN;
  return fit;
}

LineFit fit_line(const std::vector<double>& x, const std::vector<double>& y) {
  if (x.size() != y.size()) {
    throw std::invalid_argument("fit_line: " + std::to_string(x.size()) + " x values but " +
                                std::to_string(y.size()) + " y values");
  }
  if (x.size() < 2) {
    throw std::invalid_argument("fit_line: need at least 2 points, got " +
                                std::to_string(x.size()));
  }
  const auto n = static_cast<Eigen::Index>(x.size());
  Eigen::MatrixXd X(n, 2);
  Eigen::VectorXd Y(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    X(i, 0) = 1.0;
    X(i, 1) = x[static_cast<std::size_t>(i)];
    Y[i] = y[static_cast<std::size_t>(i)];
  }
  const LeastSquaresFit ls = least_squares(X, Y);
  LineFit line;
  line.intercept = ls.coefficients[0];
  line.slope = ls.coefficients[1];
  line.intercept_stderr = ls.stderrs[0];
  line.slope_stderr = ls.stderrs[1];
  line.r_squared = ls.r_squared;
  line.n = ls.n;
  return line;
}

}  // namespace vibrobed::analysis

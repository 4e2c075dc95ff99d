// Descriptive statistics and (weighted) linear least squares: the one fit implementation
// that every analysis in vibrobed::analysis goes through (MSD line, power law, ...).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <vector>

namespace vibrobed::analysis {

/// Streaming mean and variance (Welford). Unit-agnostic.
class RunningStats {
 public:
  void add(double x);
  std::size_t count() const { return n_; }
  double mean() const;            ///< NaN when empty
  double variance() const;        ///< sample variance (n - 1); NaN when count < 2
  double stddev() const;          ///< sqrt(variance())
  double standard_error() const;  ///< stddev() / sqrt(count); NaN when count < 2

 private:
  std::size_t n_ = 0;
  double mean_ = 0.0;
  double m2_ = 0.0;  // sum of squared deviations from the running mean
};

double mean(const std::vector<double>& x);            ///< NaN when empty
double sample_stddev(const std::vector<double>& x);   ///< n - 1 normalisation; NaN when n < 2
double standard_error(const std::vector<double>& x);  ///< sample_stddev / sqrt(n); NaN when n < 2

/// How the coefficient covariance of a weighted fit is scaled.
enum class CovarianceScaling {
  /// cov = s^2 (X^T W X)^-1 with s^2 = sum w r^2 / (n - p). For unit weights this is the
  /// textbook OLS covariance; for weights it trusts only the relative sizes of the sigmas
  /// (scipy curve_fit absolute_sigma=False), so a misfit of the model widens the errors.
  kResidualVariance,
  /// cov = (X^T W X)^-1: the weights are taken as exact 1/sigma^2 (absolute_sigma=True).
  kAbsolute,
};

/// Result of least squares y ~ X b, optionally weighted.
struct LeastSquaresFit {
  Eigen::VectorXd coefficients;  ///< b, one per column of X
  Eigen::MatrixXd covariance;    ///< covariance of b (see CovarianceScaling)
  Eigen::VectorXd stderrs;       ///< sqrt(diag(covariance))
  double rss = 0.0;              ///< residual sum of squares, sum w r^2 (chi^2 when w = 1/sigma^2)
  double residual_variance = 0.0;  ///< rss / dof (reduced chi^2 when weighted); NaN when dof = 0
  double r_squared = 0.0;  ///< 1 - rss / sum w (y - ybar_w)^2 (weighted mean); NaN if y constant
  int n = 0;               ///< observations
  int dof = 0;             ///< n - number of coefficients
};

/// Least squares of y on the columns of X (n x p, n >= p, full column rank), solved by a
/// column-pivoted QR of sqrt(W) X (no normal equations). `weights` empty -> unit weights;
/// otherwise n positive finite weights (typically 1/sigma^2). When dof = 0 and scaling is
/// kResidualVariance the covariance and standard errors are NaN.
/// Throws std::invalid_argument on size mismatch, n < p, bad weights or rank deficiency.
LeastSquaresFit least_squares(const Eigen::MatrixXd& X, const Eigen::VectorXd& y,
                              const Eigen::VectorXd& weights = Eigen::VectorXd(),
                              CovarianceScaling scaling = CovarianceScaling::kResidualVariance);

/// Straight line y = intercept + slope x by ordinary least squares.
struct LineFit {
  double slope = 0.0;
  double intercept = 0.0;
  double slope_stderr = 0.0;      ///< from s^2 (X^T X)^-1, s^2 = RSS / (n - 2); NaN when n = 2
  double intercept_stderr = 0.0;  ///< idem
  double r_squared = 0.0;
  int n = 0;
};

/// OLS line through (x, y); n >= 2 points and at least two distinct x, else
/// std::invalid_argument.
LineFit fit_line(const std::vector<double>& x, const std::vector<double>& y);

}  // namespace vibrobed::analysis

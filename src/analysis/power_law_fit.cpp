#include "vibrobed/analysis/power_law_fit.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "vibrobed/analysis/stats.hpp"

namespace vibrobed::analysis {

double PowerLaw::predict(double mass_ratio, double diameter_ratio) const {
  return k * std::pow(mass_ratio, alpha) * std::pow(diameter_ratio, beta);
}

PowerLawFit fit_power_law(const std::vector<DiffusionPoint>& points,
                          const PowerLawOptions& options) {
  PowerLawFit fit;
  fit.weighted = options.weighted;
  fit.absolute_sigma = options.weighted && options.absolute_sigma;

  std::vector<const DiffusionPoint*> used;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const DiffusionPoint& p = points[i];
    if (!(p.mass_ratio > 0.0 && std::isfinite(p.mass_ratio)) ||
        !(p.diameter_ratio > 0.0 && std::isfinite(p.diameter_ratio))) {
      throw std::invalid_argument("fit_power_law: point " + std::to_string(i) + " has mass ratio " +
                                  std::to_string(p.mass_ratio) + " and diameter ratio " +
                                  std::to_string(p.diameter_ratio) +
                                  "; both must be positive and finite");
    }
    if (!(p.D_m2ps > 0.0 && std::isfinite(p.D_m2ps))) {
      ++fit.excluded_nonpositive_D;
    } else if (options.weighted && !(p.D_stderr_m2ps > 0.0 && std::isfinite(p.D_stderr_m2ps))) {
      ++fit.excluded_bad_stderr;
    } else {
      used.push_back(&p);
    }
  }
  if (used.size() < 4) {
    throw std::invalid_argument(
        "fit_power_law: " + std::to_string(used.size()) + " usable points of " +
        std::to_string(points.size()) + " (" + std::to_string(fit.excluded_nonpositive_D) +
        " with D <= 0, " + std::to_string(fit.excluded_bad_stderr) +
        " without a positive D_stderr); need at least 4 to fit k, alpha, beta with errors");
  }

  const auto n = static_cast<Eigen::Index>(used.size());
  Eigen::MatrixXd X(n, 3);
  Eigen::VectorXd y(n), w;
  if (options.weighted) w.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const DiffusionPoint& p = *used[static_cast<std::size_t>(i)];
    X(i, 0) = 1.0;
    X(i, 1) = std::log(p.mass_ratio);
    X(i, 2) = std::log(p.diameter_ratio);
    y[i] = std::log(p.D_m2ps);
    if (options.weighted) {
      const double sigma_ln_D = p.D_stderr_m2ps / p.D_m2ps;
      w[i] = 1.0 / (sigma_ln_D * sigma_ln_D);
    }
  }
  LeastSquaresFit ls;
  try {
    ls = least_squares(
        X, y, w,
        fit.absolute_sigma ? CovarianceScaling::kAbsolute : CovarianceScaling::kResidualVariance);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(
        std::string("fit_power_law: the points do not determine k, alpha and beta (need at "
                    "least two distinct masses and two distinct diameters): ") +
        e.what());
  }

  fit.ln_k = ls.coefficients[0];
  fit.law.k = std::exp(fit.ln_k);
  fit.law.alpha = ls.coefficients[1];
  fit.law.beta = ls.coefficients[2];
  fit.covariance = ls.covariance;
  fit.ln_k_stderr = ls.stderrs[0];
  fit.k_stderr = fit.law.k * fit.ln_k_stderr;
  fit.alpha_stderr = ls.stderrs[1];
  fit.beta_stderr = ls.stderrs[2];
  fit.r_squared = ls.r_squared;
  fit.reduced_chi_square = ls.residual_variance;
  fit.n = ls.n;
  return fit;
}

}  // namespace vibrobed::analysis

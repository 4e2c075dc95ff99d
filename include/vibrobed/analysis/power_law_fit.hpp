// The diffusivity law D = k (m/m0)^alpha (d/d0)^beta (paper Eq. 8), fitted by least squares
// in log space: ln D = ln k + alpha ln(m/m0) + beta ln(d/d0).
#pragma once

#include <Eigen/Core>
#include <vector>

namespace vibrobed::analysis {

/// D = k (m/m0)^alpha (d/d0)^beta. k has the units of D (m^2/s in the core).
struct PowerLaw {
  double k = 0.0;
  double alpha = 0.0;  ///< mass exponent
  double beta = 0.0;   ///< diameter exponent

  /// k * mass_ratio^alpha * diameter_ratio^beta
  double predict(double mass_ratio, double diameter_ratio) const;
};

/// One intruder type's measured diffusion coefficient.
struct DiffusionPoint {
  double mass_ratio = 1.0;      ///< m_I / m0, > 0
  double diameter_ratio = 1.0;  ///< d_I / d0, > 0
  double D_m2ps = 0.0;          ///< may be <= 0 from a noisy MSD: such points are excluded
  double D_stderr_m2ps = 0.0;   ///< used only by the weighted fit
};

struct PowerLawOptions {
  /// Weight each point by 1/sigma_lnD^2 with sigma_lnD = D_stderr / D (first-order error of
  /// ln D). Points whose D_stderr is not positive and finite are then excluded (and counted).
  bool weighted = false;
  /// Weighted fit only: true -> covariance (X^T W X)^-1, i.e. the D_stderr are trusted as
  /// absolute; false (default) -> scaled by the reduced chi^2, s^2 = sum w r^2 / (n - 3), which
  /// uses only the relative sizes of the errors and widens the errors when the law misfits.
  /// The unweighted fit always uses s^2 = RSS / (n - 3).
  bool absolute_sigma = false;
};

struct PowerLawFit {
  PowerLaw law;
  double ln_k = 0.0;
  double ln_k_stderr = 0.0;
  double k_stderr = 0.0;  ///< delta method: k * ln_k_stderr
  double alpha_stderr = 0.0;
  double beta_stderr = 0.0;
  /// Covariance of (ln k, alpha, beta), as scaled per PowerLawOptions.
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  double r_squared = 0.0;           ///< in ln D (weighted when weighted)
  double reduced_chi_square = 0.0;  ///< sum w r^2 / (n - 3); with unit weights = s^2 in ln D
  int n = 0;                        ///< points used
  int excluded_nonpositive_D = 0;   ///< points dropped because D <= 0 or not finite
  int excluded_bad_stderr = 0;      ///< weighted fit: dropped because D_stderr <= 0 or not finite
  bool weighted = false;
  bool absolute_sigma = false;
};

/// Fit Eq. 8. Throws std::invalid_argument when a mass or diameter ratio is not positive and
/// finite, when fewer than 4 usable points remain (3 parameters plus one degree of freedom
/// for the error estimate), or when the points do not determine both exponents (all masses or
/// all diameters equal).
PowerLawFit fit_power_law(const std::vector<DiffusionPoint>& points,
                          const PowerLawOptions& options = {});

}  // namespace vibrobed::analysis

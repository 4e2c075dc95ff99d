// Positional stability of an intruder near one trough (paper Eq. 9-10). Units are the
// caller's, consistently: f in Hz, lambda in m -> D in m^2/s (or cm and cm^2/s).
//
// DIFFERENCE FROM THE PAPER'S PRINTED FORMULA. The paper derives Eq. 9 as
// D <= (lambda/2)^2 / (2T) with T = 1/f (the bed's peaks alternate every container period),
// which is f lambda^2 / 8, and then prints "= f lambda / 8" -- a velocity, not a diffusivity
// (m/s, not m^2/s), whose verdict would change with the length unit (in SI every intruder of
// the paper's grid would be stable). We implement the derivation, D_max = f lambda^2 / 8, and
// Eq. 10 correspondingly as f lambda^2 / ((m/m0)^alpha (d/d0)^beta) >= 8 k. The right-hand
// side 8 k (= 152.8 cm^2/s for k = 19.1 cm^2/s) is unchanged.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "vibrobed/analysis/power_law_fit.hpp"

namespace vibrobed::analysis {

/// Eq. 9: the largest stable diffusivity, D_max = (lambda/2)^2 / (2 T) = f lambda^2 / 8, where
/// T = 1/f (see the note at the top). Throws std::invalid_argument unless f > 0, lambda > 0.
double max_stable_diffusion(double f_hz, double wavelength_m);

/// Eq. 9: D <= f lambda^2 / 8.
bool is_stable(double D_m2ps, double f_hz, double wavelength_m);

/// Right-hand side of Eq. 10: 8 k (k = 19.1 cm^2/s -> 152.8 cm^2/s).
double stability_threshold(double k);

/// Which diameters are stable at a given mass.
enum class StableSide {
  kBelow,       ///< beta > 0: stable for d/d0 <= diameter_ratio
  kAbove,       ///< beta < 0: stable for d/d0 >= diameter_ratio
  kEverywhere,  ///< beta == 0 and k m^alpha <= D_max
  kNowhere,     ///< beta == 0 and k m^alpha > D_max
};

/// The boundary of the stable region at one mass ratio, where law.predict(m, d) = D_max.
struct StabilityBoundary {
  double mass_ratio = 1.0;
  double diameter_ratio = 0.0;  ///< (D_max / (k m^alpha))^(1/beta); NaN when beta == 0
  StableSide side = StableSide::kBelow;
};

/// Boundary of Eq. 10 at mass ratio m: d = (f lambda^2 / (8 k m^alpha))^(1/beta). Throws
/// std::invalid_argument unless k > 0 and m > 0 (and f, lambda as above).
StabilityBoundary stability_boundary(const PowerLaw& law, double f_hz, double wavelength_m,
                                     double mass_ratio);

/// The law's prediction and the stability verdict on a (mass, diameter) grid, with the
/// boundary at each mass.
struct StabilityMap {
  std::vector<double> mass_ratio;      ///< rows
  std::vector<double> diameter_ratio;  ///< columns
  double f_hz = 0.0;
  double wavelength_m = 0.0;
  double D_max_m2ps = 0.0;                                     ///< f lambda^2 / 8
  Eigen::MatrixXd predicted_D_m2ps;                            ///< (mass, diameter)
  Eigen::Matrix<bool, Eigen::Dynamic, Eigen::Dynamic> stable;  ///< predicted_D <= D_max
  std::vector<StabilityBoundary> boundary;                     ///< one per mass
};

/// Throws std::invalid_argument for a non-positive mass or diameter ratio (and as above).
StabilityMap stability_map(const PowerLaw& law, double f_hz, double wavelength_m,
                           const std::vector<double>& mass_ratios,
                           const std::vector<double>& diameter_ratios);

}  // namespace vibrobed::analysis

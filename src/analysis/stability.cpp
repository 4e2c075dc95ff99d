#include "vibrobed/analysis/stability.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace vibrobed::analysis {

double max_stable_diffusion(double f_hz, double wavelength_m) {
  if (!(f_hz > 0.0 && std::isfinite(f_hz)) ||
      !(wavelength_m > 0.0 && std::isfinite(wavelength_m))) {
    throw std::invalid_argument("max_stable_diffusion: f = " + std::to_string(f_hz) +
                                " Hz and lambda = " + std::to_string(wavelength_m) +
                                " m must be positive and finite");
  }
  const double period_s = 1.0 / f_hz;
  const double half_wavelength_m = 0.5 * wavelength_m;
  return half_wavelength_m * half_wavelength_m / (2.0 * period_s);  // = f lambda^2 / 8
}

bool is_stable(double D_m2ps, double f_hz, double wavelength_m) {
  return D_m2ps <= max_stable_diffusion(f_hz, wavelength_m);
}

double stability_threshold(double k) {
  return 8.0 * k;
}

StabilityBoundary stability_boundary(const PowerLaw& law, double f_hz, double wavelength_m,
                                     double mass_ratio) {
  if (!(law.k > 0.0) || !(mass_ratio > 0.0)) {
    throw std::invalid_argument("stability_boundary: k = " + std::to_string(law.k) +
                                " and mass ratio = " + std::to_string(mass_ratio) +
                                " must be positive");
  }
  // k m^alpha d^beta <= D_max  <=>  d^beta <= R with R = D_max / (k m^alpha) > 0.
  const double R =
      max_stable_diffusion(f_hz, wavelength_m) / (law.k * std::pow(mass_ratio, law.alpha));
  StabilityBoundary b;
  b.mass_ratio = mass_ratio;
  if (law.beta == 0.0) {
    b.diameter_ratio = std::numeric_limits<double>::quiet_NaN();
    b.side = R >= 1.0 ? StableSide::kEverywhere : StableSide::kNowhere;
  } else {
    b.diameter_ratio = std::pow(R, 1.0 / law.beta);
    b.side = law.beta > 0.0 ? StableSide::kBelow : StableSide::kAbove;
  }
  return b;
}

StabilityMap stability_map(const PowerLaw& law, double f_hz, double wavelength_m,
                           const std::vector<double>& mass_ratios,
                           const std::vector<double>& diameter_ratios) {
  StabilityMap map;
  map.mass_ratio = mass_ratios;
  map.diameter_ratio = diameter_ratios;
  map.f_hz = f_hz;
  map.wavelength_m = wavelength_m;
  map.D_max_m2ps = max_stable_diffusion(f_hz, wavelength_m);
  for (double d : diameter_ratios) {
    if (!(d > 0.0)) {
      throw std::invalid_argument("stability_map: diameter ratio " + std::to_string(d) +
                                  " must be positive");
    }
  }
  const auto rows = static_cast<Eigen::Index>(mass_ratios.size());
  const auto cols = static_cast<Eigen::Index>(diameter_ratios.size());
  map.predicted_D_m2ps.resize(rows, cols);
  map.stable.resize(rows, cols);
  for (Eigen::Index i = 0; i < rows; ++i) {
    const double m = mass_ratios[static_cast<std::size_t>(i)];
    map.boundary.push_back(stability_boundary(law, f_hz, wavelength_m, m));
    for (Eigen::Index j = 0; j < cols; ++j) {
      const double D = law.predict(m, diameter_ratios[static_cast<std::size_t>(j)]);
      map.predicted_D_m2ps(i, j) = D;
      map.stable(i, j) = D <= map.D_max_m2ps;
    }
  }
  return map;
}

}  // namespace vibrobed::analysis

// Eq. 9-10 with the paper's numbers.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "vibrobed/analysis/stability.hpp"

namespace va = vibrobed::analysis;

TEST(Stability, PapersThresholdAndEq9) {
  // k = 19.1 cm^2/s -> 8k = 152.8 cm^2/s (paper Eq. 10)
  EXPECT_NEAR(va::stability_threshold(19.1), 152.8, 1e-12);
  EXPECT_NEAR(va::stability_threshold(19.1e-4), 152.8e-4, 1e-16);
  // Eq. 9 as derived: (lambda/2)^2 / (2T) with T = 1/f, i.e. f lambda^2 / 8 (the paper's
  // printed f lambda / 8 is not a diffusivity; see stability.hpp).
  const double f = 10.0, lambda = 0.045;  // Hz, m (W = 30 d0, one wavelength)
  const double T = 1.0 / f;
  const double D_max = f * lambda * lambda / 8.0;
  EXPECT_NEAR(va::max_stable_diffusion(f, lambda), (lambda / 2) * (lambda / 2) / (2.0 * T), 1e-18);
  EXPECT_NEAR(va::max_stable_diffusion(f, lambda), D_max, 1e-18);
  // the same in cm: the verdict does not depend on the length unit
  EXPECT_NEAR(va::max_stable_diffusion(f, 100.0 * lambda), 1e4 * D_max, 1e-12);
  EXPECT_TRUE(va::is_stable(D_max, f, lambda));
  EXPECT_TRUE(va::is_stable(0.99 * D_max, f, lambda));
  EXPECT_FALSE(va::is_stable(1.01 * D_max, f, lambda));
  EXPECT_THROW(va::max_stable_diffusion(0.0, lambda), std::invalid_argument);
  EXPECT_THROW(va::max_stable_diffusion(f, -1.0), std::invalid_argument);
}

TEST(Stability, BoundaryPointsSatisfyTheEquality) {
  const double f = 10.0, lambda = 0.06;
  const double D_max = f * lambda * lambda / 8.0;
  for (const va::PowerLaw& law :
       {va::PowerLaw{19.1e-4, -0.74, 0.37}, va::PowerLaw{19.1e-4, -0.5, -0.5},
        va::PowerLaw{1e-2, 0.3, 2.0}}) {
    for (double m : {0.5, 1.0, 2.0, 4.0, 8.0, 16.0}) {
      const va::StabilityBoundary b = va::stability_boundary(law, f, lambda, m);
      EXPECT_NEAR(law.predict(m, b.diameter_ratio) / D_max, 1.0, 1e-12);
      // Eq. 10's own form at the boundary: f lambda^2 / (m^alpha d^beta) = 8 k
      EXPECT_NEAR(
          f * lambda * lambda / (std::pow(m, law.alpha) * std::pow(b.diameter_ratio, law.beta)),
          va::stability_threshold(law.k), 1e-12 * va::stability_threshold(law.k));
      EXPECT_EQ(b.side, law.beta > 0 ? va::StableSide::kBelow : va::StableSide::kAbove);
      // just inside and just outside
      const double inside = b.side == va::StableSide::kBelow ? 0.99 : 1.01;
      EXPECT_TRUE(va::is_stable(law.predict(m, inside * b.diameter_ratio), f, lambda));
      EXPECT_FALSE(va::is_stable(law.predict(m, b.diameter_ratio / inside), f, lambda));
    }
  }
}

TEST(Stability, ZeroDiameterExponent) {
  const va::PowerLaw law{1e-3, -1.0, 0.0};
  // D = 1e-3 / m; D_max = 10 * 0.04^2 / 8 = 2e-3 -> stable iff m >= 0.5
  const auto yes = va::stability_boundary(law, 10.0, 0.04, 0.51);
  EXPECT_EQ(yes.side, va::StableSide::kEverywhere);
  EXPECT_TRUE(std::isnan(yes.diameter_ratio));
  EXPECT_EQ(va::stability_boundary(law, 10.0, 0.04, 0.49).side, va::StableSide::kNowhere);
  EXPECT_THROW(va::stability_boundary(va::PowerLaw{0.0, 1.0, 1.0}, 10.0, 0.04, 1.0),
               std::invalid_argument);
}

TEST(Stability, MapAgreesWithEq10OnThePapersGrid) {
  const va::PowerLaw law{19.1, -0.74, 0.37};  // cm^2/s, as in the paper
  const double f = 10.0, lambda = 5.0;        // Hz, cm: D_max = 31.25 cm^2/s
  std::vector<double> masses{1, 2, 4, 8}, diameters;
  for (int d = 1; d <= 23; d += 2) diameters.push_back(d);
  const va::StabilityMap map = va::stability_map(law, f, lambda, masses, diameters);
  ASSERT_EQ(map.predicted_D_m2ps.rows(), 4);
  ASSERT_EQ(map.predicted_D_m2ps.cols(), 12);
  ASSERT_EQ(map.boundary.size(), 4u);
  EXPECT_DOUBLE_EQ(map.D_max_m2ps, f * lambda * lambda / 8.0);
  int stable = 0;
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 12; ++j) {
      const double m = masses[i], d = diameters[j];
      const bool eq10 = f * lambda * lambda / (std::pow(m, -0.74) * std::pow(d, 0.37)) >= 152.8;
      EXPECT_EQ(map.stable(i, j), eq10) << "m = " << m << ", d = " << d;
      EXPECT_EQ(map.stable(i, j), d <= map.boundary[i].diameter_ratio);
      stable += map.stable(i, j);
    }
  }
  EXPECT_GT(stable, 0);  // the chosen lambda cuts through the grid
  EXPECT_LT(stable, 48);
  EXPECT_THROW(va::stability_map(law, f, lambda, masses, {0.0}), std::invalid_argument);
}

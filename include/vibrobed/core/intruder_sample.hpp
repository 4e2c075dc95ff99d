// The intruder as it is measured: one sample of the quantities the node publishes on
// ~intruder/state, the trial files store and `vibrobed analyze` reads (unwrapped x, the type
// ratios, the bottom height). Computed in one place, here, for the node, the bags and H5MD.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "vibrobed/core/engine.hpp"
#include "vibrobed/core/types.hpp"

namespace vibrobed {

/// The intruder's state at one instant, on the simulated clock. Frame "bed": x along the
/// floor from the left wall / periodic seam, y up from the floor's mean height.
struct IntruderSample {
  double t_s = 0.0;      ///< simulated time of the sample [s]
  bool present = false;  ///< false before the insertion (every other field then zero)
  std::uint32_t trial = 0;
  std::int32_t id = -1;        ///< the intruder's id (Engine::intruders()); -1 when absent
  double x_m = 0.0;            ///< wrapped into [0, W)
  double x_unwrapped_m = 0.0;  ///< periodic images unwrapped: x + image_x W
  double y_m = 0.0;
  double vx_mps = 0.0, vy_mps = 0.0;
  double theta_rad = 0.0, omega_radps = 0.0;
  double diameter_ratio = 0.0;   ///< d_I / d0
  double mass_ratio = 0.0;       ///< m_I / m0
  double bottom_height_m = 0.0;  ///< y - d_I / 2
  double inserted_at_s = 0.0;    ///< simulated time of the insertion [s]
};

/// The sample of `intruder` (empty: present = false, every field zero) in a box of width
/// width_m (periodic_x: x is unwrapped by the images crossed), with the ratios taken against
/// the granules' d0 and m0. t_s and inserted_at_s are the caller's clock.
IntruderSample intruder_sample(const std::optional<DiskState>& intruder, double width_m,
                               bool periodic_x, double granule_diameter_m, double granule_mass_kg,
                               double t_s, double inserted_at_s);

/// The engine's first intruder (lowest id present) at engine.time().
IntruderSample intruder_sample(const Engine& engine, std::uint32_t trial = 0);

/// Every intruder present at engine.time(), by id.
std::vector<IntruderSample> intruder_samples(const Engine& engine, std::uint32_t trial = 0);

}  // namespace vibrobed

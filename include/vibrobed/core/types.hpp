// Basic types of the vibrobed core. SI units throughout: m, s, kg, rad.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>

namespace vibrobed {

using Vec2 = Eigen::Vector2d;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPi = 3.14159265358979323846;

/// A disk as seen from outside the engine, at one instant.
struct DiskState {
  Vec2 position_m{0.0, 0.0};    ///< centre; x wrapped into [0, W) for periodic boxes
  Vec2 velocity_mps{0.0, 0.0};  ///< centre velocity
  double theta_rad = 0.0;       ///< rotation angle
  double omega_radps = 0.0;     ///< angular velocity (counter-clockwise positive)
  double radius_m = 0.0;
  double mass_kg = 0.0;
  double inertia_kgm2 = 0.0;  ///< moment of inertia about the centre
  std::int64_t image_x = 0;   ///< periodic images crossed: unwrapped x = x + image_x * W
  bool intruder = false;
  std::int32_t intruder_id = -1;  ///< the intruder's id (Engine::intruders()); -1: a granule
};

}  // namespace vibrobed

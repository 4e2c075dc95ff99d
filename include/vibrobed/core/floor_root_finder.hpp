// The floor root finder: the earliest contact of a falling disk with the vibrated floor.
//
// The gap h(t) = y(t) - r - y_f(t) is a parabola minus a sinusoid. Its second derivative is
// bounded, |h''| <= M = g + max |y_f''| (A omega^2 when steady; FloorMotion::max_accel() for a
// ramp), so from any instant tau the lower bound
//   h(tau + s) >= h(tau) + h'(tau) s - M s^2 / 2
// stays positive for s < s* = (h' + sqrt(h'^2 + 2 M h)) / M. Stepping by s* therefore can never
// jump over a root, however grazing ("conservative advancement"); near a transversal root the
// steps converge quadratically. A contact is declared when h <= tolerance while closing
// (h' < 0), or when resting (h' ~ 0) on a floor pushing up (h'' < 0), or when closing with a
// gap below what one step of the time's rounding resolves (|h'| 1e-15 (1 + t)).
// The same search finds a moving side wall (horizontal shaking): the "height" is then x or
// -x, gravity 0, and the wall position sign * x_c(t) + offset.
#pragma once

#include <limits>

#include "vibrobed/core/floor_motion.hpp"

namespace vibrobed {

struct FloorContact {
  double time_s = 0.0;  ///< absolute contact time [s] (only when found)
  bool found = false;
  bool below_floor = false;  ///< the disk was already below the floor by more than the tolerance
  int iterations = 0;
};

struct FloorQuery {
  double t_now_s;  ///< start of the search [s]
  double y_m;      ///< disk centre height at t_now [m]
  double vy_mps;   ///< disk vertical velocity at t_now [m/s]
  double radius_m;
  double gravity_mps2;         ///< g >= 0
  double t_max_s;              ///< end of the search window [s]; no contact is reported after it
  double tolerance_m = 1e-12;  ///< gap at which contact is declared [m]
  int max_iterations = 100000;
  /// Floor height and velocity at t_now when the caller has them (the engine computes them
  /// once per event for every disk it re-predicts); NaN: computed here.
  double floor_y_now_m = std::numeric_limits<double>::quiet_NaN();
  double floor_vy_now_mps = std::numeric_limits<double>::quiet_NaN();
  /// The boundary is at motion_sign * floor.y(t) + motion_offset_m (1 and 0: the floor).
  double motion_sign = 1.0;
  double motion_offset_m = 0.0;
};

/// Earliest contact in [t_now, t_max]. Never later than the true first contact; never a
/// contact where the gap exceeds the tolerance or, closing fast, |h'| 1e-15 (1 + t). If
/// max_iterations is reached, the result is not found and `time_s` holds the instant up to which no
/// contact is guaranteed (the caller re-asks from there).
FloorContact earliest_floor_contact(const FloorQuery& q, const FloorMotion& floor);

}  // namespace vibrobed

#include "vibrobed/core/floor_root_finder.hpp"

#include <algorithm>
#include <cmath>

namespace vibrobed {

FloorContact earliest_floor_contact(const FloorQuery& q, const FloorMotion& floor) {
  FloorContact out;
  const double g = q.gravity_mps2;
  // Safety margin on the curvature bound covers rounding in h's evaluation.
  const double m_bound = (g + floor.max_accel()) * (1.0 + 1e-9) + 1e-12;
  const double jerk = floor.max_jerk();

  // Cheap rejection: the disk's height is concave in time, so its minimum over the window is
  // at an end; the floor never rises above its largest amplitude.
  const double window = q.t_max_s - q.t_now_s;
  if (!(window >= 0.0)) return out;
  const double sign = q.motion_sign, offset = q.motion_offset_m;
  const double y_end = q.y_m + q.vy_mps * window - 0.5 * g * window * window;
  const double top = offset + floor.max_amplitude() + q.radius_m + q.tolerance_m;
  if (q.y_m > top && y_end > top) {
    out.time_s = q.t_max_s;
    return out;
  }

  double tau = 0.0;  // time since t_now
  for (int it = 0; it < q.max_iterations; ++it) {
    out.iterations = it + 1;
    const double t = q.t_now_s + tau;
    const bool first = it == 0 && !std::isnan(q.floor_y_now_m);
    double yf = q.floor_y_now_m, vf = q.floor_vy_now_mps;
    if (!first) {
      floor.position_velocity(t, yf, vf);
      yf = sign * yf + offset;
      vf *= sign;
    }
    const double h = q.y_m + q.vy_mps * tau - 0.5 * g * tau * tau - q.radius_m - yf;
    const double hd = q.vy_mps - g * tau - vf;
    if (h <= q.tolerance_m) {
      const double hdd = -g - sign * floor.ay(t);
      // Below the floor and not closing counts only while the gap cannot open: a disk left at
      // the velocity of a receding floor 1e-14 m below it (a jammed cluster's rounding) was
      // found in contact at the same instant over and over (the collision does nothing).
      if (hd < 0.0 || (hd == 0.0 && hdd < 0.0) ||
          (h < -q.tolerance_m && (hd < 0.0 || (hd == 0.0 && hdd <= 0.0)))) {
        out.found = true;
        out.below_floor = h < -q.tolerance_m;
        out.time_s = t;
        return out;
      }
    }
    double step;
    const double hp = std::max(h, 0.0);
    if (m_bound > 0.0) {
      // Smallest positive root of hp + hd s - M s^2 / 2, in the form that does not cancel.
      const double root = std::sqrt(hd * hd + 2.0 * m_bound * hp);
      step = hd >= 0.0 ? (hd + root) / m_bound : 2.0 * hp / (root - hd);
    } else {
      step = hd < 0.0 ? hp / -hd : 1e300;
    }
    if (!(step > 0.0) || step < 1e-15 * (1.0 + std::abs(t))) {
      // Closing, with a gap above the tolerance that the time grid cannot resolve (a fast
      // floor: at 12.8 m/s one step of t's rounding is 1.4e-14 m): the contact is now. The
      // branch below would have jumped over it (found by the never-stops property: the floor
      // rising at 19 m/s passed through a disk).
      if (hd < 0.0) {
        out.found = true;
        out.time_s = t;
        return out;
      }
      // Resting and receding at once (h ~ 0, h' ~ 0): the floor is decelerating faster than
      // gravity (h'' >= 0). A third-order bound keeps h'' >= 0, hence h >= 0, for
      // s < hdd / jerk; otherwise take the smallest representable step forward.
      const double hdd = -g - sign * floor.ay(t);
      step = (jerk > 0.0 && hdd > 0.0) ? 0.5 * hdd / jerk : 0.0;
      step = std::max(step, 4e-15 * (1.0 + std::abs(t)));
    }
    tau += step;
    if (q.t_now_s + tau > q.t_max_s) {
      out.time_s = q.t_max_s;
      return out;
    }
  }
  out.time_s = q.t_now_s + tau;
  return out;
}

}  // namespace vibrobed

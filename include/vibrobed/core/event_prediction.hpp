// Event prediction for ballistic disks (inline: every prediction calls them): all disks feel the
// same gravity, so a pair's relative motion is linear and its contact time is a quadratic's root; a
// disk's height is a parabola, so ceiling and cell-row crossings are quadratics too; x is linear.
// Every function returns the time from now [s] (>= 0), or kInf when the event never happens. The
// vibrated floor (a sinusoid against a parabola) is in floor_root_finder.hpp.
#pragma once

#include <cmath>

#include "vibrobed/core/types.hpp"

namespace vibrobed {

/// A pair closing slower than kSlowestClosingRate_per_s x sigma (1.5e-13 m/s for two 1.5 mm
/// disks) is at rest against each other, not colliding: a plastic contact in a jammed solid
/// (engine_jam.cpp) leaves its pair at a relative speed of round-off (~1e-17 m/s), and a
/// collision at that speed would repeat at once. Such a pair may overlap by at most
/// 1e-10 sigma per second until either disk's next event.
constexpr double kSlowestClosingRate_per_s = 1e-10;

/// Earliest tau >= 0 with |dr + dv tau| = sigma while closing, where dr = r_b - r_a and
/// dv = v_b - v_a now. A pair that is not closing (dr.dv >= 0, or closing slower than the
/// rate above) never collides, even when it overlaps slightly (floating-point overlap after
/// a collision is ignored while receding). A pair that overlaps or touches and is closing
/// collides now (tau = 0): `*repair` is set to true when it overlaps (|dr| < sigma), so the
/// caller can count it.
inline double pair_contact_time(const Vec2& dr, const Vec2& dv, double sigma,
                                bool* repair = nullptr) {
  if (repair) *repair = false;
  const double b = dr.dot(dv);
  // Receding, tangential, or closing at round-off speed: never closes. (b ~ -|dr| v_close.)
  if (b >= -kSlowestClosingRate_per_s * sigma * sigma) return kInf;
  const double c = dr.squaredNorm() - sigma * sigma;
  if (c <= 0.0) {  // touching or overlapping, and closing: collide now
    if (repair && c < 0.0) *repair = true;
    return 0.0;
  }
  const double a = dv.squaredNorm();
  const double disc = b * b - a * c;
  if (disc <= 0.0) return kInf;  // misses (or grazes without pushing)
  // Stable form of (-b - sqrt(disc)) / a: no cancellation for nearly-grazing pairs.
  return c / (-b + std::sqrt(disc));
}

/// y(tau) = y0 + vy tau - g tau^2 / 2 (g >= 0). Earliest tau > 0 at which y rises through
/// `level` (level above y0, moving up). kInf when it never reaches the level.
inline double parabola_rise_time(double y0, double vy, double g, double level) {
  const double dy = level - y0;
  if (dy <= 0.0) return vy > 0.0 ? 0.0 : kInf;
  if (vy <= 0.0) return kInf;
  const double disc = vy * vy - 2.0 * g * dy;
  if (disc < 0.0) return kInf;               // apex below the level
  return 2.0 * dy / (vy + std::sqrt(disc));  // smaller root, cancellation-free
}

/// The time at which y(tau) falls through `level` (the later root of y(tau) = level), or
/// kInf when it never does (g = 0 and vy > 0). At or below the level and moving down (a disk
/// that round-off left just below its cell's bottom): 0, cross now. Below the level and
/// rising: the fall after reaching it, or kInf when it never reaches the level.
inline double parabola_fall_time(double y0, double vy, double g, double level) {
  const double dy = level - y0;  // negative when above the level
  if (g <= 0.0) {
    if (vy >= 0.0) return kInf;
    return dy >= 0.0 ? 0.0 : dy / vy;
  }
  if (dy >= 0.0 && vy <= 0.0) return 0.0;  // at or below the level, moving down: crossing now
  const double disc = vy * vy - 2.0 * g * dy;
  if (disc < 0.0) return kInf;  // below the level, rising, and never reaches it
  const double s = std::sqrt(disc);
  // Larger root (vy + s) / g, written without cancellation when vy < 0.
  const double tau = vy >= 0.0 ? (vy + s) / g : -2.0 * dy / (s - vy);
  if (dy > 0.0 && !(tau > 0.0)) return kInf;
  return tau > 0.0 ? tau : 0.0;
}

/// Linear motion x(tau) = x0 + vx tau: time until x reaches `level`, for a level ahead in
/// the direction of vx; 0 when x is already at or past the level in that direction (round-off
/// after a crossing: cross now); kInf when vx = 0.
inline double linear_time_to(double x0, double vx, double level) {
  const double dx = level - x0;
  if (vx > 0.0) return dx <= 0.0 ? 0.0 : dx / vx;
  if (vx < 0.0) return dx >= 0.0 ? 0.0 : dx / vx;
  return kInf;
}

}  // namespace vibrobed

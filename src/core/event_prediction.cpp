#include "vibrobed/core/event_prediction.hpp"

#include <cmath>

namespace vibrobed {

double pair_contact_time(const Vec2& dr, const Vec2& dv, double sigma, bool* repair) {
  if (repair) *repair = false;
  const double b = dr.dot(dv);
  if (b >= 0.0) return kInf;  // receding or tangential: never closes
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

double parabola_rise_time(double y0, double vy, double g, double level) {
  const double dy = level - y0;
  if (dy <= 0.0) return vy > 0.0 ? 0.0 : kInf;
  if (vy <= 0.0) return kInf;
  const double disc = vy * vy - 2.0 * g * dy;
  if (disc < 0.0) return kInf;  // apex below the level
  return 2.0 * dy / (vy + std::sqrt(disc));  // smaller root, cancellation-free
}

double parabola_fall_time(double y0, double vy, double g, double level) {
  const double dy = level - y0;  // negative when above the level
  if (g <= 0.0) {
    if (vy >= 0.0) return kInf;
    return dy >= 0.0 ? 0.0 : dy / vy;
  }
  const double disc = vy * vy - 2.0 * g * dy;
  if (disc < 0.0) return kInf;  // below the level and never reaches it
  const double s = std::sqrt(disc);
  // Larger root (vy + s) / g, written without cancellation when vy < 0.
  const double tau = vy >= 0.0 ? (vy + s) / g : -2.0 * dy / (s - vy);
  if (dy > 0.0 && !(tau > 0.0)) return kInf;
  return tau > 0.0 ? tau : 0.0;
}

double linear_time_to(double x0, double vx, double level) {
  const double dx = level - x0;
  if (vx > 0.0) return dx <= 0.0 ? 0.0 : dx / vx;
  if (vx < 0.0) return dx >= 0.0 ? 0.0 : dx / vx;
  return kInf;
}

}  // namespace vibrobed

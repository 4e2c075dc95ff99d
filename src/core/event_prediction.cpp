#include "vibrobed/core/event_prediction.hpp"

#include <cmath>

namespace vibrobed {

double parabola_rise_time(double y0, double vy, double g, double level) {
  const double dy = level - y0;
  if (dy <= 0.0) return vy > 0.0 ? 0.0 : kInf;
  if (vy <= 0.0) return kInf;
  const double disc = vy * vy - 2.0 * g * dy;
  if (disc < 0.0) return kInf;               // apex below the level
  return 2.0 * dy / (vy + std::sqrt(disc));  // smaller root, cancellation-free
}

double parabola_fall_time(double y0, double vy, double g, double level) {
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

}  // namespace vibrobed

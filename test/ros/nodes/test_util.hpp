// Helpers shared by the rostest nodes: waiting on the wall clock, and measuring the floor's
// motion from ~bed_state samples.
#pragma once

#include <chrono>
#include <cmath>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include <ros/ros.h>

namespace vibrobed_test {

constexpr double kPi = 3.14159265358979323846;

/// Polls `done` every 10 ms of wall time until it holds or `timeout_s` passes.
inline bool wait_until(const std::function<bool()>& done, double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < deadline) {
    if (done()) return true;
    if (!ros::ok()) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return done();
}

inline void sleep_wall(double seconds) {
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
}

/// One floor sample of ~bed_state, with the values the node reports.
struct FloorSample {
  double t = 0.0;  ///< stamp [s]
  double y = 0.0, vy = 0.0;
  double frequency_hz = 0.0, gamma = 0.0, amplitude_m = 0.0;
};

/// Frequency and amplitude measured from floor samples of one sinusoid
/// y = -A cos(phi), vy = A w sin(phi): every sample obeys y^2 = A^2 - vy^2 / w^2, a straight
/// line in (vy^2, y^2) fitted by least squares. Needs samples at several phases.
struct FloorFit {
  bool ok = false;
  double frequency_hz = 0.0;
  double amplitude_m = 0.0;
  std::size_t samples = 0;
};

inline FloorFit fit_floor(const std::vector<FloorSample>& samples) {
  FloorFit fit;
  fit.samples = samples.size();
  if (samples.size() < 3) return fit;
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  const double n = static_cast<double>(samples.size());
  for (const FloorSample& s : samples) {
    const double x = s.vy * s.vy, y = s.y * s.y;
    sx += x;
    sy += y;
    sxx += x * x;
    sxy += x * y;
  }
  const double det = n * sxx - sx * sx;
  if (!(std::abs(det) > 0.0)) return fit;
  const double slope = (n * sxy - sx * sy) / det;  // -1 / w^2
  const double intercept = (sy - slope * sx) / n;  // A^2
  if (!(slope < 0.0) || !(intercept > 0.0)) return fit;
  fit.ok = true;
  fit.frequency_hz = 1.0 / std::sqrt(-slope) / (2.0 * kPi);
  fit.amplitude_m = std::sqrt(intercept);
  return fit;
}

inline std::vector<FloorSample> between(const std::vector<FloorSample>& all, double t0, double t1) {
  std::vector<FloorSample> out;
  for (const FloorSample& s : all)
    if (s.t >= t0 && s.t <= t1) out.push_back(s);
  return out;
}

}  // namespace vibrobed_test

// The vibrated floor, Eq. 6: y_f(t) = -A cos(phi(t)), phi(t) = phase0 + omega (t - t0),
// A = Gamma g / omega^2. Changes of frequency or amplitude are applied only where cos(phi)
// = 0 (the floor at its mean height), so the floor position never jumps and the phase stays
// continuous; see Engine::request_vibration.
#pragma once

#include <cmath>

namespace vibrobed {

struct FloorMotion {
  double amplitude_m = 0.0;  ///< A [m]
  double omega_radps = 0.0;  ///< 2 pi f [rad/s]
  double phase0_rad = 0.0;   ///< phase at t0
  double t0_s = 0.0;         ///< reference time of phase0 [s]

  double phase(double t) const { return phase0_rad + omega_radps * (t - t0_s); }
  double y(double t) const { return -amplitude_m * std::cos(phase(t)); }
  double vy(double t) const { return amplitude_m * omega_radps * std::sin(phase(t)); }
  double ay(double t) const { return amplitude_m * omega_radps * omega_radps * std::cos(phase(t)); }
  /// Bound on |y_f''| over all t: A omega^2 (= Gamma g).
  double max_accel() const { return amplitude_m * omega_radps * omega_radps; }
  /// Bound on |y_f'''|: A omega^3.
  double max_jerk() const { return max_accel() * omega_radps; }
  double frequency_hz() const { return omega_radps / (2.0 * 3.14159265358979323846); }
  /// Gamma = A omega^2 / g.
  double gamma(double g) const { return g > 0.0 ? max_accel() / g : 0.0; }
};

}  // namespace vibrobed

// The motion of one vibrated axis: the floor's height (Eq. 6) or the container's horizontal
// displacement. One segment of it:
//   u(t) = -A(t) cos(phi(t)),  phi(t) = phase0 + omega0 tau + alpha tau^2 / 2,  tau = t - t0,
//   A(t) = A0 + dA S(tau / T),  S(s) = 3 s^2 - 2 s^3  (smoothstep; A = A0 + dA for tau >= T).
// A steady segment has alpha = dA = 0. A ramp (T > 0) is a linear chirp of the angular
// frequency, omega(t) = omega0 + alpha tau, with a smoothstep of the amplitude: phi, phi' and
// A, A' are continuous at both ends, so u and u' never jump (docs/engine.md "Vibration
// protocols"). The horizontal axis writes x_c = A_x sin(psi) as -A_x cos(psi + pi/2).
// max_accel() and max_jerk() bound |u''| and |u'''| over the whole segment: the floor root
// finder's conservative steps rely on them.
#pragma once

#include <algorithm>
#include <cmath>

namespace vibrobed {

struct FloorMotion {
  double amplitude_m = 0.0;        ///< A0 [m]
  double omega_radps = 0.0;        ///< omega0 = 2 pi f at t0 [rad/s]
  double phase0_rad = 0.0;         ///< phase at t0
  double t0_s = 0.0;               ///< start of the segment [s]
  double alpha_radps2 = 0.0;       ///< chirp rate d omega / dt during the ramp [rad/s^2]
  double delta_amplitude_m = 0.0;  ///< dA: amplitude change over the ramp [m]
  double ramp_s = 0.0;             ///< T: ramp length [s]; 0: steady

  bool ramping() const { return ramp_s > 0.0; }
  double ramp_end_s() const { return t0_s + ramp_s; }
  double phase(double t) const {
    const double tau = t - t0_s;
    return phase0_rad + omega_radps * tau + 0.5 * alpha_radps2 * tau * tau;
  }
  /// phi'(t) [rad/s].
  double omega(double t) const { return omega_radps + alpha_radps2 * (t - t0_s); }
  /// A(t) and its first three derivatives (zero outside the ramp).
  double amplitude(double t) const {
    if (!ramping()) return amplitude_m;
    const double s = std::clamp((t - t0_s) / ramp_s, 0.0, 1.0);
    return amplitude_m + delta_amplitude_m * s * s * (3.0 - 2.0 * s);
  }
  double amplitude_rate(double t) const {
    if (!ramping()) return 0.0;
    const double s = std::clamp((t - t0_s) / ramp_s, 0.0, 1.0);
    return delta_amplitude_m * 6.0 * s * (1.0 - s) / ramp_s;
  }
  double amplitude_accel(double t) const {
    if (!ramping()) return 0.0;
    const double s = std::clamp((t - t0_s) / ramp_s, 0.0, 1.0);
    return delta_amplitude_m * (6.0 - 12.0 * s) / (ramp_s * ramp_s);
  }

  /// u(t) and u'(t) together (one sincos on a steady segment: the root finder's inner loop).
  void position_velocity(double t, double& u, double& v) const {
    if (!ramping()) {
      const double p = phase0_rad + omega_radps * (t - t0_s);
      const double c = std::cos(p), s = std::sin(p);
      u = -amplitude_m * c;
      v = amplitude_m * omega_radps * s;
      return;
    }
    u = y(t);
    v = vy(t);
  }
  /// Never moves (A = 0 throughout): callers skip its trigonometry.
  bool still() const { return amplitude_m == 0.0 && delta_amplitude_m == 0.0; }

  // Steady segments take the short forms (one trigonometric call each, as before ramps).
  double y(double t) const {
    if (!ramping()) return -amplitude_m * std::cos(phase0_rad + omega_radps * (t - t0_s));
    return -amplitude(t) * std::cos(phase(t));
  }
  double vy(double t) const {
    if (!ramping())
      return amplitude_m * omega_radps * std::sin(phase0_rad + omega_radps * (t - t0_s));
    const double p = phase(t);
    return -amplitude_rate(t) * std::cos(p) + amplitude(t) * omega(t) * std::sin(p);
  }
  double ay(double t) const {
    if (!ramping())
      return amplitude_m * omega_radps * omega_radps *
             std::cos(phase0_rad + omega_radps * (t - t0_s));
    const double p = phase(t), w = omega(t), a = amplitude(t);
    const double c = std::cos(p), s = std::sin(p);
    return -amplitude_accel(t) * c + 2.0 * amplitude_rate(t) * w * s + a * alpha_radps2 * s +
           a * w * w * c;
  }

  /// Largest amplitude over the segment (S is monotone: A stays between its end values).
  double max_amplitude() const {
    if (!ramping()) return amplitude_m;
    return std::max(std::abs(amplitude_m), std::abs(amplitude_m + delta_amplitude_m));
  }
  double max_omega() const {
    return std::max(std::abs(omega_radps), std::abs(omega_radps + alpha_radps2 * ramp_s));
  }
  /// Bound on |u''| over the segment: steady A omega^2 (= Gamma g); during a ramp
  /// |A''| + 2 |A'| w + A |alpha| + A w^2 with |S'| <= 3/2, |S''| <= 6 (docs/engine.md).
  double max_accel() const {
    if (!ramping()) return amplitude_m * omega_radps * omega_radps;
    const double a = max_amplitude(), w = max_omega();
    const double da = std::abs(delta_amplitude_m), t = ramp_s;
    return 6.0 * da / (t * t) + 2.0 * 1.5 * da / t * w + a * std::abs(alpha_radps2) + a * w * w;
  }
  /// Bound on |u'''|: steady A omega^3; during a ramp |A'''| + 3 |A''| w + 3 |A'| |alpha| +
  /// 3 |A'| w^2 + 3 A w |alpha| + A w^3 with |S'''| = 12.
  double max_jerk() const {
    if (!ramping()) return amplitude_m * omega_radps * omega_radps * omega_radps;
    const double a = max_amplitude(), w = max_omega();
    const double da = std::abs(delta_amplitude_m), t = ramp_s, al = std::abs(alpha_radps2);
    const double a1 = 1.5 * da / t, a2 = 6.0 * da / (t * t), a3 = 12.0 * da / (t * t * t);
    return a3 + 3.0 * a2 * w + 3.0 * a1 * al + 3.0 * a1 * w * w + 3.0 * a * w * al + a * w * w * w;
  }
  /// Current frequency [Hz] and Gamma = A omega^2 / g at time t.
  double frequency_hz(double t) const { return omega(t) / (2.0 * 3.14159265358979323846); }
  double gamma(double g, double t) const {
    const double w = omega(t);
    return g > 0.0 ? amplitude(t) * w * w / g : 0.0;
  }
  /// Steady values (at t0; a ramp's start).
  double frequency_hz() const { return omega_radps / (2.0 * 3.14159265358979323846); }
  double gamma(double g) const {
    return g > 0.0 ? amplitude_m * omega_radps * omega_radps / g : 0.0;
  }
};

}  // namespace vibrobed

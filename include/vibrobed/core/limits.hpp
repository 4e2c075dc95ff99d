// The one set of limits: what the engine carries with its default collapse treatment
// (measured, docs/engine.md "Carried ranges"). The scene validator, Engine::request_vibration,
// Engine::request_intruder, the node's services and its dynamic_reconfigure callback all ask
// these; cfg/Vibration.cfg (Python) repeats the vibration ranges and a test compares them.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdio>
#include <string>

namespace vibrobed {
namespace limits {

/// A closed interval [lo, hi] of allowed values, with a message text.
struct Interval {
  double lo;
  double hi;
  bool contains(double x) const { return std::isfinite(x) && x >= lo && x <= hi; }
  /// "in [1, 500]" (%g formatting: never 300-digit numbers).
  std::string text() const {
    char buf[96];
    std::snprintf(buf, sizeof buf, "in [%g, %g]", lo, hi);
    return buf;
  }
};

// Vibration (Eq. 6). f and Gamma together set A = Gamma g / (2 pi f)^2; the ceiling and the
// intruder's start height must clear A (checked where A is known).
inline constexpr Interval kFrequencyHz{1.0, 500.0};  ///< f [Hz]
inline constexpr Interval kGamma{0.0, 20.0};         ///< Gamma [-]
inline constexpr Interval kGravityMps2{0.0, 100.0};  ///< g [m/s^2]
/// Horizontal shaking amplitude A_x [m] (0: off); f_x is in kFrequencyHz when A_x > 0.
inline constexpr Interval kHorizontalAmplitudeM{0.0, 1.0};
/// Horizontal acceleration A_x (2 pi f_x)^2 [m/s^2]: 20 g, the vertical Gamma's bound.
inline constexpr double kMaxHorizontalAccelMps2 = 20.0 * 9.8;
/// A protocol ramp [s] and a step's start time [s].
inline constexpr Interval kRampS{0.0, 1e6};
inline constexpr Interval kProtocolAtS{0.0, 1e9};
inline constexpr std::size_t kMaxProtocolSteps = 10000;
/// Intruders in one bed (scene list plus live insertions).
inline constexpr std::size_t kMaxIntruders = 1000;

// Contacts (Table I ranges and beyond).
inline constexpr Interval kE0{0.0, 1.0};  ///< restitution slope e0 [-], both models
/// Coulomb friction [-]: the range. Carried since TC collisions in a burst are smooth
/// (collapse.tc_smooth): 0 stops in 10,800 random accepted scenes with mu in [0, 10]
/// (docs/engine.md, "Frictional corners").
inline constexpr Interval kMu{0.0, 10.0};
inline constexpr Interval kBeta0{-1.0, 1.0};  ///< tangential restitution cap [-]

// Granules.
inline constexpr int kMinGranules = 1;
inline constexpr int kMaxGranules = 100000;          ///< N
inline constexpr Interval kDiameterM{1e-6, 1.0};     ///< d0 [m]
inline constexpr Interval kMassKg{1e-12, 1e3};       ///< m0 [kg]
inline constexpr double kMinLatticeSpacingD0 = 1.0;  ///< exclusive: neighbours must not touch

// Intruder (besides the fit rules of validate_intruder).
inline constexpr Interval kIntruderDiameterRatio{0.1, 1e5};  ///< d_I / d0 [-]
inline constexpr Interval kIntruderMassRatio{1e-3, 1e4};     ///< m_I / m0 [-]

// Collapse treatment and watchdog.
inline constexpr double kDefaultVReboundMps = 1e-2;        ///< default minimum rebound [m/s]
inline constexpr Interval kVReboundMps{0.0, 1.0};          ///< collapse.v_rebound_mps [m/s]
inline constexpr Interval kRestSpeedMps{0.0, 1.0};         ///< collapse.rest_speed_mps [m/s]
inline constexpr Interval kWatchdogEventsPerMs{1.0, 1e9};  ///< per disk per ms of sim time

}  // namespace limits
}  // namespace vibrobed

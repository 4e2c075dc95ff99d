// Shared helpers for the core tests: disks to start from, seeded random numbers (never
// std::random_device) and geometric checks of engine snapshots.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "vibrobed/core/engine.hpp"
#include "vibrobed/core/types.hpp"

namespace vibrobed::test {

/// One frictionless disk on the vibrated floor with constant restitution e at every contact
/// (mu = 0: no spin; e = 1 - e0) and no collapse remedy: the bouncing ball of the known-answer
/// tests, started from explicit states.
inline Scene bouncing_ball_scene(double e, double gamma, double f_hz) {
  Scene s;
  s.name = "bouncing_ball";
  s.frequency_hz = f_hz;
  s.gamma = gamma;
  s.periodic_x = true;
  s.num_granules = 1;
  s.intruders.clear();
  s.restitution = RestitutionModel::Constant;
  s.granule_wall = {0.0, -1.0, 1.0 - e};
  s.granule_granule = s.granule_wall;
  s.collapse = CollapseModel::VCrit;  // no collapse remedy acts on a lone ball
  s.v_crit_mps = 0.0;
  s.v_rebound_mps = 0.0;
  return s;
}

/// A uniform disk (inertia factor q: I = q m a^2) at rest at (x_m, y_m).
inline DiskState make_disk(double x_m, double y_m, double radius_m, double mass_kg,
                           double q = 0.5) {
  DiskState d;
  d.position_m = {x_m, y_m};
  d.radius_m = radius_m;
  d.mass_kg = mass_kg;
  d.inertia_kgm2 = q * mass_kg * radius_m * radius_m;
  return d;
}

/// A seeded generator with the few distributions the tests need.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : gen_(seed) {}

  /// Uniform in [lo, hi).
  double uniform(double lo, double hi) {
    return lo + (hi - lo) * std::uniform_real_distribution<double>(0.0, 1.0)(gen_);
  }
  /// Log-uniform in [lo, hi), lo > 0.
  double log_uniform(double lo, double hi) { return std::exp(uniform(std::log(lo), std::log(hi))); }
  /// Uniform integer in [lo, hi].
  int integer(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(gen_); }
  /// True with probability p.
  bool chance(double p) { return uniform(0.0, 1.0) < p; }
  /// Random unit vector.
  Vec2 unit() {
    const double phi = uniform(0.0, 2.0 * kPi);
    return Vec2(std::cos(phi), std::sin(phi));
  }
  std::mt19937_64& engine() { return gen_; }

 private:
  std::mt19937_64 gen_;
};

/// 2D cross product z-component.
inline double cross(const Vec2& a, const Vec2& b) {
  return a.x() * b.y() - a.y() * b.x();
}

/// Geometric validity of one engine state.
struct Geometry {
  double max_overlap_m = 0.0;            ///< max (sigma - distance) over all pairs, >= 0
  double max_floor_penetration_m = 0.0;  ///< max (floor + a - y), >= 0
  double max_ceiling_penetration_m = 0.0;
  double max_wall_penetration_m = 0.0;  ///< side walls (aperiodic boxes only)
  bool finite = true;
  /// Keeps the worst of this and `g`.
  void merge(const Geometry& g) {
    max_overlap_m = std::max(max_overlap_m, g.max_overlap_m);
    max_floor_penetration_m = std::max(max_floor_penetration_m, g.max_floor_penetration_m);
    max_ceiling_penetration_m = std::max(max_ceiling_penetration_m, g.max_ceiling_penetration_m);
    max_wall_penetration_m = std::max(max_wall_penetration_m, g.max_wall_penetration_m);
    finite = finite && g.finite;
  }
};

/// Checks every pair (minimum periodic image in x) and every disk against the boundaries.
inline Geometry check_geometry(const Engine& engine) {
  Geometry g;
  const std::vector<DiskState> s = engine.snapshot();
  const double w = engine.width_m();
  const bool periodic = engine.scene().periodic_x;
  const double yf = engine.floor_y(engine.time());
  for (std::size_t i = 0; i < s.size(); ++i) {
    const DiskState& a = s[i];
    if (!(std::isfinite(a.position_m.x()) && std::isfinite(a.position_m.y()) &&
          std::isfinite(a.velocity_mps.x()) && std::isfinite(a.velocity_mps.y()) &&
          std::isfinite(a.omega_radps) && std::isfinite(a.theta_rad))) {
      g.finite = false;
    }
    g.max_floor_penetration_m =
        std::max(g.max_floor_penetration_m, yf + a.radius_m - a.position_m.y());
    g.max_ceiling_penetration_m =
        std::max(g.max_ceiling_penetration_m, a.position_m.y() + a.radius_m - engine.ceiling_m());
    if (!periodic) {
      g.max_wall_penetration_m = std::max({g.max_wall_penetration_m, a.radius_m - a.position_m.x(),
                                           a.position_m.x() + a.radius_m - w});
    }
    for (std::size_t j = i + 1; j < s.size(); ++j) {
      const DiskState& b = s[j];
      double dx0 = b.position_m.x() - a.position_m.x();
      if (periodic) dx0 -= w * std::round(dx0 / w);
      const double dy = b.position_m.y() - a.position_m.y();
      const double sigma = a.radius_m + b.radius_m;
      if (std::abs(dy) >= sigma) continue;
      // Nearest image and, for wide disks, the next ones.
      for (const double shift : {0.0, -w, w}) {
        if (!periodic && shift != 0.0) continue;
        const double dx = dx0 + shift;
        if (std::abs(dx) >= sigma) continue;  // cheap rejection before the square root
        g.max_overlap_m = std::max(g.max_overlap_m, sigma - std::hypot(dx, dy));
      }
    }
  }
  return g;
}

}  // namespace vibrobed::test

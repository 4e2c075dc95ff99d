#include "vibrobed/core/collision_law.hpp"

#include <algorithm>
#include <cmath>

namespace vibrobed {

Restitution normal_restitution(double normal_speed_mps, const ContactLaw& law) {
  Restitution r;
  if (normal_speed_mps < law.v_crit_mps) {
    r.e = 1.0;
    r.below_v_crit = true;
    return r;
  }
  double e = law.model == RestitutionModel::Constant
                 ? 1.0 - law.e0
                 : 1.0 - law.e0 * std::pow(normal_speed_mps / law.v0_mps, 0.2);
  if (e < 0.0 || e > 1.0) {
    r.clamped = true;
    e = std::clamp(e, 0.0, 1.0);
  }
  r.e = e;
  return r;
}

namespace {
double kinetic(const CollisionBody& b) {
  double k = 0.0;
  if (b.inv_mass > 0.0) k += 0.5 * b.velocity_mps.squaredNorm() / b.inv_mass;
  if (b.inv_inertia > 0.0) k += 0.5 * b.omega_radps * b.omega_radps / b.inv_inertia;
  return k;
}
}  // namespace

CollisionOutcome resolve_collision(CollisionBody& a, CollisionBody& b, const Vec2& n,
                                   const ContactLaw& law, bool force_elastic, bool smooth) {
  CollisionOutcome out;
  const Vec2 t(-n.y(), n.x());  // z x n
  const Vec2 g = (a.velocity_mps - b.velocity_mps) +
                 (a.radius_m * a.omega_radps + b.radius_m * b.omega_radps) * t;
  const double gn = g.dot(n);
  const double gt = g.dot(t);
  if (!(gn > 0.0)) return out;
  out.approaching = true;
  out.normal_speed_mps = gn;
  out.tangential_speed_mps = std::abs(gt);

  const double energy_before = kinetic(a) + kinetic(b);
  Restitution rest = normal_restitution(gn, law);
  out.clamped = rest.clamped;
  out.below_v_crit = rest.below_v_crit;
  double e = rest.e;
  if (force_elastic && e < 1.0) {
    out.forced_elastic = true;
    e = 1.0;
  }
  // Minimum rebound: a slow impact separates at v_rebound (e > 1 only below v_rebound).
  if (law.v_rebound_mps > 0.0 && e * gn < law.v_rebound_mps) {
    out.min_rebound = true;
    e = law.v_rebound_mps / gn;
  }
  out.e = e;

  const double inv_mn = a.inv_mass + b.inv_mass;
  const double pn = -(1.0 + e) * gn / inv_mn;  // on a, along n
  double pt = 0.0;
  // Tangential impulse only where friction or a tangential restitution acts: a frictionless
  // scene (mu = 0, beta0 = -1) never spins a disk. A smooth collision has none either.
  const bool tangential = gt != 0.0 && (law.mu > 0.0 || law.beta0 > -1.0);
  out.smooth = smooth && tangential;
  if (tangential && !smooth) {
    const double inv_mt =
        inv_mn + a.radius_m * a.radius_m * a.inv_inertia + b.radius_m * b.radius_m * b.inv_inertia;
    // Coulomb bound |P_t| <= mu |P_n| expressed as a tangential restitution.
    const double beta_coulomb = -1.0 + law.mu * (1.0 + e) * (inv_mt / inv_mn) * gn / std::abs(gt);
    out.beta = std::min(law.beta0, beta_coulomb);
    out.sliding = beta_coulomb < law.beta0;
    pt = -(1.0 + out.beta) * gt / inv_mt;
  } else {
    out.beta = out.smooth ? -1.0 : law.beta0;
  }
  out.impulse_n = pn;
  out.impulse_t = pt;
  const Vec2 p = pn * n + pt * t;
  a.velocity_mps += p * a.inv_mass;
  b.velocity_mps -= p * b.inv_mass;
  a.omega_radps += a.radius_m * pt * a.inv_inertia;
  b.omega_radps += b.radius_m * pt * b.inv_inertia;
  out.energy_change_J = kinetic(a) + kinetic(b) - energy_before;
  return out;
}

}  // namespace vibrobed

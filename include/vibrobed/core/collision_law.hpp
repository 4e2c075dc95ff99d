// The collision law: velocity-dependent normal restitution (paper Eq. 5) with the v_crit
// collapse cutoff, and Walton's tangential law (Coulomb friction mu with a tangential
// restitution cap beta0; "Rapaport" in the paper), for disks of any size and mass and for
// infinitely massive boundaries.
#pragma once

#include "vibrobed/core/scene.hpp"
#include "vibrobed/core/types.hpp"

namespace vibrobed {

/// Parameters of one contact kind, as the collision law needs them.
struct ContactLaw {
  double mu = 0.2;           ///< Coulomb friction coefficient [-]
  double beta0 = 0.0;        ///< tangential restitution cap [-]
  double e0 = 0.4;           ///< Eq. 5 slope [-]
  double v0_mps = 1.0;       ///< Eq. 5 reference speed [m/s]
  double v_crit_mps = 1e-6;  ///< e = 1 below this normal impact speed [m/s]
  RestitutionModel model = RestitutionModel::VelocityDependent;
  double v_rebound_mps = 0.0;  ///< minimum normal rebound speed [m/s] (0: off)
};

/// Result of evaluating the normal restitution law.
struct Restitution {
  double e = 1.0;
  bool clamped = false;       ///< Eq. 5 gave a value outside [0, 1] and was clamped
  bool below_v_crit = false;  ///< e set to 1 by the collapse cutoff
};

/// e(v) = 1 - e0 (v/v0)^0.2 (or 1 - e0 for the constant model); 1 below v_crit; clamped to
/// [0, 1]. `normal_speed_mps` is |g_n| >= 0.
Restitution normal_restitution(double normal_speed_mps, const ContactLaw& law);

/// One body in a collision. Boundaries have inv_mass = inv_inertia = 0 and radius 0; their
/// velocity is the boundary's (the vibrated floor moves).
struct CollisionBody {
  Vec2 velocity_mps{0.0, 0.0};
  double omega_radps = 0.0;
  double radius_m = 0.0;
  double inv_mass = 0.0;     ///< 1/m [1/kg]
  double inv_inertia = 0.0;  ///< 1/I [1/(kg m^2)]
};

struct CollisionOutcome {
  bool approaching = false;           ///< false: nothing was done (the contact was not closing)
  double normal_speed_mps = 0.0;      ///< |g_n| before
  double tangential_speed_mps = 0.0;  ///< |g_t| before
  double e = 1.0;
  double beta = 0.0;     ///< tangential restitution actually applied
  bool sliding = false;  ///< Coulomb branch (|J_t| = mu |J_n|) was taken
  bool clamped = false;
  bool below_v_crit = false;
  bool forced_elastic = false;   ///< e set to 1 by the caller (TC model)
  bool smooth = false;           ///< tangential impulse left out by the caller (TC model)
  bool min_rebound = false;      ///< e raised to v_rebound / g_n by the minimum rebound
  bool plastic = false;          ///< the engine resolved a jammed cluster (engine_jam.cpp)
  double impulse_n = 0.0;        ///< normal impulse on body a along n [N s] (<= 0)
  double impulse_t = 0.0;        ///< tangential impulse on body a along t [N s]
  double energy_change_J = 0.0;  ///< kinetic energy after minus before, finite-mass bodies
};

/// Resolves an instantaneous collision of a and b. `normal` is the unit vector from a's
/// centre to b's (for a boundary b: from the disk towards the boundary); t = z x n.
/// Relative contact velocity g = (v_a - v_b) + (r_a w_a + r_b w_b) t; closing when g.n > 0.
/// Normal: g_n' = -e g_n. Tangential (Walton): g_t' = -beta g_t with
/// beta = min(beta0, -1 + mu (1 + e) (m_n / m_t) |g_n| / |g_t|) with the effective masses
/// 1/m_n = 1/m_a + 1/m_b and 1/m_t = 1/m_n + r_a^2/I_a + r_b^2/I_b (for equal uniform disks
/// m_n / m_t = 1 + 1/q, the closed form of docs/design.md section 2). beta < beta0 is the Coulomb
/// branch. `force_elastic` sets e = 1 and `smooth` leaves out the tangential impulse (beta = -1):
/// the TC model's collision within t_c of a previous one, which dissipates nothing. Does nothing
/// when the contact is not closing.
CollisionOutcome resolve_collision(CollisionBody& a, CollisionBody& b, const Vec2& normal,
                                   const ContactLaw& law, bool force_elastic = false,
                                   bool smooth = false);

}  // namespace vibrobed

// The collision law against hand-computed cases and conservation laws.
//
// Derivation used throughout. Body a gets the impulse P = P_n n + P_t t, body b gets -P,
// applied at the contact point; t = z x n. Then
//   dv_a = P / m_a,  dv_b = -P / m_b,  dw_a = a_a P_t / I_a,  dw_b = a_b P_t / I_b,
// so the contact velocity g = (v_a - v_b) + (a_a w_a + a_b w_b) t changes by
//   dg_n = P_n / m_n,  dg_t = P_t / m_t,
//   1/m_n = 1/m_a + 1/m_b,  1/m_t = 1/m_n + a_a^2/I_a + a_b^2/I_b.
// With g_n' = -e g_n and g_t' = -beta g_t: P_n = -(1 + e) m_n g_n, P_t = -(1 + beta) m_t g_t.
// Kinetic energy: dK = P.(v_a - v_b) + P_t (a_a w_a + a_b w_b) + P_n^2/(2 m_n) + P_t^2/(2 m_t)
//   = P_n (g_n + g_n')/2 + P_t (g_t + g_t')/2 = -(1 - e^2) m_n g_n^2/2 - (1 - beta^2) m_t g_t^2/2,
// which is <= 0 for e <= 1 and |beta| <= 1. Angular momentum about any fixed point O changes by
// (r_a - r_b) x P + (a_a + a_b) P_t = -(a_a + a_b) n x P + (a_a + a_b) P_t = 0.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "test_util.hpp"
#include "vibrobed/core/collision_law.hpp"

namespace vibrobed {
namespace {

using test::cross;
using test::Rng;

// --- normal restitution, Eq. 5 -------------------------------------------------------------

ContactLaw granule_law() {
  return ContactLaw{0.2, 0.0, 0.4, 1.0, 1e-6, RestitutionModel::VelocityDependent};
}

TEST(NormalRestitution, Eq5AtTheReferenceSpeed) {
  ContactLaw law = granule_law();
  Restitution r = normal_restitution(1.0, law);
  EXPECT_DOUBLE_EQ(r.e, 0.6);  // 1 - e0 at v = v0
  EXPECT_FALSE(r.clamped);
  EXPECT_FALSE(r.below_v_crit);
  law.e0 = 0.2;  // granule-boundary value of Table I
  EXPECT_DOUBLE_EQ(normal_restitution(1.0, law).e, 0.8);
  // Only v / v0 matters.
  law.e0 = 0.4;
  law.v0_mps = 2.0;
  EXPECT_DOUBLE_EQ(normal_restitution(2.0, law).e, 0.6);
}

TEST(NormalRestitution, Eq5AtOneCentimetrePerSecond) {
  const ContactLaw law = granule_law();
  // 0.01^0.2 = 10^-0.4 = 0.398107170553497...
  const Restitution r = normal_restitution(0.01, law);
  EXPECT_NEAR(r.e, 1.0 - 0.4 * 0.3981071705534972, 1e-15);
  EXPECT_FALSE(r.clamped);
  EXPECT_FALSE(r.below_v_crit);
  // 0.5^0.2 = 0.870550563296124...
  EXPECT_NEAR(normal_restitution(0.5, law).e, 1.0 - 0.4 * 0.8705505632961241, 1e-15);
  // e falls monotonically with the impact speed.
  double previous = 1.0;
  for (double v = 1e-5; v < 50.0; v *= 1.5) {
    const double e = normal_restitution(v, law).e;
    EXPECT_LT(e, previous) << "v = " << v;
    previous = e;
  }
}

TEST(NormalRestitution, BelowVCritIsElasticAndFlagged) {
  const ContactLaw law = granule_law();
  for (double v : {0.0, 1e-9, 5e-7, 0.999e-6}) {
    const Restitution r = normal_restitution(v, law);
    EXPECT_EQ(r.e, 1.0) << "v = " << v;
    EXPECT_TRUE(r.below_v_crit) << "v = " << v;
    EXPECT_FALSE(r.clamped) << "v = " << v;
  }
  // Just above v_crit Eq. 5 applies: 1 - 0.4 (2e-6)^0.2.
  const Restitution r = normal_restitution(2e-6, law);
  EXPECT_FALSE(r.below_v_crit);
  EXPECT_NEAR(r.e, 1.0 - 0.4 * std::pow(2e-6, 0.2), 1e-15);
  // v_crit = 0: the cutoff is off, and Eq. 5 itself gives e = 1 at v = 0.
  ContactLaw off = law;
  off.v_crit_mps = 0.0;
  EXPECT_FALSE(normal_restitution(1e-12, off).below_v_crit);
  EXPECT_NEAR(normal_restitution(1e-12, off).e, 1.0 - 0.4 * std::pow(1e-12, 0.2), 1e-15);
  EXPECT_EQ(normal_restitution(0.0, off).e, 1.0);
}

TEST(NormalRestitution, ClampedToZeroOneAndFlagged) {
  ContactLaw law = granule_law();
  // e0 = 0.4: Eq. 5 reaches 0 at v = 2.5^5 = 97.66 m/s.
  EXPECT_FALSE(normal_restitution(90.0, law).clamped);
  EXPECT_GT(normal_restitution(90.0, law).e, 0.0);
  Restitution r = normal_restitution(100.0, law);
  EXPECT_TRUE(r.clamped);
  EXPECT_EQ(r.e, 0.0);
  // A large e0 clamps at ordinary speeds.
  law.e0 = 1.5;
  r = normal_restitution(1.0, law);
  EXPECT_TRUE(r.clamped);
  EXPECT_EQ(r.e, 0.0);
  EXPECT_FALSE(r.below_v_crit);
  // A negative e0 (not a valid scene, but the law must still return a restitution) clamps at 1.
  law.e0 = -0.5;
  r = normal_restitution(1.0, law);
  EXPECT_TRUE(r.clamped);
  EXPECT_EQ(r.e, 1.0);
}

TEST(NormalRestitution, ConstantModel) {
  ContactLaw law = granule_law();
  law.model = RestitutionModel::Constant;
  for (double v : {1e-5, 1e-3, 0.5, 1.0, 7.0, 500.0}) {
    const Restitution r = normal_restitution(v, law);
    EXPECT_DOUBLE_EQ(r.e, 0.6) << "v = " << v;
    EXPECT_FALSE(r.clamped);
    EXPECT_FALSE(r.below_v_crit);
  }
  EXPECT_EQ(normal_restitution(1e-7, law).e, 1.0);  // the collapse cutoff still applies
  EXPECT_TRUE(normal_restitution(1e-7, law).below_v_crit);
  law.e0 = 1.2;
  EXPECT_TRUE(normal_restitution(1.0, law).clamped);
  EXPECT_EQ(normal_restitution(1.0, law).e, 0.0);
}

// --- resolve_collision: invariants ---------------------------------------------------------

struct Body {
  CollisionBody b;
  Vec2 r{0.0, 0.0};  ///< centre position, for angular momentum
  double mass() const { return b.inv_mass > 0.0 ? 1.0 / b.inv_mass : kInf; }
  double inertia() const { return b.inv_inertia > 0.0 ? 1.0 / b.inv_inertia : kInf; }
  bool finite() const { return b.inv_mass > 0.0; }
};

Body disk(double radius, double mass, double q, Vec2 v, double omega, Vec2 r = Vec2::Zero()) {
  Body d;
  d.b.velocity_mps = v;
  d.b.omega_radps = omega;
  d.b.radius_m = radius;
  d.b.inv_mass = 1.0 / mass;
  d.b.inv_inertia = 1.0 / (q * mass * radius * radius);
  d.r = r;
  return d;
}

Body wall(Vec2 v) {
  Body w;
  w.b.velocity_mps = v;
  return w;
}

double kinetic(const CollisionBody& b, const Vec2& frame_velocity) {
  double k = 0.0;
  if (b.inv_mass > 0.0) k += 0.5 * (b.velocity_mps - frame_velocity).squaredNorm() / b.inv_mass;
  if (b.inv_inertia > 0.0) k += 0.5 * b.omega_radps * b.omega_radps / b.inv_inertia;
  return k;
}

Vec2 contact_velocity(const CollisionBody& a, const CollisionBody& b, const Vec2& n) {
  const Vec2 t(-n.y(), n.x());
  return (a.velocity_mps - b.velocity_mps) +
         (a.radius_m * a.omega_radps + b.radius_m * b.omega_radps) * t;
}

/// Resolves the collision of a and b (b's centre at a.r + (a_a + a_b) n) and checks every
/// invariant of the derivation above. Returns the outcome through `out`.
::testing::AssertionResult collide_and_check(Body a, Body b, const Vec2& n, const ContactLaw& law,
                                             bool force_elastic,
                                             CollisionOutcome* out_ptr = nullptr,
                                             Body* a_after = nullptr, Body* b_after = nullptr,
                                             bool smooth = false) {
  std::ostringstream err;
  const Vec2 t(-n.y(), n.x());
  b.r = a.r + (a.b.radius_m + b.b.radius_m) * n;
  const Body a0 = a, b0 = b;
  const CollisionOutcome out = resolve_collision(a.b, b.b, n, law, force_elastic, smooth);
  if (out_ptr) *out_ptr = out;
  if (a_after) *a_after = a;
  if (b_after) *b_after = b;

  const Vec2 g0 = contact_velocity(a0.b, b0.b, n);
  const Vec2 g1 = contact_velocity(a.b, b.b, n);
  const double gn0 = g0.dot(n), gt0 = g0.dot(t), gn1 = g1.dot(n), gt1 = g1.dot(t);

  auto same = [](const CollisionBody& x, const CollisionBody& y) {
    return x.velocity_mps == y.velocity_mps && x.omega_radps == y.omega_radps;
  };
  if (!(gn0 > 0.0)) {  // not closing: nothing may change
    if (out.approaching) err << "reported approaching with g_n = " << gn0 << "; ";
    if (!same(a.b, a0.b) || !same(b.b, b0.b))
      err << "velocities changed with g_n = " << gn0 << "; ";
    if (out.impulse_n != 0.0 || out.impulse_t != 0.0) err << "nonzero impulse; ";
    return err.str().empty() ? ::testing::AssertionSuccess()
                             : ::testing::AssertionFailure() << err.str();
  }
  if (!out.approaching) err << "closing contact (g_n = " << gn0 << ") not resolved; ";

  // Infinitely massive boundaries never change.
  if (!b0.finite() && !same(b.b, b0.b)) err << "the boundary's velocity changed; ";

  // Restitution as the law prescribes.
  const Restitution r = normal_restitution(gn0, law);
  const double e = force_elastic ? 1.0 : r.e;
  if (out.e != e) err << "e = " << out.e << ", law gives " << e << "; ";
  if (out.clamped != r.clamped || out.below_v_crit != r.below_v_crit)
    err << "flags differ from the law; ";
  if (out.forced_elastic != (force_elastic && r.e < 1.0)) err << "forced_elastic flag wrong; ";
  if (out.normal_speed_mps != gn0 || out.tangential_speed_mps != std::abs(gt0))
    err << "speeds wrong; ";

  // Velocity scale for round-off: everything that enters g, before and after.
  auto vscale = [](const Body& x) {
    return x.b.velocity_mps.norm() + x.b.radius_m * std::abs(x.b.omega_radps);
  };
  const double vs = std::max(vscale(a0) + vscale(b0), vscale(a) + vscale(b));
  const double tol_v = 1e-12 * vs;

  // Normal: g_n' = -e g_n.
  if (!(std::abs(gn1 + e * gn0) <= tol_v)) err << "g_n' = " << gn1 << ", want " << -e * gn0 << "; ";

  // Tangential: g_t' = -beta g_t with beta in [-1, beta0] and the Coulomb bound.
  const double beta = out.beta;
  if (!(beta >= -1.0 && beta <= law.beta0)) err << "beta = " << beta << " outside [-1, beta0]; ";
  if (!(std::abs(gt1 + beta * gt0) <= tol_v))
    err << "g_t' = " << gt1 << ", want " << -beta * gt0 << "; ";
  // Impulse scale for round-off: the normal impulse and the tangential momentum m_t |g_t|.
  const double inv_mn = a0.b.inv_mass + b0.b.inv_mass;
  const double inv_mt = inv_mn + a0.b.radius_m * a0.b.radius_m * a0.b.inv_inertia +
                        b0.b.radius_m * b0.b.radius_m * b0.b.inv_inertia;
  const double pscale = (1.0 + e) * gn0 / inv_mn + 2.0 * std::abs(gt0) / inv_mt;
  const double pn = out.impulse_n, pt = out.impulse_t;
  if (!(pn <= 0.0)) err << "P_n = " << pn << " > 0; ";
  if (!(std::abs(pt) <= law.mu * std::abs(pn) + 1e-12 * pscale))
    err << "|P_t| = " << std::abs(pt) << " > mu |P_n| = " << law.mu * std::abs(pn) << "; ";
  const bool frictional = (law.mu > 0.0 || law.beta0 > -1.0) && gt0 != 0.0;
  const bool tangential = frictional && !smooth;  // a smooth collision: no tangential impulse
  if (out.smooth != (frictional && smooth)) err << "smooth flag wrong; ";
  if (tangential) {
    if (out.sliding) {
      if (!(std::abs(std::abs(pt) - law.mu * std::abs(pn)) <= 1e-12 * pscale))
        err << "sliding but |P_t| = " << std::abs(pt) << " != mu |P_n| = " << law.mu * std::abs(pn)
            << "; ";
    } else if (beta != law.beta0) {  // (the smooth case is below: beta = -1, P_t = 0)
      err << "sticking but beta = " << beta << " != beta0 = " << law.beta0 << "; ";
    }
  } else if (pt != 0.0 || a.b.omega_radps != a0.b.omega_radps ||
             b.b.omega_radps != b0.b.omega_radps) {
    err << "tangential impulse without friction or tangential restitution; ";
  }

  // Impulses: closed form and the bodies' actual momentum change.
  if (!(std::abs(pn + (1.0 + e) * gn0 / inv_mn) <= 1e-12 * pscale))
    err << "P_n = " << pn << ", closed form " << -(1.0 + e) * gn0 / inv_mn << "; ";
  if (tangential && !(std::abs(pt + (1.0 + beta) * gt0 / inv_mt) <= 1e-12 * pscale))
    err << "P_t = " << pt << ", closed form " << -(1.0 + beta) * gt0 / inv_mt << "; ";
  const Vec2 dpa = (a.b.velocity_mps - a0.b.velocity_mps) * a0.mass();
  const double pa_scale = a0.mass() * (a0.b.velocity_mps.norm() + a.b.velocity_mps.norm());
  if (!((dpa - (pn * n + pt * t)).norm() <= 1e-12 * (pscale + pa_scale)))
    err << "body a's momentum change differs from the impulse; ";

  // Linear momentum (finite pairs).
  if (b0.finite()) {
    const Vec2 p0 = a0.mass() * a0.b.velocity_mps + b0.mass() * b0.b.velocity_mps;
    const Vec2 p1 = a.mass() * a.b.velocity_mps + b.mass() * b.b.velocity_mps;
    const double ps = a0.mass() * a0.b.velocity_mps.norm() + b0.mass() * b0.b.velocity_mps.norm() +
                      a.mass() * a.b.velocity_mps.norm() + b.mass() * b.b.velocity_mps.norm();
    if (!((p1 - p0).norm() <= 1e-12 * ps))
      err << "linear momentum changed by " << (p1 - p0).norm() << "; ";
  }

  // Angular momentum about a fixed point (finite pairs: any point; a boundary exerts its
  // impulse at the contact point, so there only about that point).
  const Vec2 contact = a0.r + a0.b.radius_m * n;
  auto angular = [](const Body& x, const Vec2& origin, double* scale) {
    if (!x.finite()) return 0.0;
    const double orbital = x.mass() * cross(x.r - origin, x.b.velocity_mps);
    const double spin = x.inertia() * x.b.omega_radps;
    *scale += std::abs(orbital) + std::abs(spin) +
              x.mass() * (x.r - origin).norm() * x.b.velocity_mps.norm();
    return orbital + spin;
  };
  for (const Vec2& origin : {contact, Vec2(0.37, -1.3)}) {
    if (!b0.finite() && origin != contact) continue;
    double s = 0.0;
    const double l0 = angular(a0, origin, &s) + angular(b0, origin, &s);
    const double l1 = angular(a, origin, &s) + angular(b, origin, &s);
    if (!(std::abs(l1 - l0) <= 1e-12 * s))
      err << "angular momentum about (" << origin.x() << ", " << origin.y() << ") changed by "
          << l1 - l0 << " (scale " << s << "); ";
  }

  // Energy, in the frame of b (for a boundary, the frame in which it does no work; for a
  // finite pair any frame, since momentum is conserved).
  const Vec2 frame = b0.finite() ? Vec2::Zero() : b0.b.velocity_mps;
  const double k0 = kinetic(a0.b, frame) + kinetic(b0.b, frame);
  const double k1 = kinetic(a.b, frame) + kinetic(b.b, frame);
  const double tol_e = 1e-12 * (k0 + k1) + 1e-300;
  const double dk = k1 - k0;
  const double from_impulses = pn * (gn0 + gn1) / 2.0 + pt * (gt0 + gt1) / 2.0;
  const double from_coefficients =
      -(1.0 - e * e) * gn0 * gn0 / inv_mn / 2.0 -
      (tangential ? (1.0 - beta * beta) * gt0 * gt0 / inv_mt / 2.0 : 0.0);
  if (!(std::abs(dk - from_impulses) <= tol_e))
    err << "dK = " << dk << ", closed form from impulses " << from_impulses << "; ";
  if (!(std::abs(dk - from_coefficients) <= tol_e))
    err << "dK = " << dk << ", closed form from e and beta " << from_coefficients << "; ";
  if (!(dk <= tol_e))
    err << "kinetic energy grew by " << dk << " with e = " << e << ", beta = " << beta << "; ";
  // The reported energy change is the lab-frame change of the finite bodies.
  const double lab = kinetic(a.b, Vec2::Zero()) + kinetic(b.b, Vec2::Zero()) -
                     kinetic(a0.b, Vec2::Zero()) - kinetic(b0.b, Vec2::Zero());
  const double lab_scale = kinetic(a.b, Vec2::Zero()) + kinetic(a0.b, Vec2::Zero()) +
                           kinetic(b.b, Vec2::Zero()) + kinetic(b0.b, Vec2::Zero());
  if (!(std::abs(out.energy_change_J - lab) <= 1e-12 * lab_scale + 1e-300))
    err << "energy_change_J = " << out.energy_change_J << ", lab-frame change " << lab << "; ";

  return err.str().empty() ? ::testing::AssertionSuccess()
                           : ::testing::AssertionFailure() << err.str();
}

constexpr double kD0 = 1.5e-3;  // granule diameter [m]
constexpr double kM0 = 1e-5;    // granule mass [kg]
constexpr double kA0 = 0.5 * kD0;

TEST(ResolveCollision, EqualDisksStickingHandComputed) {
  // n = x, t = y. g = (1, 0.01): g_n = 1 m/s -> e = 0.6; the Coulomb beta is
  // -1 + 0.2 * 1.6 * 3 * 1 / 0.01 = 95 > beta0 = 0: sticking, g_t' = 0.
  // m_n = m/2, m_t = m/6: P_n = -0.8 m, P_t = -0.01 m / 6.
  const ContactLaw law = granule_law();
  Body a = disk(kA0, kM0, 0.5, Vec2(0.5, 0.01), 0.0);
  Body b = disk(kA0, kM0, 0.5, Vec2(-0.5, 0.0), 0.0);
  CollisionOutcome out;
  Body a1, b1;
  EXPECT_TRUE(collide_and_check(a, b, Vec2(1, 0), law, false, &out, &a1, &b1));
  EXPECT_TRUE(out.approaching);
  EXPECT_FALSE(out.sliding);
  EXPECT_DOUBLE_EQ(out.e, 0.6);
  EXPECT_EQ(out.beta, 0.0);
  EXPECT_NEAR(out.impulse_n, -0.8 * kM0, 1e-18);
  EXPECT_NEAR(out.impulse_t, -0.01 * kM0 / 6.0, 1e-20);
  EXPECT_NEAR(a1.b.velocity_mps.x(), -0.3, 1e-14);
  EXPECT_NEAR(a1.b.velocity_mps.y(), 0.01 - 0.01 / 6.0, 1e-15);
  EXPECT_NEAR(b1.b.velocity_mps.x(), 0.3, 1e-14);
  EXPECT_NEAR(b1.b.velocity_mps.y(), 0.01 / 6.0, 1e-15);
  // dw = a P_t / I = -0.01 / (6 q a) for both disks.
  EXPECT_NEAR(a1.b.omega_radps, -0.01 / (3.0 * kA0), 1e-12);
  EXPECT_NEAR(b1.b.omega_radps, -0.01 / (3.0 * kA0), 1e-12);
  // Energy: -(1 - 0.36) (m/2) / 2 - (1 - 0) (m/6) 1e-4 / 2.
  const double dk = -(0.64 * 0.5 * kM0 / 2.0) - (kM0 / 6.0 * 1e-4 / 2.0);
  EXPECT_NEAR(out.energy_change_J, dk, 1e-18);
}

TEST(ResolveCollision, EqualDisksSlidingHandComputed) {
  // g = (1, 2): the Coulomb beta is -1 + 0.96 / 2 = -0.52 < 0: sliding, |P_t| = mu |P_n|,
  // g_t' = 0.52 * 2 = 1.04.
  const ContactLaw law = granule_law();
  Body a = disk(kA0, kM0, 0.5, Vec2(0.5, 2.0), 0.0);
  Body b = disk(kA0, kM0, 0.5, Vec2(-0.5, 0.0), 0.0);
  CollisionOutcome out;
  Body a1, b1;
  EXPECT_TRUE(collide_and_check(a, b, Vec2(1, 0), law, false, &out, &a1, &b1));
  EXPECT_TRUE(out.sliding);
  EXPECT_NEAR(out.beta, -0.52, 1e-15);
  EXPECT_NEAR(out.impulse_n, -0.8 * kM0, 1e-18);
  EXPECT_NEAR(out.impulse_t, -0.16 * kM0, 1e-18);  // = -mu |P_n|
  EXPECT_NEAR(std::abs(out.impulse_t), 0.2 * std::abs(out.impulse_n), 1e-20);
  EXPECT_NEAR(a1.b.velocity_mps.y(), 1.84, 1e-14);
  EXPECT_NEAR(b1.b.velocity_mps.y(), 0.16, 1e-14);
  EXPECT_NEAR(a1.b.omega_radps, -0.16 / (0.5 * kA0), 1e-10);
  EXPECT_NEAR(b1.b.omega_radps, -0.16 / (0.5 * kA0), 1e-10);
  const Vec2 g1 = contact_velocity(a1.b, b1.b, Vec2(1, 0));
  EXPECT_NEAR(g1.y(), 1.04, 1e-13);
  EXPECT_NEAR(g1.x(), -0.6, 1e-14);
}

TEST(ResolveCollision, BranchSwitchesExactlyAtTheCoulombThreshold) {
  // Equal disks, q = 1/2: sticking iff |g_t| <= mu (1 + e) (1 + 1/q) g_n / (1 + beta0).
  const ContactLaw law = granule_law();
  const double threshold = 0.2 * 1.6 * 3.0 * 1.0 / 1.0;  // 0.96 m/s at g_n = 1
  for (double f : {0.5, 0.999, 1.001, 2.0}) {
    Body a = disk(kA0, kM0, 0.5, Vec2(0.5, f * threshold), 0.0);
    Body b = disk(kA0, kM0, 0.5, Vec2(-0.5, 0.0), 0.0);
    CollisionOutcome out;
    EXPECT_TRUE(collide_and_check(a, b, Vec2(1, 0), law, false, &out));
    EXPECT_EQ(out.sliding, f > 1.0) << "g_t / threshold = " << f;
  }
}

TEST(ResolveCollision, IntruderAndGranuleBothBranches) {
  // Intruder d_I = 15 d0, m_I = 8 m0 (body a) against a granule (body b), n at 30 degrees.
  const ContactLaw law = granule_law();
  const double ai = 7.5 * kD0, mi = 8 * kM0;
  const Vec2 n(std::cos(kPi / 6), std::sin(kPi / 6));
  const Vec2 t(-n.y(), n.x());
  const double inv_mn = 1.0 / mi + 1.0 / kM0;
  const double inv_mt =
      inv_mn + ai * ai / (0.5 * mi * ai * ai) + kA0 * kA0 / (0.5 * kM0 * kA0 * kA0);
  EXPECT_NEAR(inv_mt / inv_mn, 3.0, 1e-12);  // equal q: 1 + 1/q whatever the masses and radii
  for (double gt : {0.05, 3.0}) {
    // g_n = 0.5 m/s, g_t as given, from the granule's velocity; the intruder spins slowly.
    const double wi = 2.0;
    Body a = disk(ai, mi, 0.5, 0.1 * n, wi);
    const Vec2 vb = a.b.velocity_mps - 0.5 * n - (gt - ai * wi) * t;
    Body b = disk(kA0, kM0, 0.5, vb, 0.0);
    CollisionOutcome out;
    Body a1, b1;
    EXPECT_TRUE(collide_and_check(a, b, n, law, false, &out, &a1, &b1));
    const double e = 1.0 - 0.4 * 0.8705505632961241;  // 0.5^0.2
    EXPECT_NEAR(out.e, e, 1e-15);
    const double pn = -(1.0 + e) * 0.5 / inv_mn;
    EXPECT_NEAR(out.impulse_n, pn, 1e-12 * std::abs(pn));
    const double beta_coulomb = -1.0 + 0.2 * (1.0 + e) * 3.0 * 0.5 / gt;
    const bool sliding = beta_coulomb < 0.0;
    EXPECT_EQ(out.sliding, sliding) << "g_t = " << gt;
    const double pt = sliding ? -0.2 * std::abs(pn) : -gt / inv_mt;
    EXPECT_NEAR(out.impulse_t, pt, 1e-12 * std::abs(pn));
    // The heavy intruder's velocity changes 8 times less than the granule's.
    const Vec2 dva = a1.b.velocity_mps - a.b.velocity_mps;
    const Vec2 dvb = b1.b.velocity_mps - b.b.velocity_mps;
    EXPECT_NEAR((dva * mi + dvb * kM0).norm(), 0.0, 1e-20);
    EXPECT_NEAR(dva.norm() * 8.0, dvb.norm(), 1e-12);
    EXPECT_NEAR(a1.b.omega_radps - wi, ai * pt / (0.5 * mi * ai * ai), 1e-9);
    EXPECT_NEAR(b1.b.omega_radps, kA0 * pt / (0.5 * kM0 * kA0 * kA0), 1e-9);
  }
}

TEST(ResolveCollision, UnequalInertiaFactorsUseTheGeneralEffectiveMass) {
  // Rings (q = 1): m_n / m_t = 2, not the uniform-disk 3. Choose g_t between the two
  // sticking thresholds: the general law slides where the q = 1/2 closed form would stick.
  const ContactLaw law = granule_law();
  Body a = disk(7.5 * kD0, 1 * kM0, 1.0, Vec2::Zero(), 0.0);
  const double gn = 1.0, e = 0.6;
  const double t2 = 0.2 * (1.0 + e) * 2.0 * gn, t3 = 0.2 * (1.0 + e) * 3.0 * gn;
  const double gt = 0.5 * (t2 + t3);
  Body b = disk(kA0, kM0, 1.0, Vec2(-gn, -gt), 0.0);
  CollisionOutcome out;
  EXPECT_TRUE(collide_and_check(a, b, Vec2(1, 0), law, false, &out));
  EXPECT_TRUE(out.sliding);
  EXPECT_NEAR(std::abs(out.impulse_t), 0.2 * std::abs(out.impulse_n), 1e-20);
  // And a disk of q = 0.25 against a ring, sticking: g_t' = -beta0 g_t with beta0 = 0.5.
  ContactLaw bouncy = law;
  bouncy.beta0 = 0.5;
  Body c = disk(2 * kD0, 3 * kM0, 0.25, Vec2(0.2, 0.0), 1.0);
  Body d = disk(kA0, kM0, 1.0, Vec2(-0.3, 0.01), -2.0);
  EXPECT_TRUE(collide_and_check(c, d, Vec2(1, 0), bouncy, false, &out));
  EXPECT_FALSE(out.sliding);
  EXPECT_EQ(out.beta, 0.5);
}

TEST(ResolveCollision, DiskOnRisingFloorBothBranches) {
  // A granule falling at 0.7 m/s on a floor rising at 0.3 m/s; normal from the disk towards
  // the floor n = -y, t = z x n = +x. g = (v_x + a w, -1): g_n = 1 m/s, e = 1 - 0.2 = 0.8.
  // m_n = m, m_t = m / 3: P_n = -1.8 m, disk leaves at 0.3 + 0.8 = 1.1 m/s.
  ContactLaw law = granule_law();
  law.e0 = 0.2;
  const Vec2 n(0, -1);
  {
    // Sticking: g_t = 0.3 + 0.75e-3 * 100 = 0.375; Coulomb beta = -1 + 0.2*1.8*3/0.375 = 1.88.
    Body a = disk(kA0, kM0, 0.5, Vec2(0.3, -0.7), 100.0);
    Body floor = wall(Vec2(0, 0.3));
    CollisionOutcome out;
    Body a1, f1;
    EXPECT_TRUE(collide_and_check(a, floor, n, law, false, &out, &a1, &f1));
    EXPECT_FALSE(out.sliding);
    EXPECT_NEAR(out.impulse_n, -1.8 * kM0, 1e-18);
    EXPECT_NEAR(out.impulse_t, -0.125 * kM0, 1e-18);
    EXPECT_NEAR(a1.b.velocity_mps.y(), 1.1, 1e-14);
    EXPECT_NEAR(a1.b.velocity_mps.x(), 0.175, 1e-14);
    EXPECT_NEAR(a1.b.omega_radps, 100.0 - 0.25 / kA0, 1e-10);
    EXPECT_EQ(f1.b.velocity_mps, Vec2(0, 0.3));
    // The floor did work: lab-frame energy change, (1.1^2 + 0.175^2 - 0.7^2 - 0.3^2) m/2 + spin.
    const double i = 0.5 * kM0 * kA0 * kA0;
    const double lab = 0.5 * kM0 * (1.21 + 0.175 * 0.175 - 0.49 - 0.09) +
                       0.5 * i * (std::pow(100.0 - 0.25 / kA0, 2) - 1e4);
    EXPECT_NEAR(out.energy_change_J, lab, 1e-17);
  }
  {
    // Sliding: g_t = 0.3 + 0.75e-3 * 2000 = 1.8; Coulomb beta = -1 + 1.08/1.8 = -0.4.
    Body a = disk(kA0, kM0, 0.5, Vec2(0.3, -0.7), 2000.0);
    CollisionOutcome out;
    Body a1;
    EXPECT_TRUE(collide_and_check(a, wall(Vec2(0, 0.3)), n, law, false, &out, &a1));
    EXPECT_TRUE(out.sliding);
    EXPECT_NEAR(out.beta, -0.4, 1e-14);
    EXPECT_NEAR(out.impulse_t, -0.36 * kM0, 1e-18);
    EXPECT_NEAR(a1.b.velocity_mps.x(), -0.06, 1e-14);
    EXPECT_NEAR(a1.b.velocity_mps.y(), 1.1, 1e-14);
    EXPECT_NEAR(a1.b.omega_radps, 2000.0 - 0.72 / kA0, 1e-9);
  }
  {
    // A disk rising slower than the floor is hit by it: g_n = v_floor - v_disk > 0;
    Body a = disk(kA0, kM0, 0.5, Vec2(0.0, 0.1), 0.0);
    CollisionOutcome out;
    Body a1;
    EXPECT_TRUE(collide_and_check(a, wall(Vec2(0, 0.3)), n, law, false, &out, &a1));
    EXPECT_TRUE(out.approaching);
    EXPECT_GT(a1.b.velocity_mps.y(), 0.3);
    // one rising faster is not.
    Body c = disk(kA0, kM0, 0.5, Vec2(0.0, 0.5), 0.0);
    EXPECT_TRUE(collide_and_check(c, wall(Vec2(0, 0.3)), n, law, false, &out));
    EXPECT_FALSE(out.approaching);
  }
}

TEST(ResolveCollision, ForcedElasticAndFrictionless) {
  ContactLaw law = granule_law();
  Body a = disk(kA0, kM0, 0.5, Vec2(0.5, 0.3), 10.0);
  Body b = disk(kA0, 2 * kM0, 0.5, Vec2(-0.5, 0.0), -5.0);
  CollisionOutcome out;
  EXPECT_TRUE(collide_and_check(a, b, Vec2(1, 0), law, true, &out));
  EXPECT_TRUE(out.forced_elastic);
  EXPECT_EQ(out.e, 1.0);
  // Elastic and frictionless (mu = 0, beta0 = -1): energy conserved, no spin change at all.
  law.mu = 0.0;
  law.beta0 = -1.0;
  law.e0 = 0.0;
  Body a1, b1;
  EXPECT_TRUE(collide_and_check(a, b, Vec2(0.6, 0.8), law, false, &out, &a1, &b1));
  EXPECT_EQ(out.impulse_t, 0.0);
  EXPECT_EQ(a1.b.omega_radps, 10.0);
  EXPECT_EQ(b1.b.omega_radps, -5.0);
  EXPECT_NEAR(out.energy_change_J, 0.0, 1e-20);
}

// The TC model's collision within t_c (collapse.tc_smooth): elastic and smooth, so it
// dissipates nothing: no tangential impulse, spins unchanged, kinetic energy conserved.
TEST(ResolveCollision, SmoothTcCollisionTakesNoTangentialImpulse) {
  const ContactLaw law = granule_law();  // mu = 0.2, beta0 = 0: friction would act
  for (const bool boundary : {false, true}) {
    Body a = disk(kA0, kM0, 0.5, Vec2(0.3, -0.4), 250.0);
    Body b = boundary ? wall(Vec2(0.0, 0.5)) : disk(kA0, 2 * kM0, 0.5, Vec2(-0.2, 0.1), -80.0);
    const Vec2 n = boundary ? Vec2(0, -1) : Vec2(0.6, -0.8);
    CollisionOutcome rough, smooth;
    Body a1, b1;
    EXPECT_TRUE(collide_and_check(a, b, n, law, true, &rough));
    EXPECT_NE(rough.impulse_t, 0.0) << "the rough collision must use friction: test lost";
    EXPECT_TRUE(collide_and_check(a, b, n, law, true, &smooth, &a1, &b1, true));
    EXPECT_TRUE(smooth.smooth);
    EXPECT_EQ(smooth.e, 1.0);
    EXPECT_EQ(smooth.beta, -1.0);
    EXPECT_EQ(smooth.impulse_t, 0.0);
    EXPECT_EQ(a1.b.omega_radps, 250.0);
    if (!boundary) EXPECT_EQ(b1.b.omega_radps, -80.0);
    // No dissipation in b's frame (collide_and_check checks dK against e and beta too).
    const Vec2 frame = boundary ? b.b.velocity_mps : Vec2::Zero();
    const double k0 = kinetic(a.b, frame) + kinetic(b.b, frame);
    const double k1 = kinetic(a1.b, frame) + kinetic(b1.b, frame);
    EXPECT_NEAR(k1, k0, 1e-12 * k0);
  }
}

TEST(ResolveCollision, NonApproachingContactChangesNothing) {
  const ContactLaw law = granule_law();
  // Receding, and exactly tangential (g_n = 0) with a large tangential velocity.
  for (const Vec2& vb : {Vec2(0.7, 0.0), Vec2(0.2, -3.0)}) {
    Body a = disk(kA0, kM0, 0.5, Vec2(0.2, 0.5), 30.0);
    Body b = disk(kA0, kM0, 0.5, vb, -7.0);
    CollisionOutcome out;
    Body a1, b1;
    EXPECT_TRUE(collide_and_check(a, b, Vec2(1, 0), law, false, &out, &a1, &b1));
    EXPECT_FALSE(out.approaching);
    EXPECT_EQ(a1.b.velocity_mps, a.b.velocity_mps);
    EXPECT_EQ(b1.b.velocity_mps, b.b.velocity_mps);
    EXPECT_EQ(a1.b.omega_radps, 30.0);
    EXPECT_EQ(b1.b.omega_radps, -7.0);
    EXPECT_EQ(out.energy_change_J, 0.0);
  }
}

/// A random contact law: Table I-like values and the edges of the allowed ranges.
ContactLaw random_law(Rng& rng) {
  ContactLaw law;
  law.mu = rng.chance(0.2) ? 0.0 : rng.uniform(0.0, 1.0);
  const double u = rng.uniform(0.0, 1.0);
  law.beta0 = u < 0.2 ? -1.0 : u < 0.3 ? 0.0 : u < 0.4 ? 1.0 : rng.uniform(-1.0, 1.0);
  law.e0 = rng.uniform(0.0, 1.0);
  law.v0_mps = rng.chance(0.8) ? 1.0 : rng.log_uniform(0.1, 10.0);
  const double v = rng.uniform(0.0, 1.0);
  law.v_crit_mps = v < 0.5 ? 1e-6 : v < 0.7 ? 0.0 : v < 0.8 ? 0.5 : 1e-3;
  law.model = rng.chance(0.2) ? RestitutionModel::Constant : RestitutionModel::VelocityDependent;
  return law;
}

TEST(ResolveCollision, RandomCollisionsObeyEveryInvariant) {
  Rng rng(20240611);
  int failures = 0, approaching = 0, sliding = 0, sticking = 0, walls = 0, clamped = 0, vcrit = 0;
  for (int k = 0; k < 10000 && failures < 10; ++k) {
    const ContactLaw law = random_law(rng);
    auto random_disk = [&rng]() {
      const double radius = rng.log_uniform(3e-4, 2e-2);
      const double mass = rng.log_uniform(1e-7, 1e-3);
      const double q = rng.uniform(0.1, 1.0);
      const Vec2 v(rng.uniform(-2, 2), rng.uniform(-2, 2));
      const double omega = rng.chance(0.1) ? 0.0 : rng.uniform(-2, 2) / radius;
      return disk(radius, mass, q, v, omega, Vec2(rng.uniform(-0.1, 0.1), rng.uniform(0, 0.3)));
    };
    Body a = random_disk();
    const bool is_wall = rng.chance(0.2);
    Body b = is_wall ? wall(Vec2(rng.uniform(-1, 1) * rng.uniform(0, 1), rng.uniform(-2, 2)))
                     : random_disk();
    const Vec2 n = rng.unit();
    // Make most contacts closing, some barely (tiny g_n), some receding.
    const double gn = contact_velocity(a.b, b.b, n).dot(n);
    const double want = rng.uniform(0.0, 1.0);
    if (want < 0.8 && gn <= 0.0) a.b.velocity_mps += (-gn + rng.log_uniform(1e-3, 2.0)) * n;
    if (want >= 0.8 && want < 0.85) a.b.velocity_mps += (-gn + rng.log_uniform(1e-10, 1e-5)) * n;
    if (want >= 0.9 && gn > 0.0) a.b.velocity_mps -= (gn + rng.uniform(0.0, 1.0)) * n;
    if (rng.chance(0.05))
      a.b.velocity_mps +=
          -contact_velocity(a.b, b.b, n).dot(Vec2(-n.y(), n.x())) * Vec2(-n.y(), n.x());
    const bool force = rng.chance(0.1);
    CollisionOutcome out;
    const bool smooth = force && k % 2 == 0;  // TC's smooth collisions (no extra draw)
    const ::testing::AssertionResult ok =
        collide_and_check(a, b, n, law, force, &out, nullptr, nullptr, smooth);
    if (!ok) {
      ++failures;
      ADD_FAILURE() << "collision " << k << (is_wall ? " (wall)" : "") << ": " << ok.message();
    }
    if (out.approaching) {
      ++approaching;
      (out.sliding ? sliding : sticking)++;
      walls += is_wall;
      clamped += out.clamped;
      vcrit += out.below_v_crit;
    }
  }
  EXPECT_EQ(failures, 0);
  // Coverage: every branch was exercised.
  EXPECT_GT(approaching, 8000);
  EXPECT_GT(sliding, 1000);
  EXPECT_GT(sticking, 1000);
  EXPECT_GT(walls, 1000);
  EXPECT_GT(clamped, 10);
  EXPECT_GT(vcrit, 10);
}

}  // namespace
}  // namespace vibrobed

// Engine-level physics, each property checked on its own from the event observer's
// before/after states (never from the engine's own bookkeeping): contact at every pair
// collision and no stale event processed; exact periodic unwrapping; the contact law of each
// kind of contact (granule, intruder, floor, ceiling, side wall); spin and angular momentum;
// the minimum rebound; an energy balance summed independently of resolve_collision.
// Every run here completes: the collapse knobs it needs are set explicitly in its Scene.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "test_util.hpp"
#include "vibrobed/core/engine.hpp"

namespace vibrobed {
namespace {

using test::make_disk;

/// A static, gravity-free box whose collapse knobs are set explicitly (no TC, no v_crit, no
/// minimum rebound): every collision uses its contact law as written.
Scene quiet_box(bool periodic) {
  Scene s;
  s.name = "physics";
  s.gamma = 0.0;
  s.gravity_mps2 = 0.0;
  s.periodic_x = periodic;
  s.width_d0 = 30;
  s.ceiling_d0 = 40;
  s.collapse = CollapseModel::VCrit;
  s.v_crit_mps = 0.0;
  s.v_rebound_mps = 0.0;
  s.restitution = RestitutionModel::Constant;
  s.intruders.clear();
  return s;
}

/// Separation vector from a to b, nearest periodic image in x.
Vec2 separation(const DiskState& a, const DiskState& b, double width_m, bool periodic) {
  Vec2 dr = b.position_m - a.position_m;
  if (periodic) dr.x() -= width_m * std::round(dr.x() / width_m);
  return dr;
}

/// Normal relative velocity of a pair along the unit normal from a to b (> 0: closing).
double closing_speed(const DiskState& a, const DiskState& b, const Vec2& n) {
  return (a.velocity_mps - b.velocity_mps).dot(n);
}

/// Tangential relative velocity at the contact point, t = z x n (the collision law's sign).
double contact_slip(const DiskState& a, const DiskState& b, const Vec2& n) {
  const Vec2 t(-n.y(), n.x());
  return (a.velocity_mps - b.velocity_mps).dot(t) + a.radius_m * a.omega_radps +
         b.radius_m * b.omega_radps;
}

double energy_J(const DiskState& d, double g_mps2) {
  return 0.5 * d.mass_kg * d.velocity_mps.squaredNorm() +
         0.5 * d.inertia_kgm2 * d.omega_radps * d.omega_radps +
         d.mass_kg * g_mps2 * d.position_m.y();
}

// --- contact and staleness ------------------------------------------------------------------

struct ContactStats {
  std::uint64_t pairs = 0, stale_processed = 0;
  double max_gap_d0 = 0.0;
};

/// Observes every pair event: the gap computed here from the states before the collision
/// (nearest image) must vanish, and the partner must not have collided since the prediction.
ContactStats observe_contacts(Engine& e, double t_end_s) {
  ContactStats c;
  const double w = e.width_m(), d0 = e.granule_diameter_m();
  const bool periodic = e.scene().periodic_x;
  e.set_event_observer([&](const EventRecord& r) {
    if (r.type != EventType::Pair) return;
    ++c.pairs;
    const Vec2 dr = separation(r.before_i, r.before_j, w, periodic);
    const double gap = dr.norm() - (r.before_i.radius_m + r.before_j.radius_m);
    c.max_gap_d0 = std::max(c.max_gap_d0, std::abs(gap) / d0);
    if (r.partner_counter_predicted != r.partner_counter_now) ++c.stale_processed;
  });
  e.advance_to(t_end_s);
  e.set_event_observer({});
  return c;
}

/// The paper's main bed without its intruder, with the collapse knobs set explicitly (TC with
/// t_c = 1e-5 s, v_crit = 1e-6 m/s and the minimum rebound 1e-2 m/s, which carries it).
Scene paper_bed(std::uint64_t seed) {
  Scene s;
  s.collapse = CollapseModel::TC;
  s.tc_s = 1e-5;
  s.v_crit_mps = 1e-6;
  s.v_rebound_mps = 1e-2;
  s.intruders.clear();
  s.seed = seed;
  return s;
}

// The paper's bed (collapse knobs explicit: TC with t_c = 1e-5 s and the minimum rebound
// 1e-2 m/s, which carries it): many events are stale there (partners that collided since),
// and none may be processed as a collision; every collision is at contact to 1e-9 d0.
TEST(PhysicsContact, EveryPairCollisionIsAtContactAndNoStaleEventIsProcessed) {
  const Scene s = paper_bed(3);
  Engine e(s);
  const ContactStats c = observe_contacts(e, 0.6);
  std::printf("bed: %llu pair collisions, %llu stale entries skipped, max |gap| %.2e d0\n",
              static_cast<unsigned long long>(c.pairs),
              static_cast<unsigned long long>(e.stats().events.stale), c.max_gap_d0);
  ASSERT_DOUBLE_EQ(e.time(), 0.6);
  EXPECT_GT(c.pairs, 10000u);
  EXPECT_GT(e.stats().events.stale, c.pairs / 20) << "the run must exercise stale entries";
  EXPECT_EQ(c.stale_processed, 0u) << "a stale event was processed as a collision";
  EXPECT_LE(c.max_gap_d0, 1e-9) << "a collision at a distance (|r_ij| != sigma_ij)";
  EXPECT_EQ(c.pairs, e.stats().events.pair);
}

// The same in an elastic gas without gravity (long straight flights, many stale entries).
TEST(PhysicsContact, ElasticGasCollidesOnlyAtContact) {
  Scene s = quiet_box(true);
  s.num_granules = 300;
  s.lattice_spacing_d0 = 1.5;
  s.initial_speed_mps = 0.2;
  s.granule_granule = {0.0, -1.0, 0.0};
  s.granule_wall = {0.0, -1.0, 0.0};
  Engine e(s);
  const ContactStats c = observe_contacts(e, 2.0);
  std::printf("gas: %llu pair collisions, %llu stale, max |gap| %.2e d0\n",
              static_cast<unsigned long long>(c.pairs),
              static_cast<unsigned long long>(e.stats().events.stale), c.max_gap_d0);
  EXPECT_GT(c.pairs, 20000u);
  EXPECT_GT(e.stats().events.stale, 1000u);
  EXPECT_EQ(c.stale_processed, 0u);
  EXPECT_LE(c.max_gap_d0, 1e-9);
}

// --- periodic unwrapping --------------------------------------------------------------------

// Elastic disks in a narrow periodic box (W = 10 d0), no gravity: each disk's unwrapped x must
// equal x0 + the integral of its vx, the integral summed here from the observer's states (vx
// is piecewise constant between the disk's collisions). The disks cross the seam many times.
TEST(PhysicsPeriodic, UnwrappedXIsTheIntegralOfVx) {
  Scene s = quiet_box(true);
  s.width_d0 = 10;
  s.num_granules = 20;
  s.lattice_spacing_d0 = 2.0;
  s.initial_speed_mps = 0.3;
  s.granule_granule = {0.0, -1.0, 0.0};
  s.granule_wall = {0.0, -1.0, 0.0};
  s.seed = 11;
  Engine e(s);
  const std::size_t n = e.num_disks();
  std::vector<double> x_int(n), t_last(n, 0.0), vx(n);
  std::vector<int> crossings(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    x_int[i] = e.disk(i).position_m.x();
    vx[i] = e.disk(i).velocity_mps.x();
  }
  double max_err = 0.0;
  const double w = e.width_m();
  auto touch = [&](std::size_t i, const DiskState& before, const DiskState& after, double t) {
    x_int[i] += vx[i] * (t - t_last[i]);
    crossings[i] += before.image_x != after.image_x;
    max_err = std::max(max_err, std::abs(before.position_m.x() + before.image_x * w - x_int[i]));
    t_last[i] = t;
    vx[i] = after.velocity_mps.x();
  };
  e.set_event_observer([&](const EventRecord& r) {
    touch(r.i, r.before_i, r.after_i, r.time_s);
    if (r.j >= 0) touch(static_cast<std::size_t>(r.j), r.before_j, r.after_j, r.time_s);
  });
  e.advance_to(2.0);
  int min_crossings = 1 << 30;
  for (std::size_t i = 0; i < n; ++i) {
    const DiskState d = e.disk(i);
    const double x_unwrapped = d.position_m.x() + static_cast<double>(d.image_x) * w;
    const double expected = x_int[i] + vx[i] * (e.time() - t_last[i]);
    max_err = std::max(max_err, std::abs(x_unwrapped - expected));
    EXPECT_GE(d.position_m.x(), 0.0);
    EXPECT_LT(d.position_m.x(), w);
    min_crossings = std::min(min_crossings, crossings[i]);
  }
  std::printf(
      "unwrapping: max |x + image_x W - (x0 + int vx dt)| = %.2e m; fewest seam "
      "crossings of a disk %d\n",
      max_err, min_crossings);
  EXPECT_LE(max_err, 1e-12) << "unwrapped x differs from x0 + int vx dt";
  EXPECT_GE(min_crossings, 5) << "every disk must cross the seam many times";
  // Without collisions, a lone disk is exactly x0 + vx t.
  Scene lone = quiet_box(true);
  lone.width_d0 = 10;
  lone.num_granules = 1;  // validate() checks the lattice even for explicit states
  const double d0 = lone.granule_diameter_m;
  DiskState a = make_disk(3 * d0, 20 * d0, 0.5 * d0, 1e-5);
  for (const double v : {0.37, -0.41}) {
    a.velocity_mps = {v, 0.0};
    Engine one(lone, {a});
    one.advance_to(1.0);
    const DiskState d = one.disk(0);
    EXPECT_NEAR(d.position_m.x() + d.image_x * one.width_m(), 3 * d0 + v * 1.0, 1e-12) << v;
    EXPECT_EQ(d.image_x, static_cast<std::int64_t>(std::floor((3 * d0 + v) / one.width_m())));
  }
}

// --- contact laws per contact kind ----------------------------------------------------------

/// Measured normal restitution of one event: -(closing speed after) / (closing speed before),
/// with the wall or floor as the partner for boundary events.
double measured_e(const EventRecord& r, double width_m, bool periodic) {
  if (r.type == EventType::Pair) {
    const Vec2 n = separation(r.before_i, r.before_j, width_m, periodic).normalized();
    return -closing_speed(r.after_i, r.after_j, n) / closing_speed(r.before_i, r.before_j, n);
  }
  const Vec2 n = r.normal;
  const Vec2 vb(0.0, r.boundary_vy_mps);
  return -(r.after_i.velocity_mps - vb).dot(n) / (r.before_i.velocity_mps - vb).dot(n);
}

// Intruder-granule, granule-granule, intruder-wall and granule-wall contacts each have their
// own restitution (constant model, mu = 0): one collision of each kind, set up with explicit
// states in a box with side walls, checked against 1 - e0 of its own law, measured from the
// states. A granule-granule contact must not use the intruder's law, nor the reverse.
TEST(PhysicsContactLaws, EachContactKindUsesItsOwnLaw) {
  Scene s = quiet_box(false);
  s.granule_granule = {0.0, -1.0, 0.1};  // e = 0.9
  s.granule_wall = {0.0, -1.0, 0.3};     // e = 0.7
  s.intruder_contacts_set = true;
  s.intruder_granule = {0.0, -1.0, 0.5};  // e = 0.5
  s.intruder_wall = {0.0, -1.0, 0.6};     // e = 0.4
  const double d0 = s.granule_diameter_m, m = s.granule_mass_kg;
  // Row 1 (y = 10 d0): granule A -> granule B. Row 2 (y = 25 d0): intruder I (d = 4 d0) hit
  // by granule C. Later: A hits the left wall, I the right wall, a granule the ceiling/floor.
  DiskState A = make_disk(10 * d0, 10 * d0, 0.5 * d0, m);
  DiskState B = make_disk(13 * d0, 10 * d0, 0.5 * d0, m);
  A.velocity_mps = {0.2, 0.0};
  DiskState I = make_disk(15 * d0, 25 * d0, 2 * d0, 4 * m);
  I.intruder = true;
  DiskState C = make_disk(9 * d0, 25 * d0, 0.5 * d0, m);
  C.velocity_mps = {0.3, 0.0};
  DiskState F = make_disk(25 * d0, 30 * d0, 0.5 * d0, m);  // to the ceiling
  F.velocity_mps = {0.0, 0.25};
  DiskState G = make_disk(27 * d0, 6 * d0, 0.5 * d0, m);  // to the floor
  G.velocity_mps = {0.0, -0.15};
  Engine e(s, {A, B, I, C, F, G});
  struct Seen {
    std::string kind;
    double e_measured, e_law;
  };
  std::vector<Seen> seen;
  e.set_event_observer([&](const EventRecord& r) {
    if (r.type == EventType::CellCrossing || r.type == EventType::Recheck) return;
    if (!r.outcome.approaching) return;
    std::string kind;
    double e_law;
    const bool intruder = r.before_i.intruder || (r.j >= 0 && r.before_j.intruder);
    if (r.type == EventType::Pair) {
      kind = intruder ? "intruder-granule" : "granule-granule";
      e_law = intruder ? 0.5 : 0.9;
    } else {
      kind = std::string(intruder ? "intruder-" : "granule-") + to_string(r.type);
      e_law = intruder ? 0.4 : 0.7;
    }
    seen.push_back({kind, measured_e(r, e.width_m(), false), e_law});
  });
  e.advance_to(0.6);
  std::vector<std::string> kinds;
  for (const Seen& k : seen) {
    EXPECT_NEAR(k.e_measured, k.e_law, 1e-9) << k.kind << " used the wrong contact law";
    kinds.push_back(k.kind);
  }
  for (const char* want : {"granule-granule", "intruder-granule"}) {
    EXPECT_NE(std::find(kinds.begin(), kinds.end(), want), kinds.end()) << "no " << want;
  }
  int intruder_walls = 0, granule_walls = 0, ceilings = 0, floors = 0;
  for (const std::string& k : kinds) {
    intruder_walls += k.rfind("intruder-", 0) == 0 && k != "intruder-granule";
    granule_walls += k.rfind("granule-", 0) == 0 && k != "granule-granule";
    ceilings += k.find("ceiling") != std::string::npos;
    floors += k.find("floor") != std::string::npos;
  }
  EXPECT_GE(intruder_walls, 1) << "the intruder never touched a wall";
  EXPECT_GE(granule_walls, 3);
  EXPECT_GE(ceilings, 1);
  EXPECT_GE(floors, 1);
}

// Friction per contact kind: the tangential law (Walton, beta0 = 0 sticking) of the floor acts
// at the floor, and the granules' frictionless law between granules. A granule sliding
// horizontally onto the static floor (Gamma = 0) with mu large leaves rolling: v_t + a w = 0,
// with v_t = v/(1 + q) for a uniform disk (q = 1/2: 2/3 of v) and w = -v_t/a.
TEST(PhysicsContactLaws, FloorFrictionLeavesADiskRollingAndPairsStayFrictionless) {
  Scene s = quiet_box(false);
  s.gravity_mps2 = 9.8;
  s.granule_wall = {2.0, 0.0, 0.5};      // sticking (mu > 0.11 here), e = 0.5
  s.granule_granule = {0.0, -1.0, 0.0};  // frictionless, elastic
  const double d0 = s.granule_diameter_m, m = s.granule_mass_kg, a = 0.5 * d0;
  DiskState D = make_disk(5 * d0, 3 * d0, a, m);
  D.velocity_mps = {0.1, -0.2};
  Engine e(s, {D});
  std::vector<EventRecord> floors;
  e.set_event_observer([&](const EventRecord& r) {
    if (r.type == EventType::Floor) floors.push_back(r);
  });
  while (floors.empty() && e.time() < 0.1) ASSERT_TRUE(e.step());
  ASSERT_EQ(floors.size(), 1u);
  const EventRecord& r = floors[0];
  const double vx = r.before_i.velocity_mps.x();
  EXPECT_NEAR(r.after_i.velocity_mps.x(), vx / 1.5, 1e-12);
  EXPECT_NEAR(r.after_i.omega_radps, -vx / 1.5 / a, 1e-9);
  EXPECT_NEAR(r.after_i.velocity_mps.y(), -0.5 * r.before_i.velocity_mps.y(), 1e-12);
  // Angular momentum about the contact point is conserved (the floor's impulse acts there):
  // L = I w - m a vx (contact point below the centre).
  const double L0 = r.before_i.inertia_kgm2 * r.before_i.omega_radps - m * a * vx;
  const double L1 =
      r.after_i.inertia_kgm2 * r.after_i.omega_radps - m * a * r.after_i.velocity_mps.x();
  EXPECT_NEAR(L1, L0, 1e-12 * std::abs(L0));
}

// --- rotation -------------------------------------------------------------------------------

// A gas of rough disks (friction mu, tangential restitution cap beta0 = 0.3, e = 0.8; no
// gravity) that starts without spin: every collision must conserve the pair's linear momentum
// and its angular momentum (orbital about the origin, with the partner's nearest image, plus
// spin), and leave the tangential slip at -beta times the slip before, with beta = beta0
// (sticking, mu large) or from Coulomb's law (sliding, mu small), all computed here from the
// states. The spins the collisions build up are then nonzero.
TEST(PhysicsRotation, SpinAndAngularMomentumThroughCollisionSequences) {
  for (const double mu : {2.0, 0.05}) {  // 2: the carried maximum (core/limits.hpp)
    Scene s = quiet_box(true);
    s.num_granules = 120;
    s.lattice_spacing_d0 = 1.6;
    s.initial_speed_mps = 0.2;
    s.granule_granule = {mu, 0.3, 0.2};  // e = 0.8, beta0 = 0.3
    s.granule_wall = {0.0, -1.0, 0.0};
    s.seed = 9;
    const double m = s.granule_mass_kg;
    Engine e(s);
    int pairs = 0, sliding = 0, sticking = 0;
    double max_slip_err = 0.0, max_dp = 0.0, max_dL = 0.0;
    e.set_event_observer([&](const EventRecord& r) {
      if (r.type != EventType::Pair || !r.outcome.approaching) return;
      ++pairs;
      const DiskState &bi = r.before_i, &bj = r.before_j, &ai = r.after_i, &aj = r.after_j;
      const Vec2 dr = separation(bi, bj, e.width_m(), true);
      const Vec2 n = dr.normalized();
      const double gn = closing_speed(bi, bj, n);
      const double gt = contact_slip(bi, bj, n);
      const double gt_after = contact_slip(ai, aj, n);
      // Effective masses: 1/m_n = 1/m_i + 1/m_j, 1/m_t = 1/m_n + a_i^2/I_i + a_j^2/I_j.
      const double inv_mn = 1 / bi.mass_kg + 1 / bj.mass_kg;
      const double inv_mt = inv_mn + bi.radius_m * bi.radius_m / bi.inertia_kgm2 +
                            bj.radius_m * bj.radius_m / bj.inertia_kgm2;
      const double coulomb = -1.0 + mu * (1 + 0.8) * (inv_mt / inv_mn) * gn / std::abs(gt);
      const double beta = std::min(0.3, coulomb);
      (beta < 0.3 ? sliding : sticking)++;
      max_slip_err = std::max(max_slip_err, std::abs(gt_after + beta * gt) / std::abs(gt));
      const Vec2 ri = bi.position_m, rj = bi.position_m + dr;
      const Vec2 dp = m * (ai.velocity_mps + aj.velocity_mps - bi.velocity_mps - bj.velocity_mps);
      auto L = [&](const DiskState& a, const DiskState& b) {
        return a.mass_kg * test::cross(ri, a.velocity_mps) + a.inertia_kgm2 * a.omega_radps +
               b.mass_kg * test::cross(rj, b.velocity_mps) + b.inertia_kgm2 * b.omega_radps;
      };
      const double scale = m * (bi.velocity_mps.norm() + bj.velocity_mps.norm());
      max_dp = std::max(max_dp, dp.norm() / scale);
      max_dL = std::max(max_dL, std::abs(L(ai, aj) - L(bi, bj)) / (scale * e.width_m()));
    });
    e.advance_to(1.0);
    double max_spin = 0.0;
    for (const DiskState& d : e.snapshot()) max_spin = std::max(max_spin, std::abs(d.omega_radps));
    std::printf(
        "mu = %g: %d collisions (%d sticking, %d sliding), max slip error %.1e, "
        "momentum %.1e, angular momentum %.1e, max spin %.1f rad/s\n",
        mu, pairs, sticking, sliding, max_slip_err, max_dp, max_dL, max_spin);
    EXPECT_GE(pairs, 500) << "mu = " << mu;
    EXPECT_LE(max_slip_err, 1e-9) << "mu = " << mu << ": tangential law violated";
    EXPECT_GT(mu > 1 ? sticking : sliding, pairs / 2) << "mu = " << mu;
    EXPECT_LE(max_dp, 1e-12) << "mu = " << mu << ": linear momentum not conserved";
    EXPECT_LE(max_dL, 1e-12) << "mu = " << mu << ": angular momentum not conserved";
    EXPECT_GT(max_spin, 10.0) << "mu = " << mu << ": friction must spin the disks";
  }
}

// --- minimum rebound ------------------------------------------------------------------------

// With v_rebound set, a collision whose rebound e g_n would be slower than v_rebound separates
// at exactly v_rebound; a faster one keeps e g_n. Pair and floor contacts alike.
TEST(PhysicsMinimumRebound, SlowCollisionsSeparateAtTheMinimumReboundSpeed) {
  Scene s = quiet_box(false);
  s.v_rebound_mps = 0.01;
  s.granule_granule = {0.0, -1.0, 0.5};  // e = 0.5
  s.granule_wall = {0.0, -1.0, 0.5};
  const double d0 = s.granule_diameter_m, m = s.granule_mass_kg;
  // Pair 1: closing at 0.012 m/s: e g_n = 0.006 < 0.01 -> rebound 0.01.
  // Pair 2: closing at 0.08 m/s: e g_n = 0.04 > 0.01 -> rebound 0.04.
  // Floor: a disk falling at 0.015 m/s onto the static floor -> leaves at 0.01 m/s.
  DiskState A = make_disk(4 * d0, 10 * d0, 0.5 * d0, m),
            B = make_disk(5.2 * d0, 10 * d0, 0.5 * d0, m);
  A.velocity_mps = {0.006, 0.0};
  B.velocity_mps = {-0.006, 0.0};
  DiskState C = make_disk(14 * d0, 20 * d0, 0.5 * d0, m),
            D = make_disk(16 * d0, 20 * d0, 0.5 * d0, m);
  C.velocity_mps = {0.04, 0.0};
  D.velocity_mps = {-0.04, 0.0};
  DiskState F = make_disk(25 * d0, 0.6 * d0, 0.5 * d0, m);
  F.velocity_mps = {0.0, -0.015};
  Engine e(s, {A, B, C, D, F});
  std::vector<double> pair_rebound, floor_rebound;
  e.set_event_observer([&](const EventRecord& r) {
    if (r.type == EventType::Pair) {
      const Vec2 n = separation(r.before_i, r.before_j, e.width_m(), false).normalized();
      pair_rebound.push_back(-closing_speed(r.after_i, r.after_j, n));
    } else if (r.type == EventType::Floor) {
      floor_rebound.push_back(r.after_i.velocity_mps.y());
    }
  });
  e.advance_to(0.05);
  ASSERT_EQ(pair_rebound.size(), 2u);
  std::sort(pair_rebound.begin(), pair_rebound.end());
  EXPECT_NEAR(pair_rebound[0], 0.01, 1e-12) << "slow pair not raised to v_rebound";
  EXPECT_NEAR(pair_rebound[1], 0.04, 1e-12) << "fast pair must keep e g_n";
  ASSERT_GE(floor_rebound.size(), 1u);
  EXPECT_NEAR(floor_rebound[0], 0.01, 1e-12) << "slow floor impact not raised to v_rebound";
  EXPECT_EQ(e.stats().min_rebounds, 2u);
}

// --- TC model -------------------------------------------------------------------------------

// TC model (Luding-McNamara): a collision is elastic when EITHER disk collided less than t_c
// ago, else it has e = 1 - e0. The test keeps its own record of each disk's last collision
// (from the observer) and checks the measured restitution of every pair collision against it,
// in a gas where t_c (2 ms) is a sizeable fraction of the mean free time.
TEST(PhysicsCollapseModel, TcMakesACollisionElasticWhenEitherDiskCollidedRecently) {
  Scene s = quiet_box(true);
  s.num_granules = 120;
  s.lattice_spacing_d0 = 1.6;
  s.initial_speed_mps = 0.2;
  s.granule_granule = {0.0, -1.0, 0.2};  // e = 0.8
  s.granule_wall = {0.0, -1.0, 0.2};
  s.collapse = CollapseModel::TC;
  s.tc_s = 2e-3;
  s.seed = 21;
  Engine e(s);
  std::vector<double> last(e.num_disks(), -kInf);
  int recent_i = 0, recent_j_only = 0, neither = 0;
  double max_err = 0.0;
  e.set_event_observer([&](const EventRecord& r) {
    if (r.type == EventType::CellCrossing || r.type == EventType::Recheck) return;
    if (!r.outcome.approaching) return;
    if (r.type == EventType::Pair) {
      const std::size_t j = static_cast<std::size_t>(r.j);
      const bool ri = r.time_s - last[r.i] < s.tc_s, rj = r.time_s - last[j] < s.tc_s;
      const double want = (ri || rj) ? 1.0 : 0.8;
      max_err = std::max(max_err, std::abs(measured_e(r, e.width_m(), true) - want));
      (ri ? recent_i : rj ? recent_j_only : neither)++;
      last[j] = r.time_s;
    }
    last[r.i] = r.time_s;
  });
  e.advance_to(0.5);
  std::printf(
      "TC: %d collisions with i recent, %d with only j recent, %d with neither; max |e - "
      "expected| %.1e\n",
      recent_i, recent_j_only, neither, max_err);
  // (149, 19 and 601 in 0.5 s.)
  EXPECT_GT(recent_i, 100);
  EXPECT_GT(recent_j_only, 10) << "no collision tests the partner's side of the rule";
  EXPECT_GT(neither, 400);
  EXPECT_LE(max_err, 1e-9) << "the TC rule was not applied as written";
}

// --- energy balance, summed independently ---------------------------------------------------

// The vibrated bed (collapse knobs explicit): the total energy from snapshots must equal the
// initial energy plus the sum, over processed events, of the energy change of the disks
// involved computed here from the observer's states (kinetic + rotational + m g y): the
// floor's work at floor events, the losses at pair and static-wall events. Each pair and
// static-wall collision may only lose energy; the floor puts energy in on balance. The
// engine's own books (stats) must agree with these independent sums.
TEST(PhysicsEnergy, BalanceFromObservedStatesMatchesSnapshotsAndTheEngineBooks) {
  const Scene s = paper_bed(2);
  Engine e(s);
  const double g = s.gravity_mps2;
  auto total = [&]() {
    double sum = 0.0;
    for (const DiskState& d : e.snapshot()) sum += energy_J(d, g);
    return sum;
  };
  const double e0 = total();
  double floor_work = 0.0, pair_loss = 0.0, wall_loss = 0.0, max_pair_gain = 0.0, max_kinetic = 0.0;
  int clusters = 0, clusters_pushed = 0;
  e.set_event_observer([&](const EventRecord& r) {
    double de = energy_J(r.after_i, g) - energy_J(r.before_i, g);
    if (r.j >= 0) de += energy_J(r.after_j, g) - energy_J(r.before_j, g);
    double scale = energy_J(r.before_i, 0.0) + (r.j >= 0 ? energy_J(r.before_j, 0.0) : 0.0);
    // A jammed cluster (engine_jam.cpp): the other disks it moved count too.
    for (std::size_t k = 0; k < r.cluster.size(); ++k) {
      de += energy_J(r.cluster_after[k], g) - energy_J(r.cluster_before[k], g);
      scale += energy_J(r.cluster_before[k], 0.0);
    }
    if (r.cluster_floor_work) {
      ++clusters_pushed;
      floor_work += de;
      return;
    }
    switch (r.type) {
      case EventType::Floor:
        floor_work += de;
        break;
      case EventType::Pair: {
        pair_loss -= de;
        // Only the minimum rebound (normal separation at exactly v_rebound) may add energy.
        const Vec2 n = separation(r.before_i, r.before_j, e.width_m(), true).normalized();
        const double rebound = -closing_speed(r.after_i, r.after_j, n);
        if (r.outcome.plastic) ++clusters;
        if (rebound > s.v_rebound_mps * (1 + 1e-9) || r.outcome.plastic)
          max_pair_gain = std::max(max_pair_gain, de - 1e-12 * scale);
        break;
      }
      case EventType::Ceiling:
      case EventType::Wall:
        wall_loss -= de;
        break;
      default:
        EXPECT_LE(std::abs(de), 1e-12 * scale + 1e-20) << to_string(r.type) << " changed energy";
    }
  });
  double max_err = 0.0;
  for (int k = 1; k <= 50; ++k) {
    e.advance_to(0.6 * k / 50);
    const double err = total() - (e0 + floor_work - pair_loss - wall_loss);
    max_kinetic = std::max(max_kinetic, e.kinetic_energy_J());
    max_err = std::max(max_err, std::abs(err));
  }
  std::printf(
      "energy: floor work %.4e J, pair loss %.4e J, wall loss %.4e J, max error %.2e J; jammed "
      "clusters %d (+%d pushed by the floor)\n",
      floor_work, pair_loss, wall_loss, max_err, clusters, clusters_pushed);
  EXPECT_LE(max_err, 1e-9 * max_kinetic) << "snapshots disagree with the observed events";
  EXPECT_LE(max_pair_gain, 0.0) << "a pair collision gained energy";
  EXPECT_GT(pair_loss, 0.0);
  EXPECT_GT(floor_work, 0.5 * pair_loss) << "the floor must drive the bed";
  const RunStats& st = e.stats();
  EXPECT_NEAR(st.energy_from_floor_J, floor_work, 1e-9 * max_kinetic);
  EXPECT_NEAR(st.energy_dissipated_J, pair_loss + wall_loss, 1e-9 * max_kinetic);
}

// --- Engine::check_invariants ---------------------------------------------------------------

// check_invariants agrees with the tests' own brute-force geometry (test_util.hpp) on a
// running bed, and reports exactly what a hand-made state holds: touching disks (overlap 0),
// a disk whose bottom is 1e-3 d0 above the floor (nothing below), and the energy balance.
// (States that overlap, lie below the floor or hold NaN cannot be built through the public
// API -- the explicit-state constructor refuses them, tested here -- so check_invariants'
// detection of such states is exercised by `vibrobed run --check-every` only on real runs.)
TEST(PhysicsInvariants, CheckInvariantsAgreesWithBruteForceAndRefusedStates) {
  Scene s;
  s.collapse = CollapseModel::TC;
  s.v_rebound_mps = 1e-2;
  s.seed = 4;
  Engine e(s);
  for (int k = 1; k <= 10; ++k) {
    e.advance_to(0.05 * k);
    const InvariantReport rep = e.check_invariants();
    const test::Geometry g = test::check_geometry(e);
    EXPECT_EQ(rep.non_finite, 0u);
    EXPECT_NEAR(rep.max_overlap_m, g.max_overlap_m, 1e-18) << "t = " << e.time();
    EXPECT_NEAR(rep.max_below_floor_m, g.max_floor_penetration_m, 1e-18) << "t = " << e.time();
    EXPECT_NEAR(rep.max_above_ceiling_m, g.max_ceiling_penetration_m, 1e-18);
    EXPECT_EQ(rep.energy_balance_error_J, e.energy_balance_error_J());
    EXPECT_TRUE(rep.ok(1e-9 * s.granule_diameter_m));
  }
  Scene box = quiet_box(true);
  const double d0 = box.granule_diameter_m, m = box.granule_mass_kg;
  DiskState a = make_disk(0.25 * d0, 10 * d0, 0.5 * d0, m);
  // b is 1e-9 d0 from touching a across the seam.
  DiskState b = make_disk(box.width_m() - (0.75 + 1e-9) * d0, 10 * d0, 0.5 * d0, m);
  Engine t(box, {a, b});
  const InvariantReport rep = t.check_invariants();
  EXPECT_NEAR(rep.max_overlap_m, 0.0, 1e-15);
  EXPECT_EQ(rep.non_finite, 0u);
  // The refused states: overlap through the seam, below the floor, NaN.
  b.position_m.x() = box.width_m() - 0.5 * d0;
  EXPECT_THROW(Engine(box, {a, b}), SceneError);
  DiskState low = make_disk(5 * d0, 0.4 * d0, 0.5 * d0, m);
  EXPECT_THROW(Engine(box, {low}), SceneError);
  DiskState bad = make_disk(5 * d0, 5 * d0, 0.5 * d0, m);
  bad.velocity_mps.x() = std::nan("");
  EXPECT_THROW(Engine(box, {bad}), SceneError);
}

}  // namespace
}  // namespace vibrobed

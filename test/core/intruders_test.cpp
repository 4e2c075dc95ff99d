// Several intruders: ids, insertion at x, the replace rules, removal, contacts between
// intruders, and the big-disk cell lists against a brute-force oracle of the next event.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "test_util.hpp"
#include "vibrobed/core/engine.hpp"
#include "vibrobed/core/event_prediction.hpp"

namespace vibrobed {
namespace {

using test::make_disk;
using test::Rng;

IntruderSpec intruder(double d, double m, double t0, double x_d0) {
  IntruderSpec in;
  in.diameter_ratio = d;
  in.mass_ratio = m;
  in.insert_time_s = t0;
  in.x_d0 = x_d0;
  return in;
}

TEST(SeveralIntruders, IdsPositionsRemovalAndTheEnergyBooks) {
  Scene s;
  s.width_d0 = 60;
  s.num_granules = 300;
  s.intruders = {intruder(5, 1, 0.3, 10), intruder(9, 4, 0.35, 30), intruder(3, 2, 0.4, 50)};
  s.intruders[1].replaces = ReplaceRule::Nearest;
  s.intruders[2].replaces = ReplaceRule::Random;
  s.intruders[1].inertia_factor = 1.0;  // a ring; the others take granule.inertia_factor
  Engine e(s);
  ASSERT_EQ(e.intruders().size(), 3u);
  e.advance_to(0.6);
  const double d0 = s.granule_diameter_m;
  int present = 0;
  for (const IntruderInfo& in : e.intruders()) {
    ASSERT_TRUE(in.present) << "intruder " << in.id << " not inserted by 0.6 s";
    ++present;
    EXPECT_GE(in.inserted_at_s, in.spec.insert_time_s);
    const DiskState d = e.disk(in.index);
    EXPECT_TRUE(d.intruder);
    EXPECT_EQ(d.intruder_id, in.id);
    EXPECT_DOUBLE_EQ(d.radius_m, 0.5 * in.spec.diameter_ratio * d0);
    EXPECT_DOUBLE_EQ(d.mass_kg, in.spec.mass_ratio * s.granule_mass_kg);
    const double q = in.id == 1 ? 1.0 : s.inertia_factor;
    EXPECT_DOUBLE_EQ(d.inertia_kgm2, q * d.mass_kg * d.radius_m * d.radius_m);
  }
  EXPECT_EQ(present, 3);
  EXPECT_EQ(e.intruders()[0].id, 0);
  EXPECT_EQ(e.intruders()[2].id, 2);
  EXPECT_EQ(*e.intruder_index(), e.intruders()[0].index);  // the first: lowest id
  // Removal: the disk becomes a granule where the intruder was.
  const std::size_t idx = e.intruders()[1].index;
  const Vec2 where = e.disk(idx).position_m;
  const IntruderRequest r = e.remove_intruder(1);
  ASSERT_TRUE(r.accepted) << r.message;
  const DiskState g = e.disk(idx);
  EXPECT_FALSE(g.intruder);
  EXPECT_EQ(g.intruder_id, -1);
  EXPECT_DOUBLE_EQ(g.radius_m, 0.5 * d0);
  EXPECT_EQ(g.position_m, where);
  EXPECT_EQ(e.intruders().size(), 2u);
  EXPECT_EQ(e.num_disks(), static_cast<std::size_t>(s.num_granules));
  const IntruderRequest unknown = e.remove_intruder(1);
  EXPECT_FALSE(unknown.accepted);
  EXPECT_NE(unknown.message.find("ids now: 0, 2"), std::string::npos) << unknown.message;
  // A new one gets a new id; the books still balance and nothing overlaps.
  const IntruderRequest again = e.request_intruder(intruder(7, 1, 0.0, 40));
  ASSERT_TRUE(again.accepted) << again.message;
  EXPECT_EQ(again.id, 3);
  e.advance_to(1.5);
  const InvariantReport rep = e.check_invariants();
  EXPECT_LE(rep.max_overlap_m, 1e-12);
  const double scale = e.kinetic_energy_J() + e.potential_energy_J();
  EXPECT_LT(std::abs(rep.energy_balance_error_J), 1e-9 * scale);
}

TEST(SeveralIntruders, ReplaceRulesPickTheirGranule) {
  Scene s;
  s.num_granules = 120;
  Engine probe(s);
  probe.advance_to(0.3);
  const Vec2 spot(0.5 * probe.width_m(), 40 * s.granule_diameter_m);
  std::size_t highest = 0, nearest = 0;
  double y_best = -kInf, d_best = kInf;
  for (std::size_t i = 0; i < probe.num_disks(); ++i) {
    const Vec2 r = probe.disk(i).position_m;
    if (r.y() > y_best) {
      y_best = r.y();
      highest = i;
    }
    double dx = r.x() - spot.x();
    dx -= probe.width_m() * std::round(dx / probe.width_m());
    if (std::hypot(dx, r.y() - spot.y()) < d_best) {
      d_best = std::hypot(dx, r.y() - spot.y());
      nearest = i;
    }
  }
  for (ReplaceRule rule : {ReplaceRule::Highest, ReplaceRule::Nearest, ReplaceRule::Random}) {
    Scene t = s;
    IntruderSpec in = intruder(3, 1, 0.3, 15);
    in.replaces = rule;
    t.intruders = {in};
    Engine e(t);
    e.advance_to(0.3);
    ASSERT_TRUE(e.intruders()[0].present);
    if (rule == ReplaceRule::Highest) EXPECT_EQ(e.intruders()[0].index, highest);
    if (rule == ReplaceRule::Nearest) EXPECT_EQ(e.intruders()[0].index, nearest);
    if (rule == ReplaceRule::Random) {  // seeded: the same scene replaces the same granule
      Engine again(t);
      again.advance_to(0.3);
      EXPECT_EQ(again.intruders()[0].index, e.intruders()[0].index);
    }
  }
}

// Two intruders meet head on (no gravity, no granules near): one exact collision at contact
// that conserves linear and angular momentum (about the origin).
TEST(SeveralIntruders, IntruderIntruderCollisionIsExact) {
  Scene s;
  s.gravity_mps2 = 0.0;
  s.gamma = 0.0;
  s.width_d0 = 100;
  const double d0 = s.granule_diameter_m, m0 = s.granule_mass_kg;
  std::vector<DiskState> disks = {make_disk(20 * d0, 50 * d0, 0.5 * d0, m0)};
  DiskState a = make_disk(40 * d0, 50 * d0, 6 * d0, 5 * m0);
  DiskState b = make_disk(60 * d0, 51 * d0, 4 * d0, 2 * m0);
  a.velocity_mps = {0.1, 0.0};
  b.velocity_mps = {-0.05, 0.0};
  b.omega_radps = 3.0;
  a.intruder = b.intruder = true;
  disks.push_back(a);
  disks.push_back(b);
  Engine e(s, disks);
  ASSERT_EQ(e.intruders().size(), 2u);
  int pairs = 0;
  e.set_event_observer([&](const EventRecord& r) {
    if (r.type != EventType::Pair) return;
    ++pairs;
    EXPECT_EQ(r.i + r.j, 3);  // disks 1 and 2
    EXPECT_NEAR(r.gap_m, 0.0, 1e-15);
    const auto p = [](const DiskState& d) { return d.mass_kg * d.velocity_mps; };
    const Vec2 before = p(r.before_i) + p(r.before_j), after = p(r.after_i) + p(r.after_j);
    EXPECT_NEAR((after - before).norm(), 0.0, 1e-18);
    auto l = [](const DiskState& d) {
      return d.inertia_kgm2 * d.omega_radps + d.mass_kg * (d.position_m.x() * d.velocity_mps.y() -
                                                           d.position_m.y() * d.velocity_mps.x());
    };
    EXPECT_NEAR(l(r.after_i) + l(r.after_j), l(r.before_i) + l(r.before_j), 1e-20);
  });
  e.advance_to(0.2);
  EXPECT_EQ(pairs, 1);
}

// The cell lists with big disks against brute force: with no gravity every trajectory is a
// straight line, so after each event the next contact (pairs over all periodic images, side
// walls, floor at y = 0, ceiling) follows from the states alone. The engine's next collision
// must be exactly there: a big disk missing from a cell would show as a later event.
void next_event_matches_brute_force(bool periodic) {
  Scene s;
  s.gravity_mps2 = 0.0;
  s.gamma = 0.0;
  s.periodic_x = periodic;
  s.width_d0 = 40;
  s.ceiling_d0 = 40;
  s.granule_granule = {0.3, 0.2, 0.3};
  s.granule_wall = {0.3, 0.2, 0.3};
  const double d0 = s.granule_diameter_m, m0 = s.granule_mass_kg;
  const double w = s.width_m(), h = s.ceiling_m();
  Rng rng(periodic ? 11 : 12);
  std::vector<DiskState> disks;
  auto free_spot = [&](const DiskState& d) {
    for (const DiskState& o : disks)
      for (double shift : {-w, 0.0, w}) {
        if (!periodic && shift != 0.0) continue;
        const Vec2 dr(o.position_m.x() + shift - d.position_m.x(),
                      o.position_m.y() - d.position_m.y());
        if (dr.norm() < o.radius_m + d.radius_m + 1e-9) return false;
      }
    return true;
  };
  const double radii[] = {2.5, 4.0, 1.6, 6.0, 3.0};
  for (double rad : radii) {
    for (int tries = 0; tries < 1000; ++tries) {
      const double a = rad * d0;
      DiskState d = make_disk(rng.uniform(periodic ? 0 : a, periodic ? w : w - a),
                              rng.uniform(a + 1e-6, h - a - 1e-6), a, m0 * rad * rad);
      d.velocity_mps = {rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2)};
      d.intruder = true;
      if (free_spot(d)) {
        disks.push_back(d);
        break;
      }
    }
  }
  while (disks.size() < 200) {
    const double a = 0.5 * d0;
    DiskState d = make_disk(rng.uniform(periodic ? 0 : a, periodic ? w : w - a),
                            rng.uniform(a + 1e-6, h - a - 1e-6), a, m0);
    d.velocity_mps = {rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3)};
    if (free_spot(d)) disks.push_back(d);
  }
  Engine e(s, disks);
  // Brute force: the earliest contact from the states now.
  auto brute_next = [&](const std::vector<DiskState>& st, double now) {
    double best = kInf;
    for (std::size_t i = 0; i < st.size(); ++i) {
      const DiskState& a = st[i];
      const double x = a.position_m.x(), y = a.position_m.y(), r = a.radius_m;
      const double vx = a.velocity_mps.x(), vy = a.velocity_mps.y();
      if (vy < 0) best = std::min(best, now + linear_time_to(y, vy, r));
      if (vy > 0) best = std::min(best, now + linear_time_to(y, vy, h - r));
      if (!periodic && vx < 0) best = std::min(best, now + linear_time_to(x, vx, r));
      if (!periodic && vx > 0) best = std::min(best, now + linear_time_to(x, vx, w - r));
      for (std::size_t j = i + 1; j < st.size(); ++j)
        for (double shift : {-w, 0.0, w}) {
          if (!periodic && shift != 0.0) continue;
          const Vec2 dr(st[j].position_m.x() + shift - x, st[j].position_m.y() - y);
          best = std::min(best, now + pair_contact_time(dr, st[j].velocity_mps - a.velocity_mps,
                                                        r + st[j].radius_m));
        }
    }
    return best;
  };
  double expected = brute_next(e.snapshot(), 0.0);
  int events = 0, big_pairs = 0;
  double worst = 0.0;
  e.set_event_observer([&](const EventRecord& r) {
    if (r.type == EventType::CellCrossing || r.type == EventType::Recheck) return;
    ++events;
    if (r.type == EventType::Pair && (r.before_i.intruder || r.before_j.intruder)) ++big_pairs;
    const double err = std::abs(r.time_s - expected);
    worst = std::max(worst, err);
    EXPECT_LT(err, 1e-10) << "event " << events << " (" << to_string(r.type) << ") at " << r.time_s
                          << ", brute force " << expected;
    expected = brute_next(e.snapshot(), r.time_s);
  });
  while (events < 3000 && e.step()) {
    if (::testing::Test::HasFailure()) break;
  }
  std::printf("%s: %d events (%d with a big disk) matched brute force, worst %.3g s\n",
              periodic ? "periodic" : "walls", events, big_pairs, worst);
  EXPECT_GT(big_pairs, 100);
}

TEST(BigDiskCells, NextEventMatchesBruteForcePeriodic) {
  next_event_matches_brute_force(true);
}
TEST(BigDiskCells, NextEventMatchesBruteForceWalls) {
  next_event_matches_brute_force(false);
}

}  // namespace
}  // namespace vibrobed

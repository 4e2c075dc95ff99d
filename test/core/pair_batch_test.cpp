// The batched pair check against the one-pair-at-a-time check it replaces in the cell scans:
// the same contact time to the last bit and the same repair flag, for every batch size (every
// remainder of the SIMD blocks) and every kind of pair (receding, hitting, missing, grazing,
// touching, overlapping, at rest against each other, across the periodic seam).
#include <gtest/gtest.h>

#include <cstring>

#include "test_util.hpp"
#include "vibrobed/core/event_prediction.hpp"
#include "vibrobed/core/pair_batch.hpp"

namespace vibrobed {
namespace {

using test::Rng;

struct Ballistic {
  Vec2 r, v;  // at t_local
  double t_local = 0.0, radius = 0.0, shift_x = 0.0;
};

// What Engine::consider_pair computes: position_at / velocity_at at now, then
// pair_contact_time, written as the engine writes them.
double one_pair_time(const PairProbe& p, const Ballistic& b, bool* repair) {
  const double dt = p.now_s - b.t_local;
  Vec2 rj(b.r.x() + b.v.x() * dt, b.r.y() + (b.v.y() - 0.5 * p.gravity_mps2 * dt) * dt);
  rj.x() += b.shift_x;
  const Vec2 vj(b.v.x(), b.v.y() - p.gravity_mps2 * (p.now_s - b.t_local));
  const double tau =
      pair_contact_time(rj - Vec2(p.rx, p.ry), vj - Vec2(p.vx, p.vy), p.radius + b.radius, repair);
  return p.now_s + tau;
}

bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

// A partner of one of the kinds a scan meets, around the probe.
Ballistic random_partner(Rng& rng, const PairProbe& p) {
  Ballistic b;
  b.radius = rng.chance(0.2) ? rng.uniform(1e-4, 1e-2) : 1.5e-3;
  const double sigma = p.radius + b.radius;
  b.t_local = p.now_s - (rng.chance(0.1) ? 0.0 : rng.log_uniform(1e-9, 0.05));
  const Vec2 n = rng.unit();
  double gap;  // centre distance at now, in units of sigma
  switch (rng.integer(0, 4)) {
    case 0:
      gap = 1.0 - rng.log_uniform(1e-15, 1e-3);
      break;  // overlapping
    case 1:
      gap = 1.0 + rng.log_uniform(1e-15, 1e-6);
      break;  // all but touching
    default:
      gap = rng.uniform(1.0, 4.0);
      break;
  }
  const Vec2 r_now = Vec2(p.rx, p.ry) + gap * sigma * n;
  Vec2 dv = rng.uniform(0.0, 1.0) * rng.unit();
  if (rng.chance(0.1)) dv = -1e-20 * n;  // closing at round-off speed: at rest
  if (rng.chance(0.1)) dv = Vec2::Zero();
  const Vec2 v_now = Vec2(p.vx, p.vy) + dv;
  // Back to t_local along the ballistic motion (the result need not reproduce r_now exactly).
  const double dt = p.now_s - b.t_local;
  b.v = Vec2(v_now.x(), v_now.y() + p.gravity_mps2 * dt);
  b.r = Vec2(r_now.x() - b.v.x() * dt, r_now.y() - (b.v.y() - 0.5 * p.gravity_mps2 * dt) * dt);
  if (rng.chance(0.2)) {  // a periodic image: stored one box width away
    b.shift_x = rng.chance(0.5) ? 0.3 : -0.3;
    b.r.x() -= b.shift_x;
  }
  return b;
}

TEST(PairBatch, EveryTimeIsTheOnePairChecksBitForBit) {
  Rng rng(20261221);
  PairBatch batch;
  int hits = 0, repairs = 0, never = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    PairProbe p;
    p.now_s = rng.chance(0.1) ? 0.0 : rng.uniform(0.0, 1000.0);
    p.gravity_mps2 = rng.chance(0.1) ? 0.0 : 9.81;
    p.rx = rng.uniform(0.0, 0.3);
    p.ry = rng.uniform(-0.01, 0.1);
    p.vx = rng.uniform(-1.0, 1.0);
    p.vy = rng.uniform(-1.0, 1.0);
    p.radius = rng.chance(0.8) ? 1.5e-3 : rng.uniform(1e-3, 2e-2);
    const int n = 1 + trial % PairBatch::kCapacity;  // every remainder of the lane blocks
    std::vector<Ballistic> partners;
    for (int k = 0; k < n; ++k) {
      partners.push_back(random_partner(rng, p));
      const Ballistic& b = partners.back();
      batch.put(k, b.r, b.v, b.t_local, b.radius, b.shift_x, static_cast<std::uint32_t>(k));
    }
    batch.size = n;
    pair_batch_times(p, batch);
    for (int k = 0; k < n; ++k) {
      bool repair = false;
      const double t = one_pair_time(p, partners[static_cast<std::size_t>(k)], &repair);
      ASSERT_TRUE(same_bits(batch.time[k], t))
          << "trial " << trial << " candidate " << k << ": " << batch.time[k] << " vs " << t;
      ASSERT_EQ(batch.overlap[k] != 0.0, repair) << "trial " << trial << " candidate " << k;
      hits += t < kInf && t > p.now_s;
      repairs += repair;
      never += t == kInf;
    }
  }
  // Every kind occurred: future contacts, overlaps collided now, pairs that never meet.
  EXPECT_GT(hits, 1000);
  EXPECT_GT(repairs, 1000);
  EXPECT_GT(never, 1000);
}

TEST(PairBatch, TouchingAndRestingPairsAsTheOnePairCheck) {
  // Dyadic lengths, so that the touching pair's gap is exactly zero (c = 0): radii 2^-10 m.
  const double radius = 0x1p-10, sigma = 2.0 * radius;
  const PairProbe p{2.0, 9.81, 0.125, 0x1p-6, 0.0, 0.0, radius};  // now, g, r, v (at rest), a
  ASSERT_EQ((p.rx + sigma) - p.rx, sigma);
  PairBatch batch;
  // At t_local = now: exactly touching and closing, touching and receding, touching at rest,
  // and closing slower than kSlowestClosingRate_per_s.
  const Vec2 dvs[] = {Vec2(-1.0, 0.0), Vec2(1.0, 0.0), Vec2(0.0, 0.0), Vec2(-1e-14, 0.0)};
  batch.size = 4;
  for (int k = 0; k < 4; ++k)
    batch.put(k, Vec2(p.rx + sigma, p.ry), dvs[k], p.now_s, radius, 0.0, 0);
  pair_batch_times(p, batch);
  EXPECT_EQ(batch.time[0], p.now_s);  // collide now
  EXPECT_EQ(batch.overlap[0], 0.0);   // touching is not an overlap
  EXPECT_EQ(batch.time[1], kInf);
  EXPECT_EQ(batch.time[2], kInf);
  EXPECT_EQ(batch.time[3], kInf);
  for (int k = 0; k < 4; ++k) {  // and as the one-pair check says
    bool repair = true;
    const double tau = pair_contact_time(Vec2(sigma, 0.0), dvs[k], sigma, &repair);
    EXPECT_EQ(batch.time[k], p.now_s + tau) << k;
    EXPECT_FALSE(repair) << k;
  }
}

}  // namespace
}  // namespace vibrobed

// Event prediction against brute force: every prediction is compared with fine sampling of
// the motion, refined by ternary search (for the closest approach, the distance being convex
// in time) and bisection (for the crossing), over many random states including grazing,
// touching and overlapping ones. Tolerances are stated in space (distance, height), where
// round-off is bounded, not in time, where a grazing root is ill-conditioned.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>

#include "test_util.hpp"
#include "vibrobed/core/event_prediction.hpp"

namespace vibrobed {
namespace {

using test::Rng;

/// Bisection of a sign change of f on [lo, hi] with f(lo) > 0 >= f(hi); returns the
/// smallest bracketed time at which f <= 0.
double bisect(const std::function<double(double)>& f, double lo, double hi) {
  for (int k = 0; k < 200 && lo < hi; ++k) {
    const double mid = 0.5 * (lo + hi);
    if (mid <= lo || mid >= hi) break;
    (f(mid) <= 0.0 ? hi : lo) = mid;
  }
  return hi;
}

/// Ternary search for the minimum of a convex f on [lo, hi]; returns the argument.
double convex_argmin(const std::function<double(double)>& f, double lo, double hi) {
  for (int k = 0; k < 200 && hi - lo > 0.0; ++k) {
    const double m1 = lo + (hi - lo) / 3.0, m2 = hi - (hi - lo) / 3.0;
    if (!(m1 > lo && m2 < hi)) break;
    (f(m1) < f(m2) ? hi : lo) = (f(m1) < f(m2) ? m2 : m1);
  }
  return 0.5 * (lo + hi);
}

/// Earliest t in [0, t_end] with f(t) <= 0, for f convex (a distance minus a level):
/// K samples, the first sign change bisected; without one, the minimum is located by ternary
/// search between the neighbours of the smallest sample. kInf when f > 0 throughout.
double first_root_convex(const std::function<double(double)>& f, double t_end, int samples = 200) {
  if (f(0.0) <= 0.0) return 0.0;
  int k_min = 0;
  double f_min = f(0.0), t_prev = 0.0;
  for (int k = 1; k <= samples; ++k) {
    const double t = t_end * k / samples;
    const double v = f(t);
    if (v <= 0.0) return bisect(f, t_prev, t);
    if (v < f_min) {
      f_min = v;
      k_min = k;
    }
    t_prev = t;
  }
  const double lo = t_end * std::max(0, k_min - 1) / samples;
  const double hi = t_end * std::min(samples, k_min + 1) / samples;
  const double t_min = convex_argmin(f, lo, hi);
  if (f(t_min) <= 0.0) return bisect(f, lo, t_min);
  return kInf;
}

// --- pair_contact_time ---------------------------------------------------------------------

struct PairCase {
  Vec2 dr, dv;
  double sigma;
  int kind;
};

enum PairKind {
  kGeneric,
  kGrazing,
  kOverlapReceding,
  kOverlapClosing,
  kTouching,
  kReceding,
  kPerpendicular,
  kNumKinds
};

PairCase random_pair(Rng& rng) {
  PairCase c;
  c.kind = rng.integer(0, kNumKinds - 1);
  c.sigma = rng.log_uniform(1e-4, 3e-2);
  const double speed = rng.log_uniform(1e-4, 5.0);
  const Vec2 u = rng.unit();
  const Vec2 p(-u.y(), u.x());
  switch (c.kind) {
    case kGeneric: {
      c.dr = rng.unit() * c.sigma * rng.uniform(1.0 + 1e-6, 20.0);
      if (rng.chance(0.5)) {
        c.dv = u * speed;  // any direction
      } else {             // roughly towards each other
        const double phi = std::atan2(-c.dr.y(), -c.dr.x()) + rng.uniform(-0.6, 0.6);
        c.dv = speed * Vec2(std::cos(phi), std::sin(phi));
      }
      break;
    }
    case kGrazing: {
      // Impact parameter sigma (1 + delta): the paths touch within 1e-9 (or 1e-7) of sigma.
      const double delta = rng.chance(0.5) ? rng.uniform(-1e-9, 1e-9) : rng.uniform(-1e-7, 1e-7);
      c.dr = c.sigma * (1.0 + delta) * p - c.sigma * rng.uniform(1.5, 20.0) * u;
      c.dv = u * speed;
      break;
    }
    case kOverlapReceding:
    case kOverlapClosing: {
      c.dr = u * c.sigma * rng.uniform(0.01, 0.999);
      Vec2 dv = rng.unit() * speed;
      const bool closing = c.kind == kOverlapClosing;
      if ((dv.dot(c.dr) < 0.0) != closing) dv = -dv;
      if (dv.dot(c.dr) == 0.0) dv += (closing ? -1e-3 : 1e-3) * u;
      c.dv = dv;
      break;
    }
    case kTouching: {
      // |dr| = sigma exactly: Pythagorean triples times a power of two are exact in binary.
      static constexpr std::array<std::array<double, 3>, 4> kTriples{
          {{3, 4, 5}, {5, 12, 13}, {8, 15, 17}, {7, 24, 25}}};
      const auto& tr = kTriples[static_cast<std::size_t>(rng.integer(0, 3))];
      const double s = std::ldexp(1.0, -rng.integer(8, 16));
      const double sx = rng.chance(0.5) ? 1 : -1, sy = rng.chance(0.5) ? 1 : -1;
      c.dr = rng.chance(0.5) ? Vec2(sx * tr[0] * s, sy * tr[1] * s)
                             : Vec2(sx * tr[1] * s, sy * tr[0] * s);
      c.sigma = tr[2] * s;
      c.dv = rng.unit() * speed;
      if (c.dv.dot(c.dr) == 0.0) c.dv = -c.dr;
      break;
    }
    case kReceding: {
      c.dr = u * c.sigma * rng.uniform(1.0 + 1e-6, 20.0);
      Vec2 dv = rng.unit() * speed;
      if (dv.dot(c.dr) < 0.0) dv = -dv;
      c.dv = dv;
      break;
    }
    default: {  // exactly perpendicular: dr.dv = 0, the pair neither closes nor recedes
      const double x = c.sigma * rng.uniform(0.5, 3.0);
      c.dr = rng.chance(0.5) ? Vec2(x, 0.0) : Vec2(0.0, -x);
      c.dv = c.dr.x() != 0.0 ? Vec2(0.0, speed) : Vec2(-speed, 0.0);
      break;
    }
  }
  return c;
}

TEST(PairContactTime, MatchesBruteForceOverRandomStates) {
  Rng rng(42);
  constexpr int kStates = 120000;
  constexpr double kRel = 1e-9;  // distance tolerance relative to sigma
  int failures = 0;
  std::array<int, kNumKinds> count{}, hits{};
  for (int k = 0; k < kStates && failures < 20; ++k) {
    const PairCase c = random_pair(rng);
    ++count[static_cast<std::size_t>(c.kind)];
    bool repair = true;
    const double tau = pair_contact_time(c.dr, c.dv, c.sigma, &repair);
    if (std::isfinite(tau)) ++hits[static_cast<std::size_t>(c.kind)];
    auto fail = [&](const char* what) {
      ++failures;
      ADD_FAILURE() << what << " (state " << k << ", kind " << c.kind << "): dr = (" << c.dr.x()
                    << ", " << c.dr.y() << "), dv = (" << c.dv.x() << ", " << c.dv.y()
                    << "), sigma = " << c.sigma << ", tau = " << tau << ", repair = " << repair;
    };
    const bool closing = c.dr.dot(c.dv) < 0.0;
    const double c2 = c.dr.squaredNorm() - c.sigma * c.sigma;
    if (!closing) {
      if (tau != kInf) fail("a pair that is not closing collides");
      if (repair) fail("repair flagged for a pair that is not closing");
      continue;
    }
    if (c2 <= 0.0) {
      if (tau != 0.0) fail("an overlapping or touching closing pair does not collide now");
      if (repair != (c2 < 0.0)) fail("repair flag wrong for an overlapping/touching pair");
      continue;
    }
    if (repair) fail("repair flagged for a separated pair");
    const auto dist = [&](double t) { return (c.dr + c.dv * t).norm(); };
    // Window: the closest approach is at -dr.dv / |dv|^2 <= |dr| / |dv|.
    const double t_end = 2.0 * c.dr.norm() / c.dv.norm();
    // First time the disks overlap by more than the tolerance.
    const double t_deep =
        first_root_convex([&](double t) { return dist(t) - c.sigma * (1.0 - kRel); }, t_end);
    if (std::isfinite(tau)) {
      if (!(tau >= 0.0)) fail("negative contact time");
      if (!(std::abs(dist(tau) - c.sigma) <= kRel * c.sigma))
        fail("distance at the predicted time is not sigma");
      if (!(t_deep >= tau)) fail("prediction later than the first contact");
      // The entry root, not the exit: still closing (to the tolerance of a grazing contact).
      if (!((c.dr + c.dv * tau).dot(c.dv) <= kRel * c.sigma * c.dv.norm()))
        fail("prediction is the exit root");
    } else if (std::isfinite(t_deep)) {
      fail("no contact predicted, but brute force finds overlap beyond the tolerance");
    }
  }
  EXPECT_EQ(failures, 0);
  // Coverage of every kind, and both outcomes among the grazing ones.
  for (int kind = 0; kind < kNumKinds; ++kind)
    EXPECT_GT(count[static_cast<std::size_t>(kind)], 10000) << kind;
  EXPECT_GT(hits[kGrazing], 2000);
  EXPECT_LT(hits[kGrazing], count[kGrazing] - 2000);
  EXPECT_GT(hits[kGeneric], 1000);
  EXPECT_EQ(hits[kOverlapClosing], count[kOverlapClosing]);
  EXPECT_EQ(hits[kReceding] + hits[kOverlapReceding] + hits[kPerpendicular], 0);
}

TEST(PairContactTime, HandComputedHeadOnAndOblique) {
  // Head-on: gap 1 mm closing at 2 m/s -> 0.5 ms.
  EXPECT_NEAR(pair_contact_time(Vec2(2.5e-3, 0), Vec2(-2.0, 0), 1.5e-3), 0.5e-3, 1e-18);
  // Oblique, impact parameter b = 0.6 sigma: contact after (L - sqrt(sigma^2 - b^2)) / v.
  const double sigma = 1e-3, b = 0.6e-3, l = 5e-3, v = 0.25;
  EXPECT_NEAR(pair_contact_time(Vec2(-l, b), Vec2(v, 0), sigma), (l - 0.8e-3) / v, 1e-16);
  // Exactly grazing (b = sigma) pushes nothing: no collision; just inside, a collision.
  EXPECT_EQ(pair_contact_time(Vec2(-l, sigma * (1 + 1e-6)), Vec2(v, 0), sigma), kInf);
  EXPECT_TRUE(std::isfinite(pair_contact_time(Vec2(-l, sigma * (1 - 1e-6)), Vec2(v, 0), sigma)));
  // Zero relative velocity never collides, even overlapping.
  bool repair = true;
  EXPECT_EQ(pair_contact_time(Vec2(0.5e-3, 0), Vec2(0, 0), sigma, &repair), kInf);
  EXPECT_FALSE(repair);
  // Overlapping and closing: now, with the repair flag; the null pointer is accepted.
  EXPECT_EQ(pair_contact_time(Vec2(0.5e-3, 0), Vec2(-1, 0), sigma, &repair), 0.0);
  EXPECT_TRUE(repair);
  EXPECT_EQ(pair_contact_time(Vec2(0.5e-3, 0), Vec2(-1, 0), sigma), 0.0);
}

// --- parabola_rise_time / parabola_fall_time ----------------------------------------------

struct ParabolaCase {
  double y0, vy, g, level;
};

double height(const ParabolaCase& c, double t) {
  return c.y0 + c.vy * t - 0.5 * c.g * t * t;
}

ParabolaCase random_parabola(Rng& rng) {
  ParabolaCase c;
  const double u = rng.uniform(0.0, 1.0);
  c.g = u < 0.2 ? 0.0 : u < 0.6 ? 9.8 : rng.uniform(0.0, 20.0);
  c.y0 = rng.uniform(-0.05, 0.35);
  c.vy = rng.chance(0.05) ? 0.0 : rng.uniform(-3.0, 3.0);
  const double w = rng.uniform(0.0, 1.0);
  if (w < 0.1) {
    c.level = c.y0 - rng.uniform(0.0, 0.05);
  } else if (w < 0.15) {
    c.level = c.y0;
  } else if (w < 0.35 && c.g > 0.0) {
    // Grazing: the apex within a relative 1e-9 of the level.
    c.vy = std::abs(c.vy) + 1e-3;
    c.level = c.y0 + c.vy * c.vy / (2.0 * c.g) * (1.0 + rng.uniform(-1e-9, 1e-9));
  } else {
    c.level = c.y0 + rng.uniform(-0.1, 0.3);
  }
  return c;
}

/// Height round-off scale of a parabola case.
double height_tolerance(const ParabolaCase& c, double t) {
  const double scale = 1.0 + std::abs(c.y0) + std::abs(c.level) + std::abs(c.vy * t) +
                       0.5 * c.g * t * t + (c.g > 0.0 ? c.vy * c.vy / c.g : 0.0);
  return 1e-12 * scale;
}

TEST(ParabolaRiseTime, MatchesBruteForceOverRandomStates) {
  Rng rng(7);
  int failures = 0, finite = 0, zero_g = 0;
  for (int k = 0; k < 100000 && failures < 20; ++k) {
    const ParabolaCase c = random_parabola(rng);
    zero_g += c.g == 0.0;
    const double tau = parabola_rise_time(c.y0, c.vy, c.g, c.level);
    finite += std::isfinite(tau);
    auto fail = [&](const char* what) {
      ++failures;
      ADD_FAILURE() << what << " (state " << k << "): y0 = " << c.y0 << ", vy = " << c.vy
                    << ", g = " << c.g << ", level = " << c.level << ", tau = " << tau;
    };
    if (c.level - c.y0 <= 0.0) {  // at or above the level: now if moving up, else never
      if (tau != (c.vy > 0.0 ? 0.0 : kInf)) fail("wrong answer at or above the level");
      continue;
    }
    // Brute force: y rises until the apex (or forever with g = 0), so the window ends there.
    const double t_end = c.vy <= 0.0 ? 0.0 : c.g > 0.0 ? c.vy / c.g : 2.0 * (c.level - c.y0) / c.vy;
    const double tol = height_tolerance(c, t_end);
    // First time y exceeds the level by more than the tolerance (y - level is concave, so
    // level - y is convex).
    const double t_above =
        t_end > 0.0
            ? first_root_convex([&](double t) { return c.level + tol - height(c, t); }, t_end, 64)
            : kInf;
    if (std::isfinite(tau)) {
      if (!(tau > 0.0)) fail("non-positive rise time below the level");
      if (!(std::abs(height(c, tau) - c.level) <= tol))
        fail("height at the predicted time is not the level");
      if (!(c.vy - c.g * tau >= -1e-9 * (1.0 + std::abs(c.vy))))
        fail("not rising at the predicted time");
      if (!(t_above >= tau)) fail("prediction later than the crossing");
    } else if (std::isfinite(t_above)) {
      fail("no rise predicted, but brute force finds the disk above the level");
    }
  }
  EXPECT_EQ(failures, 0);
  EXPECT_GT(finite, 20000);
  EXPECT_GT(zero_g, 10000);
}

TEST(ParabolaFallTime, MatchesBruteForceOverRandomStates) {
  Rng rng(8);
  int failures = 0, finite = 0, zero_g = 0;
  for (int k = 0; k < 100000 && failures < 20; ++k) {
    ParabolaCase c = random_parabola(rng);
    zero_g += c.g == 0.0;
    const double tau = parabola_fall_time(c.y0, c.vy, c.g, c.level);
    finite += std::isfinite(tau);
    auto fail = [&](const char* what) {
      ++failures;
      ADD_FAILURE() << what << " (state " << k << "): y0 = " << c.y0 << ", vy = " << c.vy
                    << ", g = " << c.g << ", level = " << c.level << ", tau = " << tau;
    };
    // At or below the level and moving down: already through it, cross now (see
    // BelowTheLevelMovingDownCrossesNow).
    if (c.y0 <= c.level && (c.vy < 0.0 || (c.vy == 0.0 && c.g > 0.0))) {
      if (tau != 0.0) fail("below the level moving down, yet not 'cross now'");
      continue;
    }
    if (c.g == 0.0 && c.vy >= 0.0) {
      if (tau != kInf) fail("g = 0 and not moving down, yet a fall is predicted");
      continue;
    }
    // Window: beyond the later root, (|vy| + sqrt(vy^2 + 2 g |dy|)) / g <= (2|vy| + sqrt(2 g |dy|))
    // / g.
    const double dy = std::abs(c.level - c.y0);
    const double t_end = c.g > 0.0
                             ? 2.0 * (2.0 * std::abs(c.vy) + std::sqrt(2.0 * c.g * dy)) / c.g + 1e-3
                             : 2.0 * dy / std::abs(c.vy) + 1e-3;
    const double tol = height_tolerance(c, t_end);
    // The last time y >= level - tol: sample, take the last sample at or above, bisect the
    // interval after it; without one, the maximum (ternary search, y is concave).
    const int n = 256;
    int last = -1;
    for (int i = 0; i <= n; ++i)
      if (height(c, t_end * i / n) >= c.level - tol) last = i;
    bool reaches = last >= 0;
    if (!reaches) {
      const double t_max = convex_argmin([&](double t) { return -height(c, t); }, 0.0, t_end);
      reaches = height(c, t_max) >= c.level - tol;
    }
    if (last == n) fail("brute-force window too short");
    if (std::isfinite(tau)) {
      if (!(tau >= 0.0)) fail("negative fall time");
      if (!(std::abs(height(c, tau) - c.level) <= tol))
        fail("height at the predicted time is not the level");
      // The later root: falling there (to the tolerance of a grazing apex).
      if (!(c.vy - c.g * tau <= 1e-9 * (1.0 + std::abs(c.vy))))
        fail("not falling at the predicted time");
      if (!reaches) fail("fall predicted, but the disk never reaches the level");
      // Nowhere after tau is the disk above the level (beyond the tolerance).
      for (int i = 0; i <= 32; ++i) {
        const double t = tau + (t_end - tau) * i / 32.0;
        if (t > tau && height(c, t) > c.level + tol) {
          fail("above the level after the predicted fall");
          break;
        }
      }
    } else {
      // Never falls through the level: it must stay below it (beyond the tolerance).
      if (reaches && c.y0 >= c.level + tol) fail("above the level, yet no fall predicted");
      if (last >= 0 && height(c, t_end * last / n) > c.level + tol)
        fail("reaches the level, yet no fall predicted");
    }
  }
  EXPECT_EQ(failures, 0);
  EXPECT_GT(finite, 40000);
  EXPECT_GT(zero_g, 10000);
}

TEST(ParabolaFallTime, HandComputed) {
  // Dropped from rest 5 cm above the level: sqrt(2 h / g).
  EXPECT_NEAR(parabola_fall_time(0.05, 0.0, 9.8, 0.0), std::sqrt(0.1 / 9.8), 1e-15);
  // Thrown up from the level: back after 2 vy / g.
  EXPECT_NEAR(parabola_fall_time(0.0, 0.49, 9.8, 0.0), 0.1, 1e-15);
  // Below the level, rising through it: the fall after the apex, (vy + sqrt(vy^2 - 2 g dy)) / g.
  EXPECT_NEAR(parabola_fall_time(0.0, 1.0, 9.8, 0.01), (1.0 + std::sqrt(1.0 - 0.196)) / 9.8, 1e-15);
  // Never reaching the level.
  EXPECT_EQ(parabola_fall_time(0.0, 0.1, 9.8, 0.01), kInf);
  // g = 0: linear.
  EXPECT_NEAR(parabola_fall_time(0.05, -0.5, 0.0, 0.0), 0.1, 1e-16);
  EXPECT_EQ(parabola_fall_time(0.05, 0.5, 0.0, 0.0), kInf);
  EXPECT_NEAR(parabola_rise_time(0.0, 0.5, 0.0, 0.05), 0.1, 1e-16);
  EXPECT_NEAR(parabola_rise_time(0.0, 1.0, 9.8, 0.01), (1.0 - std::sqrt(1.0 - 0.196)) / 9.8, 1e-15);
}

// The header: a disk at or below the level and moving down (round-off left it just below its
// cell's bottom) is already through it: cross now, so it never stays in the wrong row. The
// answer must not jump between g = 1e-12 and g = 0.
TEST(ParabolaFallTime, BelowTheLevelMovingDownCrossesNow) {
  for (double g : {9.8, 1e-3, 1e-12, 0.0}) {
    EXPECT_EQ(parabola_fall_time(0.0, -0.1, g, 0.01), 0.0) << "g = " << g;
    EXPECT_EQ(parabola_fall_time(-0.02, -2.0, g, 0.0), 0.0) << "g = " << g;
    if (g > 0.0) EXPECT_EQ(parabola_fall_time(0.01, 0.0, g, 0.01), 0.0) << "g = " << g;
  }
}

// --- linear_time_to -------------------------------------------------------------------------

TEST(LinearTimeTo, MatchesBruteForceOverRandomStates) {
  Rng rng(9);
  int failures = 0, finite_positive = 0;
  for (int k = 0; k < 100000 && failures < 20; ++k) {
    const double x0 = rng.uniform(-0.1, 0.1);
    const double level = rng.chance(0.05) ? x0 : rng.uniform(-0.1, 0.1);
    const double vx =
        rng.chance(0.1) ? 0.0 : (rng.chance(0.5) ? 1 : -1) * rng.log_uniform(1e-6, 3.0);
    const double tau = linear_time_to(x0, vx, level);
    auto fail = [&](const char* what) {
      ++failures;
      ADD_FAILURE() << what << " (state " << k << "): x0 = " << x0 << ", vx = " << vx
                    << ", level = " << level << ", tau = " << tau;
    };
    if (vx == 0.0) {
      if (tau != kInf) fail("at rest, yet a crossing is predicted");
      continue;
    }
    const bool ahead = vx > 0.0 ? level > x0 : level < x0;
    if (!ahead) {  // at or past the level in the direction of motion: now
      if (tau != 0.0) fail("at or past the level, the crossing is not now");
      continue;
    }
    // Brute force: sample the signed distance to the level, bisect its sign change.
    const double dir = vx > 0.0 ? 1.0 : -1.0;
    const double t_end = 2.0 * std::abs(level - x0) / std::abs(vx);
    const double tol = 1e-15 * (1.0 + std::abs(x0) + std::abs(level));
    const double t_cross =
        first_root_convex([&](double t) { return dir * (level - (x0 + vx * t)) + tol; }, t_end, 16);
    if (!std::isfinite(tau) || !(tau > 0.0)) {
      fail("no positive crossing time for a level ahead");
      continue;
    }
    ++finite_positive;
    if (!(std::abs(x0 + vx * tau - level) <= tol))
      fail("position at the predicted time is not the level");
    if (!(t_cross >= tau)) fail("prediction later than the crossing");
  }
  EXPECT_EQ(failures, 0);
  EXPECT_GT(finite_positive, 30000);
}

}  // namespace
}  // namespace vibrobed

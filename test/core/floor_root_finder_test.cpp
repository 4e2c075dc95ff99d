// The floor root finder against a certified brute force. The gap h(t) = y(t) - r - y_f(t) has
// |h''| <= M = g + A omega^2, so between two samples h cannot dip below the smaller one by more
// than M w^2 / 8 (w the spacing). The brute force samples the window finely and bisects every
// interval that this bound cannot clear, down to w = 1e-13 s, so it misses no dip, however
// grazing. "Contact" for the brute force means a gap below -kDeep: a real penetration, well
// beyond round-off, that the finder must not report late nor miss.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "test_util.hpp"
#include "vibrobed/core/floor_root_finder.hpp"

namespace vibrobed {
namespace {

using test::Rng;

constexpr double kDeep = 1e-11;  // [m] a penetration the finder may not miss or report late

struct Case {
  FloorQuery q;
  FloorMotion floor;
  int kind = 0;
};

/// The gap at absolute time t, written independently of the finder.
double gap(const Case& c, double t) {
  const double s = t - c.q.t_now_s;
  const double y = c.q.y_m + c.q.vy_mps * s - 0.5 * c.q.gravity_mps2 * s * s;
  const double yf = -c.floor.amplitude_m *
                    std::cos(c.floor.phase0_rad + c.floor.omega_radps * (t - c.floor.t0_s));
  return y - c.q.radius_m - yf;
}

/// Earliest time in [t0, t1] at which the gap is <= -kDeep, or kInf. Certified by the
/// curvature bound: an interval whose endpoints exceed -kDeep + M w^2 / 8 holds no such time.
class BruteForce {
 public:
  explicit BruteForce(const Case& c)
      : c_(c), m_((c.q.gravity_mps2 + c.floor.max_accel()) * (1.0 + 1e-9) + 1e-9) {}

  double first_contact(double t0, double t1, int samples = 400) {
    double ta = t0, ha = gap(c_, t0);
    if (ha <= -kDeep) return t0;
    for (int k = 1; k <= samples; ++k) {
      const double tb = t0 + (t1 - t0) * k / samples;
      const double hb = gap(c_, tb);
      const double t = refine(ta, tb, ha, hb, 0);
      if (std::isfinite(t)) return t;
      ta = tb;
      ha = hb;
    }
    return kInf;
  }
  long evaluations() const { return evaluations_; }

 private:
  // ha > -kDeep here; returns the earliest time in (ta, tb] with gap <= -kDeep, or kInf.
  double refine(double ta, double tb, double ha, double hb, int depth) {
    const double w = tb - ta;
    if (std::min(ha, hb) - m_ * w * w / 8.0 > -kDeep) return kInf;  // certified clear
    if (w < 1e-13 || depth > 80) return hb <= -kDeep ? tb : kInf;
    const double tm = 0.5 * (ta + tb);
    const double hm = gap(c_, tm);
    ++evaluations_;
    if (hm <= -kDeep) {
      const double left = refine(ta, tm, ha, hm, depth + 1);
      return std::isfinite(left) ? left : tm;
    }
    const double left = refine(ta, tm, ha, hm, depth + 1);
    if (std::isfinite(left)) return left;
    return refine(tm, tb, hm, hb, depth + 1);
  }

  const Case& c_;
  double m_;
  long evaluations_ = 0;
};

enum Kind { kGeneric, kNear, kTouching, kGrazing, kResting, kNumKinds };

Case random_case(Rng& rng) {
  Case c;
  c.kind = rng.integer(0, kNumKinds - 1);
  const double u = rng.uniform(0.0, 1.0);
  c.floor.amplitude_m = u < 0.1   ? 0.0
                        : u < 0.5 ? rng.uniform(0.0, 0.02)
                                  : rng.log_uniform(1e-5, 0.02);
  c.floor.omega_radps = 2.0 * kPi * rng.log_uniform(1.0, 200.0);
  c.floor.phase0_rad = rng.uniform(0.0, 2.0 * kPi);
  c.floor.t0_s = rng.uniform(0.0, 1.0);
  FloorQuery& q = c.q;
  q.t_now_s = rng.uniform(0.0, 2.0);
  q.radius_m = rng.log_uniform(5e-4, 1.2e-2);
  q.gravity_mps2 = 9.8;
  q.t_max_s = q.t_now_s + rng.log_uniform(1e-4, 0.2);
  const double t = q.t_now_s;
  const double on_floor = q.radius_m + c.floor.y(t);
  switch (c.kind) {
    case kGeneric:  // from just above to well above, moving up or down
      q.y_m = on_floor + rng.log_uniform(1e-9, 0.1);
      q.vy_mps = rng.uniform(-3.0, 3.0);
      break;
    case kNear:  // close, moving at about the floor's speed
      q.y_m = on_floor + rng.log_uniform(1e-12, 1e-4);
      q.vy_mps = c.floor.vy(t) + rng.uniform(-1.0, 1.0) * rng.log_uniform(1e-9, 0.5);
      break;
    case kTouching:  // gap 0, any velocity
      q.y_m = on_floor;
      q.vy_mps = rng.uniform(-3.0, 3.0);
      break;
    case kGrazing: {
      // The disk's parabola tangent to the floor's path at t_g, within 1e-10 m: h(t_g) = delta,
      // h'(t_g) = 0. Prefer a t_g where h'' > 0 (floor decelerating faster than g), so t_g is a
      // local minimum of the gap: touch or miss by delta.
      double tg = t;
      for (int k = 0; k < 20; ++k) {
        tg = t + (q.t_max_s - t) * rng.uniform(0.01, 1.0);
        if (-q.gravity_mps2 - c.floor.ay(tg) > 0.0) break;
      }
      const double delta = rng.uniform(-1e-10, 1e-10);
      const double yg = q.radius_m + c.floor.y(tg) + delta, vg = c.floor.vy(tg);
      const double d = tg - t;
      q.y_m = yg - vg * d - 0.5 * q.gravity_mps2 * d * d;
      q.vy_mps = vg + q.gravity_mps2 * d;
      if (gap(c, t) < 0.0) {  // started below the floor: a touching state instead
        q.y_m = on_floor;
        q.vy_mps = c.floor.vy(t);
      }
      break;
    }
    default:  // resting: gap 0, relative velocity 0; the floor pushing or pulling
      q.y_m = on_floor;
      q.vy_mps = c.floor.vy(t);
      break;
  }
  return c;
}

TEST(EarliestFloorContact, MatchesCertifiedBruteForceOverRandomStates) {
  Rng rng(1234567);
  constexpr int kStates = 100000;
  int failures = 0, found = 0, brute_contacts = 0, max_iterations = 0, capped = 0;
  int kind_count[kNumKinds] = {}, kind_found[kNumKinds] = {};
  long iterations = 0;
  double worst_gap = -kInf;
  for (int k = 0; k < kStates && failures < 20; ++k) {
    const Case c = random_case(rng);
    const FloorContact fc = earliest_floor_contact(c.q, c.floor);
    ++kind_count[c.kind];
    iterations += fc.iterations;
    max_iterations = std::max(max_iterations, fc.iterations);
    BruteForce brute(c);
    const double t_true = brute.first_contact(c.q.t_now_s, c.q.t_max_s);
    brute_contacts += std::isfinite(t_true);
    auto fail = [&](const char* what) {
      ++failures;
      std::printf(
          "state %d kind %d: A = %.17g, omega = %.17g, phase0 = %.17g, t0 = %.17g, t_now = %.17g, "
          "y = %.17g, "
          "vy = %.17g, r = %.17g, t_max = %.17g -> found %d at %.17g (gap %.3g, %d iterations), "
          "brute %.17g\n",
          k, c.kind, c.floor.amplitude_m, c.floor.omega_radps, c.floor.phase0_rad, c.floor.t0_s,
          c.q.t_now_s, c.q.y_m, c.q.vy_mps, c.q.radius_m, c.q.t_max_s, fc.found, fc.time_s,
          gap(c, fc.time_s), fc.iterations, t_true);
      ADD_FAILURE() << what << " (state " << k << ")";
    };
    if (fc.found) {
      ++found;
      ++kind_found[c.kind];
      const double h = gap(c, fc.time_s);
      worst_gap = std::max(worst_gap, h);
      if (!(fc.time_s >= c.q.t_now_s && fc.time_s <= c.q.t_max_s))
        fail("contact outside the window");
      if (!(h <= c.q.tolerance_m + 1e-13))
        fail("contact reported where the gap exceeds the tolerance");
      if (fc.below_floor) fail("a disk that started above the floor is reported below it");
      if (!(fc.time_s <= t_true)) fail("contact reported later than the first penetration");
    } else {
      if (fc.iterations >= c.q.max_iterations) {
        ++capped;
        if (!(fc.time_s >= c.q.t_now_s && fc.time_s <= c.q.t_max_s))
          fail("capped search returned a bad instant");
        if (!(brute.first_contact(c.q.t_now_s, fc.time_s) == kInf))
          fail("capped search skipped a contact");
      } else if (std::isfinite(t_true)) {
        fail("no contact reported, but the disk penetrates the floor in the window");
      }
    }
  }
  std::printf(
      "floor root finder: %d states, %d contacts found (brute force: %d), mean %.2f / max %d "
      "iterations, "
      "%d capped, worst reported gap %.3g m\n",
      kStates, found, brute_contacts, static_cast<double>(iterations) / kStates, max_iterations,
      capped, worst_gap);
  for (int kind = 0; kind < kNumKinds; ++kind) {
    std::printf("  kind %d: %d states, %d contacts\n", kind, kind_count[kind], kind_found[kind]);
  }
  RecordProperty("max_iterations", max_iterations);
  EXPECT_EQ(failures, 0);
  EXPECT_EQ(capped, 0);
  EXPECT_LE(max_iterations, 20000);
  // Coverage: both outcomes in every kind of state (resting ones contact only when pushed).
  for (int kind = 0; kind < kNumKinds; ++kind) {
    EXPECT_GT(kind_found[kind], 1000) << "kind " << kind;
    EXPECT_LT(kind_found[kind], kind_count[kind] - 1000) << "kind " << kind;
  }
}

TEST(EarliestFloorContact, RestingOnAPushingFloorContactsNow) {
  // Floor at its lowest point accelerating upwards (Gamma = 2): h'' = -g - A w^2 < 0.
  FloorMotion floor{2 * 9.8 / std::pow(2 * kPi * 10, 2), 2 * kPi * 10, 0.0, 0.0};
  const double r = 0.75e-3;
  FloorQuery q{0.0, r + floor.y(0.0), floor.vy(0.0), r, 9.8, 0.05};
  FloorContact fc = earliest_floor_contact(q, floor);
  EXPECT_TRUE(fc.found);
  EXPECT_EQ(fc.time_s, 0.0);
  EXPECT_FALSE(fc.below_floor);
  EXPECT_EQ(fc.iterations, 1);
  // At its highest point (decelerating at 2 g > g) the floor drops away from a resting disk:
  // no contact now; the disk flies and lands later, strictly after the start.
  const double t_top = 0.05;  // phase pi
  q = FloorQuery{t_top, r + floor.y(t_top), floor.vy(t_top), r, 9.8, t_top + 0.2};
  fc = earliest_floor_contact(q, floor);
  ASSERT_TRUE(fc.found);
  EXPECT_GT(fc.time_s, t_top + 1e-3);
  EXPECT_LE(std::abs(q.y_m + q.vy_mps * (fc.time_s - t_top) - 4.9 * std::pow(fc.time_s - t_top, 2) -
                     r - floor.y(fc.time_s)),
            q.tolerance_m);
}

// A floor rising at 18.9 m/s and decelerating at 2 g (Gamma = 15.2 at 1.24 Hz, the never-stops
// property's case), a disk closing at 12.8 m/s: the gap just above the tolerance is below what
// one step of t's rounding resolves. The contact is now; the finder used to take the resting
// branch's third-order step (3.8 ms) over it, and the floor passed through the disk.
TEST(EarliestFloorContact, FastClosingGapBelowTheTimeResolutionContactsNow) {
  const double w = 2 * kPi * 1.24451, a = 15.22 * 9.8 / (w * w), t = 0.128014684;
  const double phi = 0.5 * kPi + 0.1296;  // y = -A cos(phi): rising past the mean, at 2 g down
  const FloorMotion floor{a, w, phi - w * t, 0.0};
  const double r = 0.75e-3, tol = 1e-14;
  ASSERT_GT(-9.8 - floor.ay(t), 0.0) << "the floor must decelerate faster than g";
  FloorQuery q{t, r + floor.y(t) + 1.2e-14, floor.vy(t) - 12.8, r, 9.8, t + 2.5e-4, tol};
  const FloorContact fc = earliest_floor_contact(q, floor);
  ASSERT_TRUE(fc.found) << "the floor passed through the disk";
  EXPECT_NEAR(fc.time_s, t, 1e-13);
  EXPECT_FALSE(fc.below_floor);
}

// A disk at the velocity of a floor that decelerates faster than g, 1.02e-14 m below it (a
// jammed cluster's rounding, tolerance 1e-14 m): the gap opens by itself, so it is no contact
// now. It used to be one, at the same instant over and over: the collision does nothing, the
// search found it again (the never-stops property, rapidcheck seeds 26 and 28).
TEST(EarliestFloorContact, BelowARecedingFloorAtItsVelocityIsNoContact) {
  const double w = 2 * kPi * 1.61808, a = 9.78 * 9.8 / (w * w), t = 0.179231275164;
  const double phi = 0.5 * kPi + 0.3;  // rising past the mean, decelerating faster than g
  const FloorMotion floor{a, w, phi - w * t, 0.0};
  const double r = 0.75e-3, tol = 1e-14;
  ASSERT_GT(-9.8 - floor.ay(t), 0.0) << "the floor must decelerate faster than g";
  FloorQuery q{t, r + floor.y(t) - 1.02e-14, floor.vy(t), r, 9.8, t + 0.2, tol};
  const FloorContact fc = earliest_floor_contact(q, floor);
  // The disk flies (it lands after the window, or in it, later): searched past now either way.
  EXPECT_GT(fc.time_s, t + 1e-4) << (fc.found ? "contact" : "no contact") << " at " << fc.time_s;
}

TEST(EarliestFloorContact, DropOnAStaticFloorMatchesFreeFall) {
  FloorMotion still{0.0, 2 * kPi * 10, 0.0, 0.0};
  for (double h : {1e-6, 1e-3, 0.05}) {
    const FloorQuery q{0.3, 0.75e-3 + h, 0.0, 0.75e-3, 9.8, 1.0};
    const FloorContact fc = earliest_floor_contact(q, still);
    ASSERT_TRUE(fc.found) << h;
    const double t_fall = std::sqrt(2.0 * h / 9.8);
    // Never late; early only by the tolerance: the gap there is below 1e-12 m.
    EXPECT_LE(fc.time_s, 0.3 + t_fall + 1e-15) << h;
    EXPECT_GE(fc.time_s, 0.3 + t_fall - 1e-12 / std::sqrt(2 * 9.8 * h) - 1e-15) << h;
    EXPECT_LT(fc.iterations, 60) << h;
  }
  // A disk starting below the floor (beyond the tolerance) and not rising is flagged.
  const FloorQuery below{0.0, 0.75e-3 - 1e-9, -0.1, 0.75e-3, 9.8, 1.0};
  const FloorContact fc = earliest_floor_contact(below, still);
  EXPECT_TRUE(fc.found);
  EXPECT_TRUE(fc.below_floor);
  EXPECT_EQ(fc.time_s, 0.0);
}

// Weak curvature bound: with g -> 0 and a still floor, M = g + A w^2 -> 0 and the root is the
// straight-line one, h0 / |v|. The finder must neither step past it (contact reported where
// the disk is already inside the floor) nor crawl (the step must not collapse to the 4e-15 s
// minimum). FloorQuery allows g >= 0.
TEST(EarliestFloorContact, WeakGravityStillFloor) {
  FloorMotion still{0.0, 2 * kPi * 10, 0.0, 0.0};
  for (double g : {0.0, 1e-9, 1e-6}) {
    for (double h0 : {1e-2, 1e-10}) {
      const double r = 0.75e-3, v = -0.1, t_now = 1.0;
      const FloorQuery q{t_now, r + h0, v, r, g, t_now + 1.0};
      const FloorContact fc = earliest_floor_contact(q, still);
      EXPECT_TRUE(fc.found) << "g = " << g << ", h0 = " << h0 << ": " << fc.iterations
                            << " iterations, up to " << fc.time_s;
      if (!fc.found) continue;
      const double s = fc.time_s - t_now;
      const double h = h0 + v * s - 0.5 * g * s * s;
      EXPECT_GE(h, -1e-13) << "g = " << g << ", h0 = " << h0
                           << ": contact reported inside the floor";
      EXPECT_LE(h, q.tolerance_m) << "g = " << g << ", h0 = " << h0;
      EXPECT_FALSE(fc.below_floor) << "g = " << g << ", h0 = " << h0;
      EXPECT_LT(fc.iterations, 100) << "g = " << g << ", h0 = " << h0;
    }
  }
}

TEST(EarliestFloorContact, WindowAndHighDisks) {
  FloorMotion floor{3.6 * 9.8 / std::pow(2 * kPi * 10, 2), 2 * kPi * 10, 0.0, 0.0};
  // Far above the floor's highest point for the whole window: rejected in one step.
  FloorQuery q{0.0, 0.1, 0.0, 0.75e-3, 9.8, 0.01};
  FloorContact fc = earliest_floor_contact(q, floor);
  EXPECT_FALSE(fc.found);
  EXPECT_EQ(fc.time_s, 0.01);
  EXPECT_LE(fc.iterations, 1);
  // Falling: reported inside a long window, not inside one that ends before the landing.
  q.t_max_s = 1.0;
  fc = earliest_floor_contact(q, floor);
  ASSERT_TRUE(fc.found);
  const double landing = fc.time_s;
  q.t_max_s = landing - 1e-6;
  fc = earliest_floor_contact(q, floor);
  EXPECT_FALSE(fc.found);
  EXPECT_EQ(fc.time_s, q.t_max_s);
  // An empty or reversed window never reports a contact.
  q.t_max_s = -1.0;
  EXPECT_FALSE(earliest_floor_contact(q, floor).found);
}

}  // namespace
}  // namespace vibrobed

// The vibrated floor's energy input against a closed form, in the dilute limit (one disk, no
// partner to share energy with): a disk that meets the floor at a random phase, with a downward
// speed v larger than the floor's peak speed U = A w, hits it with a probability proportional to
// the closing speed v + u (u = U sin(phase)). With restitution e the rebound is u + e (v + u), so
// the kinetic energy gained in one impact is dE = m/2 [(e^2 - 1) (v + u)^2 + 2 (1 + e) u (v + u)],
// and its flux-weighted mean over a uniform phase (<u> = <u^3> = 0, <u^2> = U^2 / 2) is
//   <dE | v> = m/2 [(e^2 - 1) (v^2 + 3 U^2 / 2) + 2 (1 + e) U^2]:
// the floor's input (1 + e) m U^2 per impact against the loss. In the steady state the two
// balance, so the mean square impact speed is <v^2> = 2 U^2 / (1 - e) - 3 U^2 / 2. The engine's
// phases are not drawn at random: they come from the exact flight, chaotic at Gamma = 3.6 (the
// bouncing map's stochasticity parameter is 4 Gamma), so the test holds only if the floor law,
// the floor's velocity and the impact times are all right. (An elastic floor has no steady state:
// under the ceiling the energy is bounded, and the random-phase input cannot hold.)
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "test_util.hpp"
#include "vibrobed/core/engine.hpp"

namespace vibrobed {
namespace {

struct FloorWork {
  double measured_J = 0.0, predicted_J = 0.0, residual_sd_J = 0.0;
  int impacts = 0;
};

FloorWork floor_work(double e, double gamma, double f_hz, double drop_height_m, int impacts) {
  Scene s = test::bouncing_ball_scene(e, gamma, f_hz);
  s.ceiling_d0 = 2000;  // out of reach: no ceiling impacts
  const double m = s.granule_mass_kg, U = gamma * s.gravity_mps2 / (2 * kPi * f_hz);
  const double a = 0.5 * s.granule_diameter_m;
  const DiskState d = test::make_disk(0.5 * s.width_m(), s.amplitude_m() + a + drop_height_m, a, m);
  Engine eng(s, {d});
  FloorWork w;
  std::vector<double> residuals;
  eng.set_event_observer([&](const EventRecord& r) {
    if (r.type != EventType::Floor) return;
    const double v = -r.before_i.velocity_mps.y();  // downward speed
    const double dE =
        0.5 * m * (r.after_i.velocity_mps.squaredNorm() - r.before_i.velocity_mps.squaredNorm());
    const double pred = 0.5 * m * ((e * e - 1) * (v * v + 1.5 * U * U) + 2 * (1 + e) * U * U);
    w.measured_J += dE;
    w.predicted_J += pred;
    residuals.push_back(dE - pred);
  });
  while (static_cast<int>(residuals.size()) < impacts && eng.time() < 1e5)
    eng.advance_to(eng.time() + 1.0);
  w.impacts = static_cast<int>(residuals.size());
  double ss = 0.0;
  const double mean = (w.measured_J - w.predicted_J) / w.impacts;
  for (double r : residuals) ss += (r - mean) * (r - mean);
  w.residual_sd_J = std::sqrt(ss / (w.impacts - 1));
  return w;
}

void expect_balance(const FloorWork& w, double e, double gamma, double f_hz) {
  ASSERT_GT(w.impacts, 1000);
  const double U = gamma * 9.8 / (2 * kPi * f_hz), m = Scene{}.granule_mass_kg;
  const double input_J = w.impacts * (1 + e) * m * U * U;
  const double se_total = w.residual_sd_J * std::sqrt(static_cast<double>(w.impacts));
  const double off = w.measured_J - w.predicted_J;
  std::printf(
      "e = %.2f: measured - closed form = %.3g J over %d impacts (SE %.3g J, input %.3g J)\n", e,
      off, w.impacts, se_total, input_J);
  EXPECT_LT(std::abs(off), 4.0 * se_total);
  EXPECT_LT(std::abs(off), 0.10 * input_J);  // measured: 2.3 % (e = 0.95), 7.8 % (e = 0.97)
}

TEST(KnownAnswerFloorEnergy, SteadyBounceBalancesFloorInputAndLoss) {
  // U = 0.56 m/s; the steady <v^2> is 38.5 U^2 (e = 0.95) and 65.2 U^2 (e = 0.97): v >> U.
  for (double e : {0.97, 0.95}) expect_balance(floor_work(e, 3.6, 10.0, 0.8, 20000), e, 3.6, 10.0);
}

}  // namespace
}  // namespace vibrobed

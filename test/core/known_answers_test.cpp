// The engine against known answers of granular physics:
//  - a single disk on the vibrated floor (constant e, mu = 0) against the exact bouncing-ball
//    map: its period-1 orbit (impact phase and speed in closed form) and the period doubling
//    at the Gamma the map's linearisation gives;
//  - the homogeneous cooling of an inelastic gas without gravity (Haff's law) with the
//    collision rate from Enskog's theory and Henderson's pair correlation at contact, and the
//    equilibrium collision rate and mean free path of the elastic gas.
// Every run sets the collapse knobs it needs explicitly in its Scene.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "test_util.hpp"
#include "vibrobed/core/engine.hpp"

namespace vibrobed {
namespace {

// --- bouncing ball --------------------------------------------------------------------------
//
// Floor y_f = -A cos(w t), speed u = A w sin(w t); a ball leaving it with velocity v' and
// coming back after one period T = 1/f to the same floor position has flown to the same height,
// so it arrives with -v' and v' = g T / 2. Restitution v' - u = -e (v - u) then gives the
// period-1 orbit: sin(phi) = pi (1 - e) / ((1 + e) Gamma), impact velocity -g / (2 f),
// which exists for Gamma > pi (1 - e) / (1 + e).
// Linearising the exact map (t_k, w_k) -> (t_k+1, w_k+1) at that orbit, an eigenvalue reaches
// -1 where the floor's acceleration at impact is -2 g (1 + e^2) / (1 + e)^2: the orbit with
// phi in (pi/2, pi) is stable for Gamma < Gamma_pd,
//   Gamma_pd^2 = (pi (1 - e) / (1 + e))^2 + (2 (1 + e^2) / (1 + e)^2)^2,
// and a period-2 orbit takes over above it.

double period1_phase(double e, double gamma) {
  return kPi - std::asin(kPi * (1 - e) / ((1 + e) * gamma));
}
double period_doubling_gamma(double e) {
  const double s = kPi * (1 - e) / (1 + e), c = 2 * (1 + e * e) / ((1 + e) * (1 + e));
  return std::sqrt(s * s + c * c);
}

struct Impact {
  double t_s, phase_rad, v_mps, floor_v_mps;
};

/// A single disk on the floor at (e, Gamma, f); its first `n` impacts. It starts from rest
/// 2 d0 above the floor's top, or (on_orbit) in flight on the period-1 orbit with its speed
/// perturbed by 1e-3: the perturbation dies out where the orbit is stable and grows where not.
std::vector<Impact> bounce(double e, double gamma, double f_hz, int n, bool on_orbit = false) {
  const Scene s = test::bouncing_ball_scene(e, gamma, f_hz);
  const double d0 = s.granule_diameter_m;
  DiskState d =
      test::make_disk(0.5 * s.width_m(), s.amplitude_m() + 2 * d0, 0.5 * d0, s.granule_mass_kg);
  if (on_orbit) {
    // Last impact at phase phi one period before t = phi / w: at t = 0 the disk has flown
    // s = T - phi / w since it left the floor at v' = g T / 2.
    const double T = 1.0 / f_hz, g = s.gravity_mps2, phi = period1_phase(e, gamma);
    const double fly = T - phi / (2 * kPi * f_hz), v_out = g * T / 2;
    const double y_impact = -s.amplitude_m() * std::cos(phi) + d.radius_m;
    d.position_m.y() = y_impact + v_out * fly - 0.5 * g * fly * fly;
    d.velocity_mps.y() = (v_out - g * fly) * (1 + 1e-3);
  }
  Engine eng(s, {d});
  std::vector<Impact> impacts;
  const double w = 2 * kPi * f_hz;
  eng.set_event_observer([&](const EventRecord& r) {
    if (r.type != EventType::Floor) return;
    impacts.push_back({r.time_s, std::fmod(w * r.time_s, 2 * kPi), r.before_i.velocity_mps.y(),
                       r.boundary_vy_mps});
  });
  while (static_cast<int>(impacts.size()) < n && eng.time() < 2.0 * n / f_hz)
    eng.advance_to(eng.time() + 1.0 / f_hz);
  return impacts;
}

TEST(KnownAnswerBouncingBall, Period1OrbitImpactPhaseAndSpeed) {
  const double f = 10.0, g = 9.8, T = 1.0 / f;
  struct Case {
    double e, gamma;
  };
  for (const Case c : {Case{0.5, 1.3}, Case{0.8, 0.7}, Case{0.3, 1.9}}) {
    ASSERT_LT(c.gamma, period_doubling_gamma(c.e));
    const std::vector<Impact> im = bounce(c.e, c.gamma, f, 300);
    ASSERT_EQ(im.size(), 300u);
    const double phi = period1_phase(c.e, c.gamma);
    const double u = c.gamma * g / (2 * kPi * f) * std::sin(phi);  // floor speed at impact
    double max_phase = 0.0, max_v = 0.0, max_dt = 0.0, max_u = 0.0;
    for (std::size_t k = im.size() - 30; k < im.size(); ++k) {
      max_phase = std::max(max_phase, std::abs(im[k].phase_rad - phi));
      max_v = std::max(max_v, std::abs(im[k].v_mps + g * T / 2));
      max_u = std::max(max_u, std::abs(im[k].floor_v_mps - u));
      max_dt = std::max(max_dt, std::abs(im[k].t_s - im[k - 1].t_s - T));
    }
    std::printf(
        "e = %.1f, Gamma = %.2f: phase %.6f rad (closed form %.6f), impact v %.6f m/s (%.6f), "
        "floor u %.6f m/s (%.6f)\n",
        c.e, c.gamma, im.back().phase_rad, phi, im.back().v_mps, -g * T / 2, im.back().floor_v_mps,
        u);
    EXPECT_LE(max_phase, 1e-6) << "impact phase off the period-1 orbit";
    EXPECT_LE(max_v, 1e-6 * g * T) << "impact speed off the period-1 orbit";
    EXPECT_LE(max_u, 1e-6 * g * T);
    EXPECT_LE(max_dt, 1e-7 * T) << "not one impact per period";
  }
}

TEST(KnownAnswerBouncingBall, PeriodDoublingAtTheGammaTheMapGives) {
  const double f = 10.0, T = 1.0 / f;
  for (const double e : {0.5, 0.8}) {
    const double gpd = period_doubling_gamma(e);
    // Just below: period 1 (consecutive flights equal). Just above: period 2 (flights
    // alternate, two per two periods).
    const std::vector<Impact> below = bounce(e, gpd - 0.03, f, 600, true);
    const std::vector<Impact> above = bounce(e, gpd + 0.03, f, 600, true);
    ASSERT_EQ(below.size(), 600u);
    ASSERT_EQ(above.size(), 600u);
    auto split = [](const std::vector<Impact>& im, double* pair_sum_err, double T) {
      double s = 0.0;
      *pair_sum_err = 0.0;
      for (std::size_t k = im.size() - 40; k + 1 < im.size(); ++k) {
        const double t1 = im[k].t_s - im[k - 1].t_s, t2 = im[k + 1].t_s - im[k].t_s;
        s = std::max(s, std::abs(t1 - t2));
        *pair_sum_err = std::max(*pair_sum_err, std::abs(t1 + t2 - 2 * T));
      }
      return s;
    };
    double sum_below = 0.0, sum_above = 0.0;
    const double s_below = split(below, &sum_below, T), s_above = split(above, &sum_above, T);
    std::printf(
        "e = %.1f: Gamma_pd = %.4f; flight-time split %.2e T at Gamma_pd - 0.03, %.2e T at "
        "Gamma_pd + 0.03\n",
        e, gpd, s_below / T, s_above / T);
    EXPECT_LE(s_below, 1e-5 * T) << "e = " << e << ": not period 1 below Gamma_pd";
    EXPECT_GE(s_above, 1e-2 * T) << "e = " << e << ": no period doubling above Gamma_pd";
    EXPECT_LE(sum_above, 1e-6 * T) << "e = " << e << ": the period-2 orbit must span 2 T";
  }
}

// --- Haff's law -----------------------------------------------------------------------------

/// Henderson's pair correlation at contact for hard disks, chi(eta) = (1 - 7 eta / 16) / (1 -
/// eta)^2.
double henderson_chi(double eta) {
  return (1.0 - 7.0 * eta / 16.0) / ((1.0 - eta) * (1.0 - eta));
}

/// Granular temperature T = m <v^2> / 2 per particle (2D), without the conserved x momentum.
double temperature_J(const Engine& e) {
  double px = 0.0, mass = 0.0;
  for (const DiskState& d : e.snapshot()) {
    px += d.mass_kg * d.velocity_mps.x();
    mass += d.mass_kg;
  }
  double ke = 0.0;
  for (const DiskState& d : e.snapshot()) ke += 0.5 * d.mass_kg * d.velocity_mps.squaredNorm();
  return (ke - px * px / (2 * mass)) / (static_cast<double>(e.num_disks()) - 0.5);
}

/// Frictionless disks, no gravity, static elastic floor and ceiling, periodic x; granule
/// collisions with constant e.
Scene gas(double e) {
  Scene s;
  s.name = "cooling_gas";
  s.gravity_mps2 = 0.0;
  s.gamma = 0.0;
  s.periodic_x = true;
  s.width_d0 = 40;
  s.ceiling_d0 = 50;
  s.num_granules = 400;  // eta = 400 (pi/4) / 2000 = 0.157
  s.lattice_spacing_d0 = 2.0;
  s.initial_speed_mps = 0.2;
  s.seed = 5;
  s.restitution = RestitutionModel::Constant;
  s.granule_granule = {0.0, -1.0, 1.0 - e};
  s.granule_wall = {0.0, -1.0, 0.0};  // elastic walls: only the pair collisions cool the gas
  s.collapse = CollapseModel::VCrit;
  s.v_crit_mps = 1e-6;
  s.v_rebound_mps = 0.0;
  s.intruders.clear();
  return s;
}

TEST(KnownAnswerGas, EnskogCollisionRateMeanFreePathAndHaffCooling) {
  // 1. Equilibrate the elastic gas, then measure its collision rate and mean free path.
  const Scene elastic = gas(1.0);
  Engine eq(elastic);
  eq.advance_to(0.3);
  const double d0 = elastic.granule_diameter_m, m = elastic.granule_mass_kg;
  const double area = elastic.width_m() * elastic.ceiling_m();
  const double n = elastic.num_granules / area, eta = n * kPi * d0 * d0 / 4;
  const double chi = henderson_chi(eta);
  const std::size_t N = eq.num_disks();
  std::vector<double> last_t(N, -1.0);
  double path_sum = 0.0;
  long flights = 0, collisions = 0;
  eq.set_event_observer([&](const EventRecord& r) {
    if (r.type != EventType::Pair) return;
    ++collisions;
    for (const auto& [k, before] : {std::pair<std::size_t, const DiskState*>{r.i, &r.before_i},
                                    {static_cast<std::size_t>(r.j), &r.before_j}}) {
      if (last_t[k] >= 0.0) {  // speed is constant between pair collisions (elastic walls)
        path_sum += before->velocity_mps.norm() * (r.time_s - last_t[k]);
        ++flights;
      }
      last_t[k] = r.time_s;
    }
  });
  const double T_eq = temperature_J(eq), t_meas = 0.3;
  eq.advance_to(0.3 + t_meas);
  eq.set_event_observer({});
  const double T_mid = 0.5 * (T_eq + temperature_J(eq));
  const double rate_enskog = 2 * n * d0 * chi * std::sqrt(kPi * T_mid / m);  // per particle
  const double rate = 2.0 * collisions / (N * t_meas);
  const double mfp_enskog = 1.0 / (2 * std::sqrt(2.0) * n * d0 * chi);
  const double mfp = path_sum / flights;
  std::printf(
      "elastic gas, eta = %.3f, chi = %.3f: collision rate %.2f /s (Enskog %.2f), mean "
      "free path %.3f d0 (Enskog %.3f d0), T drift %.1e\n",
      eta, chi, rate, rate_enskog, mfp / d0, mfp_enskog / d0,
      std::abs(temperature_J(eq) - T_eq) / T_eq);
  EXPECT_NEAR(rate / rate_enskog, 1.0, 0.05) << "collision rate off Enskog";
  EXPECT_NEAR(mfp / mfp_enskog, 1.0, 0.05) << "mean free path off Enskog";
  EXPECT_LE(std::abs(temperature_J(eq) - T_eq), 1e-9 * T_eq) << "elastic gas lost energy";

  // 2. The same states, now with e = 0.97: T(t) = T0 / (1 + t / t0)^2, t0 = 4 / ((1 - e^2) w0),
  //    w0 the Enskog rate at T0 (per particle, from d T / dt = -(1 - e^2) w(T) T / 2). e close
  //    to 1 keeps the box (40 x 50 d0) below the size where clusters and shear modes grow.
  const double e = 0.97;
  Engine cool(gas(e), eq.snapshot());
  const double T0 = temperature_J(cool);
  const double w0 = 2 * n * d0 * chi * std::sqrt(kPi * T0 / m);
  const double t0 = 4.0 / ((1 - e * e) * w0);
  for (const double x : {0.25, 0.5, 1.0, 1.5, 2.0}) {
    cool.advance_to(x * t0);
    const double haff = T0 / ((1 + x) * (1 + x));
    const double T = temperature_J(cool);
    std::printf("Haff: t = %.2f t0 (t0 = %.4f s): T / T0 = %.4f, Haff %.4f, ratio %.4f\n", x, t0,
                T / T0, haff / T0, T / haff);
    EXPECT_NEAR(T / haff, 1.0, 0.05) << "t = " << x << " t0: cooling off Haff's law";
  }
}

}  // namespace
}  // namespace vibrobed

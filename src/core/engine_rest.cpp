// The rest state: a bed at rest on a floor that never accelerates faster than g is frozen onto
// the floor instead of buzzing at the minimum rebound speed (7.5e6 events per simulated second
// for the main bed on a still floor).
//
// Why it is exact in the limit: while |y_f''| <= g (Gamma <= 1, no horizontal shaking) a pile
// resting on the floor and on itself stays in static equilibrium under the effective gravity
// g + y_f'' >= 0, so every disk moves with the floor. The hard-disk model cannot represent a
// lasting contact; with the minimum rebound every disk keeps hopping at about v_rebound
// instead. When every disk is slower than collapse.rest_speed_mps (relative to the floor, spin
// as omega a), now and as it left its last event, at kQuietChecks checks in a row,
// rest_check_interval_s_ apart, the bed is frozen (a disk then hops at most v_rest^2 / 2g):
// velocities become the floor's, spins 0, and the calendar empties. A disk in free flight
// changes speed by g * interval >= 4 rest_speed between two checks, so it cannot pass two in a
// row: every disk of a frozen bed was in contact.
//
// Any change to the bed wakes it first (wake_bed): a vertical or horizontal motion change (a
// step, a ramp's start or end, a protocol step), an insertion attempt, a removal. The bed then
// buzzes again until the checks find it at rest (at least 50 ms of simulated time).
// Energy: the buzz's kinetic energy removed at the freeze is booked as dissipated; the floor's
// work on the frozen bed (its kinetic and potential energy follow the floor) as floor work.
#include <algorithm>
#include <cmath>
#include <limits>

#include "vibrobed/core/engine.hpp"

namespace vibrobed {

namespace {
constexpr int kQuietChecks = 5;
constexpr double kMinCheckIntervalS = 0.01;
}  // namespace

bool Engine::rest_allowed() const {
  if (!(scene_.rest_speed_mps > 0.0) || !(g_ > 0.0)) return false;
  // The whole current segment (a ramp included) must stay at or below g (Gamma = 1 exactly:
  // the contact force only touches 0); changes wake the bed. The tolerance absorbs the
  // rounding of A = Gamma g / omega^2.
  if (!(floor_.max_accel() <= g_ * (1.0 + 1e-12))) return false;
  return shake_.still() && shake_changes_.empty();
}

void Engine::schedule_rest_check() {
  rest_quiet_checks_ = 0;
  // A free-flying disk changes speed by g dt: dt >= 4 v_rest / g keeps it from two quiet checks.
  rest_check_interval_s_ = std::max(kMinCheckIntervalS, 4.0 * scene_.rest_speed_mps / g_);
  next_rest_check_s_ = !resting_ && rest_allowed() ? now_ + rest_check_interval_s_ : kInf;
}

void Engine::rest_check() {
  next_rest_check_s_ = kInf;
  if (resting_ || !rest_allowed()) return;
  next_rest_check_s_ = now_ + rest_check_interval_s_;
  const double vf = floor_.vy(now_);
  const double v_rest = scene_.rest_speed_mps;
  double top = -kInf;
  for (const Disk& d : disks_) {
    if (d.radius <= 0.0) continue;
    // Now and as it left its last event (its launch speed bounds the hop it is in): a check
    // that catches a hop near its apex must not pass it.
    const Vec2 v = velocity_at(d, now_) - Vec2(0.0, vf);
    const Vec2 v_launch = d.v - Vec2(0.0, floor_.vy(d.t_local));
    if (v.norm() > v_rest || v_launch.norm() > v_rest || std::abs(d.omega) * d.radius > v_rest) {
      rest_quiet_checks_ = 0;
      return;
    }
    top = std::max(top, position_at(d, now_).y() + d.radius);
  }
  // Frozen, the bed rides the floor up to its highest point: it must stay below the ceiling.
  if (top - floor_.y(now_) + floor_.max_amplitude() >= ceiling_) {
    rest_quiet_checks_ = 0;
    return;
  }
  if (++rest_quiet_checks_ >= kQuietChecks) freeze_bed();
}

void Engine::freeze_bed() {
  for (std::uint32_t i = 0; i < disks_.size(); ++i) advance(i);
  const double e_before = kinetic_energy_J() + potential_energy_J();
  const double vf = floor_.vy(now_);
  for (std::uint32_t i = 0; i < disks_.size(); ++i) {
    Disk& d = disks_[i];
    if (d.radius > 0.0) d.v = Vec2(0.0, vf);
    d.omega = 0.0;
    d.ev_time = kInf;
    d.ev_type = EventType::None;
    d.ev_partner = -1;
    d.ev_repair = false;
    calendar_.update(i, kInf);
  }
  const double e_after = kinetic_energy_J() + potential_energy_J();
  stats_.energy_dissipated_J += e_before - e_after;
  rest_energy_J_ = e_after;
  rest_t0_ = now_;
  rest_floor_y0_ = floor_.y(now_);
  resting_ = true;
  next_rest_check_s_ = kInf;
  ++stats_.rest_freezes;
}

void Engine::wake_bed() {
  if (!resting_) return;
  const double dy = floor_.y(now_) - rest_floor_y0_;
  const double vf = floor_.vy(now_);
  resting_ = false;
  for (Disk& d : disks_) {
    if (d.radius <= 0.0) continue;
    d.r.y() += dy;
    d.v = Vec2(0.0, vf);
    d.t_local = now_;
    ++d.counter;  // predictions made before the freeze are void
  }
  stats_.energy_from_floor_J += kinetic_energy_J() + potential_energy_J() - rest_energy_J_;
  ++stats_.rest_wakes;
  // The floor carried the bed by dy: disks may sit in other rows now.
  for (std::uint32_t i = 0; i < disks_.size(); ++i) place_in_grid(i);
  floor_cache_t_ = std::numeric_limits<double>::quiet_NaN();
  for (std::uint32_t i = 0; i < disks_.size(); ++i) predict(i);
  schedule_rest_check();
}

}  // namespace vibrobed

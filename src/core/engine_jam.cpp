// Jammed contacts: where a collapse rule meets a solid.
//
// The two collapse rules act on slow impacts: the TC model makes a collision elastic when a
// disk collided less than tc_s before, and the minimum rebound makes the pair separate at
// v_rebound at least. Both assume a disk can move away after the impact. In a jammed solid it
// cannot: a row of disks that fills a periodic box (W = n d0) is a ring with gaps of 1e-19 m,
// and a hexagonal pile touches every neighbour. The separation the rule imposes drives the
// disk straight into the contact behind it, the next collision is 1e-17 s away, and the
// separation runs around the ring at 2e7 events per disk per second (docs/engine.md, "Jammed
// contacts").
//
// So a collision that takes a collapse rule, where either disk touches another disk or a
// boundary on the side it would rebound towards, is resolved as a plastic cluster instead
// (also a disk's collision with a still wall or the ceiling, when it touches a disk behind):
// every touching contact that the impulse reaches is made non-approaching at once (projected
// Gauss-Seidel over the contacts, frictionless, e = 0), so the relative speeds inside the
// solid end at round-off (pair_contact_time ignores those) instead of circulating. Plastic
// pair collisions alone do not do it: in a row they halve the relative speed per collision
// (measured at the densest lattice's landing: one pair collided 40 times at one instant from
// 1e-7 to 1e-13 m/s, and the row's other pairs as often). A disk that is free behind keeps
// the rule it had, so free flight, the floor and dilute beds are unchanged.
//
// A floor that pushes harder than gravity (and a shaking side wall) is part of the cluster as
// a moving boundary; its work on the cluster is booked as floor work, every other cluster's
// energy change as a loss.
#include <algorithm>
#include <cmath>

#include "vibrobed/core/cell_grid.hpp"
#include "vibrobed/core/engine.hpp"
#include "vibrobed/core/event_prediction.hpp"

namespace vibrobed {

namespace {
// Touching: a gap below 1e-9 d0. Disks in a jammed ring sit at gaps of the rounding of their
// positions (1e-19 m for d0 = 1.5 mm); a gap this small elsewhere has probability ~0.
constexpr double kTouchGapD0 = 1e-9;
// In a burst the cascade may run in a slack above that: a 3 d0 intruder and a granule filling
// a 4 d0 periodic box left 1.5e-12 m (1.03e-9 d0) between them, crossed at 0.44 m/s 3e11
// times per second. A disk in a burst counts as blocked up to this gap.
constexpr double kBurstTouchGapD0 = 1e-6;
// A cluster stops growing at this many disks. After this many sweeps without convergence it
// is moved on rigidly: fewer sweeps cost less and jam less afterwards (main scene seed 94, 2 s,
// before the speed rule below: 5.0 s of CPU with 50 sweeps, 2.1 s with 20, 0.92 s with 10,
// 1.3 s with 3).
constexpr std::size_t kMaxClusterDisks = 512;
constexpr int kMaxSweeps = 10;
// A burst: more than this many events of one disk within its 1 ms watchdog window (legitimate
// peaks: at most 2128 over main-scene seeds 1-1000, first landing; cascades reach 20000).
constexpr std::uint64_t kBurstEvents = 1000;
constexpr std::int32_t kFloorContact = -2;  // JamContact::b of the floor (other boundaries: -1)
}  // namespace

// Which collisions may jam: slow ones (below twice the larger of v_rebound and 1e-2 m/s: the
// rebound's separations run around a ring at about v_rebound), and faster ones only while a
// disk is in a burst (more than kBurstEvents events in its current 1 ms watchdog window:
// TC's elastic collisions circulate around a ring at any speed, at 1e7 per second). A floor
// impact running up a column of touching disks at a normal rate stays binary: else a cluster
// moved on rigidly would fly on as a clump and jam again at each impact (measured: main-scene
// seeds 94, 188, 306, 828 took clusters to the end of their 2 s; with the rule, only in their
// first landing).
double Engine::jam_speed_mps(const Scene& s) {
  return 2.0 * std::max(s.v_rebound_mps, 1e-2);
}

bool Engine::in_burst(const Disk& d) const {
  return now_ - d.wd_start_s <= 1e-3 && d.wd_events > kBurstEvents;
}

bool Engine::jam_candidate(double normal_speed_mps, const Disk& a, const Disk& b) const {
  return normal_speed_mps < jam_speed_mps_ || in_burst(a) || in_burst(b);
}

// Calls f(k, shift_x) for every disk k that may touch disk i (its 3x3 cells, the big disks;
// a big disk: every cell its box covers), with the periodic image shift to add to k's x.
template <class F>
void Engine::for_each_touching(std::uint32_t i, F&& f) const {
  const Disk& d = disks_[i];
  const bool periodic = scene_.periodic_x;
  const int cols = grid_.cols();
  for (std::uint32_t k : big_disks_) {
    if (k == i) continue;
    if (periodic) {
      for (double s : {-width_, 0.0, width_}) f(k, s);
    } else {
      f(k, 0.0);
    }
  }
  auto cell_column = [&](int c, int r0, int r1) {
    double shift = 0.0;
    if (periodic) {
      const int w = floor_div(c, cols);  // in integers: no double division per column
      c -= w * cols;
      shift = w * width_;
    } else if (c < 0 || c >= cols) {
      return;
    }
    for (int row = std::max(r0, 0); row <= std::min(r1, grid_.rows() - 1); ++row)
      for (std::int32_t k = grid_.head(grid_.cell(c, row)); k != CellGrid::kNone; k = grid_.next(k))
        if (static_cast<std::uint32_t>(k) != i) f(static_cast<std::uint32_t>(k), shift);
  };
  if (d.big) {
    for (int c = d.box_c0 - 1; c <= d.box_c1 + 1; ++c) cell_column(c, d.box_r0 - 1, d.box_r1 + 1);
    return;
  }
  const int cell = grid_.cell_of(static_cast<std::int32_t>(i));
  const int col = cell % cols, row = cell / cols;
  for (int dc = -1; dc <= 1; ++dc) cell_column(col + dc, row - 1, row + 1);
}

void Engine::record_jam(EventRecord& rec, const ContactLaw& law, double normal_speed_mps) {
  rec.law = law;
  rec.outcome = CollisionOutcome{};
  rec.outcome.approaching = true;
  rec.outcome.plastic = true;
  rec.outcome.normal_speed_mps = normal_speed_mps;
  rec.outcome.e = 0.0;
}

bool Engine::blocked_behind(std::uint32_t i, const Vec2& dir, bool burst) const {
  const Disk& d = disks_[i];
  const Vec2 r = position_at(d, now_);
  const double touch = (burst ? kBurstTouchGapD0 : kTouchGapD0) * scene_.granule_diameter_m;
  // Boundaries behind the disk.
  if (dir.y() < 0.0 && r.y() - d.radius - floor_.y(now_) < touch) return true;
  if (dir.y() > 0.0 && ceiling_ - r.y() - d.radius < touch) return true;
  if (!scene_.periodic_x) {
    const double xc = walls_move_ ? shake_.y(now_) : 0.0;
    if (dir.x() < 0.0 && r.x() - d.radius - xc < touch) return true;
    if (dir.x() > 0.0 && xc + width_ - r.x() - d.radius < touch) return true;
  }
  bool blocked = false;
  for_each_touching(i, [&](std::uint32_t k, double shift) {
    // The partner counts too: in a box its ring fills (a 3 d0 intruder and a granule in a 4 d0
    // periodic box), its other periodic image is behind (measured: 3e11 collisions per s).
    if (blocked) return;
    const Disk& o = disks_[k];
    if (o.radius <= 0.0) return;
    Vec2 dr = position_at(o, now_) - r;
    dr.x() += shift;
    if (dr.dot(dir) > 0.0 && dr.norm() - (d.radius + o.radius) < touch) blocked = true;
  });
  return blocked;
}

void Engine::resolve_jam(std::uint32_t i, std::int32_t j, const Vec2& n_ij, EventRecord* rec) {
  if (jam_slot_.size() != disks_.size()) jam_slot_.assign(disks_.size(), -1);
  jam_members_.clear();
  jam_v_.clear();
  jam_v_before_.clear();
  jam_omega_before_.clear();
  jam_contacts_.clear();
  const double touch = kTouchGapD0 * scene_.granule_diameter_m;
  const double xc = walls_move_ ? shake_.y(now_) : 0.0;
  const double vxc = walls_move_ ? shake_.vy(now_) : 0.0;
  // A floor that accelerates upward faster than g pushes the cluster: a member touching it
  // must leave it at v_lift at least, as lift_off_floor makes a single disk do (else the floor
  // catches it again at once). A floor that does not push is a boundary too, left at its own
  // velocity: the gap then opens by itself. Left out, it let a cluster push a member back
  // into it, the member's floor rebound push it back into the cluster, and so on (measured: a
  // row of 6 disks filling a periodic box, riding a floor at 8 g downward, 2e4 events per ms).
  const double push = -g_ - floor_.ay(now_);
  const bool floor_pushes = push < 0.0;
  const double v_lift =
      scene_.collapse == CollapseModel::TC ? 0.5 * -push * scene_.tc_s : scene_.v_crit_mps;
  const double floor_y = floor_.y(now_);
  const Vec2 floor_target(0.0, floor_.vy(now_) + (floor_pushes ? v_lift : 0.0));
  // A new member: advanced to now, and its touching contacts with non-members listed (those
  // with members were listed when the member joined).
  auto join = [&](std::uint32_t k) {
    advance(k);
    jam_slot_[k] = static_cast<std::int32_t>(jam_members_.size());
    jam_members_.push_back(k);
    const Disk& d = disks_[k];
    jam_v_.push_back(d.v);
    jam_v_before_.push_back(d.v);
    jam_omega_before_.push_back(d.omega);
    if (ceiling_ - d.r.y() - d.radius < touch)
      jam_contacts_.push_back({k, -1, Vec2(0.0, 1.0), Vec2::Zero(), 0.0});
    if (d.r.y() - d.radius - floor_y < touch)
      jam_contacts_.push_back({k, kFloorContact, Vec2(0.0, -1.0), floor_target, 0.0});
    if (!scene_.periodic_x) {
      if (d.r.x() - d.radius - xc < touch)
        jam_contacts_.push_back({k, -1, Vec2(-1.0, 0.0), Vec2(vxc, 0.0), 0.0});
      if (xc + width_ - d.r.x() - d.radius < touch)
        jam_contacts_.push_back({k, -1, Vec2(1.0, 0.0), Vec2(vxc, 0.0), 0.0});
    }
    for_each_touching(k, [&](std::uint32_t q, double shift) {
      if (jam_slot_[q] >= 0) return;
      const Disk& o = disks_[q];
      if (o.radius <= 0.0) return;
      Vec2 dr = position_at(o, now_) - d.r;
      dr.x() += shift;
      const double sigma = d.radius + o.radius;
      const double dist = dr.norm();
      if (dist - sigma < touch)
        jam_contacts_.push_back({k, static_cast<std::int32_t>(q), dr / dist, Vec2::Zero(), sigma});
    });
  };
  join(i);
  if (j >= 0) {
    const std::uint32_t uj = static_cast<std::uint32_t>(j);
    join(uj);
    jam_contacts_.push_back({i, j, n_ij, Vec2::Zero(), disks_[i].radius + disks_[uj].radius});
  } else {  // a still wall or the ceiling (collide_boundary)
    jam_contacts_.push_back({i, -1, n_ij, Vec2::Zero(), 0.0});
  }
  double ke_before = 0.0;
  bool boundary_worked = false;  // a moving boundary (pushing floor, shaking wall) acted
  int sweep = 0;
  for (; sweep < kMaxSweeps; ++sweep) {
    bool any = false;
    // By index: contacts appended by a joining member are swept in the same pass.
    for (std::size_t c = 0; c < jam_contacts_.size(); ++c) {
      const JamContact ct = jam_contacts_[c];
      const std::int32_t sa = jam_slot_[ct.a];
      Vec2 vb = ct.vb;
      double inv_b = 0.0;
      std::int32_t sb = -1;
      if (ct.b >= 0) {
        sb = jam_slot_[ct.b];
        const Disk& o = disks_[static_cast<std::uint32_t>(ct.b)];
        vb = sb >= 0 ? jam_v_[sb] : velocity_at(o, now_);
        inv_b = o.inv_mass;
      }
      const double g = (jam_v_[sa] - vb).dot(ct.n);
      // Closing faster than pair_contact_time would ignore.
      const double v_stop = 0.5 * kSlowestClosingRate_per_s * (ct.b >= 0 ? ct.sigma : 0.0);
      if (!(g > v_stop)) continue;
      if (ct.b >= 0 && sb < 0) {
        if (jam_members_.size() >= kMaxClusterDisks) continue;
        join(static_cast<std::uint32_t>(ct.b));
        sb = jam_slot_[ct.b];
      }
      any = true;
      if (ct.b < 0 && (ct.vb.x() != 0.0 || ct.vb.y() != 0.0)) boundary_worked = true;
      const double inv_a = disks_[ct.a].inv_mass;
      const double p = g / (inv_a + inv_b);
      jam_v_[sa] -= (p * inv_a) * ct.n;
      if (sb >= 0) jam_v_[sb] += (p * inv_b) * ct.n;
    }
    if (!any) break;
  }
  // Not converged: the contacts are nearly redundant (a ring with zero slack and a slight
  // zig-zag couples every disk's vertical motion to the whole ring, and Gauss-Seidel crawls).
  // Such a cluster is rigid: its members move on together at their mass-weighted mean
  // velocity, which conserves momentum and leaves no relative motion inside it.
  // A touching disk that the rigid cluster then runs into joins it, until none does.
  if (sweep == kMaxSweeps) {
    ++stats_.jam_rigid;
    for (bool grew = true; grew;) {
      Vec2 p = Vec2::Zero();
      double m = 0.0;
      for (std::size_t k = 0; k < jam_members_.size(); ++k) {
        p += disks_[jam_members_[k]].mass * jam_v_[k];
        m += disks_[jam_members_[k]].mass;
      }
      Vec2 v_common = p / m;
      // Against a boundary it touches, the rigid cluster stops plastically.
      for (const JamContact& ct : jam_contacts_) {
        if (ct.b >= 0) continue;
        const double g = (v_common - ct.vb).dot(ct.n);
        if (g > 0.0) {
          v_common -= g * ct.n;
          if (ct.b < 0 && (ct.vb.x() != 0.0 || ct.vb.y() != 0.0)) boundary_worked = true;
        }
      }
      for (Vec2& v : jam_v_) v = v_common;
      grew = false;
      for (std::size_t c = 0; c < jam_contacts_.size(); ++c) {
        const JamContact ct = jam_contacts_[c];
        if (ct.b < 0 || jam_slot_[ct.b] >= 0 || jam_members_.size() >= kMaxClusterDisks) continue;
        const Vec2 vb = velocity_at(disks_[static_cast<std::uint32_t>(ct.b)], now_);
        if ((v_common - vb).dot(ct.n) > 0.5 * kSlowestClosingRate_per_s * ct.sigma) {
          join(static_cast<std::uint32_t>(ct.b));
          grew = true;
        }
      }
    }
  }
  // A rigid cluster moves on as one body: a member's own spin would slide at every contact it
  // touches, and friction stops it. Left spinning (the cluster is frictionless), a jammed pile
  // never came to rest: the densest lattice on a still floor kept 45 disks spinning at
  // omega a = 0.1 m/s, above collapse.rest_speed_mps, while every disk moved slower than
  // 0.02 m/s. Its rotational energy is a loss. Otherwise spins are untouched.
  const bool stop_spins = rotation_ && sweep == kMaxSweeps;
  double spin_loss = 0.0;
  // Energy: translational (and, with stop_spins, the spins' loss).
  double ke_after = 0.0;
  for (std::size_t m = 0; m < jam_members_.size(); ++m) {
    Disk& d = disks_[jam_members_[m]];
    ke_before += 0.5 * d.mass * jam_v_before_[m].squaredNorm();
    ke_after += 0.5 * d.mass * jam_v_[m].squaredNorm();
    d.v = jam_v_[m];
    d.last_collision = now_;
    if (stop_spins) {
      spin_loss += 0.5 * d.inertia * d.omega * d.omega;
      d.omega = 0.0;
    }
  }
  stats_.energy_dissipated_J += spin_loss;
  if (boundary_worked) {
    stats_.energy_from_floor_J += ke_after - ke_before;
  } else {
    stats_.energy_dissipated_J += ke_before - ke_after;
  }
  ++stats_.jam_clusters;
  stats_.jam_members += jam_members_.size();
  stats_.jam_sweeps += static_cast<std::uint64_t>(sweep + 1);
  if (rec) {
    rec->cluster_floor_work = boundary_worked;
    for (std::size_t m = 0; m < jam_members_.size(); ++m) {
      const std::uint32_t k = jam_members_[m];
      if (k == i || static_cast<std::int32_t>(k) == j) continue;
      rec->cluster.push_back(k);
      DiskState before = disk(k);
      before.velocity_mps = jam_v_before_[m];
      before.omega_radps = jam_omega_before_[m];
      rec->cluster_before.push_back(before);
      rec->cluster_after.push_back(disk(k));
    }
  }
  // The other members moved on: new counters and predictions (i and j: the caller's).
  for (std::uint32_t k : jam_members_) {
    jam_slot_[k] = -1;
    if (k == i || static_cast<std::int32_t>(k) == j) continue;
    ++disks_[k].counter;
  }
  for (std::uint32_t k : jam_members_)
    if (k != i && static_cast<std::int32_t>(k) != j) predict(k);
}

}  // namespace vibrobed

// Intruders: requests, insertion (one granule is replaced, the spot must be free), removal
// (the intruder becomes a granule again). Several intruders may be present or pending; each
// has an id, in the order of the requests (the scene's list first).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "vibrobed/core/engine.hpp"
#include "vibrobed/core/limits.hpp"

namespace vibrobed {

namespace {
ContactLaw law_from(const ContactParams& p, const ContactLaw& base) {
  ContactLaw law = base;
  law.mu = p.mu;
  law.beta0 = p.beta0;
  law.e0 = p.e0;
  return law;
}
}  // namespace

IntruderRequest Engine::request_intruder(double diameter_ratio, double mass_ratio, double height_d0,
                                         double at_s) {
  IntruderSpec spec;
  spec.diameter_ratio = diameter_ratio;
  spec.mass_ratio = mass_ratio;
  spec.height_d0 = height_d0;
  spec.insert_time_s = std::isfinite(at_s) ? std::max(at_s, 0.0) : at_s;
  return request_intruder(spec);
}

IntruderRequest Engine::request_intruder(const IntruderSpec& spec) {
  IntruderRequest r;
  char buf[200];
  if (!limits::kIntruderDiameterRatio.contains(spec.diameter_ratio)) {
    std::snprintf(buf, sizeof buf, "diameter_ratio = %g: must be a finite number %s",
                  spec.diameter_ratio, limits::kIntruderDiameterRatio.text().c_str());
    r.message = buf;
    return r;
  }
  if (!limits::kIntruderMassRatio.contains(spec.mass_ratio)) {
    std::snprintf(buf, sizeof buf, "mass_ratio = %g: must be a finite number %s", spec.mass_ratio,
                  limits::kIntruderMassRatio.text().c_str());
    r.message = buf;
    return r;
  }
  if (!std::isfinite(spec.height_d0) || !std::isfinite(spec.insert_time_s) ||
      (spec.x_d0 && !std::isfinite(*spec.x_d0))) {
    r.message = "height, x and time must be finite numbers";
    return r;
  }
  try {  // the same fit rules as a scene file's intruder (one validator)
    validate_intruder(scene_, spec);
  } catch (const SceneError& e) {
    r.message = e.what();
    return r;
  }
  const double d0 = scene_.granule_diameter_m, dI = spec.diameter_ratio * d0;
  const double y = spec.height_d0 * d0;
  // The floor's reach now (a live change may have raised it above the scene's A).
  const double a_floor = std::max(floor_.max_amplitude(), floor_.amplitude(now_));
  if (y - 0.5 * dI <= a_floor || y + 0.5 * dI >= ceiling_) {
    std::snprintf(buf, sizeof buf,
                  "intruder at height %g d0 would touch the floor's range (A = %g d0) or the "
                  "ceiling",
                  spec.height_d0, a_floor / d0);
    r.message = buf;
    return r;
  }
  if (intruders_.size() >= limits::kMaxIntruders) {
    std::snprintf(buf, sizeof buf, "%zu intruders present or pending: at most %zu",
                  intruders_.size(), limits::kMaxIntruders);
    r.message = buf;
    return r;
  }
  std::size_t granules = 0;
  for (const Disk& d : disks_)
    if (!d.intruder && d.radius > 0.0) ++granules;
  std::size_t pending = 0;
  for (const IntruderInfo& in : intruders_)
    if (!in.present) ++pending;
  if (granules <= pending) {
    r.message = "no granule left to replace (every granule is taken by an intruder or pending one)";
    return r;
  }
  IntruderInfo info;
  info.id = next_intruder_id_++;
  info.spec = spec;
  info.scheduled_s = std::max(spec.insert_time_s, now_);
  intruders_.push_back(info);
  next_intruder_try_s_ = std::min(next_intruder_try_s_, info.scheduled_s);
  r.accepted = true;
  r.id = info.id;
  std::snprintf(buf, sizeof buf, "intruder %d (d_I/d0 = %g, m_I/m0 = %g) scheduled at t = %.6f s",
                info.id, spec.diameter_ratio, spec.mass_ratio, info.scheduled_s);
  r.message = buf;
  return r;
}

IntruderRequest Engine::remove_intruder(int id) {
  IntruderRequest r;
  r.id = id;
  const auto it = std::find_if(intruders_.begin(), intruders_.end(),
                               [id](const IntruderInfo& in) { return in.id == id; });
  if (it == intruders_.end()) {
    std::string ids;
    for (const IntruderInfo& in : intruders_)
      ids += (ids.empty() ? "" : ", ") + std::to_string(in.id);
    r.message = "no intruder with id " + std::to_string(id) +
                " (ids now: " + (ids.empty() ? "none" : ids) + ")";
    return r;
  }
  wake_bed();  // a removal changes the bed
  if (it->present) {
    const auto i = static_cast<std::uint32_t>(it->index);
    advance(i);
    Disk& d = disks_[i];
    const double a = 0.5 * scene_.granule_diameter_m;
    if (a > d.radius) {  // a granule bigger than the intruder must not overlap anything
      for (std::uint32_t j = 0; j < disks_.size(); ++j) {
        if (j == i || disks_[j].radius <= 0.0) continue;
        const Vec2 rj = position_at(disks_[j], now_);
        for (double shift : {-width_, 0.0, width_}) {
          if (!scene_.periodic_x && shift != 0.0) continue;
          if ((Vec2(rj.x() + shift, rj.y()) - d.r).norm() < a + disks_[j].radius) {
            r.message = "no room to put a granule back where intruder " + std::to_string(id) +
                        " is (it is smaller than a granule and touches another disk); try later";
            return r;
          }
        }
      }
    }
    const double e_before = 0.5 * d.mass * d.v.squaredNorm() + 0.5 * d.inertia * d.omega * d.omega +
                            d.mass * g_ * d.r.y();
    d.radius = a;
    d.mass = scene_.granule_mass_kg;
    d.inertia = scene_.inertia_factor * d.mass * a * a;
    d.inv_mass = 1.0 / d.mass;
    d.inv_inertia = 1.0 / d.inertia;
    d.intruder = false;
    d.intruder_id = -1;
    d.law_slot = 0;
    d.last_collision = -kInf;
    ++d.counter;
    stats_.energy_inserted_J += 0.5 * d.mass * d.v.squaredNorm() +
                                0.5 * d.inertia * d.omega * d.omega + d.mass * g_ * d.r.y() -
                                e_before;
    place_in_grid(i);
    update_boundary_rows();
    predict(i);
    r.message = "intruder " + std::to_string(id) + " removed: disk " + std::to_string(i) +
                " is a granule again";
  } else {
    r.message = "pending intruder " + std::to_string(id) + " dropped";
  }
  intruders_.erase(it);
  next_intruder_try_s_ = kInf;
  for (const IntruderInfo& in : intruders_)
    if (!in.present) next_intruder_try_s_ = std::min(next_intruder_try_s_, in.scheduled_s);
  r.accepted = true;
  return r;
}

std::optional<std::size_t> Engine::intruder_index() const {
  for (const IntruderInfo& in : intruders_)
    if (in.present) return in.index;
  return std::nullopt;
}

double Engine::intruder_inserted_at_s() const {
  for (const IntruderInfo& in : intruders_)
    if (in.present) return in.inserted_at_s;
  return -1.0;
}

bool Engine::intruder_pending() const {
  return std::any_of(intruders_.begin(), intruders_.end(),
                     [](const IntruderInfo& in) { return !in.present; });
}

void Engine::try_insert_intruders() {
  next_intruder_try_s_ = kInf;
  for (IntruderInfo& in : intruders_) {
    if (in.present) continue;
    if (in.scheduled_s <= now_ && !insert_intruder(in))
      in.scheduled_s = now_ + 1e-3;  // wait until the spot is free
    if (!in.present) next_intruder_try_s_ = std::min(next_intruder_try_s_, in.scheduled_s);
  }
}

std::uint32_t Engine::choose_victim(const IntruderInfo& info, const Vec2& spot) const {
  std::vector<std::uint32_t> granules;
  for (std::uint32_t i = 0; i < disks_.size(); ++i)
    if (!disks_[i].intruder && disks_[i].radius > 0.0) granules.push_back(i);
  if (granules.empty()) return static_cast<std::uint32_t>(disks_.size());
  switch (info.spec.replaces) {
    case ReplaceRule::Random: {
      // Seeded by the scene's seed and the id: the same scene replaces the same granules.
      std::mt19937_64 rng(scene_.seed ^
                          (0x9e3779b97f4a7c15ull * (static_cast<std::uint64_t>(info.id) + 1)));
      std::uniform_int_distribution<std::size_t> pick(0, granules.size() - 1);
      return granules[pick(rng)];
    }
    case ReplaceRule::Nearest: {
      std::uint32_t best = granules.front();
      double best_d = kInf;
      for (std::uint32_t i : granules) {
        const Vec2 r = position_at(disks_[i], now_);
        double dx = r.x() - spot.x();
        if (scene_.periodic_x) dx -= width_ * std::round(dx / width_);
        const double dist = std::hypot(dx, r.y() - spot.y());
        if (dist < best_d) {
          best_d = dist;
          best = i;
        }
      }
      return best;
    }
    case ReplaceRule::Highest:
    default: {
      // The highest one now (it is in flight, so the bed is least disturbed). Ties by index.
      std::uint32_t best = granules.front();
      double best_y = -kInf;
      for (std::uint32_t i : granules) {
        const double y = position_at(disks_[i], now_).y();
        if (y > best_y) {
          best_y = y;
          best = i;
        }
      }
      return best;
    }
  }
}

bool Engine::insert_intruder(IntruderInfo& info) {
  const IntruderSpec& p = info.spec;
  const double d0 = scene_.granule_diameter_m;
  const double a = 0.5 * p.diameter_ratio * d0;
  // x_d0 is in the container's frame: side walls that shake carry the spot with them.
  double x = p.x_d0 ? *p.x_d0 * d0 : 0.5 * width_;
  if (!scene_.periodic_x) x += shake_.y(now_);
  const Vec2 centre(x, p.height_d0 * d0);
  const std::uint32_t victim = choose_victim(info, centre);
  if (victim >= disks_.size()) return false;
  // The spot must be free of every other disk (periodic images included).
  for (std::uint32_t i = 0; i < disks_.size(); ++i) {
    if (i == victim || disks_[i].radius <= 0.0) continue;
    const Vec2 ri = position_at(disks_[i], now_);
    for (double shift : {-width_, 0.0, width_}) {
      if (!scene_.periodic_x && shift != 0.0) continue;
      if ((Vec2(ri.x() + shift, ri.y()) - centre).norm() < a + disks_[i].radius) return false;
    }
  }
  if (!scene_.periodic_x &&
      (centre.x() - a < shake_.y(now_) || centre.x() + a > shake_.y(now_) + width_))
    return false;
  advance(victim);
  Disk& d = disks_[victim];
  const double e_before = 0.5 * d.mass * d.v.squaredNorm() + 0.5 * d.inertia * d.omega * d.omega +
                          d.mass * g_ * d.r.y();
  d.r = centre;
  d.v = Vec2::Zero();
  d.omega = 0.0;
  d.theta = 0.0;
  d.radius = a;
  d.mass = p.mass_ratio * scene_.granule_mass_kg;
  d.inertia = p.inertia_factor.value_or(scene_.inertia_factor) * d.mass * a * a;
  d.inv_mass = 1.0 / d.mass;
  d.inv_inertia = 1.0 / d.inertia;
  d.intruder = true;
  d.intruder_id = info.id;
  d.image_x = 0;
  d.last_collision = -kInf;
  ++d.counter;
  set_intruder_laws(victim, p);
  stats_.energy_inserted_J += d.mass * g_ * d.r.y() - e_before;
  info.present = true;
  info.index = victim;
  info.inserted_at_s = now_;
  place_in_grid(victim);
  update_boundary_rows();
  predict(victim);
  return true;
}

void Engine::set_intruder_laws(std::uint32_t i, const IntruderSpec& spec) {
  Disk& d = disks_[i];
  d.law_slot = 0;
  if (!spec.granule_contact && !spec.wall_contact) return;  // the scene's intruder laws
  IntruderLaws laws;
  laws.granule = spec.granule_contact ? law_from(*spec.granule_contact, law_ig_) : law_ig_;
  laws.wall = spec.wall_contact ? law_from(*spec.wall_contact, law_iw_) : law_iw_;
  auto tangential = [](const ContactLaw& l) { return l.mu > 0.0 || l.beta0 > -1.0; };
  if (tangential(laws.granule) || tangential(laws.wall)) rotation_ = true;
  // Reuse a slot with the same laws: insertions and removals never grow the table unbounded.
  auto same = [](const ContactLaw& x, const ContactLaw& y) {
    return x.mu == y.mu && x.beta0 == y.beta0 && x.e0 == y.e0;
  };
  for (std::size_t k = 1; k < laws_.size(); ++k) {
    if (same(laws_[k].granule, laws.granule) && same(laws_[k].wall, laws.wall)) {
      d.law_slot = static_cast<std::uint16_t>(k);
      return;
    }
  }
  laws_.push_back(laws);  // at most 2 kMaxIntruders + 1 distinct slots: fits 16 bits
  d.law_slot = static_cast<std::uint16_t>(laws_.size() - 1);
}

}  // namespace vibrobed

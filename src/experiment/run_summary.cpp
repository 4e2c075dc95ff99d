#include "vibrobed/experiment/run_summary.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "vibrobed/core/intruder_sample.hpp"
#include "vibrobed/experiment/sampling.hpp"

namespace vibrobed::experiment {

RunSummary run_scene(const Scene& scene, double duration_s) {
  RunSummary s;
  s.scene_name = scene.name;
  s.seed = scene.seed;
  const auto t0 = std::chrono::steady_clock::now();
  Engine engine(scene);
  IntruderBottoms bottoms;
  // Sampled at the intruder rate for the bottom heights: stopping at instants processes the
  // same events, so the run is the one advance_to(duration_s) gives.
  const SampleSchedule every(0.0, duration_s, 1.0 / scene.intruder_rate_hz);
  try {
    for (long k = 0; k < every.count(); ++k) {
      engine.advance_to(every.at(k));
      bottoms.sample(engine);
    }
    engine.advance_to(duration_s);
  } catch (const CollapseError& e) {
    s.completed = false;
    s.error = e.what();
  }
  fill_from_engine(s, engine,
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  bottoms.fill(s);
  return s;
}

void IntruderBottoms::sample(const Engine& engine) {
  for (const IntruderSample& in : intruder_samples(engine)) {
    auto& [sum, n] = sums_[in.id];
    sum += in.bottom_height_m;
    ++n;
  }
}

void IntruderBottoms::fill(RunSummary& s) const {
  for (IntruderResult& r : s.intruders) {
    const auto it = sums_.find(r.id);
    r.bottom_samples = it == sums_.end() ? 0 : it->second.second;
    r.mean_bottom_height_m = r.bottom_samples > 0
                                 ? it->second.first / static_cast<double>(r.bottom_samples)
                                 : std::nan("");
  }
}

void fill_from_engine(RunSummary& s, const Engine& engine, double wall_time_s) {
  s.wall_time_s = wall_time_s;
  s.sim_time_s = engine.time();
  s.stats = engine.stats();
  s.kinetic_energy_J = engine.kinetic_energy_J();
  s.energy_balance_error_J = engine.energy_balance_error_J();
  s.num_disks = engine.num_disks();
  s.vibration = engine.vibration();
  s.intruders.clear();
  const Scene& scene = engine.scene();
  std::map<int, IntruderSample> now;
  for (const IntruderSample& in : intruder_samples(engine)) now[in.id] = in;
  for (const IntruderInfo& info : engine.intruders()) {
    IntruderResult r;
    r.id = info.id;
    r.diameter_ratio = info.spec.diameter_ratio;
    r.mass_ratio = info.spec.mass_ratio;
    r.inserted_at_s = info.inserted_at_s;
    r.mean_bottom_height_m = std::nan("");
    const double nan = std::nan("");
    r.x_m = r.x_unwrapped_m = r.y_m = r.vx_mps = r.vy_mps = r.omega_radps = nan;
    const auto it = now.find(info.id);
    if (it != now.end()) {
      const IntruderSample& in = it->second;
      r.present = true;
      r.diameter_ratio = in.diameter_ratio;
      r.mass_ratio = in.mass_ratio;
      r.x_m = in.x_m;
      r.x_unwrapped_m = in.x_unwrapped_m;
      r.y_m = in.y_m;
      r.vx_mps = in.vx_mps;
      r.vy_mps = in.vy_mps;
      r.omega_radps = in.omega_radps;
    }
    s.intruders.push_back(r);
  }
  (void)scene;
}

namespace {
analysis::DiskSnapshot to_snapshot(const DiskState& d) {
  return {d.position_m.x(), d.position_m.y(), d.radius_m};
}
}  // namespace

RunSummary run_trajectory_frames(
    const Scene& scene, double duration_s, double snapshot_every_s,
    const std::function<void(const analysis::TrajectoryFrame&, const Engine&)>& on_frame,
    double& inserted_at_s) {
  RunSummary s;
  s.scene_name = scene.name;
  s.seed = scene.seed;
  const SampleSchedule every(0.0, duration_s, 1.0 / scene.intruder_rate_hz);
  std::vector<std::pair<double, bool>> instants;
  if (snapshot_every_s > 0) {
    instants = merge_marked(every, SampleSchedule(0.0, duration_s, snapshot_every_s));
  } else {
    for (long k = 0; k < every.count(); ++k) instants.emplace_back(every.at(k), false);
  }
  const auto t0 = std::chrono::steady_clock::now();
  Engine engine(scene);
  analysis::TrajectoryFrame f;  // reused: its granule vector keeps its capacity
  try {
    for (const auto& [t, with_granules] : instants) {
      engine.advance_to(t);
      f.t_s = engine.time();
      f.floor_y_m = engine.floor_y(engine.time());
      const std::optional<std::size_t> intruder = engine.intruder_index();
      f.intruder.reset();
      f.granules.clear();
      if (intruder) f.intruder = to_snapshot(engine.disk(*intruder));
      if (with_granules) {
        for (std::size_t i = 0; i < engine.num_disks(); ++i)
          if (!intruder || i != *intruder) f.granules.push_back(to_snapshot(engine.disk(i)));
      }
      on_frame(f, engine);
    }
  } catch (const CollapseError& e) {
    s.completed = false;
    s.error = e.what();
  }
  fill_from_engine(s, engine,
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  inserted_at_s = engine.intruder_index() ? engine.intruder_inserted_at_s() : std::nan("");
  return s;
}

RunSummary run_with_trajectory(const Scene& scene, double duration_s, double snapshot_every_s,
                               std::vector<analysis::TrajectoryFrame>& frames,
                               double& inserted_at_s) {
  return run_trajectory_frames(
      scene, duration_s, snapshot_every_s,
      [&frames](const analysis::TrajectoryFrame& f, const Engine&) { frames.push_back(f); },
      inserted_at_s);
}

CheckedRun run_with_checks(const Scene& scene, double duration_s, double check_every_s) {
  CheckedRun c;
  const SampleSchedule checks(0.0, duration_s, check_every_s);
  const auto t0 = std::chrono::steady_clock::now();
  Engine engine(scene);
  c.tolerance_m = 1e-9 * scene.granule_diameter_m;
  // The intruders' bottom heights at the intruder rate, as run_scene samples them.
  const SampleSchedule every(0.0, duration_s, 1.0 / scene.intruder_rate_hz);
  IntruderBottoms bottoms;
  long next_sample = 0;
  try {
    // Check instants every check_every_s from check_every_s on, and at the end.
    for (long k = 1;; ++k) {
      const double t = std::min(duration_s, k < checks.count() ? checks.at(k) : duration_s);
      for (; next_sample < every.count() && every.at(next_sample) <= t; ++next_sample) {
        engine.advance_to(every.at(next_sample));
        bottoms.sample(engine);
      }
      engine.advance_to(t);
      const InvariantReport r = engine.check_invariants();
      ++c.checks;
      if (!r.ok(c.tolerance_m) && c.ok) {
        c.ok = false;
        fmt::print(stderr,
                   "run: invariant violated at t = {} s: overlap {:.3g} m, below floor {:.3g} "
                   "m, above ceiling {:.3g} m, outside walls {:.3g} m, non-finite {}\n",
                   t, r.max_overlap_m, r.max_below_floor_m, r.max_above_ceiling_m,
                   r.max_outside_walls_m, r.non_finite);
      }
      c.worst.merge(r);
      if (!(t < duration_s)) break;
    }
  } catch (const CollapseError& e) {
    c.summary.completed = false;
    c.summary.error = e.what();
  }
  fill_from_engine(c.summary, engine,
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  bottoms.fill(c.summary);
  c.summary.scene_name = scene.name;
  c.summary.seed = scene.seed;
  return c;
}

namespace {
double per_s(std::uint64_t n, double t) {
  return t > 0 ? static_cast<double>(n) / t : 0.0;
}
}  // namespace

std::string to_text(const RunSummary& s) {
  const auto& e = s.stats.events;
  const double t = s.sim_time_s;
  std::string out;
  out += fmt::format("scene {} (seed {}, {} disks){}\n", s.scene_name, s.seed, s.num_disks,
                     s.completed ? "" : "  STOPPED BY THE WATCHDOG");
  if (!s.completed) out += fmt::format("  {}\n", s.error);
  out += fmt::format("simulated time     {:.4f} s\n", t);
  out += fmt::format("wall time          {:.3f} s\n", s.wall_time_s);
  out += fmt::format("real-time factor   {:.2f}\n", s.real_time_factor());
  out += fmt::format("events             {} ({:.3g} per wall second)\n", e.total(),
                     s.events_per_wall_second());
  out += fmt::format("events per simulated second by type:\n");
  out += fmt::format(
      "  pair {:.4g}  floor {:.4g}  ceiling {:.4g}  wall {:.4g}  cell crossing {:.4g}  other "
      "{:.4g}\n",
      per_s(e.pair, t), per_s(e.floor, t), per_s(e.ceiling, t), per_s(e.wall, t),
      per_s(e.cell_crossing, t), per_s(e.other, t));
  out += fmt::format("stale calendar entries {}\n", e.stale);
  out += fmt::format("repairs            overlap {}, below floor {}, floor lifts {}\n",
                     s.stats.overlap_repairs, s.stats.below_floor_repairs, s.stats.floor_lifts);
  out += fmt::format(
      "collapse rule      v_crit {}, TC {} (smooth {}), minimum rebound {}; restitution clamps "
      "{}\n",
      s.stats.vcrit_activations, s.stats.tc_activations, s.stats.tc_smooth, s.stats.min_rebounds,
      s.stats.restitution_clamps);
  out += fmt::format("watchdog gauge     at most {} events of one disk within 1 ms\n",
                     s.stats.max_disk_events_per_ms);
  if (s.stats.jam_clusters > 0)
    out += fmt::format(
        "jammed clusters    {} ({} disks in all, {} moved on rigidly; docs/engine.md)\n",
        s.stats.jam_clusters, s.stats.jam_members, s.stats.jam_rigid);
  if (s.stats.rest_freezes > 0)
    out += fmt::format("rest state         frozen {} times, woken {} times{}\n",
                       s.stats.rest_freezes, s.stats.rest_wakes,
                       s.stats.rest_freezes > s.stats.rest_wakes ? " (at rest at the end)" : "");
  out += fmt::format("final kinetic energy {:.6g} J (energy balance error {:.3g} J)\n",
                     s.kinetic_energy_J, s.energy_balance_error_J);
  const VibrationState& v = s.vibration;
  out += fmt::format(
      "vibration at the end f {:g} Hz, Gamma {:g}, A {:.4g} m, A_x {:.4g} m, f_x {:g} "
      "Hz ({} changes)\n",
      v.frequency_hz, v.gamma, v.amplitude_m, v.horizontal_amplitude_m, v.horizontal_frequency_hz,
      v.changes);
  for (const IntruderResult& r : s.intruders) {
    if (!r.present) {
      out += fmt::format("intruder {}          d/d0 {:g}, m/m0 {:g}: not in the bed at the end\n",
                         r.id, r.diameter_ratio, r.mass_ratio);
      continue;
    }
    out += fmt::format(
        "intruder {}          d/d0 {:g}, m/m0 {:g}, inserted at {:.4f} s; at the end x {:.4g} m, "
        "y {:.4g} m; mean bottom height {:.4g} m ({} samples)\n",
        r.id, r.diameter_ratio, r.mass_ratio, r.inserted_at_s, r.x_m, r.y_m, r.mean_bottom_height_m,
        r.bottom_samples);
  }
  return out;
}

namespace {
/// A JSON number; null for NaN and infinities (JSON has neither).
std::string jnum(double v) {
  return std::isfinite(v) ? fmt::format("{}", v) : std::string("null");
}

std::string json_vibration(const VibrationState& v) {
  return fmt::format(
      "{{\"frequency_hz\": {}, \"gamma\": {}, \"amplitude_m\": {}, \"horizontal_amplitude_m\": "
      "{}, \"horizontal_frequency_hz\": {}, \"ramping\": {}, \"protocol_step\": {}, "
      "\"protocol_steps\": {}, \"protocol_done\": {}, \"changes\": {}}}",
      jnum(v.frequency_hz), jnum(v.gamma), jnum(v.amplitude_m), jnum(v.horizontal_amplitude_m),
      jnum(v.horizontal_frequency_hz), v.ramping ? "true" : "false", v.protocol_step,
      v.protocol_steps, v.protocol_done ? "true" : "false", v.changes);
}

std::string json_intruders(const std::vector<IntruderResult>& list) {
  std::string out = "[";
  for (const IntruderResult& r : list) {
    if (out.size() > 1) out += ", ";
    out += fmt::format(
        "{{\"id\": {}, \"diameter_ratio\": {}, \"mass_ratio\": {}, \"present\": {}, "
        "\"inserted_at_s\": {}, \"x_m\": {}, \"x_unwrapped_m\": {}, \"y_m\": {}, \"vx_mps\": {}, "
        "\"vy_mps\": {}, \"omega_radps\": {}, \"mean_bottom_height_m\": {}, \"bottom_samples\": "
        "{}}}",
        r.id, jnum(r.diameter_ratio), jnum(r.mass_ratio), r.present ? "true" : "false",
        r.inserted_at_s >= 0.0 ? jnum(r.inserted_at_s) : std::string("null"), jnum(r.x_m),
        jnum(r.x_unwrapped_m), jnum(r.y_m), jnum(r.vx_mps), jnum(r.vy_mps), jnum(r.omega_radps),
        jnum(r.mean_bottom_height_m), r.bottom_samples);
  }
  return out + "]";
}
}  // namespace

std::string to_json(const RunSummary& s) {
  const auto& e = s.stats.events;
  const double t = s.sim_time_s;
  std::string err;
  for (char c : s.error) {
    if (c == '"' || c == '\\') err += '\\';
    err += c;
  }
  return fmt::format(
      "{{\"scene\": \"{}\", \"seed\": {}, \"disks\": {}, \"completed\": {}, \"error\": \"{}\", "
      "\"sim_time_s\": {}, \"wall_time_s\": {}, \"real_time_factor\": {}, \"events\": {}, "
      "\"events_per_wall_second\": {}, \"events_per_sim_second\": {{\"pair\": {}, \"floor\": {}, "
      "\"ceiling\": {}, \"wall\": {}, \"cell_crossing\": {}, \"other\": {}}}, \"stale\": {}, "
      "\"repairs\": {{\"overlap\": {}, \"below_floor\": {}, \"floor_lifts\": {}}}, "
      "\"collapse\": {{\"vcrit\": {}, \"tc\": {}, \"tc_smooth\": {}, \"min_rebound\": {}, "
      "\"restitution_clamps\": {}}}, \"jam\": {{\"clusters\": {}, \"members\": {}, \"rigid\": "
      "{}}}, "
      "\"rest\": {{\"freezes\": {}, \"wakes\": {}}}, "
      "\"max_disk_events_per_ms\": {}, "
      "\"kinetic_energy_J\": {}, \"energy_balance_error_J\": {}, \"intruders\": {}, "
      "\"vibration\": {}}}",
      s.scene_name, s.seed, s.num_disks, s.completed ? "true" : "false", err, t, s.wall_time_s,
      s.real_time_factor(), e.total(), s.events_per_wall_second(), per_s(e.pair, t),
      per_s(e.floor, t), per_s(e.ceiling, t), per_s(e.wall, t), per_s(e.cell_crossing, t),
      per_s(e.other, t), e.stale, s.stats.overlap_repairs, s.stats.below_floor_repairs,
      s.stats.floor_lifts, s.stats.vcrit_activations, s.stats.tc_activations, s.stats.tc_smooth,
      s.stats.min_rebounds, s.stats.restitution_clamps, s.stats.jam_clusters, s.stats.jam_members,
      s.stats.jam_rigid, s.stats.rest_freezes, s.stats.rest_wakes, s.stats.max_disk_events_per_ms,
      s.kinetic_energy_J, s.energy_balance_error_J, json_intruders(s.intruders),
      json_vibration(s.vibration));
}

}  // namespace vibrobed::experiment

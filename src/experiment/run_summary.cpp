#include "vibrobed/experiment/run_summary.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "vibrobed/experiment/sampling.hpp"

namespace vibrobed::experiment {

RunSummary run_scene(const Scene& scene, double duration_s) {
  RunSummary s;
  s.scene_name = scene.name;
  s.seed = scene.seed;
  const auto t0 = std::chrono::steady_clock::now();
  Engine engine(scene);
  try {
    engine.advance_to(duration_s);
  } catch (const CollapseError& e) {
    s.completed = false;
    s.error = e.what();
  }
  fill_from_engine(s, engine,
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  return s;
}

void fill_from_engine(RunSummary& s, const Engine& engine, double wall_time_s) {
  s.wall_time_s = wall_time_s;
  s.sim_time_s = engine.time();
  s.stats = engine.stats();
  s.kinetic_energy_J = engine.kinetic_energy_J();
  s.energy_balance_error_J = engine.energy_balance_error_J();
  s.num_disks = engine.num_disks();
}

namespace {
analysis::DiskSnapshot to_snapshot(const DiskState& d) {
  return {d.position_m.x(), d.position_m.y(), d.radius_m};
}
}  // namespace

RunSummary run_with_trajectory(const Scene& scene, double duration_s, double snapshot_every_s,
                               std::vector<analysis::TrajectoryFrame>& frames,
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
  try {
    for (const auto& [t, with_granules] : instants) {
      engine.advance_to(t);
      analysis::TrajectoryFrame f;
      f.t_s = engine.time();
      f.floor_y_m = engine.floor_y(engine.time());
      const std::optional<std::size_t> intruder = engine.intruder_index();
      if (intruder) f.intruder = to_snapshot(engine.disk(*intruder));
      if (with_granules) {
        for (std::size_t i = 0; i < engine.num_disks(); ++i)
          if (!intruder || i != *intruder) f.granules.push_back(to_snapshot(engine.disk(i)));
      }
      frames.push_back(std::move(f));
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

CheckedRun run_with_checks(const Scene& scene, double duration_s, double check_every_s) {
  CheckedRun c;
  const SampleSchedule checks(0.0, duration_s, check_every_s);
  const auto t0 = std::chrono::steady_clock::now();
  Engine engine(scene);
  c.tolerance_m = 1e-9 * scene.granule_diameter_m;
  try {
    // Check instants every check_every_s from check_every_s on, and at the end.
    for (long k = 1;; ++k) {
      const double t = std::min(duration_s, k < checks.count() ? checks.at(k) : duration_s);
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
      "collapse rule      v_crit {}, TC {}, minimum rebound {}; restitution clamps {}\n",
      s.stats.vcrit_activations, s.stats.tc_activations, s.stats.min_rebounds,
      s.stats.restitution_clamps);
  out += fmt::format("watchdog gauge     at most {} events of one disk within 1 ms\n",
                     s.stats.max_disk_events_per_ms);
  out += fmt::format("final kinetic energy {:.6g} J (energy balance error {:.3g} J)\n",
                     s.kinetic_energy_J, s.energy_balance_error_J);
  return out;
}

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
      "\"collapse\": {{\"vcrit\": {}, \"tc\": {}, \"min_rebound\": {}, \"restitution_clamps\": "
      "{}}}, "
      "\"max_disk_events_per_ms\": {}, "
      "\"kinetic_energy_J\": {}, \"energy_balance_error_J\": {}}}",
      s.scene_name, s.seed, s.num_disks, s.completed ? "true" : "false", err, t, s.wall_time_s,
      s.real_time_factor(), e.total(), s.events_per_wall_second(), per_s(e.pair, t),
      per_s(e.floor, t), per_s(e.ceiling, t), per_s(e.wall, t), per_s(e.cell_crossing, t),
      per_s(e.other, t), e.stale, s.stats.overlap_repairs, s.stats.below_floor_repairs,
      s.stats.floor_lifts, s.stats.vcrit_activations, s.stats.tc_activations, s.stats.min_rebounds,
      s.stats.restitution_clamps, s.stats.max_disk_events_per_ms, s.kinetic_energy_J,
      s.energy_balance_error_J);
}

}  // namespace vibrobed::experiment

#include "run_summary.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace vibrobed::cli {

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

std::vector<double> parse_list(const std::string& text, const std::string& option) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    std::size_t used = 0;
    double v = 0.0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (item.empty() || used != item.size() || !std::isfinite(v) || v <= 0.0)
      throw std::invalid_argument(fmt::format(
          "--{}: '{}' is not a positive number (expected a comma-separated list like 1,2,4,8)",
          option, item));
    out.push_back(v);
  }
  if (out.empty()) throw std::invalid_argument(fmt::format("--{}: empty list", option));
  return out;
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

}  // namespace vibrobed::cli

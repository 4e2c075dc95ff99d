#include <fmt/core.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "commands.hpp"
#include "run_summary.hpp"
#include "vibrobed/analysis/csv.hpp"
#include "vibrobed/io/presets.hpp"
#include "vibrobed/io/scene_loader.hpp"

namespace vibrobed::cli {

namespace {

namespace an = vibrobed::analysis;

/// Frame instants of a trajectory: every 1/rate_hz (floor and intruder rows) and every
/// snapshot_every_s (with the granules too), from 0 to duration_s inclusive. Instants of both
/// grids closer than 1e-9 s are merged. Returns (t, with granules).
std::vector<std::pair<double, bool>> frame_times(double duration_s, double rate_hz,
                                                 double snapshot_every_s) {
  std::vector<std::pair<double, bool>> t;
  const double dt = 1.0 / rate_hz;
  const long n = static_cast<long>(std::floor(duration_s / dt + 1e-9));
  for (long k = 0; k <= n; ++k) t.emplace_back(static_cast<double>(k) * dt, false);
  if (snapshot_every_s > 0) {
    const long m = static_cast<long>(std::floor(duration_s / snapshot_every_s + 1e-9));
    for (long k = 0; k <= m; ++k) t.emplace_back(static_cast<double>(k) * snapshot_every_s, true);
  }
  std::stable_sort(t.begin(), t.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<std::pair<double, bool>> merged;
  for (const auto& p : t) {
    if (!merged.empty() && p.first - merged.back().first < 1e-9) {
      merged.back().second = merged.back().second || p.second;
    } else {
      merged.push_back(p);
    }
  }
  return merged;
}

an::DiskSnapshot to_snapshot(const DiskState& d) {
  return {d.position_m.x(), d.position_m.y(), d.radius_m};
}

/// Runs the scene like run_scene() and records the frames of Fig. 1 on the way.
/// `inserted_at_s`: the actual insertion time (it may wait for a free spot), NaN if none.
RunSummary run_with_trajectory(const Scene& scene, double duration_s, double snapshot_every_s,
                               std::vector<an::TrajectoryFrame>& frames, double& inserted_at_s) {
  RunSummary s;
  s.scene_name = scene.name;
  s.seed = scene.seed;
  const auto t0 = std::chrono::steady_clock::now();
  Engine engine(scene);
  try {
    for (const auto& [t, with_granules] :
         frame_times(duration_s, scene.intruder_rate_hz, snapshot_every_s)) {
      engine.advance_to(t);
      an::TrajectoryFrame f;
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

}  // namespace

void register_run(CLI::App& app) {
  struct Options {
    std::string scene;
    double duration = -1.0;
    long long seed = -1;
    bool json = false;
    std::vector<std::string> sets;
    std::string preset;
    std::string trajectory_csv;
    double snapshot_every = 0.2;
    double check_every = 0.0;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("run", "Run one scene headless and print a summary");
  cmd->add_option("--scene", opt->scene, "Scene YAML file (see config/main_experiment.yaml)")
      ->required();
  cmd->add_option("--duration", opt->duration,
                  "Simulated seconds (default: the scene's run.duration_s)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--seed", opt->seed,
                  "Seed of the initial velocities (default: the scene's initial.seed)");
  cmd->add_option("--set", opt->sets,
                  "Override a scene key, e.g. --set vibration.gamma=4 (repeatable)");
  cmd->add_option("--preset", opt->preset,
                  "Accuracy preset applied before --set (docs/tradeoff.md): " +
                      CLI::detail::join(preset_names(), ", "));
  cmd->add_flag("--json", opt->json, "Print the summary as one JSON object");
  cmd->add_option("--trajectory-csv", opt->trajectory_csv,
                  "Also write the Fig. 1 trajectory CSV: floor and intruder rows at the scene's "
                  "output.intruder_rate_hz, bed snapshots every --snapshot-every");
  cmd->add_option("--snapshot-every", opt->snapshot_every,
                  "Seconds between bed snapshots in --trajectory-csv (0: none)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--check-every", opt->check_every,
                  "Debug: check the invariants (overlaps, floor, ceiling, walls, NaN, energy) "
                  "every S simulated seconds; exit status 4 when one is violated")
      ->check(CLI::NonNegativeNumber);
  cmd->callback([opt]() {
    Scene scene = load_scene_file(opt->scene);
    if (opt->seed >= 0) scene.seed = static_cast<std::uint64_t>(opt->seed);
    if (!opt->preset.empty()) apply_preset(scene, opt->preset);
    apply_overrides(scene, opt->sets);
    const double duration = opt->duration > 0.0 ? opt->duration : scene.duration_s;
    RunSummary s;
    if (opt->check_every > 0.0) {
      const auto t0 = std::chrono::steady_clock::now();
      Engine engine(scene);
      InvariantReport worst;
      int checks = 0;
      const double tol = 1e-9 * scene.granule_diameter_m;
      bool ok = true;
      try {
        for (double t = 0.0; t < duration;) {
          t = std::min(duration, t + opt->check_every);
          engine.advance_to(t);
          const InvariantReport r = engine.check_invariants();
          ++checks;
          if (!r.ok(tol) && ok) {
            ok = false;
            fmt::print(stderr,
                       "run: invariant violated at t = {} s: overlap {:.3g} m, below floor {:.3g} "
                       "m, above ceiling {:.3g} m, outside walls {:.3g} m, non-finite {}\n",
                       t, r.max_overlap_m, r.max_below_floor_m, r.max_above_ceiling_m,
                       r.max_outside_walls_m, r.non_finite);
          }
          worst.merge(r);
        }
      } catch (const CollapseError& e) {
        s.completed = false;
        s.error = e.what();
      }
      fill_from_engine(
          s, engine, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      s.scene_name = scene.name;
      s.seed = scene.seed;
      fmt::print(
          stderr,
          "run: {} invariant checks: worst overlap {:.3g} m, below floor {:.3g} m, above ceiling "
          "{:.3g} m, outside walls {:.3g} m, non-finite {} (tolerance {:.3g} m): {}\n",
          checks, worst.max_overlap_m, worst.max_below_floor_m, worst.max_above_ceiling_m,
          worst.max_outside_walls_m, worst.non_finite, tol, ok ? "ok" : "VIOLATED");
      fmt::print("{}\n", opt->json ? to_json(s) : to_text(s));
      if (!ok) throw CLI::RuntimeError(4);
      if (!s.completed) throw CLI::RuntimeError(2);
      return;
    }
    if (opt->trajectory_csv.empty()) {
      s = run_scene(scene, duration);
    } else {
      std::vector<an::TrajectoryFrame> frames;
      double inserted = std::nan("");
      s = run_with_trajectory(scene, duration, opt->snapshot_every, frames, inserted);
      an::write_csv_file(opt->trajectory_csv, [&](std::ostream& os) {
        an::write_trajectory_csv(os, frames, scene.width_m(), scene.granule_diameter_m, inserted);
      });
      fmt::print(stderr, "run: wrote {} frames to {}\n", frames.size(), opt->trajectory_csv);
    }
    fmt::print("{}\n", opt->json ? to_json(s) : to_text(s));
    if (!s.completed) throw CLI::RuntimeError(2);
  });
}

}  // namespace vibrobed::cli

// `vibrobed run`: options, then one run (plain, with a trajectory CSV, or with invariant checks).
#include <fmt/core.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "commands.hpp"
#include "option_checks.hpp"
#include "vibrobed/analysis/csv.hpp"
#include "vibrobed/experiment/interrupt.hpp"
#include "vibrobed/experiment/run_summary.hpp"
#include "vibrobed/experiment/trajectory.hpp"
#include "vibrobed/io/presets.hpp"
#include "vibrobed/io/scene_loader.hpp"

namespace vibrobed::cli {

namespace {
constexpr double kMaxChecks = 1e7;     // invariant checks per run (each is O(N^2) at worst)
constexpr double kMaxSnapshots = 1e6;  // bed snapshots in --trajectory-csv
}  // namespace

void register_run(CLI::App& app) {
  struct Options {
    std::string scene;
    double duration = -1.0;
    std::string seed;  // empty: the scene's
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
      ->check(kFinitePositive);
  CLI::Option* seed_opt = cmd->add_option(
      "--seed", opt->seed, "Seed of the initial velocities (default: the scene's initial.seed)");
  cmd->add_option("--set", opt->sets,
                  "Override a scene key, e.g. --set vibration.gamma=4 (repeatable)");
  cmd->add_option("--preset", opt->preset,
                  "Accuracy preset applied before --set (docs/tradeoff.md): " +
                      CLI::detail::join(preset_names(), ", "));
  cmd->add_flag("--json", opt->json, "Print the summary as one JSON object");
  cmd->add_option("--trajectory-csv", opt->trajectory_csv,
                  "Also write the Fig. 1 trajectory CSV: floor and intruder rows at the scene's "
                  "output.intruder_rate_hz, bed snapshots every --snapshot-every")
      ->check(kNonEmptyPath);
  cmd->add_option("--snapshot-every", opt->snapshot_every,
                  "Seconds between bed snapshots in --trajectory-csv (0: none)")
      ->capture_default_str()
      ->check(kFiniteNonNegative);
  cmd->add_option("--check-every", opt->check_every,
                  "Debug: check the invariants (overlaps, floor, ceiling, walls, NaN, energy) "
                  "every S simulated seconds; exit status 4 when one is violated")
      ->check(kFiniteNonNegative);
  cmd->callback([opt, seed_opt]() {
    Scene scene = load_scene_file(opt->scene);
    if (seed_opt->count() > 0) scene.seed = parse_seed(opt->seed, "--seed");
    if (!opt->preset.empty()) apply_preset(scene, opt->preset);
    apply_overrides(scene, opt->sets);
    const double duration = opt->duration > 0.0 ? opt->duration : scene.duration_s;
    // Bounds that keep a run finite: 1e-300 s between checks would never end.
    if (opt->check_every > 0.0 && !(duration / opt->check_every <= kMaxChecks))
      throw std::invalid_argument(fmt::format(
          "--check-every {:.3g}: {:.3g} checks over {:g} s; at most {:.0f} (--check-every >= "
          "{:.3g} s)",
          opt->check_every, duration / opt->check_every, duration, kMaxChecks,
          duration / kMaxChecks));
    if (opt->snapshot_every > 0.0 && !(duration / opt->snapshot_every <= kMaxSnapshots))
      throw std::invalid_argument(
          fmt::format("--snapshot-every {:.3g}: {:.3g} snapshots over {:g} s; at most {:.0f} "
                      "(--snapshot-every >= {:.3g} s)",
                      opt->snapshot_every, duration / opt->snapshot_every, duration, kMaxSnapshots,
                      duration / kMaxSnapshots));
    using namespace experiment;
    RunSummary s;
    if (opt->check_every > 0.0) {
      const CheckedRun c = run_with_checks(scene, duration, opt->check_every);
      const InvariantReport& worst = c.worst;
      fmt::print(
          stderr,
          "run: {} invariant checks: worst overlap {:.3g} m, below floor {:.3g} m, above ceiling "
          "{:.3g} m, outside walls {:.3g} m, non-finite {} (tolerance {:.3g} m): {}\n",
          c.checks, worst.max_overlap_m, worst.max_below_floor_m, worst.max_above_ceiling_m,
          worst.max_outside_walls_m, worst.non_finite, c.tolerance_m, c.ok ? "ok" : "VIOLATED");
      fmt::print("{}\n", opt->json ? to_json(c.summary) : to_text(c.summary));
      if (!c.ok) throw CLI::RuntimeError(4);
      if (!c.summary.completed) throw CLI::RuntimeError(2);
      return;
    }
    if (opt->trajectory_csv.empty()) {
      s = run_scene(scene, duration);
    } else {
      // Streamed to FILE.tmp while the run goes, renamed to FILE at the end; a fault or a
      // signal (SIGINT, SIGTERM: stopped at the next frame) leaves no file under FILE.
      const InterruptGuard interrupt_guard;
      TrajectoryCsvStream csv(opt->trajectory_csv, scene.width_m(), scene.granule_diameter_m);
      s = run_with_trajectory_stream(scene, duration, opt->snapshot_every, csv, [&](std::size_t) {
        if (const int sig = interrupt_signal())
          throw Interrupted(sig, fmt::format("interrupted by signal {}; no trajectory file written "
                                             "(nothing left at {})",
                                             sig, opt->trajectory_csv));
      });
      fmt::print(stderr, "run: wrote {} frames to {}\n", csv.frames(), opt->trajectory_csv);
    }
    fmt::print("{}\n", opt->json ? to_json(s) : to_text(s));
    if (!s.completed) throw CLI::RuntimeError(2);
  });
}

}  // namespace vibrobed::cli

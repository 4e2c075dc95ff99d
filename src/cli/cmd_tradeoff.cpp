// `vibrobed tradeoff`: options, then experiment::tradeoff_study().
#include <memory>

#include "commands.hpp"
#include "vibrobed/experiment/tradeoff_study.hpp"
#include "vibrobed/io/presets.hpp"

namespace vibrobed::cli {

void register_tradeoff(CLI::App& app) {
  auto opt = std::make_shared<experiment::TradeoffOptions>();
  CLI::App* cmd = app.add_subcommand(
      "tradeoff",
      "Speed against accuracy: sweep each accuracy knob from the reference preset and measure "
      "cost and error (docs/tradeoff.md)");
  cmd->add_option("--scene", opt->scene,
                  "Main scene: bed runs (its intruder disabled) and intruder trials")
      ->capture_default_str();
  cmd->add_option("--wavelength-scene", opt->wavelength_scene,
                  "Aperiodic scene whose h(x) gives lambda")
      ->capture_default_str();
  cmd->add_option("--reference", opt->reference,
                  "Preset the knobs are swept from: " + CLI::detail::join(preset_names(), ", "))
      ->capture_default_str();
  cmd->add_option("--seeds", opt->seeds, "Seeds per setting for the bed runs")
      ->capture_default_str()
      ->check(CLI::Range(2, 10000));
  cmd->add_option("--wavelength-seeds", opt->wavelength_seeds,
                  "Seeds per setting for the wavelength runs (0: no lambda)")
      ->capture_default_str()
      ->check(CLI::Range(0, 10000));
  cmd->add_option("--duration", opt->duration_s, "Simulated seconds of each bed run")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--wavelength-duration", opt->wavelength_duration_s,
                  "Simulated seconds of each wavelength run")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--steady-from", opt->steady_from_s,
                  "Observables of bed and wavelength runs are averaged from this time on [s]")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--trials", opt->trials, "Intruder trials per setting (0: no D)")
      ->capture_default_str()
      ->check(CLI::Range(0, 100000));
  cmd->add_option("--intruder-diameter", opt->intruder_diameter, "d_I / d0 of the trials")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--intruder-mass", opt->intruder_mass, "m_I / m0 of the trials")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--sample-rate", opt->sample_rate_hz,
                  "Snapshots per simulated second for the profiles and h(x)")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 1e6));
  cmd->add_option("--knobs", opt->knobs,
                  "Comma-separated sweeps: presets, vcrit_tc, vcrit_tc_plain, vcrit_only, tc_s, "
                  "floor_tol, watchdog, v_rebound, jam (collapse.jam_clusters off), tc_smooth "
                  "(collapse.tc_smooth off)")
      ->capture_default_str();
  cmd->add_option("--jobs", opt->jobs, "Parallel runs (0: all cores)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--seed", opt->seed, "Master seed of every run's seed")->capture_default_str();
  cmd->add_option("--set", opt->sets, "Override a key of both scenes (physics; repeatable)");
  cmd->add_option("--out", opt->out,
                  "Output folder: tradeoff.csv, tradeoff.txt, profiles.csv, runs.csv")
      ->required();
  cmd->callback([opt]() { experiment::tradeoff_study(*opt); });
}

}  // namespace vibrobed::cli

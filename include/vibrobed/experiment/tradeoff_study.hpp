// The trade-off study of `vibrobed tradeoff` (docs/tradeoff.md): each accuracy knob of the
// engine swept one at a time from a reference preset; per setting the cost (wall and CPU
// seconds and events per simulated second) and the error of the observables (bed profiles
// T(y) and n(y), lambda, the intruder's D) against the reference, next to the statistical
// error of each difference. Writes tradeoff.csv, tradeoff.txt, profiles.csv and runs.csv.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace vibrobed::experiment {

struct TradeoffOptions {
  std::string scene = "config/main_experiment.yaml";
  std::string wavelength_scene = "config/wavelength.yaml";
  std::string reference = "accurate";
  int seeds = 4;
  int wavelength_seeds = 4;
  double duration_s = 3.0;
  double wavelength_duration_s = 3.0;
  double steady_from_s = 0.6;
  int trials = 16;
  double intruder_diameter = 7.0;
  double intruder_mass = 1.0;
  double sample_rate_hz = 1000.0;
  std::string knobs =
      "presets,vcrit_tc,vcrit_tc_plain,vcrit_only,tc_s,floor_tol,watchdog,v_rebound";
  int jobs = 0;
  std::uint64_t seed = 1;
  std::string out;
  std::vector<std::string> sets;  ///< scene overrides of both scenes
};

/// Runs the study and writes its files into o.out. Throws std::invalid_argument for bad
/// options, SceneError for bad scenes.
void tradeoff_study(const TradeoffOptions& o);

}  // namespace vibrobed::experiment

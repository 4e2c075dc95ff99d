// `vibrobed select`: which vibration immobilizes one intruder type and frees another, measured
// with both intruders in the same bed (the paper's closing idea), and optionally with each
// alone in the same bed (the inference from separate runs, for comparison).
//
// For every setting (f, Gamma, horizontal A_x) x pair (A, B) x trial, one run: A and B are
// inserted at their scene x (default W/4 and 3W/4) at the scene's insertion time; each is
// sampled at output.intruder_rate_hz; a trial counts an intruder as immobilized when it stays
// within +-lambda(f)/4 of its trough over the hold window (analysis/immobilization.hpp). A
// trial's seed depends on the master seed, the pair and the trial index only, so every
// setting sees the same initial beds (common random numbers: differences between settings
// are not seed noise).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "vibrobed/analysis/immobilization.hpp"
#include "vibrobed/core/scene.hpp"
#include "vibrobed/experiment/ensemble.hpp"

namespace vibrobed::experiment {

struct SelectivitySetting {
  double frequency_hz = 10.0;
  double gamma = 3.6;
  double horizontal_amplitude_m = 0.0;   ///< 0: no horizontal shaking
  double horizontal_frequency_hz = 0.0;  ///< used when horizontal_amplitude_m > 0
  double wavelength_m = 0.0;             ///< lambda of the +-lambda/4 criterion
};

struct SelectivityOptions {
  Scene base;  ///< its first two intruders' keys (x, insertion, height) are kept; types replaced
  std::string scene_file;
  std::vector<std::pair<IntruderType, IntruderType>> pairs;
  std::vector<SelectivitySetting> settings;
  int trials = 20;
  std::uint64_t master_seed = 1;
  double duration_s = -1.0;   ///< <= 0: the scene's run.duration_s
  double hold_start_s = 0.2;  ///< after each intruder's insertion; the hold ends at the run's end
  bool solo = false;          ///< also run A alone and B alone in the same bed
  int jobs = 0;
  std::string out;
  std::string command_line;
};

/// Runs the study and writes selectivity.csv, trials.csv and report.txt into `out` (replaced
/// as a whole, atomic_output.hpp); prints the report. A run that fails (collapse watchdog, no
/// room for an intruder before the end) is listed in the report and counted, never silently
/// dropped. Returns 0, or 3 when any run failed. Throws std::invalid_argument (one line) for
/// bad options, before any run.
int selectivity_study(const SelectivityOptions& opt);

}  // namespace vibrobed::experiment

// The ensemble analysis of `vibrobed analyze`: reads intruder trajectory files (any registered
// storage backend), groups the trials by intruder type and computes the paper's observables
// with the analysis library: the ensemble MSD (Fig. 2), D from the linear fit of Eq. 2 with a
// bootstrap standard error over trials, the power law of Eq. 8 (Fig. 3), the stability map of
// Eq. 9-10 and the mean height of the intruder's bottom.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "vibrobed/analysis/diffusion_fit.hpp"

namespace vibrobed::experiment {

struct AnalyzeOptions {
  std::vector<std::string> inputs;  ///< files or folders (searched recursively)
  std::string out;                  ///< output folder
  double fit_start_s = analysis::kPaperFitStart_s;
  double fit_end_s = analysis::kPaperFitEnd_s;
  double frequency_hz = -1.0;  ///< <= 0: from the files' scene, else 10 Hz
  double wavelength_m = -1.0;  ///< <= 0: W from the files' scene, else 30 d0
  int bootstrap = analysis::kDefaultBootstrapResamples;
  std::uint64_t seed = 1;
  int min_trials = 2;
  double law_min_diameter = 0.0;
  double height_start_s = 0.0;
  /// false: a file that fails its manifest checksum, the structural check or the reader is
  /// skipped and listed in the report; true: any such file is an error.
  bool strict = false;
};

/// Writes msd.csv, diffusion.csv, fit.csv, stability.csv and report.txt into a temporary
/// folder next to opt.out, then swaps it in (renameat2 RENAME_EXCHANGE), so opt.out never holds
/// half an old and half a new report; prints the report. Throws std::invalid_argument /
/// std::runtime_error with one line.
void analyze_ensemble(const AnalyzeOptions& opt);

}  // namespace vibrobed::experiment

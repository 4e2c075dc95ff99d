// The wavelength study of `vibrobed wavelength`: the pattern wavelength lambda from the
// autocorrelation (Eq. 7) of h(x), swept over f, Gamma and N, with h(x) time averaged and
// stroboscopic (analysis/stroboscopic.hpp), each compared with the reference dispersion
// relation. Writes wavelength.csv, wavelength_profiles.csv and wavelength.txt.
#pragma once

#include <string>
#include <vector>

#include "vibrobed/core/scene.hpp"

namespace vibrobed::experiment {

struct WavelengthStudyOptions {
  Scene base;                ///< the scene (aperiodic W = 100 d0 box), seed and overrides applied
  std::string scene_file;    ///< named in the report
  double duration_s = 10.0;  ///< h(x) accumulation after settling [s]
  std::vector<double> frequencies_hz{5, 7.5, 10, 15, 20};  ///< at the scene's Gamma and N
  std::vector<double> gammas{2.5, 3.6, 5};                 ///< at the scene's f and N
  std::vector<int> counts{300, 600, 900};                  ///< at the scene's f and Gamma
  double settle_s = 1.0;
  double bin_d0 = 1.0;
  double sample_dt_s = 1e-3;  ///< time-averaged h(x): one snapshot every sample_dt_s
  int strobe_phases = 8;
  int jobs = 0;
  std::string out;
};

/// Runs the sweeps (each distinct (f, Gamma, N) once) and writes the files into opt.out.
/// Returns 0, or 3 when some run failed (listed in the report). Throws std::invalid_argument
/// for bad options.
int wavelength_study(const WavelengthStudyOptions& opt);

}  // namespace vibrobed::experiment

// `vibrobed analyze`: options, then experiment::analyze_ensemble().
#include <memory>

#include "commands.hpp"
#include "option_checks.hpp"
#include "vibrobed/experiment/analyze.hpp"

namespace vibrobed::cli {

void register_analyze(CLI::App& app) {
  auto opt = std::make_shared<experiment::AnalyzeOptions>();
  CLI::App* cmd = app.add_subcommand(
      "analyze",
      "MSD, diffusion coefficients (per intruder type, per intruder id and per vibration "
      "protocol segment), power law, stability and bottom height from intruder bags");
  cmd->add_option("bags", opt->inputs,
                  "Trial files (.bag, .h5: H5MD) or folders (searched recursively for them)")
      ->required();
  cmd->add_option("--out", opt->out,
                  "Output folder for the CSV files (msd, diffusion, fit, stability; "
                  "{msd,diffusion}_by_{id,segment}) and report.txt (replaced as a whole)")
      ->required()
      ->check(kNonEmptyPath);
  cmd->add_option("--fit-start", opt->fit_start_s, "Start of the D fit window, s since insertion")
      ->capture_default_str();
  cmd->add_option("--fit-end", opt->fit_end_s, "End of the D fit window, s since insertion")
      ->capture_default_str();
  cmd->add_option("--frequency", opt->frequency_hz,
                  "f of the stability constraint, Hz (default: the bags' run_info scene, else 10)");
  cmd->add_option(
      "--wavelength", opt->wavelength_m,
      "lambda of the stability constraint, m (default: the container width W from run_info, the "
      "fundamental mode of the periodic box; else 30 d0)");
  cmd->add_option("--bootstrap", opt->bootstrap,
                  "Bootstrap resamples for D's standard error (0: none)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--seed", opt->seed, "Seed of the bootstrap")->capture_default_str();
  cmd->add_option("--min-trials", opt->min_trials,
                  "Types with fewer trials are left out of the power-law fit")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--law-min-diameter", opt->law_min_diameter,
                  "Only types with d/d0 >= this enter the power-law fit (sensitivity checks)")
      ->capture_default_str();
  cmd->add_option(
         "--height-start", opt->height_start_s,
         "Bottom height averaged over t >= this many s since insertion (0: the whole life)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--strict", opt->strict,
                "Fail (exit 1) when any file fails its manifest checksum or the structural check, "
                "or cannot be read (default: skip it and list it in the report)");
  cmd->callback([opt]() { experiment::analyze_ensemble(*opt); });
}

}  // namespace vibrobed::cli

// `vibrobed wavelength`: options, then experiment::wavelength_study().
#include <fmt/core.h>

#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "commands.hpp"
#include "option_checks.hpp"
#include "parse.hpp"
#include "vibrobed/experiment/wavelength_study.hpp"
#include "vibrobed/io/scene_loader.hpp"

namespace vibrobed::cli {

namespace {
constexpr double kMaxBins = 1e6;     // histogram bins across the box
constexpr double kMaxSamples = 1e8;  // h(x) snapshots per run
constexpr int kMaxStrobePhases = 1000;
}  // namespace

void register_wavelength(CLI::App& app) {
  struct Options {
    std::string scene = "config/wavelength.yaml";
    double duration_s = 10.0;
    std::string frequencies = "5,7.5,10,15,20";
    std::string gammas = "2.5,3.6,5";
    std::string counts = "300,600,900";
    double settle_s = 1.0;
    double bin_d0 = 1.0;
    double sample_dt_s = 1e-3;
    int strobe_phases = 8;
    int jobs = 0;
    std::string seed;  // empty: the scene's
    std::string out;
    std::vector<std::string> sets;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand(
      "wavelength",
      "Pattern wavelength against f, Gamma and N (the paper's accuracy tests, Eq. 7)");
  cmd->add_option("--scene", opt->scene, "Scene (aperiodic W = 100 d0 box)")->capture_default_str();
  cmd->add_option("--duration", opt->duration_s, "Seconds of h(x) accumulation after settling")
      ->capture_default_str()
      ->check(kFinitePositive);
  cmd->add_option("--frequencies", opt->frequencies, "f sweep at the scene's Gamma and N, Hz")
      ->capture_default_str();
  cmd->add_option("--gammas", opt->gammas, "Gamma sweep at the scene's f and N")
      ->capture_default_str();
  cmd->add_option("--counts", opt->counts, "N sweep at the scene's f and Gamma")
      ->capture_default_str();
  cmd->add_option("--settle", opt->settle_s,
                  "Seconds skipped first (incl. the first landing of the lattice)")
      ->capture_default_str()
      ->check(kFiniteNonNegative);
  cmd->add_option("--bin-d0", opt->bin_d0, "Histogram bin width in d0")
      ->capture_default_str()
      ->check(kFinitePositive);
  cmd->add_option("--sample-dt", opt->sample_dt_s, "Snapshot interval of the time-averaged h(x), s")
      ->capture_default_str()
      ->check(kFinitePositive);
  cmd->add_option("--strobe-phases", opt->strobe_phases, "Stroboscopic phases per period 2/f")
      ->capture_default_str();
  cmd->add_option("--jobs", opt->jobs, "Parallel runs (0: all cores)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  CLI::Option* seed_opt =
      cmd->add_option("--seed", opt->seed, "Seed of the initial velocities (default: the scene's)");
  cmd->add_option("--set", opt->sets, "Override a scene key (repeatable)");
  cmd->add_option("--out", opt->out, "Output folder")->required()->check(kNonEmptyPath);
  cmd->callback([opt, seed_opt]() {
    experiment::WavelengthStudyOptions w;
    w.base = load_scene_file(opt->scene);
    if (seed_opt->count() > 0) w.base.seed = parse_seed(opt->seed, "--seed");
    apply_overrides(w.base, opt->sets);
    // Bounds that keep the histograms and schedules allocatable (1e-300 would ask for 1e300).
    const double bins = w.base.width_m() / (opt->bin_d0 * w.base.granule_diameter_m);
    if (!(bins <= kMaxBins))
      throw std::invalid_argument(fmt::format(
          "--bin-d0 {:.3g}: {:.3g} bins across W = {:.4g} d0; at most {:.0f} (--bin-d0 >= {:.3g})",
          opt->bin_d0, bins, w.base.width_m() / w.base.granule_diameter_m, kMaxBins,
          w.base.width_m() / w.base.granule_diameter_m / kMaxBins));
    if (!(opt->duration_s / opt->sample_dt_s <= kMaxSamples))
      throw std::invalid_argument(fmt::format(
          "--sample-dt {:.3g}: {:.3g} snapshots per run; at most {:.0f} (--sample-dt >= {:.3g} s)",
          opt->sample_dt_s, opt->duration_s / opt->sample_dt_s, kMaxSamples,
          opt->duration_s / kMaxSamples));
    if (opt->strobe_phases < 1 || opt->strobe_phases > kMaxStrobePhases)
      throw std::invalid_argument(
          fmt::format("--strobe-phases {}: need 1..{}", opt->strobe_phases, kMaxStrobePhases));
    w.scene_file = opt->scene;
    w.duration_s = opt->duration_s;
    w.frequencies_hz = parse_list(opt->frequencies, "frequencies");
    w.gammas = parse_list(opt->gammas, "gammas");
    w.counts.clear();
    for (double n : parse_list(opt->counts, "counts")) {
      if (n != std::floor(n) || n > 1e9)
        throw std::invalid_argument(fmt::format("--counts: '{:g}' is not an integer", n));
      w.counts.push_back(static_cast<int>(n));
    }
    w.settle_s = opt->settle_s;
    w.bin_d0 = opt->bin_d0;
    w.sample_dt_s = opt->sample_dt_s;
    w.strobe_phases = opt->strobe_phases;
    w.jobs = opt->jobs;
    w.out = opt->out;
    if (const int rc = experiment::wavelength_study(w)) throw CLI::RuntimeError(rc);
  });
}

}  // namespace vibrobed::cli

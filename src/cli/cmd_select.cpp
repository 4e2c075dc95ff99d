// `vibrobed select`: options, then experiment::selectivity_study() (two intruder types in one
// bed per vibration setting: which setting holds one and frees the other).
#include <fmt/core.h>

#include <cmath>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "commands.hpp"
#include "option_checks.hpp"
#include "parse.hpp"
#include "vibrobed/experiment/selectivity_study.hpp"
#include "vibrobed/io/scene_loader.hpp"

namespace vibrobed::cli {

namespace {

// "15x8" -> d/d0 = 15, m/m0 = 8.
experiment::IntruderType parse_type(const std::string& text) {
  const auto x = text.find('x');
  const double d = x == std::string::npos ? std::nan("") : strict_double(text.substr(0, x));
  const double m = x == std::string::npos ? std::nan("") : strict_double(text.substr(x + 1));
  if (!(std::isfinite(d) && std::isfinite(m) && d > 0 && m > 0))
    throw std::invalid_argument(
        fmt::format("--pairs: '{}' is not a type DxM (d/d0 x m/m0, both > 0, e.g. 15x8)", text));
  return {d, m};
}

}  // namespace

void register_select(CLI::App& app) {
  struct Options {
    std::string scene = "config/selectivity.yaml";
    std::string pairs = "15x8/3x1";
    std::string frequencies = "6,10,15,20";
    std::string gammas = "3.6";
    std::string horizontal = "0";
    double horizontal_frequency_hz = 0.0;
    std::string wavelengths = "30";
    int trials = 20;
    std::uint64_t seed = 1;
    double duration_s = -1.0;
    double hold_start_s = 0.2;
    bool solo = false;
    int jobs = 0;
    std::string out;
    std::vector<std::string> sets;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand(
      "select",
      "Selectivity: per vibration setting, how often intruder A is held within +-lambda/4 of its "
      "trough while B is free, with both in one bed (docs/manipulation.md)");
  cmd->add_option("--scene", opt->scene,
                  "Base scene; its first two intruders' x, insertion time and height are kept")
      ->capture_default_str();
  cmd->add_option("--pairs", opt->pairs,
                  "Pairs A/B of types DxM (d/d0 x m/m0), comma-separated, e.g. 15x8/3x1,23x8/7x1")
      ->capture_default_str();
  cmd->add_option("--frequencies", opt->frequencies,
                  "f values, Hz (grid with --gammas, --horizontal)")
      ->capture_default_str();
  cmd->add_option("--gammas", opt->gammas, "Gamma values")->capture_default_str();
  cmd->add_option("--horizontal", opt->horizontal,
                  "Horizontal shaking amplitudes A_x, in d0 (0: none)")
      ->capture_default_str();
  cmd->add_option("--horizontal-frequency", opt->horizontal_frequency_hz,
                  "f_x of the horizontal shaking, Hz (0: the setting's f)")
      ->capture_default_str()
      ->check(kFiniteNonNegative);
  cmd->add_option("--wavelengths", opt->wavelengths,
                  "lambda of the +-lambda/4 criterion, in d0: one value, or one per frequency")
      ->capture_default_str();
  cmd->add_option("--trials", opt->trials, "Trials per setting and pair")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--seed", opt->seed, "Master seed (each trial's seed: master, pair, index)")
      ->capture_default_str();
  cmd->add_option("--duration", opt->duration_s,
                  "Simulated seconds per run (default: the scene's run.duration_s)")
      ->check(kFinitePositive);
  cmd->add_option("--hold-start", opt->hold_start_s,
                  "The hold starts this long after each insertion and lasts to the end, s")
      ->capture_default_str()
      ->check(kFiniteNonNegative);
  cmd->add_flag("--solo", opt->solo,
                "Also run A alone and B alone in the same bed (the inference from separate runs)");
  cmd->add_option("--jobs", opt->jobs, "Parallel runs (0: all cores)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--set", opt->sets, "Override a scene key (repeatable)");
  cmd->add_option("--out", opt->out, "Output folder (selectivity.csv, trials.csv, report.txt)")
      ->required()
      ->check(kNonEmptyPath);
  cmd->callback([opt]() {
    experiment::SelectivityOptions s;
    s.base = load_scene_file(opt->scene);
    apply_overrides(s.base, opt->sets);
    s.scene_file = opt->scene;
    std::stringstream ps(opt->pairs);
    for (std::string item; std::getline(ps, item, ',');) {
      const auto slash = item.find('/');
      if (slash == std::string::npos)
        throw std::invalid_argument(
            fmt::format("--pairs: '{}' is not a pair A/B of types DxM (e.g. 15x8/3x1)", item));
      s.pairs.emplace_back(parse_type(item.substr(0, slash)), parse_type(item.substr(slash + 1)));
    }
    const std::vector<double> fs = parse_list(opt->frequencies, "frequencies");
    const std::vector<double> gs = parse_list(opt->gammas, "gammas");
    std::vector<double> hs;  // 0 allowed (no shaking): parse_list takes positive numbers only
    std::stringstream hstream(opt->horizontal);
    for (std::string item; std::getline(hstream, item, ',');) {
      const double h = strict_double(item);
      if (!(std::isfinite(h) && h >= 0))
        throw std::invalid_argument(fmt::format(
            "--horizontal: '{}' is not a finite number >= 0 (A_x in d0, e.g. 0,1,2)", item));
      hs.push_back(h);
    }
    if (hs.empty()) throw std::invalid_argument("--horizontal: empty list (0: no shaking)");
    const std::vector<double> ls = parse_list(opt->wavelengths, "wavelengths");
    if (ls.size() != 1 && ls.size() != fs.size())
      throw std::invalid_argument(fmt::format(
          "--wavelengths: {} values for {} frequencies; give one value or one per frequency",
          ls.size(), fs.size()));
    const double d0 = s.base.granule_diameter_m;
    for (std::size_t i = 0; i < fs.size(); ++i)
      for (double g : gs)
        for (double h : hs) {
          experiment::SelectivitySetting st;
          st.frequency_hz = fs[i];
          st.gamma = g;
          st.horizontal_amplitude_m = h * d0;
          st.horizontal_frequency_hz =
              opt->horizontal_frequency_hz > 0 ? opt->horizontal_frequency_hz : fs[i];
          st.wavelength_m = (ls.size() == 1 ? ls[0] : ls[i]) * d0;
          s.settings.push_back(st);
        }
    s.trials = opt->trials;
    s.master_seed = opt->seed;
    s.duration_s = opt->duration_s;
    s.hold_start_s = opt->hold_start_s;
    s.solo = opt->solo;
    s.jobs = opt->jobs;
    s.out = opt->out;
    s.command_line = command_line();
    if (const int rc = experiment::selectivity_study(s)) throw CLI::RuntimeError(rc);
  });
}

}  // namespace vibrobed::cli

// `vibrobed select` (selectivity_study.hpp): two intruder types in one bed, per vibration
// setting; immobilized = held within +-lambda/4 of its trough over the hold window.
#include "vibrobed/experiment/selectivity_study.hpp"

#include <fmt/core.h>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include "vibrobed/analysis/msd.hpp"
#include "vibrobed/experiment/atomic_output.hpp"
#include "vibrobed/experiment/interrupt.hpp"
#include "vibrobed/experiment/parallel.hpp"
#include "vibrobed/experiment/seed.hpp"
#include "vibrobed/io/scene_loader.hpp"

namespace vibrobed::experiment {

namespace fs = std::filesystem;
namespace an = vibrobed::analysis;

namespace {

// Which intruders a run holds: both (the measurement) or one alone (the inference).
enum class Mode { Pair, AAlone, BAlone };
const char* mode_name(Mode m) {
  return m == Mode::Pair ? "pair" : m == Mode::AAlone ? "A_alone" : "B_alone";
}

struct Run {
  std::size_t setting = 0, pair = 0;
  int trial = 0;
  Mode mode = Mode::Pair;
};

// The outcome of one intruder in one run.
struct Outcome {
  bool ok = false;
  an::Excursion ex;
  double inserted_at_s = 0.0;
};

struct RunResult {
  bool failed = false;
  std::string error;
  std::uint64_t seed = 0;
  Outcome a, b;  // b unused in A_alone, a unused in B_alone
};

std::string type_text(const IntruderType& t) {
  return fmt::format("d{:g}_m{:g}", t.diameter_ratio, t.mass_ratio);
}

IntruderSpec place(const Scene& base, std::size_t k, const IntruderType& t) {
  IntruderSpec in = k < base.intruders.size() ? base.intruders[k] : IntruderSpec{};
  if (k >= base.intruders.size() && !base.intruders.empty())
    in.insert_time_s = base.intruders.front().insert_time_s;
  if (!in.x_d0) in.x_d0 = base.width_d0 * (k == 0 ? 0.25 : 0.75);
  in.diameter_ratio = t.diameter_ratio;
  in.mass_ratio = t.mass_ratio;
  return in;
}

Scene run_scene(const SelectivityOptions& opt, const Run& r, std::uint64_t seed) {
  Scene s = opt.base;
  const SelectivitySetting& st = opt.settings[r.setting];
  s.frequency_hz = st.frequency_hz;
  s.gamma = st.gamma;
  s.horizontal_amplitude_m = st.horizontal_amplitude_m;
  s.horizontal_frequency_hz = st.horizontal_amplitude_m > 0 ? st.horizontal_frequency_hz : 0.0;
  const auto& [A, B] = opt.pairs[r.pair];
  s.intruders.clear();
  if (r.mode != Mode::BAlone) s.intruders.push_back(place(opt.base, 0, A));
  if (r.mode != Mode::AAlone) s.intruders.push_back(place(opt.base, 1, B));
  s.seed = seed;
  return s;
}

// One seed per (pair, trial): the same initial bed for every setting and mode.
std::uint64_t run_seed(std::uint64_t master, const std::pair<IntruderType, IntruderType>& p,
                       int trial) {
  const std::uint64_t stream =
      splitmix64(trial_seed(0, p.first.diameter_ratio, p.first.mass_ratio, 0) ^
                 (trial_seed(1, p.second.diameter_ratio, p.second.mass_ratio, 0) << 1));
  return stream_seed(master, stream, trial);
}

double duration_of(const SelectivityOptions& opt) {
  return opt.duration_s > 0 ? opt.duration_s : opt.base.duration_s;
}

RunResult simulate(const SelectivityOptions& opt, const Run& r) {
  RunResult res;
  res.seed = run_seed(opt.master_seed, opt.pairs[r.pair], r.trial);
  const Scene scene = run_scene(opt, r, res.seed);
  const double duration = duration_of(opt);
  const SelectivitySetting& st = opt.settings[r.setting];
  EnsembleSpec spec;
  spec.base = scene;
  spec.duration_s = duration;
  TrialSpec t;
  t.type = {scene.intruders.front().diameter_ratio, scene.intruders.front().mass_ratio};
  t.index = r.trial;
  t.seed = res.seed;
  try {
    const TrialRecord rec = run_intruder_trial(spec, t);
    // Per id: times since its own insertion, unwrapped x.
    std::map<int, an::Trajectory> traj;
    std::map<int, double> inserted;
    for (const IntruderFrame& f : rec.frames)
      for (const IntruderSample& s : f.intruders) {
        traj[s.id].push_back({s.t_s - s.inserted_at_s, s.x_unwrapped_m});
        inserted[s.id] = s.inserted_at_s;
      }
    const int n = static_cast<int>(scene.intruders.size());
    const double ref = 2.0 / st.frequency_hz;
    for (int id = 0; id < n; ++id) {
      if (!traj.count(id)) throw CollapseError(fmt::format("intruder {} never inserted", id));
      // One hold window for every trial, from the scene's insertion time: an intruder inserted
      // late (its spot was taken) whose samples do not cover it is not counted, as in analyze.
      const double t0 = scene.intruders[static_cast<std::size_t>(id)].insert_time_s;
      const double end = duration - t0;
      const an::HoldWindow w{opt.hold_start_s, end, std::min(ref, end - opt.hold_start_s)};
      Outcome o;
      try {
        o = {true, an::hold_excursion(traj[id], w), inserted[id]};
      } catch (const std::invalid_argument&) {
        throw CollapseError(fmt::format(
            "intruder {} inserted at {:.3f} s, {:.3f} s late (its spot was taken): its samples do "
            "not cover the hold window [{:g}, {:g}] s since insertion; not counted",
            id, inserted[id], inserted[id] - t0, w.start_s, w.end_s));
      }
      const bool is_a = r.mode == Mode::Pair ? id == 0 : r.mode == Mode::AAlone;
      (is_a ? res.a : res.b) = o;
    }
  } catch (const Interrupted&) {
    throw;
  } catch (const std::exception& e) {
    res.failed = true;
    res.error = e.what();
  }
  return res;
}

void check_options(const SelectivityOptions& opt) {
  if (opt.pairs.empty()) throw std::invalid_argument("select: --pairs: no pair given");
  if (opt.settings.empty()) throw std::invalid_argument("select: no vibration setting given");
  if (opt.trials < 1) throw std::invalid_argument("select: --trials must be >= 1");
  const double duration = duration_of(opt);
  // The later of the two insertion times (place() fills in what the scene leaves out).
  const double t0 =
      std::max(place(opt.base, 0, {}).insert_time_s, place(opt.base, 1, {}).insert_time_s);
  if (!(opt.hold_start_s >= 0 && t0 + opt.hold_start_s < duration))
    throw std::invalid_argument(fmt::format(
        "select: --hold-start {:g} s: the hold must start before the end of the run (insertion "
        "at {:g} s, duration {:g} s)",
        opt.hold_start_s, t0, duration));
  // Every run's scene is a valid scene (SceneError names the key).
  for (std::size_t s = 0; s < opt.settings.size(); ++s) {
    if (!(opt.settings[s].wavelength_m > 0 && std::isfinite(opt.settings[s].wavelength_m)))
      throw std::invalid_argument("select: every wavelength must be a finite number > 0");
    for (std::size_t p = 0; p < opt.pairs.size(); ++p) {
      Scene sc = run_scene(opt, {s, p, 0, Mode::Pair}, 1);
      sc.duration_s = duration;
      validate(sc);
    }
  }
}

}  // namespace

int selectivity_study(const SelectivityOptions& opt) {
  if (opt.out.empty()) throw std::invalid_argument("select: --out: empty folder name");
  check_options(opt);
  std::vector<Run> runs;
  for (std::size_t s = 0; s < opt.settings.size(); ++s)
    for (std::size_t p = 0; p < opt.pairs.size(); ++p)
      for (int k = 0; k < opt.trials; ++k) {
        runs.push_back({s, p, k, Mode::Pair});
        if (opt.solo) {
          runs.push_back({s, p, k, Mode::AAlone});
          runs.push_back({s, p, k, Mode::BAlone});
        }
      }
  const int jobs = resolve_jobs(opt.jobs);
  fmt::print(stderr, "select: {} runs ({} settings x {} pairs x {} trials{}), {} jobs -> {}\n",
             runs.size(), opt.settings.size(), opt.pairs.size(), opt.trials,
             opt.solo ? " x 3 (pair, A alone, B alone)" : "", jobs, opt.out);
  std::vector<RunResult> results(runs.size());
  Progress progress(runs.size(), "runs");
  for_each_parallel(runs.size(), jobs, [&](std::size_t i) {
    results[i] = simulate(opt, runs[i]);
    progress.tick(results[i].failed);
  });
  progress.finish();

  const double d0 = opt.base.granule_diameter_m;
  // Tallies per (setting, pair, mode).
  struct Tally {
    std::vector<an::Excursion> a, b;
    int both = 0, a_only = 0, b_only = 0, neither = 0, failed = 0;
  };
  std::map<std::tuple<std::size_t, std::size_t, int>, Tally> tally;
  std::vector<std::string> failures;
  std::string trials_csv =
      "# vibrobed select trials csv v1\n"
      "# one row per intruder per run; held = max_excursion_m <= lambda_m / 4 over the hold "
      "[hold_start_s, end of run] since its insertion; x_ref_m = mean unwrapped x over the "
      "first 2/f of the hold\n"
      "setting,frequency_hz,gamma,horizontal_amplitude_m,horizontal_frequency_hz,lambda_m,pair,"
      "mode,trial,seed,role,diameter_ratio,mass_ratio,inserted_at_s,x_ref_m,max_excursion_m,"
      "net_displacement_m,held\n";
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const Run& r = runs[i];
    const RunResult& res = results[i];
    const SelectivitySetting& st = opt.settings[r.setting];
    const auto& [A, B] = opt.pairs[r.pair];
    Tally& t = tally[{r.setting, r.pair, static_cast<int>(r.mode)}];
    if (res.failed) {
      ++t.failed;
      failures.push_back(
          fmt::format("setting {} (f = {:g} Hz, Gamma = {:g}, A_x = {:g} m), pair "
                      "{}/{}, {}, trial {}, seed {}: {}",
                      r.setting, st.frequency_hz, st.gamma, st.horizontal_amplitude_m, type_text(A),
                      type_text(B), mode_name(r.mode), r.trial, res.seed, res.error));
      continue;
    }
    const double h = 0.25 * st.wavelength_m;
    const bool ha = res.a.ok && res.a.ex.max_excursion_m <= h;
    const bool hb = res.b.ok && res.b.ex.max_excursion_m <= h;
    if (res.a.ok) t.a.push_back(res.a.ex);
    if (res.b.ok) t.b.push_back(res.b.ex);
    if (r.mode == Mode::Pair) (ha && hb ? t.both : ha ? t.a_only : hb ? t.b_only : t.neither)++;
    for (int role = 0; role < 2; ++role) {
      const Outcome& o = role == 0 ? res.a : res.b;
      if (!o.ok) continue;
      const IntruderType& ty = role == 0 ? A : B;
      trials_csv += fmt::format(
          "{},{:g},{:g},{:g},{:g},{:.6g},{},{},{},{},{},{:g},{:g},{:.6g},{:.8g},{:.8g},{:.8g},{}\n",
          r.setting, st.frequency_hz, st.gamma, st.horizontal_amplitude_m,
          st.horizontal_frequency_hz, st.wavelength_m, type_text(A) + "/" + type_text(B),
          mode_name(r.mode), r.trial, res.seed, role == 0 ? "A" : "B", ty.diameter_ratio,
          ty.mass_ratio, o.inserted_at_s, o.ex.x_ref_m, o.ex.max_excursion_m,
          o.ex.net_displacement_m, o.ex.max_excursion_m <= h ? 1 : 0);
    }
  }

  std::string csv =
      "# vibrobed selectivity csv v1\n"
      "# per setting and pair: fraction of trials in which A (B) is immobilized (held within "
      "+-lambda/4 of its trough over the hold), Wilson 95 % intervals; pair runs: both in one "
      "bed, with the joint counts; solo: each alone in the same bed (inferred joint = "
      "P_A (1 - P_B)); select_a = P(A held and B free), select_b = P(B held and A free)\n"
      "setting,frequency_hz,gamma,horizontal_amplitude_m,horizontal_frequency_hz,lambda_m,pair,"
      "mode,trials,failed,held_a,p_a,p_a_lo95,p_a_hi95,held_b,p_b,p_b_lo95,p_b_hi95,both,a_only,"
      "b_only,neither,select_a,select_a_lo95,select_a_hi95,select_b,select_b_lo95,"
      "select_b_hi95,median_excursion_a_m,median_excursion_b_m\n";
  std::string rep = "vibrobed select report\n";
  rep += fmt::format(
      "scene: {} (W = {:g} d0, N = {}, periodic_x = {}), duration {:g} s, hold: "
      "from {:g} s after each insertion to the end, held = within +-lambda/4 of "
      "the trough (mean x over the first 2/f of the hold)\n",
      opt.scene_file, opt.base.width_d0, opt.base.num_granules,
      opt.base.periodic_x ? "true" : "false", duration_of(opt), opt.hold_start_s);
  rep += fmt::format("trials per setting and pair: {}, master seed {}; command: {}\n\n", opt.trials,
                     opt.master_seed, opt.command_line);
  // Best setting per pair and direction (same bed), by the lower end of the interval.
  struct Best {
    double lo = -1, p = 0;
    std::size_t setting = 0;
  };
  std::map<std::size_t, std::pair<Best, Best>> best;
  for (const auto& [key, t] : tally) {
    const auto [s, p, m] = key;
    const SelectivitySetting& st = opt.settings[s];
    const auto& [A, B] = opt.pairs[p];
    const double h = 0.25 * st.wavelength_m;
    const an::ImmobileFraction fa = an::immobile_fraction(t.a, h),
                               fb = an::immobile_fraction(t.b, h);
    const Mode mode = static_cast<Mode>(m);
    if (mode == Mode::BAlone) continue;  // reported with A alone
    const char* mname = mode == Mode::Pair ? "pair" : "solo";
    an::ImmobileFraction fbb = fb;
    int failed = t.failed;
    if (mode == Mode::AAlone) {
      const Tally& tb = tally[{s, p, static_cast<int>(Mode::BAlone)}];
      fbb = an::immobile_fraction(tb.b, h);
      failed += tb.failed;
    }
    const int n = mode == Mode::Pair ? fa.trials : std::min(fa.trials, fbb.trials);
    double sa, sb;
    std::pair<double, double> ia{0, 1}, ib{0, 1};
    if (mode == Mode::Pair) {
      sa = n ? double(t.a_only) / n : NAN;
      sb = n ? double(t.b_only) / n : NAN;
      ia = an::wilson_interval(t.a_only, n);
      ib = an::wilson_interval(t.b_only, n);
    } else {
      sa = fa.fraction * (1 - fbb.fraction);
      sb = fbb.fraction * (1 - fa.fraction);
      ia = {NAN, NAN};
      ib = {NAN, NAN};
    }
    csv += fmt::format(
        "{},{:g},{:g},{:g},{:g},{:.6g},{},{},{},{},{},{:.4g},{:.4g},{:.4g},{},{:.4g},{:.4g},{:.4g},"
        "{},{},{},{},{:.4g},{:.4g},{:.4g},{:.4g},{:.4g},{:.4g},{:.6g},{:.6g}\n",
        s, st.frequency_hz, st.gamma, st.horizontal_amplitude_m, st.horizontal_frequency_hz,
        st.wavelength_m, type_text(A) + "/" + type_text(B), mname, n, failed, fa.immobilized,
        fa.fraction, fa.lo95, fa.hi95, fbb.immobilized, fbb.fraction, fbb.lo95, fbb.hi95,
        mode == Mode::Pair ? t.both : -1, mode == Mode::Pair ? t.a_only : -1,
        mode == Mode::Pair ? t.b_only : -1, mode == Mode::Pair ? t.neither : -1, sa, ia.first,
        ia.second, sb, ib.first, ib.second, fa.median_excursion_m, fbb.median_excursion_m);
    if (mode == Mode::Pair) {
      auto& [ba, bb] = best[p];
      if (ia.first > ba.lo) ba = {ia.first, sa, s};
      if (ib.first > bb.lo) bb = {ib.first, sb, s};
    }
  }
  rep += fmt::format("{:>3} {:>6} {:>5} {:>8} {:>7} {:>15} {:>5} {:>6} {:>13} {:>13} {:>9} {:>9}\n",
                     "set", "f[Hz]", "Gamma", "A_x[d0]", "lam[d0]", "pair A/B", "mode", "trials",
                     "P(A held)", "P(B held)", "A-only", "B-only");
  for (const auto& [key, t] : tally) {
    const auto [s, p, m] = key;
    if (static_cast<Mode>(m) == Mode::BAlone) continue;
    const SelectivitySetting& st = opt.settings[s];
    const auto& [A, B] = opt.pairs[p];
    const double h = 0.25 * st.wavelength_m;
    const an::ImmobileFraction fa = an::immobile_fraction(t.a, h);
    const an::ImmobileFraction fb =
        static_cast<Mode>(m) == Mode::Pair
            ? an::immobile_fraction(t.b, h)
            : an::immobile_fraction(tally[{s, p, static_cast<int>(Mode::BAlone)}].b, h);
    const bool pair = static_cast<Mode>(m) == Mode::Pair;
    const int n = fa.trials;
    rep += fmt::format(
        "{:>3} {:>6g} {:>5g} {:>8.3g} {:>7.3g} {:>15} {:>5} {:>6} {:>5.2f} [{:.2f},{:.2f}] "
        "{:>5.2f} [{:.2f},{:.2f}] {:>9} {:>9}\n",
        s, st.frequency_hz, st.gamma, st.horizontal_amplitude_m / d0, st.wavelength_m / d0,
        type_text(A) + "/" + type_text(B), pair ? "pair" : "solo", n, fa.fraction, fa.lo95, fa.hi95,
        fb.fraction, fb.lo95, fb.hi95,
        pair ? fmt::format("{:.2f}", n ? double(t.a_only) / n : NAN)
             : fmt::format("~{:.2f}", fa.fraction * (1 - fb.fraction)),
        pair ? fmt::format("{:.2f}", n ? double(t.b_only) / n : NAN)
             : fmt::format("~{:.2f}", fb.fraction * (1 - fa.fraction)));
  }
  rep +=
      "\n(A-only: A held and B free in the same bed; solo rows: ~ the product inferred from "
      "separate runs)\n\nBest setting per pair (same bed; by the lower end of the 95 % "
      "interval):\n";
  for (const auto& [p, bb] : best) {
    const auto& [A, B] = opt.pairs[p];
    for (int dir = 0; dir < 2; ++dir) {
      const Best& b = dir == 0 ? bb.first : bb.second;
      const SelectivitySetting& st = opt.settings[b.setting];
      rep += fmt::format(
          "  hold {} and free {}: f = {:g} Hz, Gamma = {:g}, A_x = {:.3g} d0: P = {:.2f} "
          "(95 % lower bound {:.2f})\n",
          type_text(dir == 0 ? A : B), type_text(dir == 0 ? B : A), st.frequency_hz, st.gamma,
          st.horizontal_amplitude_m / d0, b.p, b.lo);
    }
  }
  if (!failures.empty()) {
    rep += fmt::format("\nFAILED {} run(s) (counted in 'failed', not in the fractions):\n",
                       failures.size());
    for (const std::string& f : failures) rep += "  " + f + "\n";
  }
  rep += fmt::format("\nfiles: {}/{{selectivity.csv, trials.csv, report.txt}}\n", opt.out);

  const fs::path staged = make_temp_sibling(opt.out);
  try {
    auto write = [&](const char* name, const std::string& text) {
      std::ofstream os(staged / name);
      os << text;
      os.close();
      if (!os)
        throw std::runtime_error(
            fmt::format("cannot write '{}' (disk full?)", (staged / name).string()));
    };
    write("selectivity.csv", csv);
    write("trials.csv", trials_csv);
    write("report.txt", rep);
    publish_folder(staged, opt.out, {"selectivity.csv", "trials.csv", "report.txt"}, "report.txt");
  } catch (...) {
    std::error_code ec;
    fs::remove_all(staged, ec);
    throw;
  }
  fmt::print("{}", rep);
  return failures.empty() ? 0 : 3;
}

}  // namespace vibrobed::experiment

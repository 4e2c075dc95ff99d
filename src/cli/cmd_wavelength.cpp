// `vibrobed wavelength`: the paper's accuracy tests. Pattern wavelength lambda from the
// autocorrelation (Eq. 7) of the granules' horizontal distribution h(x), swept over f, Gamma and
// N in the aperiodic W = 100 d0 container, with h(x) accumulated two ways:
//   - time-averaged: one snapshot every --sample-dt of simulated time (the paper's "integrating
//     granule positions over 10 s");
//   - stroboscopic: the bed responds at f/2 (Eq. 1), so a plain time average of a standing
//     wave cancels its fundamental and can leave lambda/2. One snapshot per pattern period 2/f
//     at a fixed phase; --strobe-phases phases spread over the period are accumulated
//     separately and the phase with the most significant autocorrelation peak is reported.
// Each point is compared with the reference dispersion relation (analysis::reference_wavelength_m)
// at the layer depth H = N d0^2 / W and with the deep-water gravity wave at f/2.
#include <fmt/core.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "commands.hpp"
#include "run_summary.hpp"
#include "vibrobed/analysis/csv.hpp"
#include "vibrobed/analysis/stats.hpp"
#include "vibrobed/analysis/wavelength.hpp"
#include "vibrobed/core/engine.hpp"
#include "vibrobed/io/scene_loader.hpp"

namespace fs = std::filesystem;

namespace vibrobed::cli {

namespace {

namespace an = vibrobed::analysis;

struct WavelengthOptions {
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
  long long seed = -1;
  std::string out;
  std::vector<std::string> sets;
};

/// One simulation: a distinct (f, Gamma, N).
struct RunPoint {
  double f_hz = 0.0, gamma = 0.0;
  int N = 0;
};

struct RunResult {
  bool ok = false;
  std::string error;
  double wall_s = 0.0;
  std::uint64_t events = 0;
  std::vector<double> time_avg_density;
  std::vector<double> strobe_density;  // of the reported phase
  an::WavelengthEstimate time_avg;
  an::WavelengthEstimate strobe;  // the reported phase's estimate
  int strobe_phase = -1;          // reported phase index (of strobe_phases)
  int strobe_snapshots = 0;       // per phase
  int time_avg_snapshots = 0;
  std::vector<double> strobe_phase_lambda_m;  // per phase, NaN when not significant
};

/// One row of a sweep (the same run may serve several sweeps).
struct SweepRow {
  std::string sweep;
  std::size_t run = 0;
};

RunResult run_point(const Scene& base, const RunPoint& p, const WavelengthOptions& opt) {
  RunResult res;
  const auto t0 = std::chrono::steady_clock::now();
  Scene scene = base;
  scene.frequency_hz = p.f_hz;
  scene.gamma = p.gamma;
  scene.num_granules = p.N;
  scene.intruder.enabled = false;
  try {
    validate(scene);
    Engine engine(scene);
    const double W = engine.width_m();
    const double bin = opt.bin_d0 * scene.granule_diameter_m;
    an::HorizontalHistogram time_avg(W, bin);
    const int K = opt.strobe_phases;
    std::vector<an::HorizontalHistogram> strobe(static_cast<std::size_t>(K),
                                                an::HorizontalHistogram(W, bin));
    const double t_begin = opt.settle_s, t_end = opt.settle_s + opt.duration_s;
    // Sample instants: (t, -1) time average, (t, k) stroboscopic phase k.
    std::vector<std::pair<double, int>> when;
    const long n_avg = static_cast<long>(std::floor(opt.duration_s / opt.sample_dt_s + 1e-9));
    for (long i = 0; i < n_avg; ++i)
      when.emplace_back(t_begin + static_cast<double>(i) * opt.sample_dt_s, -1);
    const double T = 2.0 / p.f_hz;                             // pattern period
    const double t_first = std::ceil(t_begin / T - 1e-9) * T;  // a floor minimum (cos = 1)
    for (long n = 0;; ++n) {
      bool any = false;
      for (int k = 0; k < K; ++k) {
        const double t = t_first + static_cast<double>(n) * T + T * k / K;
        if (t < t_end - 1e-12) {
          when.emplace_back(t, k);
          any = true;
        }
      }
      if (!any) break;
    }
    std::stable_sort(when.begin(), when.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    std::vector<double> x;
    for (const auto& [t, kind] : when) {
      engine.advance_to(t);
      x.clear();
      for (std::size_t i = 0; i < engine.num_disks(); ++i)
        x.push_back(engine.disk(i).position_m.x());
      if (kind < 0) {
        time_avg.add_snapshot(x);
      } else {
        strobe[static_cast<std::size_t>(kind)].add_snapshot(x);
      }
    }
    res.events = engine.stats().events.total();
    res.time_avg = an::estimate_wavelength(time_avg);
    res.time_avg_density = time_avg.density();
    res.time_avg_snapshots = time_avg.snapshots();
    // The reported stroboscopic phase: the most significant peak (else the highest found one).
    int best = -1;
    bool best_sig = false;
    double best_r = -1e300;
    for (int k = 0; k < K; ++k) {
      const an::WavelengthEstimate e = an::estimate_wavelength(strobe[static_cast<std::size_t>(k)]);
      res.strobe_phase_lambda_m.push_back(e.value_or_nan());
      if (!e.peak_found || !std::isfinite(e.normalized_peak)) continue;
      const bool better =
          (e.significant && !best_sig) || (e.significant == best_sig && e.normalized_peak > best_r);
      if (better) {
        best = k;
        best_sig = e.significant;
        best_r = e.normalized_peak;
      }
    }
    const int shown = best >= 0 ? best : 0;
    res.strobe_phase = best;
    res.strobe = an::estimate_wavelength(strobe[static_cast<std::size_t>(shown)]);
    res.strobe_density = strobe[static_cast<std::size_t>(shown)].density();
    res.strobe_snapshots = strobe[static_cast<std::size_t>(shown)].snapshots();
    res.ok = true;
  } catch (const std::exception& e) {
    res.error = e.what();
  }
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

double median_finite(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double a) { return !std::isfinite(a); }), v.end());
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

void run_wavelength(const WavelengthOptions& opt) {
  if (!(opt.settle_s >= 0.0)) throw std::invalid_argument("--settle: must be >= 0");
  if (!(opt.sample_dt_s > 0.0 && opt.sample_dt_s < opt.duration_s))
    throw std::invalid_argument("--sample-dt: must be > 0 and below --duration");
  if (opt.strobe_phases < 1) throw std::invalid_argument("--strobe-phases: must be >= 1");
  Scene base = load_scene_file(opt.scene);
  if (opt.seed >= 0) base.seed = static_cast<std::uint64_t>(opt.seed);
  apply_overrides(base, opt.sets);
  const std::vector<double> fs_ = parse_list(opt.frequencies, "frequencies");
  const std::vector<double> gs = parse_list(opt.gammas, "gammas");
  const std::vector<double> ns = parse_list(opt.counts, "counts");
  for (double n : ns)
    if (n != std::floor(n))
      throw std::invalid_argument(fmt::format("--counts: '{:g}' is not an integer", n));

  // Sweep points; the same (f, Gamma, N) is simulated once.
  std::vector<RunPoint> runs;
  std::vector<SweepRow> rows;
  std::map<std::tuple<long long, long long, int>, std::size_t> index;
  auto add = [&](const std::string& sweep, double f, double g, int N) {
    const auto key = std::make_tuple(std::llround(f * 1e9), std::llround(g * 1e9), N);
    auto it = index.find(key);
    if (it == index.end()) {
      it = index.emplace(key, runs.size()).first;
      runs.push_back({f, g, N});
    }
    rows.push_back({sweep, it->second});
  };
  for (double f : fs_) add("f", f, base.gamma, base.num_granules);
  for (double g : gs) add("gamma", base.frequency_hz, g, base.num_granules);
  for (double n : ns) add("N", base.frequency_hz, base.gamma, static_cast<int>(n));

  const int jobs =
      opt.jobs > 0 ? opt.jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  fmt::print(stderr,
             "wavelength: {} sweep rows, {} distinct runs of {:g} s (+{:g} s settling) on {} "
             "threads, scene {} "
             "(W = {:g} d0, {})\n",
             rows.size(), runs.size(), opt.duration_s, opt.settle_s, jobs, opt.scene, base.width_d0,
             base.periodic_x ? "periodic" : "aperiodic");
  std::vector<RunResult> results(runs.size());
  std::atomic<int> done{0};
  std::mutex log_mutex;
  const auto t0 = std::chrono::steady_clock::now();
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                              static_cast<std::size_t>(jobs));
    tbb::parallel_for(
        std::size_t{0}, runs.size(),
        [&](std::size_t i) {
          results[i] = run_point(base, runs[i], opt);
          std::lock_guard<std::mutex> lock(log_mutex);
          const RunResult& r = results[i];
          fmt::print(stderr,
                     "wavelength: [{}/{}] f = {:g} Hz, Gamma = {:g}, N = {}: {} ({:.1f} s wall)\n",
                     ++done, runs.size(), runs[i].f_hz, runs[i].gamma, runs[i].N,
                     r.ok ? fmt::format("lambda time-avg {:.2f} d0, strobe {:.2f} d0",
                                        r.time_avg.value_or_nan() / base.granule_diameter_m,
                                        r.strobe.value_or_nan() / base.granule_diameter_m)
                          : "FAILED: " + r.error,
                     r.wall_s);
        },
        tbb::simple_partitioner());
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  const double d0 = base.granule_diameter_m, W = base.width_m();
  std::vector<an::WavelengthRow> out_rows;
  for (const SweepRow& sr : rows) {
    const RunPoint& p = runs[sr.run];
    const RunResult& r = results[sr.run];
    an::WavelengthRow w;
    w.sweep = sr.sweep;
    w.f_hz = p.f_hz;
    w.gamma = p.gamma;
    w.N = p.N;
    // Layer depth: N disks of diameter d0 spread over W in layers one d0 thick (the paper's
    // "6-layer bed" for N = 180, W = 30 d0): H = N d0^2 / W.
    w.layer_depth_m = static_cast<double>(p.N) * d0 * d0 / W;
    w.lambda_time_avg_m = r.ok ? r.time_avg.value_or_nan() : std::nan("");
    w.lambda_strobe_m = r.ok ? r.strobe.value_or_nan() : std::nan("");
    w.lambda_ref_m = an::reference_wavelength_m(p.f_hz, w.layer_depth_m, base.gravity_mps2);
    w.lambda_deep_water_m = an::deep_water_wavelength_m(p.f_hz, base.gravity_mps2);
    out_rows.push_back(w);
  }

  fs::create_directories(opt.out);
  const fs::path out(opt.out);
  an::write_csv_file((out / "wavelength.csv").string(),
                     [&](std::ostream& os) { an::write_wavelength_csv(os, out_rows, d0, W); });
  // h(x) of every run, for inspection (not needed by scripts/figures.py).
  an::write_csv_file((out / "wavelength_profiles.csv").string(), [&](std::ostream& os) {
    os << "# vibrobed wavelength_profiles csv v1\n";
    os << "# h(x) of each run as a probability density over [0, W) [1/m]: kind time_avg (every "
          "sample_dt) or "
          "strobe (the reported phase, one snapshot per 2/f); x_m = bin centre\n";
    os << fmt::format("# meta: granule_diameter_m = {}\n# meta: container_width_m = {}\n", d0, W);
    os << "f_hz,gamma,N,kind,x_m,density_per_m\n";
    for (std::size_t i = 0; i < runs.size(); ++i) {
      if (!results[i].ok) continue;
      const double bw = W / static_cast<double>(results[i].time_avg_density.size());
      auto put = [&](const char* kind, const std::vector<double>& h) {
        for (std::size_t j = 0; j < h.size(); ++j)
          os << fmt::format("{},{},{},{},{},{}\n", runs[i].f_hz, runs[i].gamma, runs[i].N, kind,
                            (static_cast<double>(j) + 0.5) * bw, h[j]);
      };
      put("time_avg", results[i].time_avg_density);
      put("strobe", results[i].strobe_density);
    }
  });

  // Text table and verdict.
  std::string rep;
  auto line = [&rep](const std::string& s) { rep += s + "\n"; };
  line("vibrobed wavelength report");
  line(
      fmt::format("scene {} with W = {:g} d0 ({}), d0 = {:g} m; h(x) over {:g} s after {:g} s of "
                  "settling, bins of "
                  "{:g} d0; time average every {:g} s; stroboscopic: one snapshot per 2/f at each "
                  "of {} phases, "
                  "the most significant phase reported",
                  opt.scene, base.width_d0, base.periodic_x ? "periodic" : "aperiodic", d0,
                  opt.duration_s, opt.settle_s, opt.bin_d0, opt.sample_dt_s, opt.strobe_phases));
  line(
      "H = N d0^2 / W (N disks in layers one d0 thick); lambda_ref = H (1 + 1.1 f*^-1.32), f* = f "
      "sqrt(H/g) (order of "
      "magnitude only); deep water: 2 g / (pi f^2)");
  line(
      fmt::format("all lengths in d0; '-' = no significant autocorrelation peak; wall time {:.1f} "
                  "s on {} threads",
                  wall, jobs));
  line("");
  line(fmt::format(
      "{:>6} {:>6} {:>6} {:>5} {:>6} {:>9} {:>7} {:>9} {:>7} {:>6} {:>9} {:>8} {:>8} {:>8}",
      "sweep", "f[Hz]", "Gamma", "N", "H", "time-avg", "r", "strobe", "r", "phase", "med.phase",
      "ref", "deep", "wall[s]"));
  auto d0s = [&](double v) {
    return std::isfinite(v) ? fmt::format("{:.2f}", v / d0) : std::string("-");
  };
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const RunResult& r = results[rows[i].run];
    const an::WavelengthRow& w = out_rows[i];
    if (!r.ok) {
      line(fmt::format("{:>6} {:>6g} {:>6g} {:>5} FAILED: {}", w.sweep, w.f_hz, w.gamma, w.N,
                       r.error));
      continue;
    }
    line(fmt::format(
        "{:>6} {:>6g} {:>6g} {:>5} {:>6.2f} {:>9} {:>7.3f} {:>9} {:>7.3f} {:>6} {:>9} {:>8.2f} "
        "{:>8.2f} "
        "{:>8.1f}",
        w.sweep, w.f_hz, w.gamma, w.N, w.layer_depth_m / d0, d0s(w.lambda_time_avg_m),
        r.time_avg.normalized_peak, d0s(w.lambda_strobe_m), r.strobe.normalized_peak,
        r.strobe_phase >= 0 ? fmt::format("{}/{}", r.strobe_phase, opt.strobe_phases) : "-",
        d0s(median_finite(r.strobe_phase_lambda_m)), w.lambda_ref_m / d0,
        w.lambda_deep_water_m / d0, r.wall_s));
  }
  line(
      "(r = normalised autocorrelation peak; phase = stroboscopic phase k/K of the period 2/f from "
      "a floor minimum; "
      "med.phase = median lambda over the phases with a significant peak)");
  line("");
  // Which h(x) matches the reference: mean |lambda / lambda_ref - 1| over the distinct runs.
  an::RunningStats err_t, err_s, ratio_ts;
  std::vector<bool> seen(runs.size(), false);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (seen[rows[i].run]) continue;
    seen[rows[i].run] = true;
    const an::WavelengthRow& w = out_rows[i];
    if (std::isfinite(w.lambda_time_avg_m))
      err_t.add(std::abs(w.lambda_time_avg_m / w.lambda_ref_m - 1.0));
    if (std::isfinite(w.lambda_strobe_m))
      err_s.add(std::abs(w.lambda_strobe_m / w.lambda_ref_m - 1.0));
    if (std::isfinite(w.lambda_time_avg_m) && std::isfinite(w.lambda_strobe_m))
      ratio_ts.add(w.lambda_time_avg_m / w.lambda_strobe_m);
  }
  line(
      fmt::format("time-averaged h(x): significant peak in {} of {} runs, mean |lambda/lambda_ref "
                  "- 1| = {:.2f}",
                  err_t.count(), runs.size(), err_t.mean()));
  line(
      fmt::format("stroboscopic h(x):  significant peak in {} of {} runs, mean |lambda/lambda_ref "
                  "- 1| = {:.2f}",
                  err_s.count(), runs.size(), err_s.mean()));
  if (ratio_ts.count() > 0)
    line(
        fmt::format("lambda(time-avg) / lambda(strobe): mean {:.2f} over {} runs (0.5 would be the "
                    "f/2 standing wave's "
                    "half-wavelength)",
                    ratio_ts.mean(), ratio_ts.count()));
  {
    std::string verdict;
    if (err_t.count() == 0 && err_s.count() == 0) {
      verdict = "neither h(x) has a significant peak";
    } else if (err_s.count() > 0 && (err_t.count() == 0 || err_s.mean() < err_t.mean())) {
      verdict = "the stroboscopic h(x) is closer to the reference";
    } else {
      verdict = "the time-averaged h(x) is closer to the reference";
    }
    line("verdict: " + verdict);
  }
  // Trend with f (must fall as f rises).
  {
    std::vector<double> f, lt, ls;
    for (std::size_t i = 0; i < rows.size(); ++i)
      if (rows[i].sweep == "f") {
        f.push_back(out_rows[i].f_hz);
        lt.push_back(out_rows[i].lambda_time_avg_m);
        ls.push_back(out_rows[i].lambda_strobe_m);
      }
    auto slope = [&](const std::vector<double>& y) -> std::string {
      std::vector<double> xs, ys;
      for (std::size_t i = 0; i < f.size(); ++i)
        if (std::isfinite(y[i]) && y[i] > 0) {
          xs.push_back(std::log(f[i]));
          ys.push_back(std::log(y[i]));
        }
      if (xs.size() < 2) return "not enough points";
      try {
        const an::LineFit lf = an::fit_line(xs, ys);
        return fmt::format(
            "d ln(lambda) / d ln(f) = {:.2f}{} ({} points)", lf.slope,
            std::isfinite(lf.slope_stderr) ? fmt::format(" +- {:.2f}", lf.slope_stderr) : "",
            xs.size());
      } catch (const std::invalid_argument&) {
        return "not enough distinct f";
      }
    };
    if (f.size() >= 2) {
      line("trend with f (reference: falls as f rises; deep water: slope -2): time-avg " +
           slope(lt) + "; strobe " + slope(ls));
    }
  }
  int failed = 0;
  for (const RunResult& r : results) failed += r.ok ? 0 : 1;
  if (failed > 0) line(fmt::format("{} run(s) FAILED (see above)", failed));
  line(fmt::format("files: {}/wavelength.csv, wavelength_profiles.csv, wavelength.txt", opt.out));
  {
    std::ofstream os(out / "wavelength.txt");
    if (!os)
      throw std::runtime_error(
          fmt::format("cannot open '{}' for writing", (out / "wavelength.txt").string()));
    os << rep;
  }
  fmt::print("{}", rep);
  if (failed > 0) throw CLI::RuntimeError(3);
}

}  // namespace

void register_wavelength(CLI::App& app) {
  auto opt = std::make_shared<WavelengthOptions>();
  CLI::App* cmd = app.add_subcommand(
      "wavelength",
      "Pattern wavelength against f, Gamma and N (the paper's accuracy tests, Eq. 7)");
  cmd->add_option("--scene", opt->scene, "Scene (aperiodic W = 100 d0 box)")->capture_default_str();
  cmd->add_option("--duration", opt->duration_s, "Seconds of h(x) accumulation after settling")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--frequencies", opt->frequencies, "f sweep at the scene's Gamma and N, Hz")
      ->capture_default_str();
  cmd->add_option("--gammas", opt->gammas, "Gamma sweep at the scene's f and N")
      ->capture_default_str();
  cmd->add_option("--counts", opt->counts, "N sweep at the scene's f and Gamma")
      ->capture_default_str();
  cmd->add_option("--settle", opt->settle_s,
                  "Seconds skipped first (incl. the first landing of the lattice)")
      ->capture_default_str();
  cmd->add_option("--bin-d0", opt->bin_d0, "Histogram bin width in d0")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--sample-dt", opt->sample_dt_s, "Snapshot interval of the time-averaged h(x), s")
      ->capture_default_str();
  cmd->add_option("--strobe-phases", opt->strobe_phases, "Stroboscopic phases per period 2/f")
      ->capture_default_str();
  cmd->add_option("--jobs", opt->jobs, "Parallel runs (0: all cores)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--seed", opt->seed, "Seed of the initial velocities (default: the scene's)");
  cmd->add_option("--set", opt->sets, "Override a scene key (repeatable)");
  cmd->add_option("--out", opt->out, "Output folder")->required();
  cmd->callback([opt]() { run_wavelength(*opt); });
}

}  // namespace vibrobed::cli

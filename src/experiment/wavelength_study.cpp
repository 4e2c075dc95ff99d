// The wavelength study of `vibrobed wavelength`: the paper's accuracy tests. Pattern wavelength
// lambda from the autocorrelation (Eq. 7) of the granules' horizontal distribution h(x), swept over
// f, Gamma and N in the aperiodic W = 100 d0 container, with h(x) accumulated two ways:
//   - time-averaged: one snapshot every --sample-dt of simulated time (the paper's "integrating
//     granule positions over 10 s");
//   - stroboscopic: the bed responds at f/2 (Eq. 1), so a plain time average of a standing
//     wave cancels its fundamental and can leave lambda/2. One snapshot per pattern period 2/f
//     at a fixed phase; --strobe-phases phases spread over the period are accumulated
//     separately and the phase with the most significant autocorrelation peak is reported.
// Each point is compared with the reference dispersion relation (analysis::reference_wavelength_m)
// at the layer depth H = N d0^2 / W and with the deep-water gravity wave at f/2.
#include "vibrobed/experiment/wavelength_study.hpp"

#include <fmt/core.h>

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

#include "vibrobed/analysis/csv.hpp"
#include "vibrobed/analysis/stats.hpp"
#include "vibrobed/analysis/stroboscopic.hpp"
#include "vibrobed/analysis/wavelength.hpp"
#include "vibrobed/core/engine.hpp"
#include "vibrobed/experiment/parallel.hpp"
#include "vibrobed/experiment/sampling.hpp"
#include "vibrobed/io/scene_loader.hpp"

namespace fs = std::filesystem;

namespace vibrobed::experiment {

namespace {

namespace an = vibrobed::analysis;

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

RunResult run_point(const Scene& base, const RunPoint& p, const WavelengthStudyOptions& opt) {
  RunResult res;
  const auto t0 = std::chrono::steady_clock::now();
  Scene scene = base;
  scene.frequency_hz = p.f_hz;
  scene.gamma = p.gamma;
  scene.num_granules = p.N;
  scene.intruders.clear();
  try {
    validate(scene);
    Engine engine(scene);
    const double W = engine.width_m();
    const double bin = opt.bin_d0 * scene.granule_diameter_m;
    an::HorizontalHistogram time_avg(W, bin);
    an::StroboscopicHistogram strobe(W, bin, opt.strobe_phases);
    const double t_begin = opt.settle_s, t_end = opt.settle_s + opt.duration_s;
    // Sample instants: tag -1 time average, tag k stroboscopic phase k of the pattern period
    // 2/f from a floor minimum (cos = 1).
    const std::vector<TaggedInstant> when =
        merge(tagged(SampleSchedule(t_begin, t_end, opt.sample_dt_s, false), -1),
              stroboscopic_instants(t_begin, t_end, 2.0 / p.f_hz, opt.strobe_phases));
    std::vector<double> x;
    for (const TaggedInstant& at : when) {
      engine.advance_to(at.t_s);
      x.clear();
      for (std::size_t i = 0; i < engine.num_disks(); ++i)
        x.push_back(engine.disk(i).position_m.x());
      if (at.tag < 0) {
        time_avg.add_snapshot(x);
      } else {
        strobe.add_snapshot(at.tag, x);
      }
    }
    res.events = engine.stats().events.total();
    res.time_avg = an::estimate_wavelength(time_avg);
    res.time_avg_density = time_avg.density();
    res.time_avg_snapshots = time_avg.snapshots();
    an::StroboscopicHistogram::Choice best = strobe.best();
    res.strobe_phase_lambda_m = best.phase_wavelength_m;
    res.strobe_phase = best.phase;
    res.strobe = std::move(best.estimate);
    res.strobe_density = std::move(best.density);
    res.strobe_snapshots = best.snapshots;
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

}  // namespace

int wavelength_study(const WavelengthStudyOptions& opt) {
  if (!(opt.settle_s >= 0.0)) throw std::invalid_argument("--settle: must be >= 0");
  if (!(opt.sample_dt_s > 0.0 && opt.sample_dt_s < opt.duration_s))
    throw std::invalid_argument("--sample-dt: must be > 0 and below --duration");
  if (opt.strobe_phases < 1) throw std::invalid_argument("--strobe-phases: must be >= 1");
  const Scene& base = opt.base;
  const std::vector<double>& fs_ = opt.frequencies_hz;
  const std::vector<double>& gs = opt.gammas;
  const std::vector<int>& ns = opt.counts;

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
  for (int n : ns) add("N", base.frequency_hz, base.gamma, n);

  const int jobs = resolve_jobs(opt.jobs);
  fmt::print(stderr,
             "wavelength: {} sweep rows, {} distinct runs of {:g} s (+{:g} s settling) on {} "
             "threads, scene {} "
             "(W = {:g} d0, {})\n",
             rows.size(), runs.size(), opt.duration_s, opt.settle_s, jobs, opt.scene_file,
             base.width_d0, base.periodic_x ? "periodic" : "aperiodic");
  std::vector<RunResult> results(runs.size());
  std::atomic<int> done{0};
  std::mutex log_mutex;
  const auto t0 = std::chrono::steady_clock::now();
  for_each_parallel(runs.size(), jobs, [&](std::size_t i) {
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
  });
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
                  opt.scene_file, base.width_d0, base.periodic_x ? "periodic" : "aperiodic", d0,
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
  return failed > 0 ? 3 : 0;
}

}  // namespace vibrobed::experiment

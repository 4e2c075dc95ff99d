// The trade-off study of `vibrobed tradeoff`: speed against accuracy, measured (docs/tradeoff.md).
//
// Each accuracy knob of the engine is swept one at a time from a reference setting (by default
// the `accurate` preset): v_crit with the TC model and with the v_crit rule alone, the TC time
// t_c, the floor-root tolerance and the collapse watchdog. For every setting it measures
//   - the cost: wall and CPU seconds per simulated second and events per simulated second
//     (mean over the runs that completed), and how many runs the watchdog stopped;
//   - the observables: the granular temperature profile T(y) and the number density profile
//     n(y) of the main bed (no intruder; time averaged over the steady state, y binned in d0
//     relative to the mean floor), the pattern wavelength lambda (aperiodic wavelength scene,
//     time-averaged h(x), Eq. 7), and the intruder's D from the MSD of a small ensemble
//     (analysis::fit_diffusion on the paper's window);
//   - the error of each observable against the reference, next to the statistical error of
//     the difference (seed-to-seed spread of both settings), so a reader sees whether the
//     difference is significant.
// The same seeds are used for every setting. Runs stopped by the watchdog contribute no
// observables and no cost; they are counted.
#include "vibrobed/experiment/tradeoff_study.hpp"

#include <fmt/core.h>
#include <fmt/format.h>
#include <time.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "vibrobed/analysis/bed_profiles.hpp"
#include "vibrobed/analysis/csv.hpp"
#include "vibrobed/analysis/diffusion_fit.hpp"
#include "vibrobed/analysis/msd.hpp"
#include "vibrobed/analysis/stats.hpp"
#include "vibrobed/analysis/wavelength.hpp"
#include "vibrobed/core/engine.hpp"
#include "vibrobed/experiment/insertion.hpp"
#include "vibrobed/experiment/parallel.hpp"
#include "vibrobed/experiment/sampling.hpp"
#include "vibrobed/experiment/seed.hpp"
#include "vibrobed/io/presets.hpp"
#include "vibrobed/io/scene_loader.hpp"

namespace fs = std::filesystem;

namespace vibrobed::experiment {

namespace {

namespace an = vibrobed::analysis;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// --- settings ---------------------------------------------------------------------------

// The swept knobs are exactly a preset's (one struct, io/presets.hpp).
// Plus collapse.jam_clusters and collapse.tc_smooth, which no preset sets (the "jam" and
// "tc_smooth" sweeps turn them off).
struct Knobs : PresetValues {
  Knobs() = default;
  explicit Knobs(const PresetValues& v) : PresetValues(v) {}
  bool jam_clusters = true;
  bool tc_smooth = true;
  bool same(const Knobs& o) const {
    return collapse == o.collapse && v_crit_mps == o.v_crit_mps &&
           (collapse == CollapseModel::VCrit || tc_s == o.tc_s) &&
           floor_tolerance_m == o.floor_tolerance_m &&
           max_events_per_disk_per_ms == o.max_events_per_disk_per_ms &&
           v_rebound_mps == o.v_rebound_mps && jam_clusters == o.jam_clusters &&
           tc_smooth == o.tc_smooth;
  }
  void apply(Scene& s) const {
    apply_accuracy_knobs(s, *this);
    s.jam_clusters = jam_clusters;
    s.tc_smooth = tc_smooth;
  }
};

std::string model_name(CollapseModel m) {
  return m == CollapseModel::TC ? "tc" : "vcrit";
}

Knobs knobs_of(const Scene& s) {
  Knobs k(accuracy_knobs(s));
  k.jam_clusters = s.jam_clusters;
  k.tc_smooth = s.tc_smooth;
  return k;
}

struct Setting {
  std::string knob;   ///< the swept knob ("reference" for the reference)
  std::string value;  ///< its value, as text
  Knobs k;
  int same_as = -1;  ///< index of an identical setting that is run instead
};

std::vector<Setting> make_settings(const Knobs& ref, const std::string& knob_list) {
  std::vector<Setting> out;
  out.push_back({"reference", "", ref, -1});
  auto add = [&](const std::string& knob, const std::string& value, Knobs k) {
    Setting s{knob, value, k, -1};
    for (std::size_t i = 0; i < out.size(); ++i) {
      if (out[i].same_as < 0 && out[i].k.same(k)) {
        s.same_as = static_cast<int>(i);
        break;
      }
    }
    out.push_back(s);
  };
  std::stringstream ss(knob_list);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item == "vcrit_tc" || item == "vcrit_tc_plain" || item == "vcrit_only") {
      // vcrit_tc: with TC, the rest at the reference; vcrit_tc_plain: with TC and without the
      // minimum rebound (which overrides v_crit <= v_rebound); vcrit_only: the paper's rule
      // alone (no TC, no minimum rebound).
      const char* label = item == "vcrit_tc"         ? "v_crit (tc)"
                          : item == "vcrit_tc_plain" ? "v_crit (tc; v_rebound 0)"
                                                     : "v_crit (vcrit only)";
      for (double v : {1e-7, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2}) {
        Knobs k = ref;
        k.v_crit_mps = v;
        k.collapse = item == "vcrit_only" ? CollapseModel::VCrit : CollapseModel::TC;
        if (item != "vcrit_tc") k.v_rebound_mps = 0.0;
        add(label, fmt::format("{:g}", v), k);
      }
    } else if (item == "tc_s") {
      for (double v : {1e-6, 3e-6, 1e-5, 3e-5, 1e-4, 3e-4}) {
        Knobs k = ref;
        k.collapse = CollapseModel::TC;
        k.tc_s = v;
        add("tc_s", fmt::format("{:g}", v), k);
      }
    } else if (item == "floor_tol") {
      for (double v : {1e-14, 1e-13, 1e-12, 1e-11, 1e-10, 1e-9, 1e-8}) {
        Knobs k = ref;
        k.floor_tolerance_m = v;
        add("floor_tolerance_m", fmt::format("{:g}", v), k);
      }
    } else if (item == "watchdog") {
      // The watchdog only decides when a cascade is declared; it matters with the paper's
      // v_crit rule alone (v_crit = 1e-6 m/s, no TC, no minimum rebound), where cascades happen.
      for (double v : {500.0, 2000.0, 20000.0}) {
        Knobs k = ref;
        k.collapse = CollapseModel::VCrit;
        k.v_crit_mps = 1e-6;
        k.v_rebound_mps = 0.0;
        k.max_events_per_disk_per_ms = v;
        add("watchdog (vcrit only)", fmt::format("{:g}", v), k);
      }
    } else if (item == "v_rebound") {
      for (double v : {0.0, 1e-4, 1e-3, 1e-2, 3e-2}) {
        Knobs k = ref;
        k.v_rebound_mps = v;
        add("v_rebound_mps", fmt::format("{:g}", v), k);
      }
    } else if (item == "jam") {
      Knobs k = ref;
      k.jam_clusters = !ref.jam_clusters;
      add("jam_clusters", k.jam_clusters ? "true" : "false", k);
    } else if (item == "tc_smooth") {
      Knobs k = ref;
      k.tc_smooth = !ref.tc_smooth;
      add("tc_smooth", k.tc_smooth ? "true" : "false", k);
    } else if (item == "presets") {
      for (const std::string& name : preset_names()) {
        Scene scene;
        apply_preset(scene, name);
        add("preset", name, knobs_of(scene));
      }
    } else if (!item.empty()) {
      throw std::invalid_argument(fmt::format(
          "--knobs: unknown knob '{}' (allowed: presets, vcrit_tc, vcrit_tc_plain, vcrit_only, "
          "tc_s, floor_tol, watchdog, v_rebound, jam, tc_smooth)",
          item));
    }
  }
  return out;
}

// --- runs -------------------------------------------------------------------------------

enum class Kind { Bed, Wave, Intruder };
const char* kind_name(Kind k) {
  return k == Kind::Bed ? "bed" : k == Kind::Wave ? "wavelength" : "intruder";
}

double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

std::uint64_t run_seed(std::uint64_t master, Kind kind, int index) {
  return stream_seed(master, static_cast<std::uint64_t>(kind), index);
}

struct Run {
  int setting = 0;
  Kind kind = Kind::Bed;
  int index = 0;  ///< seed or trial index
  std::uint64_t seed = 0;
  // outcome
  bool done = false;
  bool completed = false;
  std::string error;
  double sim_s = 0.0, wall_s = 0.0, cpu_s = 0.0;
  RunStats stats;
  // at the start of the steady state (bed runs): CPU seconds and events so far
  double steady_cpu_s = kNaN;
  std::uint64_t steady_events = 0;
  double steady_sim_s = 0.0;
  double energy_error_J = 0.0;
  std::optional<an::BedProfileAccumulator> profile;  // Bed
  double lambda_m = kNaN;                            // Wave: time-averaged h(x)
  double lambda_peak = kNaN;                         // normalised peak height r of that estimate
  an::Trajectory trajectory;                         // Intruder
  double inserted_at_s = kNaN;
};

struct Context {
  Scene bed, wave, intruder;  ///< physics of the three scenes (knobs set per run)
  double duration_s = 3.0, wave_duration_s = 3.0, steady_s = 0.6, sample_dt_s = 1e-3;
};

void execute(Run& run, const Context& ctx, const std::vector<Setting>& settings) {
  const Knobs& k = settings[static_cast<std::size_t>(run.setting)].k;
  Scene scene = run.kind == Kind::Bed ? ctx.bed : run.kind == Kind::Wave ? ctx.wave : ctx.intruder;
  k.apply(scene);
  scene.seed = run.seed;
  const auto w0 = std::chrono::steady_clock::now();
  const double c0 = thread_cpu_s();
  std::unique_ptr<Engine> engine;
  try {
    engine = std::make_unique<Engine>(scene);
    Engine& e = *engine;
    const double d0 = scene.granule_diameter_m;
    if (run.kind == Kind::Bed) {
      const int bmin = static_cast<int>(std::floor(-scene.amplitude_m() / d0)) - 1;
      const int bmax = static_cast<int>(std::ceil(std::min(scene.ceiling_d0, 200.0)));
      an::BedProfileAccumulator& p = run.profile.emplace(bmin, bmax - bmin);
      const double f = scene.frequency_hz;
      e.advance_to(ctx.steady_s);
      run.steady_cpu_s = thread_cpu_s() - c0;
      run.steady_events = e.stats().events.total();
      run.steady_sim_s = e.time();
      sample(e, SampleSchedule(ctx.steady_s, ctx.duration_s, ctx.sample_dt_s), [&]() {
        const double phase = std::fmod(e.time() * f, 1.0);
        p.begin_snapshot();
        for (std::size_t i = 0; i < e.num_disks(); ++i) {
          const DiskState s = e.disk(i);
          p.add(phase, s.position_m.y() / d0, s.velocity_mps.x(), s.velocity_mps.y());
        }
      });
    } else if (run.kind == Kind::Wave) {
      an::HorizontalHistogram h(e.width_m(), d0);
      e.advance_to(ctx.steady_s);
      std::vector<double> xs;
      sample(e, SampleSchedule(ctx.steady_s, ctx.wave_duration_s, ctx.sample_dt_s), [&]() {
        xs.clear();
        for (std::size_t i = 0; i < e.num_disks(); ++i) xs.push_back(e.disk(i).position_m.x());
        h.add_snapshot(xs);
      });
      const an::WavelengthEstimate est = an::estimate_wavelength(h);
      run.lambda_m = est.value_or_nan();
      run.lambda_peak = est.normalized_peak;
    } else {
      const double end = scene.duration_s;
      if (insert_and_wait(e, end)) {
        run.inserted_at_s = e.intruder_inserted_at_s();
        const std::size_t ii = *e.intruder_index();
        const double W = e.width_m();
        sample(e, SampleSchedule(run.inserted_at_s, end, 1.0 / scene.intruder_rate_hz), [&]() {
          const DiskState s = e.disk(ii);
          run.trajectory.push_back({e.time() - run.inserted_at_s,
                                    s.position_m.x() + static_cast<double>(s.image_x) * W});
        });
      }
      e.advance_to(end);
    }
    run.completed = true;
  } catch (const CollapseError& err) {
    run.completed = false;
    run.error = err.what();
  }
  run.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
  run.cpu_s = thread_cpu_s() - c0;
  if (engine) {
    run.sim_s = engine->time();
    run.stats = engine->stats();
    run.energy_error_J = engine->energy_balance_error_J();
  }
  run.done = true;
}

// --- analysis ---------------------------------------------------------------------------

struct MeanErr {
  double mean = kNaN, se = kNaN;
  int n = 0;
};
MeanErr mean_err(const std::vector<double>& xs) {
  std::vector<double> v;
  for (double x : xs)
    if (std::isfinite(x)) v.push_back(x);
  MeanErr m;
  m.n = static_cast<int>(v.size());
  if (!v.empty()) m.mean = an::mean(v);
  if (v.size() >= 2) m.se = an::standard_error(v);
  return m;
}

struct ProfileStats {
  std::vector<MeanErr> n, T;
  MeanErr T_bed, h_cm;
  int bin_min = 0;
};

struct Cost {
  double wall_per_sim = kNaN, cpu_per_sim = kNaN, events_per_sim = kNaN;
  double steady_cpu_per_sim = kNaN, steady_events_per_sim = kNaN;  ///< bed runs only
  int runs = 0, stopped = 0;
};

struct Result {
  Cost bed, wave, intr;
  ProfileStats prof;
  MeanErr lambda_m;
  std::vector<double> lambda_values_m;  ///< per completed seed with a significant peak
  an::DiffusionFit D;
  bool D_ok = false;
  std::string first_error;
  // errors against the reference
  double T_err = kNaN, T_noise = kNaN, n_err = kNaN, n_noise = kNaN;
  double dT_bed_rel = kNaN, dT_bed_sigma = kNaN, dh_d0 = kNaN, dh_sigma = kNaN;
  double dlambda_rel = kNaN, dlambda_sigma = kNaN, dD_rel = kNaN, dD_sigma = kNaN;
  double dlambda_pooled_sigma = kNaN;  ///< from the per-seed variance pooled over settings
};

Cost cost_of(const std::vector<const Run*>& runs) {
  Cost c;
  double wall = 0.0, cpu = 0.0, sim = 0.0, ev = 0.0;
  double s_cpu = 0.0, s_sim = 0.0, s_ev = 0.0;
  for (const Run* r : runs) {
    ++c.runs;
    if (!r->completed) {
      ++c.stopped;
      continue;
    }
    if (std::isfinite(r->steady_cpu_s)) {
      s_cpu += r->cpu_s - r->steady_cpu_s;
      s_ev += static_cast<double>(r->stats.events.total() - r->steady_events);
      s_sim += r->sim_s - r->steady_sim_s;
    }
    wall += r->wall_s;
    cpu += r->cpu_s;
    sim += r->sim_s;
    ev += static_cast<double>(r->stats.events.total());
  }
  if (sim > 0) {
    c.wall_per_sim = wall / sim;
    c.cpu_per_sim = cpu / sim;
    c.events_per_sim = ev / sim;
  }
  if (s_sim > 0) {
    c.steady_cpu_per_sim = s_cpu / s_sim;
    c.steady_events_per_sim = s_ev / s_sim;
  }
  return c;
}

Result analyse(const std::vector<const Run*>& runs, double width_d0, std::uint64_t boot_seed) {
  Result res;
  std::vector<const Run*> bed, wave, intr;
  for (const Run* r : runs) {
    (r->kind == Kind::Bed ? bed : r->kind == Kind::Wave ? wave : intr).push_back(r);
    if (!r->completed && res.first_error.empty()) res.first_error = r->error;
  }
  res.bed = cost_of(bed);
  res.wave = cost_of(wave);
  res.intr = cost_of(intr);

  std::vector<an::BedProfile> profiles;
  for (const Run* r : bed)
    if (r->completed && r->profile) {
      profiles.push_back(an::bed_profile(*r->profile, width_d0));
      res.prof.bin_min = r->profile->bin_min();
    }
  if (!profiles.empty()) {
    const std::size_t bins = profiles[0].n.size();
    res.prof.n.resize(bins);
    res.prof.T.resize(bins);
    for (std::size_t b = 0; b < bins; ++b) {
      std::vector<double> nv, tv;
      for (const an::BedProfile& p : profiles) {
        nv.push_back(p.n[b]);
        tv.push_back(p.T[b]);
      }
      res.prof.n[b] = mean_err(nv);
      res.prof.T[b] = mean_err(tv);
    }
    std::vector<double> tb, hc;
    for (const an::BedProfile& p : profiles) {
      tb.push_back(p.T_bed);
      hc.push_back(p.h_cm_d0);
    }
    res.prof.T_bed = mean_err(tb);
    res.prof.h_cm = mean_err(hc);
  }
  std::vector<double> lam;
  for (const Run* r : wave)
    if (r->completed) lam.push_back(r->lambda_m);
  res.lambda_m = mean_err(lam);
  for (double x : lam)
    if (std::isfinite(x)) res.lambda_values_m.push_back(x);

  std::vector<an::Trajectory> trials;
  for (const Run* r : intr)
    if (r->completed && r->trajectory.size() >= 3) trials.push_back(r->trajectory);
  if (trials.size() >= 2) {
    try {
      res.D = an::fit_diffusion(trials, an::kPaperFitStart_s, an::kPaperFitEnd_s, boot_seed);
      res.D_ok = true;
    } catch (const std::invalid_argument&) {
      res.D_ok = false;
    }
  }
  return res;
}

double sq(double x) {
  return x * x;
}
double nan0(double x) {
  return std::isfinite(x) ? x : 0.0;
}

/// Errors of `r` against the reference `ref`.
void compare(Result& r, const Result& ref, bool is_reference) {
  // Profiles: weighted relative RMS differences; noise = the same norm of the standard
  // errors of the difference (for the reference itself: of its own mean).
  const std::size_t bins = std::min(r.prof.T.size(), ref.prof.T.size());
  if (bins > 0 && r.prof.bin_min == ref.prof.bin_min) {
    double tn = 0, td = 0, tv = 0, nn = 0, nd = 0, nv = 0;
    for (std::size_t b = 0; b < bins; ++b) {
      const double w = ref.prof.n[b].mean;
      const double n_se2 =
          sq(nan0(ref.prof.n[b].se)) + (is_reference ? 0.0 : sq(nan0(r.prof.n[b].se)));
      nn += sq(r.prof.n[b].mean - w);
      nd += sq(w);
      nv += n_se2;
      if (!(w > 0) || !std::isfinite(ref.prof.T[b].mean) || !std::isfinite(r.prof.T[b].mean))
        continue;
      const double t_se2 =
          sq(nan0(ref.prof.T[b].se)) + (is_reference ? 0.0 : sq(nan0(r.prof.T[b].se)));
      tn += w * sq(r.prof.T[b].mean - ref.prof.T[b].mean);
      td += w * sq(ref.prof.T[b].mean);
      tv += w * t_se2;
    }
    if (td > 0) {
      r.T_err = std::sqrt(tn / td);
      r.T_noise = std::sqrt(tv / td);
    }
    if (nd > 0) {
      r.n_err = std::sqrt(nn / nd);
      r.n_noise = std::sqrt(nv / nd);
    }
  }
  auto rel = [&](const MeanErr& a, const MeanErr& b, double& d, double& s) {
    d = a.mean / b.mean - 1.0;
    s = std::sqrt(sq(nan0(b.se)) + (is_reference ? 0.0 : sq(nan0(a.se)))) / std::abs(b.mean);
  };
  rel(r.prof.T_bed, ref.prof.T_bed, r.dT_bed_rel, r.dT_bed_sigma);
  r.dh_d0 = r.prof.h_cm.mean - ref.prof.h_cm.mean;
  r.dh_sigma =
      std::sqrt(sq(nan0(ref.prof.h_cm.se)) + (is_reference ? 0.0 : sq(nan0(r.prof.h_cm.se))));
  rel(r.lambda_m, ref.lambda_m, r.dlambda_rel, r.dlambda_sigma);
  if (r.D_ok && ref.D_ok) {
    r.dD_rel = r.D.D_m2ps / ref.D.D_m2ps - 1.0;
    r.dD_sigma = std::sqrt(sq(nan0(ref.D.stderr_m2ps())) +
                           (is_reference ? 0.0 : sq(nan0(r.D.stderr_m2ps())))) /
                 std::abs(ref.D.D_m2ps);
  }
}

// --- output -----------------------------------------------------------------------------

std::string num(double x) {
  return fmt::format("{}", x);
}

std::string pct(double x) {
  return std::isfinite(x) ? fmt::format("{:.1f}", 100.0 * x) : "-";
}

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) return line.substr(colon + 2);
    }
  }
  return "unknown";
}

std::string loadavg() {
  std::ifstream in("/proc/loadavg");
  double a = 0, b = 0, c = 0;
  in >> a >> b >> c;
  return fmt::format("{:.2f} {:.2f} {:.2f}", a, b, c);
}

std::string clean(std::string s) {
  for (char& c : s)
    if (c == ',' || c == '\n' || c == '\r') c = ';';
  return s;
}

std::string setting_label(const Setting& s) {
  return s.knob == "reference" ? std::string("reference") : s.knob + " = " + s.value;
}

}  // namespace

void tradeoff_study(const TradeoffOptions& o) {
  if (!(o.steady_from_s < o.duration_s) || !(o.steady_from_s < o.wavelength_duration_s))
    throw std::invalid_argument("--steady-from must be before the end of the runs");
  Context ctx;
  Scene main = load_scene_file(o.scene);
  Scene wave = load_scene_file(o.wavelength_scene);
  apply_overrides(main, o.sets);
  apply_overrides(wave, o.sets);
  Scene refscene = main;
  apply_preset(refscene, o.reference);
  const Knobs ref = knobs_of(refscene);
  ctx.bed = main;
  ctx.bed.intruders.clear();
  ctx.wave = wave;
  ctx.wave.intruders.clear();
  ctx.intruder = main;
  {
    IntruderSpec in = ctx.intruder.intruders.empty() ? IntruderSpec{} : ctx.intruder.intruders[0];
    in.diameter_ratio = o.intruder_diameter;
    in.mass_ratio = o.intruder_mass;
    ctx.intruder.intruders.assign(1, in);
  }
  validate(ctx.bed);
  validate(ctx.wave);
  validate(ctx.intruder);
  ctx.duration_s = o.duration_s;
  ctx.wave_duration_s = o.wavelength_duration_s;
  ctx.steady_s = o.steady_from_s;
  ctx.sample_dt_s = 1.0 / o.sample_rate_hz;

  const std::vector<Setting> settings = make_settings(ref, o.knobs);
  std::vector<Run> runs;
  for (std::size_t s = 0; s < settings.size(); ++s) {
    if (settings[s].same_as >= 0) continue;
    auto add = [&](Kind kind, int count) {
      for (int i = 0; i < count; ++i) {
        Run r;
        r.setting = static_cast<int>(s);
        r.kind = kind;
        r.index = i;
        r.seed = run_seed(o.seed, kind, i);
        runs.push_back(std::move(r));
      }
    };
    add(Kind::Wave, o.wavelength_seeds);
    add(Kind::Bed, o.seeds);
    add(Kind::Intruder, o.trials);
  }
  // Costliest first (wavelength runs), so the tail of the run stays short.
  std::stable_sort(runs.begin(), runs.end(), [](const Run& a, const Run& b) {
    return static_cast<int>(a.kind) == static_cast<int>(Kind::Wave) &&
           static_cast<int>(b.kind) != static_cast<int>(Kind::Wave);
  });
  fs::create_directories(o.out);
  const int jobs = resolve_jobs(o.jobs);
  const std::string load_before = loadavg();
  fmt::print(stderr, "tradeoff: {} settings ({} distinct), {} runs on {} threads -> {}\n",
             settings.size(),
             std::count_if(settings.begin(), settings.end(),
                           [](const Setting& s) { return s.same_as < 0; }),
             runs.size(), jobs, o.out);
  const auto t0 = std::chrono::steady_clock::now();
  std::atomic<int> finished{0};
  std::mutex log_mutex;
  double last_print = -1.0;
  for_each_parallel(runs.size(), jobs, [&](std::size_t i) {
    execute(runs[i], ctx, settings);
    const int n = ++finished;
    std::lock_guard<std::mutex> lock(log_mutex);
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (el - last_print >= 2.0 || n == static_cast<int>(runs.size())) {
      last_print = el;
      fmt::print(stderr, "\rtradeoff: {}/{} runs, {:.0f} s elapsed   {}", n, runs.size(), el,
                 n == static_cast<int>(runs.size()) ? "\n" : "");
    }
  });
  const double wall_total =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::string load_after = loadavg();

  // Analysis per distinct setting, then errors against the reference (setting 0).
  std::vector<Result> results(settings.size());
  for (std::size_t s = 0; s < settings.size(); ++s) {
    if (settings[s].same_as >= 0) continue;
    std::vector<const Run*> mine;
    for (const Run& r : runs)
      if (r.setting == static_cast<int>(s)) mine.push_back(&r);
    results[s] = analyse(mine, ctx.bed.width_d0, o.seed);
  }
  for (std::size_t s = 0; s < settings.size(); ++s)
    if (settings[s].same_as >= 0)
      results[s] = results[static_cast<std::size_t>(settings[s].same_as)];
  const Result ref_result = results[0];
  for (std::size_t s = 0; s < settings.size(); ++s) {
    const int src = settings[s].same_as >= 0 ? settings[s].same_as : static_cast<int>(s);
    compare(results[s], ref_result, src == 0);
  }
  // lambda's per-seed distribution is multimodal (the pattern's number of wavelengths in
  // the box jumps between seeds), so a few seeds can all land in one mode and show a
  // misleadingly small spread: the per-seed variance pooled over all distinct settings
  // gives a steadier standard error of each difference.
  {
    double sum_var = 0.0;
    int settings_pooled = 0;
    for (std::size_t s = 0; s < settings.size(); ++s) {
      if (settings[s].same_as >= 0 || results[s].lambda_values_m.size() < 3) continue;
      const double sd = an::sample_stddev(results[s].lambda_values_m);
      sum_var += sd * sd;
      ++settings_pooled;
    }
    const double var_p = settings_pooled > 0 ? sum_var / settings_pooled : kNaN;
    const double n_ref = ref_result.lambda_m.n;
    for (std::size_t s = 0; s < settings.size(); ++s) {
      const int src = settings[s].same_as >= 0 ? settings[s].same_as : static_cast<int>(s);
      const double n = results[s].lambda_m.n;
      if (n_ref > 0 && n > 0)
        results[s].dlambda_pooled_sigma =
            std::sqrt(var_p * (1.0 / n_ref + (src == 0 ? 0.0 : 1.0 / n))) /
            ref_result.lambda_m.mean;
    }
  }

  // --- tradeoff.csv
  const double d0 = ctx.bed.granule_diameter_m;
  const fs::path out(o.out);
  const std::string command = fmt::format(
      "vibrobed tradeoff --scene {} --wavelength-scene {} --reference {} --seeds {} "
      "--wavelength-seeds {} "
      "--duration {} --wavelength-duration {} --steady-from {} --trials {} "
      "--intruder-diameter {} --intruder-mass {} --sample-rate {} --knobs {} --jobs {} "
      "--seed {}{} --out {}",
      o.scene, o.wavelength_scene, o.reference, o.seeds, o.wavelength_seeds, o.duration_s,
      o.wavelength_duration_s, o.steady_from_s, o.trials, o.intruder_diameter, o.intruder_mass,
      o.sample_rate_hz, o.knobs, o.jobs, o.seed,
      [&]() {
        std::string s;
        for (const auto& a : o.sets) s += " --set " + a;
        return s;
      }(),
      o.out);
  auto meta = [&](std::ostream& os) {
    os << "# meta: granule_diameter_m = " << num(d0) << "\n";
    os << "# meta: seeds = " << o.seeds << "\n";
    os << "# meta: wavelength_seeds = " << o.wavelength_seeds << "\n";
    os << "# meta: trials = " << o.trials << "\n";
    os << "# meta: total_wall_s = " << num(wall_total) << "\n";
    os << "# meta: jobs = " << jobs << "\n";
    os << "# command: " << command << "\n";
    os << "# machine: " << cpu_model() << ", " << std::thread::hardware_concurrency()
       << " hardware threads; load average before " << load_before << ", after " << load_after
       << "\n";
  };
  an::write_csv_file((out / "tradeoff.csv").string(), [&](std::ostream& os) {
    os << "# vibrobed tradeoff csv v1\n";
    os << "# One row per setting: the swept knob and its value (the others at the reference),\n"
          "# cost (mean over completed runs: wall and CPU s per simulated s, events per\n"
          "# simulated s) of the bed, wavelength and intruder runs (bed_steady_*: the bed\n"
          "# from --steady-from on, without the first landing), runs stopped by the\n"
          "# watchdog, observables and their differences from the reference with the\n"
          "# statistical error of each difference (*_sigma, *_noise: 1 standard error;\n"
          "# for the reference row: its own standard error). T = granular temperature\n"
          "# [m^2/s^2], profiles binned in y/d0 above the mean floor; *_err_rel =\n"
          "# density-weighted relative RMS difference of the profile; lambda from the\n"
          "# wavelength scene [m] (dlambda_pooled_sigma_rel: from the per-seed variance\n"
          "# pooled over all settings, steadier than dlambda_sigma_rel for lambda's\n"
          "# multimodal per-seed values); D from the intruder ensemble [m^2/s]. same_as: the "
          "row\n"
          "# whose runs this row reuses (identical knobs), or -1.\n";
    meta(os);
    os << "row,knob,value,same_as,collapse_model,v_crit_mps,tc_s,floor_tolerance_m,"
          "max_events_per_disk_per_ms,v_rebound_mps,bed_runs,bed_stopped,bed_wall_s_per_sim_s,"
          "bed_cpu_s_per_sim_s,bed_events_per_sim_s,bed_steady_cpu_s_per_sim_s,"
          "bed_steady_events_per_sim_s,wave_runs,wave_stopped,"
          "wave_wall_s_per_sim_s,wave_cpu_s_per_sim_s,wave_events_per_sim_s,intr_runs,"
          "intr_stopped,intr_wall_s_per_sim_s,intr_cpu_s_per_sim_s,intr_events_per_sim_s,"
          "T_bed_m2ps2,T_bed_stderr_m2ps2,dT_bed_rel,dT_bed_sigma_rel,T_profile_err_rel,"
          "T_profile_noise_rel,n_profile_err_rel,n_profile_noise_rel,h_cm_d0,h_cm_stderr_d0,"
          "dh_cm_d0,dh_cm_sigma_d0,lambda_m,lambda_stderr_m,lambda_seeds,dlambda_rel,"
          "dlambda_sigma_rel,dlambda_pooled_sigma_rel,D_m2ps,D_stderr_m2ps,D_trials,dD_rel,dD_"
          "sigma_rel,first_error\n";
    for (std::size_t s = 0; s < settings.size(); ++s) {
      const Setting& st = settings[s];
      const Result& r = results[s];
      os << s << "," << clean(st.knob) << "," << (st.value.empty() ? "-" : clean(st.value)) << ","
         << st.same_as << "," << model_name(st.k.collapse) << "," << num(st.k.v_crit_mps) << ","
         << num(st.k.tc_s) << "," << num(st.k.floor_tolerance_m) << ","
         << num(st.k.max_events_per_disk_per_ms) << "," << num(st.k.v_rebound_mps);
      for (const Cost* c : {&r.bed, &r.wave, &r.intr}) {
        os << "," << c->runs << "," << c->stopped << "," << num(c->wall_per_sim) << ","
           << num(c->cpu_per_sim) << "," << num(c->events_per_sim);
        if (c == &r.bed)
          os << "," << num(c->steady_cpu_per_sim) << "," << num(c->steady_events_per_sim);
      }
      os << "," << num(r.prof.T_bed.mean) << "," << num(r.prof.T_bed.se) << "," << num(r.dT_bed_rel)
         << "," << num(r.dT_bed_sigma) << "," << num(r.T_err) << "," << num(r.T_noise) << ","
         << num(r.n_err) << "," << num(r.n_noise) << "," << num(r.prof.h_cm.mean) << ","
         << num(r.prof.h_cm.se) << "," << num(r.dh_d0) << "," << num(r.dh_sigma) << ","
         << num(r.lambda_m.mean) << "," << num(r.lambda_m.se) << "," << r.lambda_m.n << ","
         << num(r.dlambda_rel) << "," << num(r.dlambda_sigma) << "," << num(r.dlambda_pooled_sigma)
         << "," << num(r.D_ok ? r.D.D_m2ps : kNaN) << "," << num(r.D_ok ? r.D.stderr_m2ps() : kNaN)
         << "," << (r.D_ok ? r.D.trials : 0) << "," << num(r.dD_rel) << "," << num(r.dD_sigma)
         << "," << clean(r.first_error.substr(0, 160)) << "\n";
    }
  });

  // --- profiles.csv
  an::write_csv_file((out / "profiles.csv").string(), [&](std::ostream& os) {
    os << "# vibrobed tradeoff-profiles csv v1\n";
    os << "# Bed profiles per setting (row of tradeoff.csv): y bin [y_lo_d0, y_lo_d0 + 1) above\n"
          "# the mean floor, number density n [disks per d0^2] and granular temperature T\n"
          "# [m^2/s^2], means over seeds with their standard errors. Bins no seed reached are\n"
          "# left out.\n";
    meta(os);
    os << "row,y_lo_d0,n_per_d0sq,n_stderr_per_d0sq,T_m2ps2,T_stderr_m2ps2\n";
    for (std::size_t s = 0; s < settings.size(); ++s) {
      const Result& r = results[s];
      for (std::size_t b = 0; b < r.prof.n.size(); ++b) {
        if (!(r.prof.n[b].mean > 0)) continue;
        os << s << "," << r.prof.bin_min + static_cast<int>(b) << "," << num(r.prof.n[b].mean)
           << "," << num(r.prof.n[b].se) << "," << num(r.prof.T[b].mean) << ","
           << num(r.prof.T[b].se) << "\n";
      }
    }
  });

  // --- runs.csv
  an::write_csv_file((out / "runs.csv").string(), [&](std::ostream& os) {
    os << "# vibrobed tradeoff-runs csv v1\n";
    os << "# Every run: setting row, kind (bed, wavelength, intruder), seed index and seed,\n"
          "# completed (0: stopped by the watchdog), simulated, wall and CPU seconds, events\n"
          "# by type, repairs, collapse-rule activations, energy balance error [J], lambda\n"
          "# (wavelength runs) [m], insertion time (intruder runs) [s], watchdog message.\n";
    meta(os);
    os << "row,kind,index,seed,completed,sim_s,wall_s,cpu_s,events,pair,floor,cell_crossing,"
          "other,stale,overlap_repairs,below_floor_repairs,floor_lifts,vcrit_activations,"
          "tc_activations,energy_error_J,lambda_m,inserted_at_s,error\n";
    for (const Run& r : runs) {
      const auto& e = r.stats.events;
      os << r.setting << "," << kind_name(r.kind) << "," << r.index << "," << r.seed << ","
         << (r.completed ? 1 : 0) << "," << num(r.sim_s) << "," << num(r.wall_s) << ","
         << num(r.cpu_s) << "," << e.total() << "," << e.pair << "," << e.floor << ","
         << e.cell_crossing << "," << e.other << "," << e.stale << "," << r.stats.overlap_repairs
         << "," << r.stats.below_floor_repairs << "," << r.stats.floor_lifts << ","
         << r.stats.vcrit_activations << "," << r.stats.tc_activations << ","
         << num(r.energy_error_J) << "," << num(r.lambda_m) << "," << num(r.inserted_at_s) << ","
         << clean(r.error.substr(0, 160)) << "\n";
    }
  });

  // --- text table
  std::string txt;
  txt += fmt::format("# {}\n", command);
  txt += fmt::format(
      "# machine: {}, {} hardware threads, {} jobs; load average before {}, "
      "after {}; total wall {:.0f} s\n",
      cpu_model(), std::thread::hardware_concurrency(), jobs, load_before, load_after, wall_total);
  txt += fmt::format(
      "# reference ({}): collapse.model={} v_crit={:g} m/s tc_s={:g} s floor_tolerance={:g} m "
      "watchdog={:g} v_rebound={:g} m/s\n",
      o.reference, model_name(ref.collapse), ref.v_crit_mps, ref.tc_s, ref.floor_tolerance_m,
      ref.max_events_per_disk_per_ms, ref.v_rebound_mps);
  txt += fmt::format(
      "# reference observables: T_bed = {:.4g} +- {:.2g} m^2/s^2, h_cm = {:.3f} +- {:.3f} d0, "
      "lambda = {:.2f} +- {:.2f} d0 ({} seeds), D = {:.4g} +- {:.2g} cm^2/s ({} trials)\n",
      ref_result.prof.T_bed.mean, ref_result.prof.T_bed.se, ref_result.prof.h_cm.mean,
      ref_result.prof.h_cm.se, ref_result.lambda_m.mean / d0, ref_result.lambda_m.se / d0,
      ref_result.lambda_m.n, ref_result.D_ok ? 1e4 * ref_result.D.D_m2ps : kNaN,
      ref_result.D_ok ? 1e4 * ref_result.D.stderr_m2ps() : kNaN,
      ref_result.D_ok ? ref_result.D.trials : 0);
  txt +=
      "# errors in %: profile errors are density-weighted relative RMS differences, the "
      "others relative differences of the mean;\n# (s) = one standard error of that "
      "difference (reference row: its own standard error; lambda: from the per-seed variance "
      "pooled over all settings);\n# stopped = runs stopped by the watchdog "
      "(bed/wavelength/intruder)\n";
  txt += fmt::format("{:<31} {:>9} {:>8} {:>8} {:>7} {:>8} {:>13} {:>13} {:>13} {:>13} {:>13}\n",
                     "setting", "stopped", "wall/sim", "cpu/sim", "kev/sim", "ss cpu",
                     "T(y) err (s)", "n(y) err (s)", "T_bed d (s)", "lambda d (s)", "D d (s)");
  for (std::size_t s = 0; s < settings.size(); ++s) {
    const Setting& st = settings[s];
    const Result& r = results[s];
    auto pair = [](double a, double b) { return pct(a) + " (" + pct(b) + ")"; };
    txt += fmt::format(
        "{:<31} {:>9} {:>8.3f} {:>8.3f} {:>7.0f} {:>8.3f} {:>13} {:>13} {:>13} {:>13} {:>13}\n",
        setting_label(st) + (st.same_as >= 0 ? " *" : ""),
        fmt::format("{}/{}/{}", r.bed.stopped, r.wave.stopped, r.intr.stopped), r.bed.wall_per_sim,
        r.bed.cpu_per_sim, r.bed.events_per_sim / 1e3, r.bed.steady_cpu_per_sim,
        pair(r.T_err, r.T_noise), pair(r.n_err, r.n_noise), pair(r.dT_bed_rel, r.dT_bed_sigma),
        pair(r.dlambda_rel, r.dlambda_pooled_sigma), pair(r.dD_rel, r.dD_sigma));
  }
  txt += "# * = identical knobs to an earlier row (its runs are reused)\n";
  txt += "# cost columns are the main bed's (N = " + std::to_string(ctx.bed.num_granules) +
         ", no intruder, " + fmt::format("{:g}", o.duration_s) +
         " s including the first landing; ss cpu = CPU s per sim s of its steady state);\n"
         "# tradeoff.csv has the wavelength and intruder runs'\n";
  {
    std::ofstream f(out / "tradeoff.txt");
    f << txt;
  }
  fmt::print("{}", txt);
}

}  // namespace vibrobed::experiment

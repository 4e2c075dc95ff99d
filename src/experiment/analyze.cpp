// `vibrobed analyze`: reads intruder trajectory files (bags from `vibrobed experiment` or
// recorded from the node; any registered storage backend),
// groups the trials by intruder type and computes the paper's observables with the ROS-free
// analysis library: the ensemble MSD (Fig. 2), D from the linear fit of Eq. 2 with a bootstrap
// standard error over trials, the power law of Eq. 8 (Fig. 3), the stability map of Eq. 9-10
// and the mean height of the intruder's bottom. Writes msd.csv, diffusion.csv, fit.csv,
// stability.csv and report.txt (the report is also printed).
#include "vibrobed/experiment/analyze.hpp"

#include <fmt/core.h>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "vibrobed/analysis/csv.hpp"
#include "vibrobed/analysis/diffusion_fit.hpp"
#include "vibrobed/analysis/msd.hpp"
#include "vibrobed/analysis/power_law_fit.hpp"
#include "vibrobed/analysis/stability.hpp"
#include "vibrobed/analysis/stats.hpp"
#include "vibrobed/experiment/atomic_output.hpp"
#include "vibrobed/experiment/bag_check.hpp"
#include "vibrobed/experiment/manifest.hpp"
#include "vibrobed/experiment/seed.hpp"
#include "vibrobed/experiment/trajectory.hpp"
#include "vibrobed/io/scene_loader.hpp"

namespace fs = std::filesystem;

namespace vibrobed::experiment {

namespace {

namespace an = vibrobed::analysis;

constexpr double kCm2PerM2 = 1e4;
// The paper's Eq. 8 fit (k in cm^2/s).
constexpr double kPaperK_cm2ps = 19.1, kPaperKErr_cm2ps = 2.8;
constexpr double kPaperAlpha = -0.74, kPaperAlphaErr = 0.07;
constexpr double kPaperBeta = 0.37, kPaperBetaErr = 0.06;

// One trial: a bag file, the trial field and the insertion time (a node bag may hold several
// insertions after resets).
using TrialKey = std::tuple<std::string, std::uint32_t, std::int64_t>;

struct TrialData {
  double mass_ratio = 0.0, diameter_ratio = 0.0;
  std::vector<double> t_s, x_m, bottom_m;
  double max_top_m = -1e300;  // highest point of the intruder over the trial
};

// Ratios are grouped after rounding to 1e-6.
using TypeKey = std::pair<std::int64_t, std::int64_t>;  // (mass, diameter) * 1e6
TypeKey type_key(double m, double d) {
  return {std::llround(m * 1e6), std::llround(d * 1e6)};
}

struct TypeData {
  double mass_ratio = 0.0, diameter_ratio = 0.0;
  std::vector<an::Trajectory> trajectories;
  std::vector<double> trial_bottom_m;  // per trial: mean bottom height over its life
};

// What the bags' run_info says about the scene (first bag that has one).
struct SceneInfo {
  bool found = false;
  std::string origin;
  double width_m = 0.0, granule_diameter_m = 0.0, frequency_hz = 0.0, gamma = 0.0, ceiling_m = 0.0;
  bool periodic_x = true;
  int mismatches = 0;  // bags whose scene geometry/vibration differs from the first
};

// The extensions of the registered storage backends: ".bag" (and ".h5" with H5MD).
std::string extension_list() {
  std::string list;
  for (const std::string& name : backend_names())
    list += (list.empty() ? "" : "/") + backend(name).extension;
  return list.empty() ? std::string("trajectory") : list;
}

std::vector<std::string> collect_files(const std::vector<std::string>& inputs) {
  std::vector<std::string> files;
  for (const std::string& in : inputs) {
    std::error_code ec;
    const fs::file_status st = fs::status(in, ec);
    if (ec || !fs::exists(st))
      throw std::runtime_error(fmt::format("analyze: {}: no such file or directory", in));
    if (fs::is_directory(st)) {
      std::vector<std::string> found;
      for (const auto& e :
           fs::recursive_directory_iterator(in, fs::directory_options::follow_directory_symlink)) {
        if (e.is_regular_file() && backend_for_file(e.path()) != nullptr)
          found.push_back(e.path().string());
      }
      std::sort(found.begin(), found.end());
      files.insert(files.end(), found.begin(), found.end());
    } else {
      files.push_back(in);
    }
  }
  std::sort(files.begin(), files.end());
  files.erase(std::unique(files.begin(), files.end()), files.end());
  if (files.empty()) {
    std::string list;
    for (const std::string& in : inputs) list += (list.empty() ? "" : ", ") + in;
    throw std::runtime_error(fmt::format("analyze: no {} files in {}", extension_list(), list));
  }
  return files;
}

void note_scene(SceneInfo& info, const std::string& bag, const std::string& yaml) {
  Scene s;
  try {
    s = load_scene_string(yaml, bag + ":run_info");
  } catch (const std::exception& e) {
    fmt::print(stderr, "analyze: warning: {}: run_info scene not readable ({}); ignored\n", bag,
               e.what());
    return;
  }
  if (!info.found) {
    info.found = true;
    info.origin = bag;
    info.width_m = s.width_m();
    info.granule_diameter_m = s.granule_diameter_m;
    info.frequency_hz = s.frequency_hz;
    info.gamma = s.gamma;
    info.ceiling_m = s.ceiling_m();
    info.periodic_x = s.periodic_x;
    return;
  }
  auto differs = [](double a, double b) {
    return std::abs(a - b) > 1e-9 * std::max(std::abs(a), std::abs(b));
  };
  if (differs(info.width_m, s.width_m()) ||
      differs(info.granule_diameter_m, s.granule_diameter_m) ||
      differs(info.frequency_hz, s.frequency_hz) || differs(info.gamma, s.gamma)) {
    ++info.mismatches;
  }
}

/// Why `path` must not be parsed, or "" when it may: where an experiment folder's manifest
/// (in the file's folder or one of the three above it) exists, the file must be listed there with
/// its SHA-256; a bag must then pass the structural check (rosbag's parser trusts record lengths).
std::string integrity_problem(const std::string& path,
                              std::map<fs::path, std::optional<Manifest>>& manifests) {
  const fs::path file = fs::absolute(path).lexically_normal();
  // The nearest manifest in the file's folder or up to three above (folder/bags/d1_m1/x.bag).
  fs::path folder = file;
  for (int up = 0; up < 4 && folder.has_relative_path(); ++up) {
    folder = folder.parent_path();
    auto it = manifests.find(folder);
    if (it == manifests.end()) {
      try {
        it = manifests.emplace(folder, Manifest::load(folder)).first;
      } catch (const std::exception& e) {
        return fmt::format("its folder's manifest is unreadable ({})", e.what());
      }
    }
    if (!it->second) continue;
    const std::string rel = file.lexically_relative(folder).generic_string();
    const fs::path where = folder / Manifest::kFileName;
    if (!it->second->trials.count(rel))
      return fmt::format("not listed in {} (an unfinished or foreign trial)", where.string());
    if (!it->second->verified(folder, rel))
      return fmt::format("SHA-256 or size differs from {}", where.string());
    break;  // the nearest manifest decides
  }
  if (file.extension() == ".bag") {
    const BagCheck c = check_bag_structure(file);
    if (!c.ok) return "cannot read bag: structural check: " + c.reason;
  }
  return "";
}

/// Reads one file's intruder samples into `trials` and its scene into `info`.
/// Returns the number of samples with present = true.
std::size_t read_file(const std::string& path, std::map<TrialKey, TrialData>& trials,
                      SceneInfo& info) {
  const StorageBackend* format = backend_for_file(path);
  if (format == nullptr)
    throw std::runtime_error(fmt::format("analyze: {}: not a {} file (formats in this build: {})",
                                         path, extension_list(), fmt::join(backend_names(), ", ")));
  TrajectoryFile file;
  try {
    file = format->make_reader()->read(path);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(fmt::format("analyze: {}", e.what()));
  }
  if (file.has_scene) note_scene(info, path, file.scene_yaml);
  std::size_t present = 0;
  for (const IntruderSample& s : file.samples) {
    if (!s.present) continue;  // the node's bags start before the insertion
    const TrialKey key{path, s.trial, std::llround(s.inserted_at_s * 1e9)};
    TrialData& tr = trials[key];
    if (tr.t_s.empty()) {
      tr.mass_ratio = s.mass_ratio;
      tr.diameter_ratio = s.diameter_ratio;
    } else if (type_key(tr.mass_ratio, tr.diameter_ratio) !=
               type_key(s.mass_ratio, s.diameter_ratio)) {
      throw std::runtime_error(
          fmt::format("analyze: {}: trial {} changes intruder type mid-trial", path, s.trial));
    }
    tr.t_s.push_back(s.t_s - s.inserted_at_s);
    tr.x_m.push_back(s.x_unwrapped_m);
    tr.bottom_m.push_back(s.bottom_height_m);
    tr.max_top_m = std::max(tr.max_top_m, 2.0 * s.y_m - s.bottom_height_m);
    ++present;
  }
  return present;
}

std::string cm2(double v_m2ps) {
  return fmt::format("{:.3f}", v_m2ps * kCm2PerM2);
}

an::FitRow paper_row() {
  an::FitRow row;
  row.label = "paper";
  row.fit.law = {kPaperK_cm2ps / kCm2PerM2, kPaperAlpha, kPaperBeta};
  row.fit.ln_k = std::log(row.fit.law.k);
  row.fit.k_stderr = kPaperKErr_cm2ps / kCm2PerM2;
  row.fit.ln_k_stderr = kPaperKErr_cm2ps / kPaperK_cm2ps;
  row.fit.alpha_stderr = kPaperAlphaErr;
  row.fit.beta_stderr = kPaperBetaErr;
  row.fit.r_squared = std::nan("");
  row.fit.reduced_chi_square = std::nan("");
  row.fit.n = 48;  // the paper's grid: 12 diameters x 4 masses
  return row;
}

std::string law_line(const an::PowerLawFit& f) {
  return fmt::format(
      "k = {:.2f} +- {:.2f} cm^2/s ({:.4g} +- {:.2g} m^2/s), alpha = {:.3f} +- {:.3f}, beta = "
      "{:.3f} +- {:.3f}",
      f.law.k * kCm2PerM2, f.k_stderr * kCm2PerM2, f.law.k, f.k_stderr, f.law.alpha, f.alpha_stderr,
      f.law.beta, f.beta_stderr);
}

/// Everything one analysis computes, phase by phase (read, per-type fits, laws, report).
struct Analysis {
  std::vector<std::string> bags;
  std::map<TrialKey, TrialData> trials;
  SceneInfo info;
  int empty_bags = 0;
  std::vector<std::pair<std::string, std::string>> skipped;  ///< file, reason
  double W = 0.0;
  double d0 = 0.0;
  double f_hz = 0.0;
  double lambda_m = 0.0;
  std::map<TypeKey, TypeData> types;
  double max_top_m = -1e300;
  std::vector<an::MsdRecord> msd_records;
  std::vector<an::DiffusionRow> rows;
  std::vector<std::string> problems;
  std::vector<an::DiffusionPoint> points;
  std::vector<std::string> excluded;
  std::vector<an::FitRow> fits;
  std::optional<an::PowerLawFit> law_fit;
  std::string law_error;
  std::optional<an::PowerLawFit> weighted_fit;
  std::string weighted_error;
  an::FitRow paper;
  std::vector<double> masses;
  std::vector<double> diameters;
  an::PowerLaw stab_law;
  an::StabilityMap smap;
  an::StabilityMap smap_paper;
};

/// Reads every trajectory file and the scene of the first one.
void read_inputs(const AnalyzeOptions& opt, Analysis& a) {
  if (!(opt.fit_end_s > opt.fit_start_s) || opt.fit_start_s < 0.0)
    throw std::invalid_argument(
        fmt::format("analyze: --fit-start {} / --fit-end {}: need 0 <= start < end",
                    opt.fit_start_s, opt.fit_end_s));
  a.bags = collect_files(opt.inputs);

  a.empty_bags = 0;
  std::map<fs::path, std::optional<Manifest>> manifests;
  for (const std::string& b : a.bags) {
    std::string problem = integrity_problem(b, manifests);
    std::size_t present = 0;
    if (problem.empty()) {
      std::map<TrialKey, TrialData> one;  // merged only when the whole file reads
      try {
        present = read_file(b, one, a.info);
        a.trials.merge(one);
      } catch (const std::runtime_error& e) {
        problem = e.what();
        const std::string prefix = "analyze: " + b + ": ";
        if (problem.rfind(prefix, 0) == 0) problem = problem.substr(prefix.size());
      }
    }
    if (!problem.empty()) {
      a.skipped.emplace_back(b, problem);
      continue;
    }
    if (present == 0) {
      ++a.empty_bags;
      fmt::print(stderr, "analyze: warning: {}: the intruder is never present; skipped\n", b);
    }
  }
  // One line when nothing can be analysed; else one line per skipped file, then the report.
  const auto first_skip = [&] {
    const auto& [file, reason] = a.skipped.front();
    return a.skipped.size() == 1
               ? fmt::format("{}: {}", file, reason)
               : fmt::format("{} files, first {}: {}", a.skipped.size(), file, reason);
  };
  if (opt.strict && !a.skipped.empty())
    throw std::runtime_error(fmt::format(
        "analyze: --strict: {} of {} file(s) failed the integrity check or could not be read ({})",
        a.skipped.size(), a.bags.size(), first_skip()));
  if (a.trials.empty()) {
    if (!a.skipped.empty()) throw std::runtime_error("analyze: " + first_skip());
    throw std::runtime_error("analyze: no intruder samples with present = true in any bag");
  }
  for (const auto& [file, reason] : a.skipped)
    fmt::print(stderr, "analyze: skipped: {}: {}\n", file, reason);
  fmt::print(stderr, "analyze: read {} bag(s), {} trial(s)\n", a.bags.size(), a.trials.size());

  a.W = a.info.found ? a.info.width_m : Scene{}.width_m();
  a.d0 = a.info.found ? a.info.granule_diameter_m : Scene{}.granule_diameter_m;
  a.f_hz = opt.frequency_hz > 0 ? opt.frequency_hz : (a.info.found ? a.info.frequency_hz : 10.0);
  a.lambda_m = opt.wavelength_m > 0 ? opt.wavelength_m : a.W;
}

/// Groups the trials by type; per type: MSD, D with its bootstrap error, bottom height.
void fit_types(const AnalyzeOptions& opt, Analysis& a) {
  // Group the trials by type.
  a.max_top_m = -1e300;
  for (auto& entry : a.trials) {
    const TrialData& tr = entry.second;
    a.max_top_m = std::max(a.max_top_m, tr.max_top_m);
    TypeData& ty = a.types[type_key(tr.mass_ratio, tr.diameter_ratio)];
    ty.mass_ratio = tr.mass_ratio;
    ty.diameter_ratio = tr.diameter_ratio;
    // Samples in time order (a node's bag is time ordered already).
    std::vector<std::size_t> idx(tr.t_s.size());
    for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = i;
    std::stable_sort(idx.begin(), idx.end(),
                     [&](std::size_t a, std::size_t b) { return tr.t_s[a] < tr.t_s[b]; });
    an::Trajectory traj;
    an::RunningStats bottom;
    for (std::size_t i : idx) {
      traj.push_back({tr.t_s[i], tr.x_m[i]});
      if (tr.t_s[i] >= opt.height_start_s - 1e-9) bottom.add(tr.bottom_m[i]);
    }
    ty.trajectories.push_back(std::move(traj));
    if (bottom.count() > 0) ty.trial_bottom_m.push_back(bottom.mean());
  }

  // Per type: MSD, D with bootstrap, bottom height.
  std::uint64_t type_index = 0;
  for (auto& [key, ty] : a.types) {
    an::DiffusionRow row;
    row.mass_ratio = ty.mass_ratio;
    row.diameter_ratio = ty.diameter_ratio;
    row.mean_bottom_height_m = an::mean(ty.trial_bottom_m);
    row.bottom_height_stderr_m = an::standard_error(ty.trial_bottom_m);
    const std::string name =
        fmt::format("m/m0 = {:g}, d/d0 = {:g}", ty.mass_ratio, ty.diameter_ratio);
    try {
      an::MsdRecord rec{ty.mass_ratio, ty.diameter_ratio,
                        an::mean_square_displacement(ty.trajectories)};
      a.msd_records.push_back(std::move(rec));
      row.fit = an::fit_diffusion(ty.trajectories, opt.fit_start_s, opt.fit_end_s,
                                  bootstrap_seed(opt.seed, ++type_index), opt.bootstrap);
    } catch (const std::invalid_argument& e) {
      a.problems.push_back(fmt::format("{}: no diffusion fit ({})", name, e.what()));
      row.fit.D_m2ps = row.fit.slope_m2ps = row.fit.intercept_m2 = std::nan("");
      row.fit.D_fit_stderr_m2ps = row.fit.D_bootstrap_stderr_m2ps = row.fit.r_squared =
          std::nan("");
      row.fit.trials = static_cast<int>(ty.trajectories.size());
      row.fit.t_start_s = opt.fit_start_s;
      row.fit.t_end_s = opt.fit_end_s;
    }
    a.rows.push_back(row);
  }
}

/// The power law over the types that qualify, and the stability maps.
void fit_laws(const AnalyzeOptions& opt, Analysis& a) {
  // Power law over the types with enough trials and D > 0.
  for (const an::DiffusionRow& r : a.rows) {
    const std::string name =
        fmt::format("m/m0 = {:g}, d/d0 = {:g}", r.mass_ratio, r.diameter_ratio);
    if (r.fit.trials < opt.min_trials) {
      a.excluded.push_back(
          fmt::format("{} ({} trials < --min-trials {})", name, r.fit.trials, opt.min_trials));
    } else if (!(std::isfinite(r.fit.D_m2ps) && r.fit.D_m2ps > 0.0)) {
      a.excluded.push_back(fmt::format("{} (D = {:.4g} m^2/s, not > 0)", name, r.fit.D_m2ps));
    } else if (r.diameter_ratio < opt.law_min_diameter - 1e-9) {
      a.excluded.push_back(
          fmt::format("{} (d/d0 < --law-min-diameter {:g})", name, opt.law_min_diameter));
    } else {
      a.points.push_back(
          {r.mass_ratio, r.diameter_ratio, r.fit.D_m2ps, r.fit.D_bootstrap_stderr_m2ps});
    }
  }
  try {
    a.law_fit = an::fit_power_law(a.points);
    a.fits.push_back({"unweighted", *a.law_fit});
  } catch (const std::invalid_argument& e) {
    a.law_error = e.what();
  }
  try {
    an::PowerLawOptions wopt;
    wopt.weighted = true;
    a.weighted_fit = an::fit_power_law(a.points, wopt);
    a.fits.push_back({"weighted", *a.weighted_fit});
  } catch (const std::invalid_argument& e) {
    a.weighted_error = e.what();
  }
  a.paper = paper_row();
  a.fits.push_back(a.paper);

  // Stability map (Eq. 9-10) with the fitted law (the paper's when the fit failed).
  std::set<double> mset, dset;
  for (const an::DiffusionRow& r : a.rows) {
    mset.insert(r.mass_ratio);
    dset.insert(r.diameter_ratio);
  }
  a.masses.assign(mset.begin(), mset.end());
  a.diameters.assign(dset.begin(), dset.end());
  a.stab_law = a.law_fit ? a.law_fit->law : a.paper.fit.law;
  a.smap = an::stability_map(a.stab_law, a.f_hz, a.lambda_m, a.masses, a.diameters);
  a.smap_paper = an::stability_map(a.paper.fit.law, a.f_hz, a.lambda_m, a.masses, a.diameters);
}

/// msd.csv, diffusion.csv, fit.csv, stability.csv.
void write_tables(const AnalyzeOptions& opt, Analysis& a) {
  // Files.
  fs::create_directories(opt.out);
  const fs::path out(opt.out);
  an::write_csv_file((out / "msd.csv").string(),
                     [&](std::ostream& os) { an::write_msd_csv(os, a.msd_records, a.W); });
  an::write_csv_file((out / "diffusion.csv").string(),
                     [&](std::ostream& os) { an::write_diffusion_csv(os, a.rows, a.d0, a.W); });
  an::write_csv_file((out / "fit.csv").string(),
                     [&](std::ostream& os) { an::write_fit_csv(os, a.fits); });
  an::write_csv_file((out / "stability.csv").string(),
                     [&](std::ostream& os) { an::write_stability_csv(os, a.smap); });
}

/// The report (report.txt and stdout).
std::string make_report(const AnalyzeOptions& opt, Analysis& a) {
  // Report.
  std::string rep;
  auto line = [&rep](const std::string& s) { rep += s + "\n"; };
  line("vibrobed analyze report");
  line(fmt::format("bags: {} ({} without a present intruder), trials: {}, intruder types: {}",
                   a.bags.size(), a.empty_bags, a.trials.size(), a.types.size()));
  if (!a.skipped.empty()) {
    line(fmt::format("SKIPPED {} file(s) that failed the integrity check or could not be read:",
                     a.skipped.size()));
    for (const auto& [file, reason] : a.skipped) line(fmt::format("  {}: {}", file, reason));
  }
  if (a.info.found) {
    line(
        fmt::format("scene (run_info of {}): W = {:.4g} m = {:g} d0, d0 = {:.4g} m, f = {:g} Hz, "
                    "Gamma = {:g}, {}",
                    a.info.origin, a.W, a.W / a.d0, a.d0, a.info.frequency_hz, a.info.gamma,
                    a.info.periodic_x ? "periodic" : "aperiodic"));
    if (a.info.mismatches > 0)
      line(fmt::format("WARNING: {} bag(s) have a different W, d0, f or Gamma than that one",
                       a.info.mismatches));
  } else {
    line(fmt::format(
        "no run_info in the bags: assuming the default scene, W = {:.4g} m, d0 = {:.4g} m", a.W,
        a.d0));
  }
  line(
      fmt::format("D from MSD = 2 D t + b on t in [{:g}, {:g}] s since insertion (Eq. 2); D "
                  "stderr: bootstrap over "
                  "trials, {} resamples, seed {}",
                  opt.fit_start_s, opt.fit_end_s, opt.bootstrap, opt.seed));
  line(
      fmt::format("bottom height: intruder's lowest point above the mean floor, averaged over t >= "
                  "{:g} s of each "
                  "trial's life, then mean +- stderr over trials",
                  opt.height_start_s));
  line("");
  line(fmt::format("{:>6} {:>6} {:>6} {:>12} {:>10} {:>10} {:>7} {:>11} {:>9}", "m/m0", "d/d0",
                   "trials", "D [cm^2/s]", "+- boot", "+- OLS", "R^2", "bottom/d0", "+-"));
  for (const an::DiffusionRow& r : a.rows) {
    line(fmt::format(
        "{:>6g} {:>6g} {:>6d} {:>12.4f} {:>10.4f} {:>10.4f} {:>7.3f} {:>11.2f} {:>9.2f}",
        r.mass_ratio, r.diameter_ratio, r.fit.trials, r.fit.D_m2ps * kCm2PerM2,
        r.fit.D_bootstrap_stderr_m2ps * kCm2PerM2, r.fit.D_fit_stderr_m2ps * kCm2PerM2,
        r.fit.r_squared, r.mean_bottom_height_m / a.d0, r.bottom_height_stderr_m / a.d0));
  }
  for (const std::string& p : a.problems) line("problem: " + p);
  line("");
  line(fmt::format(
      "Power law D = k (m/m0)^alpha (d/d0)^beta (Eq. 8), least squares in ln D over {} type(s)",
      a.points.size()));
  if (!a.excluded.empty()) {
    line(fmt::format("excluded from the fit ({}):", a.excluded.size()));
    for (const std::string& e : a.excluded) line("  " + e);
  }
  if (a.law_fit) {
    line("  fit (unweighted):  " + law_line(*a.law_fit) +
         fmt::format(", R^2 = {:.3f}, s^2(ln D) = {:.4f}, n = {}", a.law_fit->r_squared,
                     a.law_fit->reduced_chi_square, a.law_fit->n));
  } else {
    line("  fit (unweighted): not possible: " + a.law_error);
  }
  if (a.weighted_fit) {
    line("  fit (weighted by bootstrap stderr, errors scaled by reduced chi^2): " +
         law_line(*a.weighted_fit) +
         fmt::format(", reduced chi^2 = {:.3f}", a.weighted_fit->reduced_chi_square));
  } else {
    line("  fit (weighted): not possible: " + a.weighted_error);
  }
  line("  paper:             " + law_line(a.paper.fit));
  if (a.law_fit) {
    auto sig = [](double a, double ea, double b, double eb) {
      return std::abs(a - b) / std::hypot(ea, eb);
    };
    line(fmt::format(
        "  difference from the paper in combined standard errors: k {:.1f}, alpha "
        "{:.1f}, beta {:.1f}",
        sig(a.law_fit->law.k, a.law_fit->k_stderr, a.paper.fit.law.k, a.paper.fit.k_stderr),
        sig(a.law_fit->law.alpha, a.law_fit->alpha_stderr, kPaperAlpha, kPaperAlphaErr),
        sig(a.law_fit->law.beta, a.law_fit->beta_stderr, kPaperBeta, kPaperBetaErr)));
    line(
        fmt::format("  tossing theory alpha = -0.5, beta = 0.5: fitted alpha is {:.1f} sigma, beta "
                    "{:.1f} sigma away",
                    std::abs(a.law_fit->law.alpha + 0.5) / a.law_fit->alpha_stderr,
                    std::abs(a.law_fit->law.beta - 0.5) / a.law_fit->beta_stderr));
  }
  line("");
  // Bottom height saturation (paper: ~25 d0 for d_I >= 5 d0).
  {
    an::RunningStats sat;
    std::string per_mass;
    for (double m : a.masses) {
      an::RunningStats s;
      for (const an::DiffusionRow& r : a.rows)
        if (r.mass_ratio == m && r.diameter_ratio >= 5.0 - 1e-9 &&
            std::isfinite(r.mean_bottom_height_m)) {
          s.add(r.mean_bottom_height_m / a.d0);
          sat.add(r.mean_bottom_height_m / a.d0);
        }
      if (s.count() > 0)
        per_mass += fmt::format("{}m/m0 = {:g}: {:.2f}", per_mass.empty() ? "" : ", ", m, s.mean());
    }
    if (sat.count() > 0) {
      line(
          fmt::format("Bottom height for d_I >= 5 d0 (paper: saturates at ~25 d0): mean over types "
                      "{:.2f} d0 (type "
                      "spread {:.2f} d0); {}",
                      sat.mean(), sat.count() > 1 ? sat.stddev() : 0.0, per_mass));
    } else {
      line("Bottom height for d_I >= 5 d0: no such types");
    }
  }
  if (a.info.found) {
    line(
        fmt::format("Highest intruder top over all trials: {:.1f} d0 above the mean floor (ceiling "
                    "at {:g} d0{})",
                    a.max_top_m / a.d0, a.info.ceiling_m / a.d0,
                    a.max_top_m < a.info.ceiling_m - 1e-9 ? ": never touched" : ": TOUCHED"));
  }
  line("");
  line(fmt::format(
      "Stability (Eq. 9 as derived, D <= f lambda^2 / 8; the paper prints f lambda / 8, which is "
      "not a "
      "diffusivity): f = {:g} Hz{}, lambda = {:.4g} m = {:g} d0{}",
      a.f_hz, opt.frequency_hz > 0 ? "" : (a.info.found ? " (from run_info)" : " (default)"),
      a.lambda_m, a.lambda_m / a.d0,
      opt.wavelength_m > 0 ? "" : " (default: W, the fundamental mode of the periodic box)"));
  line(
      fmt::format("  D_max = {} cm^2/s; Eq. 10: f lambda^2 / ((m/m0)^alpha (d/d0)^beta) >= 8 k = "
                  "{} cm^2/s ({} law)",
                  cm2(a.smap.D_max_m2ps), cm2(an::stability_threshold(a.stab_law.k)),
                  a.law_fit ? "fitted" : "paper's"));
  auto describe = [&](const an::StabilityMap& map, const char* which) {
    int n_stable = 0;
    for (Eigen::Index i = 0; i < map.stable.rows(); ++i)
      for (Eigen::Index j = 0; j < map.stable.cols(); ++j) n_stable += map.stable(i, j) ? 1 : 0;
    std::string b;
    for (const an::StabilityBoundary& sb : map.boundary) {
      const char* side = sb.side == an::StableSide::kBelow        ? "d/d0 <= "
                         : sb.side == an::StableSide::kAbove      ? "d/d0 >= "
                         : sb.side == an::StableSide::kEverywhere ? "every d"
                                                                  : "no d";
      b += fmt::format("{}m/m0 = {:g}: {}", b.empty() ? "" : "; ", sb.mass_ratio, side);
      if (sb.side == an::StableSide::kBelow || sb.side == an::StableSide::kAbove)
        b += fmt::format("{:.3g}", sb.diameter_ratio);
    }
    line(fmt::format("  {} law: {} of {} grid types predicted stable; stable where {}", which,
                     n_stable, map.stable.size(), b));
  };
  describe(a.smap, a.law_fit ? "fitted" : "paper's");
  if (a.law_fit) describe(a.smap_paper, "paper's");
  {
    int measured_stable = 0, measured = 0;
    for (const an::DiffusionRow& r : a.rows)
      if (std::isfinite(r.fit.D_m2ps)) {
        ++measured;
        measured_stable += an::is_stable(r.fit.D_m2ps, a.f_hz, a.lambda_m) ? 1 : 0;
      }
    line(fmt::format("  measured D: {} of {} types satisfy D <= D_max", measured_stable, measured));
  }
  line("");
  line(fmt::format("files: {}/{{msd,diffusion,fit,stability}}.csv, report.txt (CSV in SI units)",
                   opt.out));
  return rep;
}

}  // namespace

void analyze_ensemble(const AnalyzeOptions& opt) {
  if (opt.out.empty()) throw std::invalid_argument("analyze: --out: empty folder name");
  Analysis a;
  read_inputs(opt, a);
  fit_types(opt, a);
  fit_laws(opt, a);
  // Everything goes into a temporary sibling first, then replaces opt.out as a whole.
  AnalyzeOptions staged = opt;
  staged.out = make_temp_sibling(opt.out).string();
  std::string rep;
  try {
    write_tables(staged, a);
    rep = make_report(opt, a);
    const fs::path report = fs::path(staged.out) / "report.txt";
    std::ofstream os(report);
    os << rep;
    os.close();
    if (!os)
      throw std::runtime_error(fmt::format("cannot write '{}' (disk full?)", report.string()));
    publish_folder(staged.out, opt.out,
                   {"msd.csv", "diffusion.csv", "fit.csv", "stability.csv", "report.txt"},
                   "report.txt");
  } catch (...) {
    std::error_code ec;
    fs::remove_all(staged.out, ec);
    throw;
  }
  fmt::print("{}", rep);
}

}  // namespace vibrobed::experiment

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
#include <limits>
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
#include "vibrobed/analysis/immobilization.hpp"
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

// One trial of one intruder: a file, the trial field, the intruder's id and its insertion
// time (a node bag may hold several insertions after resets).
using TrialKey = std::tuple<std::string, std::uint32_t, std::int32_t, std::int64_t>;

struct TrialData {
  double mass_ratio = 0.0, diameter_ratio = 0.0;
  std::int32_t id = 0;
  std::vector<double> t_s, x_m, bottom_m;
  std::vector<double> t_abs_s;  // simulated time of each sample (segments)
  double max_top_m = -1e300;    // highest point of the intruder over the trial
};

// A protocol segment of one file: a maximal interval [t_start, t_end) over which the recorded
// vibration (f, Gamma, A, A_x, f_x, ramping) is constant.
struct Segment {
  int index = 0;
  double t_start_s = 0.0, t_end_s = std::numeric_limits<double>::infinity();
  VibrationState vibration;
  bool from_run_info = false;  // the file has no ~vibration: the scene's start-up values
};

// Samples within this of a segment's start belong to it (bags stamp in integer ns).
constexpr double kSegmentTolerance_s = 2e-9;

bool same_vibration(const VibrationState& a, const VibrationState& b) {
  const auto eq = [](double x, double y) {
    return x == y || std::abs(x - y) <= 1e-12 * std::max(std::abs(x), std::abs(y));
  };
  return eq(a.frequency_hz, b.frequency_hz) && eq(a.gamma, b.gamma) &&
         eq(a.amplitude_m, b.amplitude_m) &&
         eq(a.horizontal_amplitude_m, b.horizontal_amplitude_m) &&
         eq(a.horizontal_frequency_hz, b.horizontal_frequency_hz) && a.ramping == b.ramping;
}

// The segments of one file: from its ~vibration records, else one from its scene.
std::vector<Segment> segments_of(const TrajectoryFile& file, const std::string& path,
                                 std::vector<std::string>& notes) {
  std::vector<Segment> out;
  if (file.vibration.empty()) {
    Scene sc;
    bool protocol = false;
    if (file.has_scene) {
      try {
        sc = load_scene_string(file.scene_yaml, path + ":run_info");
        protocol = !sc.protocol.empty();
      } catch (const std::exception&) {
      }
    }
    Segment g;
    g.from_run_info = true;
    g.t_start_s = 0.0;
    g.vibration.frequency_hz = sc.frequency_hz;
    g.vibration.gamma = sc.gamma;
    g.vibration.amplitude_m = sc.amplitude_m();
    g.vibration.horizontal_amplitude_m = sc.horizontal_amplitude_m;
    g.vibration.horizontal_frequency_hz = sc.horizontal_frequency_hz;
    out.push_back(g);
    if (protocol)
      notes.push_back(fmt::format(
          "{}: the scene has a vibration.protocol but the file holds no ~vibration messages: "
          "one segment with the start-up f and Gamma",
          path));
    return out;
  }
  std::vector<VibrationRecord> recs = file.vibration;
  std::stable_sort(
      recs.begin(), recs.end(),
      [](const VibrationRecord& a, const VibrationRecord& b) { return a.t_s < b.t_s; });
  for (const VibrationRecord& r : recs) {
    if (!out.empty() && same_vibration(out.back().vibration, r.state)) continue;
    if (!out.empty() && r.t_s <= out.back().t_start_s + kSegmentTolerance_s) {
      out.back().vibration = r.state;  // two changes at one instant: the later holds
      continue;
    }
    if (!out.empty()) out.back().t_end_s = r.t_s;
    Segment g;
    g.index = static_cast<int>(out.size());
    g.t_start_s = out.empty() ? std::min(0.0, r.t_s) : r.t_s;
    g.vibration = r.state;
    out.push_back(g);
  }
  return out;
}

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

// Per-id groups: (id, type); per-segment groups: the segment's times and vibration, and the
// type. Keys are rounded like type_key.
using IdKey = std::pair<std::int32_t, TypeKey>;
using SegmentKey = std::tuple<int, std::int64_t, std::int64_t, std::int64_t, std::int64_t,
                              std::int64_t, std::int64_t, bool, TypeKey>;
SegmentKey segment_key(const Segment& g, const TypeKey& type) {
  const auto r = [](double v, double scale) {
    return std::isfinite(v) ? std::llround(v * scale) : std::numeric_limits<std::int64_t>::max();
  };
  return {g.index,
          r(g.t_start_s, 1e9),
          r(g.t_end_s, 1e9),
          r(g.vibration.frequency_hz, 1e9),
          r(g.vibration.gamma, 1e9),
          r(g.vibration.horizontal_amplitude_m, 1e12),
          r(g.vibration.horizontal_frequency_hz, 1e9),
          g.vibration.ramping,
          type};
}

struct GroupData {
  std::int32_t id = 0;
  Segment segment;
  TypeData data;
  double longest_s = 0.0;  // longest piece (segments: the fit window ends there at the latest)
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

/// Reads one file's intruder samples into `trials`, its scene into `info` and its protocol
/// segments into `segments`. Returns the number of samples with present = true.
std::size_t read_file(const std::string& path, std::map<TrialKey, TrialData>& trials,
                      SceneInfo& info, std::vector<Segment>& segments,
                      std::vector<std::string>& notes) {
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
  segments = segments_of(file, path, notes);
  std::size_t present = 0;
  for (const IntruderSample& s : file.samples) {
    if (!s.present) continue;  // the node's bags start before the insertion
    const std::int32_t id = std::max<std::int32_t>(s.id, 0);  // -1: an old single intruder
    const TrialKey key{path, s.trial, id, std::llround(s.inserted_at_s * 1e9)};
    TrialData& tr = trials[key];
    if (tr.t_s.empty()) {
      tr.mass_ratio = s.mass_ratio;
      tr.diameter_ratio = s.diameter_ratio;
      tr.id = id;
    } else if (type_key(tr.mass_ratio, tr.diameter_ratio) !=
               type_key(s.mass_ratio, s.diameter_ratio)) {
      throw std::runtime_error(fmt::format(
          "analyze: {}: trial {}, intruder {} changes type mid-trial", path, s.trial, id));
    }
    tr.t_s.push_back(s.t_s - s.inserted_at_s);
    tr.t_abs_s.push_back(s.t_s);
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
  std::map<std::string, std::vector<Segment>> segments;  ///< by file
  std::vector<std::string> segment_notes;
  std::map<IdKey, GroupData> ids;
  std::map<SegmentKey, GroupData> segment_groups;
  std::vector<an::KeyedMsdRecord> id_msd, segment_msd;
  std::vector<an::KeyedDiffusionRow> id_rows, segment_rows;
  std::vector<std::string> id_problems, segment_problems;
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
  /// Held by a trough (+-lambda/4 over the fit window), per type in the order of `types`.
  struct Immobile {
    double mass_ratio = 0.0, diameter_ratio = 0.0;
    an::ImmobileFraction held;
    int not_covered = 0;  ///< trajectories too short for the window (not counted)
  };
  std::vector<Immobile> immobile;
  an::HoldWindow hold;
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
      std::vector<Segment> segments;
      std::vector<std::string> notes;
      try {
        present = read_file(b, one, a.info, segments, notes);
        a.trials.merge(one);
        a.segments[b] = std::move(segments);
        a.segment_notes.insert(a.segment_notes.end(), notes.begin(), notes.end());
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

/// MSD, D with its bootstrap error and the bottom height of one group of trajectories, fitted
/// on [fit_start_s, fit_end_s]; a group that cannot be fitted gets NaN and a problem line.
an::DiffusionRow fit_group(const AnalyzeOptions& opt, const TypeData& ty, double fit_end_s,
                           std::uint64_t seed, const std::string& name,
                           std::optional<an::MsdRecord>& msd, std::vector<std::string>& problems) {
  an::DiffusionRow row;
  row.mass_ratio = ty.mass_ratio;
  row.diameter_ratio = ty.diameter_ratio;
  row.mean_bottom_height_m = an::mean(ty.trial_bottom_m);
  row.bottom_height_stderr_m = an::standard_error(ty.trial_bottom_m);
  try {
    msd = an::MsdRecord{ty.mass_ratio, ty.diameter_ratio,
                        an::mean_square_displacement(ty.trajectories)};
    if (!(fit_end_s > opt.fit_start_s))
      throw std::invalid_argument(
          fmt::format("the window [{:g}, {:g}] s is empty: the longest piece lasts {:g} s",
                      opt.fit_start_s, opt.fit_end_s, fit_end_s));
    row.fit = an::fit_diffusion(ty.trajectories, opt.fit_start_s, fit_end_s, seed, opt.bootstrap);
  } catch (const std::invalid_argument& e) {
    problems.push_back(fmt::format("{}: no diffusion fit ({})", name, e.what()));
    row.fit.D_m2ps = row.fit.slope_m2ps = row.fit.intercept_m2 = std::nan("");
    row.fit.D_fit_stderr_m2ps = row.fit.D_bootstrap_stderr_m2ps = row.fit.r_squared = std::nan("");
    row.fit.trials = static_cast<int>(ty.trajectories.size());
    row.fit.t_start_s = opt.fit_start_s;
    row.fit.t_end_s = fit_end_s;
  }
  return row;
}

/// One trajectory (times from `t0`) and its mean bottom height over t - t0 >= height_start_s.
void add_piece(const AnalyzeOptions& opt, const TrialData& tr, const std::vector<std::size_t>& idx,
               double t0, TypeData& ty) {
  an::Trajectory traj;
  an::RunningStats bottom;
  for (std::size_t i : idx) {
    const double t = tr.t_s[i] - t0;
    traj.push_back({t, tr.x_m[i]});
    if (t >= opt.height_start_s - 1e-9) bottom.add(tr.bottom_m[i]);
  }
  if (traj.empty()) return;
  ty.mass_ratio = tr.mass_ratio;
  ty.diameter_ratio = tr.diameter_ratio;
  ty.trajectories.push_back(std::move(traj));
  if (bottom.count() > 0) ty.trial_bottom_m.push_back(bottom.mean());
}

/// Groups the trials by type, by intruder id and by protocol segment; per group: MSD, D with
/// its bootstrap error, bottom height.
void fit_types(const AnalyzeOptions& opt, Analysis& a) {
  a.max_top_m = -1e300;
  for (auto& entry : a.trials) {
    const TrialData& tr = entry.second;
    a.max_top_m = std::max(a.max_top_m, tr.max_top_m);
    const TypeKey tk = type_key(tr.mass_ratio, tr.diameter_ratio);
    // Samples in time order (a node's bag is time ordered already).
    std::vector<std::size_t> idx(tr.t_s.size());
    for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = i;
    std::stable_sort(idx.begin(), idx.end(),
                     [&](std::size_t a, std::size_t b) { return tr.t_s[a] < tr.t_s[b]; });
    add_piece(opt, tr, idx, 0.0, a.types[tk]);
    GroupData& byid = a.ids[{tr.id, tk}];
    byid.id = tr.id;
    add_piece(opt, tr, idx, 0.0, byid.data);
    // Per segment: the samples in [start, end), times from the first of them.
    for (const Segment& g : a.segments[std::get<0>(entry.first)]) {
      std::vector<std::size_t> in;
      for (std::size_t i : idx)
        if (tr.t_abs_s[i] >= g.t_start_s - kSegmentTolerance_s &&
            tr.t_abs_s[i] < g.t_end_s - kSegmentTolerance_s)
          in.push_back(i);
      if (in.empty()) continue;
      GroupData& seg = a.segment_groups[segment_key(g, tk)];
      seg.segment = g;
      seg.longest_s = std::max(seg.longest_s, tr.t_s[in.back()] - tr.t_s[in.front()]);
      add_piece(opt, tr, in, tr.t_s[in.front()], seg.data);
    }
  }

  // Per type: MSD, D with bootstrap, bottom height.
  std::uint64_t type_index = 0;
  for (auto& [key, ty] : a.types) {
    const std::string name =
        fmt::format("m/m0 = {:g}, d/d0 = {:g}", ty.mass_ratio, ty.diameter_ratio);
    std::optional<an::MsdRecord> msd;
    a.rows.push_back(fit_group(opt, ty, opt.fit_end_s, bootstrap_seed(opt.seed, ++type_index), name,
                               msd, a.problems));
    if (msd) a.msd_records.push_back(std::move(*msd));
  }
  // Held by a trough: the paper's +-lambda/4 criterion measured per trial over the fit window;
  // the trough is the mean x over the window's first pattern period 2/f.
  a.hold = {opt.fit_start_s, opt.fit_end_s,
            std::min(2.0 / a.f_hz, opt.fit_end_s - opt.fit_start_s)};
  for (auto& [key, ty] : a.types) {
    Analysis::Immobile im;
    im.mass_ratio = ty.mass_ratio;
    im.diameter_ratio = ty.diameter_ratio;
    std::vector<an::Excursion> ex;
    for (const an::Trajectory& traj : ty.trajectories) {
      try {
        ex.push_back(an::hold_excursion(traj, a.hold));
      } catch (const std::invalid_argument&) {
        ++im.not_covered;
      }
    }
    im.held = an::immobile_fraction(ex, 0.25 * a.lambda_m);
    a.immobile.push_back(im);
  }
  // Per id and per segment, with bootstrap seeds of their own (the per-type ones unchanged).
  std::uint64_t index = 0;
  for (auto& [key, g] : a.ids) {
    const std::string name = fmt::format("id {}, m/m0 = {:g}, d/d0 = {:g}", g.id, g.data.mass_ratio,
                                         g.data.diameter_ratio);
    std::optional<an::MsdRecord> msd;
    const an::DiffusionRow row =
        fit_group(opt, g.data, opt.fit_end_s, bootstrap_seed(opt.seed, 1000000 + ++index), name,
                  msd, a.id_problems);
    const std::vector<double> k{static_cast<double>(g.id)};
    if (msd) a.id_msd.push_back({k, std::move(*msd)});
    a.id_rows.push_back({k, row});
  }
  index = 0;
  for (auto& [key, g] : a.segment_groups) {
    const VibrationState& v = g.segment.vibration;
    const std::string name =
        fmt::format("segment {} (from {:g} s, f = {:g} Hz, Gamma = {:g}), m/m0 = {:g}, d/d0 = {:g}",
                    g.segment.index, g.segment.t_start_s, v.frequency_hz, v.gamma,
                    g.data.mass_ratio, g.data.diameter_ratio);
    std::optional<an::MsdRecord> msd;
    // The window is cut at the longest piece: a segment may be shorter than the paper's 1.4 s.
    const double end = std::min(opt.fit_end_s, g.longest_s + 1e-9);
    const an::DiffusionRow row =
        fit_group(opt, g.data, end, bootstrap_seed(opt.seed, 2000000 + ++index), name, msd,
                  a.segment_problems);
    const std::vector<double> k{static_cast<double>(g.segment.index),
                                g.segment.t_start_s,
                                g.segment.t_end_s,
                                v.frequency_hz,
                                v.gamma,
                                v.amplitude_m,
                                v.horizontal_amplitude_m,
                                v.horizontal_frequency_hz,
                                v.ramping ? 1.0 : 0.0,
                                g.segment.from_run_info ? 1.0 : 0.0};
    if (msd) a.segment_msd.push_back({k, std::move(*msd)});
    a.segment_rows.push_back({k, row});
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
  an::write_csv_file((out / "immobile.csv").string(), [&](std::ostream& os) {
    os << "# vibrobed immobile csv v1\n"
       << "# held by a trough: a trial is immobilized when |x(t) - x_ref| <= lambda/4 over the "
          "whole hold window (t since insertion in [hold_start_s, hold_end_s]); x_ref = mean "
          "unwrapped x over [hold_start_s, hold_start_s + ref_s]; interval: Wilson 95 %; "
          "not_covered: trials too short for the window (not counted)\n"
       << "mass_ratio,diameter_ratio,trials,immobilized,fraction,lo95,hi95,"
          "median_max_excursion_m,not_covered,lambda_m,half_width_m,hold_start_s,hold_end_s,"
          "ref_s\n";
    for (const Analysis::Immobile& im : a.immobile)
      os << fmt::format(
          "{:g},{:g},{},{},{:.6g},{:.6g},{:.6g},{:.6g},{},{:.6g},{:.6g},{:g},{:g},{:g}\n",
          im.mass_ratio, im.diameter_ratio, im.held.trials, im.held.immobilized, im.held.fraction,
          im.held.lo95, im.held.hi95, im.held.median_excursion_m, im.not_covered, a.lambda_m,
          0.25 * a.lambda_m, a.hold.start_s, a.hold.end_s, a.hold.ref_s);
  });
  const std::vector<std::string> id_key{"id"};
  an::write_csv_file((out / "msd_by_id.csv").string(), [&](std::ostream& os) {
    an::write_keyed_msd_csv(os, "msd_by_id",
                            "msd.csv per intruder id (Engine ids 0, 1, ...: the scene's list "
                            "first) and type; t_s since the intruder's insertion",
                            id_key, a.id_msd, a.W);
  });
  an::write_csv_file((out / "diffusion_by_id.csv").string(), [&](std::ostream& os) {
    an::write_keyed_diffusion_csv(
        os, "diffusion_by_id",
        "diffusion.csv per intruder id and type (bootstrap seeds of their own)", id_key, a.id_rows,
        a.d0, a.W);
  });
  const std::vector<std::string> seg_key{"segment",
                                         "t_start_s",
                                         "t_end_s",
                                         "frequency_hz",
                                         "gamma",
                                         "amplitude_m",
                                         "horizontal_amplitude_m",
                                         "horizontal_frequency_hz",
                                         "ramping",
                                         "from_run_info"};
  an::write_csv_file((out / "msd_by_segment.csv").string(), [&](std::ostream& os) {
    an::write_keyed_msd_csv(
        os, "msd_by_segment",
        "msd.csv per protocol segment (a maximal interval [t_start_s, t_end_s) of simulated time "
        "over which the recorded ~vibration is constant; from_run_info 1: the file has no "
        "~vibration, the scene's start-up values) and type; t_s since the intruder's first "
        "sample in the segment",
        seg_key, a.segment_msd, a.W);
  });
  an::write_csv_file((out / "diffusion_by_segment.csv").string(), [&](std::ostream& os) {
    an::write_keyed_diffusion_csv(
        os, "diffusion_by_segment",
        "diffusion.csv per protocol segment and type; the fit window ends at the longest piece "
        "when the segment is shorter than fit_t_end_s",
        seg_key, a.segment_rows, a.d0, a.W);
  });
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
  line(fmt::format(
      "  held by a trough (immobile.csv): |x - x_ref| <= lambda/4 = {:g} d0 over [{:g}, {:g}] s "
      "since insertion, x_ref over the first {:g} s:",
      0.25 * a.lambda_m / a.d0, a.hold.start_s, a.hold.end_s, a.hold.ref_s));
  for (const Analysis::Immobile& im : a.immobile)
    line(
        fmt::format("    m/m0 = {:g}, d/d0 = {:g}: {} of {} trials immobilized ({:.2f}, 95 % "
                    "[{:.2f}, {:.2f}]), median max excursion {:.2f} d0{}",
                    im.mass_ratio, im.diameter_ratio, im.held.immobilized, im.held.trials,
                    im.held.fraction, im.held.lo95, im.held.hi95, im.held.median_excursion_m / a.d0,
                    im.not_covered ? fmt::format(" ({} too short, not counted)", im.not_covered)
                                   : std::string()));
  line("");
  line(fmt::format("Per intruder id ({} group(s); diffusion_by_id.csv, msd_by_id.csv):",
                   a.id_rows.size()));
  line(fmt::format("{:>4} {:>6} {:>6} {:>6} {:>12} {:>10} {:>11} {:>9}", "id", "m/m0", "d/d0",
                   "trials", "D [cm^2/s]", "+- boot", "bottom/d0", "+-"));
  for (const an::KeyedDiffusionRow& k : a.id_rows) {
    const an::DiffusionRow& r = k.row;
    line(fmt::format("{:>4g} {:>6g} {:>6g} {:>6d} {:>12.4f} {:>10.4f} {:>11.2f} {:>9.2f}", k.key[0],
                     r.mass_ratio, r.diameter_ratio, r.fit.trials, r.fit.D_m2ps * kCm2PerM2,
                     r.fit.D_bootstrap_stderr_m2ps * kCm2PerM2, r.mean_bottom_height_m / a.d0,
                     r.bottom_height_stderr_m / a.d0));
  }
  for (const std::string& p : a.id_problems) line("problem: " + p);
  line("");
  line(fmt::format(
      "Per protocol segment ({} group(s); f, Gamma from the recorded ~vibration; "
      "diffusion_by_segment.csv, msd_by_segment.csv); stability D <= f lambda^2 / 8 with the "
      "segment's f:",
      a.segment_rows.size()));
  line(fmt::format("{:>3} {:>8} {:>8} {:>7} {:>6} {:>9} {:>6} {:>6} {:>6} {:>12} {:>10} {:>8}",
                   "seg", "from [s]", "to [s]", "f [Hz]", "Gamma", "A_x [m]", "m/m0", "d/d0",
                   "trials", "D [cm^2/s]", "+- boot", "stable"));
  for (const an::KeyedDiffusionRow& k : a.segment_rows) {
    const an::DiffusionRow& r = k.row;
    const bool finite = std::isfinite(r.fit.D_m2ps);
    line(fmt::format(
        "{:>3g} {:>8.4f} {:>8.4f} {:>7.4g} {:>6.4g} {:>9.3g} {:>6g} {:>6g} {:>6d} {:>12.4f} "
        "{:>10.4f} {:>8}{}",
        k.key[0], k.key[1], k.key[2], k.key[3], k.key[4], k.key[6], r.mass_ratio, r.diameter_ratio,
        r.fit.trials, r.fit.D_m2ps * kCm2PerM2, r.fit.D_bootstrap_stderr_m2ps * kCm2PerM2,
        !finite                                             ? "-"
        : an::is_stable(r.fit.D_m2ps, k.key[3], a.lambda_m) ? "yes"
                                                            : "no",
        k.key[8] != 0.0 ? "  (ramping)" : (k.key[9] != 0.0 ? "  (run_info)" : "")));
  }
  for (const std::string& p : a.segment_problems) line("problem: " + p);
  for (const std::string& n : a.segment_notes) line("note: " + n);
  line("");
  line(
      fmt::format("files: {}/{{msd,diffusion,fit,stability,immobile}}.csv, "
                  "{{msd,diffusion}}_by_{{id,segment}}.csv, "
                  "report.txt (CSV in SI units)",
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
    publish_folder(
        staged.out, opt.out,
        {"msd.csv", "diffusion.csv", "fit.csv", "stability.csv", "immobile.csv", "msd_by_id.csv",
         "diffusion_by_id.csv", "msd_by_segment.csv", "diffusion_by_segment.csv", "report.txt"},
        "report.txt");
  } catch (...) {
    std::error_code ec;
    fs::remove_all(staged.out, ec);
    throw;
  }
  fmt::print("{}", rep);
}

}  // namespace vibrobed::experiment

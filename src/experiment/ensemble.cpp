#include "vibrobed/experiment/ensemble.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <ctime>
#include <optional>
#include <stdexcept>

#include "vibrobed/core/engine.hpp"
#include "vibrobed/experiment/insertion.hpp"
#include "vibrobed/experiment/interrupt.hpp"
#include "vibrobed/experiment/io_fault.hpp"
#include "vibrobed/experiment/parallel.hpp"
#include "vibrobed/experiment/sampling.hpp"
#include "vibrobed/experiment/seed.hpp"
#include "vibrobed/io/scene_loader.hpp"

namespace fs = std::filesystem;

namespace vibrobed::experiment {

std::string type_dir(const IntruderType& type) {
  return fmt::format("d{:g}_m{:g}", type.diameter_ratio, type.mass_ratio);
}

Shard Shard::parse(const std::string& text) {
  Shard s;
  const auto slash = text.find('/');
  bool ok = slash != std::string::npos;
  if (ok) {
    try {
      std::size_t u1 = 0, u2 = 0;
      const std::string a = text.substr(0, slash), b = text.substr(slash + 1);
      s.index = std::stoi(a, &u1);
      s.count = std::stoi(b, &u2);
      ok = u1 == a.size() && u2 == b.size() && s.count >= 1 && s.index >= 0 && s.index < s.count;
    } catch (const std::exception&) {
      ok = false;
    }
  }
  if (!ok)
    throw std::invalid_argument(
        fmt::format("--shard '{}': expected i/n with 0 <= i < n, e.g. 0/4", text));
  return s;
}

namespace {
Scene trial_scene(const EnsembleSpec& spec, const IntruderType& type) {
  Scene scene = spec.base;
  // The type grid varies the base scene's first intruder (or the defaults); the scene's other
  // intruders, if any, stay as it lists them.
  if (scene.intruders.empty()) scene.intruders.emplace_back();
  scene.intruders.front().diameter_ratio = type.diameter_ratio;
  scene.intruders.front().mass_ratio = type.mass_ratio;
  return scene;
}
}  // namespace

std::vector<TrialSpec> plan_trials(const EnsembleSpec& spec, const std::string& extension) {
  const double duration = spec.effective_duration_s();
  const double t0 = spec.base.intruders.empty() ? IntruderSpec{}.insert_time_s
                                                : spec.base.intruders.front().insert_time_s;
  if (!(t0 < duration))
    throw std::invalid_argument(fmt::format(
        "intruder.insert_time_s = {} must be before the end of the run ({} s)", t0, duration));
  if (spec.trials_per_type < 1)
    throw std::invalid_argument(
        fmt::format("--trials {}: need at least 1 trial per type", spec.trials_per_type));
  std::vector<TrialSpec> plan;
  for (double m : spec.masses) {
    for (double d : spec.diameters) {
      const IntruderType type{d, m};
      validate(trial_scene(spec, type));  // a type that cannot fit is refused before any work
      for (int k = 0; k < spec.trials_per_type; ++k) {
        TrialSpec t;
        t.type = type;
        t.index = k;
        t.global = plan.size();
        t.seed = trial_seed(spec.master_seed, d, m, k);
        t.file = fs::path(spec.trial_folder) / type_dir(type) /
                 fmt::format("trial_{:04d}{}", k, extension);
        plan.push_back(t);
      }
    }
  }
  return plan;
}

TrialRecord run_intruder_trial(const EnsembleSpec& spec, const TrialSpec& trial) {
  Scene scene = trial_scene(spec, trial.type);
  scene.seed = trial.seed;
  const double duration = spec.effective_duration_s();
  Engine engine(scene);
  // The vibration is recorded from t = 0 at every change (a protocol, horizontal shaking).
  std::vector<std::pair<double, VibrationState>> vibration;
  const auto advance = [&](double t) { advance_recording_vibration(engine, t, vibration); };
  if (!insert_and_wait(engine, duration, 1e-3, advance))
    throw CollapseError("intruder never inserted before the end of the run");
  TrialRecord rec;
  rec.scene_file = spec.scene_file;
  rec.scene_yaml = scene_to_yaml(scene);
  rec.seed = scene.seed;
  rec.inserted_at_s = engine.intruder_inserted_at_s();
  const auto index = static_cast<std::uint32_t>(trial.index);
  const SampleSchedule schedule(rec.inserted_at_s, duration, 1.0 / scene.intruder_rate_hz);
  rec.samples.reserve(static_cast<std::size_t>(schedule.count()));
  rec.frames.reserve(static_cast<std::size_t>(schedule.count()));
  for (long k = 0; k < schedule.count(); ++k) {
    advance(schedule.at(k));
    if (const int sig = interrupt_signal())  // SIGINT/SIGTERM: no file for this trial
      throw Interrupted(sig, "interrupted");
    rec.samples.push_back(intruder_sample(engine, index));
    IntruderFrame f;
    f.t_s = engine.time();
    f.floor_y_m = engine.floor_y(f.t_s);
    f.floor_vy_mps = engine.floor_vy(f.t_s);
    f.intruders = intruder_samples(engine, index);
    rec.frames.push_back(std::move(f));
  }
  for (const auto& [t, v] : vibration) rec.vibration.push_back({t, v});
  return rec;
}

EnsembleRunner::EnsembleRunner(EnsembleSpec spec, RunnerOptions options,
                               const StorageBackend& backend)
    : spec_(std::move(spec)), options_(std::move(options)), backend_(backend) {
  execute = [this](const TrialSpec& t, TrajectoryWriter& writer) {
    writer.write(options_.out / t.file, run_intruder_trial(spec_, t));
  };
}

ManifestSettings manifest_settings(const EnsembleSpec& spec, const std::string& format) {
  ManifestSettings m;
  m.scene_yaml = scene_to_yaml(spec.base);
  m.duration_s = spec.effective_duration_s();
  m.master_seed = spec.master_seed;
  m.seed_derivation =
      "trial_seed v1: splitmix64 chain of master, round(1000 d/d0), "
      "round(1000 m/m0), trial";
  m.format = format;
  m.trial_folder = spec.trial_folder;
  return m;
}

namespace {
std::string utc_stamp() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y%m%dT%H%M%SZ", &tm);
  return buf;
}
}  // namespace

void EnsembleRunner::open_manifest() {
  const ManifestSettings mine = manifest_settings(spec_, backend_.name);
  std::optional<Manifest> old = Manifest::load(options_.out);
  if (old) {
    const std::string diff = old->settings.differences(mine);
    if (!diff.empty()) {
      if (!options_.restart)
        throw std::invalid_argument(fmt::format(
            "--out {}: its trials were made with other settings ({}); use another --out, or "
            "--restart to move them aside and start over",
            options_.out.string(), diff));
      // Nothing is deleted: the old trials, manifest and failure log move into one folder.
      const fs::path aside = options_.out / ("superseded-" + utc_stamp());
      fs::create_directories(aside);
      for (const fs::path& name : {fs::path(old->settings.trial_folder),
                                   fs::path(Manifest::kFileName), fs::path("failures.txt")}) {
        std::error_code ec;
        if (fs::exists(options_.out / name, ec)) fs::rename(options_.out / name, aside / name);
      }
      fmt::print(stderr, "experiment: other settings ({}); the old trials are now in {}\n", diff,
                 aside.string());
      old.reset();
    }
  }
  if (old) {
    manifest_ = std::move(*old);
  } else {
    manifest_ = Manifest{};
    manifest_.settings = mine;
  }
  manifest_.package_version = VIBROBED_VERSION;
  manifest_.command_line = options_.command_line;
}

bool EnsembleRunner::is_done(const TrialSpec& trial) const {
  return manifest_.verified(options_.out, trial.file.generic_string());
}

void EnsembleRunner::finished(const TrialSpec& trial) {
  const fs::path file = options_.out / trial.file;
  ManifestTrial entry;
  try {
    entry.sha256 = sha256_file(file);  // of the bytes on disk, after the atomic rename
    entry.bytes = fs::file_size(file);
  } catch (const std::exception& e) {
    // The file was just written: when it cannot be read back, its folder has gone (an I/O
    // fault that stops the run, not a failure of this trial).
    throw IoFault(e.what());
  }
  entry.seed = trial.seed;
  std::lock_guard<std::mutex> lock(manifest_mutex_);
  manifest_.trials[trial.file.generic_string()] = entry;
  if (!options_.team.coordinator)
    team_lines_.push_back(fmt::format("T\t{}\t{}\t{}\t{}", trial.file.generic_string(),
                                      entry.sha256, entry.seed, entry.bytes));
  save_manifest(false);
}

void EnsembleRunner::save_manifest(bool force) {
  // At most every 2 s while running (a 4800-trial manifest is ~1 MB); a trial finished since the
  // last save is simply run again after a crash, never trusted without its checksum.
  const double now =
      std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
  if (!options_.team.coordinator) return;  // the coordinator keeps the folder's manifest
  if (!force && now - last_save_s_ < 2.0) return;
  manifest_.save(options_.out);
  last_save_s_ = now;
}

void EnsembleRunner::failed(const TrialSpec& trial, const std::string& what) {
  std::lock_guard<std::mutex> lock(log_mutex_);
  const std::string line =
      fmt::format("{} seed {}: {}", (options_.out / trial.file).string(), trial.seed, what);
  if (!options_.team.coordinator) {
    std::lock_guard<std::mutex> guard(manifest_mutex_);
    team_lines_.push_back("F\t" + line);
    return;
  }
  failure_log_ << line << '\n';
  failure_log_.flush();
}

EnsembleSummary EnsembleRunner::run() {
  if (options_.out.empty())
    throw std::invalid_argument("--out: empty folder name (give the experiment folder)");
  EnsembleSummary sum;
  const std::vector<TrialSpec> plan = plan_trials(spec_, backend_.extension);
  const RunnerOptions::Team& team = options_.team;
  std::optional<FolderLock> lock;
  if (team.coordinator) {
    fs::create_directories(options_.out);
    lock.emplace(options_.out, options_.wait_for_lock);
    open_manifest();
    std::lock_guard<std::mutex> guard(manifest_mutex_);
    save_manifest(true);  // the folder's settings are on record before the first trial ends
  }
  // The other members read the manifest only after the coordinator has settled it.
  team.all_ok(true);
  if (!team.coordinator) {
    std::optional<Manifest> m = Manifest::load(options_.out);
    if (!m)
      throw std::runtime_error(fmt::format("--out {}: no manifest after the coordinator's setup",
                                           options_.out.string()));
    manifest_ = std::move(*m);
  }
  sum.types = static_cast<int>(spec_.diameters.size() * spec_.masses.size());
  sum.trial_dir = options_.out / spec_.trial_folder;
  sum.failure_log = options_.out / "failures.txt";
  std::vector<TrialSpec> todo;
  for (const TrialSpec& t : plan) {
    if (!options_.shard.contains(t.global)) continue;
    ++sum.total;
    fs::create_directories((options_.out / t.file).parent_path());
    if (is_done(t)) {
      ++sum.done_before;
    } else {
      std::error_code ec;
      if (fs::exists(options_.out / t.file, ec)) ++sum.unverified;
      todo.push_back(t);
    }
  }
  // Largest intruders first: they cost the most, so the tail of the run stays short.
  std::stable_sort(todo.begin(), todo.end(), [](const TrialSpec& a, const TrialSpec& b) {
    return a.type.diameter_ratio > b.type.diameter_ratio;
  });
  sum.jobs = resolve_jobs(options_.jobs);
  fmt::print(stderr,
             "experiment: {} trials ({} types x {}), {} already done, {} to run on {} threads -> "
             "{}\n",
             sum.total, sum.types, spec_.trials_per_type, sum.done_before, todo.size(), sum.jobs,
             sum.trial_dir.string());
  if (sum.unverified > 0)
    fmt::print(stderr,
               "experiment: {} trial file(s) present but not in the manifest or changed since; "
               "they are run again\n",
               sum.unverified);
  if (team.coordinator) failure_log_.open(sum.failure_log, std::ios::trunc);  // this run's
  if (team.coordinator && !failure_log_)
    throw IoFault(fmt::format("cannot open '{}' for writing: {}", sum.failure_log.string(),
                              std::strerror(errno)));
  Progress progress(todo.size(), "trials", 1.0, options_.progress);
  // Faults (io_fault.hpp) and signals (interrupt.hpp) stop the run: no later trial starts, a
  // trial in progress leaves no file, the finished ones are in the manifest for a resume.
  const InterruptGuard interrupt_guard;
  std::atomic<bool> stop{false};
  std::string fault;  // the first I/O fault, under log_mutex_
  for_each_parallel(todo.size(), sum.jobs, [&](std::size_t i) {
    if (stop.load() || interrupt_signal() != 0) return;
    bool ok = true;
    try {
      const std::unique_ptr<TrajectoryWriter> writer = backend_.make_writer();
      execute(todo[i], *writer);
      finished(todo[i]);
    } catch (const Interrupted&) {
      return;  // not a failure: run again on resume
    } catch (const IoFault& e) {
      std::lock_guard<std::mutex> lock(log_mutex_);
      if (fault.empty()) fault = e.what();
      stop.store(true);
      return;
    } catch (const std::exception& e) {
      ok = false;
      failed(todo[i], e.what());
    }
    progress.tick(!ok);
  });
  progress.finish();
  sum.ran = progress.finished();
  sum.failed = progress.failed();
  sum.wall_s = progress.elapsed_s();
  // Team: the members' finished trials go into the coordinator's manifest, their failures into
  // its failure log, their counts into its summary.
  std::string text = fmt::format("S\t{}\t{}\t{}\t{}\t{}", sum.ran, sum.failed, sum.total,
                                 sum.done_before, sum.unverified);
  for (const std::string& line : team_lines_) text += '\n' + line;
  const std::vector<std::string> parts = team.gather(text);
  for (std::size_t p = 1; p < parts.size(); ++p) {
    std::size_t begin = 0;
    while (begin < parts[p].size()) {
      std::size_t end = parts[p].find('\n', begin);
      if (end == std::string::npos) end = parts[p].size();
      const std::string line = parts[p].substr(begin, end - begin);
      begin = end + 1;
      std::vector<std::string> f;
      for (std::size_t a = 0, b; a <= line.size(); a = b + 1) {
        b = line.find('\t', a);
        if (b == std::string::npos) b = line.size();
        f.push_back(line.substr(a, b - a));
      }
      if (f[0] == "S" && f.size() == 6) {
        sum.ran += std::stoi(f[1]);
        sum.failed += std::stoi(f[2]);
        sum.total += std::stoi(f[3]);
        sum.done_before += std::stoi(f[4]);
        sum.unverified += std::stoi(f[5]);
      } else if (f[0] == "T" && f.size() == 5) {
        ManifestTrial entry;
        entry.sha256 = f[2];
        entry.seed = std::stoull(f[3]);
        entry.bytes = std::stoull(f[4]);
        std::lock_guard<std::mutex> guard(manifest_mutex_);
        manifest_.trials[f[1]] = entry;
      } else if (f[0] == "F" && f.size() >= 2) {
        failure_log_ << line.substr(2) << '\n';
      }
    }
  }
  if (team.coordinator) {
    failure_log_.flush();
    try {
      std::lock_guard<std::mutex> guard(manifest_mutex_);
      save_manifest(true);
    } catch (const std::exception& e) {
      if (fault.empty()) fault = e.what();  // the previous manifest stays valid (atomic save)
    }
  }
  const std::size_t kept = manifest_.trials.size();
  std::error_code ec;
  if (!fault.empty() && team.coordinator && !fs::exists(options_.out, ec))
    throw IoFault(
        fmt::format("{}; stopped: the folder {} no longer exists (nothing of this run "
                    "is kept): run the same command again to start over",
                    fault, options_.out.string()));
  if (!fault.empty())
    throw IoFault(fmt::format(
        "{}; stopped, {} finished trial(s) are in the manifest: free space or fix the folder and "
        "run the same command again to resume",
        fault, kept));
  if (const int sig = interrupt_signal())
    throw Interrupted(sig, fmt::format("interrupted by signal {} after {} new trial(s); {} "
                                       "finished trial(s) are in the manifest: run the same "
                                       "command again to resume",
                                       sig, sum.ran, kept));
  sum.team_failed = !team.all_ok(sum.failed == 0);
  return sum;
}

}  // namespace vibrobed::experiment

// `vibrobed experiment`: the paper's intruder ensemble, headless, on all cores. One bag per
// trial (written to a temporary name and renamed when complete), so an interrupted run
// resumes without redoing finished trials.
#include <fmt/core.h>
#include <rosbag/bag.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "commands.hpp"
#include "run_summary.hpp"
#include "vibrobed/io/scene_loader.hpp"
#include "vibrobed/ros/converters.hpp"

namespace fs = std::filesystem;

namespace vibrobed::cli {

namespace {

// splitmix64: derives independent trial seeds from one master seed.
std::uint64_t mix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

struct Trial {
  double diameter_ratio, mass_ratio;
  int index;
  std::uint64_t seed;
  fs::path bag;
};

std::string type_dir(double d, double m) { return fmt::format("d{:g}_m{:g}", d, m); }

}  // namespace

std::uint64_t trial_seed(std::uint64_t master, double d, double m, int trial) {
  std::uint64_t h = mix(master);
  h = mix(h ^ static_cast<std::uint64_t>(std::llround(d * 1000.0)));
  h = mix(h ^ static_cast<std::uint64_t>(std::llround(m * 1000.0)));
  return mix(h ^ static_cast<std::uint64_t>(trial));
}

// rosbag loads its encryptor plugin through class_loader on every open, which is not
// thread-safe: bags are opened and closed one at a time.
std::mutex& bag_mutex() {
  static std::mutex m;
  return m;
}

/// Runs one trial and writes its bag. Throws CollapseError / SceneError.
void run_trial(const Scene& base, const std::string& scene_file, const Trial& trial, double duration_s) {
  Scene scene = base;
  scene.seed = trial.seed;
  scene.intruder.enabled = true;
  scene.intruder.diameter_ratio = trial.diameter_ratio;
  scene.intruder.mass_ratio = trial.mass_ratio;
  Engine engine(scene);
  // The insertion waits while its spot is busy: advance until it has happened.
  engine.advance_to(std::min(scene.intruder.insert_time_s, duration_s));
  while (!engine.intruder_index()) {
    if (engine.time() >= duration_s) throw CollapseError("intruder never inserted before the end of the run");
    engine.advance_to(std::min(engine.time() + 1e-3, duration_s));
  }
  const double t_ins = engine.intruder_inserted_at_s();
  const double dt = 1.0 / scene.intruder_rate_hz;
  const fs::path tmp = trial.bag.string() + ".tmp";
  std::vector<IntruderState> samples;
  const long n = static_cast<long>(std::floor((duration_s - t_ins) / dt + 1e-9));
  samples.reserve(static_cast<std::size_t>(n + 1));
  for (long k = 0; k <= n; ++k) {
    engine.advance_to(t_ins + static_cast<double>(k) * dt);
    samples.push_back(make_intruder_state(engine));
    samples.back().trial = static_cast<std::uint32_t>(trial.index);
  }
  {
    // The whole life of the Bag object under the lock: its plugin is unloaded in the destructor.
    std::lock_guard<std::mutex> lock(bag_mutex());
    rosbag::Bag bag(tmp.string(), rosbag::bagmode::Write);
    const std::string yaml = scene_to_yaml(scene);
    bag.write("/vibrobed/run_info", to_ros_time(t_ins), make_run_info(scene_file, yaml, scene.seed, to_ros_time(t_ins)));
    for (const IntruderState& msg : samples) bag.write("/vibrobed/intruder/state", msg.header.stamp, msg);
    bag.close();
  }
  fs::rename(tmp, trial.bag);
}

void register_experiment(CLI::App& app) {
  struct Options {
    std::string scene = "config/main_experiment.yaml";
    int trials = 100;
    std::string diameters = "1,3,5,7,9,11,13,15,17,19,21,23";
    std::string masses = "1,2,4,8";
    std::string out;
    std::uint64_t seed = 1;
    int jobs = 0;
    double duration = -1.0;
    std::vector<std::string> sets;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("experiment", "Run the paper's intruder ensemble and write one bag per trial");
  cmd->add_option("--scene", opt->scene, "Base scene (intruder keys other than the type are kept)")->capture_default_str();
  cmd->add_option("--trials", opt->trials, "Trials per intruder type")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--diameters", opt->diameters, "d_I/d0 values, comma-separated")->capture_default_str();
  cmd->add_option("--masses", opt->masses, "m_I/m0 values, comma-separated")->capture_default_str();
  cmd->add_option("--out", opt->out, "Output folder (bags/ inside; resumable)")->required();
  cmd->add_option("--seed", opt->seed, "Master seed; every trial's seed is derived from it")->capture_default_str();
  cmd->add_option("--jobs", opt->jobs, "Parallel trials (0: all cores)")->capture_default_str()->check(CLI::NonNegativeNumber);
  cmd->add_option("--duration", opt->duration, "Simulated seconds per trial (default: the scene's run.duration_s)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--set", opt->sets, "Override a scene key (repeatable)");
  cmd->callback([opt]() {
    Scene base = load_scene_file(opt->scene);
    apply_overrides(base, opt->sets);
    const double duration = opt->duration > 0 ? opt->duration : base.duration_s;
    if (!(base.intruder.insert_time_s < duration))
      throw std::invalid_argument(fmt::format("intruder.insert_time_s = {} must be before the end of the run ({} s)",
                                              base.intruder.insert_time_s, duration));
    const auto ds = parse_list(opt->diameters, "diameters");
    const auto ms = parse_list(opt->masses, "masses");
    const fs::path bags = fs::path(opt->out) / "bags";
    fs::create_directories(bags);
    std::vector<Trial> todo;
    int done_before = 0, total = 0;
    for (double m : ms) {
      for (double d : ds) {
        // Refuse a type that cannot fit before any work starts.
        Scene probe = base;
        probe.intruder.enabled = true;
        probe.intruder.diameter_ratio = d;
        probe.intruder.mass_ratio = m;
        validate(probe);
        fs::create_directories(bags / type_dir(d, m));
        for (int k = 0; k < opt->trials; ++k) {
          ++total;
          Trial t{d, m, k, trial_seed(opt->seed, d, m, k), bags / type_dir(d, m) / fmt::format("trial_{:04d}.bag", k)};
          if (fs::exists(t.bag)) {
            ++done_before;
          } else {
            todo.push_back(t);
          }
        }
      }
    }
    // Largest intruders first: they cost the most, so the tail of the run stays short.
    std::stable_sort(todo.begin(), todo.end(), [](const Trial& a, const Trial& b) { return a.diameter_ratio > b.diameter_ratio; });
    const int jobs = opt->jobs > 0 ? opt->jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    fmt::print(stderr, "experiment: {} trials ({} types x {}), {} already done, {} to run on {} threads -> {}\n", total,
               ds.size() * ms.size(), opt->trials, done_before, todo.size(), jobs, bags.string());
    ros::Time::init();
    std::atomic<int> finished{0}, failed{0};
    std::mutex log_mutex;
    std::ofstream failures(fs::path(opt->out) / "failures.txt", std::ios::app);
    const auto t0 = std::chrono::steady_clock::now();
    double last_print = -1.0;
    auto progress = [&](bool final_line) {
      const int n = finished.load();
      const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (!final_line && el - last_print < 1.0) return;  // at most once a second
      last_print = el;
      const double eta = n > 0 ? el / n * (static_cast<double>(todo.size()) - n) : 0.0;
      const int width = 40;
      const int bar = todo.empty() ? width : static_cast<int>(width * n / static_cast<double>(todo.size()));
      fmt::print(stderr, "\r[{}{}] {}/{} trials, {} failed, {:.0f} s elapsed, ETA {:.0f} s   {}", std::string(bar, '#'),
                 std::string(width - bar, '.'), n, todo.size(), failed.load(), el, eta, final_line ? "\n" : "");
    };
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(jobs));
    tbb::parallel_for(std::size_t{0}, todo.size(), [&](std::size_t i) {
      try {
        run_trial(base, opt->scene, todo[i], duration);
      } catch (const std::exception& e) {
        ++failed;
        std::lock_guard<std::mutex> lock(log_mutex);
        failures << fmt::format("{} seed {}: {}\n", todo[i].bag.string(), todo[i].seed, e.what());
        failures.flush();
      }
      ++finished;
      std::lock_guard<std::mutex> lock(log_mutex);
      progress(false);
    }, tbb::simple_partitioner());
    progress(true);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    fmt::print("experiment: {} trials run in {:.1f} s wall ({} failed, listed in {}); {} bags in {}\n", todo.size(), wall,
               failed.load(), (fs::path(opt->out) / "failures.txt").string(), total - failed.load(), bags.string());
    if (failed.load() > 0) throw CLI::RuntimeError(3);
  });
}

}  // namespace vibrobed::cli

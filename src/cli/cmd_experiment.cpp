// `vibrobed experiment`: options, then the experiment layer's EnsembleRunner (one trajectory
// file per trial, written atomically, so an interrupted run resumes without redoing trials).
// Under mpirun the ranks split the trials (mpi_team.hpp); --shard splits them over jobs.
#include <fmt/core.h>

#include <memory>
#include <string>
#include <vector>

#include "commands.hpp"
#include "parse.hpp"
#include "vibrobed/experiment/ensemble.hpp"
#include "vibrobed/experiment/mpi_team.hpp"
#include "vibrobed/experiment/trajectory.hpp"
#include "vibrobed/io/scene_loader.hpp"

namespace vibrobed::cli {

namespace {
struct Options {
  std::string scene = "config/main_experiment.yaml";
  int trials = 100;
  std::string diameters = "1,3,5,7,9,11,13,15,17,19,21,23";
  std::string masses = "1,2,4,8";
  std::string out;
  std::uint64_t seed = 1;
  int jobs = 0;
  double duration = -1.0;
  std::string format = "bag";
  std::string shard = "0/1";
  bool no_wait = false;
  bool restart = false;
  std::vector<std::string> sets;
};

void run_experiment(const Options& opt, const experiment::Shard& shard,
                    const experiment::MpiSession& mpi) {
  experiment::EnsembleSpec spec;
  spec.base = load_scene_file(opt.scene);
  apply_overrides(spec.base, opt.sets);
  spec.scene_file = opt.scene;
  spec.duration_s = opt.duration;
  spec.diameters = parse_list(opt.diameters, "diameters");
  spec.masses = parse_list(opt.masses, "masses");
  spec.trials_per_type = opt.trials;
  spec.master_seed = opt.seed;
  experiment::RunnerOptions run;
  run.out = opt.out;
  run.jobs = opt.jobs;
  run.shard = mpi.split(shard);
  run.wait_for_lock = !opt.no_wait;
  run.restart = opt.restart;
  run.command_line = command_line();
  run.team = mpi.team();
  run.progress = mpi.rank() == 0;
  experiment::EnsembleRunner runner(spec, run, experiment::backend(opt.format));
  const experiment::EnsembleSummary s = runner.run();
  if (mpi.rank() == 0)
    fmt::print(
        "experiment: {} trials run in {:.1f} s wall ({} failed, listed in {}); {} files in {}{}\n",
        s.ran, s.wall_s, s.failed, s.failure_log.string(), s.total - s.failed, s.trial_dir.string(),
        mpi.size() > 1 ? fmt::format(" ({} MPI ranks)", mpi.size()) : std::string());
  if (s.failed > 0 || s.team_failed) throw CLI::RuntimeError(3);
}
}  // namespace

void register_experiment(CLI::App& app) {
  auto opt = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand(
      "experiment", "Run the paper's intruder ensemble and write one trajectory file per trial");
  cmd->add_option("--scene", opt->scene, "Base scene (intruder keys other than the type are kept)")
      ->capture_default_str();
  cmd->add_option("--trials", opt->trials, "Trials per intruder type")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--diameters", opt->diameters, "d_I/d0 values, comma-separated")
      ->capture_default_str();
  cmd->add_option("--masses", opt->masses, "m_I/m0 values, comma-separated")->capture_default_str();
  cmd->add_option("--out", opt->out,
                  "Experiment folder: bags/, manifest.yaml, failures.txt (resumable)")
      ->required()
      ->check([](const std::string& v) {
        return v.empty() ? std::string("empty folder name") : std::string();
      });
  cmd->add_option("--seed", opt->seed, "Master seed; every trial's seed is derived from it")
      ->capture_default_str();
  cmd->add_option("--jobs", opt->jobs, "Parallel trials (0: all cores)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--duration", opt->duration,
                  "Simulated seconds per trial (default: the scene's run.duration_s)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--format", opt->format,
                  "Trajectory format: " + CLI::detail::join(experiment::backend_names(), ", "))
      ->capture_default_str();
  cmd->add_option("--shard", opt->shard,
                  std::string("This job's part i/n of the trials (0 <= i < n): trial k of the "
                              "plan belongs to shard k mod n (job arrays; docs/cluster.md)") +
                      (experiment::built_with_mpi()
                           ? "; MPI: built in, under mpirun the ranks split the shard further"
                           : "; MPI: not in this build"))
      ->capture_default_str();
  cmd->add_option("--set", opt->sets, "Override a scene key (repeatable)");
  cmd->add_flag("--no-wait", opt->no_wait,
                "Refuse at once when another run works on --out (default: wait for it)");
  cmd->add_flag("--restart", opt->restart,
                "When --out holds trials made with other settings, move them aside into "
                "superseded-<time>/ and start over (default: refuse)");
  cmd->callback([opt]() {
    // The shard first: a bad value is refused before MPI starts or any scene is read.
    const experiment::Shard shard = experiment::Shard::parse(opt->shard);
    const experiment::MpiSession mpi;
    try {
      run_experiment(*opt, shard, mpi);
    } catch (const CLI::RuntimeError&) {
      throw;
    } catch (const std::exception& e) {
      if (!mpi.active() || mpi.size() == 1) throw;
      mpi.abort(e.what());  // ends every rank: none is left waiting in a collective
    }
  });
}

}  // namespace vibrobed::cli

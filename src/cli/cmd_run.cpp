#include <fmt/core.h>

#include <memory>
#include <string>
#include <vector>

#include "commands.hpp"
#include "run_summary.hpp"
#include "vibrobed/io/scene_loader.hpp"

namespace vibrobed::cli {

void register_run(CLI::App& app) {
  struct Options {
    std::string scene;
    double duration = -1.0;
    long long seed = -1;
    bool json = false;
    std::vector<std::string> sets;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("run", "Run one scene headless and print a summary");
  cmd->add_option("--scene", opt->scene, "Scene YAML file (see config/main_experiment.yaml)")->required();
  cmd->add_option("--duration", opt->duration, "Simulated seconds (default: the scene's run.duration_s)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--seed", opt->seed, "Seed of the initial velocities (default: the scene's initial.seed)");
  cmd->add_option("--set", opt->sets, "Override a scene key, e.g. --set vibration.gamma=4 (repeatable)");
  cmd->add_flag("--json", opt->json, "Print the summary as one JSON object");
  cmd->callback([opt]() {
    Scene scene = load_scene_file(opt->scene);
    if (opt->seed >= 0) scene.seed = static_cast<std::uint64_t>(opt->seed);
    apply_overrides(scene, opt->sets);
    const double duration = opt->duration > 0.0 ? opt->duration : scene.duration_s;
    const RunSummary s = run_scene(scene, duration);
    fmt::print("{}\n", opt->json ? to_json(s) : to_text(s));
    if (!s.completed) throw CLI::RuntimeError(2);
  });
}

}  // namespace vibrobed::cli

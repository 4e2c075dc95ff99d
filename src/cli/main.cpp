// vibrobed: the headless command line (no ROS master needed).
#include <fmt/core.h>

#include <exception>

#include "commands.hpp"
#include "parse.hpp"
#include "vibrobed/experiment/h5md_trajectory.hpp"

#ifdef VIBROBED_WITH_BAG
#include "vibrobed/bag/bag_trajectory.hpp"
#endif

int main(int argc, char** argv) {
#ifdef VIBROBED_WITH_BAG
  vibrobed::bag::register_bag_backend();  // before the options: --format lists the backends
#endif
  vibrobed::experiment::register_h5md_backend();
  vibrobed::cli::set_command_line(argc, argv);
  CLI::App app{"vibrobed: event-driven simulation of a vibrofluidized granular bed"};
  app.require_subcommand(1);
  vibrobed::cli::register_run(app);
  vibrobed::cli::register_experiment(app);
  vibrobed::cli::register_analyze(app);
  vibrobed::cli::register_wavelength(app);
  vibrobed::cli::register_tradeoff(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    fmt::print(stderr, "vibrobed: error: {}\n", e.what());
    return 1;
  }
  return 0;
}

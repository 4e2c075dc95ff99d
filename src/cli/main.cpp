// vibrobed: the headless command line (no ROS master needed).
#include <fmt/core.h>

#include <exception>

#include "commands.hpp"
#include "exit_codes.hpp"
#include "parse.hpp"
#include "vibrobed/experiment/h5md_trajectory.hpp"
#include "vibrobed/experiment/interrupt.hpp"
#include "vibrobed/experiment/io_fault.hpp"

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
  vibrobed::cli::register_select(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::RuntimeError& e) {
    return e.get_exit_code();  // a command's own status (exit_codes.hpp)
  } catch (const CLI::ParseError& e) {
    // --help prints and exits 0; every usage error is kExitBadInput (CLI11's own codes vary).
    return app.exit(e) == 0 ? vibrobed::cli::kExitOk : vibrobed::cli::kExitBadInput;
  } catch (const vibrobed::experiment::Interrupted& e) {
    fmt::print(stderr, "vibrobed: {}\n", e.what());
    return 128 + e.signal();  // kExitSigint, kExitSigterm
  } catch (const vibrobed::experiment::IoFault& e) {
    fmt::print(stderr, "vibrobed: I/O error: {}\n", e.what());
    return vibrobed::cli::kExitIoFault;
  } catch (const std::exception& e) {
    fmt::print(stderr, "vibrobed: error: {}\n", e.what());
    return vibrobed::cli::kExitBadInput;
  }
  return 0;
}

// Subcommands of the headless `vibrobed` command line. Each registers itself on the app.
#pragma once

#include <CLI/CLI.hpp>

namespace vibrobed::cli {

void register_run(CLI::App& app);         // cmd_run.cpp: one scene, summary (text or JSON)
void register_experiment(CLI::App& app);  // cmd_experiment.cpp: the paper's intruder ensemble
void register_analyze(CLI::App& app);     // cmd_analyze.cpp: MSD, D, power law from bags
void register_wavelength(CLI::App& app);  // cmd_wavelength.cpp: lambda against f, Gamma, N
void register_tradeoff(CLI::App& app);    // cmd_tradeoff.cpp: accuracy knobs, cost and error
void register_select(CLI::App& app);  // cmd_select.cpp: two intruders, which setting holds which

}  // namespace vibrobed::cli

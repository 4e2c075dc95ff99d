// Option parsing helpers shared by the subcommands.
#pragma once

#include <string>
#include <vector>

namespace vibrobed::cli {

/// "1,2,4,8" -> {1, 2, 4, 8}: positive finite numbers, else std::invalid_argument naming the
/// option ("--masses: 'x' is not a positive number ...").
std::vector<double> parse_list(const std::string& text, const std::string& option);

/// The process's command line, as main() recorded it (shell-quoted where needed).
void set_command_line(int argc, char** argv);
const std::string& command_line();

}  // namespace vibrobed::cli

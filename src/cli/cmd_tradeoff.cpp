#include "commands.hpp"

namespace vibrobed::cli {

// Not implemented yet (see the issue list); registering nothing keeps the CLI honest.
void register_tradeoff(CLI::App&) {}

}  // namespace vibrobed::cli

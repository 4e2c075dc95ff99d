// The exit codes of `vibrobed`, in one place (README "Exit codes" lists the same).
#pragma once

namespace vibrobed::cli {

constexpr int kExitOk = 0;
constexpr int kExitBadInput = 1;      ///< usage error, bad option or file, --strict skip
constexpr int kExitIncomplete = 2;    ///< run: the run did not reach its duration (watchdog)
constexpr int kExitTrialsFailed = 3;  ///< experiment: some trials failed (failures.txt)
constexpr int kExitInvariant = 4;     ///< run --check-every: an invariant was violated
constexpr int kExitIoFault = 5;       ///< a file could not be written (disk full, read-only)
constexpr int kExitSigint = 130;      ///< interrupted by SIGINT (128 + 2)
constexpr int kExitSigterm = 143;     ///< interrupted by SIGTERM (128 + 15)

}  // namespace vibrobed::cli

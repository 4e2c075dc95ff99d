// SIGINT / SIGTERM during an ensemble: the handler only sets a flag (sigaction); running
// trials stop at their next sample (no file is written for them), finished trials stay in the
// manifest, and the command exits 128 + signal. A resume then runs only the missing trials.
#pragma once

#include <stdexcept>
#include <string>

namespace vibrobed::experiment {

/// The signal that asked the process to stop (SIGINT, SIGTERM), or 0.
int interrupt_signal();

/// Thrown where a trial notices the flag; also thrown by the runner at the end of an
/// interrupted run. signal(): the signal number.
class Interrupted : public std::runtime_error {
 public:
  explicit Interrupted(int signal, const std::string& what)
      : std::runtime_error(what), signal_(signal) {}
  int signal() const { return signal_; }

 private:
  int signal_;
};

/// Installs the flag-setting handlers for SIGINT and SIGTERM while it lives (the previous
/// handlers come back when destroyed). A second signal while the flag is set exits at once.
class InterruptGuard {
 public:
  InterruptGuard();
  ~InterruptGuard();
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;
};

}  // namespace vibrobed::experiment

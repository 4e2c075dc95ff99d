#include "vibrobed/experiment/interrupt.hpp"

#include <signal.h>
#include <time.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdint>

namespace vibrobed::experiment {

namespace {

std::atomic<int> g_signal{0};
std::atomic<std::int64_t> g_first_ns{0};  // CLOCK_MONOTONIC of the first signal
struct sigaction g_old_int, g_old_term;

// One request to stop often arrives twice within microseconds: timeout(1) sends its signal to
// the child and then to its whole process group (the child is in it), a terminal's Ctrl-C
// reaches every process of the foreground group and mpirun forwards it too. Taking the copy
// for a second Ctrl-C made the process _exit at once, without its closing line. A repeat
// within this window of the first is the same request; a later one quits at once.
constexpr std::int64_t kSameRequestNs = 500'000'000;

std::int64_t monotonic_ns() {
  struct timespec ts {};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);  // async-signal-safe
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

void on_signal(int sig) {
  const std::int64_t now = monotonic_ns();
  // The first signal's time is published before anything else: a copy may reach another thread
  // while the first handler is still running (each thread blocks the signal only in its own
  // handler), and must already see it.
  std::int64_t first = 0;
  if (!g_first_ns.compare_exchange_strong(first, now)) {
    if (now - first < kSameRequestNs) return;  // the same request, delivered twice
    _exit(128 + sig);                          // a second request: quit at once
  }
  g_signal.store(sig);
  static const char msg[] =
      "\nvibrobed: stopping: files in progress are not kept, finished ones are (again: quit at "
      "once)\n";
  (void)!::write(STDERR_FILENO, msg, sizeof msg - 1);
}

}  // namespace

int interrupt_signal() {
  return g_signal.load(std::memory_order_relaxed);
}

InterruptGuard::InterruptGuard() {
  g_signal.store(0);
  g_first_ns.store(0);
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;
  struct sigaction old_int {
  }, old_term{};
  sigaction(SIGINT, &sa, &old_int);
  sigaction(SIGTERM, &sa, &old_term);
  // After a stop our handler may still be installed (see below): what it replaced is kept.
  if (old_int.sa_handler != on_signal) g_old_int = old_int;
  if (old_term.sa_handler != on_signal) g_old_term = old_term;
}

InterruptGuard::~InterruptGuard() {
  // After a signal the command is on its way out with its closing line (main prints it after
  // this guard is gone): a late copy of the same signal must not kill it first with the
  // default action, so the flag-setting handler stays until the process ends.
  if (g_first_ns.load() != 0) return;
  sigaction(SIGINT, &g_old_int, nullptr);
  sigaction(SIGTERM, &g_old_term, nullptr);
}

}  // namespace vibrobed::experiment

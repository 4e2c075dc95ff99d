// The SIGINT / SIGTERM guard (interrupt.hpp): one request to stop that arrives twice at once
// (timeout(1) signals the child and then its whole process group, which holds the child) is
// one request: the process goes on to its closing line. A second request later quits at once.
// And once stopped, a late copy of the signal cannot kill the process before its closing line.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <thread>

#include "vibrobed/experiment/interrupt.hpp"

namespace vibrobed::experiment {
namespace {

TEST(InterruptGuardDeathTest, TheSameSignalDeliveredTwiceAtOnceIsOneRequest) {
  // In a child process: with the old handler the second raise() _exited with 130 at once.
  EXPECT_EXIT(
      {
        const InterruptGuard guard;
        ::raise(SIGINT);  // the handler runs before raise() returns
        ::raise(SIGINT);  // the copy, microseconds later
        if (interrupt_signal() != SIGINT) _exit(2);
        std::fprintf(stderr, "closing line\n");
        _exit(0);
      },
      ::testing::ExitedWithCode(0), "closing line");
}

TEST(InterruptGuardDeathTest, ASecondRequestLaterQuitsAtOnce) {
  EXPECT_EXIT(
      {
        const InterruptGuard guard;
        ::raise(SIGINT);
        std::this_thread::sleep_for(std::chrono::milliseconds(700));  // a second Ctrl-C
        ::raise(SIGINT);
        std::fprintf(stderr, "not reached\n");
        _exit(0);
      },
      ::testing::ExitedWithCode(130), "");
}

TEST(InterruptGuardDeathTest, AfterAStopALateCopyCannotKillBeforeTheClosingLine) {
  // The guard is gone (the runner threw Interrupted) before main prints the closing line.
  EXPECT_EXIT(
      {
        {
          const InterruptGuard guard;
          ::raise(SIGTERM);
        }
        ::raise(SIGTERM);  // a late copy: with the default action restored, death by SIGTERM
        std::fprintf(stderr, "closing line\n");
        _exit(143);
      },
      ::testing::ExitedWithCode(143), "closing line");
}

TEST(InterruptGuardTest, WithoutASignalTheGuardRestoresThePreviousHandler) {
  struct sigaction ignore {
  }, old{}, after{};
  ignore.sa_handler = SIG_IGN;
  sigaction(SIGINT, &ignore, &old);
  { const InterruptGuard guard; }
  sigaction(SIGINT, &old, &after);
  EXPECT_EQ(after.sa_handler, SIG_IGN);
}

}  // namespace
}  // namespace vibrobed::experiment

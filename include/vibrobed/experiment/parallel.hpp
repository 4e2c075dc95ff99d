// Local parallelism of every study: independent runs on TBB's threads, and a progress line.
#pragma once

#include <chrono>
#include <cstddef>
#include <functional>
#include <mutex>
#include <string>

namespace vibrobed::experiment {

/// --jobs: 0 means every hardware thread (at least 1).
int resolve_jobs(int jobs);

/// Calls task(i) for i in [0, n) on at most `jobs` threads, one index per task (runs are long
/// and of unequal cost, so no chunking). Exceptions from a task propagate (TBB cancels the rest);
/// studies catch per-run errors inside task.
void for_each_parallel(std::size_t n, int jobs, const std::function<void(std::size_t)>& task);

/// A progress line on stderr, redrawn in place ('\r') at most every min_interval_s:
/// "[#####.....] 12/48 trials, 0 failed, 30 s elapsed, ETA 90 s". Thread-safe.
class Progress {
 public:
  Progress(std::size_t total, std::string unit, double min_interval_s = 1.0, bool enabled = true);
  /// One more finished item (failed or not).
  void tick(bool failed);
  /// The final line (always drawn, ends with a newline).
  void finish();
  int finished() const { return finished_; }
  int failed() const { return failed_; }
  double elapsed_s() const;

 private:
  void draw(bool final_line);
  std::size_t total_;
  std::string unit_;
  double min_interval_s_;
  bool enabled_;
  std::chrono::steady_clock::time_point t0_;
  double last_draw_s_ = -1e300;
  int finished_ = 0, failed_ = 0;
  mutable std::mutex mutex_;
};

}  // namespace vibrobed::experiment

#include "vibrobed/experiment/parallel.hpp"

#include <fmt/core.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <thread>

namespace vibrobed::experiment {

int resolve_jobs(int jobs) {
  return jobs > 0 ? jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

void for_each_parallel(std::size_t n, int jobs, const std::function<void(std::size_t)>& task) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                            static_cast<std::size_t>(resolve_jobs(jobs)));
  tbb::parallel_for(
      std::size_t{0}, n, [&](std::size_t i) { task(i); }, tbb::simple_partitioner());
}

Progress::Progress(std::size_t total, std::string unit, double min_interval_s, bool enabled)
    : total_(total),
      unit_(std::move(unit)),
      min_interval_s_(min_interval_s),
      enabled_(enabled),
      t0_(std::chrono::steady_clock::now()) {}

double Progress::elapsed_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
}

void Progress::tick(bool failed) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++finished_;
  if (failed) ++failed_;
  draw(false);
}

void Progress::finish() {
  std::lock_guard<std::mutex> lock(mutex_);
  draw(true);
}

void Progress::draw(bool final_line) {
  if (!enabled_) return;
  const double el = elapsed_s();
  if (!final_line && el - last_draw_s_ < min_interval_s_) return;
  last_draw_s_ = el;
  const int n = finished_;
  const double eta = n > 0 ? el / n * (static_cast<double>(total_) - n) : 0.0;
  const int width = 40;
  const int bar = total_ == 0 ? width : static_cast<int>(width * n / static_cast<double>(total_));
  fmt::print(stderr, "\r[{}{}] {}/{} {}, {} failed, {:.0f} s elapsed, ETA {:.0f} s   {}",
             std::string(static_cast<std::size_t>(bar), '#'),
             std::string(static_cast<std::size_t>(width - bar), '.'), n, total_, unit_, failed_, el,
             eta, final_line ? "\n" : "");
}

}  // namespace vibrobed::experiment

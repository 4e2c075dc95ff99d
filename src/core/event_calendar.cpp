#include "vibrobed/core/event_calendar.hpp"

#include <limits>

namespace vibrobed {

void EventCalendar::reset(std::size_t n) {
  time_.assign(n, std::numeric_limits<double>::infinity());
  heap_.resize(n);
  pos_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    heap_[i] = static_cast<std::uint32_t>(i);
    pos_[i] = static_cast<std::uint32_t>(i);
  }
}

void EventCalendar::update(std::uint32_t disk, double t) {
  const double old = time_[disk];
  time_[disk] = t;
  if (t < old) {
    sift_up(pos_[disk]);
  } else {
    sift_down(pos_[disk]);
  }
}

void EventCalendar::sift_up(std::size_t p) {
  const std::uint32_t d = heap_[p];
  while (p > 0) {
    const std::size_t parent = (p - 1) / 2;
    if (!less(d, heap_[parent])) break;
    heap_[p] = heap_[parent];
    pos_[heap_[p]] = static_cast<std::uint32_t>(p);
    p = parent;
  }
  heap_[p] = d;
  pos_[d] = static_cast<std::uint32_t>(p);
}

void EventCalendar::sift_down(std::size_t p) {
  const std::size_t n = heap_.size();
  const std::uint32_t d = heap_[p];
  for (;;) {
    std::size_t c = 2 * p + 1;
    if (c >= n) break;
    if (c + 1 < n && less(heap_[c + 1], heap_[c])) ++c;
    if (!less(heap_[c], d)) break;
    heap_[p] = heap_[c];
    pos_[heap_[p]] = static_cast<std::uint32_t>(p);
    p = c;
  }
  heap_[p] = d;
  pos_[d] = static_cast<std::uint32_t>(p);
}

}  // namespace vibrobed

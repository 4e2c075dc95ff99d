// The event calendar: an indexed d-ary min-heap holding exactly one entry per disk, its next
// predicted event time. Updating a disk's time is O(log N); stale entries are not deleted but
// detected by collision counters when they come up (see engine.cpp).
// Ties are broken by disk index, so the processing order is deterministic and does not depend
// on the arity: every arity pops the same sequence (tested), the engine's trajectories are bit
// for bit the same. Entries hold their time next to the disk id, so a sift compares without a
// second memory access. Arity 2 won the measurement (docs/performance.md, callgrind).
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

namespace vibrobed {

template <unsigned Arity>
class BasicEventCalendar {
  static_assert(Arity >= 2, "a heap has at least two children per node");

 public:
  void reset(std::size_t num_disks) {
    heap_.resize(num_disks);
    pos_.resize(num_disks);
    for (std::size_t i = 0; i < num_disks; ++i) {
      heap_[i] = Entry{std::numeric_limits<double>::infinity(), static_cast<std::uint32_t>(i)};
      pos_[i] = static_cast<std::uint32_t>(i);
    }
  }
  /// Sets disk i's next event time (kInf: none) and restores the heap order.
  void update(std::uint32_t disk, double time_s) {
    const std::size_t p = pos_[disk];
    const double old = heap_[p].t;
    heap_[p].t = time_s;
    if (time_s < old) {
      sift_up(p);
    } else {
      sift_down(p);
    }
  }
  std::uint32_t top() const { return heap_[0].disk; }
  /// The disk at heap position k (k < size()): 1 and 2 hold the runners-up (prefetching).
  std::uint32_t disk_at(std::size_t k) const { return heap_[k].disk; }
  double top_time() const { return heap_[0].t; }
  double time_of(std::uint32_t disk) const { return heap_[pos_[disk]].t; }
  std::size_t size() const { return heap_.size(); }
  bool empty() const { return heap_.empty(); }

 private:
  struct Entry {
    double t;
    std::uint32_t disk;
  };
  static bool less(const Entry& a, const Entry& b) {
    return a.t < b.t || (a.t == b.t && a.disk < b.disk);
  }
  void place(std::size_t p, const Entry& e) {
    heap_[p] = e;
    pos_[e.disk] = static_cast<std::uint32_t>(p);
  }
  void sift_up(std::size_t p) {
    const Entry e = heap_[p];
    while (p > 0) {
      const std::size_t parent = (p - 1) / Arity;
      if (!less(e, heap_[parent])) break;
      place(p, heap_[parent]);
      p = parent;
    }
    place(p, e);
  }
  void sift_down(std::size_t p) {
    const std::size_t n = heap_.size();
    const Entry e = heap_[p];
    for (;;) {
      const std::size_t first = Arity * p + 1;
      if (first >= n) break;
      const std::size_t last = first + Arity < n ? first + Arity : n;
      std::size_t c = first;
      for (std::size_t k = first + 1; k < last; ++k)
        if (less(heap_[k], heap_[c])) c = k;
      if (!less(heap_[c], e)) break;
      place(p, heap_[c]);
      p = c;
    }
    place(p, e);
  }

  std::vector<Entry> heap_;         // (time, disk) in heap order
  std::vector<std::uint32_t> pos_;  // heap position of each disk
};

/// The engine's calendar.
using EventCalendar = BasicEventCalendar<2>;

}  // namespace vibrobed

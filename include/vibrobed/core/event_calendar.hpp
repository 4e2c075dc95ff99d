// The event calendar: an indexed binary min-heap holding exactly one entry per disk, its
// next predicted event time. Updating a disk's time is O(log N); stale entries are not
// deleted but detected by collision counters when they come up (see engine.cpp).
// Ties are broken by disk index, so the processing order is deterministic.
#pragma once

#include <cstdint>
#include <vector>

namespace vibrobed {

class EventCalendar {
 public:
  void reset(std::size_t num_disks);
  /// Sets disk i's next event time (kInf: none) and restores the heap order.
  void update(std::uint32_t disk, double time_s);
  std::uint32_t top() const { return heap_[0]; }
  double top_time() const { return time_[heap_[0]]; }
  double time_of(std::uint32_t disk) const { return time_[disk]; }
  std::size_t size() const { return heap_.size(); }
  bool empty() const { return heap_.empty(); }

 private:
  bool less(std::uint32_t a, std::uint32_t b) const {
    return time_[a] < time_[b] || (time_[a] == time_[b] && a < b);
  }
  void sift_up(std::size_t pos);
  void sift_down(std::size_t pos);

  std::vector<double> time_;         // per disk
  std::vector<std::uint32_t> heap_;  // disk ids in heap order
  std::vector<std::uint32_t> pos_;   // heap position of each disk
};

}  // namespace vibrobed

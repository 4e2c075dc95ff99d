// The event calendar: one entry per disk, its next predicted event time; updating a disk's
// time is O(log N); stale entries are not deleted but detected by collision counters when they
// come up (see engine.cpp). Two implementations with one order, (time, disk): ties are broken
// by disk index, so the processing order is deterministic and the same for both (tested), and
// the engine's trajectories are bit for bit the same with either.
// - BasicEventCalendar<Arity>: an indexed d-ary min-heap. Entries hold their time next to the
//   disk id, so a sift compares without a second memory access. Arity 2 won among the heaps.
// - TournamentCalendar: a tournament tree.
// EventCalendar is the engine's: either, chosen by the bed's size.
#pragma once

#include <cstdint>
#include <cstring>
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

/// The same calendar as a tournament tree: disk i is leaf L + i of a complete binary tree
/// (L the power of two at or above N), and every inner node holds the earlier of its two
/// children, (time, disk) by value, the time as an integer with the doubles' order. An update
/// replays the matches on the leaf's path to the root: always log2 L of them, each an integer
/// compare and selects rather than a branch, where a heap's sift stops at an unpredictable
/// level. A tie goes to the left child, whose disks all have smaller
/// indices, so the order is the heap's (time, disk) order and the pop sequence is the same
/// (tested): the engine's trajectories do not depend on which calendar it uses.
class TournamentCalendar {
 public:
  void reset(std::size_t num_disks) {
    size_ = num_disks;
    leaves_ = 1;
    while (leaves_ < num_disks) leaves_ *= 2;
    node_.assign(2 * leaves_, Entry{key_of(std::numeric_limits<double>::infinity()), 0});
    for (std::size_t k = 0; k < leaves_; ++k)
      node_[leaves_ + k].disk = static_cast<std::uint32_t>(k);  // padding leaves lose ties
    for (std::size_t p = leaves_ - 1; p >= 1; --p) node_[p] = node_[2 * p];
  }
  /// Sets disk i's next event time (kInf: none) and replays its matches.
  void update(std::uint32_t disk, double time_s) {
    std::size_t p = leaves_ + disk;
    std::uint64_t key = key_of(time_s);
    std::uint32_t who = disk;
    node_[p].key = key;
    // The path's winner stays in registers, so a sibling's load does not wait for the store
    // of the match below it; a match is an integer compare and two selects.
    while (p > 1) {
      const Entry sib = node_[p ^ 1];
      // The left child (p even) wins ties: key <= sib.key, i.e. key < sib.key + 1.
      const std::uint64_t keep = std::uint64_t{0} - std::uint64_t{key < sib.key + (~p & 1)};
      key = (key & keep) | (sib.key & ~keep);
      who = static_cast<std::uint32_t>((who & keep) | (sib.disk & ~keep));
      p >>= 1;
      node_[p] = Entry{key, who};
    }
  }
  std::uint32_t top() const { return node_[1].disk; }
  /// The winner of the root's two halves (k = 1, 2): one is the top, the other the earliest
  /// disk of the other half, likely next soon (prefetching).
  std::uint32_t disk_at(std::size_t k) const { return node_[1 + k].disk; }
  double top_time() const { return time_of_key(node_[1].key); }
  double time_of(std::uint32_t disk) const { return time_of_key(node_[leaves_ + disk].key); }
  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }

 private:
  struct Entry {
    std::uint64_t key;  // the time, as an unsigned integer in the doubles' order (key_of)
    std::uint32_t disk;
  };
  // The doubles' order as unsigned integers: a non-negative double's bits with the sign bit
  // set, a negative one's bits inverted. Adding +0 turns -0 into +0, which compare equal.
  static std::uint64_t key_of(double t) {
    t += 0.0;
    std::uint64_t b;
    std::memcpy(&b, &t, sizeof b);
    const std::uint64_t negative = static_cast<std::uint64_t>(static_cast<std::int64_t>(b) >> 63);
    return b ^ (negative | (std::uint64_t{1} << 63));
  }
  static double time_of_key(std::uint64_t k) {
    const std::uint64_t b = k ^ ((k >> 63) != 0 ? std::uint64_t{1} << 63 : ~std::uint64_t{0});
    double t;
    std::memcpy(&t, &b, sizeof t);
    return t;
  }
  std::size_t size_ = 0, leaves_ = 1;
  std::vector<Entry> node_ = std::vector<Entry>(2);  // node 1 is the root; leaves from leaves_
};

/// The engine's calendar: the tournament tree, or the binary heap in beds too large for the
/// tree's nodes to stay in cache (the engine chooses; docs/performance.md, "Issue 14": the
/// tree is 4-6 % faster per event at N = 180-9600; at N = 1e5 it misses the cache more often,
/// and no timing there showed it faster). Both pop the same sequence, so the choice changes
/// no trajectory.
class EventCalendar {
 public:
  enum class Kind { Tree, Heap };
  void reset(std::size_t num_disks, Kind kind = Kind::Tree) {
    tree_ = kind == Kind::Tree;
    tournament_.reset(tree_ ? num_disks : 0);
    heap_.reset(tree_ ? 0 : num_disks);
  }
  Kind kind() const { return tree_ ? Kind::Tree : Kind::Heap; }
  void update(std::uint32_t disk, double time_s) {
    if (tree_) {
      tournament_.update(disk, time_s);
    } else {
      heap_.update(disk, time_s);
    }
  }
  std::uint32_t top() const { return tree_ ? tournament_.top() : heap_.top(); }
  /// k = 1, 2: disks likely to be next soon (prefetching).
  std::uint32_t disk_at(std::size_t k) const {
    return tree_ ? tournament_.disk_at(k) : heap_.disk_at(k);
  }
  double top_time() const { return tree_ ? tournament_.top_time() : heap_.top_time(); }
  double time_of(std::uint32_t disk) const {
    return tree_ ? tournament_.time_of(disk) : heap_.time_of(disk);
  }
  std::size_t size() const { return tree_ ? tournament_.size() : heap_.size(); }
  bool empty() const { return size() == 0; }

 private:
  bool tree_ = true;
  TournamentCalendar tournament_;
  BasicEventCalendar<2> heap_;
};

}  // namespace vibrobed

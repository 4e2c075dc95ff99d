// The pair checks of one prediction, done side by side. A cell scan copies each neighbour's
// ballistic state (r, v, t_local, radius) into these arrays; pair_batch_times then computes
// every candidate's contact time in one loop with no branches, which the compiler runs two
// or four candidates at a time (SSE2; AVX2 where the CPU has it). The arithmetic is that of
// Engine::position_at, velocity_at and pair_contact_time, operation for operation and without
// fused multiply-adds, so the times are bit for bit those of the one-pair-at-a-time check
// (test/core/pair_batch_test.cpp compares them over random pairs).
#pragma once

#include <cstdint>

#include "vibrobed/core/types.hpp"

namespace vibrobed {

/// Candidates of one prediction, in the order the scan found them (that order breaks ties).
/// The scan bounds its candidates first (CellGrid::max_count, or the cells' counts); only a
/// scan that might not fit computes the batch whenever it fills, so the usual scan's inner
/// loop checks no capacity. Every slot starts at zero and keeps its last candidate's values:
/// finite numbers, so the lanes computed past `size` cost no slow (subnormal) arithmetic.
struct PairBatch {
  static constexpr int kCapacity = 64;  ///< the main scene's scans find 6.5 on average
  static constexpr int kLanes = 4;      ///< computed in whole blocks of this many
  static_assert(kCapacity % kLanes == 0, "whole blocks");
  int size = 0;
  alignas(64) double rx[kCapacity] = {};  ///< r at t_local [m]
  alignas(64) double ry[kCapacity] = {};
  alignas(64) double vx[kCapacity] = {};  ///< v at t_local [m/s]
  alignas(64) double vy[kCapacity] = {};
  alignas(64) double t_local[kCapacity] = {};  ///< [s]
  alignas(64) double radius[kCapacity] = {};   ///< [m]
  alignas(64) double shift_x[kCapacity] = {};  ///< periodic image shift [m], added to x at now
  std::uint32_t disk[kCapacity] = {};          ///< the candidate's index

  /// Slot k holds a candidate: its state at t_local, its periodic shift and its index.
  void put(int k, const Vec2& r, const Vec2& v, double t_local_s, double radius_m, double shift_x_m,
           std::uint32_t index) {
    const double* rv = r.data();  // element by element: no 2-lane load and unpack
    const double* vv = v.data();
    rx[k] = rv[0];
    ry[k] = rv[1];
    vx[k] = vv[0];
    vy[k] = vv[1];
    t_local[k] = t_local_s;
    radius[k] = radius_m;
    shift_x[k] = shift_x_m;
    disk[k] = index;
  }

  // Results of pair_batch_times.
  alignas(64) double time[kCapacity] = {};     ///< absolute contact time [s] (now + tau), or kInf
  alignas(64) double overlap[kCapacity] = {};  ///< 1 where the pair collides now while overlapping
};

/// The disk being predicted, at `now_s` (its position and velocity there).
struct PairProbe {
  double now_s = 0.0;
  double gravity_mps2 = 0.0;  ///< g >= 0, pointing down
  double rx = 0.0, ry = 0.0, vx = 0.0, vy = 0.0;
  double radius = 0.0;
};

/// Fills batch.time[k] and batch.overlap[k] for k < batch.size: the same value
/// now + pair_contact_time(r_k(now) - r, v_k(now) - v, radius + radius_k) gives, and whether
/// it set its repair flag.
void pair_batch_times(const PairProbe& probe, PairBatch& batch);

}  // namespace vibrobed

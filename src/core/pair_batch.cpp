#include "vibrobed/core/pair_batch.hpp"

#include <cmath>

#include "vibrobed/core/event_prediction.hpp"

namespace vibrobed {

// One loop, no branches: the compiler vectorises it (this file is compiled with
// -fno-math-errno, so sqrt needs no errno check, and -ffp-contract=off, so no multiply-add is
// fused: the bits stay those of pair_contact_time). Every line repeats an operation of
// Engine::position_at / velocity_at / pair_contact_time in the same order.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && \
    !defined(__SANITIZE_ADDRESS__) && !defined(VIBROBED_NO_TARGET_CLONES)
__attribute__((target_clones("avx2", "default")))
#endif
void pair_batch_times(const PairProbe& probe, PairBatch& batch) {
  const double now = probe.now_s;
  const double g = probe.gravity_mps2;
  const double half_g = 0.5 * g;  // position_at's 0.5 * g_ * dt is (0.5 * g_) * dt
  const double prx = probe.rx, pry = probe.ry, pvx = probe.vx, pvy = probe.vy;
  const double pr = probe.radius;
  // Whole blocks of kLanes (the slots past size hold finite leftovers, ignored by the caller):
  // no scalar remainder loop for the ~6.5 candidates of a typical scan.
  const int blocks = (batch.size + PairBatch::kLanes - 1) / PairBatch::kLanes;
  for (int blk = 0; blk < blocks; ++blk)
    for (int lane = 0; lane < PairBatch::kLanes; ++lane) {
      const int k = blk * PairBatch::kLanes + lane;
      const double dt = now - batch.t_local[k];
      const double drx = ((batch.rx[k] + batch.vx[k] * dt) + batch.shift_x[k]) - prx;
      const double dry = (batch.ry[k] + (batch.vy[k] - half_g * dt) * dt) - pry;
      const double dvx = batch.vx[k] - pvx;
      const double dvy = (batch.vy[k] - g * dt) - pvy;
      const double sigma = pr + batch.radius[k];
      const double b = drx * dvx + dry * dvy;
      const double closing_limit = -kSlowestClosingRate_per_s * sigma * sigma;
      const double c = (drx * drx + dry * dry) - sigma * sigma;
      const double a = dvx * dvx + dvy * dvy;
      const double disc = b * b - a * c;
      const double hit = c / (-b + std::sqrt(disc));  // NaN where disc < 0: not selected then
      const bool closing = !(b >= closing_limit);
      const double tau = !closing ? kInf : (c <= 0.0 ? 0.0 : (disc <= 0.0 ? kInf : hit));
      batch.time[k] = now + tau;
      batch.overlap[k] = (closing && c < 0.0) ? 1.0 : 0.0;
    }
}

}  // namespace vibrobed

// The one seed derivation of every study: splitmix64 chains. A run's seed depends only on the
// master seed and the run's identity (type and index), never on the order or the thread that
// runs it, so results are identical for any --jobs, shard or MPI split.
#pragma once

#include <cstdint>

namespace vibrobed::experiment {

/// splitmix64's output function (Steele, Lea, Flood 2014): a bijective 64-bit mixer.
std::uint64_t splitmix64(std::uint64_t x);

/// Seed of intruder trial `trial` of type (d_I/d0, m_I/m0) under `master`. The ratios enter
/// rounded to 1e-3, so 7 and 7.0000001 are one type. Stable across versions: the committed
/// ensembles (docs/results/ensemble) were made with it.
std::uint64_t trial_seed(std::uint64_t master, double diameter_ratio, double mass_ratio, int trial);

/// Seed of run `index` of stream `stream` (a kind of run: bed, wavelength, intruder, ...).
std::uint64_t stream_seed(std::uint64_t master, std::uint64_t stream, int index);

/// Seed of the bootstrap of the `type_index`-th intruder type (1-based) under `master`.
std::uint64_t bootstrap_seed(std::uint64_t master, std::uint64_t type_index);

}  // namespace vibrobed::experiment

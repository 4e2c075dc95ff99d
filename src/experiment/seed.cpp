#include "vibrobed/experiment/seed.hpp"

#include <cmath>

namespace vibrobed::experiment {

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

std::uint64_t trial_seed(std::uint64_t master, double diameter_ratio, double mass_ratio,
                         int trial) {
  std::uint64_t h = splitmix64(master);
  h = splitmix64(h ^ static_cast<std::uint64_t>(std::llround(diameter_ratio * 1000.0)));
  h = splitmix64(h ^ static_cast<std::uint64_t>(std::llround(mass_ratio * 1000.0)));
  return splitmix64(h ^ static_cast<std::uint64_t>(trial));
}

std::uint64_t stream_seed(std::uint64_t master, std::uint64_t stream, int index) {
  return splitmix64(splitmix64(master) ^
                    splitmix64(stream * 1000003ull + static_cast<std::uint64_t>(index)));
}

std::uint64_t bootstrap_seed(std::uint64_t master, std::uint64_t type_index) {
  return splitmix64(master ^ splitmix64(type_index));
}

}  // namespace vibrobed::experiment

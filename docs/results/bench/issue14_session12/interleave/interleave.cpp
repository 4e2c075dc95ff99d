// Two engines from the same states, one with a runtime variant, advanced in alternating slices
// on one core: both see the same VM state.
#include <algorithm>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <vector>
#include <cmath>
#include <cstdlib>
#include "vibrobed/core/engine.hpp"
static double cpu() { timespec ts{}; clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts); return ts.tv_sec + 1e-9 * ts.tv_nsec; }
int main(int argc, char** argv) {
  const char* file = argv[1]; int granules = std::atoi(argv[2]); double from = std::atof(argv[3]), to = std::atof(argv[4]), slice = std::atof(argv[5]);
  vibrobed::Scene scene; scene.intruders.clear(); scene.num_granules = granules; scene.width_d0 = 30.0 * granules / 180.0;
  std::vector<vibrobed::DiskState> disks;
  std::ifstream in(file, std::ios::binary); std::size_t n = 0; in.read((char*)&n, sizeof n); disks.resize(n); in.read((char*)disks.data(), n * sizeof(vibrobed::DiskState));
  vibrobed::Engine a(scene, disks), b(scene, disks);
  if (argc > 6) b.set_variant(std::atoi(argv[6]));
  if (argc > 6 && std::atoi(argv[6]) == 2) b.set_large_bed_mode(!b.large_bed_mode());
  a.advance_to(from); b.advance_to(from);
  double ca = 0, cb = 0; std::vector<double> q;
  int k = 0;
  for (double t = from + slice; t <= to + 1e-12; t += slice, ++k) {
    auto ea = a.stats().events.total(), eb = b.stats().events.total();
    double da, db;
    if (k % 2 == 0) { double c0 = cpu(); a.advance_to(t); double c1 = cpu(); b.advance_to(t); double c2 = cpu(); da = c1 - c0; db = c2 - c1; }
    else { double c0 = cpu(); b.advance_to(t); double c1 = cpu(); a.advance_to(t); double c2 = cpu(); db = c1 - c0; da = c2 - c1; }
    ca += da; cb += db;
    double na = 1e9 * da / (a.stats().events.total() - ea), nb = 1e9 * db / (b.stats().events.total() - eb);
    q.push_back(nb / na);
  }
  std::sort(q.begin(), q.end());
  std::printf("A %.1f ns/event, B %.1f ns/event, B/A total %.4f, slices %zu median %.4f (%.4f-%.4f), KE equal %d, events %llu %llu\n",
    1e9 * ca / (a.stats().events.total()), 1e9 * cb / (b.stats().events.total()), cb / ca, q.size(), q[q.size() / 2], q.front(), q.back(),
    a.kinetic_energy_J() == b.kinetic_energy_J(), (unsigned long long)a.stats().events.total(), (unsigned long long)b.stats().events.total());
}

// Engine benchmarks (Google Benchmark): events per wall second per core, real-time factor
// and events per simulated second by type, for the main scene (N = 180), the wavelength
// scene (N = 600) and wider beds of the same depth (N = 2400, 9600; W grows with N).
// Run: build/vibrobed_bench --benchmark_counters_tabular=true   (figures in docs/performance.md)
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <ctime>
#include <numeric>
#include <random>
#include <vector>

#include "vibrobed/core/engine.hpp"
#include "vibrobed/core/event_calendar.hpp"
#include "vibrobed/io/scene_loader.hpp"

namespace {

using vibrobed::Engine;
using vibrobed::Scene;

Scene bed(int n, bool periodic) {
  Scene s;  // the paper's main experiment
  s.num_granules = n;
  s.width_d0 = 30.0 * n / 180.0;  // same depth: 6 granules per d0 of width
  s.periodic_x = periodic;
  s.intruders.clear();
  return s;
}

// CPU seconds of this thread: the per-CPU-second figures do not depend on other jobs sharing
// the cores (issue 14's targets are per CPU second).
double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Steady state: the first landing of the lattice (t < 0.3 s) is run before timing.
void run(benchmark::State& state, Scene scene, double warmup_s, double slice_s) {
  Engine engine(scene);
  engine.advance_to(warmup_s);
  const auto start_stats = engine.stats();
  const double start_t = engine.time();
  double wall = 0.0, cpu = 0.0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = thread_cpu_s();
    engine.advance_to(engine.time() + slice_s);
    cpu += thread_cpu_s() - c0;
    wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  const auto& s = engine.stats().events;
  const auto& b = start_stats.events;
  const double sim = engine.time() - start_t;
  const double events = static_cast<double>(s.total() - b.total());
  state.counters["disks"] = static_cast<double>(engine.num_disks());
  state.counters["ev_per_s"] = events / wall;
  if (events > 0.0) state.counters["ns_per_ev"] = 1e9 * wall / events;  // a frozen bed: none
  state.counters["RTF"] = sim / wall;
  state.counters["ev_per_cpu_s"] = events / cpu;
  state.counters["RTF_cpu"] = sim / cpu;
  state.counters["ev_per_sim_s"] = events / sim;
  state.counters["pair_per_sim_s"] = static_cast<double>(s.pair - b.pair) / sim;
  state.counters["floor_per_sim_s"] = static_cast<double>(s.floor - b.floor) / sim;
  state.counters["wall_per_sim_s"] = static_cast<double>(s.wall - b.wall) / sim;
  state.counters["cell_per_sim_s"] = static_cast<double>(s.cell_crossing - b.cell_crossing) / sim;
  state.counters["other_per_sim_s"] =
      static_cast<double>(s.other + s.ceiling - b.other - b.ceiling) / sim;
  state.counters["stale_per_sim_s"] = static_cast<double>(s.stale - b.stale) / sim;
}

// The main experiment with its intruder (d_I = 15 d0, inserted at 0.6 s). Before the
// several-intruders change this ran Scene{}, whose intruder was disabled by default.
void BM_MainScene(benchmark::State& state) {
  Scene s;
  s.intruders.assign(1, vibrobed::IntruderSpec{});
  run(state, s, 0.7, 0.1);
}
void BM_MainSceneNoIntruder(benchmark::State& state) {
  run(state, bed(180, true), 0.3, 0.1);
}
void BM_WavelengthScene(benchmark::State& state) {
  run(state, bed(600, false), 0.3, 0.05);
}
// A bed at rest on a still floor (Gamma = 0) and on a floor below g (Gamma = 0.5): the cost
// of staying at rest (issue 9; docs/engine.md). Second argument: 1 the rest state (the
// default, collapse.rest_speed_mps 3e-2), 0 off (the minimum rebound's buzz). Warm-up 0.5 s:
// landed, and frozen when the rest state is on.
Scene resting(double gamma, bool rest) {
  Scene s = bed(180, true);
  s.gamma = gamma;
  if (!rest) s.rest_speed_mps = 0.0;
  return s;
}
void BM_RestingBed(benchmark::State& state) {
  run(state, resting(static_cast<double>(state.range(0)) / 10.0, state.range(1) != 0), 0.5, 0.01);
}
void BM_WideBed(benchmark::State& state) {
  run(state, bed(static_cast<int>(state.range(0)), true), 0.3, 0.01);
}
// Issue 14's first target: events per CPU second at N = 180 over a 2 s run from the lattice,
// the first landing included (the main scene without its intruder; target 5e6).
void BM_FromLattice2s(benchmark::State& state) {
  double events = 0.0, cpu = 0.0;
  for (auto _ : state) {
    const double c0 = thread_cpu_s();
    Engine engine(bed(180, true));
    engine.advance_to(2.0);
    cpu += thread_cpu_s() - c0;
    events += static_cast<double>(engine.stats().events.total());
  }
  state.counters["ev_per_cpu_s"] = events / cpu;
  state.counters["events"] = events / static_cast<double>(state.iterations());
}

// The first landing of the initial lattice (t = 0.05-0.25 s), the costliest stretch.
void BM_FirstLanding(benchmark::State& state) {
  for (auto _ : state) {
    Engine engine(Scene{});
    engine.advance_to(0.25);
    benchmark::DoNotOptimize(engine.stats().events.total());
    state.counters["events"] = static_cast<double>(engine.stats().events.total());
  }
}

// What each piece of physics costs: the main scene without its intruder, with one switched off.
void BM_Physics(benchmark::State& state) {
  Scene s = bed(180, true);
  switch (state.range(0)) {
    case 0:
      state.SetLabel("all (friction+rotation, Eq. 5, periodic)");
      break;
    case 1:  // frictionless: no tangential impulse, rotation not integrated
      state.SetLabel("frictionless (mu = 0, beta0 = -1)");
      s.granule_granule.mu = s.granule_wall.mu = 0.0;
      s.granule_granule.beta0 = s.granule_wall.beta0 = -1.0;
      break;
    case 2:
      state.SetLabel("constant restitution (no pow)");
      s.restitution = vibrobed::RestitutionModel::Constant;
      break;
    case 3:
      state.SetLabel("side walls instead of periodic x");
      s.periodic_x = false;
      break;
    case 4:
      state.SetLabel("with the intruder (d_I = 15 d0)");
      s.intruders.assign(1, vibrobed::IntruderSpec{});
      s.intruders[0].insert_time_s = 0.25;
      break;
  }
  run(state, s, 0.7, 0.1);
}

}  // namespace

BENCHMARK(BM_Physics)->DenseRange(0, 4)->Unit(benchmark::kMillisecond)->MinTime(2.0)->UseRealTime();
// k intruders (d_I = 5 d0, m_I = 2 m0) spread over a W = 120 d0, N = 720 bed: each is
// listed in the cells of its box, so an event costs the same whatever k (issue 12).
void BM_Intruders(benchmark::State& state) {
  Scene s = bed(720, true);
  const int k = static_cast<int>(state.range(0));
  for (int i = 0; i < k; ++i) {
    vibrobed::IntruderSpec in;
    in.diameter_ratio = 5;
    in.mass_ratio = 2;
    in.insert_time_s = 0.25;
    in.height_d0 = 30;
    in.x_d0 = (i + 0.5) * s.width_d0 / k;
    s.intruders.push_back(in);
  }
  run(state, s, 0.7, 0.1);
  state.counters["intruders"] = k;
}
// The calendar alone, with the engine's pattern: take the top, reschedule it a little later,
// and reschedule two neighbours (a pair event's partner and a stale entry); N disks.
template <class Calendar>
void BM_Calendar(benchmark::State& state) {
  const auto n = static_cast<std::uint32_t>(state.range(0));
  Calendar cal;
  cal.reset(n);
  std::uint64_t x = 88172645463325252ull;
  auto next = [&x] {  // xorshift64: cheap and deterministic
    x ^= x << 13;
    x ^= x >> 7;
    x ^= x << 17;
    return x;
  };
  auto later = [&](double now) { return now + 1e-6 * static_cast<double>(next() % 10000 + 1); };
  for (std::uint32_t i = 0; i < n; ++i) cal.update(i, later(0.0));
  std::uint64_t updates = 0;
  for (auto _ : state) {
    for (int k = 0; k < 1000; ++k) {
      const std::uint32_t top = cal.top();
      const double now = cal.top_time();
      cal.update(top, later(now));
      cal.update(static_cast<std::uint32_t>(next() % n), later(now));
      cal.update(static_cast<std::uint32_t>(next() % n), later(now));
      updates += 3;
    }
  }
  state.counters["ns_per_update"] = benchmark::Counter(
      static_cast<double>(updates), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK_TEMPLATE(BM_Calendar, vibrobed::BasicEventCalendar<2>)->Arg(180)->Arg(2400)->Arg(100000);
BENCHMARK_TEMPLATE(BM_Calendar, vibrobed::BasicEventCalendar<4>)->Arg(180)->Arg(2400)->Arg(100000);
BENCHMARK_TEMPLATE(BM_Calendar, vibrobed::BasicEventCalendar<8>)->Arg(180)->Arg(2400)->Arg(100000);
BENCHMARK_TEMPLATE(BM_Calendar, vibrobed::TournamentCalendar)->Arg(180)->Arg(2400)->Arg(100000);

BENCHMARK(BM_Intruders)
    ->Arg(0)
    ->Arg(1)
    ->Arg(4)
    ->Arg(16)
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0)
    ->UseRealTime();
BENCHMARK(BM_MainScene)->Unit(benchmark::kMillisecond)->MinTime(2.0)->UseRealTime();
BENCHMARK(BM_MainSceneNoIntruder)->Unit(benchmark::kMillisecond)->MinTime(2.0)->UseRealTime();
BENCHMARK(BM_WavelengthScene)->Unit(benchmark::kMillisecond)->MinTime(2.0)->UseRealTime();
BENCHMARK(BM_FromLattice2s)->Unit(benchmark::kMillisecond)->MinTime(3.0)->UseRealTime();
// W = 400 d0 (N = 2400): target RTF_cpu >= 2. N = 1e5 (W = 16,667 d0): ns per event within
// 1.5x of N = 180 (BM_MainSceneNoIntruder).
BENCHMARK(BM_WideBed)
    ->Arg(2400)
    ->Arg(9600)
    ->Arg(100000)
    ->Unit(benchmark::kMillisecond)
    ->MinTime(3.0)
    ->UseRealTime();
BENCHMARK(BM_RestingBed)
    ->Args({0, 1})
    ->Args({0, 0})
    ->Args({5, 1})
    ->Args({5, 0})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0)
    ->UseRealTime();
BENCHMARK(BM_FirstLanding)->Unit(benchmark::kMillisecond)->MinTime(2.0)->UseRealTime();

// The machine's memory floor under the large-bed target: ns per load when each load's
// address comes from the one before (a random cycle through one 64-byte line per node of a
// working set of range(0) KiB), and per line when 8 such chains run side by side (what the
// cache can overlap). A 1e5-disk bed's records are about 19 MB; N = 180's are 35 kB.
void BM_DependentLoad(benchmark::State& state) {
  const std::size_t lines = static_cast<std::size_t>(state.range(0)) * 1024 / 64;
  const int chains = static_cast<int>(state.range(1));
  struct alignas(64) Line {
    std::uint64_t next;
  };
  std::vector<Line> mem(lines);
  std::vector<std::uint64_t> order(lines);
  std::iota(order.begin(), order.end(), std::uint64_t{0});
  std::mt19937_64 rng(1);  // seeded: the same cycle every run
  std::shuffle(order.begin() + 1, order.end(), rng);
  for (std::size_t k = 0; k < lines; ++k) mem[order[k]].next = order[(k + 1) % lines];
  std::uint64_t p[8];
  for (int c = 0; c < chains; ++c) p[c] = order[(lines / static_cast<std::size_t>(chains)) * c];
  constexpr int kSteps = 1 << 16;
  for (std::uint64_t k = 0; k < lines; ++k) p[0] = mem[p[0]].next;  // warm the working set
  for (auto _ : state) {
    for (int s = 0; s < kSteps; ++s)
      for (int c = 0; c < chains; ++c) p[c] = mem[p[c]].next;
    benchmark::DoNotOptimize(p);
  }
  state.counters["ns_per_load"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * kSteps * chains,
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_DependentLoad)
    ->ArgsProduct({{32, 256, 1024, 2048, 4096, 20480, 65536}, {1, 8}})
    ->ArgNames({"KiB", "chains"});

BENCHMARK_MAIN();

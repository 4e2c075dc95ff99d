// The experiment layer's seed derivation, sampling schedule and insert-and-wait.
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <stdexcept>

#include "test_util.hpp"
#include "vibrobed/core/engine.hpp"
#include "vibrobed/experiment/insertion.hpp"
#include "vibrobed/experiment/sampling.hpp"
#include "vibrobed/experiment/seed.hpp"

namespace vibrobed::experiment {
namespace {

TEST(Seed, Splitmix64MatchesTheReferenceGenerator) {
  // Vigna's splitmix64.c seeded with 1234567: state += golden gamma, output = mix(state).
  // The five first outputs are the published reference sequence.
  const std::uint64_t golden = 0x9e3779b97f4a7c15ull;
  const std::uint64_t expected[] = {6457827717110365317ull, 3203168211198807973ull,
                                    9817491932198370423ull, 4593380528125082431ull,
                                    16408922859458223821ull};
  for (std::uint64_t k = 0; k < 5; ++k)
    EXPECT_EQ(splitmix64(1234567ull + k * golden), expected[k]) << "output " << k;
}

TEST(Seed, TrialSeedsAreDistinctOverThePapersGridAndDependOnlyOnIdentity) {
  std::set<std::uint64_t> seen;
  const double ds[] = {1, 3, 5, 7, 9, 11, 13, 15, 17, 19, 21, 23};
  const double ms[] = {1, 2, 4, 8};
  for (double m : ms)
    for (double d : ds)
      for (int k = 0; k < 100; ++k) seen.insert(trial_seed(1, d, m, k));
  EXPECT_EQ(seen.size(), 4800u);
  // The same identity gives the same seed, in any order and after other calls.
  EXPECT_EQ(trial_seed(1, 7, 2, 42), trial_seed(1, 7, 2, 42));
  // Ratios enter rounded to 1e-3: 7 and 7.0000001 are one type; 7.001 is another.
  EXPECT_EQ(trial_seed(1, 7.0000001, 2, 3), trial_seed(1, 7, 2, 3));
  EXPECT_NE(trial_seed(1, 7.001, 2, 3), trial_seed(1, 7, 2, 3));
  // The master seed changes every trial's seed.
  EXPECT_NE(trial_seed(2, 7, 2, 3), trial_seed(1, 7, 2, 3));
  // Diameter and mass are not interchangeable.
  EXPECT_NE(trial_seed(1, 2, 4, 0), trial_seed(1, 4, 2, 0));
}

TEST(Seed, StreamsDoNotCollide) {
  std::set<std::uint64_t> seen;
  for (std::uint64_t stream = 0; stream < 3; ++stream)
    for (int i = 0; i < 1000; ++i) seen.insert(stream_seed(1, stream, i));
  EXPECT_EQ(seen.size(), 3000u);
}

TEST(Sampling, ScheduleCountsAndEndpoints) {
  const SampleSchedule s(0.6, 2.0, 0.01);
  EXPECT_EQ(s.count(), 141);  // 0.6, 0.61, ..., 2.0 inclusive
  EXPECT_DOUBLE_EQ(s.at(0), 0.6);
  EXPECT_NEAR(s.at(s.count() - 1), 2.0, 1e-12);
  const SampleSchedule open(0.6, 2.0, 0.01, false);
  EXPECT_EQ(open.count(), 140);
  EXPECT_LT(open.at(open.count() - 1), 2.0 - 0.005);
  // The end off the grid: the last instant is the last grid point before it.
  const SampleSchedule off(0.0, 1.0, 0.3);
  EXPECT_EQ(off.count(), 4);
  EXPECT_NEAR(off.at(3), 0.9, 1e-12);
  // Start == end: one instant when the end is included.
  EXPECT_EQ(SampleSchedule(1.0, 1.0, 0.1).count(), 1);
}

TEST(Sampling, DegenerateIntervalsAreRefusedNotLooped) {
  EXPECT_THROW(SampleSchedule(0.0, 1.0, 1e-300), std::invalid_argument);
  EXPECT_THROW(SampleSchedule(0.0, 1.0, 0.0), std::invalid_argument);
  EXPECT_THROW(SampleSchedule(0.0, 1.0, -0.1), std::invalid_argument);
  EXPECT_THROW(SampleSchedule(0.0, 1.0, std::nan("")), std::invalid_argument);
  EXPECT_THROW(SampleSchedule(0.0, std::nan(""), 0.1), std::invalid_argument);
  EXPECT_THROW(SampleSchedule(1.0, 0.5, 0.1), std::invalid_argument);
  try {
    SampleSchedule(0.0, 1.0, 1e-300);
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("more than the allowed"), std::string::npos) << e.what();
  }
}

TEST(Sampling, StroboscopicInstantsSitAtFixedPhasesOfThePeriod) {
  const double T = 0.2;  // 2 / f at f = 10 Hz
  const int K = 4;
  const auto when = stroboscopic_instants(0.55, 2.0, T, K);
  ASSERT_FALSE(when.empty());
  EXPECT_NEAR(when.front().t_s, 0.6, 1e-12);  // the first multiple of T after 0.55
  int per_phase[K] = {0, 0, 0, 0};
  for (const TaggedInstant& w : when) {
    ASSERT_GE(w.tag, 0);
    ASSERT_LT(w.tag, K);
    ++per_phase[w.tag];
    EXPECT_GE(w.t_s, 0.55);
    EXPECT_LT(w.t_s, 2.0);
    // Phase k sits at k T / K after a multiple of T.
    const double phase = std::fmod(w.t_s, T) / T;
    const double expected = static_cast<double>(w.tag) / K;
    EXPECT_NEAR(std::min(std::abs(phase - expected), 1.0 - std::abs(phase - expected)), 0.0, 1e-9);
  }
  // [0.6, 2.0): 7 whole periods, every phase 7 times.
  for (int k = 0; k < K; ++k) EXPECT_EQ(per_phase[k], 7) << "phase " << k;
  EXPECT_THROW(stroboscopic_instants(0, 1, 0.0, 4), std::invalid_argument);
  EXPECT_THROW(stroboscopic_instants(0, 1, 0.2, 0), std::invalid_argument);
}

TEST(Sampling, MergedGridsKeepEveryInstantOnceAndMarkSnapshots) {
  // 100 Hz rows and 0.2 s snapshots over 1 s: 101 instants, 6 of them marked.
  const auto m = merge_marked(SampleSchedule(0.0, 1.0, 0.01), SampleSchedule(0.0, 1.0, 0.2));
  ASSERT_EQ(m.size(), 101u);
  int marked = 0;
  for (std::size_t i = 0; i < m.size(); ++i) {
    marked += m[i].second ? 1 : 0;
    if (i > 0) EXPECT_GT(m[i].first, m[i - 1].first);
  }
  EXPECT_EQ(marked, 6);
  // A snapshot grid off the row grid adds its instants.
  EXPECT_EQ(merge_marked(SampleSchedule(0.0, 1.0, 0.5), SampleSchedule(0.0, 1.0, 0.3)).size(),
            3u + 4u - 1u);  // 0 shared
}

/// The shared small ensemble's bed (test_util.hpp) with its intruder d = 3 d0, m = 2 m0.
Scene small_intruder_scene() {
  Scene s = test_support::small_spec().base;  // its intruder template: height, t0
  s.intruders.at(0).diameter_ratio = 3;
  s.intruders.at(0).mass_ratio = 2;
  s.seed = 7;
  return s;
}

TEST(Insertion, WaitsUntilTheIntruderIsIn) {
  const Scene scene = small_intruder_scene();
  validate(scene);
  Engine engine(scene);
  ASSERT_TRUE(insert_and_wait(engine, 0.5));
  ASSERT_TRUE(engine.intruder_index().has_value());
  EXPECT_GE(engine.intruder_inserted_at_s(), scene.intruders.at(0).insert_time_s - 1e-12);
  EXPECT_LE(engine.intruder_inserted_at_s(), engine.time() + 1e-12);
  EXPECT_LE(engine.time(), 0.5);
  const DiskState d = engine.disk(*engine.intruder_index());
  EXPECT_NEAR(2.0 * d.radius_m / scene.granule_diameter_m, 3.0, 1e-12);
}

TEST(Insertion, EndBeforeTheInsertionTimeReportsNoIntruder) {
  const Scene scene = small_intruder_scene();
  Engine engine(scene);
  EXPECT_FALSE(insert_and_wait(engine, 0.02));
  EXPECT_FALSE(engine.intruder_index().has_value());
  EXPECT_NEAR(engine.time(), 0.02, 1e-12);
}

}  // namespace
}  // namespace vibrobed::experiment

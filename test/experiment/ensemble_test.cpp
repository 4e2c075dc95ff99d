// The ensemble runner: plan, resume, shards, failure log, determinism across thread counts,
// with a small scene and a plain-text storage backend registered by the test.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>

#include <unistd.h>

#include "test_util.hpp"
#include "vibrobed/experiment/ensemble.hpp"
#include "vibrobed/experiment/trajectory.hpp"

namespace fs = std::filesystem;

namespace vibrobed::experiment {
namespace {

using test_support::slurp;
using test_support::small_spec;
using test_support::trial_files;
const StorageBackend& text_backend() {
  return test_support::text_backend("text-test");
}

class EnsembleTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = test_support::scratch_path("vibrobed_ensemble_test");
    fs::create_directories(root_);
  }
  void TearDown() override { fs::remove_all(root_); }
  EnsembleSummary run(const fs::path& out, int jobs, Shard shard = {},
                      EnsembleRunner* custom = nullptr) {
    RunnerOptions o;
    o.out = out;
    o.jobs = jobs;
    o.shard = shard;
    o.progress = false;
    if (custom) return custom->run();
    EnsembleRunner r(small_spec(), o, text_backend());
    return r.run();
  }
  static std::map<std::string, std::string> files(const fs::path& out) { return trial_files(out); }
  fs::path root_;
};

TEST_F(EnsembleTest, PlanOrdersTrialsAndDerivesSeedsFromIdentity) {
  const auto plan = plan_trials(small_spec(), ".txt");
  ASSERT_EQ(plan.size(), 12u);
  std::set<std::uint64_t> seeds;
  for (std::size_t i = 0; i < plan.size(); ++i) {
    EXPECT_EQ(plan[i].global, i);
    seeds.insert(plan[i].seed);
  }
  EXPECT_EQ(seeds.size(), 12u);
  // mass outer, diameter inner, trial innermost
  EXPECT_EQ(plan[0].file, fs::path("bags/d1_m1/trial_0000.txt"));
  EXPECT_EQ(plan[3].file, fs::path("bags/d3_m1/trial_0000.txt"));
  EXPECT_EQ(plan[6].file, fs::path("bags/d1_m2/trial_0000.txt"));
  EXPECT_EQ(plan[11].file, fs::path("bags/d3_m2/trial_0002.txt"));
}

TEST_F(EnsembleTest, RefusesTypesAndTimesThatCannotWorkBeforeAnyRun) {
  EnsembleSpec spec = small_spec();
  spec.diameters = {1, 100};  // 100 d0 in a 12 d0 box
  EXPECT_THROW(plan_trials(spec, ".txt"), SceneError);
  spec = small_spec();
  spec.base.intruders.at(0).insert_time_s = 0.3;  // after the 0.25 s end
  EXPECT_THROW(plan_trials(spec, ".txt"), std::invalid_argument);
}

TEST_F(EnsembleTest, TrialSamplesTheIntruderFromItsInsertionToTheEnd) {
  const EnsembleSpec spec = small_spec();
  const auto plan = plan_trials(spec, ".txt");
  const TrialSpec& t = plan[4];  // d3_m1, trial 1
  const TrialRecord rec = run_intruder_trial(spec, t);
  EXPECT_EQ(rec.seed, t.seed);
  EXPECT_GE(rec.inserted_at_s, 0.05 - 1e-12);
  ASSERT_GE(rec.samples.size(), 10u);
  const double dt = 0.01;
  for (std::size_t k = 0; k < rec.samples.size(); ++k) {
    const IntruderSample& s = rec.samples[k];
    EXPECT_TRUE(s.present);
    EXPECT_EQ(s.trial, 1u);
    EXPECT_NEAR(s.t_s, rec.inserted_at_s + static_cast<double>(k) * dt, 1e-9);
    EXPECT_NEAR(s.diameter_ratio, 3.0, 1e-12);
    EXPECT_NEAR(s.mass_ratio, 1.0, 1e-12);
    EXPECT_NEAR(s.bottom_height_m, s.y_m - 1.5 * spec.base.granule_diameter_m, 1e-12);
    EXPECT_NEAR(s.inserted_at_s, rec.inserted_at_s, 0.0);
  }
  EXPECT_LE(rec.samples.back().t_s, 0.25 + 1e-9);
  EXPECT_GT(rec.samples.back().t_s, 0.25 - dt);
  EXPECT_NE(rec.scene_yaml.find("diameter_ratio: 3"), std::string::npos) << rec.scene_yaml;
}

TEST_F(EnsembleTest, ResumeRedoesNothingAndResultsDoNotDependOnThreads) {
  const EnsembleSummary first = run(root_ / "a", 2);
  EXPECT_EQ(first.total, 12);
  EXPECT_EQ(first.done_before, 0);
  EXPECT_EQ(first.ran, 12);
  EXPECT_EQ(first.failed, 0);
  const auto a = files(root_ / "a");
  ASSERT_EQ(a.size(), 12u);
  EXPECT_EQ(slurp(root_ / "a" / "failures.txt"), "");

  const EnsembleSummary again = run(root_ / "a", 2);
  EXPECT_EQ(again.done_before, 12);
  EXPECT_EQ(again.ran, 0);
  EXPECT_EQ(files(root_ / "a"), a);

  run(root_ / "b", 1);
  EXPECT_EQ(files(root_ / "b"), a) << "one thread and two threads must give identical trials";
}

TEST_F(EnsembleTest, ShardsSplitThePlanWithoutOverlapAndGiveTheSameTrials) {
  run(root_ / "full", 2);
  const auto full = files(root_ / "full");
  int total = 0;
  for (int i = 0; i < 3; ++i) {
    const EnsembleSummary s = run(root_ / "sharded", 1, Shard{i, 3});
    EXPECT_EQ(s.total, 4) << "shard " << i;
    EXPECT_EQ(s.done_before, 0) << "shards must not overlap";
    total += s.ran;
  }
  EXPECT_EQ(total, 12);
  EXPECT_EQ(files(root_ / "sharded"), full);
}

TEST_F(EnsembleTest, AFailedTrialIsLoggedAndRetriedOnResume) {
  RunnerOptions o;
  o.out = root_ / "f";
  o.jobs = 2;
  o.progress = false;
  EnsembleRunner faulty(small_spec(), o, text_backend());
  const auto normal = faulty.execute;
  faulty.execute = [&](const TrialSpec& t, TrajectoryWriter& w) {
    if (t.index == 1) throw std::runtime_error("injected fault");
    normal(t, w);
  };
  const EnsembleSummary s = faulty.run();
  EXPECT_EQ(s.failed, 4);  // trial 1 of each of the 4 types
  EXPECT_EQ(s.ran, 12);
  EXPECT_EQ(files(o.out).size(), 8u);
  std::istringstream log(slurp(o.out / "failures.txt"));
  std::string line;
  int lines = 0;
  while (std::getline(log, line)) {
    ++lines;
    EXPECT_NE(line.find("trial_0001.txt seed "), std::string::npos) << line;
    EXPECT_NE(line.find("injected fault"), std::string::npos) << line;
  }
  EXPECT_EQ(lines, 4);

  const EnsembleSummary resumed = run(o.out, 2);
  EXPECT_EQ(resumed.done_before, 8);
  EXPECT_EQ(resumed.ran, 4);
  EXPECT_EQ(resumed.failed, 0);
  run(root_ / "clean", 2);
  EXPECT_EQ(files(o.out), files(root_ / "clean"));
}

TEST(Shard, ParsesIOverNAndRefusesTheRest) {
  const Shard s = Shard::parse("2/5");
  EXPECT_EQ(s.index, 2);
  EXPECT_EQ(s.count, 5);
  EXPECT_TRUE(s.contains(7));
  EXPECT_FALSE(s.contains(8));
  for (const char* bad : {"5/5", "-1/3", "1/0", "1", "a/b", "1/2x", ""})
    EXPECT_THROW(Shard::parse(bad), std::invalid_argument) << bad;
}

TEST(Storage, UnknownFormatNamesTheAvailableOnes) {
  text_backend();
  try {
    backend("no-such-format");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("text-test"), std::string::npos) << e.what();
  }
  EXPECT_EQ(backend_for_file("x/trial_0000.txt")->name, "text-test");
  EXPECT_EQ(backend_for_file("x/trial_0000.unknown"), nullptr);
}

}  // namespace
}  // namespace vibrobed::experiment

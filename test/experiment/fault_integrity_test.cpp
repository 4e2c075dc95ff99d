// Faults during an ensemble (issue 10 part 2), with a fault-injecting writer: a full disk
// after K trials stops the run with one IoFault, leaves no partial or temporary file, lists
// only the K finished trials in the manifest and nothing in failures.txt; a resume then
// completes to files identical to an uninterrupted run's. A SIGINT-style stop (the flag set by
// the handler) leaves the same kind of folder.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "test_util.hpp"
#include "vibrobed/experiment/ensemble.hpp"
#include "vibrobed/experiment/interrupt.hpp"
#include "vibrobed/experiment/io_fault.hpp"
#include "vibrobed/experiment/manifest.hpp"
#include "vibrobed/experiment/trajectory.hpp"

namespace fs = std::filesystem;

namespace vibrobed::experiment {
namespace {

// The shared text format (test_support::trial_text), temp + rename; fails like a full disk when
// `budget` (trials it may still write) is exhausted: half a temp file is written, then removed.
class FaultyWriter : public TrajectoryWriter {
 public:
  explicit FaultyWriter(std::atomic<int>* budget) : budget_(budget) {}
  void write(const fs::path& path, const TrialRecord& t) override {
    const fs::path tmp = path.string() + ".tmp";
    const std::string bytes = test_support::trial_text(t);
    const bool full = budget_ != nullptr && budget_->fetch_sub(1) <= 0;
    {
      std::ofstream os(tmp, std::ios::binary);
      os.write(bytes.data(), static_cast<std::streamsize>(full ? bytes.size() / 2 : bytes.size()));
    }
    if (full) {
      fs::remove(tmp);
      throw IoFault("cannot write '" + tmp.string() + "': No space left on device");
    }
    fs::rename(tmp, path);
  }

 private:
  std::atomic<int>* budget_;
};

std::atomic<int>* g_budget = nullptr;  // nullptr: never full

const StorageBackend& faulty_backend() {
  return test_support::text_backend("faulty-integrity-test",
                                    [] { return std::make_unique<FaultyWriter>(g_budget); });
}

using test_support::small_spec;

class FaultIntegrityTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = test_support::scratch_path("vibrobed_fault_integrity");
    fs::create_directories(root_);
    g_budget = nullptr;
  }
  void TearDown() override {
    g_budget = nullptr;
    fs::remove_all(root_);
  }
  EnsembleSummary run(const fs::path& out, int jobs) {
    RunnerOptions o;
    o.out = out;
    o.jobs = jobs;
    o.progress = false;
    EnsembleRunner r(small_spec(), o, faulty_backend());
    return r.run();
  }
  static std::map<std::string, std::string> files(const fs::path& out) {
    return test_support::trial_files(out);
  }
  fs::path root_;
};

TEST_F(FaultIntegrityTest, FullDiskStopsCleanlyAndResumeMatchesUninterruptedRun) {
  run(root_ / "clean", 2);
  const auto clean = files(root_ / "clean");
  ASSERT_EQ(clean.size(), 12u);

  std::atomic<int> budget{5};
  g_budget = &budget;
  try {
    run(root_ / "full", 2);
    FAIL() << "a full disk must stop the run with IoFault";
  } catch (const IoFault& e) {
    EXPECT_NE(std::string(e.what()).find("No space left on device"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("5 finished trial(s)"), std::string::npos) << e.what();
  }
  const auto partial = files(root_ / "full");
  EXPECT_EQ(partial.size(), 5u);  // no .tmp, no half file
  for (const auto& [name, bytes] : partial) {
    EXPECT_EQ(name.find(".tmp"), std::string::npos) << name;
    EXPECT_EQ(bytes, clean.at(name)) << name;
  }
  const auto manifest = Manifest::load(root_ / "full");
  ASSERT_TRUE(manifest);
  EXPECT_EQ(manifest->trials.size(), 5u);
  std::ifstream failures(root_ / "full" / "failures.txt");
  std::string line;
  EXPECT_FALSE(std::getline(failures, line)) << "a fault is not a trial failure: " << line;

  g_budget = nullptr;  // space freed
  const EnsembleSummary resumed = run(root_ / "full", 1);
  EXPECT_EQ(resumed.done_before, 5);
  EXPECT_EQ(resumed.ran, 7);
  EXPECT_EQ(resumed.failed, 0);
  EXPECT_EQ(files(root_ / "full"), clean);
}

TEST_F(FaultIntegrityTest, SignalFlagStopsTrialsWithoutFilesAndResumeCompletes) {
  run(root_ / "clean", 1);
  const auto clean = files(root_ / "clean");
  // SIGINT to ourselves while the runner's guard is installed: the first trial to sample
  // after it stops, no file is written for it, the run ends with Interrupted.
  RunnerOptions o;
  o.out = root_ / "int";
  o.jobs = 1;
  o.progress = false;
  EnsembleRunner r(small_spec(), o, faulty_backend());
  int done = 0;
  const auto write_trial = r.execute;
  r.execute = [&](const TrialSpec& t, TrajectoryWriter& w) {
    if (++done == 4) ::raise(SIGINT);  // during the 4th trial, before its samples
    write_trial(t, w);
  };
  try {
    r.run();
    FAIL() << "an interrupted run must end with Interrupted";
  } catch (const Interrupted& e) {
    EXPECT_EQ(e.signal(), SIGINT);
  }
  EXPECT_EQ(files(root_ / "int").size(), 3u);
  EXPECT_EQ(Manifest::load(root_ / "int")->trials.size(), 3u);
  const EnsembleSummary resumed = run(root_ / "int", 2);
  EXPECT_EQ(resumed.done_before, 3);
  EXPECT_EQ(files(root_ / "int"), clean);
}

}  // namespace
}  // namespace vibrobed::experiment

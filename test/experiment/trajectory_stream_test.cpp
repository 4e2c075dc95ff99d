// `vibrobed run --trajectory-csv` streams (issue 10 part 1): the file written while the run
// goes is byte for byte the in-memory writer's (analysis::write_trajectory_csv after
// run_with_trajectory), each frame is on disk before the next one is made, the frames that wait
// for the insertion time stay within their memory bound, and a fault leaves no file under the
// final name and no temporary file.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "test_util.hpp"
#include "vibrobed/experiment/interrupt.hpp"
#include "vibrobed/experiment/io_fault.hpp"
#include "vibrobed/experiment/run_summary.hpp"
#include "vibrobed/experiment/trajectory.hpp"

namespace fs = std::filesystem;

namespace vibrobed::experiment {
namespace {

using test_support::slurp;

// The small bed of the experiment tests with its intruder (d_I = 3 d0) inserted at `insert_s`.
Scene small_scene(double insert_s) {
  Scene s = test_support::small_spec().base;
  s.intruders.at(0).diameter_ratio = 3;  // small_spec's template intruder
  s.intruders.at(0).insert_time_s = insert_s;
  return s;
}

// What `vibrobed run --trajectory-csv` wrote before it streamed: every frame in memory, then
// the file.
std::string in_memory_csv(const Scene& scene, double duration_s, double snapshot_every_s) {
  std::vector<analysis::TrajectoryFrame> frames;
  double inserted = std::nan("");
  run_with_trajectory(scene, duration_s, snapshot_every_s, frames, inserted);
  std::ostringstream os;
  analysis::write_trajectory_csv(os, frames, scene.width_m(), scene.granule_diameter_m, inserted);
  return os.str();
}

class TrajectoryStreamTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test_support::scratch_path("vibrobed_trajectory_stream");
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  // Names of the folder's entries, sorted.
  std::vector<std::string> entries() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir_)) names.push_back(e.path().filename());
    std::sort(names.begin(), names.end());
    return names;
  }
  fs::path dir_;
};

TEST_F(TrajectoryStreamTest, FileIsByteIdenticalToTheInMemoryWriterAndEachFrameIsOnDiskFirst) {
  const Scene scene = small_scene(0.05);
  const double duration = 0.3, snapshot_every = 0.1;
  const std::string expected = in_memory_csv(scene, duration, snapshot_every);
  ASSERT_NE(expected.find("# meta: insertion_time_s = "), std::string::npos);
  ASSERT_NE(expected.find(",intruder,"), std::string::npos);

  TrajectoryCsvStream csv(dir_ / "trajectory.csv", scene.width_m(), scene.granule_diameter_m);
  std::size_t on_disk = 0;  // frames found complete in the temporary file when made
  std::string last_line;
  const RunSummary s =
      run_with_trajectory_stream(scene, duration, snapshot_every, csv, [&](std::size_t k) {
        EXPECT_EQ(csv.frames(), k + 1);
        if (!csv.header_written()) return;  // before the insertion: waiting in memory
        // Frame k is in the file, complete, before frame k + 1 is made: what the file holds is
        // exactly the final text up to and including frame k's rows, and nothing waits in memory.
        const std::string now = slurp(csv.temp_path());
        EXPECT_EQ(now.size(), csv.bytes_written());
        EXPECT_EQ(expected.compare(0, now.size(), now), 0) << "frame " << k;
        EXPECT_EQ(csv.pending_bytes(), 0u);
        const std::size_t nl = now.rfind('\n', now.size() - 2);
        ASSERT_NE(nl, std::string::npos);
        const std::string line = now.substr(nl + 1);
        EXPECT_NE(line, last_line) << "frame " << k << " added no row";
        last_line = line;
        // The frame's rows end the file: the next line of the final text is a later frame's.
        const std::string t_k = line.substr(0, line.find(','));
        if (now.size() < expected.size()) {
          const std::string next =
              expected.substr(now.size(), expected.find('\n', now.size()) - now.size());
          EXPECT_NE(next.substr(0, next.find(',')), t_k) << "frame " << k << " is incomplete";
        }
        ++on_disk;
      });
  EXPECT_TRUE(s.completed);
  EXPECT_EQ(csv.frames(), 31u);  // 100 Hz from 0 to 0.3 s inclusive
  EXPECT_GE(on_disk, 25u);       // every frame from the insertion (0.05 s) on
  EXPECT_EQ(slurp(dir_ / "trajectory.csv"), expected);
  EXPECT_EQ(entries(), std::vector<std::string>{"trajectory.csv"});  // no temporary file left
}

TEST_F(TrajectoryStreamTest, FramesWaitingForTheInsertionStayWithinTheBoundAndKeepTheirOrder) {
  // The intruder comes in at 0.2 s: 20 frames (bed snapshots every 0.02 s, ~1.3 KB each)
  // wait for the header; at most 3000 bytes of them in memory, the rest in the spill file.
  const Scene scene = small_scene(0.2);
  const double duration = 0.3, snapshot_every = 0.02;
  const std::string expected = in_memory_csv(scene, duration, snapshot_every);
  const std::size_t bound = 3000;
  TrajectoryCsvStream csv(dir_ / "t.csv", scene.width_m(), scene.granule_diameter_m, bound);
  std::size_t most = 0;
  bool spilled = false;
  run_with_trajectory_stream(scene, duration, snapshot_every, csv, [&](std::size_t) {
    most = std::max(most, csv.pending_bytes());
    spilled = spilled || fs::exists(dir_ / "t.csv.body.tmp");
  });
  EXPECT_LE(most, bound);
  EXPECT_GT(most, 0u);
  EXPECT_TRUE(spilled) << "the waiting frames exceed the bound, so some must have gone to disk";
  EXPECT_GT(expected.size(), 3 * bound);
  EXPECT_EQ(slurp(dir_ / "t.csv"), expected);
  EXPECT_EQ(entries(), std::vector<std::string>{"t.csv"});
}

TEST_F(TrajectoryStreamTest, NoInsertionBeforeTheEndMeansNoInsertionLineAsBefore) {
  const Scene scene = small_scene(0.5);  // after the end of the 0.2 s run
  const std::string expected = in_memory_csv(scene, 0.2, 0.05);
  ASSERT_EQ(expected.find("insertion_time_s"), std::string::npos);
  TrajectoryCsvStream csv(dir_ / "t.csv", scene.width_m(), scene.granule_diameter_m, 1000);
  run_with_trajectory_stream(scene, 0.2, 0.05, csv);
  EXPECT_EQ(slurp(dir_ / "t.csv"), expected);
  EXPECT_EQ(entries(), std::vector<std::string>{"t.csv"});
}

TEST_F(TrajectoryStreamTest, AStopMidRunLeavesNoFile) {
  const Scene scene = small_scene(0.05);
  {
    TrajectoryCsvStream csv(dir_ / "t.csv", scene.width_m(), scene.granule_diameter_m);
    EXPECT_THROW(run_with_trajectory_stream(scene, 0.3, 0.1, csv,
                                            [&](std::size_t k) {
                                              if (k == 20) throw Interrupted(2, "interrupted");
                                            }),
                 Interrupted);
    EXPECT_GT(fs::file_size(csv.temp_path()), 0u);  // streaming: frames were on disk
  }
  EXPECT_TRUE(entries().empty());
}

TEST_F(TrajectoryStreamTest, AFullDiskIsAnIoFaultAndLeavesNoFile) {
  // The temporary file is /dev/full (writes fail with ENOSPC), through a symlink at its name.
  const Scene scene = small_scene(0.05);
  fs::create_symlink("/dev/full", dir_ / "t.csv.tmp");
  try {
    TrajectoryCsvStream csv(dir_ / "t.csv", scene.width_m(), scene.granule_diameter_m);
    run_with_trajectory_stream(scene, 0.3, 0.1, csv);
    FAIL() << "writing to a full disk must throw";
  } catch (const IoFault& e) {
    EXPECT_NE(std::string(e.what()).find("No space left on device"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("t.csv.tmp"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(entries().empty());
}

TEST_F(TrajectoryStreamTest, AMissingFolderIsAnIoFaultBeforeAnyWork) {
  const Scene scene = small_scene(0.05);
  EXPECT_THROW(
      TrajectoryCsvStream(dir_ / "gone" / "t.csv", scene.width_m(), scene.granule_diameter_m),
      IoFault);
  EXPECT_TRUE(entries().empty());
}

}  // namespace
}  // namespace vibrobed::experiment

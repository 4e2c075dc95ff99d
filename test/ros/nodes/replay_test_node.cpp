// rostest node (test/ros/replay.test): offline inspection of a bag.
// Writes a bag of ~bed_state and ~intruder/state with the engine and the package's converters
// (as the command line does), then starts `roslaunch vibrobed vibrobed.launch replay:=true
// bag:=...` (rosbag play --clock and the node in replay mode, no simulation) and checks that
// ~markers show the recorded bed as it was: every marker array carries the stamp of a recorded
// bed_state and equals the markers rebuilt from that bed_state.
#include <signal.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <ros/ros.h>
#include <rosbag/bag.h>
#include <visualization_msgs/MarkerArray.h>

#include "test_util.hpp"
#include "vibrobed/core/engine.hpp"
#include "vibrobed/io/scene_loader.hpp"
#include "vibrobed/ros/converters.hpp"

using vibrobed_test::sleep_wall;
using vibrobed_test::wait_until;

namespace {

std::string g_scene, g_bag;
double g_duration_s = 1.5, g_rate_hz = 50.0;
std::mutex g_mutex;
std::vector<visualization_msgs::MarkerArray> g_markers;

void on_markers(const visualization_msgs::MarkerArray::ConstPtr& m) {
  std::lock_guard<std::mutex> lock(g_mutex);
  g_markers.push_back(*m);
}

const visualization_msgs::Marker* find(const visualization_msgs::MarkerArray& a,
                                       const std::string& ns, int id) {
  for (const auto& m : a.markers)
    if (m.ns == ns && m.id == id) return &m;
  return nullptr;
}

}  // namespace

TEST(VibrobedReplay, MarkersRebuiltFromARecordedBag) {
  // 1. A bag written offline from the engine, through the converters.
  const vibrobed::Scene scene = vibrobed::load_scene_file(g_scene);
  vibrobed::Engine engine(scene);
  std::map<std::uint64_t, vibrobed::BedState> recorded;  // by stamp [ns]
  {
    rosbag::Bag bag(g_bag, rosbag::bagmode::Write);
    const int n = static_cast<int>(g_duration_s * g_rate_hz + 0.5);
    for (int k = 1; k <= n; ++k) {
      engine.advance_to(k / g_rate_hz);
      const vibrobed::BedState bed = vibrobed::make_bed_state(engine);
      const vibrobed::IntruderState state = vibrobed::make_intruder_state(engine);
      bag.write("/vibrobed/bed_state", bed.header.stamp, bed);
      bag.write("/vibrobed/intruder/state", state.header.stamp, state);
      recorded[bed.header.stamp.toNSec()] = bed;
    }
  }
  ASSERT_GE(recorded.rbegin()->second.intruder_index, 0) << "the scene should insert an intruder";

  // 2. The launch file in replay mode.
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    setpgid(0, 0);
    const std::string bag_arg = "bag:=" + g_bag;
    std::freopen("/dev/null", "w", stdout);
    execlp("roslaunch", "roslaunch", "vibrobed", "vibrobed.launch", "replay:=true", bag_arg.c_str(),
           static_cast<char*>(nullptr));
    _exit(127);
  }
  const bool got = wait_until(
      [] {
        std::lock_guard<std::mutex> lock(g_mutex);
        return !g_markers.empty() &&
               g_markers.back().markers.front().header.stamp.toSec() > g_duration_s - 0.05;
      },
      30.0);
  kill(-pid, SIGINT);
  int status = 0;
  bool ended = wait_until([&] { return waitpid(pid, &status, WNOHANG) == pid; }, 20.0);
  if (!ended) {
    kill(-pid, SIGKILL);
    waitpid(pid, &status, 0);
  }
  ASSERT_TRUE(got) << "no markers of the end of the bag";

  // 3. Each marker array is the recorded bed at its stamp, rebuilt.
  std::lock_guard<std::mutex> lock(g_mutex);
  ASSERT_GT(g_markers.size(), 10u);
  std::size_t distinct = 0;
  std::uint64_t last = 0;
  for (const auto& array : g_markers) {
    const auto* granules = find(array, "granules", 0);
    ASSERT_NE(granules, nullptr);
    const std::uint64_t stamp = granules->header.stamp.toNSec();
    const auto it = recorded.find(stamp);
    ASSERT_NE(it, recorded.end()) << "marker stamp " << granules->header.stamp.toSec()
                                  << " is not a recorded bed_state";
    const auto expected = vibrobed::make_markers(it->second, vibrobed::MarkerOptions{});
    const auto* want = find(expected, "granules", 0);
    ASSERT_EQ(granules->points.size(), want->points.size());
    for (std::size_t i = 0; i < want->points.size(); ++i) {
      ASSERT_EQ(granules->points[i].x, want->points[i].x);
      ASSERT_EQ(granules->points[i].y, want->points[i].y);
    }
    const auto* intruder = find(array, "intruder", 0);
    ASSERT_NE(intruder, nullptr);
    EXPECT_EQ(intruder->action, find(expected, "intruder", 0)->action);
    const auto* floor = find(array, "floor", 0);
    ASSERT_NE(floor, nullptr);
    EXPECT_EQ(floor->points[0].y, it->second.floor_y_m);
    if (stamp != last) ++distinct;
    last = stamp;
  }
  EXPECT_GT(distinct, 10u) << "the replay should show the bed moving";
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "replay_test");
  ros::NodeHandle nh, pnh("~");
  pnh.getParam("scene", g_scene);
  pnh.getParam("bag", g_bag);
  pnh.getParam("duration", g_duration_s);
  ros::AsyncSpinner spinner(1);
  spinner.start();
  ros::Subscriber sub = nh.subscribe("/vibrobed/markers", 100, on_markers);
  const int result = RUN_ALL_TESTS();
  ros::shutdown();
  return result;
}

// rostest node (test/ros/robustness.test):
//  - a bad scene file (or a missing one) makes vibrobed_node print one FATAL line naming the
//    problem and exit with code 1;
//  - when the engine throws CollapseError (test/ros/collapse.yaml collapses at once), the
//    node reports it once on ROS_ERROR, pauses, keeps answering its services (refusing what
//    needs the engine), and ~reset_simulation starts it again with a monotonic /clock.
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <mutex>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Clock.h>
#include <rosgraph_msgs/Log.h>
#include <std_srvs/Empty.h>

#include "test_util.hpp"
#include "vibrobed/InsertIntruder.h"
#include "vibrobed/SetVibration.h"

using vibrobed_test::sleep_wall;
using vibrobed_test::wait_until;

namespace {

std::string g_bad_scene;
std::mutex g_mutex;
std::vector<double> g_clock;
std::vector<std::string> g_errors;  // ERROR-level /rosout lines of /vibrobed

void on_clock(const rosgraph_msgs::Clock::ConstPtr& m) {
  std::lock_guard<std::mutex> lock(g_mutex);
  g_clock.push_back(m->clock.toSec());
}
void on_log(const rosgraph_msgs::Log::ConstPtr& m) {
  if (m->name != "/vibrobed" || m->level < rosgraph_msgs::Log::ERROR) return;
  std::lock_guard<std::mutex> lock(g_mutex);
  g_errors.push_back(m->msg);
}
double last_clock() {
  std::lock_guard<std::mutex> lock(g_mutex);
  return g_clock.empty() ? 0.0 : g_clock.back();
}
std::size_t error_count() {
  std::lock_guard<std::mutex> lock(g_mutex);
  return g_errors.size();
}

struct NodeRun {
  int exit_code = -1;
  std::vector<std::string> lines;  // non-empty output lines
};

NodeRun run_node(const std::string& name, const std::string& scene) {
  NodeRun run;
  const std::string command =
      "rosrun vibrobed vibrobed_node __name:=" + name + " _scene:=" + scene + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return run;
  std::array<char, 4096> buffer{};
  std::string text;
  while (fgets(buffer.data(), buffer.size(), pipe)) text += buffer.data();
  const int status = pclose(pipe);
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line))
    if (!line.empty()) run.lines.push_back(line);
  return run;
}

bool call_empty(const std::string& name) {
  std_srvs::Empty srv;
  return ros::service::waitForService(name, ros::Duration(10.0)) && ros::service::call(name, srv);
}

}  // namespace

TEST(VibrobedRobustness, BadSceneFileGivesOneFatalLineAndExitCode1) {
  const NodeRun bad = run_node("bad_scene_node", g_bad_scene);
  EXPECT_EQ(bad.exit_code, 1);
  ASSERT_EQ(bad.lines.size(), 1u) << (bad.lines.empty() ? "" : bad.lines.back());
  EXPECT_NE(bad.lines[0].find("FATAL"), std::string::npos) << bad.lines[0];
  EXPECT_NE(bad.lines[0].find("vibration.gamma"), std::string::npos) << bad.lines[0];

  const NodeRun missing = run_node("missing_scene_node", "/nonexistent/vibrobed_scene.yaml");
  EXPECT_EQ(missing.exit_code, 1);
  ASSERT_EQ(missing.lines.size(), 1u);
  EXPECT_NE(missing.lines[0].find("FATAL"), std::string::npos) << missing.lines[0];
  EXPECT_NE(missing.lines[0].find("/nonexistent/vibrobed_scene.yaml"), std::string::npos)
      << missing.lines[0];
}

TEST(VibrobedRobustness, CollapseIsReportedOncePausesAndTheNodeStaysAlive) {
  // The node starts paused so that this test hears its /rosout from the first line.
  ASSERT_TRUE(ros::service::waitForService("/vibrobed/unpause_physics", ros::Duration(20.0)));
  sleep_wall(1.0);
  ASSERT_EQ(error_count(), 0u);
  ASSERT_TRUE(call_empty("/vibrobed/unpause_physics"));
  ASSERT_TRUE(wait_until([] { return error_count() >= 1; }, 10.0)) << "no ROS_ERROR";
  sleep_wall(1.0);
  const double stuck = last_clock();
  EXPECT_GT(stuck, 0.0);
  EXPECT_LT(stuck, 0.1) << "the collapse scene should stop within 0.1 s of simulated time";
  {
    std::lock_guard<std::mutex> lock(g_mutex);
    ASSERT_EQ(g_errors.size(), 1u);
    EXPECT_NE(g_errors[0].find("reset_simulation"), std::string::npos) << g_errors[0];
  }

  // Alive: services answer, refusing what needs the engine; unpausing does not restart it.
  vibrobed::SetVibration vib;
  vib.request.frequency_hz = 12.0;
  ASSERT_TRUE(ros::service::call("/vibrobed/set_vibration", vib));
  EXPECT_FALSE(vib.response.success);
  EXPECT_NE(vib.response.status_message.find("collapse"), std::string::npos);
  vibrobed::InsertIntruder ins;
  ins.request.diameter_ratio = 3.0;
  ins.request.mass_ratio = 1.0;
  ASSERT_TRUE(ros::service::call("/vibrobed/insert_intruder", ins));
  EXPECT_FALSE(ins.response.success);
  ASSERT_TRUE(call_empty("/vibrobed/unpause_physics"));
  sleep_wall(0.5);
  EXPECT_EQ(last_clock(), stuck);
  EXPECT_EQ(error_count(), 1u) << "the collapse must be reported once";

  // Reset: a fresh engine runs (and, with this scene, collapses again: one more report);
  // the clock goes on from where it stopped.
  ASSERT_TRUE(call_empty("/vibrobed/reset_simulation"));
  ASSERT_TRUE(call_empty("/vibrobed/unpause_physics"));
  ASSERT_TRUE(wait_until([] { return error_count() >= 2; }, 10.0));
  sleep_wall(0.5);
  EXPECT_GT(last_clock(), stuck + 0.001);
  EXPECT_EQ(error_count(), 2u);
  std::lock_guard<std::mutex> lock(g_mutex);
  for (std::size_t i = 1; i < g_clock.size(); ++i) ASSERT_GE(g_clock[i], g_clock[i - 1]);
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "robustness_test");
  ros::NodeHandle nh, pnh("~");
  pnh.getParam("bad_scene", g_bad_scene);
  ros::AsyncSpinner spinner(2);
  spinner.start();
  ros::Subscriber s1 = nh.subscribe("/clock", 5000, on_clock);
  ros::Subscriber s2 = nh.subscribe("/rosout", 1000, on_log);
  const int result = RUN_ALL_TESTS();
  ros::shutdown();
  return result;
}

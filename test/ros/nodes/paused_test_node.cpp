// rostest node (test/ros/paused.test): vibrobed.launch with paused:=true publishes, as gazebo
// does, from the start and while paused: /clock (the start time, republished, never 0),
// ~run_info (latched) and ~vibration (latched); ~unpause_physics then starts simulated time.
#include <mutex>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Clock.h>
#include <std_srvs/Empty.h>

#include "test_util.hpp"
#include "vibrobed/RunInfo.h"
#include "vibrobed/Vibration.h"

using vibrobed_test::sleep_wall;
using vibrobed_test::wait_until;

namespace {

std::mutex g_mutex;
std::vector<double> g_clock;
std::vector<vibrobed::RunInfo> g_run_info;
std::vector<vibrobed::Vibration> g_vibration;

std::size_t clock_count() {
  std::lock_guard<std::mutex> lock(g_mutex);
  return g_clock.size();
}
double last_clock() {
  std::lock_guard<std::mutex> lock(g_mutex);
  return g_clock.empty() ? -1.0 : g_clock.back();
}

void on_clock(const rosgraph_msgs::Clock::ConstPtr& m) {
  std::lock_guard<std::mutex> lock(g_mutex);
  g_clock.push_back(m->clock.toSec());
}
void on_run_info(const vibrobed::RunInfo::ConstPtr& m) {
  std::lock_guard<std::mutex> lock(g_mutex);
  g_run_info.push_back(*m);
}
void on_vibration(const vibrobed::Vibration::ConstPtr& m) {
  std::lock_guard<std::mutex> lock(g_mutex);
  g_vibration.push_back(*m);
}

}  // namespace

TEST(VibrobedPaused, ClockRunInfoAndVibrationFromAPausedStart) {
  ASSERT_TRUE(wait_until([] { return clock_count() >= 3; }, 20.0))
      << "no /clock from the paused node";
  {
    std::lock_guard<std::mutex> lock(g_mutex);
    for (double c : g_clock) {
      EXPECT_GT(c, 0.0) << "/clock must never be 0";
      EXPECT_EQ(c, g_clock.front()) << "simulated time moved while paused";
      EXPECT_LE(c, 1e-6) << "the start time";
    }
  }
  ASSERT_TRUE(wait_until(
      [] {
        std::lock_guard<std::mutex> lock(g_mutex);
        return !g_run_info.empty() && !g_vibration.empty();
      },
      10.0))
      << "~run_info or ~vibration missing while paused";
  {
    std::lock_guard<std::mutex> lock(g_mutex);
    EXPECT_NE(g_run_info.front().scene_file.find("small_bed.yaml"), std::string::npos)
        << g_run_info.front().scene_file;
    EXPECT_NE(g_run_info.front().scene_yaml.find("ros_test_small_bed"), std::string::npos);
    EXPECT_NEAR(g_vibration.front().frequency_hz, 10.0, 1e-9);
  }
  // Still paused a second later: the clock is republished, unchanged.
  const std::size_t n = clock_count();
  const double c0 = last_clock();
  sleep_wall(1.0);
  EXPECT_GT(clock_count(), n);
  EXPECT_EQ(last_clock(), c0);

  std_srvs::Empty srv;
  ASSERT_TRUE(ros::service::waitForService("/vibrobed/unpause_physics", ros::Duration(10.0)));
  ASSERT_TRUE(ros::service::call("/vibrobed/unpause_physics", srv));
  EXPECT_TRUE(wait_until([] { return last_clock() > 0.05; }, 10.0)) << "unpause did not start";
  std::lock_guard<std::mutex> lock(g_mutex);
  for (std::size_t i = 1; i < g_clock.size(); ++i) ASSERT_GE(g_clock[i], g_clock[i - 1]);
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "paused_test");
  ros::NodeHandle nh;
  ros::AsyncSpinner spinner(2);
  spinner.start();
  ros::Subscriber s1 = nh.subscribe("/clock", 1000, on_clock);
  ros::Subscriber s2 = nh.subscribe("/vibrobed/run_info", 10, on_run_info);
  ros::Subscriber s3 = nh.subscribe("/vibrobed/vibration", 10, on_vibration);
  const int result = RUN_ALL_TESTS();
  spinner.stop();
  ros::shutdown();
  return result;
}

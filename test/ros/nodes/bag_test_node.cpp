// rostest node (test/ros/bag.test): launch/vibrobed.launch runs with record:=true and a
// bounded ~duration; once the node has stopped by itself, this test asks rosbag record to
// shut down (the same path as its SIGINT handler: ros::requestShutdown), waits for the bag to
// be closed (NAME.bag.active renamed to NAME.bag) and reads it back with rosbag::View:
//  - the bag opens (it is indexed);
//  - ~intruder/state and ~bed_state hold exactly rate x duration messages, stamped at exact
//    multiples of 1/rate of simulated time;
//  - the intruder appears at the scene's insertion time and stays;
//  - /clock is monotonic and ends at the duration; ~run_info and ~performance are there.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <ros/master.h>
#include <ros/network.h>
#include <ros/ros.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <rosgraph_msgs/Clock.h>
#include <xmlrpcpp/XmlRpcClient.h>

#include "test_util.hpp"
#include "vibrobed/BedState.h"
#include "vibrobed/IntruderState.h"
#include "vibrobed/Performance.h"
#include "vibrobed/RunInfo.h"

using vibrobed_test::wait_until;

namespace {

struct Params {
  std::string bag, sim_node = "/vibrobed", recorder_node = "/record", scene_name;
  double duration_s = 4.0, intruder_rate_hz = 100.0, bed_state_rate_hz = 50.0;
  double insert_time_s = 0.05, diameter_ratio = 5.0, mass_ratio = 2.0;
  int num_disks = 60;
};
Params g_params;

bool file_exists(const std::string& path) {
  return std::ifstream(path).good();
}

bool node_running(const std::string& name) {
  std::vector<std::string> nodes;
  if (!ros::master::getNodes(nodes)) return false;
  for (const auto& n : nodes)
    if (n == name) return true;
  return false;
}

/// What `rosnode kill` does: the node's XML-RPC shutdown call.
bool request_shutdown(const std::string& node) {
  XmlRpc::XmlRpcValue args, result, payload;
  args[0] = ros::this_node::getName();
  args[1] = node;
  if (!ros::master::execute("lookupNode", args, result, payload, true)) return false;
  std::string host;
  uint32_t port = 0;
  if (!ros::network::splitURI(static_cast<std::string>(payload), host, port)) return false;
  XmlRpc::XmlRpcClient client(host.c_str(), static_cast<int>(port), "/");
  XmlRpc::XmlRpcValue call_args, call_result;
  call_args[0] = ros::this_node::getName();
  call_args[1] = std::string("bag test: the run is over");
  return client.execute("shutdown", call_args, call_result);
}

template <typename M>
std::vector<M> read_topic(const rosbag::Bag& bag, const std::string& topic) {
  std::vector<M> out;
  rosbag::View view(bag, rosbag::TopicQuery(std::vector<std::string>{topic}));
  for (const rosbag::MessageInstance& m : view) {
    auto p = m.instantiate<M>();
    if (p) out.push_back(*p);
  }
  return out;
}

}  // namespace

TEST(VibrobedBag, RecordedBagHoldsEverySampleAndReadsBack) {
  const Params& p = g_params;
  ASSERT_FALSE(p.bag.empty());
  // The run: wait for the node to appear, then to stop after ~duration.
  ASSERT_TRUE(wait_until([&] { return node_running(p.sim_node); }, 20.0)) << p.sim_node;
  ASSERT_TRUE(wait_until([&] { return !node_running(p.sim_node); }, 40.0))
      << p.sim_node << " did not stop after ~duration";
  ASSERT_TRUE(node_running(p.recorder_node)) << p.recorder_node;
  ASSERT_TRUE(request_shutdown(p.recorder_node));
  ASSERT_TRUE(
      wait_until([&] { return file_exists(p.bag) && !file_exists(p.bag + ".active"); }, 20.0))
      << "the bag was not closed: " << p.bag
      << (file_exists(p.bag + ".active") ? ".active left" : "");

  rosbag::Bag bag;
  ASSERT_NO_THROW(bag.open(p.bag, rosbag::bagmode::Read)) << "bag not readable or not indexed";
  const std::string ns = p.sim_node;

  const auto intruder = read_topic<vibrobed::IntruderState>(bag, ns + "/intruder/state");
  const auto beds = read_topic<vibrobed::BedState>(bag, ns + "/bed_state");
  const auto infos = read_topic<vibrobed::RunInfo>(bag, ns + "/run_info");
  const auto perf = read_topic<vibrobed::Performance>(bag, ns + "/performance");
  const auto clock = read_topic<rosgraph_msgs::Clock>(bag, "/clock");

  // Every sample: rate x duration, at exact multiples of 1/rate.
  const auto n_intruder = static_cast<std::size_t>(std::llround(p.intruder_rate_hz * p.duration_s));
  const auto n_bed = static_cast<std::size_t>(std::llround(p.bed_state_rate_hz * p.duration_s));
  ASSERT_EQ(intruder.size(), n_intruder);
  ASSERT_EQ(beds.size(), n_bed);
  for (std::size_t k = 0; k < intruder.size(); ++k)
    ASSERT_NEAR(intruder[k].header.stamp.toSec(), (k + 1) / p.intruder_rate_hz, 1e-6) << k;
  for (std::size_t k = 0; k < beds.size(); ++k) {
    ASSERT_NEAR(beds[k].header.stamp.toSec(), (k + 1) / p.bed_state_rate_hz, 1e-6) << k;
    ASSERT_EQ(beds[k].x_m.size(), static_cast<std::size_t>(p.num_disks));
    ASSERT_EQ(beds[k].radius_m.size(), static_cast<std::size_t>(p.num_disks));
    ASSERT_EQ(beds[k].header.frame_id, "bed");
  }

  // The intruder: absent before the insertion time, then present with the scene's sizes.
  std::size_t first_present = intruder.size();
  for (std::size_t k = 0; k < intruder.size(); ++k)
    if (intruder[k].present) {
      first_present = k;
      break;
    }
  ASSERT_LT(first_present, intruder.size()) << "the intruder never appeared";
  EXPECT_GE(intruder[first_present].header.stamp.toSec(), p.insert_time_s - 1e-9);
  EXPECT_LT(intruder[first_present].header.stamp.toSec(), p.insert_time_s + 0.5);
  for (std::size_t k = first_present; k < intruder.size(); ++k) {
    ASSERT_TRUE(intruder[k].present) << k;
    ASSERT_NEAR(intruder[k].diameter_ratio, p.diameter_ratio, 1e-9);
    ASSERT_NEAR(intruder[k].mass_ratio, p.mass_ratio, 1e-9);
    ASSERT_TRUE(std::isfinite(intruder[k].x_unwrapped_m) && std::isfinite(intruder[k].y_m));
  }
  EXPECT_GE(beds.back().intruder_index, 0);

  // /clock: monotonic, never 0, and it reached the end of the run.
  ASSERT_GT(clock.size(), 100u);
  for (std::size_t i = 1; i < clock.size(); ++i)
    ASSERT_GE(clock[i].clock.toSec(), clock[i - 1].clock.toSec()) << i;
  EXPECT_GT(clock.front().clock.toSec(), 0.0);
  EXPECT_NEAR(clock.back().clock.toSec(), p.duration_s, 1e-6);

  ASSERT_EQ(infos.size(), 1u);
  EXPECT_FALSE(infos[0].package_version.empty());
  EXPECT_NE(infos[0].scene_yaml.find(p.scene_name), std::string::npos);
  EXPECT_GE(perf.size(), 1u);
  bag.close();
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "bag_test");
  ros::NodeHandle pnh("~");
  pnh.getParam("bag", g_params.bag);
  pnh.getParam("sim_node", g_params.sim_node);
  pnh.getParam("recorder_node", g_params.recorder_node);
  pnh.getParam("scene_name", g_params.scene_name);
  pnh.getParam("duration", g_params.duration_s);
  pnh.getParam("intruder_rate_hz", g_params.intruder_rate_hz);
  pnh.getParam("bed_state_rate_hz", g_params.bed_state_rate_hz);
  pnh.getParam("insert_time", g_params.insert_time_s);
  pnh.getParam("diameter_ratio", g_params.diameter_ratio);
  pnh.getParam("mass_ratio", g_params.mass_ratio);
  pnh.getParam("num_disks", g_params.num_disks);
  // A bag of an earlier run must not pass for this one (the recorder writes NAME.bag.active
  // until it closes the bag, so removing NAME.bag now is safe).
  std::remove(g_params.bag.c_str());
  ros::AsyncSpinner spinner(1);
  spinner.start();
  const int result = RUN_ALL_TESTS();
  ros::shutdown();
  return result;
}

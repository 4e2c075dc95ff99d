// rostest node (test/ros/manipulation_demo.test): the closed-loop manipulation demo's
// controller (vibrobed_manipulation_controller) against a running vibrobed_node on
// config/manipulation_demo.yaml, closed mode, target at A's insertion x:
//  - bad parameters give one ROS_FATAL line naming the parameter and what is allowed, and exit
//    status 1: a local one (~mode) and one only the bed can judge (~hold_frequency_hz far
//    beyond the bed's range: the bed's refusal is quoted);
//  - the controller switches the bed to its hold setting after A is inserted (a ~vibration
//    message with the hold f and Gamma, stamped after A's insertion time and with a larger
//    change count than before), writes its result file with every key (one "key: value" a
//    line, mode closed, at least one switch, time in hold > 0) and exits with status 0.
// The hold setting and A's insertion time are read from the parameter server and ~run_info,
// not copied here. The tests run in the order written.
#include <sys/wait.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <ros/ros.h>
#include <ros/topic.h>
#include <yaml-cpp/yaml.h>

#include "test_util.hpp"
#include "vibrobed/RunInfo.h"
#include "vibrobed/Vibration.h"

using vibrobed_test::wait_until;

namespace {

std::mutex g_mutex;
std::vector<vibrobed::Vibration> g_vibration;

void on_vibration(const vibrobed::Vibration::ConstPtr& msg) {
  std::lock_guard<std::mutex> lock(g_mutex);
  g_vibration.push_back(*msg);
}

// Runs a shell command, returns (exit status, stdout + stderr).
std::pair<int, std::string> run(const std::string& command) {
  std::string out;
  FILE* p = popen((command + " 2>&1").c_str(), "r");
  if (!p) return {-1, "popen failed"};
  std::array<char, 4096> buf{};
  while (fgets(buf.data(), buf.size(), p)) out += buf.data();
  const int status = pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

std::string fatal_lines(const std::string& out) {
  std::istringstream in(out);
  std::string line, fatal;
  int n = 0;
  while (std::getline(in, line))
    if (line.find("FATAL") != std::string::npos) {
      fatal += line + "\n";
      ++n;
    }
  return n == 1 ? fatal : "(" + std::to_string(n) + " FATAL lines)\n" + out;
}

bool read_file(const std::string& path, std::string* text) {
  std::ifstream in(path);
  if (!in) return false;
  std::stringstream s;
  s << in.rdbuf();
  *text = s.str();
  return true;
}

double param_or_nan(const std::string& name) {
  double v = std::nan("");
  ros::param::get(name, v);
  return v;
}

}  // namespace

// Runs while the bed is up (the test's first few seconds of its 6 s of sim time at rtf 1).
TEST(ManipulationDemo, BadParametersGiveOneFatalLineAndExitStatus1) {
  {
    const auto [rc, out] =
        run("rosrun vibrobed vibrobed_manipulation_controller __name:=bad_mode _mode:=sideways");
    EXPECT_EQ(rc, 1) << out;
    const std::string fatal = fatal_lines(out);
    EXPECT_NE(fatal.find("~mode"), std::string::npos) << fatal;
    EXPECT_NE(fatal.find("closed, open"), std::string::npos) << fatal;
  }
  {
    // 1e5 Hz: far beyond any bed's range; the controller has no limit of its own, the bed's
    // refusal names the field and its range.
    const auto [rc, out] =
        run("rosrun vibrobed vibrobed_manipulation_controller __name:=bad_hold "
            "_hold_frequency_hz:=100000.0 _connect_timeout:=20.0");
    EXPECT_EQ(rc, 1) << out;
    const std::string fatal = fatal_lines(out);
    EXPECT_NE(fatal.find("~hold_frequency_hz = 100000"), std::string::npos) << fatal;
    EXPECT_NE(fatal.find("refused by the bed"), std::string::npos) << fatal;
    // the bed's own line about the frequency follows
    EXPECT_NE(fatal.find("frequency", fatal.find("refused by the bed")), std::string::npos)
        << fatal;
  }
}

TEST(ManipulationDemo, ControllerHoldsAWritesEveryKeyAndExitsCleanly) {
  ros::NodeHandle nh, pnh("~");
  std::string result_file, exit_file;
  ASSERT_TRUE(pnh.getParam("result_file", result_file));
  ASSERT_TRUE(pnh.getParam("exit_file", exit_file));
  const auto info =
      ros::topic::waitForMessage<vibrobed::RunInfo>("/vibrobed/run_info", nh, ros::Duration(30.0));
  ASSERT_TRUE(info) << "no /vibrobed/run_info";
  const YAML::Node scene = YAML::Load(info->scene_yaml);
  ASSERT_TRUE(scene["intruders"] && scene["intruders"].size() >= 2);
  const double insert_a = scene["intruders"][0]["insert_time_s"].as<double>();
  const double hold_f = param_or_nan("/manipulation_controller/hold_frequency_hz");
  const double hold_gamma = param_or_nan("/manipulation_controller/hold_gamma");
  ASSERT_TRUE(std::isfinite(hold_f) && std::isfinite(hold_gamma));

  // The controller's exit status, written by test/ros/exit_status.sh when it ends.
  std::string exit_text;
  ASSERT_TRUE(wait_until([&] { return read_file(exit_file, &exit_text); }, 60.0))
      << "the controller did not end within 60 s of wall time";
  EXPECT_EQ(std::stoi(exit_text), 0) << "the controller's exit status";

  std::string text;
  ASSERT_TRUE(read_file(result_file, &text)) << "no result file " << result_file;
  std::map<std::string, std::string> values;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    const auto colon = line.find(": ");
    ASSERT_NE(colon, std::string::npos) << "not 'key: value': " << line;
    EXPECT_TRUE(values.emplace(line.substr(0, colon), line.substr(colon + 2)).second)
        << "key twice: " << line;
  }
  for (const char* key : {"mode",
                          "seed",
                          "success",
                          "duration_s",
                          "end_s",
                          "eval_s",
                          "target_x_d0",
                          "tolerance_d0",
                          "release_d0",
                          "width_d0",
                          "free_frequency_hz",
                          "free_gamma",
                          "hold_frequency_hz",
                          "hold_gamma",
                          "open_switch_s",
                          "a_id",
                          "b_id",
                          "samples",
                          "eval_samples",
                          "eval_samples_expected",
                          "a_in_tolerance_eval_s",
                          "a_in_tolerance_eval_fraction",
                          "a_in_tolerance_total_s",
                          "a_first_reach_s",
                          "a_final_distance_d0",
                          "a_final_x_d0",
                          "hold_time_s",
                          "switches",
                          "commands",
                          "refused",
                          "vibration_changes",
                          "a_net_displacement_hold_d0",
                          "a_rms_displacement_hold_d0",
                          "b_net_displacement_d0",
                          "b_net_displacement_hold_d0",
                          "b_rms_displacement_hold_d0",
                          "wall_time_s"})
    EXPECT_EQ(values.count(key), 1u) << "result file has no key " << key << ":\n" << text;
  EXPECT_EQ(values["mode"], "closed");
  EXPECT_TRUE(values["success"] == "true" || values["success"] == "false") << values["success"];
  EXPECT_GE(std::stoi(values["switches"]), 1) << text;
  EXPECT_GT(std::stod(values["hold_time_s"]), 0.0) << text;
  EXPECT_EQ(std::stoi(values["refused"]), 0) << text;
  EXPECT_EQ(std::stoi(values["eval_samples"]), std::stoi(values["eval_samples_expected"]))
      << "the controller missed samples:\n"
      << text;

  // The bed applied the hold setting after A was inserted: ~vibration is stamped with the sim
  // time of the change it reports (the latched one too, so a late subscription still sees it);
  // the controller's start-up check of both settings happens before A's insertion.
  std::lock_guard<std::mutex> lock(g_mutex);
  ASSERT_FALSE(g_vibration.empty()) << "no ~vibration message";
  bool hold_seen = false;
  for (const vibrobed::Vibration& v : g_vibration)
    if (v.header.stamp.toSec() > insert_a && v.changes >= 1 &&
        std::abs(v.frequency_hz - hold_f) <= 1e-6 * hold_f &&
        std::abs(v.gamma - hold_gamma) <= 1e-6 * std::max(1.0, hold_gamma))
      hold_seen = true;
  std::ostringstream seen;
  for (const vibrobed::Vibration& v : g_vibration)
    seen << " (t " << v.header.stamp.toSec() << ", f " << v.frequency_hz << ", Gamma " << v.gamma
         << ", changes " << v.changes << ")";
  EXPECT_TRUE(hold_seen) << "no applied hold setting (" << hold_f << " Hz, Gamma " << hold_gamma
                         << ") after A's insertion at " << insert_a << " s; seen:" << seen.str();
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "manipulation_demo_test");
  ros::NodeHandle nh;
  // From the start: ~vibration is latched, later messages are the bed's applied changes.
  ros::Subscriber sub = nh.subscribe("/vibrobed/vibration", 100, on_vibration);
  ros::AsyncSpinner spinner(1);
  spinner.start();
  return RUN_ALL_TESTS();
}

// rostest node (test/ros/loggers.test): the node's logger services are safe to call again and
// again (docs/ros.md, "Logging"). With roscpp's own ~get_loggers the second call kills any
// roscpp node of Debian 12 (SIGSEGV in log4cxx); the node serves its own. Checks:
//  - ~get_loggers answers ten times in a row, lists "ros" and "ros.vibrobed", and the level of
//    ros.vibrobed is the one set by the ROSCONSOLE_CONFIG_FILE the launch file passed;
//  - ~set_logger_level (roscpp's) changes a level, and ~get_loggers reports it, several times;
//  - after each round the node is alive: /clock still advances and its services answer.
#include <map>
#include <string>

#include <gtest/gtest.h>
#include <ros/ros.h>
#include <roscpp/GetLoggers.h>
#include <roscpp/SetLoggerLevel.h>
#include <rosgraph_msgs/Clock.h>
#include <std_srvs/Empty.h>

#include "test_util.hpp"

using vibrobed_test::wait_until;

namespace {

std::string g_node = "/vibrobed";
std::string g_config_level = "warn";  // ros.vibrobed's level in the launch's config file
double g_last_clock_s = 0.0;

void on_clock(const rosgraph_msgs::Clock& msg) {
  g_last_clock_s = msg.clock.toSec();
}

/// ~get_loggers as a name -> level map; false when the call fails (e.g. the node died).
bool get_loggers(std::map<std::string, std::string>& levels) {
  roscpp::GetLoggers srv;
  if (!ros::service::call(g_node + "/get_loggers", srv)) return false;
  levels.clear();
  for (const auto& logger : srv.response.loggers) levels[logger.name] = logger.level;
  return true;
}

bool set_level(const std::string& logger, const std::string& level) {
  roscpp::SetLoggerLevel srv;
  srv.request.logger = logger;
  srv.request.level = level;
  return ros::service::call(g_node + "/set_logger_level", srv);
}

/// The node is alive: its sim clock moves on by 0.05 s and ~pause_physics exists.
void expect_alive(const char* when) {
  const double before = g_last_clock_s;
  EXPECT_TRUE(wait_until([&] { return g_last_clock_s > before + 0.05; }, 10.0))
      << "/clock stopped at " << before << " s " << when;
  EXPECT_TRUE(ros::service::exists(g_node + "/pause_physics", false)) << when;
}

TEST(Loggers, GetLoggersAgainAndAgain) {
  ASSERT_TRUE(ros::service::waitForService(g_node + "/get_loggers", ros::Duration(20)));
  ASSERT_TRUE(wait_until([] { return g_last_clock_s > 0.0; }, 20.0)) << "no /clock";
  for (int call = 1; call <= 10; ++call) {
    std::map<std::string, std::string> levels;
    ASSERT_TRUE(get_loggers(levels)) << "~get_loggers call " << call << " failed";
    EXPECT_EQ(levels.count("ros"), 1u) << call;
    ASSERT_EQ(levels.count("ros.vibrobed"), 1u) << call;
    EXPECT_EQ(levels["ros.vibrobed"], g_config_level) << "call " << call;
    EXPECT_EQ(levels["ros.roscpp.superdebug"], "warn") << "rosconsole's own default";
  }
  expect_alive("after ten ~get_loggers calls");
}

TEST(Loggers, SetLoggerLevelThenGetLoggers) {
  ASSERT_TRUE(ros::service::waitForService(g_node + "/set_logger_level", ros::Duration(20)));
  for (int round = 1; round <= 3; ++round) {
    for (const std::string level : {"error", "info", g_config_level.c_str()}) {
      ASSERT_TRUE(set_level("ros.vibrobed", level)) << "round " << round << " " << level;
      std::map<std::string, std::string> levels;
      ASSERT_TRUE(get_loggers(levels)) << "round " << round;
      EXPECT_EQ(levels["ros.vibrobed"], level) << "round " << round;
    }
  }
  // A logger that did not exist yet: log4cxx creates it (the first use of the repository after
  // roscpp's get_loggers would have freed it).
  ASSERT_TRUE(set_level("ros.vibrobed.probe", "debug"));
  std::map<std::string, std::string> levels;
  ASSERT_TRUE(get_loggers(levels));
  EXPECT_EQ(levels["ros.vibrobed.probe"], "debug");
  // An unknown level is refused (roscpp's handler), and changes nothing.
  EXPECT_FALSE(set_level("ros.vibrobed", "loud"));
  ASSERT_TRUE(get_loggers(levels));
  EXPECT_EQ(levels["ros.vibrobed"], g_config_level);
  expect_alive("after ~set_logger_level and ~get_loggers rounds");
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "loggers_test");
  ros::NodeHandle nh, pnh("~");
  pnh.param("node", g_node, g_node);
  pnh.param("config_level", g_config_level, g_config_level);
  ros::Subscriber clock_sub = nh.subscribe("/clock", 10, on_clock);
  ros::AsyncSpinner spinner(1);
  spinner.start();
  return RUN_ALL_TESTS();
}

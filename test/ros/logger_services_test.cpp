// vibrobed::current_loggers, the reply of the node's own ~get_loggers (logger_services.hpp):
// the loggers log4cxx knows with their effective levels, named as roscpp names them, and safe
// to ask for again and again (roscpp's ros::console::get_loggers frees log4cxx's repository
// on Debian 12: a second call crashes).
#include <map>
#include <string>

#include <gtest/gtest.h>
#include <ros/console.h>

#include "vibrobed/ros/logger_services.hpp"

namespace {

std::map<std::string, std::string> levels() {
  std::map<std::string, std::string> out;
  for (const auto& logger : vibrobed::current_loggers()) out[logger.name] = logger.level;
  return out;
}

TEST(LoggerServices, ListsLoggersWithTheirLevelsAgainAndAgain) {
  ros::console::initialize();
  namespace lv = ros::console::levels;
  const std::map<lv::Level, std::string> names = {{lv::Debug, "debug"},
                                                  {lv::Info, "info"},
                                                  {lv::Warn, "warn"},
                                                  {lv::Error, "error"},
                                                  {lv::Fatal, "fatal"}};
  for (int round = 0; round < 3; ++round) {
    for (const auto& [level, name] : names) {
      ASSERT_TRUE(ros::console::set_logger_level("ros.vibrobed_test.probe", level));
      const auto now = levels();
      ASSERT_EQ(now.count("ros.vibrobed_test.probe"), 1u);
      EXPECT_EQ(now.at("ros.vibrobed_test.probe"), name) << "round " << round;
      EXPECT_EQ(now.count("ros"), 1u);
    }
  }
}

TEST(LoggerServices, ChildKeepsItsOwnLevel) {
  ros::console::initialize();
  ASSERT_TRUE(
      ros::console::set_logger_level("ros.vibrobed_test.parent", ros::console::levels::Error));
  ASSERT_TRUE(ros::console::set_logger_level("ros.vibrobed_test.parent.child",
                                             ros::console::levels::Error));
  ASSERT_TRUE(
      ros::console::set_logger_level("ros.vibrobed_test.parent", ros::console::levels::Warn));
  auto now = levels();
  EXPECT_EQ(now.at("ros.vibrobed_test.parent"), "warn");
  EXPECT_EQ(now.at("ros.vibrobed_test.parent.child"), "error");  // its own level wins
  EXPECT_EQ(now.at("ros.roscpp.superdebug"), "warn");            // rosconsole's default
}

}  // namespace

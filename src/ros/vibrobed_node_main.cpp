// vibrobed_node: the granular bed in real time (see docs/ros.md). A bad scene or parameter
// gives one ROS_FATAL line and exit code 1. ~get_loggers is the node's own (logger_services.hpp):
// roscpp's crashes the node on Debian 12.
#include <exception>

#include <ros/ros.h>

#include "vibrobed/ros/bed_node.hpp"
#include "vibrobed/ros/logger_services.hpp"

int main(int argc, char** argv) {
  ros::init(argc, argv, "vibrobed");
  ros::NodeHandle nh, pnh("~");
  try {
    vibrobed::LoggerServices logger_services(pnh);
    vibrobed::BedNode node(nh, pnh);
    ros::AsyncSpinner spinner(2);  // services, dynamic_reconfigure, replay subscriber
    spinner.start();
    node.start();
    ros::waitForShutdown();
  } catch (const std::exception& e) {
    ROS_FATAL("vibrobed: %s", e.what());
    return 1;
  }
  return 0;
}

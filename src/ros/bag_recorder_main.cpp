// vibrobed_recorder: records topics into a bag without ever dropping a message silently (see
// bag_recorder.hpp and docs/ros.md, "Soak"). SIGINT and SIGTERM close the bag cleanly. Exit
// status: 0 every received message written and none lost upstream, 1 a message dropped or lost
// or the bag failed, 2 a bad parameter (one ROS_FATAL line) or an unwritable bag.
// ~get_loggers is the package's own (logger_services.hpp): roscpp's crashes a node on Debian 12.
#include <atomic>
#include <csignal>
#include <exception>

#include <ros/ros.h>

#include "vibrobed/ros/bag_recorder.hpp"
#include "vibrobed/ros/logger_services.hpp"

namespace {
std::atomic<bool> g_stop{false};
void request_stop(int) {
  g_stop = true;
}
}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "vibrobed_recorder", ros::init_options::NoSigintHandler);
  std::signal(SIGINT, request_stop);
  std::signal(SIGTERM, request_stop);
  ros::NodeHandle nh, pnh("~");
  try {
    vibrobed::LoggerServices logger_services(pnh);
    ros::AsyncSpinner spinner(1);  // the global queue: the logger services (not the recording)
    spinner.start();
    vibrobed::BagRecorder recorder(nh, pnh);
    return recorder.run([] { return g_stop.load(); });
  } catch (const std::exception& e) {
    ROS_FATAL("vibrobed_recorder: %s", e.what());
    return 2;
  }
}

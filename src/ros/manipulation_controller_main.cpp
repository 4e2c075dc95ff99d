// vibrobed_manipulation_controller: the closed-loop manipulation demo's controller (see
// docs/manipulation_controller.md). A bad parameter gives one ROS_FATAL line naming it and
// exit code 1; a normal end (sim time ~duration reached, result written) exits 0.
#include <exception>

#include <ros/ros.h>

#include "vibrobed/ros/manipulation_controller.hpp"

int main(int argc, char** argv) {
  ros::init(argc, argv, "manipulation_controller");
  ros::NodeHandle nh, pnh("~");
  try {
    vibrobed::ManipulationController controller(nh, pnh);
    controller.start();
    ros::spin();  // one thread: the samples are handled in order
    return controller.exit_code();
  } catch (const std::exception& e) {
    ROS_FATAL("manipulation_controller: %s", e.what());
    return 1;
  }
}

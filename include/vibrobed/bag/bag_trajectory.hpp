// The rosbag trajectory backend: one bag per trial with the node's topics and types
// (/vibrobed/run_info vibrobed/RunInfo, /vibrobed/intruder/state vibrobed/IntruderState), so
// rosbag and rviz users read ensemble trials like the node's recordings. ROS build only.
#pragma once

#include "vibrobed/experiment/trajectory.hpp"

namespace vibrobed::bag {

/// The backend: name "bag", extension ".bag".
experiment::StorageBackend bag_backend();

/// Registers bag_backend() with the experiment layer (and initialises ros::Time).
void register_bag_backend();

}  // namespace vibrobed::bag

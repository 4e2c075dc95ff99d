// Pure conversions from the ROS-free engine to the package's ROS messages. No node, no
// publishers, no clock: the same functions serve the node and the command line (bags).
//
// Frame "bed" (kBedFrame): x to the right along the floor, from the left wall (or the
// periodic seam) at x = 0 to x = W; y up, from the floor's mean height; z = 0 plane.
// Positions in metres, velocities in m/s, angles in rad, every stamp in simulated time.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <geometry_msgs/PoseStamped.h>
#include <ros/time.h>
#include <std_msgs/ColorRGBA.h>
#include <visualization_msgs/MarkerArray.h>

#include "vibrobed/BedState.h"
#include "vibrobed/IntruderState.h"
#include "vibrobed/Performance.h"
#include "vibrobed/RunInfo.h"
#include "vibrobed/core/engine.hpp"
#include "vibrobed/core/intruder_sample.hpp"

namespace vibrobed {

/// Frame id of every message of the package.
constexpr const char* kBedFrame = "bed";

/// The package version (package.xml), as written into ~run_info.
const char* package_version();

/// Simulated time [s] to a ROS stamp (rounded to the nanosecond; negative times clamp to 0).
ros::Time to_ros_time(double t_s);

/// What the converters need to know about the container and the reference granule.
struct BedGeometry {
  double width_m = 0.0;             ///< W [m]
  double ceiling_m = 0.0;           ///< ceiling height above the mean floor [m]
  bool periodic_x = true;           ///< false: side walls at x = 0 and x = W
  double granule_diameter_m = 0.0;  ///< d0 [m]
  double granule_mass_kg = 0.0;     ///< m0 [kg]
  double gravity_mps2 = 9.8;        ///< g [m/s^2]
};
BedGeometry bed_geometry(const Engine& engine);

/// ~intruder/state from a sample (stamped at its t_s) and back: the one conversion between
/// the core's IntruderSample and the message, used by the node and the bag backend.
IntruderState to_message(const IntruderSample& sample);
IntruderSample from_message(const IntruderState& msg);

/// ~intruder/state from the intruder's disk state. `intruder` empty: present = false and
/// every other field zero. `inserted_at_s` and `stamp` are on the same (simulated) clock.
IntruderState make_intruder_state(const std::optional<DiskState>& intruder,
                                  const BedGeometry& geometry, double inserted_at_s,
                                  const ros::Time& stamp);
/// ~intruder/state at engine.time(). The stamp and inserted_at_s are shifted by
/// `clock_offset_s` (the node's clock offset after resets; 0 for the command line).
IntruderState make_intruder_state(const Engine& engine, double clock_offset_s = 0.0);

/// ~intruder/pose from a present intruder: position (x wrapped, y, 0), rotation theta about z.
geometry_msgs::PoseStamped make_intruder_pose(const IntruderState& state);

/// ~bed_state from every disk at time t_s of the floor motion.
BedState make_bed_state(const std::vector<DiskState>& disks, const FloorMotion& floor, double t_s,
                        const BedGeometry& geometry, const ros::Time& stamp);
/// ~bed_state at engine.time(), stamped clock_offset_s + engine.time().
BedState make_bed_state(const Engine& engine, double clock_offset_s = 0.0);

/// Colour scale of the granules: |v| / reference_speed mapped onto a five-stop ramp
/// blue (0) - cyan (0.25) - green (0.5) - yellow (0.75) - red (>= 1). Alpha 1.
std_msgs::ColorRGBA speed_colour(double speed_mps, double reference_speed_mps);

/// Reference speed of the colour scale: the floor's peak speed A 2 pi f = Gamma g / (2 pi f)
/// (0.56 m/s in the main experiment); falls back to sqrt(g d0) when the floor is still.
double colour_reference_speed(const BedState& bed, double gravity_mps2 = 9.8);

struct MarkerOptions {
  bool show_text = true;      ///< a text marker with t, f, Gamma above the bed
  double gravity_mps2 = 9.8;  ///< for the colour scale's reference speed
};

/// ~markers, rebuilt from a BedState alone (the node and the replay mode share this):
///   ns "granules"  id 0  SPHERE_LIST, one point per granule, coloured by speed (in a
///                        periodic box a granule across the seam is drawn on both sides);
///   ns "intruder"  id 0  SPHERE at the intruder's true diameter (DELETE when absent),
///                  id 1  LINE_LIST spoke showing its rotation angle,
///                  id 2  SPHERE, its periodic image (translucent) while it crosses the
///                        seam;
///   ns "floor"     id 0  LINE_LIST at the floor's current height;
///   ns "walls"     id 0  LINE_LIST: ceiling, side walls (periodic seams drawn dimmer);
///   ns "info"      id 0  TEXT_VIEW_FACING with t, f, Gamma, A.
/// Every marker is in frame "bed" with the BedState's stamp.
visualization_msgs::MarkerArray make_markers(const BedState& bed, const MarkerOptions& options);

/// A counter sample for ~performance: engine counts at a wall-clock instant.
struct PerformanceSample {
  double wall_s = 0.0;  ///< steady clock [s]
  double sim_s = 0.0;   ///< simulated time [s] (the node's clock, monotonic)
  RunStats stats;
};

/// ~performance over the interval [before, after]: achieved real-time factor
/// (sim seconds per wall second), events per wall and per simulated second, cumulative
/// counts by type. `keeping_up` is decided by the caller (the node knows about pauses).
Performance make_performance(const PerformanceSample& before, const PerformanceSample& after,
                             double target_real_time_factor, bool keeping_up,
                             const ros::Time& stamp);

/// Latched ~run_info.
RunInfo make_run_info(const std::string& scene_file, const std::string& scene_yaml,
                      std::uint64_t seed, const ros::Time& stamp);

}  // namespace vibrobed

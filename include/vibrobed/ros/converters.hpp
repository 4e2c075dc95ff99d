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
#include <geometry_msgs/TransformStamped.h>
#include <ros/time.h>
#include <std_msgs/ColorRGBA.h>
#include <visualization_msgs/MarkerArray.h>

#include "vibrobed/RunProtocolAction.h"
#include "vibrobed/VibrationStep.h"

#include "vibrobed/BedState.h"
#include "vibrobed/IntruderArray.h"
#include "vibrobed/IntruderState.h"
#include "vibrobed/Performance.h"
#include "vibrobed/RunInfo.h"
#include "vibrobed/Vibration.h"
#include "vibrobed/core/engine.hpp"
#include "vibrobed/core/intruder_sample.hpp"

namespace vibrobed {

/// Frame id of every message of the package.
constexpr const char* kBedFrame = "bed";
/// The z-up world frame (REP 103) the bed stands upright in: the static TF world -> bed.
constexpr const char* kWorldFrame = "world";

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

/// ~intruders from samples (each stamped at its t_s), the array stamped `stamp`.
IntruderArray make_intruder_array(const std::vector<IntruderSample>& samples,
                                  const ros::Time& stamp);
/// ~intruders at engine.time(): every present intruder by id (core intruder_samples), stamps
/// and inserted_at_s shifted by `clock_offset_s`, as make_intruder_state.
IntruderArray make_intruder_array(const Engine& engine, double clock_offset_s = 0.0);

/// The TF frame of intruder `id`: "intruder_<id>".
std::string intruder_frame(int id);
/// TF bed -> intruder_<id> of a present intruder: translation (x wrapped, y, 0), rotation
/// theta about z; the state's stamp.
geometry_msgs::TransformStamped make_intruder_transform(const IntruderState& state);
/// The static TF world -> bed that stands the bed upright in a z-up world (REP 103): bed x is
/// world x, bed y (up) is world z, bed z (towards a viewer of the bed) is world -y; no offset.
geometry_msgs::TransformStamped make_world_to_bed(const ros::Time& stamp);

/// ~vibration from the engine's vibration state, stamped `stamp`.
Vibration to_message(const VibrationState& state, const ros::Time& stamp);
/// Back from a recorded ~vibration (protocol_done inferred: nothing ramps, last step started).
VibrationState from_message(const Vibration& msg);

/// A ~run_protocol goal step to the core's step. Keep values (frequency_hz <= 0, gamma < 0,
/// amplitude_m < 0, horizontal_amplitude_m < 0, horizontal_frequency_hz <= 0) become unset
/// optionals; everything else is passed on as given (NaN too: Engine::start_protocol checks
/// the steps and names the bad one).
ProtocolStep from_message(const VibrationStep& msg);
std::vector<ProtocolStep> protocol_from_goal(const RunProtocolGoal& goal);
/// ~run_protocol feedback: the step last started, t_s from the protocol's start, f, Gamma,
/// A_x, ramping.
RunProtocolFeedback make_protocol_feedback(const VibrationState& state, double t_from_start_s);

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
  /// Disk indices of the intruders, in id order (the node passes Engine::intruders()). Empty:
  /// bed.intruder_index alone (a BedState names one intruder only: replayed bags).
  std::vector<std::int32_t> intruder_indices;
  /// Intruder slots k (ids 3k .. 3k + 2) to DELETE when no intruder fills them: the most
  /// intruders drawn before (the node's high-water mark), at least 1.
  std::size_t intruder_slots = 1;
};

/// ~markers, rebuilt from a BedState alone (the node and the replay mode share this):
///   ns "granules"  id 0  SPHERE_LIST, one point per granule, coloured by speed (in a
///                        periodic box a granule across the seam is drawn on both sides);
///   ns "intruder"  id 3k      SPHERE: the k-th intruder (in id order) at its true diameter
///                            (DELETE when absent),
///                  id 3k + 1 LINE_LIST spoke showing its rotation angle, drawn in front of
///                            the sphere (z = 2 r + 2 d0) so that a face-on view shows it,
///                  id 3k + 2 SPHERE, its periodic image (translucent) while it crosses the
///                            seam;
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

// Engine -> message conversions (see converters.hpp). Pure functions: no ROS node needed.
#include "vibrobed/ros/converters.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#ifndef VIBROBED_VERSION  // set by CMake from package.xml
#define VIBROBED_VERSION "0.1.0"
#endif

namespace vibrobed {
namespace {

geometry_msgs::Point point(double x, double y) {
  geometry_msgs::Point p;
  p.x = x;
  p.y = y;
  p.z = 0.0;
  return p;
}

std_msgs::ColorRGBA rgba(double r, double g, double b, double a) {
  std_msgs::ColorRGBA c;
  c.r = static_cast<float>(r);
  c.g = static_cast<float>(g);
  c.b = static_cast<float>(b);
  c.a = static_cast<float>(a);
  return c;
}

visualization_msgs::Marker base_marker(const BedState& bed, const char* ns, int id, int type) {
  visualization_msgs::Marker m;
  m.header.frame_id = kBedFrame;
  m.header.stamp = bed.header.stamp;
  m.ns = ns;
  m.id = id;
  m.type = type;
  m.action = visualization_msgs::Marker::ADD;
  m.pose.orientation.w = 1.0;
  m.frame_locked = false;
  return m;
}

visualization_msgs::Marker delete_marker(const BedState& bed, const char* ns, int id) {
  visualization_msgs::Marker m = base_marker(bed, ns, id, visualization_msgs::Marker::SPHERE);
  m.action = visualization_msgs::Marker::DELETE;
  return m;
}

/// For a disk crossing the periodic seam: the shift (+W or -W) of its other image; else 0.
double periodic_image_shift(const BedState& bed, double x, double r) {
  if (!bed.periodic_x) return 0.0;
  if (x < r) return bed.width_m;
  if (x > bed.width_m - r) return -bed.width_m;
  return 0.0;
}

double clamp01(double v) {
  return std::min(1.0, std::max(0.0, v));
}

}  // namespace

const char* package_version() {
  return VIBROBED_VERSION;
}

ros::Time to_ros_time(double t_s) {
  ros::Time t;
  if (!(t_s > 0.0)) return t;  // 0 (and NaN) -> 0
  t.fromSec(t_s);
  return t;
}

BedGeometry bed_geometry(const Engine& engine) {
  const Scene& scene = engine.scene();
  BedGeometry g;
  g.width_m = engine.width_m();
  g.ceiling_m = engine.ceiling_m();
  g.periodic_x = scene.periodic_x;
  g.granule_diameter_m = scene.granule_diameter_m;
  g.granule_mass_kg = scene.granule_mass_kg;
  g.gravity_mps2 = scene.gravity_mps2;
  return g;
}

IntruderState to_message(const IntruderSample& s) {
  IntruderState msg;
  msg.header.frame_id = kBedFrame;
  msg.header.stamp = to_ros_time(s.t_s);
  msg.present = s.present;
  msg.trial = s.trial;
  msg.id = s.id;
  if (!s.present) return msg;
  msg.x_m = s.x_m;
  msg.x_unwrapped_m = s.x_unwrapped_m;
  msg.y_m = s.y_m;
  msg.vx_mps = s.vx_mps;
  msg.vy_mps = s.vy_mps;
  msg.theta_rad = s.theta_rad;
  msg.omega_radps = s.omega_radps;
  msg.diameter_ratio = s.diameter_ratio;
  msg.mass_ratio = s.mass_ratio;
  msg.bottom_height_m = s.bottom_height_m;
  msg.inserted_at_s = s.inserted_at_s;
  return msg;
}

IntruderSample from_message(const IntruderState& m) {
  IntruderSample s;
  s.t_s = m.header.stamp.toSec();
  s.present = m.present;
  s.trial = m.trial;
  s.id = m.id;
  s.x_m = m.x_m;
  s.x_unwrapped_m = m.x_unwrapped_m;
  s.y_m = m.y_m;
  s.vx_mps = m.vx_mps;
  s.vy_mps = m.vy_mps;
  s.theta_rad = m.theta_rad;
  s.omega_radps = m.omega_radps;
  s.diameter_ratio = m.diameter_ratio;
  s.mass_ratio = m.mass_ratio;
  s.bottom_height_m = m.bottom_height_m;
  s.inserted_at_s = m.inserted_at_s;
  return s;
}

IntruderState make_intruder_state(const std::optional<DiskState>& intruder,
                                  const BedGeometry& geometry, double inserted_at_s,
                                  const ros::Time& stamp) {
  IntruderState msg = to_message(intruder_sample(intruder, geometry.width_m, geometry.periodic_x,
                                                 geometry.granule_diameter_m,
                                                 geometry.granule_mass_kg, 0.0, inserted_at_s));
  msg.header.stamp = stamp;
  return msg;
}

IntruderState make_intruder_state(const Engine& engine, double clock_offset_s) {
  std::optional<DiskState> intruder;
  if (const auto index = engine.intruder_index()) intruder = engine.disk(*index);
  return make_intruder_state(intruder, bed_geometry(engine),
                             clock_offset_s + engine.intruder_inserted_at_s(),
                             to_ros_time(clock_offset_s + engine.time()));
}

IntruderArray make_intruder_array(const std::vector<IntruderSample>& samples,
                                  const ros::Time& stamp) {
  IntruderArray msg;
  msg.header.frame_id = kBedFrame;
  msg.header.stamp = stamp;
  msg.intruders.reserve(samples.size());
  for (const IntruderSample& s : samples) msg.intruders.push_back(to_message(s));
  return msg;
}

IntruderArray make_intruder_array(const Engine& engine, double clock_offset_s) {
  std::vector<IntruderSample> samples = intruder_samples(engine);
  for (IntruderSample& s : samples) {
    s.t_s += clock_offset_s;
    s.inserted_at_s += clock_offset_s;
  }
  return make_intruder_array(samples, to_ros_time(clock_offset_s + engine.time()));
}

std::string intruder_frame(int id) {
  return "intruder_" + std::to_string(id);
}

geometry_msgs::TransformStamped make_intruder_transform(const IntruderState& state) {
  geometry_msgs::TransformStamped tf;
  tf.header.frame_id = kBedFrame;
  tf.header.stamp = state.header.stamp;
  tf.child_frame_id = intruder_frame(state.id);
  tf.transform.translation.x = state.x_m;
  tf.transform.translation.y = state.y_m;
  tf.transform.translation.z = 0.0;
  tf.transform.rotation.z = std::sin(0.5 * state.theta_rad);
  tf.transform.rotation.w = std::cos(0.5 * state.theta_rad);
  return tf;
}

geometry_msgs::TransformStamped make_world_to_bed(const ros::Time& stamp) {
  geometry_msgs::TransformStamped tf;
  tf.header.frame_id = kWorldFrame;
  tf.header.stamp = stamp;
  tf.child_frame_id = kBedFrame;
  // +90 degrees about x: bed y -> world z, bed z -> world -y, bed x -> world x.
  tf.transform.rotation.x = std::sqrt(0.5);
  tf.transform.rotation.w = std::sqrt(0.5);
  return tf;
}

Vibration to_message(const VibrationState& v, const ros::Time& stamp) {
  Vibration msg;
  msg.header.frame_id = kBedFrame;
  msg.header.stamp = stamp;
  msg.frequency_hz = v.frequency_hz;
  msg.gamma = v.gamma;
  msg.amplitude_m = v.amplitude_m;
  msg.horizontal_amplitude_m = v.horizontal_amplitude_m;
  msg.horizontal_frequency_hz = v.horizontal_frequency_hz;
  msg.ramping = v.ramping;
  msg.protocol_step = v.protocol_step;
  msg.protocol_steps = static_cast<std::uint32_t>(v.protocol_steps);
  msg.changes = v.changes;
  return msg;
}

VibrationState from_message(const Vibration& m) {
  VibrationState v;
  v.frequency_hz = m.frequency_hz;
  v.gamma = m.gamma;
  v.amplitude_m = m.amplitude_m;
  v.horizontal_amplitude_m = m.horizontal_amplitude_m;
  v.horizontal_frequency_hz = m.horizontal_frequency_hz;
  v.ramping = m.ramping;
  v.protocol_step = m.protocol_step;
  v.protocol_steps = m.protocol_steps;
  // Not in the message: done when nothing ramps and the last step has started.
  v.protocol_done = !m.ramping && (m.protocol_steps == 0 ||
                                   m.protocol_step + 1 >= static_cast<int>(m.protocol_steps));
  v.changes = m.changes;
  return v;
}

ProtocolStep from_message(const VibrationStep& m) {
  ProtocolStep step;
  step.at_s = m.at_s;
  step.ramp_s = m.ramp_s;
  // "keep" values become unset; NaN is not a keep value and goes on to the engine's checks.
  if (!(m.frequency_hz <= 0.0)) step.frequency_hz = m.frequency_hz;
  if (!(m.gamma < 0.0)) step.gamma = m.gamma;
  if (!(m.amplitude_m < 0.0)) step.amplitude_m = m.amplitude_m;
  if (!(m.horizontal_amplitude_m < 0.0)) step.horizontal_amplitude_m = m.horizontal_amplitude_m;
  if (!(m.horizontal_frequency_hz <= 0.0)) step.horizontal_frequency_hz = m.horizontal_frequency_hz;
  return step;
}

std::vector<ProtocolStep> protocol_from_goal(const RunProtocolGoal& goal) {
  std::vector<ProtocolStep> steps;
  steps.reserve(goal.steps.size());
  for (const auto& m : goal.steps) steps.push_back(from_message(m));
  return steps;
}

RunProtocolFeedback make_protocol_feedback(const VibrationState& v, double t_from_start_s) {
  RunProtocolFeedback fb;
  fb.step = v.protocol_step;
  fb.t_s = t_from_start_s;
  fb.frequency_hz = v.frequency_hz;
  fb.gamma = v.gamma;
  fb.horizontal_amplitude_m = v.horizontal_amplitude_m;
  fb.ramping = v.ramping;
  return fb;
}

geometry_msgs::PoseStamped make_intruder_pose(const IntruderState& state) {
  geometry_msgs::PoseStamped pose;
  pose.header = state.header;
  pose.pose.position.x = state.x_m;
  pose.pose.position.y = state.y_m;
  pose.pose.position.z = 0.0;
  pose.pose.orientation.x = 0.0;
  pose.pose.orientation.y = 0.0;
  pose.pose.orientation.z = std::sin(0.5 * state.theta_rad);
  pose.pose.orientation.w = std::cos(0.5 * state.theta_rad);
  return pose;
}

BedState make_bed_state(const std::vector<DiskState>& disks, const FloorMotion& floor, double t_s,
                        const BedGeometry& geometry, const ros::Time& stamp) {
  BedState msg;
  msg.header.frame_id = kBedFrame;
  msg.header.stamp = stamp;
  msg.floor_y_m = floor.y(t_s);
  msg.floor_vy_mps = floor.vy(t_s);
  msg.frequency_hz = floor.frequency_hz();
  msg.gamma = floor.gamma(geometry.gravity_mps2);
  msg.amplitude_m = floor.amplitude_m;
  msg.width_m = geometry.width_m;
  msg.ceiling_y_m = geometry.ceiling_m;
  msg.periodic_x = geometry.periodic_x;
  msg.intruder_index = -1;
  const std::size_t n = disks.size();
  msg.x_m.resize(n);
  msg.y_m.resize(n);
  msg.vx_mps.resize(n);
  msg.vy_mps.resize(n);
  msg.theta_rad.resize(n);
  msg.omega_radps.resize(n);
  msg.radius_m.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const DiskState& d = disks[i];
    msg.x_m[i] = static_cast<float>(d.position_m.x());
    msg.y_m[i] = static_cast<float>(d.position_m.y());
    msg.vx_mps[i] = static_cast<float>(d.velocity_mps.x());
    msg.vy_mps[i] = static_cast<float>(d.velocity_mps.y());
    msg.theta_rad[i] = static_cast<float>(d.theta_rad);
    msg.omega_radps[i] = static_cast<float>(d.omega_radps);
    msg.radius_m[i] = static_cast<float>(d.radius_m);
    if (d.intruder) msg.intruder_index = static_cast<std::int32_t>(i);
  }
  return msg;
}

BedState make_bed_state(const Engine& engine, double clock_offset_s) {
  return make_bed_state(engine.snapshot(), engine.floor(), engine.time(), bed_geometry(engine),
                        to_ros_time(clock_offset_s + engine.time()));
}

std_msgs::ColorRGBA speed_colour(double speed_mps, double reference_speed_mps) {
  // Stops of the ramp at s = 0, 0.25, 0.5, 0.75, 1.
  static const double stops[5][3] = {{0.10, 0.25, 1.00},
                                     {0.00, 0.85, 1.00},
                                     {0.10, 0.90, 0.20},
                                     {1.00, 0.90, 0.00},
                                     {1.00, 0.15, 0.10}};
  double s = reference_speed_mps > 0.0 ? speed_mps / reference_speed_mps : 0.0;
  if (!std::isfinite(s)) s = 1.0;
  s = clamp01(s) * 4.0;
  const int k = std::min(3, static_cast<int>(s));
  const double u = s - k;
  return rgba(stops[k][0] + u * (stops[k + 1][0] - stops[k][0]),
              stops[k][1] + u * (stops[k + 1][1] - stops[k][1]),
              stops[k][2] + u * (stops[k + 1][2] - stops[k][2]), 1.0);
}

double colour_reference_speed(const BedState& bed, double gravity_mps2) {
  const double floor_speed = bed.amplitude_m * 2.0 * kPi * bed.frequency_hz;
  if (floor_speed > 0.0) return floor_speed;
  float d0 = 0.0f;
  for (std::size_t i = 0; i < bed.radius_m.size(); ++i) {
    if (static_cast<std::int32_t>(i) != bed.intruder_index) {
      d0 = 2.0f * bed.radius_m[i];
      break;
    }
  }
  return d0 > 0.0f ? std::sqrt(gravity_mps2 * d0) : 1.0;
}

visualization_msgs::MarkerArray make_markers(const BedState& bed, const MarkerOptions& options) {
  using visualization_msgs::Marker;
  visualization_msgs::MarkerArray array;
  const std::size_t n = std::min(
      {bed.x_m.size(), bed.y_m.size(), bed.vx_mps.size(), bed.vy_mps.size(), bed.radius_m.size()});
  // The intruders' indices (valid ones only), and a mask of them.
  std::vector<std::int32_t> intruders;
  if (options.intruder_indices.empty()) {
    if (bed.intruder_index >= 0) intruders.push_back(bed.intruder_index);
  } else {
    intruders = options.intruder_indices;
  }
  intruders.erase(
      std::remove_if(intruders.begin(), intruders.end(),
                     [n](std::int32_t i) { return i < 0 || static_cast<std::size_t>(i) >= n; }),
      intruders.end());
  std::vector<bool> is_intruder(n, false);
  for (const std::int32_t i : intruders) is_intruder[static_cast<std::size_t>(i)] = true;
  // Granule diameter d0: the first disk that is not an intruder.
  double d0 = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!is_intruder[i]) {
      d0 = 2.0 * bed.radius_m[i];
      break;
    }
  }
  if (!(d0 > 0.0)) d0 = 1.5e-3;
  const double v_ref = colour_reference_speed(bed, options.gravity_mps2);
  const double line_width = 0.25 * d0;

  Marker granules = base_marker(bed, "granules", 0, Marker::SPHERE_LIST);
  granules.scale.x = granules.scale.y = granules.scale.z = d0;
  granules.color = rgba(1, 1, 1, 1);
  granules.points.reserve(n);
  granules.colors.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (is_intruder[i]) continue;
    const auto colour = speed_colour(std::hypot(bed.vx_mps[i], bed.vy_mps[i]), v_ref);
    granules.points.push_back(point(bed.x_m[i], bed.y_m[i]));
    granules.colors.push_back(colour);
    // Periodic box: a disk across the seam is drawn on both sides.
    const double image = periodic_image_shift(bed, bed.x_m[i], bed.radius_m[i]);
    if (image != 0.0) {
      granules.points.push_back(point(bed.x_m[i] + image, bed.y_m[i]));
      granules.colors.push_back(colour);
    }
  }
  array.markers.push_back(std::move(granules));

  // The intruders, in id order: slot k uses ids 3k (body), 3k + 1 (spoke), 3k + 2 (image).
  std::size_t slot = 0;
  for (const std::int32_t index : intruders) {
    const std::size_t k = static_cast<std::size_t>(index);
    const int base = static_cast<int>(3 * slot++);
    const double r = bed.radius_m[k];
    Marker body = base_marker(bed, "intruder", base, Marker::SPHERE);
    body.pose.position = point(bed.x_m[k], bed.y_m[k]);
    body.scale.x = body.scale.y = body.scale.z = 2.0 * r;
    body.color = rgba(0.95, 0.95, 0.95, 1.0);
    const double image = periodic_image_shift(bed, bed.x_m[k], r);
    if (image != 0.0) {
      Marker ghost = body;
      ghost.id = base + 2;
      ghost.pose.position.x += image;
      ghost.color.a = 0.45f;  // an image, not a second intruder
      array.markers.push_back(std::move(ghost));
    } else {
      array.markers.push_back(delete_marker(bed, "intruder", base + 2));
    }
    array.markers.push_back(std::move(body));
    // A spoke from the centre to the rim at angle theta: shows the intruder's rotation. Drawn
    // well in front of the sphere (whose top is at z = r): just above it, rviz's depth buffer
    // in the face-on ortho view could not tell them apart and the sphere hid most of it.
    Marker spoke = base_marker(bed, "intruder", base + 1, Marker::LINE_LIST);
    const double theta = k < bed.theta_rad.size() ? bed.theta_rad[k] : 0.0;
    spoke.scale.x = std::max(line_width, 0.12 * r);
    spoke.color = rgba(0.85, 0.1, 0.6, 1.0);
    geometry_msgs::Point a = point(bed.x_m[k], bed.y_m[k]);
    geometry_msgs::Point b =
        point(bed.x_m[k] + r * std::cos(theta), bed.y_m[k] + r * std::sin(theta));
    a.z = b.z = 2.0 * r + 2.0 * d0;
    spoke.points = {a, b};
    array.markers.push_back(std::move(spoke));
  }
  for (; slot < std::max<std::size_t>(options.intruder_slots, 1); ++slot)
    for (int id = 0; id < 3; ++id)
      array.markers.push_back(delete_marker(bed, "intruder", static_cast<int>(3 * slot) + id));

  Marker floor = base_marker(bed, "floor", 0, Marker::LINE_LIST);
  floor.scale.x = 2.0 * line_width;
  floor.color = rgba(0.85, 0.85, 0.85, 1.0);
  floor.points = {point(0.0, bed.floor_y_m), point(bed.width_m, bed.floor_y_m)};
  array.markers.push_back(std::move(floor));

  // Ceiling and side walls; for a periodic box the seams at x = 0 and W are drawn dimmer.
  Marker walls = base_marker(bed, "walls", 0, Marker::LINE_LIST);
  walls.scale.x = line_width;
  walls.color = rgba(0.6, 0.6, 0.6, 1.0);
  const double bottom = -bed.amplitude_m - d0;
  const auto wall_colour = bed.periodic_x ? rgba(0.6, 0.6, 0.6, 0.3) : rgba(0.6, 0.6, 0.6, 1.0);
  walls.points = {point(0.0, bed.ceiling_y_m), point(bed.width_m, bed.ceiling_y_m),
                  point(0.0, bottom),          point(0.0, bed.ceiling_y_m),
                  point(bed.width_m, bottom),  point(bed.width_m, bed.ceiling_y_m)};
  walls.colors = {rgba(0.6, 0.6, 0.6, 1.0),
                  rgba(0.6, 0.6, 0.6, 1.0),
                  wall_colour,
                  wall_colour,
                  wall_colour,
                  wall_colour};
  array.markers.push_back(std::move(walls));

  if (options.show_text) {
    Marker text = base_marker(bed, "info", 0, Marker::TEXT_VIEW_FACING);
    text.pose.position = point(0.5 * bed.width_m, bottom - 1.6 * d0);
    text.scale.z = 1.6 * d0;
    text.color = rgba(0.9, 0.9, 0.9, 1.0);
    char buffer[160];
    std::snprintf(buffer, sizeof(buffer), "t = %.3f s   f = %.2f Hz   Gamma = %.2f   A = %.2f mm",
                  bed.header.stamp.toSec(), bed.frequency_hz, bed.gamma, 1e3 * bed.amplitude_m);
    text.text = buffer;
    array.markers.push_back(std::move(text));
  }
  return array;
}

Performance make_performance(const PerformanceSample& before, const PerformanceSample& after,
                             double target_real_time_factor, bool keeping_up,
                             const ros::Time& stamp) {
  Performance msg;
  msg.header.frame_id = kBedFrame;
  msg.header.stamp = stamp;
  const EventCounts& e = after.stats.events;
  // After a reset the engine's counters restart: count from zero then.
  const std::uint64_t total_before = before.stats.events.total();
  const std::uint64_t delta = e.total() >= total_before ? e.total() - total_before : e.total();
  const double wall = after.wall_s - before.wall_s;
  const double sim = after.sim_s - before.sim_s;
  msg.real_time_factor = wall > 0.0 ? sim / wall : 0.0;
  msg.target_real_time_factor = target_real_time_factor;
  msg.events_per_wall_second = wall > 0.0 ? static_cast<double>(delta) / wall : 0.0;
  msg.events_per_sim_second = sim > 0.0 ? static_cast<double>(delta) / sim : 0.0;
  msg.events_total = e.total();
  msg.pair_events = e.pair;
  msg.floor_events = e.floor;
  msg.ceiling_events = e.ceiling;
  msg.wall_events = e.wall;
  msg.cell_crossings = e.cell_crossing;
  msg.other_events = e.other;
  msg.repairs = after.stats.overlap_repairs + after.stats.below_floor_repairs;
  msg.collapse_activations = after.stats.vcrit_activations + after.stats.tc_activations;
  msg.keeping_up = keeping_up;
  return msg;
}

RunInfo make_run_info(const std::string& scene_file, const std::string& scene_yaml,
                      std::uint64_t seed, const ros::Time& stamp) {
  RunInfo msg;
  msg.header.frame_id = kBedFrame;
  msg.header.stamp = stamp;
  msg.package_version = package_version();
  msg.scene_file = scene_file;
  msg.scene_yaml = scene_yaml;
  msg.seed = seed;
  return msg;
}

}  // namespace vibrobed

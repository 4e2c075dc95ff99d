// Unit tests of the pure Engine/DiskState -> message converters (src/ros/converters.cpp).
#include <cmath>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "vibrobed/core/engine.hpp"
#include "vibrobed/ros/converters.hpp"

namespace vibrobed {
namespace {

constexpr double kD0 = 1.5e-3;

BedGeometry geometry(bool periodic = true) {
  BedGeometry g;
  g.width_m = 30 * kD0;
  g.ceiling_m = 200 * kD0;
  g.periodic_x = periodic;
  g.granule_diameter_m = kD0;
  g.granule_mass_kg = 1e-5;
  return g;
}

DiskState granule(double x, double y, double vx = 0.0, double vy = 0.0) {
  DiskState d;
  d.position_m = Vec2(x, y);
  d.velocity_mps = Vec2(vx, vy);
  d.radius_m = 0.5 * kD0;
  d.mass_kg = 1e-5;
  return d;
}

DiskState intruder_disk() {
  DiskState d = granule(0.02, 0.03, 0.1, -0.2);
  d.radius_m = 2.5 * kD0;
  d.mass_kg = 4e-5;
  d.theta_rad = 0.7;
  d.omega_radps = -3.0;
  d.image_x = -2;
  d.intruder = true;
  return d;
}

FloorMotion floor_motion() {
  FloorMotion f;
  f.omega_radps = 2 * kPi * 10.0;
  f.amplitude_m = 3.6 * 9.8 / (f.omega_radps * f.omega_radps);
  return f;
}

const visualization_msgs::Marker* find(const visualization_msgs::MarkerArray& a,
                                       const std::string& ns, int id) {
  for (const auto& m : a.markers)
    if (m.ns == ns && m.id == id) return &m;
  return nullptr;
}

Scene small_scene() {
  Scene s;
  s.num_granules = 40;
  s.width_d0 = 20;
  s.intruders.assign(1, IntruderSpec{});
  s.intruders.at(0).insert_time_s = 0.05;
  s.intruders.at(0).diameter_ratio = 5;
  s.intruders.at(0).mass_ratio = 3;
  s.intruders.at(0).height_d0 = 30;
  return s;
}

TEST(Converters, ToRosTimeRoundsToNanosecondsAndClampsAtZero) {
  EXPECT_EQ(to_ros_time(1.5).sec, 1u);
  EXPECT_EQ(to_ros_time(1.5).nsec, 500000000u);
  EXPECT_EQ(to_ros_time(0.01).toNSec(), 10000000u);
  EXPECT_EQ(to_ros_time(3.0 / 100).toNSec(), 30000000u);
  EXPECT_TRUE(to_ros_time(0.0).isZero());
  EXPECT_TRUE(to_ros_time(-1.0).isZero());
  EXPECT_TRUE(to_ros_time(std::nan("")).isZero());
}

TEST(Converters, IntruderStateAbsentIsAllZero) {
  const IntruderState s = make_intruder_state(std::nullopt, geometry(), 0.0, to_ros_time(0.25));
  EXPECT_FALSE(s.present);
  EXPECT_EQ(s.header.frame_id, "bed");
  EXPECT_EQ(s.header.stamp, to_ros_time(0.25));
  EXPECT_EQ(s.x_m, 0.0);
  EXPECT_EQ(s.diameter_ratio, 0.0);
  EXPECT_EQ(s.bottom_height_m, 0.0);
}

TEST(Converters, IntruderStateUnwrapsXAndGivesRatios) {
  const DiskState d = intruder_disk();
  const IntruderState s = make_intruder_state(d, geometry(), 0.6, to_ros_time(1.0));
  ASSERT_TRUE(s.present);
  EXPECT_DOUBLE_EQ(s.x_m, 0.02);
  EXPECT_DOUBLE_EQ(s.x_unwrapped_m, 0.02 - 2 * 30 * kD0);
  EXPECT_DOUBLE_EQ(s.y_m, 0.03);
  EXPECT_DOUBLE_EQ(s.vx_mps, 0.1);
  EXPECT_DOUBLE_EQ(s.vy_mps, -0.2);
  EXPECT_DOUBLE_EQ(s.theta_rad, 0.7);
  EXPECT_DOUBLE_EQ(s.omega_radps, -3.0);
  EXPECT_NEAR(s.diameter_ratio, 5.0, 1e-12);
  EXPECT_NEAR(s.mass_ratio, 4.0, 1e-12);
  EXPECT_NEAR(s.bottom_height_m, 0.03 - 2.5 * kD0, 1e-15);
  EXPECT_DOUBLE_EQ(s.inserted_at_s, 0.6);
  // With side walls there are no periodic images to unwrap.
  EXPECT_DOUBLE_EQ(make_intruder_state(d, geometry(false), 0.6, {}).x_unwrapped_m, 0.02);
}

TEST(Converters, IntruderPoseRotatesAboutZ) {
  IntruderState s = make_intruder_state(intruder_disk(), geometry(), 0.6, to_ros_time(1.0));
  s.theta_rad = kPi / 2;
  const auto pose = make_intruder_pose(s);
  EXPECT_EQ(pose.header.frame_id, "bed");
  EXPECT_EQ(pose.header.stamp, s.header.stamp);
  EXPECT_DOUBLE_EQ(pose.pose.position.x, s.x_m);
  EXPECT_DOUBLE_EQ(pose.pose.position.y, s.y_m);
  EXPECT_DOUBLE_EQ(pose.pose.position.z, 0.0);
  EXPECT_NEAR(pose.pose.orientation.z, std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(pose.pose.orientation.w, std::sqrt(0.5), 1e-15);
}

TEST(Converters, BedStateHasEveryDiskAndTheFloorAtThatTime) {
  const std::vector<DiskState> disks = {granule(0.001, 0.002, 0.1, 0.2), intruder_disk(),
                                        granule(0.03, 0.004)};
  const FloorMotion f = floor_motion();
  const BedState b = make_bed_state(disks, f, 0.0125, geometry(), to_ros_time(0.0125));
  EXPECT_EQ(b.header.frame_id, "bed");
  EXPECT_DOUBLE_EQ(b.floor_y_m, f.y(0.0125));
  EXPECT_DOUBLE_EQ(b.floor_vy_mps, f.vy(0.0125));
  EXPECT_NEAR(b.frequency_hz, 10.0, 1e-12);
  EXPECT_NEAR(b.gamma, 3.6, 1e-12);
  EXPECT_DOUBLE_EQ(b.amplitude_m, f.amplitude_m);
  EXPECT_DOUBLE_EQ(b.width_m, 30 * kD0);
  EXPECT_DOUBLE_EQ(b.ceiling_y_m, 200 * kD0);
  EXPECT_TRUE(b.periodic_x);
  EXPECT_EQ(b.intruder_index, 1);
  ASSERT_EQ(b.x_m.size(), 3u);
  ASSERT_EQ(b.theta_rad.size(), 3u);
  EXPECT_FLOAT_EQ(b.x_m[0], 0.001f);
  EXPECT_FLOAT_EQ(b.vy_mps[0], 0.2f);
  EXPECT_FLOAT_EQ(b.radius_m[1], static_cast<float>(2.5 * kD0));
  EXPECT_FLOAT_EQ(b.theta_rad[1], 0.7f);
  EXPECT_FLOAT_EQ(b.omega_radps[1], -3.0f);
}

TEST(Converters, FromTheEngineMatchTheEngineState) {
  Engine engine(small_scene());
  engine.advance_to(0.2);
  const double offset = 7.5;  // the node's clock offset after resets
  const BedState bed = make_bed_state(engine, offset);
  EXPECT_NEAR(bed.header.stamp.toSec(), 7.7, 1e-9);
  EXPECT_DOUBLE_EQ(bed.floor_y_m, engine.floor_y(0.2));
  ASSERT_EQ(bed.x_m.size(), engine.num_disks());
  for (std::size_t i = 0; i < engine.num_disks(); ++i) {
    const DiskState d = engine.disk(i);
    ASSERT_FLOAT_EQ(bed.x_m[i], static_cast<float>(d.position_m.x()));
    ASSERT_FLOAT_EQ(bed.y_m[i], static_cast<float>(d.position_m.y()));
  }
  ASSERT_TRUE(engine.intruder_index().has_value());
  EXPECT_EQ(bed.intruder_index, static_cast<int>(*engine.intruder_index()));

  const IntruderState s = make_intruder_state(engine, offset);
  ASSERT_TRUE(s.present);
  EXPECT_NEAR(s.diameter_ratio, 5.0, 1e-12);
  EXPECT_NEAR(s.mass_ratio, 3.0, 1e-12);
  EXPECT_NEAR(s.inserted_at_s, offset + engine.intruder_inserted_at_s(), 1e-12);
  EXPECT_GE(engine.intruder_inserted_at_s(), 0.05);
  EXPECT_EQ(s.header.stamp, bed.header.stamp);

  Engine before(small_scene());
  before.advance_to(0.01);
  EXPECT_FALSE(make_intruder_state(before).present);
  EXPECT_EQ(make_bed_state(before).intruder_index, -1);
}

TEST(Converters, MarkersShowGranulesIntruderFloorAndWalls) {
  const std::vector<DiskState> disks = {granule(0.0002, 0.002), intruder_disk(),
                                        granule(0.03, 0.004, 0.0, 10.0)};
  const BedState bed = make_bed_state(disks, floor_motion(), 0.0, geometry(), to_ros_time(2.0));
  const auto array = make_markers(bed, MarkerOptions{});
  for (const auto& m : array.markers) {
    EXPECT_EQ(m.header.frame_id, "bed");
    EXPECT_EQ(m.header.stamp, to_ros_time(2.0));
  }
  const auto* granules = find(array, "granules", 0);
  ASSERT_NE(granules, nullptr);
  EXPECT_EQ(granules->type, visualization_msgs::Marker::SPHERE_LIST);
  EXPECT_NEAR(granules->scale.x, kD0, 1e-9);
  // Two granules, the first across the periodic seam and drawn twice; no intruder in it.
  ASSERT_EQ(granules->points.size(), 3u);
  ASSERT_EQ(granules->colors.size(), 3u);
  EXPECT_NEAR(granules->points[1].x, 0.0002 + 30 * kD0, 1e-9);
  EXPECT_FLOAT_EQ(granules->colors[2].r, 1.0f);  // fast granule: red end of the scale

  const auto* body = find(array, "intruder", 0);
  ASSERT_NE(body, nullptr);
  EXPECT_EQ(body->action, visualization_msgs::Marker::ADD);
  EXPECT_EQ(body->type, visualization_msgs::Marker::SPHERE);
  EXPECT_NEAR(body->scale.x, 5 * kD0, 1e-9);  // true size
  EXPECT_NEAR(body->pose.position.x, 0.02, 1e-9);
  ASSERT_NE(find(array, "intruder", 1), nullptr);  // the spoke
  ASSERT_NE(find(array, "intruder", 2), nullptr);
  EXPECT_EQ(find(array, "intruder", 2)->action, visualization_msgs::Marker::DELETE);

  const auto* floor = find(array, "floor", 0);
  ASSERT_NE(floor, nullptr);
  ASSERT_EQ(floor->points.size(), 2u);
  EXPECT_DOUBLE_EQ(floor->points[0].y, bed.floor_y_m);
  EXPECT_DOUBLE_EQ(floor->points[1].x, 30 * kD0);
  const auto* walls = find(array, "walls", 0);
  ASSERT_NE(walls, nullptr);
  ASSERT_EQ(walls->points.size(), 6u);
  EXPECT_DOUBLE_EQ(walls->points[0].y, 200 * kD0);  // ceiling
  EXPECT_LT(walls->colors[2].a, 1.0f);              // periodic seams drawn dimmer
  ASSERT_NE(find(array, "info", 0), nullptr);
  EXPECT_NE(find(array, "info", 0)->text.find("f = 10.00 Hz"), std::string::npos);

  // Without an intruder its markers are deleted; with walls they are solid.
  const BedState plain = make_bed_state({granule(0.01, 0.002)}, floor_motion(), 0.0,
                                        geometry(false), to_ros_time(2.0));
  const auto array2 = make_markers(plain, MarkerOptions{});
  EXPECT_EQ(find(array2, "intruder", 0)->action, visualization_msgs::Marker::DELETE);
  EXPECT_EQ(find(array2, "walls", 0)->colors[2].a, 1.0f);
  EXPECT_EQ(find(array2, "granules", 0)->points.size(), 1u);
}

TEST(Converters, MarkersShowEveryIntruderWithASpokeInFront) {
  DiskState second = intruder_disk();
  second.position_m = Vec2(0.01, 0.05);
  second.radius_m = 4 * kD0;
  second.theta_rad = 0.0;
  second.intruder_id = 3;
  const std::vector<DiskState> disks = {granule(0.005, 0.002), intruder_disk(), second};
  const BedState bed = make_bed_state(disks, floor_motion(), 0.0, geometry(), to_ros_time(1.0));
  MarkerOptions options;
  options.intruder_indices = {1, 2};
  options.intruder_slots = 4;  // four were drawn before: slots 2 and 3 are deleted
  const auto array = make_markers(bed, options);
  EXPECT_EQ(find(array, "granules", 0)->points.size(), 1u);  // one SPHERE_LIST: granules only
  for (int slot = 0; slot < 2; ++slot) {
    const auto* body = find(array, "intruder", 3 * slot);
    const auto* spoke = find(array, "intruder", 3 * slot + 1);
    ASSERT_NE(body, nullptr);
    ASSERT_NE(spoke, nullptr);
    EXPECT_EQ(body->action, visualization_msgs::Marker::ADD);
    const double r = slot == 0 ? 2.5 * kD0 : 4 * kD0;
    EXPECT_NEAR(body->scale.x, 2 * r, 1e-8);  // float32 in BedState
    EXPECT_EQ(spoke->type, visualization_msgs::Marker::LINE_LIST);
    ASSERT_EQ(spoke->points.size(), 2u);
    EXPECT_GT(spoke->points[0].z, r + kD0);  // in front of the sphere's top (z = r)
    EXPECT_GE(spoke->scale.x, 0.1 * r);
  }
  EXPECT_NEAR(find(array, "intruder", 4)->points[1].x, 0.01 + 4 * kD0, 1e-8);  // theta 0
  for (int id = 6; id < 12; ++id) {
    ASSERT_NE(find(array, "intruder", id), nullptr) << id;
    EXPECT_EQ(find(array, "intruder", id)->action, visualization_msgs::Marker::DELETE);
  }
  EXPECT_EQ(find(array, "intruder", 12), nullptr);
}

TEST(Converters, IntruderArrayAndTransformsFromTheEngine) {
  Scene scene = small_scene();
  scene.intruders.push_back(scene.intruders.front());
  scene.intruders.back().diameter_ratio = 3;
  scene.intruders.back().x_d0 = 4.0;
  Engine engine(scene);
  engine.advance_to(0.2);
  const double offset = 5.0;
  const IntruderArray array = make_intruder_array(engine, offset);
  EXPECT_EQ(array.header.frame_id, "bed");
  EXPECT_EQ(array.header.stamp, to_ros_time(offset + 0.2));
  const auto samples = intruder_samples(engine);
  ASSERT_EQ(samples.size(), 2u);
  ASSERT_EQ(array.intruders.size(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    const IntruderState& s = array.intruders[k];
    EXPECT_TRUE(s.present);
    EXPECT_EQ(s.id, samples[k].id);
    EXPECT_EQ(s.header.stamp, array.header.stamp);
    EXPECT_NEAR(s.inserted_at_s, offset + samples[k].inserted_at_s, 1e-12);
    EXPECT_DOUBLE_EQ(s.x_m, samples[k].x_m);
    const auto tf = make_intruder_transform(s);
    EXPECT_EQ(tf.header.frame_id, "bed");
    EXPECT_EQ(tf.child_frame_id, "intruder_" + std::to_string(s.id));
    EXPECT_EQ(tf.header.stamp, s.header.stamp);
    EXPECT_DOUBLE_EQ(tf.transform.translation.x, s.x_m);
    EXPECT_DOUBLE_EQ(tf.transform.translation.y, s.y_m);
    EXPECT_NEAR(2 * std::atan2(tf.transform.rotation.z, tf.transform.rotation.w),
                std::remainder(s.theta_rad, 2 * kPi), 1e-9);
  }
  EXPECT_NE(array.intruders[0].id, array.intruders[1].id);
  // The first intruder of ~intruder/state is the array's first (lowest id).
  EXPECT_EQ(make_intruder_state(engine, offset).id, array.intruders[0].id);
}

TEST(Converters, WorldToBedStandsTheBedUpright) {
  const auto tf = make_world_to_bed(ros::Time());
  EXPECT_EQ(tf.header.frame_id, "world");
  EXPECT_EQ(tf.child_frame_id, "bed");
  const auto& q = tf.transform.rotation;
  // R(q) applied to the bed's y axis (0, 1, 0): second column of the rotation matrix.
  const double x = 2 * (q.x * q.y - q.w * q.z), y = 1 - 2 * (q.x * q.x + q.z * q.z),
               z = 2 * (q.y * q.z + q.w * q.x);
  EXPECT_NEAR(x, 0.0, 1e-12);
  EXPECT_NEAR(y, 0.0, 1e-12);
  EXPECT_NEAR(z, 1.0, 1e-12);  // bed up = world z
  // And the bed's x axis (first column) stays world x.
  EXPECT_NEAR(1 - 2 * (q.y * q.y + q.z * q.z), 1.0, 1e-12);
}

TEST(Converters, VibrationAndProtocolMessages) {
  VibrationState v;
  v.frequency_hz = 12;
  v.gamma = 3;
  v.amplitude_m = 0.005;
  v.horizontal_amplitude_m = 0.001;
  v.horizontal_frequency_hz = 4;
  v.ramping = true;
  v.protocol_step = 1;
  v.protocol_steps = 3;
  v.changes = 7;
  const Vibration m = to_message(v, to_ros_time(2.5));
  EXPECT_EQ(m.header.stamp, to_ros_time(2.5));
  EXPECT_EQ(m.frequency_hz, 12);
  EXPECT_EQ(m.horizontal_amplitude_m, 0.001);
  EXPECT_EQ(m.horizontal_frequency_hz, 4);
  EXPECT_TRUE(m.ramping);
  EXPECT_EQ(m.protocol_step, 1);
  EXPECT_EQ(m.protocol_steps, 3u);
  EXPECT_EQ(m.changes, 7u);
  const RunProtocolFeedback fb = make_protocol_feedback(v, 0.75);
  EXPECT_EQ(fb.step, 1);
  EXPECT_EQ(fb.t_s, 0.75);
  EXPECT_EQ(fb.gamma, 3);
  EXPECT_EQ(fb.horizontal_amplitude_m, 0.001);
  EXPECT_TRUE(fb.ramping);

  // Keep values become unset optionals; everything else is passed on (NaN too).
  VibrationStep keep;
  keep.at_s = 0.5;
  keep.ramp_s = 0.25;
  keep.frequency_hz = 0.0;
  keep.gamma = -1.0;
  keep.amplitude_m = -1.0;
  keep.horizontal_amplitude_m = -1.0;
  keep.horizontal_frequency_hz = -2.0;
  const ProtocolStep k = from_message(keep);
  EXPECT_EQ(k.at_s, 0.5);
  EXPECT_EQ(k.ramp_s, 0.25);
  EXPECT_FALSE(k.frequency_hz || k.gamma || k.amplitude_m || k.horizontal_amplitude_m ||
               k.horizontal_frequency_hz);
  VibrationStep set = keep;
  set.frequency_hz = 15;
  set.gamma = 0.0;  // a still floor is a value, not "keep"
  set.horizontal_amplitude_m = 0.0;
  set.horizontal_frequency_hz = std::nan("");
  RunProtocolGoal goal;
  goal.steps = {keep, set};
  const auto steps = protocol_from_goal(goal);
  ASSERT_EQ(steps.size(), 2u);
  EXPECT_EQ(*steps[1].frequency_hz, 15);
  EXPECT_EQ(*steps[1].gamma, 0.0);
  EXPECT_FALSE(steps[1].amplitude_m);
  EXPECT_EQ(*steps[1].horizontal_amplitude_m, 0.0);
  ASSERT_TRUE(steps[1].horizontal_frequency_hz);
  EXPECT_TRUE(std::isnan(*steps[1].horizontal_frequency_hz));
}

TEST(Converters, SpeedColourScale) {
  const double ref = 0.5;
  const auto slow = speed_colour(0.0, ref);
  EXPECT_FLOAT_EQ(slow.b, 1.0f);
  EXPECT_LT(slow.r, 0.2f);
  const auto mid = speed_colour(0.25, ref);  // s = 0.5: green
  EXPECT_GT(mid.g, 0.8f);
  EXPECT_LT(mid.r, 0.2f);
  EXPECT_LT(mid.b, 0.3f);
  const auto fast = speed_colour(0.5, ref);
  EXPECT_FLOAT_EQ(fast.r, 1.0f);
  EXPECT_LT(fast.g, 0.2f);
  const auto faster = speed_colour(5.0, ref);  // clamped
  EXPECT_FLOAT_EQ(faster.r, fast.r);
  EXPECT_FLOAT_EQ(faster.g, fast.g);
  EXPECT_FLOAT_EQ(speed_colour(std::nan(""), ref).a, 1.0f);
  // Red rises monotonically through the upper half of the scale.
  float previous = -1.0f;
  for (double v = 0.25; v <= 0.5; v += 0.01) {
    const float r = speed_colour(v, ref).r;
    EXPECT_GE(r, previous);
    previous = r;
  }
}

TEST(Converters, ColourReferenceIsTheFloorPeakSpeed) {
  const BedState bed =
      make_bed_state({granule(0.01, 0.002)}, floor_motion(), 0.0, geometry(), to_ros_time(1.0));
  EXPECT_NEAR(colour_reference_speed(bed), 3.6 * 9.8 / (2 * kPi * 10.0), 1e-12);
  BedState still = bed;
  still.amplitude_m = 0.0;
  EXPECT_NEAR(colour_reference_speed(still), std::sqrt(9.8 * kD0), 1e-6);
}

TEST(Converters, PerformanceRatesOverTheInterval) {
  PerformanceSample a, b;
  a.wall_s = 10.0;
  a.sim_s = 4.0;
  a.stats.events.pair = 1000;
  b.wall_s = 12.0;
  b.sim_s = 5.0;
  b.stats.events.pair = 4000;
  b.stats.events.floor = 1000;
  b.stats.overlap_repairs = 2;
  b.stats.below_floor_repairs = 1;
  b.stats.tc_activations = 7;
  const Performance p = make_performance(a, b, 1.0, false, to_ros_time(5.0));
  EXPECT_DOUBLE_EQ(p.real_time_factor, 0.5);
  EXPECT_DOUBLE_EQ(p.target_real_time_factor, 1.0);
  EXPECT_DOUBLE_EQ(p.events_per_wall_second, 2000.0);
  EXPECT_DOUBLE_EQ(p.events_per_sim_second, 4000.0);
  EXPECT_EQ(p.events_total, 5000u);
  EXPECT_EQ(p.pair_events, 4000u);
  EXPECT_EQ(p.floor_events, 1000u);
  EXPECT_EQ(p.repairs, 3u);
  EXPECT_EQ(p.collapse_activations, 7u);
  EXPECT_FALSE(p.keeping_up);
  // After a reset the counters restart: the interval counts from zero.
  PerformanceSample c = b;
  c.wall_s = 13.0;
  c.sim_s = 6.0;
  c.stats = RunStats{};
  c.stats.events.pair = 100;
  EXPECT_DOUBLE_EQ(make_performance(b, c, 1.0, true, {}).events_per_sim_second, 100.0);
}

TEST(Converters, RunInfoCarriesThePackageVersion) {
  const RunInfo info = make_run_info("scene.yaml", "name: x\n", 42, to_ros_time(0.001));
  EXPECT_EQ(info.scene_file, "scene.yaml");
  EXPECT_EQ(info.scene_yaml, "name: x\n");
  EXPECT_EQ(info.seed, 42u);
  // The version compiled in equals package.xml's.
  const std::string here = __FILE__;
  const std::string manifest = here.substr(0, here.rfind("/test/ros/")) + "/package.xml";
  std::ifstream in(manifest);
  ASSERT_TRUE(in.good()) << manifest;
  std::stringstream text;
  text << in.rdbuf();
  std::smatch m;
  const std::string xml = text.str();
  ASSERT_TRUE(std::regex_search(xml, m, std::regex("<version>([^<]+)</version>")));
  EXPECT_EQ(info.package_version, m[1].str());
}

}  // namespace
}  // namespace vibrobed

// rostest node (test/ros/features.test): several intruders, vibration protocols and horizontal
// shaking through a running vibrobed_node (small bed, no intruder at start):
//  - ~vibration is latched from the start and republished, with the new values, after every
//    applied change (~set_vibration, protocol steps);
//  - ~insert_intruder returns distinct ids, honours x_d0, and every intruder appears in
//    ~intruders (same stamps as ~intruder/state, which follows the lowest id), in ~markers
//    (a body and a spoke in front of it each) and as a TF frame intruder_<id> under bed, itself
//    under world with the bed standing upright (bed y = world z);
//  - ~remove_intruder refuses an unknown id with the reason, and a removal puts a granule back;
//  - ~set_vibration's horizontal fields reach the engine; bad values are refused, naming them;
//  - ~run_protocol completes a 2-step protocol with feedback and a result, aborts a bad step
//    with the engine's message, and reports a preemption;
//  - a live floor below 1 g brings the bed to rest, after which it costs no events.
// The tests run in the order written and share one node.
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include <actionlib/client/simple_action_client.h>
#include <geometry_msgs/TransformStamped.h>
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>
#include <visualization_msgs/MarkerArray.h>

#include "test_util.hpp"
#include "vibrobed/BedState.h"
#include "vibrobed/InsertIntruder.h"
#include "vibrobed/IntruderArray.h"
#include "vibrobed/IntruderState.h"
#include "vibrobed/Performance.h"
#include "vibrobed/RemoveIntruder.h"
#include "vibrobed/RunProtocolAction.h"
#include "vibrobed/SetVibration.h"
#include "vibrobed/Vibration.h"

using vibrobed_test::sleep_wall;
using vibrobed_test::wait_until;

namespace {

constexpr double kD0 = 1.5e-3;  // test/ros/small_bed.yaml
constexpr int kGranules = 60;   // test/ros/small_bed.yaml granule.count

struct Observed {
  std::mutex mutex;
  std::vector<vibrobed::Vibration> vibration;
  std::vector<vibrobed::IntruderArray> intruders;
  std::set<std::uint64_t> intruder_state_stamps;  // ns
  vibrobed::IntruderState intruder_state;
  vibrobed::BedState bed;
  bool have_bed = false;
  visualization_msgs::MarkerArray markers;
  vibrobed::Performance performance;
  int performance_count = 0;
};
Observed g_seen;

void on_vibration(const vibrobed::Vibration::ConstPtr& m) {
  std::lock_guard<std::mutex> lock(g_seen.mutex);
  g_seen.vibration.push_back(*m);
}
void on_intruders(const vibrobed::IntruderArray::ConstPtr& m) {
  std::lock_guard<std::mutex> lock(g_seen.mutex);
  g_seen.intruders.push_back(*m);
}
void on_intruder_state(const vibrobed::IntruderState::ConstPtr& m) {
  std::lock_guard<std::mutex> lock(g_seen.mutex);
  g_seen.intruder_state = *m;
  g_seen.intruder_state_stamps.insert(m->header.stamp.toNSec());
}
void on_bed(const vibrobed::BedState::ConstPtr& m) {
  std::lock_guard<std::mutex> lock(g_seen.mutex);
  g_seen.bed = *m;
  g_seen.have_bed = true;
}
void on_performance(const vibrobed::Performance::ConstPtr& m) {
  std::lock_guard<std::mutex> lock(g_seen.mutex);
  g_seen.performance = *m;
  ++g_seen.performance_count;
}
void on_markers(const visualization_msgs::MarkerArray::ConstPtr& m) {
  std::lock_guard<std::mutex> lock(g_seen.mutex);
  g_seen.markers = *m;
}

template <typename Srv>
bool call(const std::string& name, Srv& srv) {
  if (!ros::service::waitForService(name, ros::Duration(10.0))) return false;
  return ros::service::call(name, srv);
}

vibrobed::Vibration last_vibration() {
  std::lock_guard<std::mutex> lock(g_seen.mutex);
  return g_seen.vibration.empty() ? vibrobed::Vibration{} : g_seen.vibration.back();
}
std::size_t vibration_count() {
  std::lock_guard<std::mutex> lock(g_seen.mutex);
  return g_seen.vibration.size();
}
vibrobed::IntruderArray last_intruders() {
  std::lock_guard<std::mutex> lock(g_seen.mutex);
  return g_seen.intruders.empty() ? vibrobed::IntruderArray{} : g_seen.intruders.back();
}
std::set<int> present_ids() {
  std::set<int> ids;
  for (const auto& s : last_intruders().intruders)
    if (s.present) ids.insert(s.id);
  return ids;
}
/// Granules in the last ~bed_state: disks of diameter d0.
int granule_count() {
  std::lock_guard<std::mutex> lock(g_seen.mutex);
  int n = 0;
  for (float r : g_seen.bed.radius_m)
    if (std::abs(2.0 * r - kD0) < 1e-7) ++n;
  return n;
}

vibrobed::InsertIntruder::Response insert(double d, double m, double x_d0) {
  vibrobed::InsertIntruder srv;
  srv.request.diameter_ratio = d;
  srv.request.mass_ratio = m;
  srv.request.height_d0 = 0.0;  // the scene's
  srv.request.x_d0 = x_d0;
  EXPECT_TRUE(call("/vibrobed/insert_intruder", srv));
  return srv.response;
}

vibrobed::SetVibration::Response set_vibration(double f, double gamma, double a, double a_x,
                                               double f_x) {
  vibrobed::SetVibration srv;
  srv.request.frequency_hz = f;
  srv.request.gamma = gamma;
  srv.request.amplitude_m = a;
  srv.request.horizontal_amplitude_m = a_x;
  srv.request.horizontal_frequency_hz = f_x;
  EXPECT_TRUE(call("/vibrobed/set_vibration", srv));
  return srv.response;
}

vibrobed::VibrationStep step(double at_s, double f, double gamma, double ramp_s) {
  vibrobed::VibrationStep s;
  s.at_s = at_s;
  s.frequency_hz = f;
  s.gamma = gamma;
  s.amplitude_m = -1.0;
  s.ramp_s = ramp_s;
  s.horizontal_amplitude_m = -1.0;
  s.horizontal_frequency_hz = 0.0;
  return s;
}

using Client = actionlib::SimpleActionClient<vibrobed::RunProtocolAction>;
std::unique_ptr<Client> g_client;
std::unique_ptr<tf2_ros::Buffer> g_tf;

struct FeedbackLog {
  std::mutex mutex;
  std::vector<vibrobed::RunProtocolFeedback> all;
};

void send(const vibrobed::RunProtocolGoal& goal, FeedbackLog& log) {
  g_client->sendGoal(goal, Client::SimpleDoneCallback(), Client::SimpleActiveCallback(),
                     [&log](const vibrobed::RunProtocolFeedbackConstPtr& fb) {
                       std::lock_guard<std::mutex> lock(log.mutex);
                       log.all.push_back(*fb);
                     });
}

}  // namespace

TEST(VibrobedFeatures, VibrationIsLatchedFromTheStart) {
  ASSERT_TRUE(wait_until([] { return vibration_count() >= 1; }, 20.0)) << "no ~vibration";
  const auto v = last_vibration();
  EXPECT_NEAR(v.frequency_hz, 10.0, 1e-9);
  EXPECT_NEAR(v.gamma, 3.6, 1e-9);
  EXPECT_EQ(v.horizontal_amplitude_m, 0.0);
  EXPECT_EQ(v.protocol_steps, 0u);
  EXPECT_EQ(v.header.frame_id, "bed");
  // Nothing changes by itself: no republication while nothing is applied.
  const std::size_t n = vibration_count();
  sleep_wall(0.5);
  EXPECT_EQ(vibration_count(), n);
}

TEST(VibrobedFeatures, InsertedIntrudersHaveIdsAndAppearInIntruders) {
  ASSERT_TRUE(wait_until([] { return !last_intruders().header.stamp.isZero(); }, 10.0));
  EXPECT_TRUE(present_ids().empty());
  const auto first = insert(3.0, 2.0, 5.0);
  ASSERT_TRUE(first.success) << first.status_message;
  const auto second = insert(4.0, 1.0, -1.0);  // x_d0 < 0: W/2
  ASSERT_TRUE(second.success) << second.status_message;
  EXPECT_GE(first.id, 0);
  EXPECT_NE(first.id, second.id);
  EXPECT_NE(first.status_message.find("x = 5 d0"), std::string::npos) << first.status_message;
  EXPECT_NE(second.status_message.find("W/2"), std::string::npos) << second.status_message;
  ASSERT_TRUE(wait_until(
      [&] {
        return present_ids() == std::set<int>{first.id, second.id};
      },
      10.0))
      << "~intruders does not list both ids";
  const auto array = last_intruders();
  EXPECT_EQ(array.header.frame_id, "bed");
  for (const auto& s : array.intruders) {
    EXPECT_EQ(s.header.stamp, array.header.stamp);
    EXPECT_NEAR(s.diameter_ratio, s.id == first.id ? 3.0 : 4.0, 1e-9) << "id " << s.id;
    EXPECT_NEAR(s.mass_ratio, s.id == first.id ? 2.0 : 1.0, 1e-9) << "id " << s.id;
  }
  // ~intruder/state follows the first intruder (lowest id), on the same stamps as ~intruders.
  ASSERT_TRUE(wait_until(
      [&] {
        std::lock_guard<std::mutex> lock(g_seen.mutex);
        return g_seen.intruder_state.present;
      },
      5.0));
  sleep_wall(0.3);
  std::lock_guard<std::mutex> lock(g_seen.mutex);
  EXPECT_EQ(g_seen.intruder_state.id, std::min(first.id, second.id));
  int compared = 0;
  // Only where both subscriptions were connected: from the first ~intruder/state received (the
  // two topics connect one after the other) to the last.
  ASSERT_FALSE(g_seen.intruder_state_stamps.empty());
  const std::uint64_t from = *g_seen.intruder_state_stamps.begin();
  for (const auto& a : g_seen.intruders) {
    if (a.header.stamp.toNSec() > g_seen.intruder_state.header.stamp.toNSec()) continue;
    if (a.header.stamp.toNSec() < from) continue;
    EXPECT_EQ(g_seen.intruder_state_stamps.count(a.header.stamp.toNSec()), 1u)
        << "~intruders stamp " << a.header.stamp << " not a ~intruder/state stamp";
    ++compared;
  }
  EXPECT_GT(compared, 20);
}

TEST(VibrobedFeatures, MarkersShowEveryIntruderWithASpokeInFront) {
  ASSERT_TRUE(wait_until(
      [] {
        std::lock_guard<std::mutex> lock(g_seen.mutex);
        int bodies = 0;
        for (const auto& m : g_seen.markers.markers)
          if (m.ns == "intruder" && m.type == visualization_msgs::Marker::SPHERE &&
              m.action == visualization_msgs::Marker::ADD && m.color.a > 0.9f)
            ++bodies;
        return bodies == 2;
      },
      10.0))
      << "~markers does not show two intruder bodies";
  std::lock_guard<std::mutex> lock(g_seen.mutex);
  std::map<int, const visualization_msgs::Marker*> by_id;
  for (const auto& m : g_seen.markers.markers)
    if (m.ns == "intruder" && m.action == visualization_msgs::Marker::ADD) by_id[m.id] = &m;
  std::multiset<double> sizes;
  for (int slot = 0; slot < 2; ++slot) {
    ASSERT_TRUE(by_id.count(3 * slot) && by_id.count(3 * slot + 1)) << "slot " << slot;
    const auto& body = *by_id[3 * slot];
    const auto& spoke = *by_id[3 * slot + 1];
    sizes.insert(std::round(body.scale.x / kD0));
    EXPECT_EQ(spoke.type, visualization_msgs::Marker::LINE_LIST);
    ASSERT_EQ(spoke.points.size(), 2u);
    // In front of the sphere (its top at z = r) for the face-on view, from centre to rim.
    EXPECT_GT(spoke.points[0].z, 0.5 * body.scale.x + kD0);
    EXPECT_NEAR(spoke.points[0].x, body.pose.position.x, 1e-9);
    EXPECT_NEAR(
        std::hypot(spoke.points[1].x - spoke.points[0].x, spoke.points[1].y - spoke.points[0].y),
        0.5 * body.scale.x, 1e-6);
  }
  EXPECT_EQ(sizes, (std::multiset<double>{3.0, 4.0}));
  // One SPHERE_LIST for the granules: every disk but the two intruders (at least once).
  int lists = 0;
  for (const auto& m : g_seen.markers.markers)
    if (m.type == visualization_msgs::Marker::SPHERE_LIST) {
      ++lists;
      EXPECT_GE(m.points.size(), static_cast<std::size_t>(kGranules - 2));
    }
  EXPECT_EQ(lists, 1);
}

TEST(VibrobedFeatures, TfFramesForTheBedAndEveryIntruder) {
  const auto ids = present_ids();
  ASSERT_EQ(ids.size(), 2u);
  // world -> bed: the bed upright in a z-up world (bed x = world x, bed y = world z).
  std::string error;
  ASSERT_TRUE(g_tf->canTransform("world", "bed", ros::Time(0), ros::Duration(5.0), &error))
      << error;
  const auto wb = g_tf->lookupTransform("world", "bed", ros::Time(0));
  const auto& q = wb.transform.rotation;
  // Rotate (0, 1, 0) and (1, 0, 0) of the bed by q.
  auto rotate = [&q](double x, double y, double z) {
    const double tx = 2 * (q.y * z - q.z * y), ty = 2 * (q.z * x - q.x * z),
                 tz = 2 * (q.x * y - q.y * x);
    return std::vector<double>{x + q.w * tx + (q.y * tz - q.z * ty),
                               y + q.w * ty + (q.z * tx - q.x * tz),
                               z + q.w * tz + (q.x * ty - q.y * tx)};
  };
  const auto up = rotate(0, 1, 0), along = rotate(1, 0, 0);
  EXPECT_NEAR(up[0], 0.0, 1e-9);
  EXPECT_NEAR(up[1], 0.0, 1e-9);
  EXPECT_NEAR(up[2], 1.0, 1e-9);
  EXPECT_NEAR(along[0], 1.0, 1e-9);
  // bed -> intruder_<id>, at the sample's stamp: the intruder's position in ~intruders.
  for (int id : ids) {
    const std::string frame = "intruder_" + std::to_string(id);
    ASSERT_TRUE(g_tf->canTransform("bed", frame, ros::Time(0), ros::Duration(5.0), &error))
        << frame << ": " << error;
    const auto t = g_tf->lookupTransform("bed", frame, ros::Time(0));
    EXPECT_EQ(t.header.frame_id, "bed");
    std::lock_guard<std::mutex> lock(g_seen.mutex);
    bool found = false;
    for (auto a = g_seen.intruders.rbegin(); a != g_seen.intruders.rend() && !found; ++a) {
      if (a->header.stamp != t.header.stamp) continue;
      for (const auto& s : a->intruders) {
        if (s.id != id) continue;
        found = true;
        EXPECT_NEAR(t.transform.translation.x, s.x_m, 1e-12);
        EXPECT_NEAR(t.transform.translation.y, s.y_m, 1e-12);
        EXPECT_NEAR(t.transform.rotation.z, std::sin(0.5 * s.theta_rad), 1e-12);
      }
    }
    EXPECT_TRUE(found) << frame << " at " << t.header.stamp << " not in ~intruders";
  }
  // And through world: the intruder's height above the mean floor is its world z.
  const int id = *ids.begin();
  const auto wi = g_tf->lookupTransform("world", "intruder_" + std::to_string(id), ros::Time(0));
  const auto bi = g_tf->lookupTransform("bed", "intruder_" + std::to_string(id), ros::Time(0));
  EXPECT_NEAR(wi.transform.translation.z, bi.transform.translation.y, 1e-9);
  EXPECT_NEAR(wi.transform.translation.x, bi.transform.translation.x, 1e-9);
}

TEST(VibrobedFeatures, RemoveIntruderByIdPutsAGranuleBack) {
  const auto ids = present_ids();
  ASSERT_EQ(ids.size(), 2u);
  ASSERT_TRUE(wait_until([] { return granule_count() == kGranules - 2; }, 5.0))
      << granule_count() << " granules with two intruders";
  vibrobed::RemoveIntruder srv;
  srv.request.id = 42;
  ASSERT_TRUE(call("/vibrobed/remove_intruder", srv));
  EXPECT_FALSE(srv.response.success);
  EXPECT_NE(srv.response.status_message.find("no intruder with id 42"), std::string::npos)
      << srv.response.status_message;
  EXPECT_NE(srv.response.status_message.find("nothing changed"), std::string::npos);
  sleep_wall(0.3);
  EXPECT_EQ(present_ids(), ids);

  const int removed = *ids.begin(), kept = *ids.rbegin();
  srv.request.id = removed;
  ASSERT_TRUE(call("/vibrobed/remove_intruder", srv));
  ASSERT_TRUE(srv.response.success) << srv.response.status_message;
  ASSERT_TRUE(wait_until([&] { return present_ids() == std::set<int>{kept}; }, 5.0))
      << "~intruders still lists " << removed;
  EXPECT_TRUE(wait_until([] { return granule_count() == kGranules - 1; }, 5.0))
      << granule_count() << " granules after the removal";
  // ~intruder/state now follows the one left.
  EXPECT_TRUE(wait_until(
      [&] {
        std::lock_guard<std::mutex> lock(g_seen.mutex);
        return g_seen.intruder_state.present && g_seen.intruder_state.id == kept;
      },
      5.0));
  // Removing it again: refused.
  ASSERT_TRUE(call("/vibrobed/remove_intruder", srv));
  EXPECT_FALSE(srv.response.success);
}

TEST(VibrobedFeatures, SetVibrationHorizontalIsRepublishedOnVibration) {
  const auto before = last_vibration();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  struct Case {
    double f, a_x, f_x;
    const char* word;
  };
  const Case bad[] = {{0.0, 2.0, 5.0, "horizontal_amplitude_m"},
                      {0.0, 0.001, nan, "finite"},
                      {0.0, 0.1, 100.0, "acceleration"},
                      {0.0, 0.001, -1.0, "horizontal_frequency_hz"},  // f_x kept = 0
                      {-3.0, 0.001, 5.0, "frequency_hz"}};            // vertical part bad
  for (const Case& c : bad) {
    const auto res = set_vibration(c.f, 0.0, 0.0, c.a_x, c.f_x);
    EXPECT_FALSE(res.success) << c.a_x << " " << c.f_x;
    EXPECT_NE(res.status_message.find(c.word), std::string::npos) << res.status_message;
    EXPECT_NE(res.status_message.find("nothing changed"), std::string::npos) << res.status_message;
  }
  sleep_wall(0.3);
  EXPECT_EQ(last_vibration().changes, before.changes) << "a refused request changed something";

  const auto res = set_vibration(0.0, 0.0, 0.0, 0.001, 5.0);
  ASSERT_TRUE(res.success) << res.status_message;
  EXPECT_NE(res.status_message.find("A_x = 0.001 m, f_x = 5 Hz"), std::string::npos)
      << res.status_message;
  ASSERT_TRUE(wait_until([&] { return last_vibration().changes > before.changes; }, 5.0))
      << "~vibration not republished after the horizontal change";
  auto v = last_vibration();
  EXPECT_NEAR(v.horizontal_amplitude_m, 0.001, 1e-12);
  EXPECT_NEAR(v.horizontal_frequency_hz, 5.0, 1e-12);
  EXPECT_NEAR(v.frequency_hz, 10.0, 1e-9);
  EXPECT_GE(v.header.stamp.toSec() + 1e-9, res.applies_from_s);

  // A vertical change keeps the horizontal one (-1 / 0: keep); ~vibration follows.
  const auto res2 = set_vibration(12.0, 0.0, 0.0, -1.0, 0.0);
  ASSERT_TRUE(res2.success) << res2.status_message;
  EXPECT_NE(res2.status_message.find("kept"), std::string::npos) << res2.status_message;
  ASSERT_TRUE(
      wait_until([] { return std::abs(last_vibration().frequency_hz - 12.0) < 1e-9; }, 5.0));
  v = last_vibration();
  EXPECT_NEAR(v.gamma, 3.6, 1e-9);
  EXPECT_NEAR(v.horizontal_amplitude_m, 0.001, 1e-12);
  EXPECT_GE(v.header.stamp.toSec() + 1e-9, res2.applies_from_s);
}

TEST(VibrobedFeatures, RunProtocolCompletesWithFeedbackAndResult) {
  ASSERT_TRUE(g_client->waitForServer(ros::Duration(10.0)));
  vibrobed::RunProtocolGoal goal;
  goal.steps = {step(0.0, 11.0, -1.0, 0.0), step(0.3, 14.0, 3.0, 1.0)};  // a 1 s ramp
  FeedbackLog log;
  send(goal, log);
  ASSERT_TRUE(g_client->waitForResult(ros::Duration(30.0)));
  EXPECT_EQ(g_client->getState(), actionlib::SimpleClientGoalState::SUCCEEDED)
      << g_client->getState().getText();
  const auto result = g_client->getResult();
  EXPECT_TRUE(result->completed);
  EXPECT_FALSE(result->preempted);
  EXPECT_EQ(result->steps_started, 2);
  EXPECT_NEAR(result->applied.frequency_hz, 14.0, 1e-9);
  EXPECT_NEAR(result->applied.gamma, 3.0, 1e-9);
  EXPECT_NEAR(result->applied.horizontal_amplitude_m, 0.001, 1e-12);  // kept
  EXPECT_EQ(result->applied.protocol_steps, 2u);
  EXPECT_NE(result->message.find("completed"), std::string::npos) << result->message;
  // Feedback: both steps seen, time from the protocol's start never going back, the ramp seen.
  std::lock_guard<std::mutex> lock(log.mutex);
  ASSERT_GE(log.all.size(), 3u);
  std::set<int> steps;
  bool ramping = false;
  for (std::size_t i = 0; i < log.all.size(); ++i) {
    steps.insert(log.all[i].step);
    ramping = ramping || log.all[i].ramping;
    EXPECT_GE(log.all[i].t_s, 0.0);
    if (i > 0) EXPECT_GE(log.all[i].t_s, log.all[i - 1].t_s);
  }
  EXPECT_TRUE(steps.count(0) && steps.count(1));
  EXPECT_TRUE(ramping) << "the 1 s ramp was never reported";
  // Feedback runs at 20 Hz of wall time, so the last one may precede the ramp's end (the
  // result above carries the final values); every feedback lies on the way from 11 to 14 Hz.
  for (const auto& fb : log.all) {
    EXPECT_GE(fb.frequency_hz, 10.0 - 1e-9);  // the scene's f before the first step
    EXPECT_LE(fb.frequency_hz, 14.0 + 1e-9);
  }
  // ~vibration republished with the protocol's values.
  EXPECT_TRUE(wait_until(
      [] {
        const auto v = last_vibration();
        return std::abs(v.frequency_hz - 14.0) < 1e-9 && v.protocol_steps == 2u && !v.ramping;
      },
      5.0));
}

TEST(VibrobedFeatures, RunProtocolAbortsABadStepWithTheEnginesReason) {
  const auto before = last_vibration();
  vibrobed::RunProtocolGoal goal;
  goal.steps = {step(0.0, 11.0, -1.0, 0.0), step(0.2, -1.0, 500.0, 0.0)};  // Gamma 500
  FeedbackLog log;
  send(goal, log);
  ASSERT_TRUE(g_client->waitForResult(ros::Duration(15.0)));
  EXPECT_EQ(g_client->getState(), actionlib::SimpleClientGoalState::ABORTED);
  const auto result = g_client->getResult();
  EXPECT_NE(result->message.find("protocol step 1"), std::string::npos) << result->message;
  EXPECT_NE(result->message.find("gamma"), std::string::npos) << result->message;
  EXPECT_FALSE(result->completed);
  // Nothing changed: the engine checks every step first.
  sleep_wall(0.3);
  EXPECT_EQ(last_vibration().changes, before.changes);
  EXPECT_NEAR(last_vibration().frequency_hz, 14.0, 1e-9);

  goal.steps.clear();
  send(goal, log);
  ASSERT_TRUE(g_client->waitForResult(ros::Duration(15.0)));
  EXPECT_EQ(g_client->getState(), actionlib::SimpleClientGoalState::ABORTED);
  EXPECT_NE(g_client->getResult()->message.find("no steps"), std::string::npos);
}

TEST(VibrobedFeatures, RunProtocolPreemptionReportsPreempted) {
  vibrobed::RunProtocolGoal goal;
  goal.steps = {step(0.0, 11.0, -1.0, 0.0), step(100.0, 13.0, -1.0, 0.0)};
  FeedbackLog log;
  send(goal, log);
  // Cancel once the first step has been applied (f = 11 Hz reported).
  ASSERT_TRUE(wait_until(
      [&] {
        std::lock_guard<std::mutex> lock(log.mutex);
        return !log.all.empty() && log.all.back().step == 0 &&
               std::abs(log.all.back().frequency_hz - 11.0) < 1e-9;
      },
      10.0))
      << "no feedback of step 0 at 11 Hz";
  g_client->cancelGoal();
  ASSERT_TRUE(g_client->waitForResult(ros::Duration(15.0)));
  EXPECT_EQ(g_client->getState(), actionlib::SimpleClientGoalState::PREEMPTED);
  const auto result = g_client->getResult();
  EXPECT_TRUE(result->preempted);
  EXPECT_FALSE(result->completed);
  EXPECT_EQ(result->steps_started, 1);
  EXPECT_NEAR(result->applied.frequency_hz, 11.0, 1e-9);
  EXPECT_EQ(result->applied.protocol_step, 0);
  EXPECT_NE(result->message.find("preempted"), std::string::npos) << result->message;
  // The second step never comes.
  sleep_wall(0.5);
  EXPECT_NEAR(last_vibration().frequency_hz, 11.0, 1e-9);
}

// Issue 9 through the node: Gamma 0.5 without shaking (a protocol step; the shaking of the
// tests above stops), then the bed comes to rest and is frozen onto the floor
// (src/core/engine_rest.cpp): a one-second ~performance window reports no events while the
// clock runs. Before the rest state such a bed took ~7e6 events per simulated second.
TEST(VibrobedFeatures, ALiveFloorBelowOneGBringsTheBedToRestAtNoCost) {
  ASSERT_TRUE(g_client->waitForServer(ros::Duration(10.0)));
  vibrobed::RunProtocolGoal goal;
  vibrobed::VibrationStep still = step(0.0, 10.0, 0.5, 0.0);
  still.horizontal_amplitude_m = 0.0;  // off
  goal.steps = {still};
  FeedbackLog log;
  send(goal, log);
  ASSERT_TRUE(g_client->waitForResult(ros::Duration(30.0)));
  EXPECT_EQ(g_client->getState(), actionlib::SimpleClientGoalState::SUCCEEDED)
      << g_client->getState().getText();
  int count0 = 0;
  {
    std::lock_guard<std::mutex> lock(g_seen.mutex);
    count0 = g_seen.performance_count;
  }
  EXPECT_TRUE(wait_until(
      [count0] {
        std::lock_guard<std::mutex> lock(g_seen.mutex);
        const auto& p = g_seen.performance;
        return g_seen.performance_count > count0 && p.events_per_sim_second == 0.0 &&
               p.real_time_factor > 0.0;
      },
      30.0))
      << "no ~performance window without events: last events per simulated second "
      << g_seen.performance.events_per_sim_second;
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "features_test");
  ros::NodeHandle nh;
  ros::AsyncSpinner spinner(3);
  spinner.start();
  const auto hints = ros::TransportHints().tcpNoDelay();
  ros::Subscriber s1 = nh.subscribe("/vibrobed/vibration", 100, on_vibration, hints);
  ros::Subscriber s2 = nh.subscribe("/vibrobed/intruders", 5000, on_intruders, hints);
  ros::Subscriber s3 = nh.subscribe("/vibrobed/intruder/state", 5000, on_intruder_state, hints);
  ros::Subscriber s4 = nh.subscribe("/vibrobed/bed_state", 10, on_bed, hints);
  ros::Subscriber s5 = nh.subscribe("/vibrobed/markers", 2, on_markers, hints);
  ros::Subscriber s6 = nh.subscribe("/vibrobed/performance", 10, on_performance, hints);
  g_tf = std::make_unique<tf2_ros::Buffer>(ros::Duration(60.0));
  tf2_ros::TransformListener listener(*g_tf);
  g_client = std::make_unique<Client>(nh, "/vibrobed/run_protocol");
  const int result = RUN_ALL_TESTS();
  g_client.reset();
  spinner.stop();
  ros::shutdown();
  return result;
}

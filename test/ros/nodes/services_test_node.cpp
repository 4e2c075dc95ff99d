// rostest node (test/ros/services.test): drives a running vibrobed_node through its services
// and dynamic_reconfigure and checks what it publishes:
//  - /clock is never 0 and never goes back, across pause, unpause and reset;
//  - pause stops simulated time, unpause resumes it, reset restarts the engine while the
//    clock goes on;
//  - ~set_vibration and dynamic_reconfigure change the floor's frequency and amplitude as
//    measured from ~bed_state within one period, at the floor's mean crossing, with no jump;
//  - bad requests are refused with a clear status and change nothing;
//  - ~insert_intruder makes the intruder appear in ~intruder/state and ~markers, and a second
//    one gets its own id;
//  - ~performance reports the achieved real-time factor and event counts.
// The tests run in the order written and share one node.
#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <string>
#include <vector>

#include <dynamic_reconfigure/Reconfigure.h>
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Clock.h>
#include <std_srvs/Empty.h>
#include <visualization_msgs/MarkerArray.h>

#include "test_util.hpp"
#include "vibrobed/BedState.h"
#include "vibrobed/InsertIntruder.h"
#include "vibrobed/IntruderState.h"
#include "vibrobed/Performance.h"
#include "vibrobed/SetVibration.h"

using vibrobed_test::between;
using vibrobed_test::fit_floor;
using vibrobed_test::FloorFit;
using vibrobed_test::FloorSample;
using vibrobed_test::kPi;
using vibrobed_test::sleep_wall;
using vibrobed_test::wait_until;

namespace {

constexpr double kG = 9.8;
constexpr double kD0 = 1.5e-3;        // test/ros/small_bed.yaml
constexpr double kBedRateHz = 200.0;  // test/ros/small_bed.yaml output.bed_state_rate_hz

struct Observed {
  std::mutex mutex;
  std::vector<double> clock;
  std::vector<FloorSample> floor;
  std::vector<double> bed_stamps, intruder_stamps;
  vibrobed::IntruderState intruder;
  bool have_intruder = false;
  visualization_msgs::MarkerArray markers;
  std::vector<vibrobed::Performance> performance;
};
Observed g_seen;

void on_clock(const rosgraph_msgs::Clock::ConstPtr& m) {
  std::lock_guard<std::mutex> lock(g_seen.mutex);
  g_seen.clock.push_back(m->clock.toSec());
}
void on_bed(const vibrobed::BedState::ConstPtr& m) {
  std::lock_guard<std::mutex> lock(g_seen.mutex);
  FloorSample s;
  s.t = m->header.stamp.toSec();
  s.y = m->floor_y_m;
  s.vy = m->floor_vy_mps;
  s.frequency_hz = m->frequency_hz;
  s.gamma = m->gamma;
  s.amplitude_m = m->amplitude_m;
  g_seen.floor.push_back(s);
  g_seen.bed_stamps.push_back(s.t);
}
void on_intruder(const vibrobed::IntruderState::ConstPtr& m) {
  std::lock_guard<std::mutex> lock(g_seen.mutex);
  g_seen.intruder = *m;
  g_seen.have_intruder = true;
  g_seen.intruder_stamps.push_back(m->header.stamp.toSec());
}
void on_markers(const visualization_msgs::MarkerArray::ConstPtr& m) {
  std::lock_guard<std::mutex> lock(g_seen.mutex);
  g_seen.markers = *m;
}
void on_performance(const vibrobed::Performance::ConstPtr& m) {
  std::lock_guard<std::mutex> lock(g_seen.mutex);
  g_seen.performance.push_back(*m);
}

double last_clock() {
  std::lock_guard<std::mutex> lock(g_seen.mutex);
  return g_seen.clock.empty() ? 0.0 : g_seen.clock.back();
}
std::size_t clock_count() {
  std::lock_guard<std::mutex> lock(g_seen.mutex);
  return g_seen.clock.size();
}
std::size_t bed_count() {
  std::lock_guard<std::mutex> lock(g_seen.mutex);
  return g_seen.floor.size();
}
std::vector<FloorSample> floor_samples() {
  std::lock_guard<std::mutex> lock(g_seen.mutex);
  return g_seen.floor;
}
FloorSample last_floor() {
  std::lock_guard<std::mutex> lock(g_seen.mutex);
  return g_seen.floor.empty() ? FloorSample{} : g_seen.floor.back();
}
double last_bed_stamp() {
  return last_floor().t;
}

template <typename Srv>
bool call(const std::string& name, Srv& srv) {
  if (!ros::service::waitForService(name, ros::Duration(10.0))) return false;
  return ros::service::call(name, srv);
}
bool call_empty(const std::string& name) {
  std_srvs::Empty srv;
  return call(name, srv);
}

vibrobed::SetVibration::Response set_vibration(double f, double gamma, double amplitude) {
  vibrobed::SetVibration srv;
  srv.request.frequency_hz = f;
  srv.request.gamma = gamma;
  srv.request.amplitude_m = amplitude;
  EXPECT_TRUE(call("/vibrobed/set_vibration", srv));
  return srv.response;
}

dynamic_reconfigure::Config reconfigure(const std::vector<std::pair<std::string, double>>& values) {
  dynamic_reconfigure::Reconfigure srv;
  for (const auto& v : values) {
    dynamic_reconfigure::DoubleParameter p;
    p.name = v.first;
    p.value = v.second;
    srv.request.config.doubles.push_back(p);
  }
  EXPECT_TRUE(call("/vibrobed/set_parameters", srv));
  return srv.response.config;
}
double config_value(const dynamic_reconfigure::Config& config, const std::string& name) {
  for (const auto& p : config.doubles)
    if (p.name == name) return p.value;
  return std::numeric_limits<double>::quiet_NaN();
}

double amplitude_for(double gamma, double f) {
  return gamma * kG / std::pow(2 * kPi * f, 2);
}

/// The first bed_state sample whose reported frequency differs from f_old, after t_from.
bool find_change(double t_from, double f_old, FloorSample& before, FloorSample& after) {
  const auto samples = floor_samples();
  for (std::size_t i = 1; i < samples.size(); ++i) {
    if (samples[i].t <= t_from) continue;
    if (std::abs(samples[i].frequency_hz - f_old) > 1e-9 ||
        std::abs(samples[i].amplitude_m - samples[i - 1].amplitude_m) > 1e-12) {
      before = samples[i - 1];
      after = samples[i];
      return true;
    }
  }
  return false;
}

/// Checks one vibration change, f_old/A_old -> f_new/A_new, seen in ~bed_state:
///  - measured (fitted) f and A equal the old values over the period before the change and
///    the new ones over the first period after it;
///  - the change happened at the old floor's first mean crossing after `before` (cos = 0),
///    and the floor follows -A cos(phase) with a continuous phase on both sides, so its
///    height does not jump (checked sample by sample to 1e-8 m);
///  - it took effect within one old period of `t_request`.
/// Returns the time of the change.
double check_change(double t_request, double f_old, double a_old, double f_new, double a_new) {
  FloorSample before, after;
  EXPECT_TRUE(wait_until([&] { return find_change(t_request - 1e-9, f_old, before, after); }, 5.0))
      << "no change of the floor seen in ~bed_state after t = " << t_request;
  const double w_old = 2 * kPi * f_old, w_new = 2 * kPi * f_new;
  // Phase of the old motion at `before`, and the next mean crossing (phase pi/2 + k pi).
  const double phi0 = std::atan2(before.vy / (a_old * w_old), -before.y / a_old);
  const double phi_a = 0.5 * kPi + std::ceil((phi0 - 0.5 * kPi) / kPi) * kPi;
  const double t_a = before.t + (phi_a - phi0) / w_old;
  EXPECT_GE(t_a, before.t - 1e-9);
  EXPECT_LE(t_a, after.t + 1e-9) << "the change did not happen at the floor's mean crossing";
  EXPECT_LE(t_a - t_request, 1.0 / f_old + 1.0 / kBedRateHz) << "later than one period";

  // Wait for one full new period of samples after the change.
  EXPECT_TRUE(wait_until([&] { return last_bed_stamp() > t_a + 1.0 / f_new + 0.02; }, 5.0));
  const auto samples = floor_samples();
  const FloorFit old_fit = fit_floor(between(samples, t_a - 1.0 / f_old, t_a - 1e-9));
  const FloorFit new_fit = fit_floor(between(samples, t_a + 1e-9, t_a + 1.0 / f_new));
  EXPECT_TRUE(old_fit.ok && new_fit.ok);
  EXPECT_NEAR(old_fit.frequency_hz, f_old, 0.01 * f_old);
  EXPECT_NEAR(old_fit.amplitude_m, a_old, 0.01 * a_old);
  EXPECT_NEAR(new_fit.frequency_hz, f_new, 0.01 * f_new) << new_fit.samples << " samples";
  EXPECT_NEAR(new_fit.amplitude_m, a_new, 0.01 * a_new);

  // Sample by sample: one continuous phase through the change, no jump in height.
  int checked = 0;
  double worst = 0.0;
  for (const FloorSample& s : between(samples, t_a - 1.0 / f_old, t_a + 2.0 / f_new)) {
    const double y = s.t < t_a ? -a_old * std::cos(phi_a + w_old * (s.t - t_a))
                               : -a_new * std::cos(phi_a + w_new * (s.t - t_a));
    worst = std::max(worst, std::abs(s.y - y));
    ++checked;
  }
  EXPECT_GT(checked, 20);
  EXPECT_LT(worst, 1e-8) << "the floor left the continuous-phase sinusoid by " << worst << " m";
  // And the node reports the new values from the change on.
  EXPECT_NEAR(after.frequency_hz, f_new, 1e-9);
  EXPECT_NEAR(after.amplitude_m, a_new, 1e-9 * a_new + 1e-15);
  return t_a;
}

}  // namespace

TEST(VibrobedNode, ClockStartsAboveZero) {
  ASSERT_TRUE(wait_until([] { return last_clock() > 0.3; }, 20.0)) << "no /clock";
  std::lock_guard<std::mutex> lock(g_seen.mutex);
  for (double c : g_seen.clock) ASSERT_GT(c, 0.0);
}

TEST(VibrobedNode, PerformanceReportsRealTimeFactorAndEvents) {
  ASSERT_TRUE(wait_until(
      [] {
        std::lock_guard<std::mutex> lock(g_seen.mutex);
        return g_seen.performance.size() >= 3;
      },
      10.0));
  std::lock_guard<std::mutex> lock(g_seen.mutex);
  const vibrobed::Performance& p = g_seen.performance.back();
  EXPECT_NEAR(p.real_time_factor, 1.0, 0.2);
  EXPECT_EQ(p.target_real_time_factor, 1.0);
  EXPECT_TRUE(p.keeping_up);
  EXPECT_GT(p.events_total, 0u);
  EXPECT_GT(p.events_per_sim_second, 0.0);
  EXPECT_EQ(p.events_total, p.pair_events + p.floor_events + p.ceiling_events + p.wall_events +
                                p.cell_crossings + p.other_events);
}

TEST(VibrobedNode, PauseStopsSimulatedTime) {
  ASSERT_TRUE(call_empty("/vibrobed/pause_physics"));
  sleep_wall(0.3);  // messages already on the way
  const double c0 = last_clock();
  const std::size_t clocks0 = clock_count(), beds0 = bed_count();
  sleep_wall(1.0);
  EXPECT_EQ(last_clock(), c0) << "simulated time moved while paused";
  EXPECT_GT(clock_count(), clocks0) << "/clock is not republished while paused";
  EXPECT_EQ(bed_count(), beds0) << "~bed_state published while paused";
}

TEST(VibrobedNode, UnpauseResumesSimulatedTime) {
  const double c0 = last_clock();
  ASSERT_TRUE(call_empty("/vibrobed/unpause_physics"));
  sleep_wall(1.0);
  const double advanced = last_clock() - c0;
  EXPECT_GT(advanced, 0.7);
  EXPECT_LT(advanced, 1.3);
}

TEST(VibrobedNode, ResetRestartsTheEngineAndTheClockGoesOn) {
  ASSERT_TRUE(call_empty("/vibrobed/pause_physics"));
  sleep_wall(0.3);
  const double c_pause = last_clock();
  ASSERT_TRUE(call_empty("/vibrobed/reset_simulation"));
  sleep_wall(0.3);
  EXPECT_EQ(last_clock(), c_pause) << "reset while paused must not move the clock";
  ASSERT_TRUE(call_empty("/vibrobed/unpause_physics"));
  // The first bed_state after the reset is at engine time 1/rate, on top of the old clock,
  // and shows the floor of the initial scene at that time: y_f = -A cos(2 pi f t).
  ASSERT_TRUE(wait_until([&] { return last_bed_stamp() > c_pause; }, 5.0));
  FloorSample first;
  for (const FloorSample& s : floor_samples())
    if (s.t > c_pause) {
      first = s;
      break;
    }
  const double t = 1.0 / kBedRateHz;
  EXPECT_NEAR(first.t, c_pause + t, 1e-6);
  EXPECT_NEAR(first.y, -amplitude_for(3.6, 10.0) * std::cos(2 * kPi * 10.0 * t), 1e-9);
  EXPECT_NEAR(first.frequency_hz, 10.0, 1e-12);
  EXPECT_NEAR(first.gamma, 3.6, 1e-9);

  // A reset while running keeps the clock monotonic too (checked at the end).
  sleep_wall(0.3);
  ASSERT_TRUE(call_empty("/vibrobed/reset_simulation"));
  sleep_wall(0.5);
  EXPECT_GT(last_clock(), c_pause + 0.5);
}

TEST(VibrobedNode, BadRequestsAreRefusedAndChangeNothing) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  struct Case {
    double f, gamma, amplitude;
    const char* word;  // the status message must name the problem
  };
  const Case cases[] = {{-1.0, 0.0, 0.0, "frequency_hz"}, {0.0, nan, 0.0, "finite"},
                        {12.0, 3.0, 0.004, "not both"},   {0.0, 0.0, -0.002, "amplitude_m"},
                        {1e7, 0.0, 0.0, "frequency"},     {1.0, 0.0, 0.35, "ceiling"}};
  const double t0 = last_clock();
  for (const Case& c : cases) {
    const auto res = set_vibration(c.f, c.gamma, c.amplitude);
    EXPECT_FALSE(res.success) << c.f << " " << c.gamma << " " << c.amplitude;
    EXPECT_NE(res.status_message.find(c.word), std::string::npos) << res.status_message;
  }
  {
    vibrobed::InsertIntruder srv;
    srv.request.diameter_ratio = 25.0;  // the box is 20 d0 wide
    srv.request.mass_ratio = 2.0;
    ASSERT_TRUE(call("/vibrobed/insert_intruder", srv));
    EXPECT_FALSE(srv.response.success);
    EXPECT_NE(srv.response.status_message.find("fit"), std::string::npos)
        << srv.response.status_message;
    srv.request.diameter_ratio = 3.0;
    srv.request.mass_ratio = nan;
    ASSERT_TRUE(call("/vibrobed/insert_intruder", srv));
    EXPECT_FALSE(srv.response.success);
    EXPECT_NE(srv.response.status_message.find("finite"), std::string::npos);
    srv.request.diameter_ratio = -3.0;
    srv.request.mass_ratio = 1.0;
    ASSERT_TRUE(call("/vibrobed/insert_intruder", srv));
    EXPECT_FALSE(srv.response.success);
    EXPECT_NE(srv.response.status_message.find("diameter_ratio"), std::string::npos);
  }
  // Nothing changed: over the next 0.3 s the floor is still f = 10 Hz, Gamma = 3.6, as
  // reported and as measured, and there is no intruder.
  ASSERT_TRUE(wait_until([&] { return last_bed_stamp() > t0 + 0.3; }, 5.0));
  const auto samples = between(floor_samples(), t0, t0 + 0.3);
  ASSERT_GT(samples.size(), 30u);
  for (const FloorSample& s : samples) {
    EXPECT_EQ(s.frequency_hz, 10.0);
    EXPECT_NEAR(s.gamma, 3.6, 1e-12);
  }
  const FloorFit fit = fit_floor(samples);
  EXPECT_NEAR(fit.frequency_hz, 10.0, 0.1);
  EXPECT_NEAR(fit.amplitude_m, amplitude_for(3.6, 10.0), 0.01 * amplitude_for(3.6, 10.0));
  std::lock_guard<std::mutex> lock(g_seen.mutex);
  ASSERT_TRUE(g_seen.have_intruder);
  EXPECT_FALSE(g_seen.intruder.present);
}

TEST(VibrobedNode, SetVibrationFrequencyKeepsGamma) {
  const double t_request = last_clock();
  const auto res = set_vibration(15.0, 0.0, 0.0);
  ASSERT_TRUE(res.success) << res.status_message;
  EXPECT_NE(res.status_message.find("f = 15 Hz"), std::string::npos) << res.status_message;
  EXPECT_NE(res.status_message.find("Gamma = 3.6"), std::string::npos) << res.status_message;
  // Applied at the next mean crossing: within half a period of the request.
  EXPECT_GE(res.applies_from_s, t_request - 1e-9);
  EXPECT_LE(res.applies_from_s, last_clock() + 0.5 / 10.0 + 1e-9);
  const double t_a =
      check_change(t_request, 10.0, amplitude_for(3.6, 10.0), 15.0, amplitude_for(3.6, 15.0));
  EXPECT_NEAR(t_a, res.applies_from_s, 1e-6);
}

TEST(VibrobedNode, SetVibrationAmplitudeKeepsFrequency) {
  const double t_request = last_clock();
  const auto res = set_vibration(0.0, 0.0, 0.005);
  ASSERT_TRUE(res.success) << res.status_message;
  EXPECT_NE(res.status_message.find("A = 0.005 m"), std::string::npos) << res.status_message;
  const double t_a = check_change(t_request, 15.0, amplitude_for(3.6, 15.0), 15.0, 0.005);
  EXPECT_NEAR(t_a, res.applies_from_s, 1e-6);
}

TEST(VibrobedNode, DynamicReconfigureChangesVibrationThroughTheSamePath) {
  const double t_request = last_clock();
  const auto config = reconfigure({{"frequency_hz", 12.0}, {"gamma", 3.0}});
  EXPECT_NEAR(config_value(config, "frequency_hz"), 12.0, 1e-12);
  EXPECT_NEAR(config_value(config, "gamma"), 3.0, 1e-12);
  check_change(t_request, 15.0, 0.005, 12.0, amplitude_for(3.0, 12.0));
  // Refused through dynamic_reconfigure too (f = 1 Hz at Gamma = 3 lifts the floor through
  // the ceiling): the effective values come back.
  const auto refused = reconfigure({{"frequency_hz", 1.0}});
  EXPECT_NEAR(config_value(refused, "frequency_hz"), 12.0, 1e-9);
  EXPECT_NEAR(config_value(refused, "gamma"), 3.0, 1e-9);
  sleep_wall(0.3);
  EXPECT_NEAR(last_floor().gamma, 3.0, 1e-9);
}

TEST(VibrobedNode, DynamicReconfigureRealTimeFactor) {
  reconfigure({{"real_time_factor", 2.0}});
  sleep_wall(0.2);
  const double c0 = last_clock();
  sleep_wall(1.5);
  const double rate = (last_clock() - c0) / 1.5;
  EXPECT_NEAR(rate, 2.0, 0.4);
  reconfigure({{"real_time_factor", 1.0}});
  sleep_wall(0.2);
  const double c1 = last_clock();
  sleep_wall(1.0);
  EXPECT_NEAR(last_clock() - c1, 1.0, 0.25);
}

TEST(VibrobedNode, InsertIntruderMakesItAppear) {
  const double t_request = last_clock();
  vibrobed::InsertIntruder srv;
  srv.request.diameter_ratio = 4.0;
  srv.request.mass_ratio = 2.0;
  srv.request.height_d0 = 0.0;  // scene default (40 d0)
  ASSERT_TRUE(call("/vibrobed/insert_intruder", srv));
  ASSERT_TRUE(srv.response.success) << srv.response.status_message;
  ASSERT_TRUE(wait_until(
      [] {
        std::lock_guard<std::mutex> lock(g_seen.mutex);
        return g_seen.have_intruder && g_seen.intruder.present;
      },
      5.0));
  {
    std::lock_guard<std::mutex> lock(g_seen.mutex);
    const auto& s = g_seen.intruder;
    EXPECT_NEAR(s.diameter_ratio, 4.0, 1e-9);
    EXPECT_NEAR(s.mass_ratio, 2.0, 1e-9);
    EXPECT_GE(s.inserted_at_s, t_request - 1e-9);
    EXPECT_NEAR(s.bottom_height_m, s.y_m - 2.0 * kD0, 1e-12);
    EXPECT_GT(s.y_m, 0.0);
  }
  // The markers show it at its true size.
  ASSERT_TRUE(wait_until(
      [] {
        std::lock_guard<std::mutex> lock(g_seen.mutex);
        for (const auto& m : g_seen.markers.markers)
          if (m.ns == "intruder" && m.id == 0 && m.action == visualization_msgs::Marker::ADD)
            return std::abs(m.scale.x - 4.0 * kD0) < 1e-9 && m.header.frame_id == "bed";
        return false;
      },
      5.0));
  // A second one is accepted too, with its own id (several intruders: features.test).
  const int first_id = srv.response.id;
  ASSERT_TRUE(call("/vibrobed/insert_intruder", srv));
  EXPECT_TRUE(srv.response.success) << srv.response.status_message;
  EXPECT_GE(first_id, 0);
  EXPECT_NE(srv.response.id, first_id);
}

TEST(VibrobedNode, ClockAndStampsWereMonotonicThroughout) {
  std::lock_guard<std::mutex> lock(g_seen.mutex);
  ASSERT_GT(g_seen.clock.size(), 1000u);
  for (std::size_t i = 1; i < g_seen.clock.size(); ++i)
    ASSERT_GE(g_seen.clock[i], g_seen.clock[i - 1]) << "/clock went back at message " << i;
  for (std::size_t i = 1; i < g_seen.bed_stamps.size(); ++i)
    ASSERT_GT(g_seen.bed_stamps[i], g_seen.bed_stamps[i - 1]) << "~bed_state stamp " << i;
  for (std::size_t i = 1; i < g_seen.intruder_stamps.size(); ++i)
    ASSERT_GT(g_seen.intruder_stamps[i], g_seen.intruder_stamps[i - 1])
        << "~intruder/state stamp " << i;
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "services_test");
  ros::NodeHandle nh;
  ros::AsyncSpinner spinner(2);
  spinner.start();
  const auto hints = ros::TransportHints().tcpNoDelay();
  ros::Subscriber s1 = nh.subscribe("/clock", 5000, on_clock, hints);
  ros::Subscriber s2 = nh.subscribe("/vibrobed/bed_state", 1000, on_bed, hints);
  ros::Subscriber s3 = nh.subscribe("/vibrobed/intruder/state", 1000, on_intruder, hints);
  ros::Subscriber s4 = nh.subscribe("/vibrobed/markers", 2, on_markers, hints);
  ros::Subscriber s5 = nh.subscribe("/vibrobed/performance", 10, on_performance, hints);
  const int result = RUN_ALL_TESTS();
  spinner.stop();
  ros::shutdown();
  return result;
}

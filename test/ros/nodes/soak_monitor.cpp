// soak_monitor: the subscriber of scripts/soak.sh (not a gtest; the script judges the run).
//  - /clock: counts ticks and every step backwards (a repeated value is allowed: the clock is
//    republished unchanged while paused);
//  - ~intruder/state and ~bed_state: counts them and every stamp that is not the next multiple
//    of 1/rate (a dropped, repeated or mistimed sample);
//  - every ~interval_s of wall time: the RSS of the node and of the recorder (/proc/PID/status)
//    with the current sim time, one CSV row.
// On shutdown (SIGINT) it writes ~summary as key=value lines.
#include <cmath>
#include <cstdint>
#include <fstream>
#include <string>

#include <ros/ros.h>
#include <rosgraph_msgs/Clock.h>

#include "vibrobed/BedState.h"
#include "vibrobed/IntruderState.h"

namespace {

/// Resident set size of a process [KiB]; -1 when it is gone.
long rss_kib(int pid) {
  if (pid <= 0) return -1;
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  std::string key;
  while (status >> key) {
    if (key == "VmRSS:") {
      long kib = -1;
      status >> kib;
      return kib;
    }
    status.ignore(1 << 12, '\n');
  }
  return -1;
}

/// A fixed-rate sample stream: sample k (k = 1, 2, ...) must be stamped k / rate.
struct SampleStream {
  double rate_hz = 0.0;
  std::uint64_t count = 0;     // messages received
  std::uint64_t off_grid = 0;  // messages not stamped (previous index + 1) / rate
  std::int64_t last_index = 0;
  double last_stamp_s = 0.0;

  void add(const ros::Time& stamp) {
    ++count;
    last_stamp_s = stamp.toSec();
    const std::int64_t index = std::llround(last_stamp_s * rate_hz);
    const bool on_grid = std::abs(last_stamp_s - static_cast<double>(index) / rate_hz) < 1e-6;
    if (!on_grid || index != last_index + 1) {
      if (off_grid == 0)
        ROS_ERROR("soak_monitor: message %llu stamped %.9f s, expected %.9f s",
                  static_cast<unsigned long long>(count), last_stamp_s,
                  static_cast<double>(last_index + 1) / rate_hz);
      ++off_grid;
    }
    last_index = index;
  }
};

struct Monitor {
  SampleStream intruder, bed;
  std::uint64_t clock_ticks = 0, clock_backwards = 0;
  double last_clock_s = 0.0;
  int node_pid = 0, recorder_pid = 0;
  std::ofstream csv;
  ros::WallTime start;

  void on_clock(const rosgraph_msgs::Clock& msg) {
    const double t = msg.clock.toSec();
    if (clock_ticks > 0 && t < last_clock_s) {
      if (clock_backwards == 0)
        ROS_ERROR("soak_monitor: /clock went back from %.9f to %.9f s", last_clock_s, t);
      ++clock_backwards;
    }
    ++clock_ticks;
    last_clock_s = t;
  }

  void sample_memory() {
    csv << (ros::WallTime::now() - start).toSec() << ',' << last_clock_s << ',' << rss_kib(node_pid)
        << ',' << rss_kib(recorder_pid) << ',' << intruder.count << ',' << bed.count << '\n'
        << std::flush;
  }
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "soak_monitor");
  ros::NodeHandle nh, pnh("~");
  Monitor m;
  std::string node = "/vibrobed", csv_path, summary_path;
  double interval_s = 10.0;
  pnh.param("node", node, node);
  pnh.param("node_pid", m.node_pid, 0);
  pnh.param("recorder_pid", m.recorder_pid, 0);
  pnh.param("intruder_rate_hz", m.intruder.rate_hz, 100.0);
  pnh.param("bed_state_rate_hz", m.bed.rate_hz, 30.0);
  pnh.param("interval_s", interval_s, interval_s);
  pnh.param("csv", csv_path, std::string("soak_rss.csv"));
  pnh.param("summary", summary_path, std::string("soak_monitor.txt"));
  if (!(m.intruder.rate_hz > 0.0 && m.bed.rate_hz > 0.0 && interval_s > 0.0)) {
    ROS_FATAL("soak_monitor: ~intruder_rate_hz, ~bed_state_rate_hz, ~interval_s must be > 0");
    return 1;
  }
  m.csv.open(csv_path);
  if (!m.csv) {
    ROS_FATAL("soak_monitor: cannot write %s", csv_path.c_str());
    return 1;
  }
  m.csv << "wall_s,sim_s,node_rss_kib,recorder_rss_kib,intruder_states,bed_states\n";
  m.start = ros::WallTime::now();

  // Large subscriber queues: the node runs as fast as it can, this process must not drop.
  const auto hints = ros::TransportHints().tcpNoDelay();
  ros::Subscriber clock_sub = nh.subscribe("/clock", 100000, &Monitor::on_clock, &m, hints);
  ros::Subscriber intruder_sub = nh.subscribe<vibrobed::IntruderState>(
      node + "/intruder/state", 100000,
      [&m](const vibrobed::IntruderState::ConstPtr& msg) { m.intruder.add(msg->header.stamp); },
      ros::VoidConstPtr(), hints);
  ros::Subscriber bed_sub = nh.subscribe<vibrobed::BedState>(
      node + "/bed_state", 100000,
      [&m](const vibrobed::BedState::ConstPtr& msg) { m.bed.add(msg->header.stamp); },
      ros::VoidConstPtr(), hints);
  m.sample_memory();
  ros::WallTimer timer = nh.createWallTimer(
      ros::WallDuration(interval_s), [&m](const ros::WallTimerEvent&) { m.sample_memory(); });
  ros::spin();
  m.sample_memory();

  std::ofstream summary(summary_path);
  summary.precision(12);
  summary << "clock_ticks=" << m.clock_ticks << "\nclock_backwards=" << m.clock_backwards
          << "\nlast_clock_s=" << m.last_clock_s << "\nintruder_states=" << m.intruder.count
          << "\nintruder_off_grid=" << m.intruder.off_grid
          << "\nintruder_last_stamp_s=" << m.intruder.last_stamp_s << "\nbed_states=" << m.bed.count
          << "\nbed_off_grid=" << m.bed.off_grid << "\nbed_last_stamp_s=" << m.bed.last_stamp_s
          << '\n';
  return summary ? 0 : 1;
}

// rostest node (test/ros/recorder.test): vibrobed_recorder, started by this test as real
// processes (so that it sees their exit status) beside vibrobed_node, which runs a bounded
// ~duration and waits until the three recorders are subscribed:
//  - "ok" (the defaults): once the node has stopped, SIGINT (what roslaunch sends) -> exit 0;
//    no NAME.active left; the bag, read back with rosbag::View, holds exactly duration x rate
//    intruder states and bed states (stamped k / rate, Header.seq consecutive) and the one
//    run_info (and ~performance); its ~summary says received = written = the bag's count, 0
//    dropped, 0 lost;
//  - "tiny" (~buffer_mb smaller than any of these messages): every message received is
//    dropped, counted and reported, the bag is still closed (and empty), exit 1;
//  - "small" (~queue_size 1, stopped with SIGSTOP for 1.5 s of wall time mid-run): the burst
//    that arrives after SIGCONT overflows roscpp's one-message queue; the recorder counts the
//    lost messages from the Header.seq gaps: exactly the samples missing (by their stamps)
//    between the first and the last in the bag, which holds what was received; exit 1;
//  - a bad ~queue_size and a missing ~topics: exit 2 and one line naming the parameter.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <ros/master.h>
#include <ros/ros.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>

#include "test_util.hpp"
#include "vibrobed/BedState.h"
#include "vibrobed/IntruderState.h"
#include "vibrobed/RunInfo.h"

extern char** environ;

using vibrobed_test::wait_until;

namespace {

struct Params {
  std::string dir = "/tmp", sim_node = "/vibrobed";
  double duration_s = 20.0, intruder_rate_hz = 100.0, bed_state_rate_hz = 50.0;
};
Params g_params;

bool file_exists(const std::string& path) {
  return std::ifstream(path).good();
}

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::map<std::string, std::string> read_summary(const std::string& path) {
  std::map<std::string, std::string> out;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) {
    const auto eq = line.find('=');
    if (eq != std::string::npos) out[line.substr(0, eq)] = line.substr(eq + 1);
  }
  return out;
}

bool node_running(const std::string& name) {
  std::vector<std::string> nodes;
  if (!ros::master::getNodes(nodes)) return false;
  for (const auto& n : nodes)
    if (n == name) return true;
  return false;
}

/// vibrobed_recorder sits beside this test node in the devel space's lib/vibrobed.
std::string recorder_path() {
  char self[4096];
  const ssize_t n = readlink("/proc/self/exe", self, sizeof(self) - 1);
  if (n <= 0) return "vibrobed_recorder";
  std::string path(self, static_cast<std::size_t>(n));
  return path.substr(0, path.rfind('/') + 1) + "vibrobed_recorder";
}

/// Starts the recorder with `args`, stdout and stderr into `log`. Returns its pid (<= 0: failed).
pid_t spawn_recorder(const std::vector<std::string>& args, const std::string& log) {
  const std::string path = recorder_path();
  std::vector<char*> argv{const_cast<char*>(path.c_str())};
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, path.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  return rc == 0 ? pid : -1;
}

/// Waits for `pid` to end; its exit status, or -1 (killed after `timeout_s` or by a signal).
int wait_exit(pid_t pid, double timeout_s) {
  int status = 0;
  const bool ended = wait_until([&] { return waitpid(pid, &status, WNOHANG) == pid; }, timeout_s);
  if (!ended) {
    kill(pid, SIGKILL);
    waitpid(pid, &status, 0);
    return -1;
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::vector<std::string> recorder_args(const std::string& name, const std::string& bag,
                                       const std::string& summary) {
  const std::string& n = g_params.sim_node;
  return {"__name:=" + name, "_output:=" + bag,
          "_topics:=" + n + "/intruder/state " + n + "/bed_state " + n + "/run_info " + n +
              "/performance",
          "_summary:=" + summary};
}

std::uint64_t count(const std::map<std::string, std::string>& summary, const std::string& key) {
  const auto it = summary.find(key);
  return it == summary.end() ? ~0ull : std::stoull(it->second);
}

TEST(VibrobedRecorder, RecordsEveryMessageAndCountsEveryDrop) {
  const Params& p = g_params;
  const std::string ok_bag = p.dir + "/recorder_ok.bag", tiny_bag = p.dir + "/recorder_tiny.bag";
  const std::string ok_sum = p.dir + "/recorder_ok.txt", tiny_sum = p.dir + "/recorder_tiny.txt";
  const std::string small_bag = p.dir + "/recorder_small.bag";
  const std::string small_sum = p.dir + "/recorder_small.txt";
  for (const std::string& f : {ok_bag, tiny_bag, ok_sum, tiny_sum, small_bag, small_sum})
    std::remove(f.c_str());

  const pid_t ok = spawn_recorder(recorder_args("rec_ok", ok_bag, ok_sum), p.dir + "/rec_ok.log");
  std::vector<std::string> tiny_args = recorder_args("rec_tiny", tiny_bag, tiny_sum);
  tiny_args.push_back("_buffer_mb:=0.00001");  // 10 bytes: no message fits
  const pid_t tiny = spawn_recorder(tiny_args, p.dir + "/rec_tiny.log");
  std::vector<std::string> small_args = recorder_args("rec_small", small_bag, small_sum);
  small_args.push_back("_queue_size:=1");
  const pid_t small = spawn_recorder(small_args, p.dir + "/rec_small.log");
  ASSERT_GT(ok, 0) << recorder_path();
  ASSERT_GT(tiny, 0) << recorder_path();
  ASSERT_GT(small, 0) << recorder_path();

  // The node waits for the three recorders, runs ~duration of simulated time, and ends.
  ASSERT_TRUE(wait_until([&] { return node_running(p.sim_node); }, 20.0)) << p.sim_node;
  // A quarter into the run, "small" stops for 1.5 s of wall time (at 5 x real time, 750
  // intruder states and 375 bed states are published meanwhile).
  EXPECT_TRUE(wait_until([&] { return ros::Time::now().toSec() > 0.25 * p.duration_s; }, 30.0));
  kill(small, SIGSTOP);
  vibrobed_test::sleep_wall(1.5);
  kill(small, SIGCONT);
  EXPECT_TRUE(wait_until([&] { return !node_running(p.sim_node); }, 60.0))
      << p.sim_node << " did not end after its ~duration";
  // While recording, the bag is only NAME.active.
  EXPECT_TRUE(file_exists(ok_bag + ".active"));
  EXPECT_FALSE(file_exists(ok_bag));
  kill(ok, SIGINT);
  kill(tiny, SIGINT);
  kill(small, SIGINT);
  const int ok_rc = wait_exit(ok, 30.0), tiny_rc = wait_exit(tiny, 30.0);
  const int small_rc = wait_exit(small, 30.0);

  const auto expect_intruder =
      static_cast<std::uint64_t>(std::floor(p.duration_s * p.intruder_rate_hz + 1e-6));
  const auto expect_bed =
      static_cast<std::uint64_t>(std::floor(p.duration_s * p.bed_state_rate_hz + 1e-6));
  const std::string intruder = p.sim_node + "/intruder/state", bed = p.sim_node + "/bed_state",
                    info = p.sim_node + "/run_info", perf = p.sim_node + "/performance";

  // --- ok: everything received is in the bag, nothing dropped or lost, exit 0 ---
  EXPECT_EQ(ok_rc, 0) << read_file(p.dir + "/rec_ok.log");
  EXPECT_FALSE(file_exists(ok_bag + ".active"));
  ASSERT_TRUE(file_exists(ok_bag));
  const auto ok_summary = read_summary(ok_sum);
  EXPECT_EQ(ok_summary.count("state") ? ok_summary.at("state") : "", "closed");
  rosbag::Bag bag;
  ASSERT_NO_THROW(bag.open(ok_bag, rosbag::bagmode::Read));
  std::map<std::string, std::uint64_t> in_bag;
  std::uint64_t k_intruder = 0, k_bed = 0, off_grid = 0, seq_gaps = 0;
  std::uint32_t last_seq = 0;
  for (const rosbag::MessageInstance& m : rosbag::View(bag)) {
    ++in_bag[m.getTopic()];
    if (auto s = m.instantiate<vibrobed::IntruderState>()) {
      ++k_intruder;
      if (std::abs(s->header.stamp.toSec() - k_intruder / p.intruder_rate_hz) > 1e-6) ++off_grid;
      if (k_intruder > 1 && s->header.seq != last_seq + 1) ++seq_gaps;
      last_seq = s->header.seq;
    } else if (auto b = m.instantiate<vibrobed::BedState>()) {
      ++k_bed;
      if (std::abs(b->header.stamp.toSec() - k_bed / p.bed_state_rate_hz) > 1e-6) ++off_grid;
    }
  }
  bag.close();
  EXPECT_EQ(in_bag[intruder], expect_intruder);
  EXPECT_EQ(in_bag[bed], expect_bed);
  EXPECT_EQ(in_bag[info], 1u);
  EXPECT_EQ(off_grid, 0u) << "samples not stamped k / rate";
  EXPECT_EQ(seq_gaps, 0u) << "intruder states with a Header.seq gap";
  EXPECT_GE(in_bag[perf], 1u);  // once per wall second: not an exact count
  for (const std::string& t : {intruder, bed, info, perf}) {
    EXPECT_EQ(count(ok_summary, "received[" + t + "]"), in_bag[t]) << t;
    EXPECT_EQ(count(ok_summary, "written[" + t + "]"), in_bag[t]) << t;
    EXPECT_EQ(count(ok_summary, "dropped[" + t + "]"), 0u) << t;
    EXPECT_EQ(count(ok_summary, "lost[" + t + "]"), 0u) << t;
  }

  // --- tiny: every message dropped, each one counted and reported; exit 1 ---
  EXPECT_EQ(tiny_rc, 1) << read_file(p.dir + "/rec_tiny.log");
  EXPECT_FALSE(file_exists(tiny_bag + ".active"));
  ASSERT_TRUE(file_exists(tiny_bag));
  const auto tiny_summary = read_summary(tiny_sum);
  EXPECT_EQ(count(tiny_summary, "received[" + intruder + "]"), expect_intruder);
  EXPECT_EQ(count(tiny_summary, "dropped[" + intruder + "]"), expect_intruder);
  EXPECT_EQ(count(tiny_summary, "received[" + bed + "]"), expect_bed);
  EXPECT_EQ(count(tiny_summary, "dropped[" + bed + "]"), expect_bed);
  EXPECT_EQ(count(tiny_summary, "written"), 0u);
  EXPECT_EQ(count(tiny_summary, "lost"), 0u);
  ASSERT_NO_THROW(bag.open(tiny_bag, rosbag::bagmode::Read));
  EXPECT_EQ(rosbag::View(bag).size(), 0u);
  bag.close();
  const std::string tiny_log = read_file(p.dir + "/rec_tiny.log");
  EXPECT_NE(tiny_log.find("writer queue full"), std::string::npos) << tiny_log;
  EXPECT_NE(tiny_log.find(std::to_string(expect_intruder) + " received, 0 written, " +
                          std::to_string(expect_intruder) + " dropped"),
            std::string::npos)
      << tiny_log;

  // --- small: messages lost before the callback, counted from Header.seq; exit 1 ---
  const std::string small_log = read_file(p.dir + "/rec_small.log");
  EXPECT_EQ(small_rc, 1) << small_log;
  ASSERT_TRUE(file_exists(small_bag));
  const auto small_summary = read_summary(small_sum);
  EXPECT_GT(count(small_summary, "lost[" + intruder + "]"), 0u) << small_log;
  EXPECT_EQ(count(small_summary, "dropped"), 0u);
  // The stamps tell independently of Header.seq which samples are missing: the k-th is
  // stamped k / rate. Every sample missing between the first and the last in the bag must be
  // counted as lost (those before the first, or after the last, no later seq can reveal).
  ASSERT_NO_THROW(bag.open(small_bag, rosbag::bagmode::Read));
  for (const auto& [topic, rate] : {std::pair<std::string, double>{intruder, p.intruder_rate_hz},
                                    std::pair<std::string, double>{bed, p.bed_state_rate_hz}}) {
    std::uint64_t n = 0;
    long first_k = -1, last_k = -1;
    for (const rosbag::MessageInstance& m : rosbag::View(bag, rosbag::TopicQuery(topic))) {
      ros::Time stamp;
      if (auto s = m.instantiate<vibrobed::IntruderState>()) stamp = s->header.stamp;
      if (auto b = m.instantiate<vibrobed::BedState>()) stamp = b->header.stamp;
      last_k = std::lround(stamp.toSec() * rate);
      if (first_k < 0) first_k = last_k;
      ++n;
    }
    ASSERT_GT(n, 0u) << topic;
    EXPECT_EQ(n, count(small_summary, "written[" + topic + "]")) << topic;
    EXPECT_EQ(n, count(small_summary, "received[" + topic + "]")) << topic;
    EXPECT_EQ(count(small_summary, "lost[" + topic + "]"),
              static_cast<std::uint64_t>(last_k - first_k + 1) - n)
        << topic << ": samples " << first_k << " to " << last_k << " in the bag";
  }
  bag.close();
  EXPECT_NE(small_log.find("lost before the recorder"), std::string::npos) << small_log;
}

TEST(VibrobedRecorder, BadParametersAreRefusedInOneLine) {
  const std::string log = g_params.dir + "/rec_bad.log";
  std::vector<std::string> args = recorder_args("rec_bad", g_params.dir + "/bad.bag", "");
  args.push_back("_queue_size:=0");
  EXPECT_EQ(wait_exit(spawn_recorder(args, log), 20.0), 2);
  std::string text = read_file(log);
  EXPECT_NE(text.find("parameter ~queue_size must be an integer in [1, 10000000] messages, got 0"),
            std::string::npos)
      << text;
  EXPECT_FALSE(file_exists(g_params.dir + "/bad.bag.active"));

  EXPECT_EQ(wait_exit(spawn_recorder({"__name:=rec_no_topics", "_output:=/tmp/x.bag"}, log), 20.0),
            2);
  text = read_file(log);
  EXPECT_NE(text.find("parameter ~topics is required"), std::string::npos) << text;
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "recorder_test");
  ros::NodeHandle pnh("~");
  pnh.getParam("dir", g_params.dir);
  pnh.getParam("sim_node", g_params.sim_node);
  pnh.getParam("duration", g_params.duration_s);
  pnh.getParam("intruder_rate_hz", g_params.intruder_rate_hz);
  pnh.getParam("bed_state_rate_hz", g_params.bed_state_rate_hz);
  ros::AsyncSpinner spinner(1);
  spinner.start();
  const int result = RUN_ALL_TESTS();
  ros::shutdown();
  return result;
}

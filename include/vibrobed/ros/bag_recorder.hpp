// vibrobed_recorder: a bag recorder that never drops a message silently (docs/ros.md, "Soak").
//
// It does what `rosbag record TOPIC...` does (topic_tools::ShapeShifter subscriptions, the
// rosbag C++ API, each message stamped with ros::Time::now() when its callback runs, i.e. the
// /clock under use_sim_time; the bag is written as OUTPUT.active and renamed to OUTPUT when it
// is closed), with three differences:
//  - the subscriber queue is a parameter (~queue_size, default 100000 messages per topic;
//    rosbag record's is fixed at 100, so a recorder starved for a fraction of a second at a
//    high message rate loses messages);
//  - the callbacks only move a message into a bounded in-memory queue (~buffer_mb); a writer
//    thread writes the bag, so a slow disk never blocks the callbacks;
//  - nothing is lost silently: per topic it counts the messages received, written, dropped
//    (the writer queue was full, or a bag write failed) and lost upstream (gaps in the
//    Header.seq that roscpp numbers every message of a publication with: messages that
//    overflowed roscpp's queues before the callback), logs every loss, reports the counts in
//    the latched ~status topic and on stdout at the end, and exits 1 when any count of loss is
//    not zero.
// SIGINT and SIGTERM (roslaunch's shutdown) stop it cleanly: the messages already received are
// written, the bag is closed and renamed.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <rosbag/bag.h>
#include <topic_tools/shape_shifter.h>

namespace vibrobed {

/// The recorder's private parameters (docs/ros.md, "Soak", lists them with their ranges).
struct RecorderOptions {
  std::vector<std::string> topics;  ///< ~topics: names (a list, or one string, space-separated)
  std::string output;               ///< ~output: the bag; written as OUTPUT.active
  int queue_size = 100000;          ///< ~queue_size: roscpp subscriber queue per topic [messages]
  double buffer_mb = 256.0;         ///< ~buffer_mb: writer queue bound [MiB] (rosbag's default)
  bool tcp_nodelay = true;          ///< ~tcp_nodelay: TCP_NODELAY on the subscriptions
  double status_period_s = 1.0;     ///< ~status_period_s: wall time between ~status [s]; 0: end
  std::string summary;              ///< ~summary: file for the final counts (key=value); "" none
};

/// Reads RecorderOptions from the private namespace. Throws std::invalid_argument with one line
/// naming the bad parameter and what is allowed.
RecorderOptions read_recorder_options(const ros::NodeHandle& pnh);

/// The counts of one recorded topic.
struct TopicCounts {
  std::string topic;       ///< resolved name
  std::uint64_t received;  ///< messages that reached the callback
  std::uint64_t written;   ///< messages written into the bag
  std::uint64_t dropped;   ///< received but not written: writer queue full or a write failed
  std::uint64_t lost;      ///< never received: gaps in Header.seq (headered types only)
};

class BagRecorder {
 public:
  /// Reads the parameters, opens OUTPUT.active and subscribes (callbacks run only in run()).
  /// Throws std::exception with a one-line message on bad parameters or an unwritable bag.
  BagRecorder(const ros::NodeHandle& nh, const ros::NodeHandle& pnh);
  ~BagRecorder();
  BagRecorder(const BagRecorder&) = delete;
  BagRecorder& operator=(const BagRecorder&) = delete;

  /// Records until stop_requested() returns true or ROS shuts down; then writes what was
  /// received, closes the bag, renames it to OUTPUT, publishes and prints the counts. Returns
  /// the exit status: 0 nothing lost, 1 a message was dropped or lost or the bag failed.
  int run(const std::function<bool()>& stop_requested);

  std::vector<TopicCounts> counts() const;

  /// The counts as key=value lines (the ~status message, the ~summary file).
  std::string status_text(bool final) const;

 private:
  struct Topic {
    std::string name;
    std::atomic<std::uint64_t> received{0}, written{0}, dropped{0}, lost{0};
    // callback thread only: the last Header.seq per publisher, and whether the type has one
    std::map<std::string, std::uint32_t> last_seq;
    std::string header_md5;  // md5 of the type last checked for a leading Header
    bool has_header = false;
  };
  struct Item {
    std::size_t topic;
    ros::Time time;
    topic_tools::ShapeShifter::ConstPtr msg;
    boost::shared_ptr<ros::M_string> connection_header;
  };
  /// Grows with what ShapeShifter::write asks for (reading Header.seq).
  struct ScratchStream {
    std::vector<std::uint8_t>* buffer;
    std::uint8_t* advance(std::size_t n) {
      if (buffer->size() < n) buffer->resize(n);
      return buffer->data();
    }
  };

  void on_message(std::size_t topic,
                  const ros::MessageEvent<topic_tools::ShapeShifter const>& event);
  void check_sequence(Topic& topic, const topic_tools::ShapeShifter& msg,
                      const ros::M_string& connection_header);
  void writer_loop();
  void publish_status(bool final);
  void log_totals() const;
  bool anything_lost() const;

  ros::NodeHandle nh_, pnh_;
  RecorderOptions options_;
  std::string active_path_;
  std::size_t buffer_bytes_ = 0;
  std::vector<std::unique_ptr<Topic>> topics_;
  ros::CallbackQueue callback_queue_;  // the subscriptions' own queue, served by run()
  std::vector<ros::Subscriber> subscribers_;
  ros::Publisher status_pub_;
  std::vector<std::uint8_t> scratch_;

  rosbag::Bag bag_;  // the writer thread's only
  std::thread writer_;
  std::mutex mutex_;  // guards queue_, queued_bytes_, done_
  std::condition_variable cv_;
  std::deque<Item> queue_;
  std::size_t queued_bytes_ = 0;  // in queue_ and in the batch being written
  bool done_ = false;
  std::atomic<std::size_t> peak_bytes_{0};
  std::atomic<std::uint64_t> write_errors_{0};
  std::atomic<bool> bag_failed_{false};
  double last_drop_log_wall_s_ = -1e9;  // callback thread only
  bool closed_ = false;
  std::string close_error_;
};

}  // namespace vibrobed

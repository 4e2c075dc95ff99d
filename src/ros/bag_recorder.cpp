// vibrobed::BagRecorder: see bag_recorder.hpp and docs/ros.md ("Soak").
#include "vibrobed/ros/bag_recorder.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <utility>

#include <ros/names.h>
#include <std_msgs/String.h>
#include <boost/make_shared.hpp>

namespace vibrobed {
namespace {

constexpr int kMaxQueueSize = 10000000;     // ~queue_size upper bound [messages]
constexpr double kMaxBufferMb = 65536.0;    // ~buffer_mb upper bound [MiB]
constexpr double kMaxStatusPeriodS = 3600;  // ~status_period_s upper bound [s]
constexpr double kDropLogPeriodS = 5.0;     // repeated loss messages at most this often [s wall]
constexpr double kDrainLimitS = 5.0;        // at shutdown: serve queued callbacks this long
constexpr std::uint32_t kChunkBytes = 768 * 1024;  // rosbag record's default chunk size

template <typename... Args>
std::string format(const char* fmt, Args... args) {
  char buffer[1024];
  std::snprintf(buffer, sizeof(buffer), fmt, args...);
  return buffer;
}

double wall_now_s() {
  return ros::WallTime::now().toSec();
}

std::string show(XmlRpc::XmlRpcValue value) {
  std::ostringstream out;
  value.write(out);
  return out.str();
}

int int_param(const ros::NodeHandle& pnh, const std::string& name, int fallback, int lo, int hi,
              const char* unit) {
  XmlRpc::XmlRpcValue value;
  if (!pnh.getParam(name, value)) return fallback;
  if (value.getType() != XmlRpc::XmlRpcValue::TypeInt || static_cast<int>(value) < lo ||
      static_cast<int>(value) > hi)
    throw std::invalid_argument(format("parameter ~%s must be an integer in [%d, %d] %s, got %s",
                                       name.c_str(), lo, hi, unit, show(value).c_str()));
  return static_cast<int>(value);
}

/// A number in (lo, hi] (lo_open) or [lo, hi].
double double_param(const ros::NodeHandle& pnh, const std::string& name, double fallback, double lo,
                    bool lo_open, double hi, const char* unit) {
  XmlRpc::XmlRpcValue value;
  if (!pnh.getParam(name, value)) return fallback;
  double v = std::nan("");
  if (value.getType() == XmlRpc::XmlRpcValue::TypeDouble) v = static_cast<double>(value);
  if (value.getType() == XmlRpc::XmlRpcValue::TypeInt) v = static_cast<int>(value);
  if (!(std::isfinite(v) && (lo_open ? v > lo : v >= lo) && v <= hi))
    throw std::invalid_argument(format("parameter ~%s must be a number in %c%g, %g] %s, got %s",
                                       name.c_str(), lo_open ? '(' : '[', lo, hi, unit,
                                       show(value).c_str()));
  return v;
}

std::string string_param(const ros::NodeHandle& pnh, const std::string& name,
                         const std::string& fallback, const char* what) {
  XmlRpc::XmlRpcValue value;
  if (!pnh.getParam(name, value)) return fallback;
  if (value.getType() != XmlRpc::XmlRpcValue::TypeString)
    throw std::invalid_argument(
        format("parameter ~%s must be %s, got %s", name.c_str(), what, show(value).c_str()));
  return static_cast<std::string>(value);
}

bool bool_param(const ros::NodeHandle& pnh, const std::string& name, bool fallback) {
  XmlRpc::XmlRpcValue value;
  if (!pnh.getParam(name, value)) return fallback;
  if (value.getType() != XmlRpc::XmlRpcValue::TypeBoolean)
    throw std::invalid_argument(
        format("parameter ~%s must be true or false, got %s", name.c_str(), show(value).c_str()));
  return static_cast<bool>(value);
}

const char* const kTopicsAllowed =
    "a non-empty list of topic names, e.g. [/vibrobed/intruder/state, /vibrobed/bed_state], or "
    "one string of names separated by spaces";

std::vector<std::string> topics_param(const ros::NodeHandle& pnh) {
  XmlRpc::XmlRpcValue value;
  if (!pnh.getParam("topics", value))
    throw std::invalid_argument(std::string("parameter ~topics is required: ") + kTopicsAllowed);
  std::vector<std::string> names;
  if (value.getType() == XmlRpc::XmlRpcValue::TypeString) {
    std::string text = static_cast<std::string>(value);
    std::replace(text.begin(), text.end(), ',', ' ');
    std::istringstream words(text);
    for (std::string w; words >> w;) names.push_back(w);
  } else if (value.getType() == XmlRpc::XmlRpcValue::TypeArray) {
    for (int i = 0; i < value.size(); ++i) {
      if (value[i].getType() != XmlRpc::XmlRpcValue::TypeString)
        throw std::invalid_argument(std::string("parameter ~topics must be ") + kTopicsAllowed +
                                    ", got " + show(value));
      names.push_back(static_cast<std::string>(value[i]));
    }
  }
  if (names.empty())
    throw std::invalid_argument(std::string("parameter ~topics must be ") + kTopicsAllowed +
                                ", got " + show(value));
  for (const std::string& name : names) {
    std::string error;
    if (!ros::names::validate(name, error))
      throw std::invalid_argument("parameter ~topics: '" + name + "' is not a valid topic name (" +
                                  error + ")");
  }
  return names;
}

/// Whether the first field of a message definition is a std_msgs/Header (whose first field,
/// seq, roscpp and rospy number the messages of a publication with).
bool starts_with_header(const std::string& definition) {
  std::istringstream lines(definition);
  for (std::string line; std::getline(lines, line);) {
    line = line.substr(0, line.find('#'));
    if (line.compare(0, 3, "===") == 0) return false;  // the embedded types' definitions
    std::istringstream words(line);
    std::string type, name;
    if (!(words >> type >> name)) continue;             // blank or comment
    if (line.find('=') != std::string::npos) continue;  // a constant: not serialized
    return type == "Header" || type == "std_msgs/Header";
  }
  return false;
}

}  // namespace

RecorderOptions read_recorder_options(const ros::NodeHandle& pnh) {
  RecorderOptions o;
  o.topics = topics_param(pnh);
  o.output = string_param(pnh, "output", "", "a bag file path");
  if (o.output.empty())
    throw std::invalid_argument(
        "parameter ~output is required: the bag file path (written as PATH.active until closed)");
  o.queue_size = int_param(pnh, "queue_size", o.queue_size, 1, kMaxQueueSize, "messages");
  o.buffer_mb = double_param(pnh, "buffer_mb", o.buffer_mb, 0.0, true, kMaxBufferMb, "MiB");
  o.tcp_nodelay = bool_param(pnh, "tcp_nodelay", o.tcp_nodelay);
  o.status_period_s = double_param(pnh, "status_period_s", o.status_period_s, 0.0, false,
                                   kMaxStatusPeriodS, "s (0: only at the end)");
  o.summary = string_param(pnh, "summary", "", "a file path (or \"\" for none)");
  return o;
}

BagRecorder::BagRecorder(const ros::NodeHandle& nh, const ros::NodeHandle& pnh)
    : nh_(nh), pnh_(pnh), options_(read_recorder_options(pnh)) {
  buffer_bytes_ = static_cast<std::size_t>(options_.buffer_mb * 1024.0 * 1024.0);
  std::set<std::string> seen;
  for (const std::string& name : options_.topics) {
    auto topic = std::make_unique<Topic>();
    topic->name = nh_.resolveName(name);
    if (!seen.insert(topic->name).second)
      throw std::invalid_argument("parameter ~topics names " + topic->name +
                                  " twice: give each topic once");
    topics_.push_back(std::move(topic));
  }

  active_path_ = options_.output + ".active";
  bag_.setCompression(rosbag::compression::Uncompressed);
  bag_.setChunkThreshold(kChunkBytes);
  try {
    bag_.open(active_path_, rosbag::bagmode::Write);
  } catch (const rosbag::BagException& e) {
    throw std::runtime_error("parameter ~output: cannot write " + active_path_ + ": " + e.what());
  }

  status_pub_ = pnh_.advertise<std_msgs::String>("status", 1, /*latch=*/true);
  ros::TransportHints hints;
  if (options_.tcp_nodelay) hints = hints.tcpNoDelay();
  using Event = ros::MessageEvent<topic_tools::ShapeShifter const>;
  for (std::size_t i = 0; i < topics_.size(); ++i) {
    ros::SubscribeOptions ops;
    ops.topic = topics_[i]->name;
    ops.queue_size = static_cast<std::uint32_t>(options_.queue_size);
    ops.md5sum = ros::message_traits::md5sum<topic_tools::ShapeShifter>();
    ops.datatype = ros::message_traits::datatype<topic_tools::ShapeShifter>();
    ops.helper = boost::make_shared<ros::SubscriptionCallbackHelperT<const Event&>>(
        [this, i](const Event& event) { on_message(i, event); });
    ops.transport_hints = hints;
    ops.callback_queue = &callback_queue_;
    subscribers_.push_back(nh_.subscribe(ops));
  }
  publish_status(false);
}

BagRecorder::~BagRecorder() {
  for (auto& sub : subscribers_) sub.shutdown();
  if (writer_.joinable()) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      done_ = true;
    }
    cv_.notify_all();
    writer_.join();
  }
  if (!closed_) {
    try {
      bag_.close();
    } catch (const std::exception&) {
    }
  }
}

int BagRecorder::run(const std::function<bool()>& stop_requested) {
  // As rosbag record: no callback before the clock is valid (under use_sim_time, the first
  // /clock); until then roscpp queues the messages (~queue_size per topic).
  const double wait_start = wall_now_s();
  bool warned = false;
  while (!ros::Time::isValid() && !stop_requested() && ros::ok()) {
    ros::WallDuration(0.01).sleep();
    if (!warned && wall_now_s() - wait_start > 2.0) {
      ROS_WARN("vibrobed_recorder: /use_sim_time is true and no /clock yet: waiting for it");
      warned = true;
    }
  }
  writer_ = std::thread(&BagRecorder::writer_loop, this);
  std::string names;
  for (const auto& t : topics_) names += " " + t->name;
  ROS_INFO("vibrobed_recorder: recording to %s (closed as %s):%s", active_path_.c_str(),
           options_.output.c_str(), names.c_str());

  double next_status = wall_now_s() + options_.status_period_s;
  while (!stop_requested() && ros::ok()) {
    callback_queue_.callAvailable(ros::WallDuration(0.05));
    if (options_.status_period_s > 0.0 && wall_now_s() >= next_status) {
      publish_status(false);
      next_status = wall_now_s() + options_.status_period_s;
    }
  }

  // What roscpp has queued for the callbacks was received before the stop: record it.
  const double drain_end = wall_now_s() + kDrainLimitS;
  while (!callback_queue_.isEmpty() && wall_now_s() < drain_end) callback_queue_.callAvailable();
  for (auto& sub : subscribers_) sub.shutdown();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    done_ = true;
  }
  cv_.notify_all();
  writer_.join();

  try {
    bag_.close();
  } catch (const std::exception& e) {
    close_error_ = std::string("closing ") + active_path_ + " failed: " + e.what();
  }
  closed_ = true;
  if (close_error_.empty() && std::rename(active_path_.c_str(), options_.output.c_str()) != 0)
    close_error_ = "renaming " + active_path_ + " to " + options_.output + " failed";
  if (!close_error_.empty()) {
    ROS_ERROR("vibrobed_recorder: %s", close_error_.c_str());
    bag_failed_ = true;
  }

  publish_status(true);
  log_totals();
  bool summary_ok = true;
  if (!options_.summary.empty()) {
    std::ofstream out(options_.summary);
    out << status_text(true);
    summary_ok = static_cast<bool>(out);
    if (!summary_ok)
      ROS_ERROR("vibrobed_recorder: cannot write ~summary %s", options_.summary.c_str());
  }
  // A moment for the latched final status to reach those subscribed.
  if (status_pub_.getNumSubscribers() > 0) ros::WallDuration(0.3).sleep();
  return anything_lost() || bag_failed_ || !summary_ok ? 1 : 0;
}

void BagRecorder::on_message(std::size_t index,
                             const ros::MessageEvent<topic_tools::ShapeShifter const>& event) {
  // The receipt time on the node's clock, as rosbag record stamps (a bag refuses time 0: a
  // message received before any clock, during a stop that came first, gets the earliest time).
  ros::Time now = ros::Time::now();
  if (now < ros::TIME_MIN) now = ros::TIME_MIN;
  Topic& topic = *topics_[index];
  ++topic.received;
  const topic_tools::ShapeShifter::ConstPtr& msg = event.getConstMessage();
  const boost::shared_ptr<ros::M_string>& connection = event.getConnectionHeaderPtr();
  if (connection) check_sequence(topic, *msg, *connection);

  const std::size_t bytes = msg->size();
  bool dropped = false;
  std::size_t queued = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (bag_failed_ || queued_bytes_ + bytes > buffer_bytes_) {
      dropped = true;
      queued = queued_bytes_;
    } else {
      queue_.push_back(Item{index, now, msg, connection});
      queued_bytes_ += bytes;
      if (queued_bytes_ > peak_bytes_) peak_bytes_ = queued_bytes_;
    }
  }
  if (!dropped) {
    cv_.notify_one();
    return;
  }
  const std::uint64_t n = ++topic.dropped;
  const double wall = wall_now_s();
  if (n == 1 || wall - last_drop_log_wall_s_ >= kDropLogPeriodS) {
    last_drop_log_wall_s_ = wall;
    if (bag_failed_)
      ROS_ERROR("vibrobed_recorder: the bag failed: dropped a message of %s (%llu so far)",
                topic.name.c_str(), static_cast<unsigned long long>(n));
    else
      ROS_ERROR(
          "vibrobed_recorder: writer queue full (%zu + %zu bytes > ~buffer_mb %g MiB): dropped a "
          "message of %s (%llu of this topic so far)",
          queued, bytes, options_.buffer_mb, topic.name.c_str(),
          static_cast<unsigned long long>(n));
  }
}

void BagRecorder::check_sequence(Topic& topic, const topic_tools::ShapeShifter& msg,
                                 const ros::M_string& connection) {
  if (topic.header_md5 != msg.getMD5Sum()) {
    topic.header_md5 = msg.getMD5Sum();
    topic.has_header = starts_with_header(msg.getMessageDefinition());
  }
  if (!topic.has_header || msg.size() < 4) return;
  ScratchStream stream{&scratch_};
  msg.write(stream);
  // ROS serialization is little-endian.
  const std::uint32_t seq =
      static_cast<std::uint32_t>(scratch_[0]) | static_cast<std::uint32_t>(scratch_[1]) << 8 |
      static_cast<std::uint32_t>(scratch_[2]) << 16 | static_cast<std::uint32_t>(scratch_[3]) << 24;
  const auto caller = connection.find("callerid");
  const std::string publisher = caller == connection.end() ? "" : caller->second;
  const auto last = topic.last_seq.find(publisher);
  if (last == topic.last_seq.end()) {
    topic.last_seq.emplace(publisher, seq);
    return;
  }
  if (seq > last->second + 1) {
    const std::uint32_t gap = seq - last->second - 1;
    const std::uint64_t total = (topic.lost += gap);
    const double wall = wall_now_s();
    if (total == gap || wall - last_drop_log_wall_s_ >= kDropLogPeriodS) {
      last_drop_log_wall_s_ = wall;
      ROS_ERROR(
          "vibrobed_recorder: %u message(s) of %s from %s lost before the recorder (Header.seq "
          "%u after %u; %llu of this topic so far): a roscpp queue overflowed (~queue_size %d, "
          "or the publisher's)",
          gap, topic.name.c_str(), publisher.c_str(), seq, last->second,
          static_cast<unsigned long long>(total), options_.queue_size);
    }
  } else if (seq <= last->second) {
    ROS_INFO(
        "vibrobed_recorder: %s from %s: Header.seq %u after %u (publisher restarted or "
        "latched message resent): not counted as a loss",
        topic.name.c_str(), publisher.c_str(), seq, last->second);
  }
  last->second = seq;
}

void BagRecorder::writer_loop() {
  std::deque<Item> batch;
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait(lock, [this] { return done_ || !queue_.empty(); });
      if (queue_.empty()) return;  // done_ and everything written
      batch.swap(queue_);
    }
    std::size_t bytes = 0;
    for (const Item& item : batch) {
      bytes += item.msg->size();
      Topic& topic = *topics_[item.topic];
      if (bag_failed_) {
        ++topic.dropped;
        continue;
      }
      try {
        bag_.write(topic.name, item.time, *item.msg, item.connection_header);
        ++topic.written;
      } catch (const std::exception& e) {
        bag_failed_ = true;
        ++write_errors_;
        ++topic.dropped;
        ROS_ERROR("vibrobed_recorder: writing %s to %s failed: %s; every later message is dropped",
                  topic.name.c_str(), active_path_.c_str(), e.what());
      }
    }
    batch.clear();
    std::lock_guard<std::mutex> lock(mutex_);
    queued_bytes_ -= bytes;
  }
}

std::vector<TopicCounts> BagRecorder::counts() const {
  std::vector<TopicCounts> out;
  for (const auto& t : topics_)
    out.push_back(TopicCounts{t->name, t->received, t->written, t->dropped, t->lost});
  return out;
}

bool BagRecorder::anything_lost() const {
  for (const TopicCounts& c : counts())
    if (c.dropped > 0 || c.lost > 0) return true;
  return false;
}

std::string BagRecorder::status_text(bool final) const {
  std::ostringstream out;
  std::uint64_t received = 0, written = 0, dropped = 0, lost = 0;
  for (const TopicCounts& c : counts()) {
    received += c.received;
    written += c.written;
    dropped += c.dropped;
    lost += c.lost;
  }
  out << "state=" << (final ? (bag_failed_ ? "failed" : "closed") : "recording")
      << "\noutput=" << options_.output << "\nqueue_size=" << options_.queue_size
      << "\nbuffer_bytes=" << buffer_bytes_ << "\npeak_buffered_bytes=" << peak_bytes_
      << "\nwrite_errors=" << write_errors_ << "\nreceived=" << received << "\nwritten=" << written
      << "\ndropped=" << dropped << "\nlost=" << lost << '\n';
  for (const TopicCounts& c : counts())
    out << "received[" << c.topic << "]=" << c.received << "\nwritten[" << c.topic
        << "]=" << c.written << "\ndropped[" << c.topic << "]=" << c.dropped << "\nlost[" << c.topic
        << "]=" << c.lost << '\n';
  if (final && !close_error_.empty()) out << "error=" << close_error_ << '\n';
  return out.str();
}

void BagRecorder::publish_status(bool final) {
  if (!ros::ok()) return;  // shut down from outside (rosnode kill): no more publishing
  std_msgs::String msg;
  msg.data = status_text(final);
  status_pub_.publish(msg);
}

void BagRecorder::log_totals() const {
  std::uint64_t dropped = 0, lost = 0, written = 0;
  for (const TopicCounts& c : counts()) {
    ROS_INFO("vibrobed_recorder: %s: %llu received, %llu written, %llu dropped, %llu lost upstream",
             c.topic.c_str(), static_cast<unsigned long long>(c.received),
             static_cast<unsigned long long>(c.written), static_cast<unsigned long long>(c.dropped),
             static_cast<unsigned long long>(c.lost));
    dropped += c.dropped;
    lost += c.lost;
    written += c.written;
  }
  if (dropped == 0 && lost == 0 && !bag_failed_)
    ROS_INFO("vibrobed_recorder: closed %s: %llu messages, nothing dropped or lost",
             options_.output.c_str(), static_cast<unsigned long long>(written));
  else
    ROS_ERROR("vibrobed_recorder: %s: %llu messages written, %llu dropped, %llu lost upstream%s",
              options_.output.c_str(), static_cast<unsigned long long>(written),
              static_cast<unsigned long long>(dropped), static_cast<unsigned long long>(lost),
              bag_failed_ ? ", the bag failed" : "");
}

}  // namespace vibrobed

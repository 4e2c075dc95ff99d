#include "vibrobed/bag/bag_trajectory.hpp"

#include <fmt/core.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>

#include <algorithm>
#include <mutex>
#include <set>
#include <stdexcept>

#include "vibrobed/IntruderArray.h"
#include "vibrobed/IntruderState.h"
#include "vibrobed/RunInfo.h"
#include "vibrobed/Vibration.h"
#include "vibrobed/bag/legacy_messages.hpp"
#include "vibrobed/experiment/io_fault.hpp"
#include "vibrobed/ros/converters.hpp"

namespace fs = std::filesystem;

namespace vibrobed::bag {

namespace {

constexpr const char* kIntruderStateTopic = "/vibrobed/intruder/state";
constexpr const char* kIntrudersTopic = "/vibrobed/intruders";
constexpr const char* kVibrationTopic = "/vibrobed/vibration";

// The node's ~vibration message of a recorded state (stamped with its simulated time): the
// converters' one conversion, as for the intruder states.
vibrobed::Vibration to_vibration_message(const experiment::VibrationRecord& r) {
  return to_message(r.state, to_ros_time(r.t_s));
}

experiment::VibrationRecord from_vibration_message(const vibrobed::Vibration& m) {
  experiment::VibrationRecord r;
  r.t_s = m.header.stamp.toSec();
  r.state = from_message(m);
  return r;
}

// An IntruderState of a bag written before intruder ids: the single intruder, id 0.
IntruderSample from_v1(const IntruderStateV1& m) {
  IntruderState s;
  s.header = m.header;
  s.present = m.present;
  s.trial = m.trial;
  s.id = m.present ? 0 : -1;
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
  return from_message(s);
}

// rosbag refuses record times below ros::TIME_MIN (1 ns); the header keeps the exact stamp.
ros::Time record_time(const ros::Time& stamp) {
  return stamp < ros::TIME_MIN ? ros::TIME_MIN : stamp;
}

// rosbag loads its encryptor plugin through class_loader on every open, which is not
// thread-safe: bags are opened and closed one at a time, the whole life of a Bag under it.
std::mutex& bag_mutex() {
  static std::mutex m;
  return m;
}

class BagWriter : public experiment::TrajectoryWriter {
 public:
  void write(const fs::path& path, const experiment::TrialRecord& trial) override {
    const fs::path tmp = path.string() + ".tmp";
    {
      std::lock_guard<std::mutex> lock(bag_mutex());
      // ~Bag() calls close(), which flushes and throws BagIOException on a full disk; from a
      // destructor that terminates the process (SIGABRT). So the Bag is closed explicitly here,
      // and when even a second close fails its object is leaked (one per failed trial) rather
      // than destroyed.
      auto bag = std::make_unique<rosbag::Bag>();
      try {
        bag->open(tmp.string(), rosbag::bagmode::Write);
        const ros::Time t_ins = to_ros_time(trial.inserted_at_s);
        bag->write("/vibrobed/run_info", t_ins,
                   make_run_info(trial.scene_file, trial.scene_yaml, trial.seed, t_ins));
        // ~vibration first at each instant: its state applies from its stamp on.
        for (const experiment::VibrationRecord& v : trial.vibration) {
          const vibrobed::Vibration msg = to_vibration_message(v);
          bag->write(kVibrationTopic, record_time(msg.header.stamp), msg);
        }
        for (const IntruderSample& s : trial.samples) {
          const IntruderState msg = to_message(s);
          bag->write(kIntruderStateTopic, record_time(msg.header.stamp), msg);
        }
        for (const experiment::IntruderFrame& f : experiment::trial_frames(trial)) {
          vibrobed::IntruderArray msg;
          msg.header.stamp = to_ros_time(f.t_s);
          msg.header.frame_id = kBedFrame;
          for (const IntruderSample& s : f.intruders) msg.intruders.push_back(to_message(s));
          bag->write(kIntrudersTopic, record_time(msg.header.stamp), msg);
        }
        bag->close();
        experiment::fsync_file(tmp);
      } catch (const std::exception& e) {
        bool closed = false;
        try {
          bag->close();
          closed = true;
        } catch (const std::exception&) {
        }
        if (!closed) (void)bag.release();
        std::error_code ec;
        fs::remove(tmp, ec);
        // rosbag's messages ("Error seeking") do not say why; the usual reason is a full disk.
        const fs::space_info room = fs::space(tmp.parent_path(), ec);
        const std::string why =
            !ec && room.available < (1u << 16)
                ? fmt::format(" (no space left on device: {} bytes free)", room.available)
                : std::string();
        throw experiment::IoFault(
            fmt::format("cannot write '{}': {}{}", tmp.string(), e.what(), why));
      }
    }
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (ec) {
      std::error_code ec2;
      fs::remove(tmp, ec2);
      throw experiment::IoFault(
          fmt::format("cannot rename '{}' to '{}': {}", tmp.string(), path.string(), ec.message()));
    }
  }
};

class BagReader : public experiment::TrajectoryReader {
 public:
  experiment::TrajectoryFile read(const fs::path& path) override {
    experiment::TrajectoryFile out;
    try {
      rosbag::Bag bag;
      bag.open(path.string(), rosbag::bagmode::Read);
      {
        rosbag::View run_info(bag, rosbag::TypeQuery("vibrobed/RunInfo"));
        for (const rosbag::MessageInstance& m : run_info) {
          if (auto ri = m.instantiate<vibrobed::RunInfo>()) {
            out.has_scene = true;
            out.scene_yaml = ri->scene_yaml;
            break;
          }
        }
      }
      {
        rosbag::View vibration(bag, rosbag::TypeQuery("vibrobed/Vibration"));
        for (const rosbag::MessageInstance& m : vibration)
          if (const auto v = m.instantiate<vibrobed::Vibration>())
            out.vibration.push_back(from_vibration_message(*v));
        std::stable_sort(out.vibration.begin(), out.vibration.end(),
                         [](const auto& a, const auto& b) { return a.t_s < b.t_s; });
      }
      // Every intruder from ~intruders when the bag has it (its first intruder is also on
      // ~intruder/state: not read twice), else the single intruder of older bags.
      rosbag::View arrays(bag, rosbag::TypeQuery("vibrobed/IntruderArray"));
      if (arrays.size() > 0) {
        for (const rosbag::MessageInstance& m : arrays) {
          const auto a = m.instantiate<vibrobed::IntruderArray>();
          if (!a) continue;
          if (a->intruders.empty()) {
            IntruderSample none;
            none.t_s = a->header.stamp.toSec();
            out.samples.push_back(none);
          }
          for (const IntruderState& s : a->intruders) out.samples.push_back(from_message(s));
        }
        bag.close();
        return out;
      }
      rosbag::View view(bag, rosbag::TypeQuery("vibrobed/IntruderState"));
      if (view.size() == 0) {
        rosbag::View all(bag);
        std::set<std::string> topics;
        for (const rosbag::ConnectionInfo* c : all.getConnections())
          topics.insert(c->topic + " (" + c->datatype + ")");
        std::string list;
        for (const std::string& t : topics) list += (list.empty() ? "" : ", ") + t;
        throw std::runtime_error(fmt::format(
            "{}: no vibrobed/IntruderState messages and no vibrobed/IntruderArray (topics: {})",
            path.string(), list.empty() ? "none" : list));
      }
      // This version's IntruderState, or the one before intruder ids (bags of earlier
      // versions); any other definition is refused rather than read as "never present".
      const std::string md5 = ros::message_traits::MD5Sum<vibrobed::IntruderState>::value();
      for (const rosbag::ConnectionInfo* c : view.getConnections())
        if (c->md5sum != md5 && c->md5sum != kIntruderStateV1Md5)
          throw std::runtime_error(fmt::format(
              "{}: {} ({}) has md5sum {}: neither this version's vibrobed/IntruderState ({}) nor "
              "the one before intruder ids ({})",
              path.string(), c->topic, c->datatype, c->md5sum, md5, kIntruderStateV1Md5));
      for (const rosbag::MessageInstance& m : view) {
        if (m.getMD5Sum() == kIntruderStateV1Md5) {
          if (const auto v1 = m.instantiate<IntruderStateV1>()) out.samples.push_back(from_v1(*v1));
        } else if (const auto s = m.instantiate<vibrobed::IntruderState>()) {
          out.samples.push_back(from_message(*s));
        }
      }
      bag.close();
    } catch (const rosbag::BagException& e) {
      throw std::runtime_error(fmt::format("{}: cannot read bag: {}", path.string(), e.what()));
    }
    return out;
  }
};

}  // namespace

experiment::StorageBackend bag_backend() {
  experiment::StorageBackend b;
  b.name = "bag";
  b.extension = ".bag";
  b.description = "rosbag, the node's topics and types";
  b.make_writer = [] { return std::make_unique<BagWriter>(); };
  b.make_reader = [] { return std::make_unique<BagReader>(); };
  return b;
}

void register_bag_backend() {
  ros::Time::init();
  experiment::register_backend(bag_backend());
}

}  // namespace vibrobed::bag

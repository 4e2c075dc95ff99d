// vibrobed/IntruderState as it was before intruder ids (msg/IntruderState.msg before commit
// cf7650e: no `id` field, MD5 44e79536b1e95e8f72011384b97bf0f1). Bags written by earlier
// versions carry it; the bag backend reads them with this type (an intruder without an id is
// id 0). ROS build only (ROS headers).
#pragma once

#include <ros/message_traits.h>
#include <ros/serialization.h>
#include <std_msgs/Header.h>

#include <cstdint>

namespace vibrobed::bag {

struct IntruderStateV1 {
  std_msgs::Header header;
  std::uint8_t present = 0;
  std::uint32_t trial = 0;
  double x_m = 0.0, x_unwrapped_m = 0.0, y_m = 0.0, vx_mps = 0.0, vy_mps = 0.0, theta_rad = 0.0,
         omega_radps = 0.0, diameter_ratio = 0.0, mass_ratio = 0.0, bottom_height_m = 0.0,
         inserted_at_s = 0.0;
};

constexpr const char* kIntruderStateV1Md5 = "44e79536b1e95e8f72011384b97bf0f1";

}  // namespace vibrobed::bag

namespace ros {
namespace message_traits {
template <>
struct MD5Sum<vibrobed::bag::IntruderStateV1> {
  static const char* value() { return vibrobed::bag::kIntruderStateV1Md5; }
  static const char* value(const vibrobed::bag::IntruderStateV1&) { return value(); }
};
template <>
struct DataType<vibrobed::bag::IntruderStateV1> {
  static const char* value() { return "vibrobed/IntruderState"; }
  static const char* value(const vibrobed::bag::IntruderStateV1&) { return value(); }
};
template <>
struct Definition<vibrobed::bag::IntruderStateV1> {
  static const char* value() {
    return "# State of the intruder disk, sampled at a fixed simulation-time rate.\n"
           "# Frame: \"bed\" (x along the floor, y up, origin at the left wall / periodic seam and "
           "the mean floor height).\n"
           "Header header\n"
           "bool present             # false before the intruder is inserted (all other fields "
           "then zero)\n"
           "uint32 trial             # trial index (batch runs); 0 for the node\n"
           "float64 x_m              # horizontal position, wrapped into [0, W) [m]\n"
           "float64 x_unwrapped_m    # horizontal position, periodic images unwrapped [m]\n"
           "float64 y_m              # centre height above the mean floor [m]\n"
           "float64 vx_mps           # [m/s]\n"
           "float64 vy_mps           # [m/s]\n"
           "float64 theta_rad        # rotation angle [rad]\n"
           "float64 omega_radps      # angular velocity [rad/s]\n"
           "float64 diameter_ratio   # d_I / d0 [-]\n"
           "float64 mass_ratio       # m_I / m0 [-]\n"
           "float64 bottom_height_m  # y - d_I/2: bottom of the intruder above the mean floor [m]\n"
           "float64 inserted_at_s    # simulation time at which the intruder was inserted [s]\n"
           "\n"
           "================================================================================\n"
           "MSG: std_msgs/Header\n"
           "# Standard metadata for higher-level stamped data types.\n"
           "# This is generally used to communicate timestamped data \n"
           "# in a particular coordinate frame.\n"
           "# \n"
           "# sequence ID: consecutively increasing ID \n"
           "uint32 seq\n"
           "#Two-integer timestamp that is expressed as:\n"
           "# * stamp.sec: seconds (stamp_secs) since epoch (in Python the variable is called "
           "'secs')\n"
           "# * stamp.nsec: nanoseconds since stamp_secs (in Python the variable is called "
           "'nsecs')\n"
           "# time-handling sugar is provided by the client library\n"
           "time stamp\n"
           "#Frame this data is associated with\n"
           "string frame_id\n";
  }
  static const char* value(const vibrobed::bag::IntruderStateV1&) { return value(); }
};
template <>
struct HasHeader<vibrobed::bag::IntruderStateV1> : TrueType {};
}  // namespace message_traits

namespace serialization {
template <>
struct Serializer<vibrobed::bag::IntruderStateV1> {
  template <typename Stream, typename T>
  inline static void allInOne(Stream& stream, T m) {
    stream.next(m.header);
    stream.next(m.present);
    stream.next(m.trial);
    stream.next(m.x_m);
    stream.next(m.x_unwrapped_m);
    stream.next(m.y_m);
    stream.next(m.vx_mps);
    stream.next(m.vy_mps);
    stream.next(m.theta_rad);
    stream.next(m.omega_radps);
    stream.next(m.diameter_ratio);
    stream.next(m.mass_ratio);
    stream.next(m.bottom_height_m);
    stream.next(m.inserted_at_s);
  }
  ROS_DECLARE_ALLINONE_SERIALIZER
};
}  // namespace serialization
}  // namespace ros

// The ROS node around the engine: a thin shell in the manner of gazebo_ros / stage_ros.
//
// One simulation thread owns the Engine. It advances it in short slices of simulated time
// (to the next /clock tick or output sample), paced against the wall clock by
// ~real_time_factor, and publishes /clock, ~intruder/state, ~intruder/pose, ~intruders, the
// intruders' TF frames and ~bed_state at exact multiples of their simulated-time periods,
// ~vibration when the engine applies a change, ~markers at a wall-clock display rate (only
// while subscribed) and ~performance once per wall second. Service, action and
// dynamic_reconfigure callbacks never touch the engine: they queue a request (mutex) and wait
// for the simulation thread to apply it between two slices and answer. See docs/ros.md.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <future>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "vibrobed/RunProtocolAction.h"
#include "vibrobed/VibrationStep.h"

#include <actionlib/server/simple_action_server.h>
#include <dynamic_reconfigure/server.h>
#include <ros/ros.h>
#include <std_srvs/Empty.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_broadcaster.h>
#include <boost/thread/recursive_mutex.hpp>

#include "vibrobed/BedState.h"
#include "vibrobed/InsertIntruder.h"
#include "vibrobed/RemoveIntruder.h"
#include "vibrobed/SetVibration.h"
#include "vibrobed/VibrationConfig.h"
#include "vibrobed/core/engine.hpp"
#include "vibrobed/core/scene.hpp"
#include "vibrobed/ros/converters.hpp"

namespace vibrobed {

/// The node's private parameters (see docs/ros.md for each one).
struct NodeOptions {
  std::string scene_file;             ///< ~scene: YAML scene; empty: built-in main experiment
  std::string overrides;              ///< ~overrides: "key=value; key=value" on the scene
  std::string preset;                 ///< ~preset: accuracy preset (docs/tradeoff.md), "" none
  long seed = -1;                     ///< ~seed: >= 0 replaces the scene's seed
  double real_time_factor = 1.0;      ///< ~real_time_factor: <= 0 as fast as possible
  bool paused = false;                ///< ~paused: start paused
  double duration_s = 0.0;            ///< ~duration: sim seconds, <= 0 forever
  double marker_rate_hz = 30.0;       ///< ~marker_rate_hz: wall-clock display rate
  double clock_rate_hz = 1000.0;      ///< ~clock_rate_hz: /clock ticks per simulated second
  double intruder_rate_hz = -1.0;     ///< ~intruder_rate_hz: <= 0: the scene's value
  double bed_state_rate_hz = -1.0;    ///< ~bed_state_rate_hz: <= 0: the scene's value
  bool replay = false;                ///< ~replay: no engine, markers from ~bed_state
  bool wait_for_subscribers = false;  ///< ~wait_for_subscribers: hold t = 0 until recorded
  double wait_for_subscribers_timeout_s = 15.0;
  int wait_for_subscribers_count = 1;  ///< ~wait_for_subscribers_count: per topic, >= 1
  double shutdown_delay_s = 1.0;       ///< wall time between the last sample and the shutdown
};

/// Reads NodeOptions from the private namespace. Throws std::invalid_argument naming the bad
/// parameter.
NodeOptions read_options(const ros::NodeHandle& pnh);

/// Loads ~scene (or the built-in defaults), applies ~overrides and ~seed, and validates it.
/// Throws SceneError with a one-line message.
Scene load_node_scene(const NodeOptions& options);

/// Answer of a queued request.
struct RequestReply {
  bool success = false;
  std::string message;
  double applies_from_s = 0.0;   ///< on the node's clock (vibration changes)
  VibrationChange vibration;     ///< effective values (vibration changes)
  int id = -1;                   ///< the intruder's id (intruder requests)
  VibrationState state;          ///< the container after the request (protocol requests)
  double clock_s = 0.0;          ///< the node's clock when the request was applied
  std::uint64_t generation = 0;  ///< protocol requests: the protocol's generation (see below)
};

class BedNode {
 public:
  /// Reads the parameters, loads the scene and builds the engine (not started yet).
  /// Throws SceneError or std::exception with a one-line message on bad input.
  BedNode(const ros::NodeHandle& nh, const ros::NodeHandle& pnh);
  ~BedNode();
  BedNode(const BedNode&) = delete;
  BedNode& operator=(const BedNode&) = delete;

  /// Starts the simulation thread (or, in replay mode, the marker timer).
  void start();

  /// The single code path of every vibration change (~set_vibration and dynamic_reconfigure):
  /// validates, queues, waits for the simulation thread, returns the effective values.
  /// frequency_hz = 0 keeps f; gamma = amplitude_m = 0 keeps A; negative or non-finite
  /// values, or both gamma and amplitude_m > 0, are refused and change nothing.
  /// horizontal_amplitude_m < 0 and horizontal_frequency_hz <= 0 keep the horizontal
  /// shaking (Engine::request_horizontal); both parts are checked before either is applied.
  RequestReply set_vibration(double frequency_hz, double gamma, double amplitude_m,
                             double horizontal_amplitude_m = -1.0,
                             double horizontal_frequency_hz = 0.0);
  RequestReply set_real_time_factor(double factor);

 private:
  enum class RequestKind {
    Pause,
    Unpause,
    Reset,
    Vibration,
    VibrationExact,  // f and Gamma both given (dynamic_reconfigure; Gamma 0 allowed)
    Intruder,
    RemoveIntruder,
    StartProtocol,
    StopProtocol,
    RealTimeFactor
  };
  struct Request {
    RequestKind kind;
    double a = 0.0, b = 0.0, c = 0.0, d = -1.0, e = 0.0;
    IntruderSpec spec;                // Intruder
    int id = -1;                      // RemoveIntruder
    std::vector<ProtocolStep> steps;  // StartProtocol
    std::uint64_t generation = 0;     // StopProtocol: stop only this protocol
    std::promise<RequestReply> reply;
  };
  using ProtocolServer = actionlib::SimpleActionServer<RunProtocolAction>;
  /// What the simulation thread last saw of the container (for the action's feedback).
  struct VibrationStatus {
    VibrationState state;
    double clock_s = 0.0;
    bool collapsed = false;
    std::uint64_t generation = 0;  // +1 at every start_protocol and reset
  };

  // --- callbacks (ROS spinner threads) ---
  bool on_pause(std_srvs::Empty::Request&, std_srvs::Empty::Response&);
  bool on_unpause(std_srvs::Empty::Request&, std_srvs::Empty::Response&);
  bool on_reset(std_srvs::Empty::Request&, std_srvs::Empty::Response&);
  bool on_insert_intruder(InsertIntruder::Request& req, InsertIntruder::Response& res);
  bool on_remove_intruder(RemoveIntruder::Request& req, RemoveIntruder::Response& res);
  bool on_set_vibration(SetVibration::Request& req, SetVibration::Response& res);
  void on_run_protocol(const RunProtocolGoalConstPtr& goal);
  void on_reconfigure(VibrationConfig& config, std::uint32_t level);
  void on_replay_bed_state(const BedState::ConstPtr& msg);
  void on_replay_timer(const ros::WallTimerEvent&);
  RequestReply submit(RequestKind kind, double a = 0.0, double b = 0.0, double c = 0.0);
  RequestReply submit(std::unique_ptr<Request> request);
  VibrationStatus vibration_status();
  void push_config_to_reconfigure(const VibrationChange& change);

  // --- simulation thread ---
  void run();
  void wait_for_subscribers();
  void process_requests();
  RequestReply apply(Request& request);
  void reset_engine();
  void advance_slice();
  void publish_due_samples();
  void publish_clock();
  void publish_intruders();
  void maybe_publish_vibration(bool force);
  void update_status();
  std::vector<std::int32_t> intruder_indices() const;
  void maybe_publish_markers(double wall_now);
  void maybe_publish_performance(double wall_now);
  void anchor_pacing();
  void finish();
  double sim_clock() const { return clock_offset_s_ + engine_->time(); }
  static double wall_now_s();

  ros::NodeHandle nh_, pnh_;
  NodeOptions options_;
  Scene scene_;
  std::unique_ptr<Engine> engine_;

  ros::Publisher clock_pub_, markers_pub_, intruder_state_pub_, intruder_pose_pub_, intruders_pub_,
      bed_state_pub_, performance_pub_, run_info_pub_, vibration_pub_;
  ros::ServiceServer pause_srv_, unpause_srv_, reset_srv_, insert_srv_, remove_srv_, vibration_srv_;
  std::unique_ptr<tf2_ros::TransformBroadcaster> tf_broadcaster_;
  std::unique_ptr<tf2_ros::StaticTransformBroadcaster> static_tf_broadcaster_;
  std::unique_ptr<ProtocolServer> protocol_server_;
  ros::Subscriber replay_sub_;
  ros::WallTimer replay_timer_;
  boost::recursive_mutex reconfigure_mutex_;
  std::unique_ptr<dynamic_reconfigure::Server<VibrationConfig>> reconfigure_;
  VibrationConfig reconfigure_config_;  // last config the node reported (guarded by the mutex)
  bool reconfigure_ready_ = false;

  // Request queue (guarded by queue_mutex_).
  std::mutex queue_mutex_;
  std::condition_variable queue_cv_;
  std::deque<std::unique_ptr<Request>> queue_;
  bool stop_ = false;

  std::thread thread_;

  // Simulation-thread state.
  double clock_offset_s_ = 0.0;  // node clock = offset + engine time (monotonic over resets)
  double last_clock_s_ = 0.0;    // last /clock value published
  std::uint64_t clock_ticks_ = 0, intruder_samples_ = 0, bed_samples_ = 0;  // since reset
  double intruder_rate_hz_ = 100.0, bed_state_rate_hz_ = 30.0;
  double real_time_factor_ = 1.0;
  bool paused_ = false;
  bool collapsed_ = false;
  bool finished_ = false;
  bool run_info_sent_ = false;
  double wall_anchor_s_ = 0.0, sim_anchor_s_ = 0.0;
  double next_marker_wall_s_ = 0.0, next_perf_wall_s_ = 0.0, next_paused_clock_wall_s_ = 0.0;
  PerformanceSample perf_before_;
  bool window_disturbed_ = false;  // paused, reset or new target within the ~performance window
  bool warned_slow_ = false;
  BedState last_bed_;                                // for markers while paused after a collapse
  std::vector<std::int32_t> last_intruder_indices_;  // of last_bed_, in id order
  std::size_t intruder_slots_ = 1;                   // most intruders drawn (marker deletes)
  bool have_last_bed_ = false;
  std::uint64_t vibration_changes_seen_ = 0;  // engine's vibration().changes last published
  bool vibration_sent_ = false;
  std::uint64_t protocol_generation_ = 0;

  // For the action's feedback (guarded by status_mutex_).
  std::mutex status_mutex_;
  VibrationStatus status_;

  // Replay mode (guarded by replay_mutex_).
  std::mutex replay_mutex_;
  BedState::ConstPtr replay_bed_;
};

}  // namespace vibrobed

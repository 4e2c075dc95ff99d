// vibrobed_manipulation_controller: a closed-loop example on top of vibrobed_node
// (docs/manipulation_controller.md).
//
// Task: bring intruder A (~a_id) to a target x (~target_x_d0, bed frame, in d0) and keep it
// there, while intruder B (~b_id) stays free. Mechanism: mobility switching. The bed runs the
// "free" vibration setting while A is away from the target and the "hold" setting once A's
// (filtered) minimum-image distance to the target is within ~tolerance_d0; it leaves the hold
// only when A is farther than ~release_d0 (hysteresis). ~mode open is the open-loop baseline:
// one fixed protocol through the bed's ~run_protocol action, free until ~open_switch_s, then
// hold, without looking at A.
//
// The node uses only the bed node's public interface: the latched ~run_info (box width, d0,
// periodicity, the scene's intruders, the intruder rate, the seed), ~intruders, the latched
// ~vibration, ~set_vibration and ~run_protocol. It does not link the engine. It ends by
// itself at sim time ~duration, writes a YAML result file (one key a line, tmp + rename) and
// logs a one-line summary.
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <actionlib/client/simple_action_client.h>
#include <ros/ros.h>

#include "vibrobed/IntruderArray.h"
#include "vibrobed/RunProtocolAction.h"
#include "vibrobed/Vibration.h"

namespace vibrobed {

// ---------------------------------------------------------------------------------------------
// Pure helpers (no ROS calls), unit-testable.

/// What the controller needs of the bed's scene, read from ~run_info's scene_yaml.
struct SceneGeometry {
  double width_m = 0.0;               ///< container.width_d0 * granule.diameter_m
  double d0_m = 0.0;                  ///< granule.diameter_m
  bool periodic = true;               ///< container.periodic_x
  double intruder_rate_hz = 0.0;      ///< output.intruder_rate_hz (the bed's ~intruders rate)
  std::vector<double> insert_time_s;  ///< the scene's intruders (ids 0, 1, ...)
};

/// Parses the effective scene YAML of ~run_info. Throws std::invalid_argument naming the key
/// that is missing or bad.
SceneGeometry parse_scene_geometry(const std::string& scene_yaml);

/// Signed x distance from `to` to `from` [same unit as width]: from - to, taken to the
/// nearest periodic image (in [-width/2, width/2)) when periodic.
double minimum_image(double from, double to, double width, bool periodic);

/// The switching rule: free -> hold once the distance has been <= tolerance for
/// enter_debounce_s of sim time (0: at the first such sample); hold -> free once it has been
/// > release for leave_debounce_s. update() returns the mode wanted after the sample.
class MobilitySwitch {
 public:
  enum class Mode { Free, Hold };
  MobilitySwitch(double tolerance, double release, double enter_debounce_s, double leave_debounce_s)
      : tolerance_(tolerance),
        release_(release),
        enter_debounce_s_(enter_debounce_s),
        leave_debounce_s_(leave_debounce_s) {}
  Mode update(double t_s, double distance);
  Mode mode() const { return mode_; }
  int switches() const { return switches_; }

 private:
  double tolerance_, release_, enter_debounce_s_, leave_debounce_s_;
  Mode mode_ = Mode::Free;
  std::optional<double> since_;  ///< start of the current run of samples asking for a switch
  int switches_ = 0;
};

/// Mean of the last window_s of samples (t, x) [sim s, m]; x unwrapped.
class WindowMean {
 public:
  explicit WindowMean(double window_s) : window_s_(window_s) {}
  double add(double t_s, double x);  ///< adds a sample, returns the mean over the window
  void clear() { samples_.clear(); }

 private:
  double window_s_;
  std::deque<std::pair<double, double>> samples_;
  double sum_ = 0.0;
};

/// Writes `lines` (already "key: value") to path atomically: path.tmp.PID, flush, rename.
/// Throws std::runtime_error naming the file on failure (the tmp file is removed).
void write_file_atomically(const std::string& path, const std::vector<std::string>& lines);

// ---------------------------------------------------------------------------------------------

/// The controller's private parameters (docs/manipulation_controller.md).
struct ControllerOptions {
  std::string mode = "closed";      ///< ~mode: closed | open
  std::string bed = "/vibrobed";    ///< ~bed: namespace of the bed node's topics
  int a_id = 0;                     ///< ~a_id: the intruder to place
  int b_id = 1;                     ///< ~b_id: the intruder that should stay free
  double target_x_d0 = 45.0;        ///< ~target_x_d0: target x, bed frame [d0]
  double tolerance_d0 = 7.5;        ///< ~tolerance_d0: hold radius [d0] (lambda/4)
  double release_d0 = 10.0;         ///< ~release_d0: leave the hold beyond this [d0]
  double free_frequency_hz = 10.0;  ///< ~free_frequency_hz
  double free_gamma = 3.6;          ///< ~free_gamma
  double hold_frequency_hz = 80.0;  ///< ~hold_frequency_hz
  double hold_gamma = 5.0;          ///< ~hold_gamma
  double filter_s = 0.05;           ///< ~filter_s: moving mean of A's x [sim s]
  double enter_debounce_s = 0.0;    ///< ~enter_debounce_s: within tolerance this long [sim s]
  double leave_debounce_s = 0.2;    ///< ~leave_debounce_s: beyond release this long [sim s]
  double duration_s = 60.0;         ///< ~duration: the controller ends here [sim s]
  double eval_s = 10.0;             ///< ~eval_s: evaluation window, the last eval_s [sim s]
  double open_switch_s = 30.0;      ///< ~open_switch_s: open mode's free -> hold [sim s]
  std::string result_file;          ///< ~result_file: YAML result; empty: none
  double connect_timeout_s = 60.0;  ///< ~connect_timeout: wall s to wait for the bed
};

/// Reads and checks the parameters that need no bed. Throws std::invalid_argument with one
/// line naming the parameter and the allowed range.
ControllerOptions read_controller_options(const ros::NodeHandle& pnh);

class ManipulationController {
 public:
  /// Reads and checks the parameters (throws std::invalid_argument).
  ManipulationController(const ros::NodeHandle& nh, const ros::NodeHandle& pnh);

  /// Connects to the bed (waits for ~run_info, the services and the action), checks the
  /// parameters that depend on the scene, has the bed check both vibration settings, and
  /// subscribes. Throws std::runtime_error / std::invalid_argument with one line.
  void start();

  /// 0 after a normal end; set before ros::shutdown().
  int exit_code() const { return exit_code_; }

 private:
  using ProtocolClient = actionlib::SimpleActionClient<RunProtocolAction>;
  enum class Setting { Unknown, Free, Hold, Other };

  void on_intruders(const IntruderArray::ConstPtr& msg);
  void on_vibration(const Vibration::ConstPtr& msg);
  void validate_closed();
  void validate_open();
  bool command(MobilitySwitch::Mode mode, std::string* message);
  Setting classify(double frequency_hz, double gamma) const;
  void finish(double t_end);

  ros::NodeHandle nh_, pnh_;
  ControllerOptions o_;
  SceneGeometry geometry_;
  std::uint64_t seed_ = 0;
  double target_m_ = 0.0;
  ros::ServiceClient set_vibration_;
  std::unique_ptr<ProtocolClient> protocol_;
  ros::Subscriber intruders_sub_, vibration_sub_;
  std::unique_ptr<MobilitySwitch> switch_;
  WindowMean filter_{0.1};
  ros::WallTime wall_start_;
  bool finished_ = false;
  int exit_code_ = 0;

  // What the bed applies (~vibration) and what the controller asked for.
  Setting applied_ = Setting::Unknown;
  std::uint64_t applied_changes_ = 0;
  int applied_switches_ = 0;  ///< free <-> hold transitions seen on ~vibration after setup
  Setting last_classified_ = Setting::Unknown;
  int commands_ = 0;  ///< set_vibration calls (closed) / protocol steps (open) sent
  int refused_ = 0;   ///< set_vibration calls refused during the run

  // Statistics, from A's and B's samples.
  std::uint64_t samples_ = 0, eval_samples_ = 0, eval_in_ = 0, total_in_ = 0;
  std::uint64_t a_samples_ = 0, b_samples_ = 0;
  double first_reach_s_ = -1.0;
  double last_t_ = -1.0;
  std::optional<double> a_final_distance_m_, a_final_x_m_;
  std::optional<double> b_first_x_, b_last_x_;
  std::uint64_t hold_samples_ = 0;
  // Displacements during the hold setting, per contiguous hold stretch.
  struct HoldTrack {
    bool active = false;
    double x_start = 0.0, x_prev = 0.0;
    double net = 0.0, sum_sq = 0.0;
    std::uint64_t n = 0;
  } a_hold_, b_hold_;
  void track_hold(HoldTrack& h, bool in_hold, std::optional<double> x);
};

}  // namespace vibrobed

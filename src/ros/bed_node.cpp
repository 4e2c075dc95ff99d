// vibrobed::BedNode: the engine in real time for ROS users. See bed_node.hpp and docs/ros.md.
#include "vibrobed/ros/bed_node.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

#include <geometry_msgs/PoseStamped.h>
#include <rosgraph_msgs/Clock.h>
#include <visualization_msgs/MarkerArray.h>

#include "vibrobed/core/limits.hpp"
#include "vibrobed/io/presets.hpp"
#include "vibrobed/io/scene_loader.hpp"

namespace vibrobed {
namespace {

constexpr double kEps = 1e-12;               // tolerance when comparing sample times [s]
constexpr double kMaxLagS = 0.25;            // wall lag beyond which pacing gives up catching up
constexpr double kPausedClockPeriodS = 0.1;  // /clock republished at 10 Hz wall while paused
constexpr double kRequestTimeoutS = 10.0;    // a service waits this long for the sim thread
constexpr double kSleepQuantumS = 0.004;     // pacing sleeps only when this far ahead [s wall]
// /clock before the first tick (a paused start): the start time 0 is sent as 1 ns, because ROS
// reads a zero time as "no time yet" (ros::Time::isValid) and /clock is never 0.
constexpr double kStartClockS = 1e-9;
constexpr double kFeedbackPeriodS = 0.05;  // ~run_protocol feedback and checks, 20 Hz wall

template <typename... Args>
std::string format(const char* fmt, Args... args) {
  char buffer[768];
  std::snprintf(buffer, sizeof(buffer), fmt, args...);
  return buffer;
}

std::string trim(const std::string& s) {
  const auto begin = s.find_first_not_of(" \t\n");
  if (begin == std::string::npos) return "";
  const auto end = s.find_last_not_of(" \t\n");
  return s.substr(begin, end - begin + 1);
}

/// The package's config/main_experiment.yaml, found through ROS_PACKAGE_PATH (set by
/// devel/setup.bash or an installed workspace); empty when not found.
std::string find_default_scene() {
  const char* env = std::getenv("ROS_PACKAGE_PATH");
  if (!env) return "";
  std::stringstream paths(env);
  std::string dir;
  while (std::getline(paths, dir, ':')) {
    if (dir.empty()) continue;
    for (const std::string& root : {dir, dir + "/vibrobed"}) {
      std::ifstream manifest(root + "/package.xml");
      if (!manifest) continue;
      std::stringstream text;
      text << manifest.rdbuf();
      if (text.str().find("<name>vibrobed</name>") == std::string::npos) continue;
      const std::string scene = root + "/config/main_experiment.yaml";
      if (std::ifstream(scene)) return scene;
    }
  }
  return "";
}

template <typename T>
T param(const ros::NodeHandle& pnh, const std::string& name, const T& fallback) {
  T value = fallback;
  pnh.param(name, value, fallback);
  return value;
}

/// Values that went through XML-RPC may lose their last bits: compare with a tolerance.
bool differs(double a, double b) {
  return std::abs(a - b) > 1e-12 * std::max(std::abs(a), std::abs(b));
}

void require_finite(const std::string& name, double value) {
  if (!std::isfinite(value))
    throw std::invalid_argument("parameter ~" + name + " must be a finite number");
}

}  // namespace

NodeOptions read_options(const ros::NodeHandle& pnh) {
  NodeOptions o;
  o.scene_file = param<std::string>(pnh, "scene", "");
  o.overrides = param<std::string>(pnh, "overrides", "");
  o.preset = param<std::string>(pnh, "preset", "");
  o.seed = param<int>(pnh, "seed", -1);
  o.real_time_factor = param(pnh, "real_time_factor", o.real_time_factor);
  o.paused = param(pnh, "paused", o.paused);
  o.duration_s = param(pnh, "duration", o.duration_s);
  o.marker_rate_hz = param(pnh, "marker_rate_hz", o.marker_rate_hz);
  o.clock_rate_hz = param(pnh, "clock_rate_hz", o.clock_rate_hz);
  o.intruder_rate_hz = param(pnh, "intruder_rate_hz", o.intruder_rate_hz);
  o.bed_state_rate_hz = param(pnh, "bed_state_rate_hz", o.bed_state_rate_hz);
  o.replay = param(pnh, "replay", o.replay);
  o.wait_for_subscribers = param(pnh, "wait_for_subscribers", o.wait_for_subscribers);
  o.wait_for_subscribers_timeout_s =
      param(pnh, "wait_for_subscribers_timeout", o.wait_for_subscribers_timeout_s);
  o.wait_for_subscribers_count =
      param(pnh, "wait_for_subscribers_count", o.wait_for_subscribers_count);
  if (o.wait_for_subscribers_count < 1 || o.wait_for_subscribers_count > 1000)
    throw std::invalid_argument("parameter ~wait_for_subscribers_count must be in [1, 1000]");
  o.shutdown_delay_s = param(pnh, "shutdown_delay", o.shutdown_delay_s);
  require_finite("real_time_factor", o.real_time_factor);
  require_finite("duration", o.duration_s);
  require_finite("marker_rate_hz", o.marker_rate_hz);
  require_finite("clock_rate_hz", o.clock_rate_hz);
  require_finite("intruder_rate_hz", o.intruder_rate_hz);
  require_finite("bed_state_rate_hz", o.bed_state_rate_hz);
  if (!(o.marker_rate_hz > 0.0 && o.marker_rate_hz <= 1000.0))
    throw std::invalid_argument("parameter ~marker_rate_hz must be in (0, 1000] Hz");
  if (!(o.clock_rate_hz > 0.0 && o.clock_rate_hz <= 1e5))
    throw std::invalid_argument("parameter ~clock_rate_hz must be in (0, 100000] Hz");
  if (o.intruder_rate_hz > 1e6 || o.bed_state_rate_hz > 1e6)
    throw std::invalid_argument(
        "parameters ~intruder_rate_hz, ~bed_state_rate_hz must be <= 1e6 Hz");
  return o;
}

Scene load_node_scene(const NodeOptions& options) {
  Scene scene;
  if (!options.scene_file.empty()) {
    scene = load_scene_file(options.scene_file);
  } else {
    const std::string fallback = find_default_scene();
    if (!fallback.empty()) {
      scene = load_scene_file(fallback);
    } else {
      scene = Scene{};
      scene.intruders.assign(1, IntruderSpec{});  // the main experiment inserts one at t0
    }
  }
  // The preset first, so ~overrides can refine it (as --preset then --set on the command line).
  if (!options.preset.empty()) {
    try {
      apply_preset(scene, options.preset);
    } catch (const SceneError& e) {
      throw SceneError(std::string("parameter ~preset: ") + e.what());
    }
  }
  std::vector<std::string> assignments;
  std::stringstream parts(options.overrides);
  std::string part;
  while (std::getline(parts, part, ';')) {
    part = trim(part);
    if (!part.empty()) assignments.push_back(part);
  }
  if (options.seed >= 0) assignments.push_back("initial.seed=" + std::to_string(options.seed));
  try {
    apply_overrides(scene, assignments);  // validates the scene, also with no assignment
  } catch (const SceneError& e) {
    throw SceneError(std::string("parameter ~overrides or ~seed: ") + e.what());
  }
  return scene;
}

// --------------------------------------------------------------------------------------------

BedNode::BedNode(const ros::NodeHandle& nh, const ros::NodeHandle& pnh)
    : nh_(nh), pnh_(pnh), options_(read_options(pnh)) {
  markers_pub_ = pnh_.advertise<visualization_msgs::MarkerArray>("markers", 2);
  if (options_.replay) {
    ROS_INFO("vibrobed: replay mode: markers rebuilt from %s, no simulation",
             pnh_.resolveName("bed_state").c_str());
    return;
  }
  if (options_.scene_file.empty()) {
    const std::string fallback = find_default_scene();
    options_.scene_file = fallback;
    if (fallback.empty())
      ROS_WARN(
          "vibrobed: no ~scene given and config/main_experiment.yaml not found on "
          "ROS_PACKAGE_PATH: using the built-in main experiment");
  }
  scene_ = load_node_scene(options_);
  engine_ = std::make_unique<Engine>(scene_);

  intruder_rate_hz_ =
      options_.intruder_rate_hz > 0.0 ? options_.intruder_rate_hz : scene_.intruder_rate_hz;
  bed_state_rate_hz_ =
      options_.bed_state_rate_hz > 0.0 ? options_.bed_state_rate_hz : scene_.bed_state_rate_hz;
  real_time_factor_ = options_.real_time_factor;
  paused_ = options_.paused;

  clock_pub_ = nh_.advertise<rosgraph_msgs::Clock>("/clock", 100);
  intruder_state_pub_ = pnh_.advertise<IntruderState>("intruder/state", 1000);
  intruder_pose_pub_ = pnh_.advertise<geometry_msgs::PoseStamped>("intruder/pose", 1000);
  intruders_pub_ = pnh_.advertise<IntruderArray>("intruders", 1000);
  bed_state_pub_ = pnh_.advertise<BedState>("bed_state", 200);
  performance_pub_ = pnh_.advertise<Performance>("performance", 10);
  run_info_pub_ = pnh_.advertise<RunInfo>("run_info", 1, /*latch=*/true);
  vibration_pub_ = pnh_.advertise<Vibration>("vibration", 1, /*latch=*/true);
  tf_broadcaster_ = std::make_unique<tf2_ros::TransformBroadcaster>();
  static_tf_broadcaster_ = std::make_unique<tf2_ros::StaticTransformBroadcaster>();
  static_tf_broadcaster_->sendTransform(make_world_to_bed(ros::Time()));

  pause_srv_ = pnh_.advertiseService("pause_physics", &BedNode::on_pause, this);
  unpause_srv_ = pnh_.advertiseService("unpause_physics", &BedNode::on_unpause, this);
  reset_srv_ = pnh_.advertiseService("reset_simulation", &BedNode::on_reset, this);
  insert_srv_ = pnh_.advertiseService("insert_intruder", &BedNode::on_insert_intruder, this);
  remove_srv_ = pnh_.advertiseService("remove_intruder", &BedNode::on_remove_intruder, this);
  vibration_srv_ = pnh_.advertiseService("set_vibration", &BedNode::on_set_vibration, this);

  // dynamic_reconfigure starts from the scene's values, not from what an earlier run left on
  // the parameter server.
  pnh_.setParam("frequency_hz", scene_.frequency_hz);
  pnh_.setParam("gamma", scene_.gamma);
  pnh_.setParam("real_time_factor", real_time_factor_);
  reconfigure_ =
      std::make_unique<dynamic_reconfigure::Server<VibrationConfig>>(reconfigure_mutex_, pnh_);
  {
    boost::recursive_mutex::scoped_lock lock(reconfigure_mutex_);
    reconfigure_config_.frequency_hz = scene_.frequency_hz;
    reconfigure_config_.gamma = scene_.gamma;
    reconfigure_config_.real_time_factor = real_time_factor_;
  }
  reconfigure_->setCallback(
      [this](VibrationConfig& config, std::uint32_t level) { on_reconfigure(config, level); });
  {
    boost::recursive_mutex::scoped_lock lock(reconfigure_mutex_);
    reconfigure_ready_ = true;
  }

  ROS_INFO(
      "vibrobed: scene '%s' (%s), seed %llu, N = %d, W = %g d0, f = %g Hz, Gamma = %g, "
      "real_time_factor %g%s",
      scene_.name.c_str(), options_.scene_file.empty() ? "built-in" : options_.scene_file.c_str(),
      static_cast<unsigned long long>(scene_.seed), scene_.num_granules, scene_.width_d0,
      scene_.frequency_hz, scene_.gamma, real_time_factor_, paused_ ? ", paused" : "");
}

BedNode::~BedNode() {
  {
    std::lock_guard<std::mutex> lock(queue_mutex_);
    stop_ = true;
  }
  queue_cv_.notify_all();
  protocol_server_.reset();  // joins its execute thread (which sees stop_ and aborts the goal)
  if (thread_.joinable()) thread_.join();
  replay_timer_.stop();
}

void BedNode::start() {
  if (options_.replay) {
    replay_sub_ = pnh_.subscribe("bed_state", 10, &BedNode::on_replay_bed_state, this);
    replay_timer_ = nh_.createWallTimer(ros::WallDuration(1.0 / options_.marker_rate_hz),
                                        &BedNode::on_replay_timer, this);
    return;
  }
  thread_ = std::thread([this] { run(); });
  protocol_server_ = std::make_unique<ProtocolServer>(
      pnh_, "run_protocol", [this](const RunProtocolGoalConstPtr& goal) { on_run_protocol(goal); },
      /*auto_start=*/false);
  protocol_server_->start();
}

double BedNode::wall_now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// --- requests (spinner threads) -------------------------------------------------------------

RequestReply BedNode::submit(RequestKind kind, double a, double b, double c) {
  auto request = std::make_unique<Request>();
  request->kind = kind;
  request->a = a;
  request->b = b;
  request->c = c;
  return submit(std::move(request));
}

RequestReply BedNode::submit(std::unique_ptr<Request> request) {
  std::future<RequestReply> future = request->reply.get_future();
  {
    std::lock_guard<std::mutex> lock(queue_mutex_);
    if (stop_ || finished_) {
      RequestReply reply;
      reply.message = "the simulation has stopped";
      return reply;
    }
    queue_.push_back(std::move(request));
  }
  queue_cv_.notify_all();
  if (future.wait_for(std::chrono::duration<double>(kRequestTimeoutS)) !=
      std::future_status::ready) {
    RequestReply reply;
    reply.message = "the simulation thread did not answer within 10 s (busy or stopped)";
    return reply;
  }
  return future.get();
}

RequestReply BedNode::set_vibration(double frequency_hz, double gamma, double amplitude_m,
                                    double horizontal_amplitude_m, double horizontal_frequency_hz) {
  // Every range is the engine's (vibrobed/core/limits.hpp): Engine::request_vibration and
  // Engine::request_horizontal refuse what they do not carry, with the reason.
  if (!std::isfinite(horizontal_amplitude_m) || !std::isfinite(horizontal_frequency_hz)) {
    RequestReply refused;
    refused.message =
        "refused: horizontal_amplitude_m and horizontal_frequency_hz must be finite numbers "
        "(< 0 and <= 0 keep them); nothing changed";
    return refused;
  }
  auto request = std::make_unique<Request>();
  request->kind = RequestKind::Vibration;
  request->a = frequency_hz;
  request->b = gamma;
  request->c = amplitude_m;
  request->d = horizontal_amplitude_m;
  request->e = horizontal_frequency_hz;
  return submit(std::move(request));
}

RequestReply BedNode::set_real_time_factor(double factor) {
  if (!std::isfinite(factor)) {
    RequestReply refused;
    refused.message = "refused: real_time_factor must be a finite number";
    return refused;
  }
  return submit(RequestKind::RealTimeFactor, factor);
}

bool BedNode::on_pause(std_srvs::Empty::Request&, std_srvs::Empty::Response&) {
  const RequestReply reply = submit(RequestKind::Pause);
  if (!reply.success) ROS_WARN("vibrobed: pause_physics: %s", reply.message.c_str());
  return true;
}

bool BedNode::on_unpause(std_srvs::Empty::Request&, std_srvs::Empty::Response&) {
  const RequestReply reply = submit(RequestKind::Unpause);
  if (!reply.success) ROS_WARN("vibrobed: unpause_physics: %s", reply.message.c_str());
  return true;
}

bool BedNode::on_reset(std_srvs::Empty::Request&, std_srvs::Empty::Response&) {
  const RequestReply reply = submit(RequestKind::Reset);
  if (!reply.success) {
    ROS_WARN("vibrobed: reset_simulation: %s", reply.message.c_str());
  } else {
    ROS_INFO("vibrobed: %s", reply.message.c_str());
    push_config_to_reconfigure(reply.vibration);
  }
  return true;
}

bool BedNode::on_insert_intruder(InsertIntruder::Request& req, InsertIntruder::Response& res) {
  RequestReply reply;
  auto finite = [](double x) { return std::isfinite(x); };
  if (!finite(req.diameter_ratio) || !finite(req.mass_ratio) || !finite(req.height_d0) ||
      !finite(req.x_d0)) {
    reply.message =
        "refused: diameter_ratio, mass_ratio, height_d0 and x_d0 must be finite numbers; "
        "nothing changed";
  } else {  // ranges: Engine::request_intruder (vibrobed/core/limits.hpp)
    auto request = std::make_unique<Request>();
    request->kind = RequestKind::Intruder;
    request->spec.diameter_ratio = req.diameter_ratio;
    request->spec.mass_ratio = req.mass_ratio;
    request->spec.height_d0 =
        req.height_d0 > 0.0
            ? req.height_d0
            : (scene_.intruders.empty() ? IntruderSpec{} : scene_.intruders.front()).height_d0;
    if (req.x_d0 >= 0.0) request->spec.x_d0 = req.x_d0;  // < 0: W/2
    reply = submit(std::move(request));
  }
  res.success = reply.success;
  res.status_message = reply.message;
  res.id = reply.success ? reply.id : -1;
  if (reply.success)
    ROS_INFO("vibrobed: insert_intruder: %s", reply.message.c_str());
  else
    ROS_WARN("vibrobed: insert_intruder: %s", reply.message.c_str());
  return true;
}

bool BedNode::on_remove_intruder(RemoveIntruder::Request& req, RemoveIntruder::Response& res) {
  auto request = std::make_unique<Request>();
  request->kind = RequestKind::RemoveIntruder;
  request->id = req.id;
  const RequestReply reply = submit(std::move(request));
  res.success = reply.success;
  res.status_message = reply.message;
  if (reply.success)
    ROS_INFO("vibrobed: remove_intruder: %s", reply.message.c_str());
  else
    ROS_WARN("vibrobed: remove_intruder: %s", reply.message.c_str());
  return true;
}

bool BedNode::on_set_vibration(SetVibration::Request& req, SetVibration::Response& res) {
  const RequestReply reply = set_vibration(req.frequency_hz, req.gamma, req.amplitude_m,
                                           req.horizontal_amplitude_m, req.horizontal_frequency_hz);
  res.success = reply.success;
  res.status_message = reply.message;
  res.applies_from_s = reply.applies_from_s;
  if (reply.success) {
    ROS_INFO("vibrobed: set_vibration: %s", reply.message.c_str());
    push_config_to_reconfigure(reply.vibration);
  } else {
    ROS_WARN("vibrobed: set_vibration: %s", reply.message.c_str());
  }
  return true;
}

void BedNode::push_config_to_reconfigure(const VibrationChange& change) {
  if (!reconfigure_) return;
  boost::recursive_mutex::scoped_lock lock(reconfigure_mutex_);
  reconfigure_config_.frequency_hz = change.frequency_hz;
  reconfigure_config_.gamma = change.gamma;
  reconfigure_->updateConfig(reconfigure_config_);
}

void BedNode::on_reconfigure(VibrationConfig& config, std::uint32_t /*level*/) {
  // Called with reconfigure_mutex_ held (also for the initial configuration).
  if (!reconfigure_ready_) {
    config = reconfigure_config_;  // the scene's values
    return;
  }
  const bool frequency_changed = differs(config.frequency_hz, reconfigure_config_.frequency_hz);
  const bool vibration_changed =
      frequency_changed || differs(config.gamma, reconfigure_config_.gamma);
  if (vibration_changed) {
    // Both values explicit (Gamma = 0 is a still floor); the engine checks the limits, as
    // for ~set_vibration. An unchanged f is passed as the engine's own value, so it is kept.
    const RequestReply reply =
        submit(RequestKind::VibrationExact, config.frequency_hz, config.gamma);
    if (reply.success) {
      ROS_INFO("vibrobed: dynamic_reconfigure: %s", reply.message.c_str());
      reconfigure_config_.frequency_hz = reply.vibration.frequency_hz;
      reconfigure_config_.gamma = reply.vibration.gamma;
    } else {
      ROS_WARN("vibrobed: dynamic_reconfigure: %s", reply.message.c_str());
    }
  }
  if (differs(config.real_time_factor, reconfigure_config_.real_time_factor)) {
    const RequestReply reply = set_real_time_factor(config.real_time_factor);
    if (reply.success) {
      ROS_INFO("vibrobed: dynamic_reconfigure: %s", reply.message.c_str());
      reconfigure_config_.real_time_factor = config.real_time_factor;
    } else {
      ROS_WARN("vibrobed: dynamic_reconfigure: %s", reply.message.c_str());
    }
  }
  config = reconfigure_config_;  // report the effective values (refused ones revert)
}

// --- ~run_protocol (the action server's execute thread) ---------------------------------------

BedNode::VibrationStatus BedNode::vibration_status() {
  std::lock_guard<std::mutex> lock(status_mutex_);
  return status_;
}

void BedNode::on_run_protocol(const RunProtocolGoalConstPtr& goal) {
  RunProtocolResult result;
  auto abort = [&](const std::string& message) {
    result.message = message;
    ROS_WARN("vibrobed: run_protocol: %s", message.c_str());
    protocol_server_->setAborted(result, message);
  };
  auto describe = [](const VibrationState& v) {
    return format("f = %.6g Hz, Gamma = %.6g, A = %.6g m, A_x = %.6g m, f_x = %.6g Hz",
                  v.frequency_hz, v.gamma, v.amplitude_m, v.horizontal_amplitude_m,
                  v.horizontal_frequency_hz);
  };
  if (goal->steps.empty()) {
    abort(
        "refused: the goal has no steps (give at least one VibrationStep; to stop a running "
        "protocol, cancel its goal); nothing changed");
    return;
  }
  auto request = std::make_unique<Request>();
  request->kind = RequestKind::StartProtocol;
  request->steps = protocol_from_goal(*goal);
  const RequestReply started = submit(std::move(request));
  if (!started.success) {
    result.applied = to_message(started.state, to_ros_time(started.clock_s));
    abort(started.message);
    return;
  }
  ROS_INFO("vibrobed: run_protocol: %s", started.message.c_str());
  const double t0 = started.clock_s;
  const std::size_t n_steps = goal->steps.size();
  while (true) {
    const VibrationStatus st = vibration_status();
    result.applied = to_message(st.state, to_ros_time(st.clock_s));
    result.steps_started = st.state.protocol_step + 1;
    bool stopping = false;
    {
      std::lock_guard<std::mutex> lock(queue_mutex_);
      stopping = stop_ || finished_;
    }
    if (stopping || !ros::ok()) {
      abort("the simulation has stopped");
      return;
    }
    if (st.generation != started.generation) {
      result.steps_started = 0;
      abort(
          "the protocol was replaced: ~reset_simulation restarted the scene (and its own "
          "protocol)");
      return;
    }
    if (st.collapsed) {
      abort("the engine stopped after a collapse; call ~reset_simulation");
      return;
    }
    if (protocol_server_->isPreemptRequested()) {
      auto stop = std::make_unique<Request>();
      stop->kind = RequestKind::StopProtocol;
      stop->generation = started.generation;
      const RequestReply stopped = submit(std::move(stop));
      result.preempted = true;
      result.completed = false;
      result.steps_started = stopped.state.protocol_step + 1;
      result.applied = to_message(stopped.state, to_ros_time(stopped.clock_s));
      result.message = format(
          "preempted at t = %.6f s (%.6f s into the protocol) with %d of %zu steps started: %s; "
          "the remaining steps are dropped, a ramp in progress stops at its axis' next mean "
          "crossing keeping what it reached",
          stopped.clock_s, stopped.clock_s - t0, result.steps_started, n_steps,
          stopped.success ? describe(stopped.state).c_str() : stopped.message.c_str());
      ROS_INFO("vibrobed: run_protocol: %s", result.message.c_str());
      protocol_server_->setPreempted(result, result.message);
      return;
    }
    protocol_server_->publishFeedback(make_protocol_feedback(st.state, st.clock_s - t0));
    if (st.state.protocol_done) {
      result.completed = true;
      result.steps_started = static_cast<std::int32_t>(n_steps);
      result.message = format("completed: %zu steps in %.6f s of simulated time (t = %.6f s): %s",
                              n_steps, st.clock_s - t0, st.clock_s, describe(st.state).c_str());
      ROS_INFO("vibrobed: run_protocol: %s", result.message.c_str());
      protocol_server_->setSucceeded(result, result.message);
      return;
    }
    std::unique_lock<std::mutex> lock(queue_mutex_);
    queue_cv_.wait_for(lock, std::chrono::duration<double>(kFeedbackPeriodS),
                       [this] { return stop_; });
  }
}

// --- replay mode ----------------------------------------------------------------------------

void BedNode::on_replay_bed_state(const BedState::ConstPtr& msg) {
  std::lock_guard<std::mutex> lock(replay_mutex_);
  replay_bed_ = msg;
}

void BedNode::on_replay_timer(const ros::WallTimerEvent&) {
  BedState::ConstPtr bed;
  {
    std::lock_guard<std::mutex> lock(replay_mutex_);
    bed = replay_bed_;
  }
  if (!bed || markers_pub_.getNumSubscribers() == 0) return;
  MarkerOptions options;
  markers_pub_.publish(make_markers(*bed, options));
}

// --- simulation thread ----------------------------------------------------------------------

void BedNode::wait_for_subscribers() {
  if (!options_.wait_for_subscribers) return;
  const double deadline = wall_now_s() + options_.wait_for_subscribers_timeout_s;
  // rosbag record subscribes /clock itself, so one recorder alone satisfies a count of 1; a
  // second consumer (a live subscriber beside the bag) needs a count of 2.
  const auto n = static_cast<std::uint32_t>(options_.wait_for_subscribers_count);
  auto ready = [this, n] {
    return clock_pub_.getNumSubscribers() >= n && intruder_state_pub_.getNumSubscribers() >= n &&
           bed_state_pub_.getNumSubscribers() >= n && performance_pub_.getNumSubscribers() >= n;
  };
  while (ros::ok() && !ready()) {
    {
      std::unique_lock<std::mutex> lock(queue_mutex_);
      if (stop_) return;
      queue_cv_.wait_for(lock, std::chrono::milliseconds(20));
    }
    if (wall_now_s() > deadline) {
      ROS_WARN(
          "vibrobed: ~wait_for_subscribers: no subscriber on /clock, ~intruder/state, "
          "~bed_state and ~performance after %.0f s: starting anyway (a bag may miss the "
          "first samples)",
          options_.wait_for_subscribers_timeout_s);
      return;
    }
  }
  if (ready()) ROS_INFO("vibrobed: subscribers connected, starting the simulation");
}

void BedNode::run() {
  wait_for_subscribers();
  // From the start, paused or not (as gazebo): the run's description, what the container
  // does, and (in the paused branch below) /clock.
  run_info_pub_.publish(make_run_info(options_.scene_file, scene_to_yaml(scene_), scene_.seed,
                                      to_ros_time(sim_clock())));
  run_info_sent_ = true;
  maybe_publish_vibration(true);
  update_status();
  const double start = wall_now_s();
  anchor_pacing();
  next_marker_wall_s_ = start;
  next_perf_wall_s_ = start + 1.0;
  next_paused_clock_wall_s_ = start;
  perf_before_ = PerformanceSample{start, sim_clock(), engine_->stats()};
  window_disturbed_ = paused_;

  while (ros::ok()) {
    {
      std::lock_guard<std::mutex> lock(queue_mutex_);
      if (stop_) break;
    }
    process_requests();
    update_status();
    const double now = wall_now_s();
    maybe_publish_markers(now);
    maybe_publish_performance(now);
    if (finished_) break;

    if (paused_ || collapsed_) {
      if (now >= next_paused_clock_wall_s_) {
        publish_clock();
        next_paused_clock_wall_s_ = now + kPausedClockPeriodS;
      }
      const double wake = std::min({next_marker_wall_s_, next_perf_wall_s_,
                                    next_paused_clock_wall_s_, now + kPausedClockPeriodS});
      std::unique_lock<std::mutex> lock(queue_mutex_);
      queue_cv_.wait_for(lock, std::chrono::duration<double>(std::max(0.0, wake - now)),
                         [this] { return stop_ || !queue_.empty(); });
      continue;
    }
    advance_slice();
  }
  finish();
}

void BedNode::anchor_pacing() {
  wall_anchor_s_ = wall_now_s();
  sim_anchor_s_ = sim_clock();
}

void BedNode::advance_slice() {
  // End of the slice: the next /clock tick, output sample or the end of the run.
  const double t = engine_->time();
  double t_next = static_cast<double>(clock_ticks_ + 1) / options_.clock_rate_hz;
  if (intruder_rate_hz_ > 0.0)
    t_next = std::min(t_next, static_cast<double>(intruder_samples_ + 1) / intruder_rate_hz_);
  if (bed_state_rate_hz_ > 0.0)
    t_next = std::min(t_next, static_cast<double>(bed_samples_ + 1) / bed_state_rate_hz_);
  if (options_.duration_s > 0.0) t_next = std::min(t_next, options_.duration_s - clock_offset_s_);
  t_next = std::max(t_next, t);

  // Pacing: the slice may end once the wall clock has reached its target.
  if (real_time_factor_ > 0.0) {
    const double now = wall_now_s();
    const double target =
        wall_anchor_s_ + (clock_offset_s_ + t_next - sim_anchor_s_) / real_time_factor_;
    // Ahead of the wall clock by less than one sleep quantum: go on (the simulation leads by
    // at most kSleepQuantumS); a wake-up per 1 ms slice would cost more than the slice.
    if (target - now > kSleepQuantumS) {
      const double wake = std::min({target, next_marker_wall_s_, next_perf_wall_s_});
      if (wake > now) {
        std::unique_lock<std::mutex> lock(queue_mutex_);
        queue_cv_.wait_for(lock, std::chrono::duration<double>(wake - now),
                           [this] { return stop_ || !queue_.empty(); });
      }
      if (wall_now_s() < target) return;  // woken early: requests, markers, performance first
    } else if (now - target > kMaxLagS) {
      anchor_pacing();  // far behind (e.g. a burst of events): do not race to catch up
    }
  }

  try {
    engine_->advance_to(t_next);
  } catch (const CollapseError& e) {
    collapsed_ = true;
    paused_ = true;
    window_disturbed_ = true;
    // One time base: the engine's simulated time, as in the engine's own report.
    ROS_ERROR(
        "vibrobed: the engine stopped: %s. The simulation is paused; call "
        "~reset_simulation to start again.",
        e.what());
    return;
  }
  publish_due_samples();
  maybe_publish_vibration(false);
  if (options_.duration_s > 0.0 && sim_clock() >= options_.duration_s - kEps) {
    ROS_INFO("vibrobed: ~duration = %g s of simulated time reached: stopping", options_.duration_s);
    std::lock_guard<std::mutex> lock(queue_mutex_);
    finished_ = true;
  }
}

void BedNode::publish_due_samples() {
  const double t = engine_->time();
  if (static_cast<double>(clock_ticks_ + 1) / options_.clock_rate_hz <= t + kEps) {
    ++clock_ticks_;
    publish_clock();
  }
  if (intruder_rate_hz_ > 0.0 &&
      static_cast<double>(intruder_samples_ + 1) / intruder_rate_hz_ <= t + kEps) {
    ++intruder_samples_;
    const IntruderState state = make_intruder_state(*engine_, clock_offset_s_);
    intruder_state_pub_.publish(state);
    if (state.present && intruder_pose_pub_.getNumSubscribers() > 0)
      intruder_pose_pub_.publish(make_intruder_pose(state));
    publish_intruders();
  }
  if (bed_state_rate_hz_ > 0.0 &&
      static_cast<double>(bed_samples_ + 1) / bed_state_rate_hz_ <= t + kEps) {
    ++bed_samples_;
    if (bed_state_pub_.getNumSubscribers() > 0)
      bed_state_pub_.publish(make_bed_state(*engine_, clock_offset_s_));
  }
}

void BedNode::publish_clock() {
  // /clock is never 0 and never goes back; before the first tick (a paused start) it is the
  // start time, sent as kStartClockS.
  const double now =
      std::max({collapsed_ ? last_clock_s_ : sim_clock(), last_clock_s_, kStartClockS});
  rosgraph_msgs::Clock clock;
  clock.clock = to_ros_time(now);
  last_clock_s_ = now;
  clock_pub_.publish(clock);
}

void BedNode::publish_intruders() {
  const IntruderArray array = make_intruder_array(*engine_, clock_offset_s_);
  if (!array.intruders.empty()) {
    std::vector<geometry_msgs::TransformStamped> frames;
    frames.reserve(array.intruders.size());
    for (const IntruderState& s : array.intruders) frames.push_back(make_intruder_transform(s));
    tf_broadcaster_->sendTransform(frames);
  }
  intruders_pub_.publish(array);
}

void BedNode::maybe_publish_vibration(bool force) {
  const VibrationState v = engine_->vibration();
  if (!force && vibration_sent_ && v.changes == vibration_changes_seen_) return;
  vibration_pub_.publish(to_message(v, to_ros_time(sim_clock())));
  vibration_changes_seen_ = v.changes;
  vibration_sent_ = true;
}

void BedNode::update_status() {
  VibrationStatus st;
  st.state = engine_->vibration();
  st.clock_s = collapsed_ ? last_clock_s_ : sim_clock();
  st.collapsed = collapsed_;
  st.generation = protocol_generation_;
  std::lock_guard<std::mutex> lock(status_mutex_);
  status_ = st;
}

std::vector<std::int32_t> BedNode::intruder_indices() const {
  std::vector<std::int32_t> indices;
  for (const IntruderInfo& in : engine_->intruders())
    if (in.present) indices.push_back(static_cast<std::int32_t>(in.index));
  return indices;
}

void BedNode::maybe_publish_markers(double wall_now) {
  if (wall_now < next_marker_wall_s_) return;
  const double period = 1.0 / options_.marker_rate_hz;
  next_marker_wall_s_ += period;
  if (next_marker_wall_s_ < wall_now) next_marker_wall_s_ = wall_now + period;
  if (markers_pub_.getNumSubscribers() == 0) return;
  if (!collapsed_) {
    last_bed_ = make_bed_state(*engine_, clock_offset_s_);
    last_intruder_indices_ = intruder_indices();
    have_last_bed_ = true;
  }
  if (!have_last_bed_) return;
  MarkerOptions options;
  options.gravity_mps2 = scene_.gravity_mps2;
  options.intruder_indices = last_intruder_indices_;
  options.intruder_slots = intruder_slots_;
  markers_pub_.publish(make_markers(last_bed_, options));
  intruder_slots_ = std::max(intruder_slots_, last_intruder_indices_.size());
}

void BedNode::maybe_publish_performance(double wall_now) {
  if (wall_now < next_perf_wall_s_) return;
  next_perf_wall_s_ += 1.0;
  if (next_perf_wall_s_ < wall_now) next_perf_wall_s_ = wall_now + 1.0;
  const PerformanceSample after{wall_now, collapsed_ ? last_clock_s_ : sim_clock(),
                                engine_->stats()};
  const double wall = after.wall_s - perf_before_.wall_s;
  const double achieved = wall > 0.0 ? (after.sim_s - perf_before_.sim_s) / wall : 0.0;
  const bool keeping_up =
      window_disturbed_ || real_time_factor_ <= 0.0 || achieved >= 0.9 * real_time_factor_;
  const Performance msg = make_performance(perf_before_, after, real_time_factor_, keeping_up,
                                           to_ros_time(after.sim_s));
  performance_pub_.publish(msg);
  if (!keeping_up && !warned_slow_) {
    ROS_WARN(
        "vibrobed: cannot keep up: achieved real-time factor %.3f of the requested %.3f "
        "(%.3g events per simulated second); see ~performance",
        achieved, real_time_factor_, msg.events_per_sim_second);
    warned_slow_ = true;
  }
  perf_before_ = after;
  window_disturbed_ = paused_;
}

void BedNode::process_requests() {
  std::deque<std::unique_ptr<Request>> requests;
  {
    std::lock_guard<std::mutex> lock(queue_mutex_);
    requests.swap(queue_);
  }
  for (auto& request : requests) request->reply.set_value(apply(*request));
}

RequestReply BedNode::apply(Request& request) {
  RequestReply reply;
  switch (request.kind) {
    case RequestKind::Pause:
      if (!paused_) {
        paused_ = true;
        window_disturbed_ = true;
      }
      reply.success = true;
      reply.message = format("paused at t = %.6f s", sim_clock());
      break;
    case RequestKind::Unpause:
      if (collapsed_) {
        reply.message =
            "cannot unpause: the engine stopped after a collapse; call "
            "~reset_simulation";
        break;
      }
      if (paused_) {
        paused_ = false;
        anchor_pacing();
      }
      reply.success = true;
      reply.message = format("running from t = %.6f s", sim_clock());
      break;
    case RequestKind::Reset: {
      reset_engine();
      ++protocol_generation_;  // a running ~run_protocol goal is aborted
      maybe_publish_vibration(true);
      reply.success = true;
      reply.vibration.frequency_hz = scene_.frequency_hz;
      reply.vibration.gamma = scene_.gamma;
      reply.vibration.amplitude_m = scene_.amplitude_m();
      reply.vibration.applies_from_s = clock_offset_s_;
      reply.message = format(
          "simulation reset to the scene's initial state; the clock goes on "
          "from %.6f s",
          clock_offset_s_);
      break;
    }
    case RequestKind::Vibration:
    case RequestKind::VibrationExact: {
      if (collapsed_) {
        reply.message = "refused: the engine stopped after a collapse; call ~reset_simulation";
        break;
      }
      // Horizontal part (~set_vibration only): A_x < 0 and f_x <= 0 keep; it is requested
      // only when it changes something, and checked before either part is applied.
      const VibrationState now = engine_->vibration();
      const bool horizontal = request.kind == RequestKind::Vibration &&
                              ((request.d >= 0.0 && request.d != now.horizontal_amplitude_m) ||
                               (request.e > 0.0 && request.e != now.horizontal_frequency_hz));
      const double a_x = request.d >= 0.0 ? request.d : now.horizontal_amplitude_m;
      const double f_x = request.e > 0.0 ? request.e : now.horizontal_frequency_hz;
      const bool vertical = request.kind == RequestKind::VibrationExact || !horizontal ||
                            request.a != 0.0 || request.b != 0.0 || request.c != 0.0;
      if (horizontal) {  // the engine's own check, before either part is applied
        try {
          engine_->check_horizontal(a_x, f_x);
        } catch (const std::invalid_argument& e) {
          reply.message = std::string("refused: ") + e.what() + "; nothing changed";
          break;
        }
      }
      try {
        std::string text;
        if (vertical) {
          const VibrationChange c =
              request.kind == RequestKind::Vibration
                  ? engine_->request_vibration(request.a, request.b, request.c)
                  : engine_->request_vibration_exact(request.a, request.b);
          reply.vibration = c;
          reply.applies_from_s = clock_offset_s_ + c.applies_from_s;
          text = format(
              "f = %.6g Hz, Gamma = %.6g, A = %.6g m from t = %.6f s (the "
              "floor's next mean crossing)",
              c.frequency_hz, c.gamma, c.amplitude_m, reply.applies_from_s);
        } else {
          reply.vibration.frequency_hz = now.frequency_hz;
          reply.vibration.gamma = now.gamma;
          reply.vibration.amplitude_m = now.amplitude_m;
        }
        if (horizontal) {
          const bool ramping = engine_->horizontal().ramping();
          const double t_x = clock_offset_s_ + engine_->request_horizontal(a_x, f_x);
          if (!vertical) reply.applies_from_s = t_x;
          text +=
              (text.empty() ? "" : "; ") +
              (ramping ? format("A_x = %.6g m, f_x = %.6g Hz after the running horizontal "
                                "ramp (at the first x_c = 0 after it)",
                                a_x, f_x)
                       : format("A_x = %.6g m, f_x = %.6g Hz from t = %.6f s (%s)", a_x, f_x, t_x,
                                now.horizontal_amplitude_m > 0.0
                                    ? "the container's next x_c = 0"
                                    : "at once: the container is not shaking sideways"));
        } else {
          text += format("; A_x = %.6g m, f_x = %.6g Hz kept", now.horizontal_amplitude_m,
                         now.horizontal_frequency_hz);
        }
        reply.success = true;
        reply.message = text;
      } catch (const std::invalid_argument& e) {
        reply.message = std::string("refused: ") + e.what() + "; nothing changed";
      }
      break;
    }
    case RequestKind::Intruder: {
      if (collapsed_) {
        reply.message = "refused: the engine stopped after a collapse; call ~reset_simulation";
        break;
      }
      IntruderSpec spec = request.spec;
      spec.insert_time_s = engine_->time();
      const IntruderRequest r = engine_->request_intruder(spec);
      reply.success = r.accepted;
      reply.id = r.id;
      if (r.accepted) {
        const std::string x = spec.x_d0 ? format("x = %g d0", *spec.x_d0) : std::string("x = W/2");
        reply.message = format(
            "intruder %d: d_I/d0 = %g, m_I/m0 = %g, centre at %s, %g d0 above the mean "
            "floor, inserted from t = %.6f s (later if the spot is taken)",
            r.id, spec.diameter_ratio, spec.mass_ratio, x.c_str(), spec.height_d0, sim_clock());
      } else {
        reply.message = "refused: " + r.message + "; nothing changed";
      }
      break;
    }
    case RequestKind::RemoveIntruder: {
      if (collapsed_) {
        reply.message = "refused: the engine stopped after a collapse; call ~reset_simulation";
        break;
      }
      const IntruderRequest r = engine_->remove_intruder(request.id);
      reply.success = r.accepted;
      reply.id = request.id;
      reply.message = r.accepted ? format("%s at t = %.6f s", r.message.c_str(), sim_clock())
                                 : "refused: " + r.message + "; nothing changed";
      break;
    }
    case RequestKind::StartProtocol: {
      reply.clock_s = sim_clock();
      reply.state = engine_->vibration();
      if (collapsed_) {
        reply.message = "refused: the engine stopped after a collapse; call ~reset_simulation";
        break;
      }
      try {
        engine_->start_protocol(request.steps);
      } catch (const std::invalid_argument& e) {
        reply.message = std::string("refused: ") + e.what() + "; nothing changed";
        break;
      }
      ++protocol_generation_;
      reply.success = true;
      reply.generation = protocol_generation_;
      reply.state = engine_->vibration();
      reply.message = format("%zu steps from t = %.6f s (step times are from there)",
                             request.steps.size(), reply.clock_s);
      update_status();  // the action sees this protocol from its first check on
      break;
    }
    case RequestKind::StopProtocol: {
      if (!collapsed_ && request.generation == protocol_generation_) engine_->stop_protocol();
      reply.success = !collapsed_;
      if (collapsed_) reply.message = "the engine stopped after a collapse";
      reply.clock_s = collapsed_ ? last_clock_s_ : sim_clock();
      reply.state = engine_->vibration();
      break;
    }
    case RequestKind::RealTimeFactor:
      real_time_factor_ = request.a;
      window_disturbed_ = true;  // the next ~performance mixes two targets
      anchor_pacing();
      warned_slow_ = false;
      reply.success = true;
      reply.message = real_time_factor_ > 0.0
                          ? format("real_time_factor = %g", real_time_factor_)
                          : std::string("real_time_factor <= 0: as fast as possible");
      break;
  }
  return reply;
}

void BedNode::reset_engine() {
  // The clock goes on from where it was: node clock = offset + engine time.
  const double now = collapsed_ ? last_clock_s_ : sim_clock();
  clock_offset_s_ = std::max(now, last_clock_s_ > kStartClockS ? last_clock_s_ : 0.0);
  engine_ = std::make_unique<Engine>(scene_);
  clock_ticks_ = intruder_samples_ = bed_samples_ = 0;
  collapsed_ = false;
  have_last_bed_ = false;
  perf_before_ = PerformanceSample{wall_now_s(), sim_clock(), engine_->stats()};
  window_disturbed_ = true;
  anchor_pacing();
}

void BedNode::finish() {
  {
    std::lock_guard<std::mutex> lock(queue_mutex_);
    finished_ = true;
  }
  // Answer whatever is still queued.
  std::deque<std::unique_ptr<Request>> requests;
  {
    std::lock_guard<std::mutex> lock(queue_mutex_);
    requests.swap(queue_);
  }
  for (auto& request : requests) {
    RequestReply reply;
    reply.message = "the simulation has stopped";
    request->reply.set_value(reply);
  }
  if (options_.duration_s > 0.0 && ros::ok()) {
    // Let subscribers (rosbag record) receive the last samples, then shut the node down.
    std::unique_lock<std::mutex> lock(queue_mutex_);
    queue_cv_.wait_for(lock, std::chrono::duration<double>(options_.shutdown_delay_s),
                       [this] { return stop_; });
    lock.unlock();
    ros::requestShutdown();
  }
}

}  // namespace vibrobed

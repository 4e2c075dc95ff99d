// vibrobed_manipulation_controller: mobility switching on top of vibrobed_node's public
// interface (see include/vibrobed/ros/manipulation_controller.hpp and
// docs/manipulation_controller.md).
#include "vibrobed/ros/manipulation_controller.hpp"

#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <ros/topic.h>

#include "vibrobed/RunInfo.h"
#include "vibrobed/SetVibration.h"
#include "vibrobed/VibrationStep.h"

namespace vibrobed {

namespace {

template <typename T>
T param(const ros::NodeHandle& pnh, const std::string& name, T fallback) {
  T value = fallback;
  if (pnh.hasParam(name) && !pnh.getParam(name, value))
    throw std::invalid_argument(fmt::format("parameter ~{} has the wrong type (expected a {})",
                                            name,
                                            std::is_same<T, std::string>::value ? "string"
                                            : std::is_integral<T>::value        ? "integer"
                                                                                : "number"));
  return value;
}

void require(bool ok, const std::string& line) {
  if (!ok) throw std::invalid_argument(line);
}

std::string yes_no(bool b) {
  return b ? "true" : "false";
}

// YAML scalar for a double: .nan for "not available".
std::string num(double v) {
  if (!std::isfinite(v)) return ".nan";
  return fmt::format("{:.6g}", v);
}
std::string num(const std::optional<double>& v) {
  return v ? num(*v) : ".nan";
}

}  // namespace

// --- pure helpers ----------------------------------------------------------------------------

SceneGeometry parse_scene_geometry(const std::string& scene_yaml) {
  YAML::Node root;
  try {
    root = YAML::Load(scene_yaml);
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument(std::string("~run_info scene_yaml is not YAML: ") + e.what());
  }
  auto get = [&](const char* section, const char* key) {
    const YAML::Node s = root[section];
    if (!s || !s[key])
      throw std::invalid_argument(fmt::format(
          "~run_info scene_yaml has no {}.{} (is the bed a vibrobed_node?)", section, key));
    return s[key];
  };
  SceneGeometry g;
  try {
    g.d0_m = get("granule", "diameter_m").as<double>();
    g.width_m = get("container", "width_d0").as<double>() * g.d0_m;
    g.periodic = get("container", "periodic_x").as<bool>();
    g.intruder_rate_hz = get("output", "intruder_rate_hz").as<double>();
    const YAML::Node list = root["intruders"];
    if (list && list.IsSequence())
      for (const YAML::Node& in : list)
        g.insert_time_s.push_back(in["insert_time_s"] ? in["insert_time_s"].as<double>() : 0.0);
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument(std::string("~run_info scene_yaml: bad value: ") + e.what());
  }
  if (!(g.d0_m > 0.0 && g.width_m > 0.0 && g.intruder_rate_hz > 0.0))
    throw std::invalid_argument("~run_info scene_yaml: non-positive width, d0 or intruder rate");
  return g;
}

double minimum_image(double from, double to, double width, bool periodic) {
  double d = from - to;
  if (periodic && width > 0.0) {
    d = std::fmod(d, width);
    if (d >= 0.5 * width) d -= width;
    if (d < -0.5 * width) d += width;
  }
  return d;
}

MobilitySwitch::Mode MobilitySwitch::update(double t_s, double distance) {
  const double a = std::abs(distance);
  const bool wants_switch = mode_ == Mode::Free ? a <= tolerance_ : a > release_;
  if (!wants_switch) {
    since_.reset();
    return mode_;
  }
  if (!since_) since_ = t_s;
  const double debounce_s = mode_ == Mode::Free ? enter_debounce_s_ : leave_debounce_s_;
  if (t_s - *since_ >= debounce_s - 1e-12) {
    mode_ = mode_ == Mode::Free ? Mode::Hold : Mode::Free;
    ++switches_;
    since_.reset();
  }
  return mode_;
}

double WindowMean::add(double t_s, double x) {
  samples_.emplace_back(t_s, x);
  sum_ += x;
  while (samples_.size() > 1 && samples_.front().first <= t_s - window_s_ - 1e-12) {
    sum_ -= samples_.front().second;
    samples_.pop_front();
  }
  // Recompute now and then so rounding does not accumulate.
  if (samples_.size() == 1) sum_ = x;
  return sum_ / static_cast<double>(samples_.size());
}

void write_file_atomically(const std::string& path, const std::vector<std::string>& lines) {
  const std::string tmp = fmt::format("{}.tmp.{}", path, static_cast<long>(::getpid()));
  std::FILE* f = std::fopen(tmp.c_str(), "w");
  if (!f) throw std::runtime_error(fmt::format("cannot write {}: {}", tmp, std::strerror(errno)));
  bool ok = true;
  for (const std::string& line : lines) ok = ok && std::fprintf(f, "%s\n", line.c_str()) >= 0;
  ok = ok && std::fflush(f) == 0 && ::fsync(::fileno(f)) == 0;
  const int err = errno;
  ok = (std::fclose(f) == 0) && ok;
  if (!ok || std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int e = ok ? errno : err;
    std::remove(tmp.c_str());
    throw std::runtime_error(fmt::format("cannot write {}: {}", path, std::strerror(e)));
  }
}

// --- parameters ------------------------------------------------------------------------------

ControllerOptions read_controller_options(const ros::NodeHandle& pnh) {
  ControllerOptions o;
  o.mode = param<std::string>(pnh, "mode", o.mode);
  o.bed = param<std::string>(pnh, "bed", o.bed);
  o.a_id = param<int>(pnh, "a_id", o.a_id);
  o.b_id = param<int>(pnh, "b_id", o.b_id);
  o.target_x_d0 = param(pnh, "target_x_d0", o.target_x_d0);
  o.tolerance_d0 = param(pnh, "tolerance_d0", o.tolerance_d0);
  o.release_d0 = param(pnh, "release_d0", o.release_d0);
  o.free_frequency_hz = param(pnh, "free_frequency_hz", o.free_frequency_hz);
  o.free_gamma = param(pnh, "free_gamma", o.free_gamma);
  o.hold_frequency_hz = param(pnh, "hold_frequency_hz", o.hold_frequency_hz);
  o.hold_gamma = param(pnh, "hold_gamma", o.hold_gamma);
  o.filter_s = param(pnh, "filter_s", o.filter_s);
  o.enter_debounce_s = param(pnh, "enter_debounce_s", o.enter_debounce_s);
  o.leave_debounce_s = param(pnh, "leave_debounce_s", o.leave_debounce_s);
  o.duration_s = param(pnh, "duration", o.duration_s);
  o.eval_s = param(pnh, "eval_s", o.eval_s);
  o.open_switch_s = param(pnh, "open_switch_s", o.open_switch_s);
  o.result_file = param<std::string>(pnh, "result_file", o.result_file);
  o.connect_timeout_s = param(pnh, "connect_timeout", o.connect_timeout_s);

  auto finite = [](const char* name, double v) {
    require(std::isfinite(v), fmt::format("parameter ~{} = {}: must be a finite number", name, v));
  };
  for (auto [name, v] : {std::pair<const char*, double>{"target_x_d0", o.target_x_d0},
                         {"tolerance_d0", o.tolerance_d0},
                         {"release_d0", o.release_d0},
                         {"free_frequency_hz", o.free_frequency_hz},
                         {"free_gamma", o.free_gamma},
                         {"hold_frequency_hz", o.hold_frequency_hz},
                         {"hold_gamma", o.hold_gamma},
                         {"filter_s", o.filter_s},
                         {"enter_debounce_s", o.enter_debounce_s},
                         {"leave_debounce_s", o.leave_debounce_s},
                         {"duration", o.duration_s},
                         {"eval_s", o.eval_s},
                         {"open_switch_s", o.open_switch_s},
                         {"connect_timeout", o.connect_timeout_s}})
    finite(name, v);
  require(o.mode == "closed" || o.mode == "open",
          fmt::format("parameter ~mode = '{}': allowed: closed, open", o.mode));
  require(!o.bed.empty(), "parameter ~bed is empty: allowed: the bed node's namespace");
  require(o.a_id >= 0, fmt::format("parameter ~a_id = {}: allowed: an intruder id >= 0", o.a_id));
  require(o.b_id >= 0 && o.b_id != o.a_id,
          fmt::format("parameter ~b_id = {}: allowed: an intruder id >= 0 other than ~a_id = {}",
                      o.b_id, o.a_id));
  require(o.tolerance_d0 > 0.0,
          fmt::format("parameter ~tolerance_d0 = {}: allowed: > 0 (and < W/2)", o.tolerance_d0));
  require(o.release_d0 >= o.tolerance_d0,
          fmt::format("parameter ~release_d0 = {}: allowed: >= ~tolerance_d0 = {} (and < W/2)",
                      o.release_d0, o.tolerance_d0));
  // f and Gamma: only "> 0" here (0 means "keep" to the bed); their ranges are the bed's,
  // checked by asking it in start().
  for (auto [name, v] : {std::pair<const char*, double>{"free_frequency_hz", o.free_frequency_hz},
                         {"free_gamma", o.free_gamma},
                         {"hold_frequency_hz", o.hold_frequency_hz},
                         {"hold_gamma", o.hold_gamma}})
    require(v > 0.0, fmt::format("parameter ~{} = {}: allowed: > 0 and what the bed accepts "
                                 "(~set_vibration says, see its refusal)",
                                 name, v));
  require(o.filter_s >= 0.0 && o.filter_s <= 10.0,
          fmt::format("parameter ~filter_s = {}: allowed: [0, 10] s", o.filter_s));
  require(o.enter_debounce_s >= 0.0 && o.enter_debounce_s <= 10.0,
          fmt::format("parameter ~enter_debounce_s = {}: allowed: [0, 10] s", o.enter_debounce_s));
  require(o.leave_debounce_s >= 0.0 && o.leave_debounce_s <= 10.0,
          fmt::format("parameter ~leave_debounce_s = {}: allowed: [0, 10] s", o.leave_debounce_s));
  require(o.duration_s > 0.0 && o.duration_s <= 1e6,
          fmt::format("parameter ~duration = {}: allowed: (0, 1e6] s", o.duration_s));
  require(o.eval_s > 0.0 && o.eval_s <= o.duration_s,
          fmt::format("parameter ~eval_s = {}: allowed: (0, ~duration = {}] s", o.eval_s,
                      o.duration_s));
  require(o.open_switch_s >= 0.0 && o.open_switch_s < o.duration_s,
          fmt::format("parameter ~open_switch_s = {}: allowed: [0, ~duration = {}) s",
                      o.open_switch_s, o.duration_s));
  require(o.connect_timeout_s > 0.0,
          fmt::format("parameter ~connect_timeout = {}: allowed: > 0 s", o.connect_timeout_s));
  return o;
}

// --- the node --------------------------------------------------------------------------------

ManipulationController::ManipulationController(const ros::NodeHandle& nh,
                                               const ros::NodeHandle& pnh)
    : nh_(nh), pnh_(pnh), o_(read_controller_options(pnh)) {
  switch_ = std::make_unique<MobilitySwitch>(o_.tolerance_d0, o_.release_d0, o_.enter_debounce_s,
                                             o_.leave_debounce_s);
  filter_ = WindowMean(o_.filter_s);
}

void ManipulationController::start() {
  wall_start_ = ros::WallTime::now();
  const std::string info_topic = o_.bed + "/run_info";
  ROS_INFO("manipulation_controller: mode %s, waiting for %s", o_.mode.c_str(), info_topic.c_str());
  const auto info =
      ros::topic::waitForMessage<RunInfo>(info_topic, nh_, ros::Duration(o_.connect_timeout_s));
  if (!info)
    throw std::runtime_error(
        fmt::format("no {} within ~connect_timeout = {} s (is the bed running?)", info_topic,
                    o_.connect_timeout_s));
  geometry_ = parse_scene_geometry(info->scene_yaml);
  seed_ = info->seed;
  const double w_d0 = geometry_.width_m / geometry_.d0_m;
  require(o_.target_x_d0 >= 0.0 && o_.target_x_d0 < w_d0,
          fmt::format("parameter ~target_x_d0 = {}: allowed: [0, W/d0 = {:g}) (the bed's width)",
                      o_.target_x_d0, w_d0));
  if (geometry_.periodic)
    require(o_.release_d0 < 0.5 * w_d0,
            fmt::format("parameter ~release_d0 = {}: allowed: [~tolerance_d0, W/2 = {:g}) d0 in "
                        "this periodic box",
                        o_.release_d0, 0.5 * w_d0));
  const int n = static_cast<int>(geometry_.insert_time_s.size());
  for (auto [name, id] : {std::pair<const char*, int>{"a_id", o_.a_id}, {"b_id", o_.b_id}})
    require(id < n, fmt::format("parameter ~{} = {}: allowed: an id of the scene's intruders "
                                "(0 to {}; the scene has {})",
                                name, id, n - 1, n));
  require(
      o_.eval_s <= o_.duration_s - geometry_.insert_time_s[o_.a_id],
      fmt::format("parameter ~eval_s = {}: allowed: (0, ~duration - A's insertion time = {:g}] s",
                  o_.eval_s, o_.duration_s - geometry_.insert_time_s[o_.a_id]));
  target_m_ = o_.target_x_d0 * geometry_.d0_m;

  // Wait for the clock (sim time) before anything is timed.
  if (!ros::Time::waitForValid(ros::WallDuration(o_.connect_timeout_s)))
    throw std::runtime_error("no /clock within ~connect_timeout (use_sim_time and the bed?)");

  if (o_.mode == "closed") {
    set_vibration_ = nh_.serviceClient<SetVibration>(o_.bed + "/set_vibration");
    if (!set_vibration_.waitForExistence(ros::Duration(o_.connect_timeout_s)))
      throw std::runtime_error(
          fmt::format("no service {}/set_vibration within ~connect_timeout", o_.bed));
    validate_closed();
  } else {
    protocol_ = std::make_unique<ProtocolClient>(nh_, o_.bed + "/run_protocol", true);
    if (!protocol_->waitForServer(ros::Duration(o_.connect_timeout_s)))
      throw std::runtime_error(
          fmt::format("no action server {}/run_protocol within "
                      "~connect_timeout",
                      o_.bed));
    validate_open();
  }
  vibration_sub_ =
      nh_.subscribe(o_.bed + "/vibration", 100, &ManipulationController::on_vibration, this);
  // A long queue: at real_time_factor 0 the bed can publish faster than a busy controller reads.
  intruders_sub_ =
      nh_.subscribe(o_.bed + "/intruders", 100000, &ManipulationController::on_intruders, this,
                    ros::TransportHints().tcpNoDelay());
  ROS_INFO(
      "manipulation_controller: W = %g d0 (%s), target x = %g d0, tolerance %g d0, "
      "release %g d0, free (%g Hz, Gamma %g), hold (%g Hz, Gamma %g), until t = %g s",
      w_d0, geometry_.periodic ? "periodic" : "walls", o_.target_x_d0, o_.tolerance_d0,
      o_.release_d0, o_.free_frequency_hz, o_.free_gamma, o_.hold_frequency_hz, o_.hold_gamma,
      o_.duration_s);
}

// Closed mode: the bed checks both settings; the hold one first, so the free one (the
// controller's starting setting) is what stays. Both are applied at the floor's next mean
// crossings, before the intruders are inserted in the demo scene.
void ManipulationController::validate_closed() {
  for (const bool hold : {true, false}) {
    SetVibration srv;
    srv.request.frequency_hz = hold ? o_.hold_frequency_hz : o_.free_frequency_hz;
    srv.request.gamma = hold ? o_.hold_gamma : o_.free_gamma;
    srv.request.amplitude_m = 0.0;
    srv.request.horizontal_amplitude_m = -1.0;  // keep
    srv.request.horizontal_frequency_hz = 0.0;  // keep
    const char* which = hold ? "hold" : "free";
    if (!set_vibration_.call(srv))
      throw std::runtime_error(fmt::format("{}/set_vibration failed (the bed went away?)", o_.bed));
    if (!srv.response.success)
      throw std::invalid_argument(fmt::format(
          "parameters ~{0}_frequency_hz = {1}, ~{0}_gamma = {2}: refused by the bed: {3}", which,
          srv.request.frequency_hz, srv.request.gamma, srv.response.status_message));
    ++commands_;
  }
}

// Open mode: one protocol, free now, hold at ~open_switch_s; the bed checks the whole list.
void ManipulationController::validate_open() {
  RunProtocolGoal goal;
  const double now = ros::Time::now().toSec();
  for (const bool hold : {false, true}) {
    VibrationStep st;
    st.at_s = hold ? std::max(0.0, o_.open_switch_s - now) : 0.0;
    st.frequency_hz = hold ? o_.hold_frequency_hz : o_.free_frequency_hz;
    st.gamma = hold ? o_.hold_gamma : o_.free_gamma;
    st.amplitude_m = -1.0;
    st.ramp_s = 0.0;
    st.horizontal_amplitude_m = -1.0;
    st.horizontal_frequency_hz = 0.0;
    goal.steps.push_back(st);
  }
  protocol_->sendGoal(goal);
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(o_.connect_timeout_s);
  while (protocol_->getState() == actionlib::SimpleClientGoalState::PENDING &&
         ros::WallTime::now() < deadline && ros::ok())
    ros::WallDuration(0.01).sleep();
  const auto state = protocol_->getState();
  if (state == actionlib::SimpleClientGoalState::ABORTED ||
      state == actionlib::SimpleClientGoalState::REJECTED) {
    const auto result = protocol_->getResult();
    throw std::invalid_argument(fmt::format(
        "parameters ~free_frequency_hz = {}, ~free_gamma = {} (step 0), ~hold_frequency_hz = {}, "
        "~hold_gamma = {} (step 1): refused by the bed: {}",
        o_.free_frequency_hz, o_.free_gamma, o_.hold_frequency_hz, o_.hold_gamma,
        result ? result->message : state.getText()));
  }
  if (state == actionlib::SimpleClientGoalState::PENDING)
    throw std::runtime_error("the bed did not accept the protocol goal within ~connect_timeout");
  commands_ = 2;
}

ManipulationController::Setting ManipulationController::classify(double f, double gamma) const {
  auto same = [](double a, double b) { return std::abs(a - b) <= 1e-6 * std::max(1.0, b); };
  if (same(f, o_.hold_frequency_hz) && same(gamma, o_.hold_gamma)) return Setting::Hold;
  if (same(f, o_.free_frequency_hz) && same(gamma, o_.free_gamma)) return Setting::Free;
  return Setting::Other;
}

void ManipulationController::on_vibration(const Vibration::ConstPtr& msg) {
  const Setting s = classify(msg->frequency_hz, msg->gamma);
  if ((s == Setting::Free || s == Setting::Hold) &&
      (last_classified_ == Setting::Free || last_classified_ == Setting::Hold) &&
      s != last_classified_ && msg->header.stamp.toSec() > 0.0)
    ++applied_switches_;
  if (s == Setting::Free || s == Setting::Hold) last_classified_ = s;
  applied_ = s;
  applied_changes_ = msg->changes;
}

bool ManipulationController::command(MobilitySwitch::Mode mode, std::string* message) {
  const bool hold = mode == MobilitySwitch::Mode::Hold;
  SetVibration srv;
  srv.request.frequency_hz = hold ? o_.hold_frequency_hz : o_.free_frequency_hz;
  srv.request.gamma = hold ? o_.hold_gamma : o_.free_gamma;
  srv.request.amplitude_m = 0.0;
  srv.request.horizontal_amplitude_m = -1.0;
  srv.request.horizontal_frequency_hz = 0.0;
  ++commands_;
  if (!set_vibration_.call(srv)) {
    *message = "the call failed";
    return false;
  }
  *message = srv.response.status_message;
  return srv.response.success;
}

void ManipulationController::track_hold(HoldTrack& h, bool in_hold, std::optional<double> x) {
  if (!in_hold || !x) {
    h.active = false;
    return;
  }
  if (!h.active) {
    h.active = true;
    h.x_start = h.x_prev = *x;
  }
  h.net += *x - h.x_prev;
  h.x_prev = *x;
  const double dx = *x - h.x_start;
  h.sum_sq += dx * dx;
  ++h.n;
}

void ManipulationController::on_intruders(const IntruderArray::ConstPtr& msg) {
  if (finished_) return;
  const double t = msg->header.stamp.toSec();
  if (t <= last_t_) return;  // a repeated or reordered sample (none expected)
  last_t_ = t;
  ++samples_;
  const IntruderState* a = nullptr;
  const IntruderState* b = nullptr;
  for (const IntruderState& s : msg->intruders) {
    if (!s.present) continue;
    if (s.id == o_.a_id) a = &s;
    if (s.id == o_.b_id) b = &s;
  }
  const double eval_start = o_.duration_s - o_.eval_s;
  const bool in_eval = t >= eval_start - 1e-9;
  const bool in_hold = applied_ == Setting::Hold;
  if (in_hold) ++hold_samples_;
  std::optional<double> xa, xb;
  if (a) {
    ++a_samples_;
    xa = a->x_unwrapped_m;
    const double d = minimum_image(a->x_m, target_m_, geometry_.width_m, geometry_.periodic);
    const bool within = std::abs(d) <= o_.tolerance_d0 * geometry_.d0_m;
    a_final_distance_m_ = d;
    a_final_x_m_ = a->x_m;
    if (within) {
      ++total_in_;
      if (first_reach_s_ < 0.0) first_reach_s_ = t;
    }
    if (in_eval) {
      ++eval_samples_;
      if (within) ++eval_in_;
    }
    if (o_.mode == "closed") {
      // The filtered distance: A's unwrapped x averaged over ~filter_s, then to the target's
      // nearest image.
      const double mean_x = filter_.add(t, a->x_unwrapped_m);
      const double fd = minimum_image(mean_x, target_m_, geometry_.width_m, geometry_.periodic);
      const MobilitySwitch::Mode before = switch_->mode();
      const MobilitySwitch::Mode after = switch_->update(t, fd / geometry_.d0_m);
      if (after != before) {
        std::string message;
        const bool ok = command(after, &message);
        if (!ok) ++refused_;
        ROS_INFO("manipulation_controller: t = %.3f s: A at %.2f d0 from the target: %s (%s)", t,
                 fd / geometry_.d0_m, after == MobilitySwitch::Mode::Hold ? "hold" : "free",
                 ok ? "accepted" : ("REFUSED: " + message).c_str());
      }
    }
  } else {
    filter_.clear();
  }
  if (b) {
    ++b_samples_;
    xb = b->x_unwrapped_m;
    if (!b_first_x_) b_first_x_ = xb;
    b_last_x_ = xb;
  }
  track_hold(a_hold_, in_hold, xa);
  track_hold(b_hold_, in_hold, xb);
  if (t >= o_.duration_s - 0.5 / geometry_.intruder_rate_hz) finish(t);
}

void ManipulationController::finish(double t_end) {
  finished_ = true;
  const double d0 = geometry_.d0_m;
  const double dt = 1.0 / geometry_.intruder_rate_hz;
  // Samples expected in the evaluation window [duration - eval_s, duration].
  const auto expected =
      static_cast<std::uint64_t>(std::floor(o_.eval_s * geometry_.intruder_rate_hz + 1e-9)) + 1;
  const bool covered = eval_samples_ + 1 >= expected;  // one sample of slack at the edges
  const bool success = covered && eval_in_ == eval_samples_ && eval_samples_ > 0;
  auto rms = [&](const HoldTrack& h) {
    return h.n ? std::sqrt(h.sum_sq / static_cast<double>(h.n)) / d0 : std::nan("");
  };
  auto net = [&](const HoldTrack& h) { return h.n ? h.net / d0 : std::nan(""); };
  const double wall_s = (ros::WallTime::now() - wall_start_).toSec();
  std::optional<double> b_net;
  if (b_first_x_ && b_last_x_) b_net = (*b_last_x_ - *b_first_x_) / d0;
  std::vector<std::string> lines = {
      "# vibrobed_manipulation_controller result (docs/manipulation_controller.md)",
      "mode: " + o_.mode,
      fmt::format("seed: {}", seed_),
      "success: " + yes_no(success),
      "duration_s: " + num(o_.duration_s),
      "end_s: " + num(t_end),
      "eval_s: " + num(o_.eval_s),
      "target_x_d0: " + num(o_.target_x_d0),
      "tolerance_d0: " + num(o_.tolerance_d0),
      "release_d0: " + num(o_.release_d0),
      "width_d0: " + num(geometry_.width_m / d0),
      "free_frequency_hz: " + num(o_.free_frequency_hz),
      "free_gamma: " + num(o_.free_gamma),
      "hold_frequency_hz: " + num(o_.hold_frequency_hz),
      "hold_gamma: " + num(o_.hold_gamma),
      "open_switch_s: " + num(o_.open_switch_s),
      "filter_s: " + num(o_.filter_s),
      "enter_debounce_s: " + num(o_.enter_debounce_s),
      "leave_debounce_s: " + num(o_.leave_debounce_s),
      fmt::format("a_id: {}", o_.a_id),
      fmt::format("b_id: {}", o_.b_id),
      fmt::format("samples: {}", samples_),
      fmt::format("eval_samples: {}", eval_samples_),
      fmt::format("eval_samples_expected: {}", expected),
      "a_in_tolerance_eval_s: " + num(static_cast<double>(eval_in_) * dt),
      "a_in_tolerance_eval_fraction: " +
          num(eval_samples_ ? static_cast<double>(eval_in_) / eval_samples_ : std::nan("")),
      "a_in_tolerance_total_s: " + num(static_cast<double>(total_in_) * dt),
      "a_first_reach_s: " + num(first_reach_s_ >= 0.0 ? first_reach_s_ : std::nan("")),
      "a_final_distance_d0: " + num(a_final_distance_m_
                                        ? std::optional<double>(std::abs(*a_final_distance_m_) / d0)
                                        : std::nullopt),
      "a_final_x_d0: " +
          num(a_final_x_m_ ? std::optional<double>(*a_final_x_m_ / d0) : std::nullopt),
      "hold_time_s: " + num(static_cast<double>(hold_samples_) * dt),
      fmt::format("switches: {}", applied_switches_),
      fmt::format("commands: {}", commands_),
      fmt::format("refused: {}", refused_),
      fmt::format("vibration_changes: {}", applied_changes_),
      "a_net_displacement_hold_d0: " + num(net(a_hold_)),
      "a_rms_displacement_hold_d0: " + num(rms(a_hold_)),
      "b_net_displacement_d0: " + num(b_net),
      "b_net_displacement_hold_d0: " + num(net(b_hold_)),
      "b_rms_displacement_hold_d0: " + num(rms(b_hold_)),
      "wall_time_s: " + num(wall_s),
  };
  if (!o_.result_file.empty()) {
    try {
      write_file_atomically(o_.result_file, lines);
    } catch (const std::exception& e) {
      ROS_FATAL("manipulation_controller: %s", e.what());
      exit_code_ = 1;
      ros::shutdown();
      return;
    }
  }
  ROS_INFO(
      "manipulation_controller: %s seed %lu: %s; A in tolerance at %lu of %lu samples of the last "
      "%g s, "
      "final distance %s d0, %d switches, hold %.2f s, B net %s d0 (over the hold %s, RMS %s)",
      o_.mode.c_str(), static_cast<unsigned long>(seed_), success ? "SUCCESS" : "FAILURE",
      static_cast<unsigned long>(eval_in_), static_cast<unsigned long>(eval_samples_), o_.eval_s,
      a_final_distance_m_ ? num(std::abs(*a_final_distance_m_) / d0).c_str() : ".nan",
      applied_switches_, static_cast<double>(hold_samples_) * dt, num(b_net).c_str(),
      num(net(b_hold_)).c_str(), num(rms(b_hold_)).c_str());
  ros::shutdown();
}

}  // namespace vibrobed

// The node's own ~get_loggers service, in place of roscpp's (docs/ros.md, "Logging").
//
// Debian 12's librosconsole 1.14.3 (log4cxx backend, built against log4cxx 1.0) wraps the raw
// LoggerRepository pointer that log4cxx 1.0 returns in a new std::shared_ptr inside
// ros::console::impl::get_loggers, so the first call deletes log4cxx's logger repository and
// the next use of it (the second ~get_loggers, i.e. `rosconsole list` or rqt_logger_level twice,
// or any new logger) dies with SIGSEGV. Every roscpp node of that build has the bug. This
// guard removes roscpp's ~get_loggers and serves the same answer from log4cxx's LogManager,
// which holds the repository properly; ~set_logger_level (roscpp's) is safe and stays.
#pragma once

#include <string>
#include <vector>

#include <ros/ros.h>
#include <roscpp/GetLoggers.h>

namespace vibrobed {

/// The loggers log4cxx knows, with their effective levels as roscpp names them ("debug",
/// "info", "warn", "error", "fatal"; a logger that is off reports "info", as rosconsole does).
std::vector<roscpp::Logger> current_loggers();

/// Owns the replacement ~get_loggers of the node `pnh` belongs to (a private NodeHandle).
/// Construct it after the node has started (after the first NodeHandle) and keep it alive.
class LoggerServices {
 public:
  explicit LoggerServices(ros::NodeHandle& pnh);

 private:
  static bool on_get_loggers(roscpp::GetLoggers::Request&, roscpp::GetLoggers::Response& res);
  ros::ServiceServer get_loggers_;
};

}  // namespace vibrobed

// vibrobed::LoggerServices: the node's own ~get_loggers. See logger_services.hpp.
#include "vibrobed/ros/logger_services.hpp"

#include <stdexcept>

#include <log4cxx/level.h>
#include <log4cxx/logger.h>
#include <log4cxx/logmanager.h>
#include <ros/service_manager.h>

namespace vibrobed {

std::vector<roscpp::Logger> current_loggers() {
  std::vector<roscpp::Logger> out;
  // LogManager::getCurrentLoggers goes through the repository selector's shared_ptr, never
  // through ros::console::get_loggers (which frees the repository, see the header).
  for (const log4cxx::LoggerPtr& logger : log4cxx::LogManager::getCurrentLoggers()) {
    if (!logger) continue;
    roscpp::Logger entry;
    entry.name = logger->getName();
    const log4cxx::LevelPtr level = logger->getEffectiveLevel();
    const int value = level ? level->toInt() : log4cxx::Level::INFO_INT;
    if (value <= log4cxx::Level::DEBUG_INT)
      entry.level = "debug";
    else if (value <= log4cxx::Level::INFO_INT)
      entry.level = "info";
    else if (value <= log4cxx::Level::WARN_INT)
      entry.level = "warn";
    else if (value <= log4cxx::Level::ERROR_INT)
      entry.level = "error";
    else if (value <= log4cxx::Level::FATAL_INT)
      entry.level = "fatal";
    else
      entry.level = "info";  // OFF: reported as rosconsole does
    out.push_back(entry);
  }
  return out;
}

bool LoggerServices::on_get_loggers(roscpp::GetLoggers::Request&,
                                    roscpp::GetLoggers::Response& res) {
  res.loggers = current_loggers();
  return true;
}

LoggerServices::LoggerServices(ros::NodeHandle& pnh) {
  const std::string name = pnh.resolveName("get_loggers");
  // roscpp advertised its own ~get_loggers when the node started; take it down first.
  if (!ros::ServiceManager::instance()->unadvertiseService(name))
    ROS_WARN("vibrobed: roscpp's %s was not advertised", name.c_str());
  get_loggers_ = pnh.advertiseService("get_loggers", &LoggerServices::on_get_loggers);
  if (!get_loggers_) throw std::runtime_error("cannot advertise " + name);
}

}  // namespace vibrobed

#include "parse.hpp"

#include <fmt/core.h>

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace vibrobed::cli {

std::vector<double> parse_list(const std::string& text, const std::string& option) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    std::size_t used = 0;
    double v = 0.0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (item.empty() || used != item.size() || !std::isfinite(v) || v <= 0.0)
      throw std::invalid_argument(fmt::format(
          "--{}: '{}' is not a positive number (expected a comma-separated list like 1,2,4,8)",
          option, item));
    out.push_back(v);
  }
  if (out.empty()) throw std::invalid_argument(fmt::format("--{}: empty list", option));
  return out;
}

namespace {
std::string& recorded_command_line() {
  static std::string s;
  return s;
}
}  // namespace

void set_command_line(int argc, char** argv) {
  std::string& s = recorded_command_line();
  s.clear();
  for (int i = 0; i < argc; ++i) {
    std::string a = argv[i];
    const bool plain =
        !a.empty() &&
        a.find_first_not_of(
            "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789-_./=,:+@%") ==
            std::string::npos;
    if (!plain) {
      std::string q = "'";
      for (char c : a) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
      a = q + "'";
    }
    s += (i ? " " : "") + a;
  }
}

const std::string& command_line() {
  return recorded_command_line();
}

}  // namespace vibrobed::cli

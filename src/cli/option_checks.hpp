// CLI11 validators that refuse what CLI11's own number checks let through (NaN passes
// CLI::PositiveNumber: every comparison with NaN is false) and the parsing of seeds without
// clamping. Each failure is one line naming the value and what is allowed.
#pragma once

#include <fmt/core.h>
#include <CLI/CLI.hpp>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace vibrobed::cli {

/// The whole of `text` as a double, or NaN when it is not one number.
inline double strict_double(const std::string& text) {
  try {
    std::size_t used = 0;
    const double v = std::stod(text, &used);
    return used == text.size() ? v : std::nan("");
  } catch (const std::exception&) {
    return std::nan("");
  }
}

/// A finite number > 0 ("nan", "inf", "0", "-1" refused).
inline const CLI::Validator kFinitePositive(
    [](std::string& s) {
      const double v = strict_double(s);
      return std::isfinite(v) && v > 0.0 ? std::string()
                                         : fmt::format("'{}' is not a finite number > 0", s);
    },
    "FINITE > 0");

/// A finite number >= 0.
inline const CLI::Validator kFiniteNonNegative(
    [](std::string& s) {
      const double v = strict_double(s);
      return std::isfinite(v) && v >= 0.0 ? std::string()
                                          : fmt::format("'{}' is not a finite number >= 0", s);
    },
    "FINITE >= 0");

/// A non-empty path (an empty --out would write into the current folder).
inline const CLI::Validator kNonEmptyPath(
    [](std::string& s) {
      return s.empty() ? std::string("empty path (give a folder or file name)") : std::string();
    },
    "PATH");

/// "--seed": an integer in 0..2^64-1, whole, without sign; throws std::invalid_argument.
inline std::uint64_t parse_seed(const std::string& text, const char* option) {
  std::uint64_t v = 0;
  const char* end = text.data() + text.size();
  const auto r = std::from_chars(text.data(), end, v);
  if (text.empty() || r.ec != std::errc() || r.ptr != end)
    throw std::invalid_argument(
        fmt::format("{}: '{}' is not an integer in 0..18446744073709551615", option, text));
  return v;
}

}  // namespace vibrobed::cli

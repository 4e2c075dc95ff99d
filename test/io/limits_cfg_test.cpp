// cfg/Vibration.cfg is Python (dynamic_reconfigure) and cannot include the C++ limits: this
// test parses it and compares its min/max with vibrobed/core/limits.hpp, so the slider ranges
// and what the engine carries cannot drift apart.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>

#include "vibrobed/core/limits.hpp"

namespace vibrobed {
namespace {

struct CfgParam {
  double default_value = 0.0, min = 0.0, max = 0.0;
};

/// gen.add("name", double_t, level, "description", default, min, max) lines of the cfg.
std::map<std::string, CfgParam> parse_cfg(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  const std::string s = text.str();
  const std::regex add(
      R"re(gen\.add\(\s*"([a-z_]+)"\s*,\s*double_t\s*,\s*[0-9]+\s*,\s*"[^"]*"\s*,\s*([-+0-9.eE]+)\s*,\s*([-+0-9.eE]+)\s*,\s*([-+0-9.eE]+)\s*\))re");
  std::map<std::string, CfgParam> out;
  for (auto it = std::sregex_iterator(s.begin(), s.end(), add); it != std::sregex_iterator();
       ++it) {
    out[(*it)[1]] = {std::stod((*it)[2]), std::stod((*it)[3]), std::stod((*it)[4])};
  }
  return out;
}

TEST(LimitsCfg, VibrationCfgRangesAreTheEngineLimits) {
  const auto cfg = parse_cfg(std::string(VIBROBED_SOURCE_DIR) + "/cfg/Vibration.cfg");
  ASSERT_EQ(cfg.count("frequency_hz"), 1u) << "cfg/Vibration.cfg: no frequency_hz parameter";
  ASSERT_EQ(cfg.count("gamma"), 1u) << "cfg/Vibration.cfg: no gamma parameter";
  EXPECT_EQ(cfg.at("frequency_hz").min, limits::kFrequencyHz.lo);
  EXPECT_EQ(cfg.at("frequency_hz").max, limits::kFrequencyHz.hi);
  EXPECT_EQ(cfg.at("gamma").min, limits::kGamma.lo);
  EXPECT_EQ(cfg.at("gamma").max, limits::kGamma.hi);
  // The defaults are the main scene's and lie inside.
  EXPECT_TRUE(limits::kFrequencyHz.contains(cfg.at("frequency_hz").default_value));
  EXPECT_TRUE(limits::kGamma.contains(cfg.at("gamma").default_value));
}

TEST(LimitsCfg, ParserReadsEveryDoubleParameter) {
  // The parser must not silently miss a line (else the test above could not fail).
  const auto cfg = parse_cfg(std::string(VIBROBED_SOURCE_DIR) + "/cfg/Vibration.cfg");
  EXPECT_EQ(cfg.size(), 3u) << "frequency_hz, gamma, real_time_factor";
  EXPECT_EQ(cfg.count("real_time_factor"), 1u);
}

}  // namespace
}  // namespace vibrobed

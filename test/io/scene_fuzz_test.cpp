// Seeded fuzzing of the scene loader: mutated config files and random bytes either load as a
// valid scene or raise a one-line SceneError; any other exception (or a crash) fails.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "vibrobed/core/scene.hpp"
#include "vibrobed/io/scene_loader.hpp"

#ifdef VIBROBED_HAVE_RAPIDCHECK
#include <fmt/format.h>
#include <rapidcheck.h>
#endif

namespace vibrobed {
namespace {

std::string read_config(const std::string& name) {
  std::ifstream in(std::string(VIBROBED_SOURCE_DIR) + "/config/" + name);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

/// Printable form of a fuzz input for failure messages.
std::string escaped(const std::string& s) {
  std::string out;
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    if (c == '\n') {
      out += "\\n\n";
    } else if (c < 0x20 || c >= 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
    } else {
      out += ch;
    }
  }
  return out;
}

struct Outcome {
  int loaded = 0;
  int rejected = 0;
};

/// Loads `yaml`; a loaded scene must validate and round-trip, an error must be one
/// non-empty line. Anything else is a test failure.
void check_input(const std::string& yaml, Outcome& outcome) {
  try {
    const Scene scene = load_scene_string(yaml, "fuzz.yaml");
    EXPECT_NO_THROW(validate(scene)) << escaped(yaml);
    const std::string written = scene_to_yaml(scene);
    EXPECT_EQ(scene_to_yaml(load_scene_string(written)), written) << escaped(yaml);
    ++outcome.loaded;
  } catch (const SceneError& e) {
    const std::string message = e.what();
    EXPECT_FALSE(message.empty()) << escaped(yaml);
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    EXPECT_EQ(message.rfind("fuzz.yaml", 0), 0u) << message;
    ++outcome.rejected;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not a SceneError: " << e.what() << "\ninput:\n" << escaped(yaml);
  } catch (...) {
    ADD_FAILURE() << "unknown exception\ninput:\n" << escaped(yaml);
  }
}

class Mutator {
 public:
  explicit Mutator(std::uint64_t seed) : rng_(seed) {}

  std::size_t below(std::size_t n) {
    return n == 0 ? 0 : std::uniform_int_distribution<std::size_t>(0, n - 1)(rng_);
  }

  std::string mutate(std::string text) {
    const std::size_t count = 1 + below(4);
    for (std::size_t i = 0; i < count; ++i) text = mutate_once(text);
    return text;
  }

  std::string random_bytes(std::size_t max_length) {
    std::string s(below(max_length + 1), '\0');
    for (char& c : s) c = static_cast<char>(below(256));
    return s;
  }

  /// Random text from YAML's syntax characters and schema words.
  std::string random_yaml(std::size_t tokens) {
    static const std::vector<std::string> pieces = {":",
                                                    " ",
                                                    "  ",
                                                    "\n",
                                                    "- ",
                                                    "{",
                                                    "}",
                                                    "[",
                                                    "]",
                                                    ",",
                                                    "#",
                                                    "&a",
                                                    "*a",
                                                    "!",
                                                    "!!str",
                                                    "?",
                                                    "|",
                                                    ">",
                                                    "'",
                                                    "\"",
                                                    "%",
                                                    "@",
                                                    "`",
                                                    "---",
                                                    "...",
                                                    "~",
                                                    "null",
                                                    "true",
                                                    "1",
                                                    "-1",
                                                    "1e308",
                                                    ".nan",
                                                    "name",
                                                    "vibration",
                                                    "gamma",
                                                    "container",
                                                    "width_d0",
                                                    "granule",
                                                    "count",
                                                    "contact",
                                                    "intruder_granule",
                                                    "mu",
                                                    "collapse",
                                                    "model",
                                                    "tc"};
    std::string s;
    const std::size_t n = below(tokens + 1);
    for (std::size_t i = 0; i < n; ++i) s += pieces[below(pieces.size())];
    return s;
  }

 private:
  static std::vector<std::string> lines(const std::string& text) {
    std::vector<std::string> out;
    std::stringstream in(text);
    for (std::string line; std::getline(in, line);) out.push_back(line);
    return out;
  }

  static std::string join(const std::vector<std::string>& lines) {
    std::string out;
    for (const std::string& line : lines) out += line + "\n";
    return out;
  }

  std::string mutate_once(const std::string& text) {
    static const std::vector<std::string> replacements = {
        "-1",      ".nan",   "NaN",  "nan",   "1e308",   "-1e308",
        "1e400",   "1e-320", "0",    "-0",    "abc",     "\"3\"",
        "[1, 2]",  "{a: 1}", "",     "~",     "true",    "99999999999999999999",
        "0x10",    "1_000",  ".inf", "-.inf", "3.5",     "2",
        "1000000", "tc",     "&x 1", "*x",    "!!str 4", "'"};
    static const std::string garbage = ":{}[]-?#&*!|>'\"%@`,\t\n \\";
    std::vector<std::string> ls = lines(text);
    switch (below(8)) {
      case 0: {  // delete lines
        if (ls.empty()) break;
        const std::size_t first = below(ls.size());
        const std::size_t n = 1 + below(3);
        ls.erase(ls.begin() + static_cast<std::ptrdiff_t>(first),
                 ls.begin() + static_cast<std::ptrdiff_t>(std::min(ls.size(), first + n)));
        return join(ls);
      }
      case 1: {  // swap the values of two lines
        if (ls.size() < 2) break;
        std::string& a = ls[below(ls.size())];
        std::string& b = ls[below(ls.size())];
        const std::size_t ca = a.find(':');
        const std::size_t cb = b.find(':');
        if (ca == std::string::npos || cb == std::string::npos) break;
        const std::string va = a.substr(ca);
        a = a.substr(0, ca) + b.substr(cb);
        b = b.substr(0, cb) + va;
        return join(ls);
      }
      case 2: {  // insert garbage characters
        std::string out = text;
        const std::size_t n = 1 + below(5);
        for (std::size_t i = 0; i < n; ++i) {
          const char c =
              below(4) == 0 ? static_cast<char>(below(256)) : garbage[below(garbage.size())];
          out.insert(below(out.size() + 1), 1, c);
        }
        return out;
      }
      case 3:
      case 4: {  // replace a value by an odd one
        std::vector<std::size_t> candidates;
        for (std::size_t i = 0; i < ls.size(); ++i) {
          const std::size_t colon = ls[i].find(':');
          if (colon != std::string::npos && ls[i].find('#') == std::string::npos &&
              colon + 1 < ls[i].size()) {
            candidates.push_back(i);
          }
        }
        if (candidates.empty()) break;
        std::string& line = ls[candidates[below(candidates.size())]];
        line = line.substr(0, line.find(':') + 1) + " " + replacements[below(replacements.size())];
        return join(ls);
      }
      case 5:  // truncate
        return text.substr(0, below(text.size() + 1));
      case 6: {  // duplicate a line
        if (ls.empty()) break;
        const std::size_t i = below(ls.size());
        ls.insert(ls.begin() + static_cast<std::ptrdiff_t>(i), ls[i]);
        return join(ls);
      }
      case 7: {  // change the indentation of a line
        if (ls.empty()) break;
        std::string& line = ls[below(ls.size())];
        if (below(2) == 0 && !line.empty() && line[0] == ' ') {
          line.erase(0, 1 + below(2));
        } else {
          line.insert(0, std::string(1 + below(3), ' '));
        }
        return join(ls);
      }
    }
    return text;
  }

  std::mt19937_64 rng_;
};

TEST(SceneFuzz, MutatedConfigFiles) {
  const std::vector<std::string> configs = {read_config("main_experiment.yaml"),
                                            read_config("wavelength.yaml")};
  ASSERT_FALSE(configs[0].empty());
  ASSERT_FALSE(configs[1].empty());
  Mutator mutator(0x5ce4e5eedull);
  Outcome outcome;
  for (int i = 0; i < 4000; ++i) {
    check_input(mutator.mutate(configs[static_cast<std::size_t>(i) % configs.size()]), outcome);
    if (::testing::Test::HasFailure()) break;
  }
  std::printf("mutated configs: %d loaded, %d rejected\n", outcome.loaded, outcome.rejected);
  // The mutations must exercise both outcomes.
  EXPECT_GT(outcome.loaded, 200);
  EXPECT_GT(outcome.rejected, 1000);
}

TEST(SceneFuzz, RandomBytesAndYamlNoise) {
  Mutator mutator(20240601);
  Outcome outcome;
  for (int i = 0; i < 1500 && !::testing::Test::HasFailure(); ++i) {
    check_input(mutator.random_bytes(300), outcome);
  }
  for (int i = 0; i < 1500 && !::testing::Test::HasFailure(); ++i) {
    check_input(mutator.random_yaml(40), outcome);
  }
  std::printf("random inputs: %d loaded, %d rejected\n", outcome.loaded, outcome.rejected);
}

TEST(SceneFuzz, RandomOverrides) {
  Mutator mutator(77);
  const std::vector<std::string> keys = scene_keys();
  for (int i = 0; i < 3000; ++i) {
    Scene scene;
    const std::string key =
        mutator.below(10) == 0 ? mutator.random_yaml(3) : keys[mutator.below(keys.size())];
    const std::string value =
        mutator.below(2) == 0 ? mutator.random_yaml(4) : mutator.random_bytes(12);
    try {
      apply_override(scene, key, value);
      validate(scene);
    } catch (const SceneError& e) {
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
    } catch (const std::exception& e) {
      FAIL() << "not a SceneError: " << e.what() << " for " << escaped(key) << "="
             << escaped(value);
    }
  }
}

#ifdef VIBROBED_HAVE_RAPIDCHECK
// For every numeric key, any value either validates (and then round-trips through YAML) or
// raises a SceneError whose message names that key.
TEST(SceneProperty, RandomNumbersValidateOrNameTheKey) {
  // Deterministic unless the caller sets RC_PARAMS (e.g. RC_PARAMS="seed=7").
  setenv("RC_PARAMS", "seed=2718281828 max_success=3000 verbose_progress=0", 0);
  Scene base = load_scene_file(std::string(VIBROBED_SOURCE_DIR) + "/config/main_experiment.yaml");
  std::vector<std::string> keys;
  for (const std::string& key : scene_keys()) {
    if (key != "name" && key != "container.periodic_x" && 
        key != "contact.restitution" && key != "collapse.model") {
      keys.push_back(key);
    }
  }
  const bool ok = rc::check("numeric scene keys validate or name the key", [&] {
    const std::string key = *rc::gen::elementOf(keys);
    const bool periodic = *rc::gen::arbitrary<bool>();
    const std::string text = *rc::gen::oneOf(
        rc::gen::map(rc::gen::arbitrary<double>(), [](double x) { return fmt::format("{}", x); }),
        rc::gen::map(rc::gen::inRange(-4000, 4000),
                     [](int x) { return fmt::format("{}", x / 8.0); }),
        rc::gen::map(rc::gen::arbitrary<std::int64_t>(),
                     [](std::int64_t x) { return fmt::format("{}", x); }),
        rc::gen::map(rc::gen::inRange(-400, 400), [](int x) { return fmt::format("1e{}", x); }),
        rc::gen::element<std::string>("0", "-0", "1", "-1", "nan", "inf", "-inf", "1e-320", "1e308",
                                      "0.5", "2", "3", "29", "30", "1000000"));
    Scene scene = base;
    scene.periodic_x = periodic;
    try {
      apply_override(scene, key, text);
      validate(scene);
    } catch (const SceneError& e) {
      RC_ASSERT(std::string(e.what()).find(key) != std::string::npos);
      return;
    }
    const std::string yaml = scene_to_yaml(scene);
    RC_ASSERT(scene_to_yaml(load_scene_string(yaml)) == yaml);
  });
  EXPECT_TRUE(ok);
}
#endif

}  // namespace
}  // namespace vibrobed

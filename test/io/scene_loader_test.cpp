// Scene files: the config files load, defaults round-trip, every class of bad input gives a
// one-line SceneError naming the key, and command-line overrides work.
#include "vibrobed/io/scene_loader.hpp"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "vibrobed/core/scene.hpp"
#include "vibrobed/core/types.hpp"

namespace vibrobed {
namespace {

const std::string kConfigDir = std::string(VIBROBED_SOURCE_DIR) + "/config/";

void expect_same_contact(const ContactParams& a, const ContactParams& b, const char* what) {
  SCOPED_TRACE(what);
  EXPECT_EQ(a.mu, b.mu);
  EXPECT_EQ(a.beta0, b.beta0);
  EXPECT_EQ(a.e0, b.e0);
}

/// Field by field.
void expect_same_scene(const Scene& a, const Scene& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.width_d0, b.width_d0);
  EXPECT_EQ(a.periodic_x, b.periodic_x);
  EXPECT_EQ(a.ceiling_d0, b.ceiling_d0);
  EXPECT_EQ(a.frequency_hz, b.frequency_hz);
  EXPECT_EQ(a.gamma, b.gamma);
  EXPECT_EQ(a.gravity_mps2, b.gravity_mps2);
  EXPECT_EQ(a.num_granules, b.num_granules);
  EXPECT_EQ(a.granule_diameter_m, b.granule_diameter_m);
  EXPECT_EQ(a.granule_mass_kg, b.granule_mass_kg);
  EXPECT_EQ(a.inertia_factor, b.inertia_factor);
  EXPECT_EQ(a.lattice_spacing_d0, b.lattice_spacing_d0);
  EXPECT_EQ(a.initial_speed_mps, b.initial_speed_mps);
  EXPECT_EQ(a.seed, b.seed);
  expect_same_contact(a.granule_granule, b.granule_granule, "granule_granule");
  expect_same_contact(a.granule_wall, b.granule_wall, "granule_wall");
  EXPECT_EQ(a.intruder_contacts_set, b.intruder_contacts_set);
  expect_same_contact(a.intruder_granule, b.intruder_granule, "intruder_granule");
  expect_same_contact(a.intruder_wall, b.intruder_wall, "intruder_wall");
  EXPECT_EQ(a.v0_mps, b.v0_mps);
  EXPECT_EQ(a.restitution, b.restitution);
  EXPECT_EQ(a.collapse, b.collapse);
  EXPECT_EQ(a.v_crit_mps, b.v_crit_mps);
  EXPECT_EQ(a.tc_s, b.tc_s);
  EXPECT_EQ(a.v_rebound_mps, b.v_rebound_mps);
  EXPECT_EQ(a.jam_clusters, b.jam_clusters);
  EXPECT_EQ(a.tc_smooth, b.tc_smooth);
  EXPECT_EQ(a.rest_speed_mps, b.rest_speed_mps);
  EXPECT_EQ(a.horizontal_amplitude_m, b.horizontal_amplitude_m);
  EXPECT_EQ(a.horizontal_frequency_hz, b.horizontal_frequency_hz);
  EXPECT_EQ(a.horizontal_phase_rad, b.horizontal_phase_rad);
  ASSERT_EQ(a.intruders.size(), b.intruders.size());
  for (std::size_t k = 0; k < a.intruders.size(); ++k) {
    const IntruderSpec &x = a.intruders[k], &y = b.intruders[k];
    EXPECT_EQ(x.insert_time_s, y.insert_time_s);
    EXPECT_EQ(x.diameter_ratio, y.diameter_ratio);
    EXPECT_EQ(x.mass_ratio, y.mass_ratio);
    EXPECT_EQ(x.height_d0, y.height_d0);
    EXPECT_EQ(x.x_d0, y.x_d0);
    EXPECT_EQ(x.replaces, y.replaces);
    EXPECT_EQ(x.inertia_factor, y.inertia_factor);
    ASSERT_EQ(x.granule_contact.has_value(), y.granule_contact.has_value());
    if (x.granule_contact) {
      EXPECT_EQ(x.granule_contact->mu, y.granule_contact->mu);
      EXPECT_EQ(x.granule_contact->beta0, y.granule_contact->beta0);
      EXPECT_EQ(x.granule_contact->e0, y.granule_contact->e0);
    }
    EXPECT_EQ(x.wall_contact.has_value(), y.wall_contact.has_value());
  }
  ASSERT_EQ(a.protocol.size(), b.protocol.size());
  for (std::size_t k = 0; k < a.protocol.size(); ++k) {
    const ProtocolStep &x = a.protocol[k], &y = b.protocol[k];
    EXPECT_EQ(x.at_s, y.at_s);
    EXPECT_EQ(x.frequency_hz, y.frequency_hz);
    EXPECT_EQ(x.gamma, y.gamma);
    EXPECT_EQ(x.amplitude_m, y.amplitude_m);
    EXPECT_EQ(x.ramp_s, y.ramp_s);
    EXPECT_EQ(x.horizontal_amplitude_m, y.horizontal_amplitude_m);
    EXPECT_EQ(x.horizontal_frequency_hz, y.horizontal_frequency_hz);
  }
  EXPECT_EQ(a.duration_s, b.duration_s);
  EXPECT_EQ(a.floor_tolerance_m, b.floor_tolerance_m);
  EXPECT_EQ(a.max_events_per_disk_per_ms, b.max_events_per_disk_per_ms);
  EXPECT_EQ(a.intruder_rate_hz, b.intruder_rate_hz);
  EXPECT_EQ(a.bed_state_rate_hz, b.bed_state_rate_hz);
}

/// The SceneError message of loading `yaml`; fails the test when it loads.
std::string load_error(const std::string& yaml, std::string* key = nullptr) {
  try {
    load_scene_string(yaml, "test.yaml");
  } catch (const SceneError& e) {
    if (key != nullptr) *key = e.key();
    return e.what();
  }
  ADD_FAILURE() << "loaded without error:\n" << yaml;
  return "";
}

std::string validate_error(const Scene& scene) {
  try {
    validate(scene);
  } catch (const SceneError& e) {
    return e.what();
  }
  ADD_FAILURE() << "validated without error";
  return "";
}

// ---------------------------------------------------------------------------------------
// Config files

TEST(SceneConfig, MainExperimentIsTheDefaultsWithTheIntruder) {
  const Scene scene = load_scene_file(kConfigDir + "main_experiment.yaml");
  Scene expected;
  expected.intruders.assign(1, IntruderSpec{});
  expect_same_scene(scene, expected);
  EXPECT_NO_THROW(validate(scene));
  EXPECT_EQ(scene.intruders.at(0).diameter_ratio, 15);
  EXPECT_EQ(scene.intruders.at(0).mass_ratio, 1);
  EXPECT_EQ(scene.intruders.at(0).insert_time_s, 0.6);
  EXPECT_EQ(scene.intruders.at(0).height_d0, 40);
  EXPECT_TRUE(scene.periodic_x);
}

TEST(SceneConfig, WavelengthScene) {
  const Scene scene = load_scene_file(kConfigDir + "wavelength.yaml");
  Scene expected;
  expected.name = "wavelength";
  expected.width_d0 = 100;
  expected.periodic_x = false;
  expected.num_granules = 600;
  expected.duration_s = 10;
  expect_same_scene(scene, expected);
  EXPECT_TRUE(scene.intruders.empty());
  EXPECT_NO_THROW(validate(scene));
}

TEST(SceneConfig, EveryKeyIsInBothFiles) {
  for (const char* file : {"main_experiment.yaml", "wavelength.yaml"}) {
    SCOPED_TRACE(file);
    const YAML::Node root = YAML::LoadFile(kConfigDir + file);
    std::ifstream in(kConfigDir + file);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    for (const std::string& key : scene_keys()) {
      if (key.rfind("contact.intruder_", 0) == 0) {
        // Documented, commented out: their presence would set intruder_contacts_set.
        const std::string map = key.substr(8, key.find('.', 8) - 8);
        EXPECT_NE(text.find("# " + map + ":"), std::string::npos) << key;
        continue;
      }
      YAML::Node node = YAML::Clone(root);
      std::size_t start = 0;
      while (true) {
        const std::size_t dot = key.find('.', start);
        node = node[key.substr(start, dot - start)];
        if (!node) break;
        if (dot == std::string::npos) break;
        start = dot + 1;
      }
      EXPECT_TRUE(node && node.IsScalar()) << key << " missing in " << file;
    }
  }
}

// ---------------------------------------------------------------------------------------
// Round trips

TEST(SceneRoundTrip, Defaults) {
  const Scene defaults;
  const std::string yaml = scene_to_yaml(defaults);
  expect_same_scene(load_scene_string(yaml), defaults);
  EXPECT_EQ(scene_to_yaml(load_scene_string(yaml)), yaml);
}

TEST(SceneRoundTrip, EveryFieldChanged) {
  Scene s;
  s.name = "odd \"name\" with \\ and: colon";
  s.width_d0 = 41.25;
  s.periodic_x = false;
  s.ceiling_d0 = 123.456789012345678;
  s.frequency_hz = 17.3;
  s.gamma = 2.0 / 3.0;
  s.gravity_mps2 = 9.80665;
  s.num_granules = 77;
  s.granule_diameter_m = 1.1e-3;
  s.granule_mass_kg = 3.3e-6;
  s.inertia_factor = 0.4;
  s.lattice_spacing_d0 = 1.7;
  s.initial_speed_mps = 0;
  s.seed = 18446744073709551615ull;
  s.granule_granule = {0.1, -0.3, 0.35};
  s.granule_wall = {0.15, 0.2, 0.25};
  s.intruder_contacts_set = true;
  s.intruder_granule = {0.05, 0.5, 0.1};
  s.intruder_wall = {0.3, -1, 0.9};
  s.v0_mps = 0.5;
  s.restitution = RestitutionModel::Constant;
  s.collapse = CollapseModel::VCrit;
  s.v_crit_mps = 0;
  s.tc_s = 0;
  s.horizontal_amplitude_m = 2e-3;
  s.horizontal_frequency_hz = 7.5;
  s.horizontal_phase_rad = -0.25;
  IntruderSpec a{0.25, 7.5, 2.5, 33.3};
  IntruderSpec b = a;
  b.x_d0 = 4.25;
  b.replaces = ReplaceRule::Random;
  b.inertia_factor = 0.875;
  b.granule_contact = ContactParams{0.7, -0.5, 0.25};
  b.wall_contact = ContactParams{0.1, 0.0, 1.0};
  s.intruders = {a, b};
  ProtocolStep p1;
  p1.at_s = 0.5;
  p1.frequency_hz = 12.5;
  p1.ramp_s = 0.25;
  ProtocolStep p2;
  p2.at_s = 1.0;
  p2.amplitude_m = 1e-4;
  p2.horizontal_amplitude_m = 0.0;
  s.protocol = {p1, p2};
  s.duration_s = 1e-3;
  s.floor_tolerance_m = 1e-6;
  s.max_events_per_disk_per_ms = 1e9;
  s.intruder_rate_hz = 1e6;
  s.bed_state_rate_hz = 0.1;
  ASSERT_NO_THROW(validate(s));
  expect_same_scene(load_scene_string(scene_to_yaml(s)), s);
  s.name = "caf\xc3\xa9 \xe2\x82\xac 'x' #1";
  expect_same_scene(load_scene_string(scene_to_yaml(s)), s);
}

TEST(SceneRoundTrip, UnsetIntruderContactsAreNotWritten) {
  Scene s;
  s.granule_granule.mu = 0.5;
  s.intruder_granule.mu = 0.5;  // mirrors the granule values, as the loader leaves it
  const std::string yaml = scene_to_yaml(s);
  EXPECT_EQ(yaml.find("intruder_granule:"), std::string::npos);
  expect_same_scene(load_scene_string(yaml), s);
}

TEST(SceneLoad, EmptyAndCommentOnlyGiveDefaults) {
  expect_same_scene(load_scene_string(""), Scene{});
  expect_same_scene(load_scene_string("# nothing here\n\n"), Scene{});
  expect_same_scene(load_scene_string("---\n"), Scene{});
  expect_same_scene(load_scene_string("output:\nrun:\n"), Scene{});
}

TEST(SceneLoad, OverridesOnlyThePresentKeys) {
  const Scene s = load_scene_string("vibration:\n  gamma: 2.5\ngranule: {count: +100}\n");
  Scene expected;
  expected.gamma = 2.5;
  expected.num_granules = 100;
  expect_same_scene(s, expected);
}

TEST(SceneLoad, YamlSpellings) {
  EXPECT_FALSE(load_scene_string("container: {periodic_x: no}").periodic_x);
  EXPECT_FALSE(load_scene_string("container: {periodic_x: False}").periodic_x);
  EXPECT_EQ(load_scene_string("intruder: {enabled: yes}").intruders.size(), 1u);
  EXPECT_EQ(load_scene_string("vibration: {gamma: !!float 3}").gamma, 3.0);
  EXPECT_EQ(load_scene_string("vibration: {gamma: .5}").gamma, 0.5);
  EXPECT_EQ(load_scene_string("vibration: {gamma: 5.}").gamma, 5.0);
  EXPECT_EQ(load_scene_string("name: 'quoted'").name, "quoted");
  EXPECT_EQ(load_scene_string("name: 123").name, "123");
  EXPECT_EQ(load_scene_string("collapse: {model: \"vcrit\"}").collapse, CollapseModel::VCrit);
  EXPECT_EQ(load_scene_string("contact: {restitution: constant}").restitution,
            RestitutionModel::Constant);
  EXPECT_EQ(load_scene_string("vibration: &v {gamma: 2}\n").gamma, 2.0);
}

// ---------------------------------------------------------------------------------------
// Intruder contact maps

TEST(SceneIntruderContacts, AbsentMapsMirrorTheGranuleValues) {
  const Scene s =
      load_scene_string("contact:\n  granule_granule: {mu: 0.3}\n  granule_wall: {e0: 0.1}\n");
  EXPECT_FALSE(s.intruder_contacts_set);
  EXPECT_EQ(s.intruder_granule.mu, 0.3);
  EXPECT_EQ(s.intruder_wall.e0, 0.1);
}

TEST(SceneIntruderContacts, OneMapSetsTheFlagAndMissingKeysCopyGranuleValues) {
  // intruder_granule before granule_granule: the order in the file does not matter.
  const Scene s = load_scene_string(
      "contact:\n"
      "  intruder_granule: {e0: 0.1}\n"
      "  granule_granule: {mu: 0.3, beta0: 0.5}\n"
      "  granule_wall: {mu: 0.7}\n");
  EXPECT_TRUE(s.intruder_contacts_set);
  expect_same_contact(s.intruder_granule, ContactParams{0.3, 0.5, 0.1}, "intruder_granule");
  expect_same_contact(s.intruder_wall, ContactParams{0.7, 0.0, 0.2}, "intruder_wall");
}

TEST(SceneIntruderContacts, EmptyMapCountsAsPresent) {
  const Scene s = load_scene_string("contact:\n  intruder_wall:\n");
  EXPECT_TRUE(s.intruder_contacts_set);
  expect_same_contact(s.intruder_wall, Scene{}.granule_wall, "intruder_wall");
}

// ---------------------------------------------------------------------------------------
// Bad input: one line, names the key

struct BadCase {
  const char* yaml;
  const char* key;                   ///< SceneError::key(); "" when about no key
  std::vector<const char*> needles;  ///< substrings of the message
};

class SceneBadInput : public ::testing::TestWithParam<BadCase> {};

TEST_P(SceneBadInput, OneLineErrorNamingTheKey) {
  const BadCase& c = GetParam();
  std::string key;
  const std::string message = load_error(c.yaml, &key);
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  EXPECT_EQ(message.rfind("test.yaml", 0), 0u) << message;
  EXPECT_EQ(key, c.key) << message;
  if (*c.key != '\0') {
    EXPECT_NE(message.find(c.key), std::string::npos) << message;
  }
  for (const char* needle : c.needles) {
    EXPECT_NE(message.find(needle), std::string::npos) << "'" << needle << "' not in: " << message;
  }
}

const BadCase kBadCases[] = {
    // unknown keys
    {"gama: 3\n", "gama", {"test.yaml:1: gama: unknown key, did you mean vibration.gamma?"}},
    {"vibration:\n  gama: 3\n",
     "vibration.gama",
     {"test.yaml:2: vibration.gama: unknown key, did you mean vibration.gamma?",
      "allowed in vibration: frequency_hz, gamma, gravity_mps2"}},
    {"vibration: {frequency: 3}", "vibration.frequency", {"did you mean vibration.frequency_hz"}},
    {"granule: {diameter_d0: 1}", "granule.diameter_d0", {"did you mean granule.diameter_m"}},
    {"vibration: {count: 3}", "vibration.count", {"did you mean granule.count"}},
    {"preset: fast", "preset", {"unknown key", "allowed at the top level: name, container"}},
    {"contact: {granule_granule: {mu: 1, e: 0.3}}",
     "contact.granule_granule.e",
     {"did you mean contact.granule_granule.e0"}},
    {"? [a, b]\n: 1\n", "", {"keys must be names"}},
    // wrong types
    {"vibration: {gamma: abc}",
     "vibration.gamma",
     {"vibration.gamma: expected a number, got \"abc\" (allowed: a finite number in [0, 20])"}},
    {"vibration: {gamma: \"3\"}", "vibration.gamma", {"got the string \"3\""}},
    {"vibration: {gamma: {a: 1}}", "vibration.gamma", {"expected a number, got a map"}},
    {"granule: {count: [1, 2]}", "granule.count", {"expected an integer, got a list"}},
    {"granule: {count: 1.5}", "granule.count", {"expected an integer, got \"1.5\""}},
    {"granule: {count: 1e3}", "granule.count", {"expected an integer"}},
    {"granule: {count: 99999999999}", "granule.count", {"out of range"}},
    {"initial: {seed: -1}", "initial.seed", {"expected an integer"}},
    {"initial: {seed: 0x10}", "initial.seed", {"expected an integer"}},
    {"container: {periodic_x: maybe}", "container.periodic_x", {"expected true or false"}},
    {"container: {periodic_x: \"true\"}", "container.periodic_x", {"the string"}},
    {"collapse: {model: foo}", "collapse.model", {"expected vcrit or tc, got \"foo\""}},
    {"collapse: {jam_clusters: 1}", "collapse.jam_clusters", {"expected true or false"}},
    {"collapse: {tc_smooth: yes please}", "collapse.tc_smooth", {"expected true or false"}},
    {"contact: {restitution: linear}",
     "contact.restitution",
     {"expected velocity_dependent or constant"}},
    {"vibration: 3\n", "vibration", {"expected a map of keys, got a scalar"}},
    {"contact: [1]\n", "contact", {"expected a map of keys, got a list"}},
    {"name: [a]", "name", {"expected a string, got a list"}},
    {"vibration:\n  gamma:\n", "vibration.gamma", {"test.yaml:2: vibration.gamma: missing value"}},
    {"vibration: {gamma: !custom 3}", "vibration.gamma", {"unsupported YAML tag"}},
    // NaN, inf, overflow
    {"vibration: {gamma: .nan}", "vibration.gamma", {".nan is not a finite number"}},
    {"vibration: {gamma: NaN}", "vibration.gamma", {"not a finite number"}},
    {"vibration: {frequency_hz: .inf}", "vibration.frequency_hz", {"not a finite number"}},
    {"vibration: {frequency_hz: -.Inf}", "vibration.frequency_hz", {"not a finite number"}},
    {"vibration: {frequency_hz: 1e400}", "vibration.frequency_hz", {"out of the range"}},
    // ranges (validate)
    {"vibration:\n  frequency_hz: -3\n",
     "vibration.frequency_hz",
     {"test.yaml:2: vibration.frequency_hz = -3: must be a finite number in [1, 500]"}},
    {"granule: {diameter_m: -1}",
     "granule.diameter_m",
     {"granule.diameter_m = -1: must be a finite number in [1e-06, 1]"}},
    {"granule: {count: 0}", "granule.count", {"granule.count = 0: must be an integer in [1,"}},
    {"granule: {count: 5000}",
     "granule.count",
     {"granule.count = 5000: more disks than fit the box (at most 1455 with these settings"}},
    {"granule: {inertia_factor: 0}", "granule.inertia_factor", {"in (0, 1]"}},
    {"container: {width_d0: 2}", "container.width_d0", {"container.width_d0 = 2: must be"}},
    {"container: {ceiling_d0: 5}",
     "container.ceiling_d0",
     {"container.ceiling_d0 = 5: must be > A/d0 + 1.5"}},
    {"initial: {lattice_spacing_d0: 1}",
     "initial.lattice_spacing_d0",
     {"must be a finite number > 1"}},
    {"initial: {lattice_spacing_d0: 31}",
     "initial.lattice_spacing_d0",
     {"at least one lattice column"}},
    {"initial: {speed_mps: -0.1}", "initial.speed_mps", {">= 0"}},
    {"contact: {granule_wall: {beta0: 1.5}}",
     "contact.granule_wall.beta0",
     {"contact.granule_wall.beta0 = 1.5: must be a finite number in [-1, 1]"}},
    {"contact: {granule_granule: {mu: -0.1}}", "contact.granule_granule.mu", {"in [0, 10]"}},
    {"contact: {intruder_wall: {e0: -1}}", "contact.intruder_wall.e0", {"in [0, 1]"}},
    {"contact: {restitution: constant, granule_granule: {e0: 1.5}}",
     "contact.granule_granule.e0",
     {"with contact.restitution = constant"}},
    {"contact: {v0_mps: 0}", "contact.v0_mps", {"> 0"}},
    {"collapse: {tc_s: 0}",
     "collapse.tc_s",
     {"collapse.tc_s = 0: must be a finite number > 0 with collapse.model = tc"}},
    {"collapse: {v_crit_mps: -1e-6}", "collapse.v_crit_mps", {">= 0"}},
    {"intruder: {enabled: true, diameter_ratio: 30}",
     "intruder.diameter_ratio",
     {"the intruder must fit the box", "container.width_d0 - 1 = 29"}},
    {"container: {periodic_x: false}\nintruder: {enabled: true, diameter_ratio: 30}",
     "intruder.diameter_ratio",
     {"must be < container.width_d0 = 30"}},
    {"intruder: {enabled: true, height_d0: 10}",
     "intruder.height_d0",
     {"the intruder must start above the floor"}},
    {"intruder: {enabled: true, height_d0: 195}",
     "intruder.height_d0",
     {"the intruder must start below the ceiling"}},
    {"intruder: {mass_ratio: 0}", "intruder.mass_ratio", {"in [0.001, 10000]"}},
    {"intruder: {insert_time_s: -1}", "intruder.insert_time_s", {">= 0"}},
    {"run: {duration_s: 0}", "run.duration_s", {"> 0"}},
    {"numerics: {floor_tolerance_m: 1e-3}", "numerics.floor_tolerance_m", {"in (0, 1e-06]"}},
    {"numerics: {floor_tolerance_m: 0}", "numerics.floor_tolerance_m", {"in (0, 1e-06]"}},
    {"numerics: {max_events_per_disk_per_ms: 0}",
     "numerics.max_events_per_disk_per_ms",
     {"in [1, 1e+09]"}},
    {"output: {intruder_rate_hz: 0}", "output.intruder_rate_hz", {"in (0, 1e+06]"}},
    {"output: {bed_state_rate_hz: -30}", "output.bed_state_rate_hz", {"in (0, 1e+06]"}},
    {"name: \"\"", "name", {"name = \"\": must be a non-empty"}},
    {"name: \"a\\nb\"", "name", {"\\x0a"}},
    {"vibration: {frequency_hz: 1}",
     "container.ceiling_d0",
     {"vibration.gamma", "vibration.frequency_hz", "granule.diameter_m"}},
    // structure
    {"- a\n- b\n", "", {"top level must be a map of sections, got a list"}},
    {"hello\n", "", {"top level must be a map of sections, got a scalar"}},
    {"vibration: {gamma: 3\n", "", {"test.yaml:", "invalid YAML"}},
    {"vibration:\n  gamma: 3\n gravity_mps2: 9.8\n", "", {"test.yaml:3:", "invalid YAML"}},
    {"vibration:\n  gamma: 3\n  gamma: 4\n",
     "vibration.gamma",
     {"test.yaml:3: vibration.gamma: duplicate key"}},
    {"name: a\n---\nname: b\n", "", {"test.yaml:2: more than one YAML document"}},
    {",", "", {"test.yaml:1:1: invalid YAML: unexpected \",\""}},
    {", name: x", "", {"invalid YAML"}},
    {"- a\n,\n", "", {"test.yaml:2:1: invalid YAML"}},
    {"a: *undefined\n", "", {"invalid YAML"}},
    {"[[[[[[[[[[", "", {"invalid YAML"}},
};

INSTANTIATE_TEST_SUITE_P(AllClasses, SceneBadInput, ::testing::ValuesIn(kBadCases));

TEST(SceneBadInput, DeepNestingIsAnErrorNotACrash) {
  const std::string deep = std::string(100000, '[') + std::string(100000, ']');
  EXPECT_THROW(load_scene_string(deep), SceneError);
  std::string block;
  for (int i = 0; i < 3000; ++i) block += "- ";
  EXPECT_THROW(load_scene_string(block + "x\n"), SceneError);
}

TEST(SceneBadInput, TooLargeInput) {
  const std::string big = "name: x\n" + std::string(2 << 20, '#');
  EXPECT_NE(load_error(big).find("too large"), std::string::npos);
}

TEST(SceneBadInput, AllowedBoundaryValues) {
  EXPECT_NO_THROW(load_scene_string("collapse: {v_crit_mps: 0}"));
  EXPECT_NO_THROW(load_scene_string("collapse: {model: vcrit, tc_s: 0}"));
  EXPECT_NO_THROW(load_scene_string("vibration: {gamma: 0}"));
  EXPECT_NO_THROW(load_scene_string("granule: {count: 1455}"));
  EXPECT_NO_THROW(load_scene_string("granule: {count: 1}"));
  EXPECT_NO_THROW(load_scene_string("container: {width_d0: 3}\ngranule: {count: 97}"));
  EXPECT_NO_THROW(load_scene_string("intruder: {enabled: true, diameter_ratio: 29}"));
  EXPECT_NO_THROW(load_scene_string("intruder: {enabled: false, diameter_ratio: 300}"));
  EXPECT_NO_THROW(
      load_scene_string("container: {periodic_x: false}\nintruder: {enabled: true, "
                        "diameter_ratio: 29.5}"));
  EXPECT_NO_THROW(load_scene_string("numerics: {floor_tolerance_m: 1e-6}"));
  EXPECT_NO_THROW(load_scene_string("contact: {granule_granule: {beta0: -1}}"));
  EXPECT_NO_THROW(load_scene_string("contact: {granule_granule: {e0: 1}}"));
}

// ---------------------------------------------------------------------------------------
// Files

TEST(SceneFile, UnreadableFiles) {
  try {
    load_scene_file("/nonexistent/dir/scene.yaml");
    FAIL();
  } catch (const SceneError& e) {
    EXPECT_EQ(std::string(e.what()),
              "/nonexistent/dir/scene.yaml: cannot read scene file: No such file or directory");
  }
  try {
    load_scene_file(kConfigDir);
    FAIL();
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("is a directory"), std::string::npos) << e.what();
  }
}

TEST(SceneFile, ErrorsNameTheFileAndLine) {
  const std::string path = ::testing::TempDir() + "vibrobed_scene_loader_test.yaml";
  {
    std::ofstream out(path);
    out << "name: x\nvibration:\n  gamma: 3.6\n  frequency_hz: -3\n";
  }
  try {
    load_scene_file(path);
    FAIL();
  } catch (const SceneError& e) {
    EXPECT_EQ(std::string(e.what()),
              path + ":4: vibration.frequency_hz = -3: must be a finite number in [1, 500]");
    EXPECT_EQ(e.key(), "vibration.frequency_hz");
  }
  std::remove(path.c_str());
}

// ---------------------------------------------------------------------------------------
// validate() directly

TEST(SceneValidate, Amplitude) {
  const Scene s;
  EXPECT_NEAR(s.amplitude_m(), 3.6 * 9.8 / std::pow(2 * kPi * 10, 2), 1e-15);
  EXPECT_NEAR(s.amplitude_m(), 8.9365e-3, 1e-7);  // 5.96 d0
}

TEST(SceneValidate, DefaultsAreValid) {
  EXPECT_NO_THROW(validate(Scene{}));
}

TEST(SceneValidate, LatticeCapacity) {
  // 15 columns; rows fit while A/d0 + 1 + (rows - 1) 2 + 0.5 < 200, A/d0 = 5.958: 97 rows.
  Scene s;
  s.num_granules = 1455;
  EXPECT_NO_THROW(validate(s));
  s.num_granules = 1456;
  EXPECT_NE(validate_error(s).find("(at most 1455 with these settings"), std::string::npos);
  s = Scene{};
  s.width_d0 = 3;  // one column of spacing 2
  s.num_granules = 97;
  EXPECT_NO_THROW(validate(s));
  s.num_granules = 98;
  EXPECT_NE(validate_error(s).find("granule.count = 98: more disks than fit the box (at most 97"),
            std::string::npos);
}

TEST(SceneValidate, InvalidEnumsAndNames) {
  Scene s;
  s.collapse = static_cast<CollapseModel>(7);
  EXPECT_NE(validate_error(s).find("collapse.model = 7"), std::string::npos);
  s = Scene{};
  s.restitution = static_cast<RestitutionModel>(-1);
  EXPECT_NE(validate_error(s).find("contact.restitution = -1"), std::string::npos);
  s = Scene{};
  s.name = "caf\xc3\xa9 \xe2\x82\xac";  // UTF-8 is fine
  EXPECT_NO_THROW(validate(s));
  s.name = "bad \xff";
  EXPECT_NE(validate_error(s).find("name = "), std::string::npos);
  s.name = std::string(300, 'x');
  EXPECT_NE(validate_error(s).find("at most 256 bytes"), std::string::npos);
}

TEST(SceneValidate, ExtremeValuesDoNotOverflow) {
  Scene s;
  s.gamma = 1e308;
  s.gravity_mps2 = 1e308;
  EXPECT_NE(validate_error(s).find("vibration.gamma"), std::string::npos);
  s = Scene{};
  s.width_d0 = 1e5;
  s.lattice_spacing_d0 = 1.0000001;
  s.num_granules = 100000;  // limits::kMaxGranules
  EXPECT_NO_THROW(validate(s));
  s.lattice_spacing_d0 = 1e300;
  EXPECT_NE(validate_error(s).find("initial.lattice_spacing_d0"), std::string::npos);
}

TEST(SceneValidate, IntruderForTheService) {
  const Scene s;
  IntruderSpec spec;
  EXPECT_NO_THROW(validate_intruder(s, spec));
  spec.diameter_ratio = 29.5;
  try {
    validate_intruder(s, spec);
    FAIL();
  } catch (const SceneError& e) {
    EXPECT_EQ(e.key(), "intruder.diameter_ratio");
  }
}

// ---------------------------------------------------------------------------------------
// Command-line overrides

TEST(SceneOverride, SetsValues) {
  Scene s;
  apply_override(s, "vibration.gamma", "4");
  apply_override(s, "granule.count", "200");
  apply_override(s, "container.periodic_x", "false");
  apply_override(s, "collapse.model", "vcrit");
  apply_override(s, "contact.restitution", "constant");
  apply_override(s, "name", "my run");
  apply_override(s, "initial.seed", "18446744073709551615");
  apply_override(s, " run.duration_s ", " 1e1 ");
  EXPECT_EQ(s.gamma, 4);
  EXPECT_EQ(s.num_granules, 200);
  EXPECT_FALSE(s.periodic_x);
  EXPECT_EQ(s.collapse, CollapseModel::VCrit);
  EXPECT_EQ(s.restitution, RestitutionModel::Constant);
  EXPECT_EQ(s.name, "my run");
  EXPECT_EQ(s.seed, 18446744073709551615ull);
  EXPECT_EQ(s.duration_s, 10);
  EXPECT_NO_THROW(validate(s));
}

TEST(SceneOverride, RejectsUnknownKeysAndBadValuesAndKeepsTheScene) {
  Scene s;
  const auto message = [&s](const std::string& key, const std::string& value) -> std::string {
    try {
      apply_override(s, key, value);
    } catch (const SceneError& e) {
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
      return e.what();
    }
    ADD_FAILURE() << key << "=" << value << " accepted";
    return "";
  };
  EXPECT_NE(message("vibration.gama", "4")
                .find("--set vibration.gama: unknown key, did you mean vibration.gamma?"),
            std::string::npos);
  EXPECT_NE(message("gamma", "4").find("did you mean vibration.gamma?"), std::string::npos);
  EXPECT_NE(message("vibration", "4").find("is a section"), std::string::npos);
  EXPECT_NE(message("vibration.gamma", "abc").find("vibration.gamma: expected a number"),
            std::string::npos);
  EXPECT_NE(message("vibration.gamma", "nan").find("not a finite number"), std::string::npos);
  EXPECT_NE(message("vibration.gamma", "").find("missing value"), std::string::npos);
  EXPECT_NE(message("granule.count", "12.5").find("granule.count"), std::string::npos);
  EXPECT_NE(message("collapse.model", "TC").find("collapse.model"), std::string::npos);
  expect_same_scene(s, Scene{});
}

TEST(SceneOverride, IntruderContactsFollowTheLoaderRules) {
  Scene s;
  apply_override(s, "contact.granule_granule.mu", "0.5");
  EXPECT_FALSE(s.intruder_contacts_set);
  EXPECT_EQ(s.intruder_granule.mu, 0.5);  // mirrored
  apply_override(s, "contact.intruder_wall.e0", "0.1");
  EXPECT_TRUE(s.intruder_contacts_set);
  expect_same_contact(s.intruder_granule, s.granule_granule, "intruder_granule");
  expect_same_contact(s.intruder_wall, ContactParams{0.2, 0.0, 0.1}, "intruder_wall");
  apply_override(s, "contact.granule_granule.mu", "0.7");
  EXPECT_EQ(s.intruder_granule.mu, 0.5);  // set: no longer mirrored
  expect_same_scene(load_scene_string(scene_to_yaml(s)), s);
}

TEST(SceneOverride, ApplyOverridesValidatesAtTheEnd) {
  Scene s;
  // Each alone is invalid or would be; together valid.
  apply_overrides(s, {"container.width_d0=100", "granule.count=3000", "container.ceiling_d0=300"});
  EXPECT_EQ(s.num_granules, 3000);
  Scene t;
  EXPECT_THROW(apply_overrides(t, {"granule.count=5000"}), SceneError);
  EXPECT_THROW(apply_overrides(t, {"granule.count"}), SceneError);
  expect_same_scene(t, Scene{});
}

TEST(SceneKeys, SchemaKeys) {
  const std::vector<std::string> keys = scene_keys();
  EXPECT_EQ(keys.size(), 43u);  // 41 + collapse.jam_clusters and collapse.tc_smooth (issue 9)
  EXPECT_EQ(keys.front(), "name");
  EXPECT_EQ(keys.back(), "output.bed_state_rate_hz");
}

}  // namespace
}  // namespace vibrobed

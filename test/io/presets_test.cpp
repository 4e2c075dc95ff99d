// Accuracy presets (include/vibrobed/io/presets.hpp): the names, the refusal of unknown names,
// and that a preset changes only accuracy knobs, never the physics of the scene.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "vibrobed/core/engine.hpp"
#include "vibrobed/io/presets.hpp"
#include "vibrobed/io/scene_loader.hpp"

namespace vibrobed {
namespace {

TEST(Presets, NamesInOrder) {
  EXPECT_EQ(preset_names(), (std::vector<std::string>{"accurate", "default", "fast", "realtime"}));
}

TEST(Presets, UnknownNameListsTheAllowedOnes) {
  Scene s;
  for (const std::string& name :
       std::vector<std::string>{"", "Accurate", "slow", std::string(300, 'x')}) {
    try {
      apply_preset(s, name);
      FAIL() << "accepted \"" << name << "\"";
    } catch (const SceneError& e) {
      EXPECT_EQ(e.key(), "preset");
      const std::string what = e.what();
      for (const std::string& n : preset_names())
        EXPECT_NE(what.find(n), std::string::npos) << what;
      EXPECT_LT(what.size(), 200u) << "long names are cut";
    }
  }
}

TEST(Presets, DefaultIsTheEngineDefaults) {
  Scene s;
  s.tc_s = 1.0;  // anything
  s.collapse = CollapseModel::VCrit;
  apply_preset(s, "default");
  EXPECT_EQ(scene_to_yaml(s), scene_to_yaml(Scene{}));
}

// Only collapse.*, numerics.floor_tolerance_m and the watchdog may differ.
TEST(Presets, ChangeOnlyAccuracyKnobs) {
  const Scene base = load_scene_file(std::string(VIBROBED_SOURCE_DIR) + "/config/wavelength.yaml");
  for (const std::string& name : preset_names()) {
    Scene s = base;
    apply_preset(s, name);
    EXPECT_NO_THROW(validate(s)) << name;
    Scene back = s;
    back.collapse = base.collapse;
    back.v_crit_mps = base.v_crit_mps;
    back.tc_s = base.tc_s;
    back.v_rebound_mps = base.v_rebound_mps;
    back.floor_tolerance_m = base.floor_tolerance_m;
    back.max_events_per_disk_per_ms = base.max_events_per_disk_per_ms;
    EXPECT_EQ(scene_to_yaml(back), scene_to_yaml(base)) << name << " changed the physics";
    const PresetValues v = preset_values(name);
    EXPECT_EQ(s.tc_s, v.tc_s) << name;
    EXPECT_EQ(s.v_rebound_mps, v.v_rebound_mps) << name;
    EXPECT_NE(describe_preset(name).find("collapse.tc_s="), std::string::npos);
  }
}

// A preset applied, then an override: the override wins (the command line's order).
TEST(Presets, OverridesAfterThePresetWin) {
  Scene s;
  apply_preset(s, "realtime");
  apply_overrides(s, {"collapse.tc_s=2e-5"});
  EXPECT_EQ(s.tc_s, 2e-5);
  EXPECT_EQ(s.v_rebound_mps, preset_values("realtime").v_rebound_mps);
}

// Every preset runs the paper's main scene through its first landing.
TEST(Presets, EveryPresetRunsTheFirstLanding) {
  for (const std::string& name : preset_names()) {
    Scene s;
    s.intruders.clear();
    apply_preset(s, name);
    Engine e(s);
    EXPECT_NO_THROW(e.advance_to(0.4)) << name;
  }
}

}  // namespace
}  // namespace vibrobed

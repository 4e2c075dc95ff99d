// The manipulation controller's pure helpers (include/vibrobed/ros/manipulation_controller.hpp):
// the switching rule with its hysteresis and debouncing, the minimum-image distance, the
// moving mean, the scene parser (on the bed's own scene_to_yaml output format) and the atomic
// result file.
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "vibrobed/ros/manipulation_controller.hpp"

using vibrobed::MobilitySwitch;

TEST(ManipulationHelpers, MinimumImageIsTheNearestPeriodicImage) {
  const double w = 60.0;
  EXPECT_DOUBLE_EQ(vibrobed::minimum_image(50.0, 45.0, w, true), 5.0);
  EXPECT_DOUBLE_EQ(vibrobed::minimum_image(2.0, 58.0, w, true), 4.0);  // across the seam
  EXPECT_DOUBLE_EQ(vibrobed::minimum_image(58.0, 2.0, w, true), -4.0);
  EXPECT_DOUBLE_EQ(vibrobed::minimum_image(15.0, 45.0, w, true), -30.0);  // half a box
  EXPECT_DOUBLE_EQ(vibrobed::minimum_image(130.0, 5.0, w, true), 5.0);    // unwrapped input
  EXPECT_DOUBLE_EQ(vibrobed::minimum_image(2.0, 58.0, w, false), -56.0);  // side walls
  for (double x = -200.0; x < 200.0; x += 0.37) {
    const double d = vibrobed::minimum_image(x, 45.0, w, true);
    EXPECT_GE(d, -w / 2);
    EXPECT_LT(d, w / 2);
    const double k = (x - 45.0 - d) / w;  // differs from x - target by a whole number of boxes
    EXPECT_NEAR(k, std::round(k), 1e-9);
  }
}

TEST(ManipulationHelpers, SwitchEntersWithinToleranceLeavesBeyondReleaseAfterDebounce) {
  MobilitySwitch s(7.5, 10.0, 0.2, 0.2);
  double t = 0.0;
  auto step = [&](double d) { return s.update(t += 0.01, d); };
  EXPECT_EQ(step(20.0), MobilitySwitch::Mode::Free);
  // 0.15 s within tolerance, then out: no switch (debounce)
  for (int i = 0; i < 15; ++i) EXPECT_EQ(step(7.0), MobilitySwitch::Mode::Free);
  EXPECT_EQ(step(8.0), MobilitySwitch::Mode::Free);
  // 0.2 s within: hold (the 21st sample, 0.2 s after the first of the run)
  for (int i = 0; i < 20; ++i) EXPECT_EQ(step(-7.5), MobilitySwitch::Mode::Free) << i;
  EXPECT_EQ(step(-7.5), MobilitySwitch::Mode::Hold);
  EXPECT_EQ(s.switches(), 1);
  // between tolerance and release: stays in hold however long
  for (int i = 0; i < 500; ++i) EXPECT_EQ(step(9.9), MobilitySwitch::Mode::Hold);
  // beyond release for 0.2 s: free
  for (int i = 0; i < 20; ++i) EXPECT_EQ(step(10.5), MobilitySwitch::Mode::Hold);
  EXPECT_EQ(step(-10.5), MobilitySwitch::Mode::Free);
  EXPECT_EQ(s.switches(), 2);
  // no debounce: at once
  MobilitySwitch fast(7.5, 7.5, 0.0, 0.0);
  EXPECT_EQ(fast.update(0.0, 7.5), MobilitySwitch::Mode::Hold);
  EXPECT_EQ(fast.update(0.01, 7.6), MobilitySwitch::Mode::Free);
  // the demo's defaults: enter at once, leave after 0.2 s beyond release
  MobilitySwitch demo(7.5, 10.0, 0.0, 0.2);
  EXPECT_EQ(demo.update(0.99, 7.6), MobilitySwitch::Mode::Free);
  EXPECT_EQ(demo.update(1.00, 7.4), MobilitySwitch::Mode::Hold);
  EXPECT_EQ(demo.update(1.01, 10.1), MobilitySwitch::Mode::Hold);
  EXPECT_EQ(demo.update(1.10, 10.1), MobilitySwitch::Mode::Hold);
  EXPECT_EQ(demo.update(1.20, 9.9), MobilitySwitch::Mode::Hold);  // back inside release: reset
  EXPECT_EQ(demo.update(1.30, 10.1), MobilitySwitch::Mode::Hold);
  EXPECT_EQ(demo.update(1.49, 10.1), MobilitySwitch::Mode::Hold);
  EXPECT_EQ(demo.update(1.50, 10.1), MobilitySwitch::Mode::Free);
}

TEST(ManipulationHelpers, WindowMeanAveragesTheLastWindow) {
  vibrobed::WindowMean m(0.1);
  EXPECT_DOUBLE_EQ(m.add(0.00, 1.0), 1.0);
  EXPECT_DOUBLE_EQ(m.add(0.05, 3.0), 2.0);
  // at t = 0.12 the sample at 0 is older than 0.1 s: mean of 3 and 5
  EXPECT_DOUBLE_EQ(m.add(0.12, 5.0), 4.0);
  m.clear();
  EXPECT_DOUBLE_EQ(m.add(1.0, -2.0), -2.0);
  vibrobed::WindowMean none(0.0);  // window 0: the sample itself
  none.add(0.0, 1.0);
  EXPECT_DOUBLE_EQ(none.add(0.01, 9.0), 9.0);
}

TEST(ManipulationHelpers, SceneGeometryFromTheBedsSceneYaml) {
  // The layout of io::scene_to_yaml (the bed's ~run_info scene_yaml), shortened.
  const std::string yaml =
      "# vibrobed scene\nname: demo  # Scene name\n\ncontainer:\n  width_d0: 60  # W\n"
      "  periodic_x: true  # p\n\ngranule:\n  count: 360  # N\n  diameter_m: 0.0015  # d0\n"
      "\noutput:\n  intruder_rate_hz: 100  # r\n  bed_state_rate_hz: 30  # r\n"
      "\nintruders:  # inserted at insert_time_s; ids 0, 1, ...\n"
      "  - {insert_time_s: 0.6, diameter_ratio: 11, mass_ratio: 8, height_d0: 40, x_d0: 15}\n"
      "  - {insert_time_s: 0.8, diameter_ratio: 3, mass_ratio: 1, height_d0: 40, x_d0: 45}\n";
  const vibrobed::SceneGeometry g = vibrobed::parse_scene_geometry(yaml);
  EXPECT_DOUBLE_EQ(g.d0_m, 0.0015);
  EXPECT_DOUBLE_EQ(g.width_m, 0.09);
  EXPECT_TRUE(g.periodic);
  EXPECT_DOUBLE_EQ(g.intruder_rate_hz, 100.0);
  ASSERT_EQ(g.insert_time_s.size(), 2u);
  EXPECT_DOUBLE_EQ(g.insert_time_s[1], 0.8);
  try {
    vibrobed::parse_scene_geometry(
        "container: {periodic_x: true}\ngranule: {diameter_m: 0.0015}\n");
    FAIL() << "no error for a scene without width";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("width_d0"), std::string::npos) << e.what();
  }
}

TEST(ManipulationHelpers, ResultFileIsWrittenWholeOrNotAtAll) {
  char dir[] = "/tmp/vibrobed_manip_test.XXXXXX";
  ASSERT_NE(mkdtemp(dir), nullptr);
  const std::string path = std::string(dir) + "/result.yaml";
  vibrobed::write_file_atomically(path, {"mode: closed", "success: true"});
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  EXPECT_EQ(s.str(), "mode: closed\nsuccess: true\n");
  // A folder that does not exist: an error naming the file, nothing left behind.
  const std::string bad = std::string(dir) + "/missing/result.yaml";
  try {
    vibrobed::write_file_atomically(bad, {"mode: open"});
    FAIL() << "no error for a missing folder";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("missing/result.yaml"), std::string::npos) << e.what();
  }
  std::remove(path.c_str());
  EXPECT_EQ(rmdir(dir), 0) << "a tmp file was left in " << dir;
}

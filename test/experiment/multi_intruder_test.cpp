// Several intruders and vibration protocols in the trial files and the analysis: a trial of a
// 2-intruder scene with a one-step protocol records both ids and every vibration change at
// its simulated time; H5MD (and bags, in the ROS build) give every id back; `analyze` gives
// the same per-id and per-segment results from both formats, finds the protocol's segments
// with f and Gamma taken from the recorded vibration (a live change that the start-up scene
// does not know included), and leaves the per-type tables as they were.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "test_util.hpp"
#include "vibrobed/experiment/analyze.hpp"
#include "vibrobed/experiment/bag_check.hpp"
#include "vibrobed/experiment/ensemble.hpp"
#include "vibrobed/experiment/h5md_trajectory.hpp"
#include "vibrobed/experiment/run_summary.hpp"
#include "vibrobed/experiment/sampling.hpp"
#include "vibrobed/io/scene_loader.hpp"
#ifdef VIBROBED_WITH_BAG
#include <rosbag/bag.h>

#include "vibrobed/bag/bag_trajectory.hpp"
#include "vibrobed/bag/legacy_messages.hpp"
#include "vibrobed/ros/converters.hpp"
#endif

namespace vibrobed::experiment {
namespace {

namespace fs = std::filesystem;
using test_support::scratch_path;

constexpr double kPi = 3.14159265358979323846;

/// 2 intruders (ids 0 and 1, inserted at 0.05 s and 0.08 s) in a 16 d0 box of 40 granules,
/// 0.45 s, and one protocol step at 0.2 s to f = 12 Hz, Gamma = 3 (applied at the floor's next
/// mean crossing, 0.225 s: y_f = -A cos(2 pi 10 t) is 0 at t = 0.025 + 0.05 k).
EnsembleSpec two_intruder_spec() {
  EnsembleSpec spec;
  Scene& s = spec.base;
  s.name = "two_intruders";
  s.width_d0 = 16;
  s.num_granules = 40;
  s.ceiling_d0 = 60;
  IntruderSpec a;
  a.diameter_ratio = 3;
  a.height_d0 = 20;
  a.x_d0 = 4;
  a.insert_time_s = 0.05;
  IntruderSpec b = a;
  b.diameter_ratio = 2;
  b.mass_ratio = 2;
  b.x_d0 = 12;
  b.insert_time_s = 0.08;
  s.intruders = {a, b};
  ProtocolStep step;
  step.at_s = 0.2;
  step.frequency_hz = 12.0;
  step.gamma = 3.0;
  s.protocol = {step};
  s.intruder_rate_hz = 100;
  spec.scene_file = "two.yaml";
  spec.duration_s = 0.45;
  spec.diameters = {3};
  spec.masses = {1};
  spec.trials_per_type = 3;
  spec.master_seed = 5;
  return spec;
}

std::vector<TrialRecord> run_trials(const EnsembleSpec& spec) {
  std::vector<TrialRecord> out;
  for (const TrialSpec& t : plan_trials(spec, ".h5")) out.push_back(run_intruder_trial(spec, t));
  return out;
}

const std::vector<TrialRecord>& trials() {
  static const std::vector<TrialRecord> t = run_trials(two_intruder_spec());
  return t;
}

/// Every present sample of a file by id, in time order.
std::map<int, std::vector<IntruderSample>> by_id(const std::vector<IntruderSample>& samples) {
  std::map<int, std::vector<IntruderSample>> m;
  for (const IntruderSample& s : samples)
    if (s.present) m[s.id].push_back(s);
  return m;
}

std::map<int, std::vector<IntruderSample>> by_id(const std::vector<IntruderFrame>& frames) {
  std::vector<IntruderSample> all;
  for (const IntruderFrame& f : frames)
    all.insert(all.end(), f.intruders.begin(), f.intruders.end());
  return by_id(all);
}

/// Every field equal; times to `t_tol` (bags stamp in integer nanoseconds).
void expect_same_samples(const std::map<int, std::vector<IntruderSample>>& want,
                         const std::map<int, std::vector<IntruderSample>>& got, double t_tol) {
  ASSERT_EQ(want.size(), got.size());
  for (const auto& [id, w] : want) {
    SCOPED_TRACE("id " + std::to_string(id));
    ASSERT_TRUE(got.count(id));
    const std::vector<IntruderSample>& g = got.at(id);
    ASSERT_EQ(w.size(), g.size());
    for (std::size_t i = 0; i < w.size(); ++i) {
      SCOPED_TRACE(i);
      EXPECT_NEAR(g[i].t_s, w[i].t_s, t_tol);
      EXPECT_EQ(g[i].id, id);
      EXPECT_EQ(g[i].x_m, w[i].x_m);
      EXPECT_EQ(g[i].x_unwrapped_m, w[i].x_unwrapped_m);
      EXPECT_EQ(g[i].y_m, w[i].y_m);
      EXPECT_EQ(g[i].vx_mps, w[i].vx_mps);
      EXPECT_EQ(g[i].vy_mps, w[i].vy_mps);
      EXPECT_EQ(g[i].theta_rad, w[i].theta_rad);
      EXPECT_EQ(g[i].omega_radps, w[i].omega_radps);
      EXPECT_EQ(g[i].diameter_ratio, w[i].diameter_ratio);
      EXPECT_EQ(g[i].mass_ratio, w[i].mass_ratio);
      EXPECT_EQ(g[i].bottom_height_m, w[i].bottom_height_m);
      EXPECT_NEAR(g[i].inserted_at_s, w[i].inserted_at_s, t_tol);
      EXPECT_EQ(g[i].trial, w[i].trial);
    }
  }
}

void expect_same_vibration(const std::vector<VibrationRecord>& want,
                           const std::vector<VibrationRecord>& got, double t_tol) {
  ASSERT_EQ(want.size(), got.size());
  for (std::size_t i = 0; i < want.size(); ++i) {
    SCOPED_TRACE(i);
    EXPECT_NEAR(got[i].t_s, want[i].t_s, t_tol);
    EXPECT_EQ(got[i].state.frequency_hz, want[i].state.frequency_hz);
    EXPECT_EQ(got[i].state.gamma, want[i].state.gamma);
    EXPECT_EQ(got[i].state.amplitude_m, want[i].state.amplitude_m);
    EXPECT_EQ(got[i].state.horizontal_amplitude_m, want[i].state.horizontal_amplitude_m);
    EXPECT_EQ(got[i].state.horizontal_frequency_hz, want[i].state.horizontal_frequency_hz);
    EXPECT_EQ(got[i].state.ramping, want[i].state.ramping);
    EXPECT_EQ(got[i].state.protocol_step, want[i].state.protocol_step);
    EXPECT_EQ(got[i].state.protocol_steps, want[i].state.protocol_steps);
    EXPECT_EQ(got[i].state.changes, want[i].state.changes);
  }
}

/// The rows of a CSV written by analysis::write_*_csv: header names -> column of strings.
std::vector<std::map<std::string, std::string>> read_csv(const fs::path& p) {
  std::ifstream in(p);
  EXPECT_TRUE(in) << p;
  std::string line;
  std::vector<std::string> names;
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string x;
    while (std::getline(ss, x, ',')) f.push_back(x);
    if (names.empty()) {
      names = f;
      continue;
    }
    EXPECT_EQ(f.size(), names.size()) << line;
    std::map<std::string, std::string> row;
    for (std::size_t i = 0; i < f.size() && i < names.size(); ++i) row[names[i]] = f[i];
    rows.push_back(row);
  }
  return rows;
}

double num(const std::map<std::string, std::string>& row, const std::string& key) {
  EXPECT_TRUE(row.count(key)) << key;
  return row.count(key) ? std::stod(row.at(key)) : std::nan("");
}

AnalyzeOptions analyze_options(const fs::path& in, const fs::path& out) {
  AnalyzeOptions opt;
  opt.inputs = {in.string()};
  opt.out = out.string();
  opt.fit_start_s = 0.02;
  opt.fit_end_s = 0.3;
  opt.bootstrap = 50;
  opt.min_trials = 1;
  return opt;
}

/// The H5MD backend, registered (analyze finds readers by extension in the registry).
const StorageBackend& h5() {
  static const StorageBackend b = [] {
    register_h5md_backend();
    return backend("h5md");
  }();
  return b;
}

void write_all(const StorageBackend& b, const fs::path& dir, const std::vector<TrialRecord>& ts) {
  fs::create_directories(dir);
  for (std::size_t i = 0; i < ts.size(); ++i)
    b.make_writer()->write(dir / ("trial_" + std::to_string(i) + b.extension), ts[i]);
}

TEST(MultiIntruder, ATrialRecordsEveryIntruderAndEveryVibrationChangeAtItsTime) {
  const TrialRecord& t = trials().front();
  const auto ids = by_id(t.frames);
  ASSERT_EQ(ids.size(), 2u);
  EXPECT_NEAR(ids.at(0).front().diameter_ratio, 3.0, 1e-12);
  EXPECT_NEAR(ids.at(1).front().diameter_ratio, 2.0, 1e-12);
  EXPECT_EQ(ids.at(1).front().mass_ratio, 2.0);
  EXPECT_GE(ids.at(1).front().inserted_at_s, 0.08);
  EXPECT_GT(ids.at(1).front().inserted_at_s, ids.at(0).front().inserted_at_s);
  // From the first insertion to the end at 100 Hz; id 1 from its own insertion on.
  EXPECT_EQ(t.frames.size(), t.samples.size());
  EXPECT_EQ(ids.at(0).size(), t.frames.size());
  EXPECT_LT(ids.at(1).size(), ids.at(0).size());
  for (const IntruderFrame& f : t.frames) {
    EXPECT_TRUE(std::isfinite(f.floor_y_m));
    EXPECT_GE(f.intruders.size(), 1u);
  }
  // The samples of ~intruder/state are the first intruder's.
  for (std::size_t i = 0; i < t.samples.size(); ++i) EXPECT_EQ(t.samples[i].id, 0);
  // Start, the protocol step at 0.2 s (nothing moves yet), the floor's change at 0.225 s.
  ASSERT_EQ(t.vibration.size(), 3u);
  EXPECT_EQ(t.vibration[0].t_s, 0.0);
  EXPECT_EQ(t.vibration[0].state.frequency_hz, 10.0);
  EXPECT_NEAR(t.vibration[0].state.gamma, 3.6, 1e-12);
  EXPECT_EQ(t.vibration[0].state.changes, 0u);
  EXPECT_NEAR(t.vibration[1].t_s, 0.2, 1e-12);
  EXPECT_EQ(t.vibration[1].state.protocol_step, 0);
  EXPECT_EQ(t.vibration[1].state.frequency_hz, 10.0);
  EXPECT_NEAR(t.vibration[2].t_s, 0.225, 1e-9);
  EXPECT_EQ(t.vibration[2].state.frequency_hz, 12.0);
  EXPECT_NEAR(t.vibration[2].state.gamma, 3.0, 1e-12);
  EXPECT_EQ(t.vibration[2].state.changes, 2u);
  // The floor recorded in the frames follows the new vibration after the change.
  const double A = t.vibration[2].state.amplitude_m, w = 2.0 * kPi * 12.0;
  const IntruderFrame& last = t.frames.back();
  EXPECT_NEAR(last.floor_y_m, -A * std::cos(w * (last.t_s - 0.225) + kPi / 2.0), 1e-9);
}

TEST(MultiIntruder, RecordingTheVibrationDoesNotChangeTheTrajectory) {
  Scene s = two_intruder_spec().base;
  s.seed = 9;
  Engine plain(s), watched(s), sampled(s);
  plain.advance_to(0.4);
  std::vector<std::pair<double, VibrationState>> log;
  advance_recording_vibration(watched, 0.4, log);
  for (int k = 1; k <= 40; ++k) sampled.advance_to(0.01 * k);
  EXPECT_EQ(watched.state_hash(), plain.state_hash());
  EXPECT_EQ(sampled.state_hash(), plain.state_hash());
  EXPECT_EQ(log.size(), 3u);
  EXPECT_EQ(log.back().second.changes, plain.vibration().changes);
}

TEST(MultiIntruder, H5mdRoundTripsEveryIdAndTheVibration) {
  const fs::path dir = scratch_path("vibrobed_multi_h5");
  fs::create_directories(dir);
  const TrialRecord& t = trials().front();
  h5md_backend().make_writer()->write(dir / "t.h5", t);
  const TrajectoryFile f = h5md_backend().make_reader()->read(dir / "t.h5");
  expect_same_samples(by_id(t.frames), by_id(f.samples), 0.0);
  expect_same_vibration(t.vibration, f.vibration, 0.0);
  // An id the scene does not list is refused with the file's name, and leaves no file.
  TrialRecord bad = t;
  bad.frames.back().intruders.back().id = 7;
  try {
    h5md_backend().make_writer()->write(dir / "bad.h5", bad);
    FAIL() << "id 7 written";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("intruder id 7"), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
  }
  EXPECT_FALSE(fs::exists(dir / "bad.h5"));
  EXPECT_FALSE(fs::exists(dir / "bad.h5.tmp"));
  fs::remove_all(dir);
}

#ifdef VIBROBED_WITH_BAG
const StorageBackend& bag() {
  static const StorageBackend b = [] {
    bag::register_bag_backend();
    return backend("bag");
  }();
  return b;
}

TEST(MultiIntruder, BagRoundTripsEveryIdAndTheVibrationAndPassesTheStructuralCheck) {
  const fs::path dir = scratch_path("vibrobed_multi_bag");
  fs::create_directories(dir);
  const TrialRecord& t = trials().front();
  bag().make_writer()->write(dir / "t.bag", t);
  const BagCheck c = check_bag_structure(dir / "t.bag");
  EXPECT_TRUE(c.ok) << c.reason;
  const TrajectoryFile f = bag().make_reader()->read(dir / "t.bag");
  expect_same_samples(by_id(t.frames), by_id(f.samples), 1e-9);
  expect_same_vibration(t.vibration, f.vibration, 1e-9);
  fs::remove_all(dir);
}

TEST(MultiIntruder, BagsOfEarlierVersionsWithoutIdsAreStillRead) {
  // A trial as versions before intruder ids wrote it: ~run_info and ~intruder/state in the old
  // definition (no id field, its own md5sum), no ~intruders, no ~vibration.
  const fs::path dir = scratch_path("vibrobed_multi_v1");
  fs::create_directories(dir);
  const TrialRecord& t = trials().front();
  {
    rosbag::Bag b(dir.string() + "/old.bag", rosbag::bagmode::Write);
    const ros::Time t0 = to_ros_time(t.inserted_at_s);
    b.write("/vibrobed/run_info", t0, make_run_info(t.scene_file, t.scene_yaml, t.seed, t0));
    for (const IntruderSample& s : t.samples) {
      bag::IntruderStateV1 m;
      m.header.stamp = to_ros_time(s.t_s);
      m.present = s.present;
      m.trial = s.trial;
      m.x_m = s.x_m;
      m.x_unwrapped_m = s.x_unwrapped_m;
      m.y_m = s.y_m;
      m.vx_mps = s.vx_mps;
      m.vy_mps = s.vy_mps;
      m.theta_rad = s.theta_rad;
      m.omega_radps = s.omega_radps;
      m.diameter_ratio = s.diameter_ratio;
      m.mass_ratio = s.mass_ratio;
      m.bottom_height_m = s.bottom_height_m;
      m.inserted_at_s = s.inserted_at_s;
      b.write("/vibrobed/intruder/state", m.header.stamp, m);
    }
  }
  EXPECT_TRUE(check_bag_structure(dir / "old.bag").ok);
  const TrajectoryFile f = bag().make_reader()->read(dir / "old.bag");
  EXPECT_TRUE(f.vibration.empty());
  std::map<int, std::vector<IntruderSample>> want;
  want[0] = t.samples;
  expect_same_samples(want, by_id(f.samples), 1e-9);
  fs::remove_all(dir);
}

TEST(MultiIntruder, AnalyzeGivesTheSamePerIdAndPerSegmentResultsFromBagsAndH5md) {
  const fs::path dir = scratch_path("vibrobed_multi_formats");
  write_all(h5(), dir / "h5", trials());
  write_all(bag(), dir / "bag", trials());
  analyze_ensemble(analyze_options(dir / "h5", dir / "an_h5"));
  analyze_ensemble(analyze_options(dir / "bag", dir / "an_bag"));
  for (const char* csv : {"diffusion_by_id.csv", "msd_by_id.csv", "diffusion_by_segment.csv",
                          "msd_by_segment.csv", "diffusion.csv", "msd.csv"}) {
    SCOPED_TRACE(csv);
    const auto a = read_csv(dir / "an_h5" / csv), b = read_csv(dir / "an_bag" / csv);
    ASSERT_EQ(a.size(), b.size());
    ASSERT_GT(a.size(), 0u);
    for (std::size_t i = 0; i < a.size(); ++i) {
      ASSERT_EQ(a[i].size(), b[i].size());
      for (const auto& [key, value] : a[i]) {
        const double x = std::stod(value), y = std::stod(b[i].at(key));
        // Bags stamp in integer nanoseconds, H5MD keeps the double: 1e-9 relative.
        if (!std::isfinite(x)) {
          EXPECT_EQ(value, b[i].at(key)) << key;  // nan, inf
        } else {
          EXPECT_NEAR(x, y, 1e-9 * std::max(std::abs(x), 1e-12) + 1e-15) << key << " row " << i;
        }
      }
    }
  }
  const auto ids = read_csv(dir / "an_bag" / "diffusion_by_id.csv");
  ASSERT_EQ(ids.size(), 2u);
  EXPECT_EQ(num(ids[0], "id"), 0.0);
  EXPECT_EQ(num(ids[1], "id"), 1.0);
  fs::remove_all(dir);
}
#endif

TEST(MultiIntruder, AnalyzeGivesMsdAndDPerIdAndPerType) {
  const fs::path dir = scratch_path("vibrobed_multi_ids");
  write_all(h5(), dir / "h5", trials());
  analyze_ensemble(analyze_options(dir / "h5", dir / "an"));
  const auto ids = read_csv(dir / "an" / "diffusion_by_id.csv");
  ASSERT_EQ(ids.size(), 2u);
  EXPECT_EQ(num(ids[0], "id"), 0.0);
  EXPECT_NEAR(num(ids[0], "diameter_ratio"), 3.0, 1e-12);
  EXPECT_EQ(num(ids[0], "mass_ratio"), 1.0);
  EXPECT_EQ(num(ids[1], "id"), 1.0);
  EXPECT_NEAR(num(ids[1], "diameter_ratio"), 2.0, 1e-12);
  EXPECT_EQ(num(ids[1], "mass_ratio"), 2.0);
  for (const auto& r : ids) {
    EXPECT_EQ(num(r, "trials"), 3.0);
    EXPECT_TRUE(std::isfinite(num(r, "D_m2ps")));
    EXPECT_GT(num(r, "D_stderr_m2ps"), 0.0);
    EXPECT_GT(num(r, "mean_bottom_height_m"), 0.0);
  }
  // Each id is its own type here: the per-type D is the per-id D (one fit of the same
  // trajectories; only the bootstrap seeds differ).
  const auto types = read_csv(dir / "an" / "diffusion.csv");
  ASSERT_EQ(types.size(), 2u);
  std::map<double, double> type_D;
  for (const auto& r : types) type_D[num(r, "mass_ratio")] = num(r, "D_m2ps");
  for (const auto& r : ids) EXPECT_EQ(type_D.at(num(r, "mass_ratio")), num(r, "D_m2ps"));
  // msd_by_id: one curve per id, starting at t = 0 with MSD 0.
  const auto msd = read_csv(dir / "an" / "msd_by_id.csv");
  std::set<std::string> curves;
  for (const auto& r : msd) curves.insert(r.at("id"));
  EXPECT_EQ(curves.size(), 2u);
  EXPECT_EQ(num(msd.front(), "t_s"), 0.0);
  EXPECT_EQ(num(msd.front(), "msd_m2"), 0.0);
  fs::remove_all(dir);
}

TEST(MultiIntruder, PerSegmentAnalysisTakesTheSegmentsAndFAndGammaFromTheRecordedVibration) {
  const fs::path dir = scratch_path("vibrobed_multi_segments");
  write_all(h5(), dir / "h5", trials());
  analyze_ensemble(analyze_options(dir / "h5", dir / "an"));
  const auto seg = read_csv(dir / "an" / "diffusion_by_segment.csv");
  // 2 segments x 2 intruder types: [0, 0.225) at 10 Hz, Gamma 3.6; [0.225, end) at 12 Hz, 3.
  ASSERT_EQ(seg.size(), 4u);
  std::map<int, int> rows_per_segment;
  for (const auto& r : seg) {
    const int k = static_cast<int>(num(r, "segment"));
    ++rows_per_segment[k];
    EXPECT_EQ(num(r, "from_run_info"), 0.0);
    EXPECT_EQ(num(r, "ramping"), 0.0);
    EXPECT_EQ(num(r, "trials"), 3.0);
    EXPECT_TRUE(std::isfinite(num(r, "D_m2ps"))) << k;
    if (k == 0) {
      EXPECT_EQ(num(r, "t_start_s"), 0.0);
      EXPECT_NEAR(num(r, "t_end_s"), 0.225, 1e-9);
      EXPECT_EQ(num(r, "frequency_hz"), 10.0);
      EXPECT_NEAR(num(r, "gamma"), 3.6, 1e-12);
      // The fit window is cut at the longest piece (0.05 .. 0.22 s: 0.17 s).
      EXPECT_LT(num(r, "fit_t_end_s"), 0.18);
    } else {
      EXPECT_EQ(k, 1);
      EXPECT_NEAR(num(r, "t_start_s"), 0.225, 1e-9);
      EXPECT_TRUE(std::isinf(num(r, "t_end_s")));
      EXPECT_EQ(num(r, "frequency_hz"), 12.0);
      EXPECT_NEAR(num(r, "gamma"), 3.0, 1e-12);
    }
  }
  EXPECT_EQ(rows_per_segment, (std::map<int, int>{{0, 2}, {1, 2}}));
  // Each segment's MSD starts at 0 at the intruder's first sample in it.
  for (const auto& r : read_csv(dir / "an" / "msd_by_segment.csv"))
    if (num(r, "t_s") == 0.0) EXPECT_EQ(num(r, "msd_m2"), 0.0);
  fs::remove_all(dir);
}

TEST(MultiIntruder, ALiveChangeTheStartUpSceneDoesNotKnowMakesItsOwnSegment) {
  // A node recording: the scene (run_info) says 10 Hz throughout, ~vibration says 15 Hz from
  // 0.3 s (a ~set_vibration call). Without ~vibration, one segment from run_info.
  const fs::path dir = scratch_path("vibrobed_multi_live");
  TrialRecord t = trials().front();
  Scene scene = load_scene_string(t.scene_yaml);
  scene.protocol.clear();
  t.scene_yaml = scene_to_yaml(scene);
  t.vibration.resize(1);
  VibrationRecord live = t.vibration[0];
  live.t_s = 0.3;
  live.state.frequency_hz = 15.0;
  live.state.gamma = 4.0;
  live.state.changes = 1;
  t.vibration.push_back(live);
  fs::create_directories(dir / "live");
  h5md_backend().make_writer()->write(dir / "live" / "t.h5", t);
  analyze_ensemble(analyze_options(dir / "live", dir / "an_live"));
  const auto seg = read_csv(dir / "an_live" / "diffusion_by_segment.csv");
  ASSERT_EQ(seg.size(), 4u);  // 2 segments x 2 ids
  std::set<double> f;
  for (const auto& r : seg) {
    f.insert(num(r, "frequency_hz"));
    if (num(r, "segment") == 1.0) {
      EXPECT_NEAR(num(r, "t_start_s"), 0.3, 1e-12);
      EXPECT_EQ(num(r, "gamma"), 4.0);
    }
  }
  EXPECT_EQ(f, (std::set<double>{10.0, 15.0}));

  // The same file without ~vibration, its scene with the protocol: one segment, from run_info,
  // and the report says why.
  TrialRecord old = trials().front();
  old.vibration.clear();
  fs::create_directories(dir / "old");
  h5md_backend().make_writer()->write(dir / "old" / "t.h5", old);
  analyze_ensemble(analyze_options(dir / "old", dir / "an_old"));
  const auto one = read_csv(dir / "an_old" / "diffusion_by_segment.csv");
  ASSERT_EQ(one.size(), 2u);
  for (const auto& r : one) {
    EXPECT_EQ(num(r, "segment"), 0.0);
    EXPECT_EQ(num(r, "from_run_info"), 1.0);
    EXPECT_EQ(num(r, "frequency_hz"), 10.0);
  }
  const std::string report = test_support::slurp(dir / "an_old" / "report.txt");
  EXPECT_NE(report.find("holds no ~vibration messages"), std::string::npos) << report;
  fs::remove_all(dir);
}

TEST(MultiIntruder, RunSummaryListsEveryIntruderAndTheFinalVibration) {
  Scene s = two_intruder_spec().base;
  s.seed = 3;
  const RunSummary r = run_scene(s, 0.45);
  ASSERT_TRUE(r.completed) << r.error;
  ASSERT_EQ(r.intruders.size(), 2u);
  for (int id = 0; id < 2; ++id) {
    const IntruderResult& in = r.intruders[static_cast<std::size_t>(id)];
    SCOPED_TRACE(id);
    EXPECT_EQ(in.id, id);
    EXPECT_TRUE(in.present);
    EXPECT_GE(in.inserted_at_s, id == 0 ? 0.05 : 0.08);
    EXPECT_TRUE(std::isfinite(in.x_m) && std::isfinite(in.vy_mps) && std::isfinite(in.omega_radps));
    EXPECT_GT(in.mean_bottom_height_m, 0.0);
    // 100 Hz from the insertion (on the run's grid) to 0.45 s inclusive.
    EXPECT_NEAR(static_cast<double>(in.bottom_samples), (0.45 - in.inserted_at_s) * 100.0, 1.01);
  }
  EXPECT_NEAR(r.intruders[0].diameter_ratio, 3.0, 1e-12);
  EXPECT_NEAR(r.intruders[1].diameter_ratio, 2.0, 1e-12);
  EXPECT_EQ(r.intruders[1].mass_ratio, 2.0);
  EXPECT_EQ(r.vibration.frequency_hz, 12.0);
  EXPECT_NEAR(r.vibration.gamma, 3.0, 1e-12);
  EXPECT_EQ(r.vibration.changes, 2u);
  EXPECT_TRUE(r.vibration.protocol_done);
  const std::string json = to_json(r);
  EXPECT_NE(json.find("\"intruders\": [{\"id\": 0, "), std::string::npos) << json;
  EXPECT_NE(json.find("{\"id\": 1, "), std::string::npos) << json;
  EXPECT_NE(json.find("\"vibration\": {\"frequency_hz\": 12, "), std::string::npos) << json;
  EXPECT_EQ(json.find("nan"), std::string::npos) << json;
  // The sampling for the bottom heights leaves the run as one advance_to gives it.
  Engine plain(s);
  plain.advance_to(0.45);
  EXPECT_EQ(r.kinetic_energy_J, plain.kinetic_energy_J());
}

}  // namespace
}  // namespace vibrobed::experiment

// The H5MD backend: the H5MD 1.1 layout, an exact round trip of every sample field, equal
// bytes for equal trials, atomic writes, and one-line errors for files that are not H5MD.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

#include "vibrobed/experiment/h5md_trajectory.hpp"
#include "vibrobed/experiment/manifest.hpp"
#include "vibrobed/io/scene_loader.hpp"

namespace fs = std::filesystem;

namespace vibrobed::experiment {
namespace {

fs::path scratch(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("vibrobed_h5md_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

/// 600 samples (more than two 256-frame append blocks), one before the insertion.
TrialRecord make_trial() {
  Scene scene;
  scene.intruders.assign(1, IntruderSpec{});
  scene.intruders.at(0).diameter_ratio = 7;
  scene.intruders.at(0).mass_ratio = 2;
  TrialRecord t;
  t.scene_file = "config/main_experiment.yaml";
  t.scene_yaml = scene_to_yaml(scene);
  t.seed = 0x9e3779b97f4a7c15ULL;
  t.inserted_at_s = 0.61;
  for (int i = 0; i < 600; ++i) {
    IntruderSample s;
    s.t_s = 0.6 + 0.01 * i;
    s.trial = 42;
    s.present = i > 0;
    if (s.present) {
      s.x_m = 1e-3 * std::sin(0.1 * i) + 0.02;
      s.x_unwrapped_m = s.x_m + 0.045 * (i / 100);
      s.y_m = 0.01 + 1e-4 * i;
      s.vx_mps = 0.1 / (i + 1.0);
      s.vy_mps = -0.2 * std::cos(0.3 * i);
      s.theta_rad = 0.01 * i * i;
      s.omega_radps = 3.0 - 0.001 * i;
      s.diameter_ratio = 7.000000000000001;  // the engine's 2 r / d0, not the scene's 7
      s.mass_ratio = 2;
      s.bottom_height_m = s.y_m - 3.5 * 1.5e-3;
      s.inserted_at_s = 0.61;
    }
    t.samples.push_back(s);
  }
  return t;
}

TEST(H5md, RoundTripIsExact) {
  const fs::path dir = scratch("roundtrip");
  const TrialRecord t = make_trial();
  const StorageBackend b = h5md_backend();
  EXPECT_EQ(b.name, "h5md");
  EXPECT_EQ(b.extension, ".h5");
  b.make_writer()->write(dir / "trial.h5", t);
  EXPECT_FALSE(fs::exists(dir / "trial.h5.tmp"));
  const TrajectoryFile f = b.make_reader()->read(dir / "trial.h5");
  ASSERT_TRUE(f.has_scene);
  EXPECT_EQ(f.scene_yaml, t.scene_yaml);
  ASSERT_EQ(f.samples.size(), t.samples.size());
  EXPECT_FALSE(f.samples[0].present);
  EXPECT_EQ(f.samples[0].x_m, 0.0);
  for (std::size_t i = 0; i < t.samples.size(); ++i) {
    const IntruderSample &a = t.samples[i], &r = f.samples[i];
    SCOPED_TRACE(i);
    EXPECT_EQ(r.t_s, a.t_s);
    EXPECT_EQ(r.present, a.present);
    EXPECT_EQ(r.trial, a.trial);
    EXPECT_EQ(r.x_m, a.x_m);
    EXPECT_EQ(r.x_unwrapped_m, a.x_unwrapped_m);
    EXPECT_EQ(r.y_m, a.y_m);
    EXPECT_EQ(r.vx_mps, a.vx_mps);
    EXPECT_EQ(r.vy_mps, a.vy_mps);
    EXPECT_EQ(r.theta_rad, a.theta_rad);
    EXPECT_EQ(r.omega_radps, a.omega_radps);
    EXPECT_EQ(r.diameter_ratio, a.diameter_ratio);
    EXPECT_EQ(r.mass_ratio, a.mass_ratio);
    EXPECT_EQ(r.bottom_height_m, a.bottom_height_m);
    EXPECT_EQ(r.inserted_at_s, a.inserted_at_s);
  }
  fs::remove_all(dir);
}

TEST(H5md, LayoutFollowsH5md11) {
  const fs::path dir = scratch("layout");
  const TrialRecord t = make_trial();
  h5md_backend().make_writer()->write(dir / "trial.h5", t);
  const hid_t file = H5Fopen((dir / "trial.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  const hid_t h5md = H5Gopen2(file, "h5md", H5P_DEFAULT);
  ASSERT_GE(h5md, 0);
  int version[2] = {0, 0};
  const hid_t va = H5Aopen(h5md, "version", H5P_DEFAULT);
  ASSERT_GE(va, 0);
  ASSERT_GE(H5Aread(va, H5T_NATIVE_INT, version), 0);
  EXPECT_EQ(version[0], 1);
  EXPECT_EQ(version[1], 1);
  H5Aclose(va);
  EXPECT_GT(H5Aexists_by_name(h5md, "author", "name", H5P_DEFAULT), 0);
  EXPECT_GT(H5Aexists_by_name(h5md, "creator", "version", H5P_DEFAULT), 0);
  H5Gclose(h5md);
  // position/value is [frames, 1 particle, 2 dimensions], extensible along the frames.
  const hid_t pos = H5Dopen2(file, "particles/intruders/position/value", H5P_DEFAULT);
  ASSERT_GE(pos, 0);
  const hid_t space = H5Dget_space(pos);
  hsize_t dims[3] = {0, 0, 0}, maxdims[3] = {0, 0, 0};
  ASSERT_EQ(H5Sget_simple_extent_dims(space, dims, maxdims), 3);
  EXPECT_EQ(dims[0], 600u);
  EXPECT_EQ(dims[1], 1u);
  EXPECT_EQ(dims[2], 2u);
  EXPECT_EQ(maxdims[0], H5S_UNLIMITED);
  const hid_t dcpl = H5Dget_create_plist(pos);
  EXPECT_EQ(H5Pget_layout(dcpl), H5D_CHUNKED);
  H5Pclose(dcpl);
  H5Sclose(space);
  H5Dclose(pos);
  for (const char* name : {"particles/intruders/position/step", "particles/intruders/position/time",
                           "particles/intruders/velocity/value", "particles/intruders/box/edges",
                           "observables/floor/position/value", "observables/floor/position/time"}) {
    EXPECT_GT(H5Lexists(file, name, H5P_DEFAULT), 0) << name;
  }
  EXPECT_GT(H5Aexists_by_name(file, "particles/intruders/box", "boundary", H5P_DEFAULT), 0);
  // The floor observable is y_f = -A cos(2 pi f t) at the sample times.
  const hid_t floor = H5Dopen2(file, "observables/floor/position/value", H5P_DEFAULT);
  std::vector<double> y(600);
  ASSERT_GE(H5Dread(floor, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, y.data()), 0);
  H5Dclose(floor);
  const Scene scene = load_scene_string(t.scene_yaml);
  const double w = 2.0 * 3.14159265358979323846 * scene.frequency_hz;
  EXPECT_NEAR(y[123], -scene.amplitude_m() * std::cos(w * t.samples[123].t_s), 1e-15);
  EXPECT_GT(std::abs(y[123]), 0.0);
  H5Fclose(file);
  fs::remove_all(dir);
}

TEST(H5md, EqualTrialsGiveEqualBytes) {
  const fs::path dir = scratch("bytes");
  const TrialRecord t = make_trial();
  h5md_backend().make_writer()->write(dir / "a.h5", t);
  h5md_backend().make_writer()->write(dir / "b.h5", t);
  EXPECT_EQ(sha256_file(dir / "a.h5"), sha256_file(dir / "b.h5"));
  TrialRecord other = t;
  other.samples[300].x_m += 1e-12;
  h5md_backend().make_writer()->write(dir / "c.h5", other);
  EXPECT_NE(sha256_file(dir / "a.h5"), sha256_file(dir / "c.h5"));
  fs::remove_all(dir);
}

TEST(H5md, UncommittedWriterLeavesNothing) {
  const fs::path dir = scratch("atomic");
  const TrialRecord t = make_trial();
  {
    H5mdTrialWriter w(dir / "trial.h5", t);
    w.append(t.samples[1]);
    EXPECT_TRUE(fs::exists(dir / "trial.h5.tmp"));
  }  // destroyed without commit(): an interrupted trial
  EXPECT_FALSE(fs::exists(dir / "trial.h5"));
  EXPECT_FALSE(fs::exists(dir / "trial.h5.tmp"));
  fs::remove_all(dir);
}

TEST(H5md, NonH5mdFilesGiveOneLineErrors) {
  const fs::path dir = scratch("errors");
  std::ofstream(dir / "text.h5") << "not hdf5\n";
  const auto reader = h5md_backend().make_reader();
  try {
    reader->read(dir / "text.h5");
    FAIL() << "a text file was read";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find((dir / "text.h5").string()), std::string::npos) << what;
    EXPECT_NE(what.find("not an HDF5 file"), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
  }
  // An HDF5 file without the /h5md group.
  const hid_t f = H5Fcreate((dir / "plain.h5").c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  H5Fclose(f);
  try {
    reader->read(dir / "plain.h5");
    FAIL() << "an HDF5 file without /h5md was read";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("not an H5MD file"), std::string::npos) << e.what();
  }
  EXPECT_THROW(reader->read(dir / "missing.h5"), std::runtime_error);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace vibrobed::experiment

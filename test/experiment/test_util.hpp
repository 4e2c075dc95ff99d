// Shared pieces of the experiment layer's tests: a small ensemble, a plain-text storage
// backend whose files are equal exactly when the trajectories are bit-identical, and scratch
// folders named after the running test.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>

#include "vibrobed/experiment/ensemble.hpp"
#include "vibrobed/experiment/trajectory.hpp"

namespace vibrobed::experiment::test_support {

namespace fs = std::filesystem;

/// A trial as text: a header line, then one line per sample, every double with 17 digits.
inline std::string trial_text(const TrialRecord& t) {
  std::string out;
  char buf[160];
  std::snprintf(buf, sizeof buf, "seed %llu inserted %.17g samples %zu\n",
                static_cast<unsigned long long>(t.seed), t.inserted_at_s, t.samples.size());
  out += buf;
  for (const IntruderSample& s : t.samples) {
    std::snprintf(buf, sizeof buf, "%.17g %.17g %.17g %.17g %u\n", s.t_s, s.x_unwrapped_m, s.y_m,
                  s.diameter_ratio, s.trial);
    out += buf;
  }
  return out;
}

/// Writes trial_text atomically, like every backend: temporary name, then rename.
class TextWriter : public TrajectoryWriter {
 public:
  void write(const fs::path& path, const TrialRecord& t) override {
    const fs::path tmp = path.string() + ".tmp";
    {
      std::ofstream os(tmp, std::ios::binary);
      os << trial_text(t);
      if (!os) throw std::runtime_error("cannot write " + tmp.string());
    }
    fs::rename(tmp, path);
  }
};

/// Registers (once per name) a ".txt" backend whose writers `make_writer` makes (TextWriter by
/// default) and returns it.
inline const StorageBackend& text_backend(
    const std::string& name,
    std::function<std::unique_ptr<TrajectoryWriter>()> make_writer = nullptr) {
  static std::map<std::string, bool> registered;
  if (!registered[name]) {
    StorageBackend b;
    b.name = name;
    b.extension = ".txt";
    b.make_writer = make_writer ? std::move(make_writer)
                                : [] { return std::unique_ptr<TrajectoryWriter>(new TextWriter); };
    register_backend(b);
    registered[name] = true;
  }
  return backend(name);
}

inline std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Every trial file below out/bags, by path relative to out, with its content.
inline std::map<std::string, std::string> trial_files(const fs::path& out) {
  std::map<std::string, std::string> m;
  for (const auto& e : fs::recursive_directory_iterator(out / "bags"))
    if (e.is_regular_file()) m[fs::relative(e.path(), out).generic_string()] = slurp(e.path());
  return m;
}

/// 2 diameters x 2 masses x 3 trials of 0.25 s in a 12 d0 box of 24 granules.
inline EnsembleSpec small_spec() {
  EnsembleSpec spec;
  Scene& s = spec.base;
  s.name = "small";
  s.width_d0 = 12;
  s.num_granules = 24;
  s.ceiling_d0 = 60;
  s.intruders.assign(1, IntruderSpec{});  // the template: each type sets d_I and m_I
  s.intruders.at(0).diameter_ratio = 3;
  s.intruders.at(0).height_d0 = 20;
  s.intruders.at(0).insert_time_s = 0.05;
  s.intruder_rate_hz = 100;
  spec.scene_file = "small.yaml";
  spec.duration_s = 0.25;
  spec.diameters = {1, 3};
  spec.masses = {1, 2};
  spec.trials_per_type = 3;
  spec.master_seed = 11;
  return spec;
}

/// A scratch folder for the running test (temp/<prefix>_<pid>_<test name>), removed first.
inline fs::path scratch_path(const std::string& prefix) {
  const fs::path p =
      fs::temp_directory_path() / (prefix + "_" + std::to_string(::getpid()) + "_" +
                                   ::testing::UnitTest::GetInstance()->current_test_info()->name());
  fs::remove_all(p);
  return p;
}

}  // namespace vibrobed::experiment::test_support

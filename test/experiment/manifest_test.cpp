// The experiment folder's manifest, resume rules and lock.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "test_util.hpp"
#include "vibrobed/experiment/ensemble.hpp"
#include "vibrobed/experiment/manifest.hpp"
#include "vibrobed/io/scene_loader.hpp"

namespace fs = std::filesystem;

namespace vibrobed::experiment {
namespace {

using test_support::slurp;
const StorageBackend& text_backend() {
  return test_support::text_backend("text-manifest-test");
}

/// The shared small ensemble, cut to 2 diameters x 1 mass x 2 trials of 0.2 s.
EnsembleSpec small_spec() {
  EnsembleSpec spec = test_support::small_spec();
  spec.duration_s = 0.2;
  spec.masses = {1};
  spec.trials_per_type = 2;
  return spec;
}

class ManifestTest : public ::testing::Test {
 protected:
  void SetUp() override { out_ = test_support::scratch_path("vibrobed_manifest_test"); }
  void TearDown() override { fs::remove_all(out_); }
  EnsembleSummary run(const EnsembleSpec& spec = small_spec(), bool restart = false) {
    RunnerOptions o;
    o.out = out_;
    o.jobs = 2;
    o.progress = false;
    o.restart = restart;
    o.command_line = "vibrobed experiment --test";
    EnsembleRunner r(spec, o, text_backend());
    return r.run();
  }
  fs::path out_;
};

TEST(Sha256, MatchesTheFipsTestVector) {
  const fs::path p = fs::temp_directory_path() / ("vibrobed_sha_" + std::to_string(::getpid()));
  { std::ofstream(p) << "abc"; }
  // FIPS 180-2, appendix B.1.
  EXPECT_EQ(sha256_file(p), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  fs::remove(p);
  EXPECT_THROW(sha256_file(p), std::runtime_error);
}

TEST_F(ManifestTest, ListsEveryFinishedTrialWithItsChecksumAndTheSettings) {
  run();
  const auto m = Manifest::load(out_);
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ(m->trials.size(), 4u);
  for (const auto& [file, t] : m->trials) {
    EXPECT_EQ(t.sha256, sha256_file(out_ / file)) << file;
    EXPECT_EQ(t.bytes, fs::file_size(out_ / file));
  }
  EXPECT_EQ(m->command_line, "vibrobed experiment --test");
  EXPECT_EQ(m->settings.master_seed, 11u);
  EXPECT_EQ(m->settings.duration_s, 0.2);
  EXPECT_EQ(m->settings.format, "text-manifest-test");
  EXPECT_FALSE(m->package_version.empty());
  // The recorded scene is the effective one: it loads back to the same scene.
  EXPECT_EQ(scene_to_yaml(load_scene_string(m->settings.scene_yaml)), m->settings.scene_yaml);
  EXPECT_FALSE(fs::exists(out_ / ".manifest.yaml.tmp"));
}

TEST_F(ManifestTest, ResumeTrustsOnlyFilesThatMatchTheirChecksum) {
  run();
  const auto plan = plan_trials(small_spec(), ".txt");
  const fs::path changed = out_ / plan[0].file, empty = out_ / plan[3].file;
  const std::string good0 = slurp(changed), good3 = slurp(empty);
  {
    std::fstream f(changed, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(2);
    f.put('X');  // one byte flipped, same size
  }
  { std::ofstream truncate(empty, std::ios::trunc); }  // a 0-byte file
  const EnsembleSummary s = run();
  EXPECT_EQ(s.done_before, 2);
  EXPECT_EQ(s.unverified, 2);
  EXPECT_EQ(s.ran, 2);
  EXPECT_EQ(slurp(changed), good0);
  EXPECT_EQ(slurp(empty), good3);
  // A file that is not in the manifest at all (left by some other program) is not trusted.
  auto m = Manifest::load(out_);
  m->trials.erase(plan[1].file.generic_string());
  m->save(out_);
  EXPECT_EQ(run().ran, 1);
}

TEST_F(ManifestTest, OtherSettingsAreRefusedWithOneLineNamingThem) {
  run();
  EnsembleSpec other = small_spec();
  other.master_seed = 12;
  other.duration_s = 0.3;
  other.base.gamma = 4.0;
  try {
    run(other);
    FAIL() << "other settings accepted";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    EXPECT_NE(what.find("seed 11 -> 12"), std::string::npos) << what;
    EXPECT_NE(what.find("duration_s 0.2 -> 0.3"), std::string::npos) << what;
    EXPECT_NE(what.find("vibration.gamma 3.6 -> 4"), std::string::npos) << what;
    EXPECT_NE(what.find("--restart"), std::string::npos) << what;
  }
  // Nothing was touched.
  EXPECT_EQ(Manifest::load(out_)->settings.master_seed, 11u);
  // More trials or types with the same settings extend the ensemble.
  EnsembleSpec more = small_spec();
  more.trials_per_type = 3;
  const EnsembleSummary s = run(more);
  EXPECT_EQ(s.done_before, 4);
  EXPECT_EQ(s.ran, 2);
}

TEST_F(ManifestTest, RestartMovesTheOldTrialsAsideAndStartsOver) {
  run();
  const std::string old_manifest = slurp(out_ / Manifest::kFileName);
  EnsembleSpec other = small_spec();
  other.master_seed = 12;
  const EnsembleSummary s = run(other, true);
  EXPECT_EQ(s.done_before, 0);
  EXPECT_EQ(s.ran, 4);
  int aside = 0;
  for (const auto& e : fs::directory_iterator(out_)) {
    if (e.path().filename().string().rfind("superseded-", 0) != 0) continue;
    ++aside;
    EXPECT_EQ(slurp(e.path() / Manifest::kFileName), old_manifest);
    EXPECT_TRUE(fs::exists(e.path() / "bags" / "d1_m1" / "trial_0000.txt"));
  }
  EXPECT_EQ(aside, 1);
  EXPECT_EQ(Manifest::load(out_)->settings.master_seed, 12u);
}

TEST_F(ManifestTest, UnreadableManifestIsAnErrorNotAFreshStart) {
  fs::create_directories(out_);
  std::ofstream(out_ / Manifest::kFileName) << "format: something else\n";
  EXPECT_THROW(run(), std::runtime_error);
}

// A forked child shares the parent's open lock file (flock locks belong to the open file, not
// the process): close what it inherited, so it is a second run like any other process.
void close_inherited_descriptors() {
  for (int fd = 3; fd < 1024; ++fd) ::close(fd);
}

TEST_F(ManifestTest, ASecondProcessRefusesOrWaitsForTheLock) {
  fs::create_directories(out_);
  auto holder = std::make_unique<FolderLock>(out_, false);
  // Refuse: a second process with wait = false exits at once with the error.
  pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    close_inherited_descriptors();
    try {
      FolderLock second(out_, false);
      _exit(0);
    } catch (const std::runtime_error& e) {
      _exit(std::string(e.what()).find("another run") != std::string::npos ? 7 : 8);
    }
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 7);
  // Wait: a second process with wait = true blocks until the first releases the lock.
  child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    close_inherited_descriptors();
    FolderLock second(out_, true);
    _exit(0);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_EQ(waitpid(child, &status, WNOHANG), 0) << "the second process did not wait";
  holder.reset();
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
}

}  // namespace
}  // namespace vibrobed::experiment

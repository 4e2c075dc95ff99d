// The CSV writers: the common format (preamble, metadata, header, round-trip numbers) that
// scripts/figures.py reads.
#include "vibrobed/analysis/csv.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace va = vibrobed::analysis;

namespace {

struct Table {
  std::string kind;
  std::map<std::string, double> meta;
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
};

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string f;
  while (std::getline(ss, f, ',')) out.push_back(f);
  return out;
}

/// The reader scripts/figures.py implements, in C++.
Table parse(const std::string& text) {
  Table t;
  std::stringstream ss(text);
  std::string line;
  bool first = true;
  while (std::getline(ss, line)) {
    if (line.rfind("#", 0) == 0) {
      if (first) {
        EXPECT_EQ(line.rfind("# vibrobed ", 0), 0u) << line;
        t.kind = line.substr(11, line.find(' ', 11) - 11);
        EXPECT_NE(line.find(" csv v1"), std::string::npos) << line;
      }
      const std::string tag = "# meta: ";
      if (line.rfind(tag, 0) == 0) {
        const auto eq = line.find(" = ");
        EXPECT_NE(eq, std::string::npos) << line;
        t.meta[line.substr(tag.size(), eq - tag.size())] = std::stod(line.substr(eq + 3));
      }
      first = false;
      continue;
    }
    if (t.header.empty()) {
      t.header = split(line);
    } else {
      t.rows.push_back(split(line));
      EXPECT_EQ(t.rows.back().size(), t.header.size()) << line;
    }
  }
  return t;
}

double num(const std::string& s) {
  return std::strtod(s.c_str(), nullptr);
}

template <class F>
Table written(F&& write) {
  std::ostringstream os;
  write(os);
  return parse(os.str());
}

}  // namespace

TEST(Csv, MsdRoundTripsExactly) {
  va::MsdRecord r{1.0, 7.0, {}};
  r.curve.t_s = {0.0, 0.01, 0.02};
  r.curve.msd_m2 = {0.0, 1.0 / 3.0 * 1e-6, 2.718281828459045e-6};
  r.curve.stderr_m2 = {0.0, std::nan(""), 1e-7};
  r.curve.count = {100, 99, 98};
  const Table t = written([&](std::ostream& os) { va::write_msd_csv(os, {r, r}, 0.045); });
  EXPECT_EQ(t.kind, "msd");
  EXPECT_EQ(t.meta.at("container_width_m"), 0.045);
  EXPECT_EQ(t.header, (std::vector<std::string>{"mass_ratio", "diameter_ratio", "t_s", "msd_m2",
                                                "msd_stderr_m2", "count"}));
  ASSERT_EQ(t.rows.size(), 6u);
  EXPECT_EQ(num(t.rows[1][3]), 1.0 / 3.0 * 1e-6);  // shortest round-trip form is exact
  EXPECT_EQ(t.rows[1][4], "nan");
  EXPECT_EQ(t.rows[2][5], "98");
  EXPECT_EQ(t.rows[2][1], "7");
}

TEST(Csv, DiffusionFitAndStabilityColumns) {
  va::DiffusionRow d;
  d.mass_ratio = 2;
  d.diameter_ratio = 15;
  d.fit.D_m2ps = 1.9e-3;
  d.fit.D_bootstrap_stderr_m2ps = 1e-4;
  d.fit.trials = 100;
  d.mean_bottom_height_m = 25 * 1.5e-3;
  Table t = written([&](std::ostream& os) { va::write_diffusion_csv(os, {d}, 1.5e-3, 0.045); });
  EXPECT_EQ(t.kind, "diffusion");
  EXPECT_EQ(t.meta.at("granule_diameter_m"), 1.5e-3);
  ASSERT_EQ(t.header.size(), 12u);
  EXPECT_EQ(t.header[3], "D_m2ps");
  EXPECT_EQ(t.header[4], "D_stderr_m2ps");
  EXPECT_EQ(num(t.rows.at(0)[3]), 1.9e-3);
  EXPECT_EQ(num(t.rows[0][4]), 1e-4);
  EXPECT_EQ(t.rows[0][2], "100");

  va::PowerLawFit f;
  f.law = {19.1e-4, -0.74, 0.37};
  f.k_stderr = 2.8e-4;
  f.n = 48;
  t = written([&](std::ostream& os) { va::write_fit_csv(os, {{"paper", f}}); });
  EXPECT_EQ(t.rows.at(0)[0], "paper");
  EXPECT_EQ(num(t.rows[0][3]), -0.74);
  EXPECT_EQ(t.rows[0][11], "0");
  std::ostringstream bad;
  EXPECT_THROW(va::write_fit_csv(bad, {{"a,b", f}}), std::invalid_argument);
  EXPECT_TRUE(bad.str().empty());  // validated before anything is written

  const va::StabilityMap map = va::stability_map({19.1, -0.74, 0.37}, 10.0, 5.0, {1, 8}, {1, 23});
  t = written([&](std::ostream& os) { va::write_stability_csv(os, map); });
  EXPECT_EQ(t.meta.at("D_max_m2ps"), 31.25);
  ASSERT_EQ(t.rows.size(), 4u);
  EXPECT_EQ(t.rows[0][3], "1");  // m = 1, d = 1: D = 19.1 <= 31.25
  EXPECT_EQ(t.rows[1][3], "0");  // m = 1, d = 23: D = 61
  EXPECT_EQ(t.rows[1][5], "below");
}

TEST(Csv, WavelengthAndTrajectory) {
  va::WavelengthRow w{"f", 10.0, 3.6, 600, 0.055, std::nan(""), 0.057, 0.0624, 0.009};
  Table t = written([&](std::ostream& os) { va::write_wavelength_csv(os, {w}, 1.5e-3, 0.15); });
  EXPECT_EQ(t.header, (std::vector<std::string>{"sweep", "f_hz", "gamma", "N", "lambda_time_avg_m",
                                                "lambda_strobe_m", "lambda_ref_m",
                                                "lambda_deep_water_m", "layer_depth_m"}));
  EXPECT_EQ(t.rows.at(0)[3], "600");
  EXPECT_EQ(t.rows[0][5], "nan");

  va::TrajectoryFrame a{0.6, -1e-3, va::DiskSnapshot{0.02, 0.06, 0.01}, {{0.001, 0.001, 7.5e-4}}};
  va::TrajectoryFrame b{0.61, -2e-3, std::nullopt, {}};
  t = written([&](std::ostream& os) { va::write_trajectory_csv(os, {a, b}, 0.045, 1.5e-3, 0.6); });
  EXPECT_EQ(t.meta.at("insertion_time_s"), 0.6);
  ASSERT_EQ(t.rows.size(), 4u);  // floor, intruder, granule; floor
  EXPECT_EQ(t.rows[0][1], "floor");
  EXPECT_EQ(t.rows[1][1], "intruder");
  EXPECT_EQ(t.rows[2][1], "granule");
  EXPECT_EQ(num(t.rows[3][4]), -2e-3);
  t = written(
      [&](std::ostream& os) { va::write_trajectory_csv(os, {b}, 0.045, 1.5e-3, std::nan("")); });
  EXPECT_EQ(t.meta.count("insertion_time_s"), 0u);
}

TEST(Csv, FileWriterReportsThePath) {
  const auto path = std::filesystem::temp_directory_path() / "vibrobed_csv_test_fit.csv";
  va::write_csv_file(path.string(), [](std::ostream& os) { va::write_fit_csv(os, {}); });
  std::ifstream in(path);
  std::string first;
  std::getline(in, first);
  EXPECT_EQ(first, "# vibrobed fit csv v1");
  std::filesystem::remove(path);
  try {
    va::write_csv_file("/nonexistent-dir/x.csv", [](std::ostream&) {});
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-dir/x.csv"), std::string::npos);
  }
}

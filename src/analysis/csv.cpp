#include "vibrobed/analysis/csv.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <stdexcept>

namespace vibrobed::analysis {

namespace {

/// Shortest round-trip decimal, locale-independent; nan / inf / -inf.
std::string num(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, res.ptr);
}

/// Writes comma-separated fields of one line.
class Row {
 public:
  explicit Row(std::ostream& os) : os_(os) {}
  ~Row() { os_ << '\n'; }
  Row(const Row&) = delete;
  Row& operator=(const Row&) = delete;
  Row& operator<<(double v) { return field(num(v)); }
  Row& operator<<(int v) { return field(std::to_string(v)); }
  Row& operator<<(bool v) { return field(v ? "1" : "0"); }
  Row& operator<<(const std::string& s) { return field(s); }
  Row& operator<<(const char* s) { return field(s); }

 private:
  Row& field(const std::string& s) {
    if (!first_) os_ << ',';
    os_ << s;
    first_ = false;
    return *this;
  }
  std::ostream& os_;
  bool first_ = true;
};

void preamble(std::ostream& os, const char* kind, const char* description) {
  os << "# vibrobed " << kind << " csv v1\n";
  os << "# " << description << '\n';
}

void meta(std::ostream& os, const char* key, double value) {
  os << "# meta: " << key << " = " << num(value) << '\n';
}

void check_field(const std::string& s, const char* what) {
  if (s.find_first_of(",\n\r") != std::string::npos) {
    throw std::invalid_argument(std::string("csv: ") + what + " '" + s +
                                "' contains a comma or newline");
  }
}

const char* side_name(StableSide side) {
  switch (side) {
    case StableSide::kBelow:
      return "below";
    case StableSide::kAbove:
      return "above";
    case StableSide::kEverywhere:
      return "everywhere";
    case StableSide::kNowhere:
      return "nowhere";
  }
  return "unknown";
}

}  // namespace

void write_csv_file(const std::string& path, const std::function<void(std::ostream&)>& write) {
  std::ofstream os(path);
  if (!os) throw std::runtime_error("cannot open '" + path + "' for writing");
  write(os);
  os.flush();
  if (!os) throw std::runtime_error("error while writing '" + path + "'");
}

void write_msd_csv(std::ostream& os, const std::vector<MsdRecord>& records,
                   double container_width_m) {
  preamble(os, "msd",
           "ensemble mean square horizontal displacement of the intruder per intruder type; "
           "t_s since insertion, msd_m2 = <(x(t)-x(0))^2> over the count trials reaching t, "
           "msd_stderr_m2 its standard error");
  meta(os, "container_width_m", container_width_m);
  Row(os) << "mass_ratio"
          << "diameter_ratio"
          << "t_s"
          << "msd_m2"
          << "msd_stderr_m2"
          << "count";
  for (const MsdRecord& r : records) {
    const MsdCurve& c = r.curve;
    for (std::size_t n = 0; n < c.t_s.size(); ++n) {
      Row(os) << r.mass_ratio << r.diameter_ratio << c.t_s[n] << c.msd_m2[n] << c.stderr_m2[n]
              << c.count[n];
    }
  }
}

void write_diffusion_csv(std::ostream& os, const std::vector<DiffusionRow>& rows,
                         double granule_diameter_m, double container_width_m) {
  preamble(os, "diffusion",
           "horizontal self-diffusion coefficient per intruder type, D = slope/2 of an OLS line "
           "on the MSD over [fit_t_start_s, fit_t_end_s]; D_stderr_m2ps by bootstrap over "
           "trials (nan if not computed), D_fit_stderr_m2ps the optimistic OLS error; "
           "mean_bottom_height_m = intruder's lowest point above the mean floor, averaged over "
           "its life and the trials");
  meta(os, "granule_diameter_m", granule_diameter_m);
  meta(os, "container_width_m", container_width_m);
  Row(os) << "mass_ratio"
          << "diameter_ratio"
          << "trials"
          << "D_m2ps"
          << "D_stderr_m2ps"
          << "D_fit_stderr_m2ps"
          << "intercept_m2"
          << "r_squared"
          << "fit_t_start_s"
          << "fit_t_end_s"
          << "mean_bottom_height_m"
          << "bottom_height_stderr_m";
  for (const DiffusionRow& r : rows) {
    const DiffusionFit& f = r.fit;
    Row(os) << r.mass_ratio << r.diameter_ratio << f.trials << f.D_m2ps << f.D_bootstrap_stderr_m2ps
            << f.D_fit_stderr_m2ps << f.intercept_m2 << f.r_squared << f.t_start_s << f.t_end_s
            << r.mean_bottom_height_m << r.bottom_height_stderr_m;
  }
}

namespace {
void check_key(const std::vector<double>& key, const std::vector<std::string>& names) {
  if (key.size() != names.size())
    throw std::invalid_argument("csv: a row has " + std::to_string(key.size()) +
                                " key values for " + std::to_string(names.size()) + " key columns");
}
}  // namespace

void write_keyed_msd_csv(std::ostream& os, const std::string& kind, const std::string& description,
                         const std::vector<std::string>& key_names,
                         const std::vector<KeyedMsdRecord>& records, double container_width_m) {
  for (const std::string& n : key_names) check_field(n, "column name");
  preamble(os, kind.c_str(), description.c_str());
  meta(os, "container_width_m", container_width_m);
  {
    Row header(os);
    for (const std::string& n : key_names) header << n;
    header << "mass_ratio"
           << "diameter_ratio"
           << "t_s"
           << "msd_m2"
           << "msd_stderr_m2"
           << "count";
  }
  for (const KeyedMsdRecord& k : records) {
    check_key(k.key, key_names);
    const MsdCurve& c = k.record.curve;
    for (std::size_t n = 0; n < c.t_s.size(); ++n) {
      Row row(os);
      for (double v : k.key) row << v;
      row << k.record.mass_ratio << k.record.diameter_ratio << c.t_s[n] << c.msd_m2[n]
          << c.stderr_m2[n] << c.count[n];
    }
  }
}

void write_keyed_diffusion_csv(std::ostream& os, const std::string& kind,
                               const std::string& description,
                               const std::vector<std::string>& key_names,
                               const std::vector<KeyedDiffusionRow>& rows,
                               double granule_diameter_m, double container_width_m) {
  for (const std::string& n : key_names) check_field(n, "column name");
  preamble(os, kind.c_str(), description.c_str());
  meta(os, "granule_diameter_m", granule_diameter_m);
  meta(os, "container_width_m", container_width_m);
  {
    Row header(os);
    for (const std::string& n : key_names) header << n;
    header << "mass_ratio"
           << "diameter_ratio"
           << "trials"
           << "D_m2ps"
           << "D_stderr_m2ps"
           << "D_fit_stderr_m2ps"
           << "intercept_m2"
           << "r_squared"
           << "fit_t_start_s"
           << "fit_t_end_s"
           << "mean_bottom_height_m"
           << "bottom_height_stderr_m";
  }
  for (const KeyedDiffusionRow& k : rows) {
    check_key(k.key, key_names);
    const DiffusionRow& r = k.row;
    const DiffusionFit& f = r.fit;
    Row row(os);
    for (double v : k.key) row << v;
    row << r.mass_ratio << r.diameter_ratio << f.trials << f.D_m2ps << f.D_bootstrap_stderr_m2ps
        << f.D_fit_stderr_m2ps << f.intercept_m2 << f.r_squared << f.t_start_s << f.t_end_s
        << r.mean_bottom_height_m << r.bottom_height_stderr_m;
  }
}

void write_fit_csv(std::ostream& os, const std::vector<FitRow>& rows) {
  for (const FitRow& r : rows) check_field(r.label, "label");
  preamble(os, "fit",
           "power law D = k (m/m0)^alpha (d/d0)^beta fitted in log space; k_stderr_m2ps by "
           "the delta method; r_squared and reduced_chi_square in ln D; excluded = points "
           "dropped (D <= 0, or no stderr in a weighted fit)");
  Row(os) << "label"
          << "k_m2ps"
          << "k_stderr_m2ps"
          << "alpha"
          << "alpha_stderr"
          << "beta"
          << "beta_stderr"
          << "r_squared"
          << "reduced_chi_square"
          << "n"
          << "excluded"
          << "weighted"
          << "absolute_sigma";
  for (const FitRow& r : rows) {
    const PowerLawFit& f = r.fit;
    Row(os) << r.label << f.law.k << f.k_stderr << f.law.alpha << f.alpha_stderr << f.law.beta
            << f.beta_stderr << f.r_squared << f.reduced_chi_square << f.n
            << (f.excluded_nonpositive_D + f.excluded_bad_stderr) << f.weighted << f.absolute_sigma;
  }
}

void write_stability_csv(std::ostream& os, const StabilityMap& map) {
  preamble(os, "stability",
           "Eq. 9-10: predicted D of the fitted law on a (mass, diameter) grid, stable when "
           "D <= D_max = f lambda^2 / 8 (the paper prints f lambda / 8, a unit slip); "
           "boundary_diameter_ratio where D = D_max at this mass, "
           "stable_side says which diameters are stable");
  meta(os, "f_hz", map.f_hz);
  meta(os, "wavelength_m", map.wavelength_m);
  meta(os, "D_max_m2ps", map.D_max_m2ps);
  Row(os) << "mass_ratio"
          << "diameter_ratio"
          << "predicted_D_m2ps"
          << "stable"
          << "boundary_diameter_ratio"
          << "stable_side";
  for (std::size_t i = 0; i < map.mass_ratio.size(); ++i) {
    const StabilityBoundary& b = map.boundary[i];
    for (std::size_t j = 0; j < map.diameter_ratio.size(); ++j) {
      const auto ii = static_cast<Eigen::Index>(i), jj = static_cast<Eigen::Index>(j);
      Row(os) << map.mass_ratio[i] << map.diameter_ratio[j] << map.predicted_D_m2ps(ii, jj)
              << static_cast<bool>(map.stable(ii, jj)) << b.diameter_ratio << side_name(b.side);
    }
  }
}

void write_wavelength_csv(std::ostream& os, const std::vector<WavelengthRow>& rows,
                          double granule_diameter_m, double container_width_m) {
  for (const WavelengthRow& r : rows) check_field(r.sweep, "sweep");
  preamble(os, "wavelength",
           "pattern wavelength per run of a sweep (sweep = the varied parameter: f, gamma or "
           "N); lambda_time_avg_m from h(x) integrated over time, lambda_strobe_m from h(x) "
           "sampled once per 2/f at a fixed phase (nan: no significant peak); lambda_ref_m = "
           "H (1 + 1.1 f*^-1.32) with f* = f sqrt(H/g), H = layer_depth_m, and "
           "lambda_deep_water_m = 2 g / (pi f^2): order-of-magnitude references only");
  meta(os, "granule_diameter_m", granule_diameter_m);
  meta(os, "container_width_m", container_width_m);
  Row(os) << "sweep"
          << "f_hz"
          << "gamma"
          << "N"
          << "lambda_time_avg_m"
          << "lambda_strobe_m"
          << "lambda_ref_m"
          << "lambda_deep_water_m"
          << "layer_depth_m";
  for (const WavelengthRow& r : rows) {
    Row(os) << r.sweep << r.f_hz << r.gamma << r.N << r.lambda_time_avg_m << r.lambda_strobe_m
            << r.lambda_ref_m << r.lambda_deep_water_m << r.layer_depth_m;
  }
}

void write_trajectory_csv(std::ostream& os, const std::vector<TrajectoryFrame>& frames,
                          double container_width_m, double granule_diameter_m,
                          double insertion_time_s) {
  preamble(os, "trajectory",
           "intruder path and bed snapshots (Fig. 1); per frame one floor row (y_m = floor "
           "height), one intruder row if present, one granule row per granule; x_m wrapped "
           "into [0, W) as drawn");
  meta(os, "container_width_m", container_width_m);
  meta(os, "granule_diameter_m", granule_diameter_m);
  if (!std::isnan(insertion_time_s)) meta(os, "insertion_time_s", insertion_time_s);
  Row(os) << "t_s"
          << "kind"
          << "id"
          << "x_m"
          << "y_m"
          << "radius_m";
  const double nan = std::nan("");
  for (const TrajectoryFrame& f : frames) {
    Row(os) << f.t_s << "floor" << 0 << nan << f.floor_y_m << 0.0;
    if (f.intruder) {
      Row(os) << f.t_s << "intruder" << 0 << f.intruder->x_m << f.intruder->y_m
              << f.intruder->radius_m;
    }
    for (std::size_t i = 0; i < f.granules.size(); ++i) {
      const DiskSnapshot& g = f.granules[i];
      Row(os) << f.t_s << "granule" << static_cast<int>(i) << g.x_m << g.y_m << g.radius_m;
    }
  }
}

}  // namespace vibrobed::analysis

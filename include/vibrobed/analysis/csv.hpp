// CSV files written by the command line and read by scripts/figures.py.
//
// Common format (every writer):
//   - comma separated, '\n' line ends, no quoting (no field contains a comma or newline);
//   - lines starting with '#' are comments, all before the header: first "# vibrobed <kind>
//     csv v1", then a description of the columns with units, then zero or more metadata lines
//     "# meta: key = value" (value a number);
//   - one header line with the column names, then one line per row;
//   - numbers in the shortest decimal form that reads back to the same double
//     (std::to_chars, locale-independent); non-finite values as nan, inf, -inf; booleans 0/1.
// Column names carry their SI unit (_m, _s, _m2, _m2ps, _hz); ratios are to the granule's
// mass m0 and diameter d0.
// File names: scripts/figures.py looks in its --in directory for trajectory.csv, msd.csv,
// diffusion.csv, fit.csv, stability.csv and wavelength.csv (one per writer below) and draws
// the figures whose files are present.
#pragma once

#include <functional>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "vibrobed/analysis/diffusion_fit.hpp"
#include "vibrobed/analysis/msd.hpp"
#include "vibrobed/analysis/power_law_fit.hpp"
#include "vibrobed/analysis/stability.hpp"

namespace vibrobed::analysis {

/// Open `path`, call `write` on the stream, close; throws std::runtime_error naming the path
/// if it cannot be opened or written.
void write_csv_file(const std::string& path, const std::function<void(std::ostream&)>& write);

/// One intruder type's MSD curve.
struct MsdRecord {
  double mass_ratio = 1.0;
  double diameter_ratio = 1.0;
  MsdCurve curve;
};

/// msd.csv (Fig. 2). Metadata: container_width_m.
/// Columns: mass_ratio, diameter_ratio, t_s (since insertion), msd_m2, msd_stderr_m2, count
/// (trials contributing). One row per (intruder type, sample).
void write_msd_csv(std::ostream& os, const std::vector<MsdRecord>& records,
                   double container_width_m);

/// One intruder type's diffusion coefficient and bottom height.
struct DiffusionRow {
  double mass_ratio = 1.0;
  double diameter_ratio = 1.0;
  DiffusionFit fit;
  double mean_bottom_height_m = 0.0;    ///< see write_diffusion_csv
  double bottom_height_stderr_m = 0.0;  ///< over trials
};

/// diffusion.csv (Fig. 3, bottom-height figure, input of the power-law fit).
/// Metadata: granule_diameter_m (d0), container_width_m.
/// Columns: mass_ratio, diameter_ratio, trials, D_m2ps, D_stderr_m2ps (bootstrap; nan if not
/// computed), D_fit_stderr_m2ps (OLS, optimistic), intercept_m2, r_squared, fit_t_start_s,
/// fit_t_end_s, mean_bottom_height_m (height of the intruder's lowest point above the mean
/// floor position, averaged over its life and the trials), bottom_height_stderr_m.
void write_diffusion_csv(std::ostream& os, const std::vector<DiffusionRow>& rows,
                         double granule_diameter_m, double container_width_m);

/// A group of trials named by leading key columns (the per-id and per-segment tables of
/// `vibrobed analyze`): the key's values, in the order of the table's key names.
struct KeyedMsdRecord {
  std::vector<double> key;
  MsdRecord record;
};
struct KeyedDiffusionRow {
  std::vector<double> key;
  DiffusionRow row;
};

/// msd.csv's columns after the key columns `key_names` (kind: "msd_by_id", "msd_by_segment").
/// Metadata: container_width_m. Throws std::invalid_argument when a key has not
/// key_names.size() values.
void write_keyed_msd_csv(std::ostream& os, const std::string& kind, const std::string& description,
                         const std::vector<std::string>& key_names,
                         const std::vector<KeyedMsdRecord>& records, double container_width_m);

/// diffusion.csv's columns after the key columns (kind: "diffusion_by_id", ...).
/// Metadata: granule_diameter_m, container_width_m.
void write_keyed_diffusion_csv(std::ostream& os, const std::string& kind,
                               const std::string& description,
                               const std::vector<std::string>& key_names,
                               const std::vector<KeyedDiffusionRow>& rows,
                               double granule_diameter_m, double container_width_m);

/// One fitted (or reference) power law.
struct FitRow {
  std::string label;  ///< e.g. "unweighted", "weighted", "paper"; no commas
  PowerLawFit fit;
};

/// fit.csv (law lines of Fig. 3). Columns: label, k_m2ps, k_stderr_m2ps, alpha, alpha_stderr,
/// beta, beta_stderr, r_squared, reduced_chi_square, n (points used), excluded (D <= 0 or no
/// stderr), weighted (0/1), absolute_sigma (0/1).
void write_fit_csv(std::ostream& os, const std::vector<FitRow>& rows);

/// stability.csv (stability figure). Metadata: f_hz, wavelength_m, D_max_m2ps.
/// Columns: mass_ratio, diameter_ratio, predicted_D_m2ps, stable (0/1),
/// boundary_diameter_ratio (at this row's mass; nan when beta = 0), stable_side (below, above,
/// everywhere, nowhere: which diameters are stable at this mass). One row per grid point.
void write_stability_csv(std::ostream& os, const StabilityMap& map);

/// One wavelength measurement (one point of a sweep).
struct WavelengthRow {
  std::string sweep;  ///< the varied parameter: "f", "gamma" or "N"
  double f_hz = 0.0;
  double gamma = 0.0;
  int N = 0;
  double lambda_time_avg_m = 0.0;    ///< from h(x) integrated over time; nan if no peak
  double lambda_strobe_m = 0.0;      ///< from h(x) sampled once per 2/f; nan if no peak
  double lambda_ref_m = 0.0;         ///< reference_wavelength_m() at this point
  double lambda_deep_water_m = 0.0;  ///< deep_water_wavelength_m() at this point
  double layer_depth_m = 0.0;        ///< H used for lambda_ref_m
};

/// wavelength.csv (wavelength figure). Metadata: granule_diameter_m, container_width_m.
/// Columns: sweep, f_hz, gamma, N, lambda_time_avg_m, lambda_strobe_m, lambda_ref_m,
/// lambda_deep_water_m, layer_depth_m.
void write_wavelength_csv(std::ostream& os, const std::vector<WavelengthRow>& rows,
                          double granule_diameter_m, double container_width_m);

/// A disk in a snapshot, for drawing.
struct DiskSnapshot {
  double x_m = 0.0;  ///< as drawn: wrapped into [0, W) in a periodic box
  double y_m = 0.0;
  double radius_m = 0.0;
};

/// One instant of Fig. 1. Frames with empty `granules` only log the intruder and the floor.
struct TrajectoryFrame {
  double t_s = 0.0;  ///< simulation time
  double floor_y_m = 0.0;
  std::optional<DiskSnapshot> intruder;
  std::vector<DiskSnapshot> granules;
};

/// trajectory.csv (Fig. 1). Metadata: container_width_m, granule_diameter_m, and
/// insertion_time_s when given (not nan).
/// Columns: t_s, kind, id, x_m, y_m, radius_m. Per frame one "floor" row (x_m = nan,
/// y_m = floor height, radius_m = 0, id 0), one "intruder" row (id 0) if present, and one
/// "granule" row per granule (id = index in the frame).
void write_trajectory_csv(std::ostream& os, const std::vector<TrajectoryFrame>& frames,
                          double container_width_m, double granule_diameter_m,
                          double insertion_time_s);

}  // namespace vibrobed::analysis

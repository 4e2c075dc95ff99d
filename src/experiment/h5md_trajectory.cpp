#include "vibrobed/experiment/h5md_trajectory.hpp"

#include <fmt/core.h>
#include <hdf5.h>

#include <cmath>
#include <cstdint>
#include <mutex>
#include <stdexcept>
#include <string>
#include <system_error>
#include <tuple>
#include <vector>

#include "vibrobed/io/scene_loader.hpp"

namespace fs = std::filesystem;

namespace vibrobed::experiment {

namespace {

constexpr hsize_t kChunkFrames = 256;  // frames per chunk and per append block
constexpr double kPi = 3.14159265358979323846;

// One lock for every HDF5 call of this backend: the runner writes trials on several threads.
std::mutex& h5_mutex() {
  static std::mutex m;
  return m;
}

void silence_hdf5() {
  // Errors become exceptions with the file's name; HDF5's own stack dump would only add noise.
  static std::once_flag once;
  std::call_once(once, [] { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); });
}

/// An HDF5 handle closed with its own close function.
class Hid {
 public:
  Hid() = default;
  Hid(hid_t id, herr_t (*close)(hid_t), const std::string& what) : id_(id), close_(close) {
    if (id < 0) throw std::runtime_error(what);
  }
  Hid(Hid&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = -1; }
  Hid& operator=(Hid&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = o.id_;
      close_ = o.close_;
      o.id_ = -1;
    }
    return *this;
  }
  ~Hid() { reset(); }
  void reset() {
    if (id_ >= 0 && close_ != nullptr) close_(id_);
    id_ = -1;
  }
  hid_t get() const { return id_; }

 private:
  hid_t id_ = -1;
  herr_t (*close_)(hid_t) = nullptr;
};

void check(herr_t status, const std::string& what) {
  if (status < 0) throw std::runtime_error(what);
}

Hid group_create_props() {
  Hid p(H5Pcreate(H5P_GROUP_CREATE), H5Pclose, "H5Pcreate");
  check(H5Pset_obj_track_times(p.get(), 0), "H5Pset_obj_track_times");
  return p;
}

Hid make_group(hid_t parent, const std::string& name) {
  const Hid gcpl = group_create_props();
  return Hid(H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, gcpl.get(), H5P_DEFAULT), H5Gclose,
             "cannot create group " + name);
}

Hid utf8_string_type() {
  Hid t(H5Tcopy(H5T_C_S1), H5Tclose, "H5Tcopy");
  check(H5Tset_size(t.get(), H5T_VARIABLE), "H5Tset_size");
  check(H5Tset_cset(t.get(), H5T_CSET_UTF8), "H5Tset_cset");
  return t;
}

void write_attr(hid_t obj, const std::string& name, hid_t file_type, hid_t mem_type,
                const std::vector<hsize_t>& dims, const void* data) {
  Hid space = dims.empty()
                  ? Hid(H5Screate(H5S_SCALAR), H5Sclose, "H5Screate")
                  : Hid(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr),
                        H5Sclose, "H5Screate_simple");
  Hid attr(H5Acreate2(obj, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT),
           H5Aclose, "cannot create attribute " + name);
  check(H5Awrite(attr.get(), mem_type, data), "cannot write attribute " + name);
}

void write_string_attr(hid_t obj, const std::string& name, const std::vector<std::string>& values,
                       bool scalar) {
  const Hid t = utf8_string_type();
  std::vector<const char*> ptrs;
  for (const std::string& v : values) ptrs.push_back(v.c_str());
  write_attr(obj, name, t.get(), t.get(),
             scalar ? std::vector<hsize_t>{} : std::vector<hsize_t>{values.size()}, ptrs.data());
}

/// A fixed (time-independent) dataset of doubles.
void write_fixed(hid_t parent, const std::string& name, hid_t file_type, hid_t mem_type,
                 const std::vector<hsize_t>& dims, const void* data) {
  Hid space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose,
            "H5Screate_simple");
  Hid dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose, "H5Pcreate");
  check(H5Pset_obj_track_times(dcpl.get(), 0), "H5Pset_obj_track_times");
  Hid ds(H5Dcreate2(parent, name.c_str(), file_type, space.get(), H5P_DEFAULT, dcpl.get(),
                    H5P_DEFAULT),
         H5Dclose, "cannot create dataset " + name);
  check(H5Dwrite(ds.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data),
        "cannot write dataset " + name);
}

/// An extensible dataset along its first axis.
struct Appendable {
  Hid ds;
  hid_t mem_type = -1;
  std::vector<hsize_t> inner;  ///< the shape of one frame
  hsize_t frames = 0;

  Appendable(hid_t parent, const std::string& name, hid_t file_type, hid_t mem,
             std::vector<hsize_t> frame_shape)
      : mem_type(mem), inner(std::move(frame_shape)) {
    std::vector<hsize_t> dims{0}, maxdims{H5S_UNLIMITED}, chunk{kChunkFrames};
    for (hsize_t n : inner) {
      dims.push_back(n);
      maxdims.push_back(n);
      chunk.push_back(n);
    }
    Hid space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), maxdims.data()),
              H5Sclose, "H5Screate_simple");
    Hid dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose, "H5Pcreate");
    check(H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data()), "H5Pset_chunk");
    check(H5Pset_obj_track_times(dcpl.get(), 0), "H5Pset_obj_track_times");
    ds = Hid(H5Dcreate2(parent, name.c_str(), file_type, space.get(), H5P_DEFAULT, dcpl.get(),
                        H5P_DEFAULT),
             H5Dclose, "cannot create dataset " + name);
  }

  /// Appends `count` frames from `data` (count * prod(inner) values of mem_type).
  void append(const void* data, hsize_t count) {
    if (count == 0) return;
    std::vector<hsize_t> dims{frames + count}, start{frames}, extent{count};
    for (hsize_t n : inner) {
      dims.push_back(n);
      start.push_back(0);
      extent.push_back(n);
    }
    check(H5Dset_extent(ds.get(), dims.data()), "H5Dset_extent");
    Hid file_space(H5Dget_space(ds.get()), H5Sclose, "H5Dget_space");
    check(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start.data(), nullptr,
                              extent.data(), nullptr),
          "H5Sselect_hyperslab");
    Hid mem_space(H5Screate_simple(static_cast<int>(extent.size()), extent.data(), nullptr),
                  H5Sclose, "H5Screate_simple");
    check(H5Dwrite(ds.get(), mem_type, mem_space.get(), file_space.get(), H5P_DEFAULT, data),
          "H5Dwrite");
    frames += count;
  }
};

/// An H5MD time-dependent element: step, time and value.
struct Series {
  Hid group;
  Appendable step, time, value;
  std::vector<double> buffer;  ///< pending values

  Series(hid_t parent, const std::string& name, std::vector<hsize_t> frame_shape)
      : group(make_group(parent, name)),
        step(group.get(), "step", H5T_STD_I64LE, H5T_NATIVE_INT64, {}),
        time(group.get(), "time", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {}),
        value(group.get(), "value", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, std::move(frame_shape)) {}

  void flush(const std::vector<std::int64_t>& steps, const std::vector<double>& times) {
    step.append(steps.data(), steps.size());
    time.append(times.data(), times.size());
    value.append(buffer.data(), steps.size());
    buffer.clear();
  }
};

}  // namespace

struct H5mdTrialWriter::Impl {
  fs::path path, tmp;
  Hid file, particles, intruders, observables, floor_group;
  std::vector<Series> series;  // position, velocity, angle, angular_velocity, x_unwrapped,
                               // bottom_height, present, floor position, floor velocity
  std::vector<std::int64_t> steps;
  std::vector<double> times;
  std::int64_t next_step = 0;
  double amplitude_m = 0.0, omega_radps = 0.0;
  // One column per intruder of the scene's list (ids 0 .. K-1; at least one). The ratios are
  // written at commit from the column's first present sample (the engine's own ratios), else
  // the scene's; inserted_at_s from that sample, else -1 (never inserted).
  std::vector<std::int64_t> ids;
  std::vector<double> diameter_ratio, mass_ratio, inserted_at_s;
  std::vector<bool> have_present;
  std::vector<VibrationRecord> vibration;
  std::uint32_t trial = 0;
  bool have_trial = false;
  bool committed = false;

  void flush() {
    for (Series& s : series) s.flush(steps, times);
    steps.clear();
    times.clear();
  }

  std::size_t column(const IntruderSample& s) const {
    for (std::size_t k = 0; k < ids.size(); ++k)
      if (ids[k] == s.id) return k;
    if (ids.size() == 1) return 0;  // a single intruder whatever its id says
    throw std::runtime_error(
        fmt::format("intruder id {} is not one of the scene's {} intruders (ids 0 to {})", s.id,
                    ids.size(), ids.size() - 1));
  }

  void append_frame(const IntruderFrame& f);
};

void H5mdTrialWriter::Impl::append_frame(const IntruderFrame& f) {
  const std::size_t K = ids.size();
  std::vector<const IntruderSample*> at(K, nullptr);
  for (const IntruderSample& s : f.intruders) {
    if (!s.present) continue;
    const std::size_t k = column(s);
    if (at[k] != nullptr)
      throw std::runtime_error(
          fmt::format("two samples of intruder id {} at t = {} s", ids[k], f.t_s));
    at[k] = &s;
  }
  steps.push_back(next_step++);
  times.push_back(f.t_s);
  const auto put = [&](std::size_t i, std::initializer_list<double> v) {
    series[i].buffer.insert(series[i].buffer.end(), v);
  };
  for (std::size_t k = 0; k < K; ++k) {
    static const IntruderSample kAbsent;
    const IntruderSample& s = at[k] != nullptr ? *at[k] : kAbsent;
    if (at[k] != nullptr && !have_present[k]) {
      have_present[k] = true;
      diameter_ratio[k] = s.diameter_ratio;
      mass_ratio[k] = s.mass_ratio;
      inserted_at_s[k] = s.inserted_at_s;
    }
    if (at[k] != nullptr && !have_trial) {
      have_trial = true;
      trial = s.trial;
    }
    put(0, {s.x_m, s.y_m});
    put(1, {s.vx_mps, s.vy_mps});
    put(2, {s.theta_rad});
    put(3, {s.omega_radps});
    put(4, {s.x_unwrapped_m});
    put(5, {s.bottom_height_m});
    put(6, {at[k] != nullptr ? 1.0 : 0.0});
  }
  // The floor as recorded, else y_f = -A cos(2 pi f t), the scene's floor (core/floor_motion.hpp
  // with phase 0 at t = 0).
  put(7, {std::isfinite(f.floor_y_m) ? f.floor_y_m : -amplitude_m * std::cos(omega_radps * f.t_s)});
  put(8,
      {std::isfinite(f.floor_vy_mps) ? f.floor_vy_mps
                                     : amplitude_m * omega_radps * std::sin(omega_radps * f.t_s)});
  if (steps.size() >= kChunkFrames) flush();
}

H5mdTrialWriter::H5mdTrialWriter(const fs::path& path, const TrialRecord& header)
    : impl_(std::make_unique<Impl>()) {
  silence_hdf5();
  const std::lock_guard<std::mutex> lock(h5_mutex());
  Impl& w = *impl_;
  w.path = path;
  w.tmp = path.string() + ".tmp";
  const Scene scene = load_scene_string(header.scene_yaml, path.string() + " (scene)");
  w.amplitude_m = scene.amplitude_m();
  w.omega_radps = 2.0 * kPi * scene.frequency_hz;
  const std::string where = w.tmp.string() + ": ";
  try {
    // Creation order tracking off and time stamps off: equal trials give equal files.
    Hid fcpl(H5Pcreate(H5P_FILE_CREATE), H5Pclose, "H5Pcreate");
    w.file = Hid(H5Fcreate(w.tmp.c_str(), H5F_ACC_TRUNC, fcpl.get(), H5P_DEFAULT), H5Fclose,
                 where + "cannot create the file");
    const hid_t f = w.file.get();
    {
      Hid h5md = make_group(f, "h5md");
      const std::int32_t version[2] = {1, 1};
      write_attr(h5md.get(), "version", H5T_STD_I32LE, H5T_NATIVE_INT32, {2}, version);
      Hid author = make_group(h5md.get(), "author");
      write_string_attr(author.get(), "name", {"vibrobed experiment"}, true);
      Hid creator = make_group(h5md.get(), "creator");
      write_string_attr(creator.get(), "name", {"vibrobed"}, true);
      write_string_attr(creator.get(), "version", {VIBROBED_VERSION}, true);
    }
    w.particles = make_group(f, "particles");
    w.intruders = make_group(w.particles.get(), "intruders");
    const hid_t g = w.intruders.get();
    {
      Hid box = make_group(g, "box");
      const std::int32_t dimension = 2;
      write_attr(box.get(), "dimension", H5T_STD_I32LE, H5T_NATIVE_INT32, {}, &dimension);
      write_string_attr(box.get(), "boundary", {scene.periodic_x ? "periodic" : "none", "none"},
                        false);
      const double edges[2] = {scene.width_m(), scene.ceiling_m()};
      write_fixed(box.get(), "edges", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {2}, edges);
    }
    const std::vector<IntruderSpec> list =
        scene.intruders.empty() ? std::vector<IntruderSpec>(1) : scene.intruders;
    for (std::size_t k = 0; k < list.size(); ++k) {
      w.ids.push_back(static_cast<std::int64_t>(k));  // Engine ids: the scene's list in order
      w.diameter_ratio.push_back(list[k].diameter_ratio);
      w.mass_ratio.push_back(list[k].mass_ratio);
      w.inserted_at_s.push_back(-1.0);
      w.have_present.push_back(false);
    }
    const hsize_t K = w.ids.size();
    w.series.emplace_back(g, "position", std::vector<hsize_t>{K, 2});
    w.series.emplace_back(g, "velocity", std::vector<hsize_t>{K, 2});
    w.series.emplace_back(g, "angle", std::vector<hsize_t>{K});
    w.series.emplace_back(g, "angular_velocity", std::vector<hsize_t>{K});
    w.series.emplace_back(g, "x_unwrapped", std::vector<hsize_t>{K});
    w.series.emplace_back(g, "bottom_height", std::vector<hsize_t>{K});
    w.series.emplace_back(g, "present", std::vector<hsize_t>{K});
    w.observables = make_group(f, "observables");
    w.floor_group = make_group(w.observables.get(), "floor");
    w.series.emplace_back(w.floor_group.get(), "position", std::vector<hsize_t>{});
    w.series.emplace_back(w.floor_group.get(), "velocity", std::vector<hsize_t>{});
    {
      Hid params = make_group(f, "parameters");
      Hid v = make_group(params.get(), "vibrobed");
      write_string_attr(v.get(), "scene_file", {header.scene_file}, true);
      write_string_attr(v.get(), "scene_yaml", {header.scene_yaml}, true);
      const std::uint64_t seed = header.seed;
      write_attr(v.get(), "seed", H5T_STD_U64LE, H5T_NATIVE_UINT64, {}, &seed);
      write_attr(v.get(), "inserted_at_s", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {},
                 &header.inserted_at_s);
      const double rate = scene.intruder_rate_hz;
      write_attr(v.get(), "intruder_rate_hz", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {}, &rate);
    }
  } catch (const std::runtime_error& e) {
    impl_->series.clear();
    impl_->file.reset();
    std::error_code ec;
    fs::remove(impl_->tmp, ec);
    const std::string what = e.what();
    throw std::runtime_error(what.rfind(where, 0) == 0 ? what : where + what);
  }
}

H5mdTrialWriter::~H5mdTrialWriter() {
  if (!impl_ || impl_->committed) return;
  const std::lock_guard<std::mutex> lock(h5_mutex());
  impl_->series.clear();
  impl_->particles.reset();
  impl_->intruders.reset();
  impl_->floor_group.reset();
  impl_->observables.reset();
  impl_->file.reset();
  std::error_code ec;
  fs::remove(impl_->tmp, ec);
}

void H5mdTrialWriter::append(const IntruderSample& s) {
  IntruderFrame f;
  f.t_s = s.t_s;
  if (s.present) f.intruders.push_back(s);
  {
    const std::lock_guard<std::mutex> lock(h5_mutex());
    if (!impl_->have_trial && !s.present && impl_->next_step == 0) impl_->trial = s.trial;
  }
  append(f);
}

void H5mdTrialWriter::append(const IntruderFrame& frame) {
  const std::lock_guard<std::mutex> lock(h5_mutex());
  Impl& w = *impl_;
  if (w.committed) throw std::logic_error("H5mdTrialWriter::append after commit");
  try {
    w.append_frame(frame);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(w.tmp.string() + ": " + e.what());
  }
}

void H5mdTrialWriter::append(const VibrationRecord& change) {
  const std::lock_guard<std::mutex> lock(h5_mutex());
  if (impl_->committed) throw std::logic_error("H5mdTrialWriter::append after commit");
  impl_->vibration.push_back(change);
}

void H5mdTrialWriter::commit() {
  const std::lock_guard<std::mutex> lock(h5_mutex());
  Impl& w = *impl_;
  try {
    w.flush();
    const hid_t g = w.intruders.get();
    const hsize_t K = w.ids.size();
    write_fixed(g, "id", H5T_STD_I64LE, H5T_NATIVE_INT64, {K}, w.ids.data());
    write_fixed(g, "diameter_ratio", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {K},
                w.diameter_ratio.data());
    write_fixed(g, "mass_ratio", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {K}, w.mass_ratio.data());
    write_fixed(g, "inserted_at_s", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {K}, w.inserted_at_s.data());
    if (!w.vibration.empty()) {
      // /observables/vibration/<field>: step = the change counter, time = its stamp.
      Hid vib = make_group(w.observables.get(), "vibration");
      std::vector<std::int64_t> steps;
      std::vector<double> times;
      for (const VibrationRecord& r : w.vibration) {
        steps.push_back(static_cast<std::int64_t>(r.state.changes));
        times.push_back(r.t_s);
      }
      const auto element = [&](const char* name, auto get) {
        Series el(vib.get(), name, {});
        for (const VibrationRecord& r : w.vibration)
          el.buffer.push_back(static_cast<double>(get(r.state)));
        el.flush(steps, times);
      };
      element("frequency", [](const VibrationState& v) { return v.frequency_hz; });
      element("gamma", [](const VibrationState& v) { return v.gamma; });
      element("amplitude", [](const VibrationState& v) { return v.amplitude_m; });
      element("horizontal_amplitude",
              [](const VibrationState& v) { return v.horizontal_amplitude_m; });
      element("horizontal_frequency",
              [](const VibrationState& v) { return v.horizontal_frequency_hz; });
      element("ramping", [](const VibrationState& v) { return v.ramping ? 1.0 : 0.0; });
      element("protocol_step", [](const VibrationState& v) { return v.protocol_step; });
      element("protocol_steps", [](const VibrationState& v) { return v.protocol_steps; });
      element("protocol_done", [](const VibrationState& v) { return v.protocol_done ? 1.0 : 0.0; });
    }
    {
      Hid v(H5Gopen2(w.file.get(), "parameters/vibrobed", H5P_DEFAULT), H5Gclose,
            "H5Gopen2 parameters/vibrobed");
      write_attr(v.get(), "trial", H5T_STD_U32LE, H5T_NATIVE_UINT32, {}, &w.trial);
    }
    w.series.clear();
    w.particles.reset();
    w.intruders.reset();
    w.floor_group.reset();
    w.observables.reset();
    check(H5Fflush(w.file.get(), H5F_SCOPE_GLOBAL), "H5Fflush");
    w.file.reset();
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(w.tmp.string() + ": " + e.what());
  }
  fs::rename(w.tmp, w.path);
  w.committed = true;
}

namespace {

class H5mdWriter : public TrajectoryWriter {
 public:
  void write(const fs::path& path, const TrialRecord& trial) override {
    H5mdTrialWriter w(path, trial);
    for (const VibrationRecord& v : trial.vibration) w.append(v);
    if (trial.frames.empty()) {
      for (const IntruderSample& s : trial.samples) w.append(s);
    } else {
      for (const IntruderFrame& f : trial.frames) w.append(f);
    }
    w.commit();
  }
};

std::string read_string_attr(hid_t obj, const std::string& name) {
  Hid attr(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose, "no attribute " + name);
  const Hid t = utf8_string_type();
  char* value = nullptr;
  check(H5Aread(attr.get(), t.get(), &value), "cannot read attribute " + name);
  std::string out = value != nullptr ? value : "";
  H5free_memory(value);
  return out;
}

template <typename T>
T read_scalar_attr(hid_t obj, const std::string& name, hid_t mem_type) {
  Hid attr(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose, "no attribute " + name);
  T v{};
  check(H5Aread(attr.get(), mem_type, &v), "cannot read attribute " + name);
  return v;
}

/// The value dataset of `element` (a time series): its doubles and its frame count.
std::vector<double> read_values(hid_t parent, const std::string& element, std::size_t per_frame,
                                hsize_t& frames) {
  const std::string name = element + "/value";
  Hid ds(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), H5Dclose, "no dataset " + name);
  Hid space(H5Dget_space(ds.get()), H5Sclose, "H5Dget_space");
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 1) throw std::runtime_error(name + ": not a time series");
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  hsize_t n = 1;
  for (int i = 1; i < rank; ++i) n *= dims[static_cast<std::size_t>(i)];
  if (n != per_frame)
    throw std::runtime_error(
        fmt::format("{}: {} values per frame, expected {}", name, n, per_frame));
  frames = dims[0];
  std::vector<double> out(static_cast<std::size_t>(frames * n));
  if (!out.empty())
    check(H5Dread(ds.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()),
          "cannot read " + name);
  return out;
}

/// /observables/vibration, when the file has it.
void read_vibration(hid_t file, std::vector<VibrationRecord>& out) {
  if (H5Lexists(file, "observables", H5P_DEFAULT) <= 0 ||
      H5Lexists(file, "observables/vibration", H5P_DEFAULT) <= 0)
    return;
  Hid vib(H5Gopen2(file, "observables/vibration", H5P_DEFAULT), H5Gclose,
          "cannot open /observables/vibration");
  hsize_t n = 0, m = 0;
  const std::vector<double> f = read_values(vib.get(), "frequency", 1, n);
  std::vector<double> time(n);
  std::vector<std::int64_t> step(n);
  for (auto [name, type, data] :
       {std::tuple<const char*, hid_t, void*>{"frequency/time", H5T_NATIVE_DOUBLE, time.data()},
        std::tuple<const char*, hid_t, void*>{"frequency/step", H5T_NATIVE_INT64, step.data()}}) {
    Hid ds(H5Dopen2(vib.get(), name, H5P_DEFAULT), H5Dclose,
           std::string("no dataset observables/vibration/") + name);
    Hid space(H5Dget_space(ds.get()), H5Sclose, "H5Dget_space");
    if (static_cast<hsize_t>(H5Sget_simple_extent_npoints(space.get())) != n)
      throw std::runtime_error(
          fmt::format("observables/vibration/{}: not {} entries like its value", name, n));
    if (n > 0)
      check(H5Dread(ds.get(), type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data),
            std::string("cannot read observables/vibration/") + name);
  }
  const auto element = [&](const char* name) {
    std::vector<double> v = read_values(vib.get(), name, 1, m);
    if (m != n)
      throw std::runtime_error(
          fmt::format("observables/vibration/{}: {} entries, frequency has {}", name, m, n));
    return v;
  };
  const auto gamma = element("gamma"), amplitude = element("amplitude");
  const auto ax = element("horizontal_amplitude"), fx = element("horizontal_frequency");
  const auto ramping = element("ramping"), step_k = element("protocol_step");
  const auto steps = element("protocol_steps"), done = element("protocol_done");
  for (std::size_t i = 0; i < n; ++i) {
    VibrationRecord r;
    r.t_s = time[i];
    r.state.frequency_hz = f[i];
    r.state.gamma = gamma[i];
    r.state.amplitude_m = amplitude[i];
    r.state.horizontal_amplitude_m = ax[i];
    r.state.horizontal_frequency_hz = fx[i];
    r.state.ramping = ramping[i] != 0.0;
    r.state.protocol_step = static_cast<int>(step_k[i]);
    r.state.protocol_steps = static_cast<std::size_t>(steps[i]);
    r.state.protocol_done = done[i] != 0.0;
    r.state.changes = static_cast<std::uint64_t>(step[i]);
    out.push_back(r);
  }
}

class H5mdReader : public TrajectoryReader {
 public:
  TrajectoryFile read(const fs::path& path) override {
    silence_hdf5();
    const std::lock_guard<std::mutex> lock(h5_mutex());
    try {
      return read_locked(path);
    } catch (const std::runtime_error& e) {
      throw std::runtime_error(path.string() + ": " + e.what());
    }
  }

 private:
  static TrajectoryFile read_locked(const fs::path& path) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) throw std::runtime_error("no such file");
    if (H5Fis_hdf5(path.c_str()) <= 0) throw std::runtime_error("not an HDF5 file (or unreadable)");
    Hid file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose, "cannot open the file");
    {
      Hid h5md(H5Gopen2(file.get(), "h5md", H5P_DEFAULT), H5Gclose,
               "no /h5md group: not an H5MD file");
      std::int32_t version[2] = {0, 0};
      Hid attr(H5Aopen(h5md.get(), "version", H5P_DEFAULT), H5Aclose, "/h5md has no version");
      check(H5Aread(attr.get(), H5T_NATIVE_INT32, version), "cannot read /h5md version");
      if (version[0] != 1)
        throw std::runtime_error(
            fmt::format("H5MD version {}.{}: only 1.x is read", version[0], version[1]));
    }
    TrajectoryFile out;
    Hid params(H5Gopen2(file.get(), "parameters/vibrobed", H5P_DEFAULT), H5Gclose,
               "no /parameters/vibrobed group: not written by vibrobed");
    out.scene_yaml = read_string_attr(params.get(), "scene_yaml");
    out.has_scene = true;
    const auto trial = read_scalar_attr<std::uint32_t>(params.get(), "trial", H5T_NATIVE_UINT32);
    const auto inserted =
        read_scalar_attr<double>(params.get(), "inserted_at_s", H5T_NATIVE_DOUBLE);
    Hid g(H5Gopen2(file.get(), "particles/intruders", H5P_DEFAULT), H5Gclose,
          "no /particles/intruders group");
    // One column per intruder: id, ratios, insertion time ([K]; files of one intruder written
    // before several existed have no inserted_at_s dataset: the parameters' attribute).
    const auto fixed = [&](const char* name, bool required) {
      std::vector<double> v;
      if (!required && H5Lexists(g.get(), name, H5P_DEFAULT) <= 0) return v;
      Hid ds(H5Dopen2(g.get(), name, H5P_DEFAULT), H5Dclose, std::string("no dataset ") + name);
      Hid space(H5Dget_space(ds.get()), H5Sclose, "H5Dget_space");
      const hssize_t n = H5Sget_simple_extent_npoints(space.get());
      if (n < 1) throw std::runtime_error(std::string(name) + ": empty");
      v.resize(static_cast<std::size_t>(n));
      check(H5Dread(ds.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()),
            std::string("cannot read ") + name);
      return v;
    };
    const std::vector<double> d_ratio = fixed("diameter_ratio", true);
    const std::vector<double> m_ratio = fixed("mass_ratio", true);
    std::vector<double> ids = fixed("id", false), inserted_k = fixed("inserted_at_s", false);
    const std::size_t K = d_ratio.size();
    if (ids.empty()) ids.assign(K, 0.0);
    if (inserted_k.empty()) inserted_k.assign(K, inserted);
    if (m_ratio.size() != K || ids.size() != K || inserted_k.size() != K)
      throw std::runtime_error(fmt::format(
          "/particles/intruders: id, diameter_ratio, mass_ratio and inserted_at_s have {}, {}, {} "
          "and {} entries",
          ids.size(), K, m_ratio.size(), inserted_k.size()));
    hsize_t frames = 0, f = 0;
    std::vector<double> time;
    {
      Hid ds(H5Dopen2(g.get(), "position/time", H5P_DEFAULT), H5Dclose, "no dataset position/time");
      Hid space(H5Dget_space(ds.get()), H5Sclose, "H5Dget_space");
      frames = static_cast<hsize_t>(H5Sget_simple_extent_npoints(space.get()));
      time.resize(frames);
      if (frames > 0)
        check(H5Dread(ds.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, time.data()),
              "cannot read position/time");
    }
    const auto series = [&](const char* name, std::size_t per_frame) {
      std::vector<double> v = read_values(g.get(), name, per_frame, f);
      if (f != frames)
        throw std::runtime_error(
            fmt::format("{}: {} frames, position/time has {}", name, f, frames));
      return v;
    };
    const auto pos = series("position", 2 * K), vel = series("velocity", 2 * K);
    const auto angle = series("angle", K), omega = series("angular_velocity", K);
    const auto xu = series("x_unwrapped", K), bottom = series("bottom_height", K);
    const auto present = series("present", K);
    if (frames == 0) throw std::runtime_error("no intruder samples");
    out.samples.reserve(frames);
    for (std::size_t i = 0; i < frames; ++i) {
      bool any = false;
      for (std::size_t k = 0; k < K; ++k) {
        const std::size_t j = i * K + k;
        if (present[j] == 0.0) continue;
        any = true;
        IntruderSample s;
        s.t_s = time[i];
        s.trial = trial;
        s.present = true;
        s.id = static_cast<std::int32_t>(ids[k]);
        s.x_m = pos[2 * j];
        s.y_m = pos[2 * j + 1];
        s.vx_mps = vel[2 * j];
        s.vy_mps = vel[2 * j + 1];
        s.theta_rad = angle[j];
        s.omega_radps = omega[j];
        s.x_unwrapped_m = xu[j];
        s.bottom_height_m = bottom[j];
        s.diameter_ratio = d_ratio[k];
        s.mass_ratio = m_ratio[k];
        s.inserted_at_s = inserted_k[k];
        out.samples.push_back(s);
      }
      if (!any) {  // nobody present: one empty sample keeps the instant
        IntruderSample s;
        s.t_s = time[i];
        s.trial = trial;
        out.samples.push_back(s);
      }
    }
    read_vibration(file.get(), out.vibration);
    return out;
  }
};

}  // namespace

StorageBackend h5md_backend() {
  StorageBackend b;
  b.name = "h5md";
  b.extension = ".h5";
  b.description = "H5MD 1.1 (HDF5), readable with h5py";
  b.make_writer = [] { return std::make_unique<H5mdWriter>(); };
  b.make_reader = [] { return std::make_unique<H5mdReader>(); };
  return b;
}

void register_h5md_backend() {
  register_backend(h5md_backend());
}

}  // namespace vibrobed::experiment

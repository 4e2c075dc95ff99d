#include "vibrobed/experiment/h5md_trajectory.hpp"

#include <fmt/core.h>
#include <hdf5.h>

#include <cmath>
#include <cstdint>
#include <mutex>
#include <stdexcept>
#include <string>
#include <system_error>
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
  // Written at commit from the first present sample (the engine's own ratios), else the scene's.
  double diameter_ratio = 0.0, mass_ratio = 0.0;
  std::uint32_t trial = 0;
  bool have_present = false;
  bool committed = false;

  void flush() {
    for (Series& s : series) s.flush(steps, times);
    steps.clear();
    times.clear();
  }
};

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
    const IntruderSpec in = scene.intruders.empty() ? IntruderSpec{} : scene.intruders.front();
    w.diameter_ratio = in.diameter_ratio;
    w.mass_ratio = in.mass_ratio;
    w.series.emplace_back(g, "position", std::vector<hsize_t>{1, 2});
    w.series.emplace_back(g, "velocity", std::vector<hsize_t>{1, 2});
    w.series.emplace_back(g, "angle", std::vector<hsize_t>{1});
    w.series.emplace_back(g, "angular_velocity", std::vector<hsize_t>{1});
    w.series.emplace_back(g, "x_unwrapped", std::vector<hsize_t>{1});
    w.series.emplace_back(g, "bottom_height", std::vector<hsize_t>{1});
    w.series.emplace_back(g, "present", std::vector<hsize_t>{1});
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
  const std::lock_guard<std::mutex> lock(h5_mutex());
  Impl& w = *impl_;
  if (w.committed) throw std::logic_error("H5mdTrialWriter::append after commit");
  if (w.next_step == 0) w.trial = s.trial;
  if (s.present && !w.have_present) {
    w.have_present = true;
    w.diameter_ratio = s.diameter_ratio;
    w.mass_ratio = s.mass_ratio;
  }
  w.steps.push_back(w.next_step++);
  w.times.push_back(s.t_s);
  const auto put = [&](std::size_t i, std::initializer_list<double> v) {
    w.series[i].buffer.insert(w.series[i].buffer.end(), v);
  };
  put(0, {s.x_m, s.y_m});
  put(1, {s.vx_mps, s.vy_mps});
  put(2, {s.theta_rad});
  put(3, {s.omega_radps});
  put(4, {s.x_unwrapped_m});
  put(5, {s.bottom_height_m});
  put(6, {s.present ? 1.0 : 0.0});
  // y_f = -A cos(2 pi f t), the floor of core/floor_motion.hpp with phase 0 at t = 0.
  put(7, {-w.amplitude_m * std::cos(w.omega_radps * s.t_s)});
  put(8, {w.amplitude_m * w.omega_radps * std::sin(w.omega_radps * s.t_s)});
  try {
    if (w.steps.size() >= kChunkFrames) w.flush();
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(w.tmp.string() + ": " + e.what());
  }
}

void H5mdTrialWriter::commit() {
  const std::lock_guard<std::mutex> lock(h5_mutex());
  Impl& w = *impl_;
  try {
    w.flush();
    const hid_t g = w.intruders.get();
    const std::int64_t id = 0;
    write_fixed(g, "id", H5T_STD_I64LE, H5T_NATIVE_INT64, {1}, &id);
    write_fixed(g, "diameter_ratio", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {1}, &w.diameter_ratio);
    write_fixed(g, "mass_ratio", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {1}, &w.mass_ratio);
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
    for (const IntruderSample& s : trial.samples) w.append(s);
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
    double d_ratio = 0.0, m_ratio = 0.0;
    for (auto [name, target] : {std::pair<const char*, double*>{"diameter_ratio", &d_ratio},
                                std::pair<const char*, double*>{"mass_ratio", &m_ratio}}) {
      Hid ds(H5Dopen2(g.get(), name, H5P_DEFAULT), H5Dclose, std::string("no dataset ") + name);
      check(H5Dread(ds.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, target),
            std::string("cannot read ") + name);
    }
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
    const auto pos = series("position", 2), vel = series("velocity", 2);
    const auto angle = series("angle", 1), omega = series("angular_velocity", 1);
    const auto xu = series("x_unwrapped", 1), bottom = series("bottom_height", 1);
    const auto present = series("present", 1);
    if (frames == 0) throw std::runtime_error("no intruder samples");
    out.samples.resize(frames);
    for (std::size_t i = 0; i < frames; ++i) {
      IntruderSample& s = out.samples[i];
      s.t_s = time[i];
      s.trial = trial;
      s.present = present[i] != 0.0;
      if (!s.present) continue;
      s.x_m = pos[2 * i];
      s.y_m = pos[2 * i + 1];
      s.vx_mps = vel[2 * i];
      s.vy_mps = vel[2 * i + 1];
      s.theta_rad = angle[i];
      s.omega_radps = omega[i];
      s.x_unwrapped_m = xu[i];
      s.bottom_height_m = bottom[i];
      s.diameter_ratio = d_ratio;
      s.mass_ratio = m_ratio;
      s.inserted_at_s = inserted;
    }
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

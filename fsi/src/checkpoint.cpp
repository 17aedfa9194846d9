// Checkpoints in HDF5 (fsi/checkpoint.hpp), with HDF5's C API.
#include "fsi/checkpoint.hpp"

#include <fcntl.h>
#include <hdf5.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <functional>
#include <type_traits>

#include "fsi/output.hpp"

namespace fsi {

namespace {

namespace fs = std::filesystem;

// HDF5 reports errors through return values here; its own printing to stderr is switched off.
void quiet_hdf5() {
  static const bool done = [] {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    return true;
  }();
  (void)done;
}

// Closes an HDF5 handle of any kind on scope exit.
struct Handle {
  hid_t id = -1;
  herr_t (*close)(hid_t) = nullptr;
  Handle(hid_t i, herr_t (*c)(hid_t)) : id(i), close(c) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() {
    if (id >= 0 && close) close(id);
  }
  operator hid_t() const { return id; }
  bool ok() const { return id >= 0; }
};

// FNV-1a, 64 bits: the checksum of every dataset's bytes and name, in the order written.
struct Checksum {
  std::uint64_t h = 1469598103934665603ull;
  void add(const void* data, std::size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) {
      h ^= p[i];
      h *= 1099511628211ull;
    }
  }
  void add(const std::string& s) { add(s.data(), s.size()); }
};

// The element type of an array and its components per entry.
template <class T>
struct Elem;
template <>
struct Elem<float> {
  static hid_t type() { return H5T_NATIVE_FLOAT; }
  static constexpr int n = 1;
};
template <>
struct Elem<double> {
  static hid_t type() { return H5T_NATIVE_DOUBLE; }
  static constexpr int n = 1;
};
template <>
struct Elem<Vec3> {
  static hid_t type() { return H5T_NATIVE_DOUBLE; }
  static constexpr int n = 3;
};
template <>
struct Elem<Eigen::Quaterniond> {  // coefficients x, y, z, w
  static hid_t type() { return H5T_NATIVE_DOUBLE; }
  static constexpr int n = 4;
};
template <>
struct Elem<sph::Kind> {
  static hid_t type() { return H5T_NATIVE_UINT8; }
  static constexpr int n = 1;
};
template <>
struct Elem<std::int32_t> {
  static hid_t type() { return H5T_NATIVE_INT32; }
  static constexpr int n = 1;
};
template <>
struct Elem<std::int64_t> {
  static hid_t type() { return H5T_NATIVE_INT64; }
  static constexpr int n = 1;
};
template <>
struct Elem<std::uint32_t> {
  static hid_t type() { return H5T_NATIVE_UINT32; }
  static constexpr int n = 1;
};
template <>
struct Elem<std::int16_t> {
  static hid_t type() { return H5T_NATIVE_INT16; }
  static constexpr int n = 1;
};
template <>
struct Elem<std::uint16_t> {
  static hid_t type() { return H5T_NATIVE_UINT16; }
  static constexpr int n = 1;
};
template <>
struct Elem<std::uint64_t> {
  static hid_t type() { return H5T_NATIVE_UINT64; }
  static constexpr int n = 1;
};
template <>
struct Elem<std::uint8_t> {
  static hid_t type() { return H5T_NATIVE_UINT8; }
  static constexpr int n = 1;
};
template <>
struct Elem<std::array<double, 12>> {
  static hid_t type() { return H5T_NATIVE_DOUBLE; }
  static constexpr int n = 12;
};
static_assert(sizeof(Vec3) == 3 * sizeof(double));
static_assert(sizeof(Eigen::Quaterniond) == 4 * sizeof(double));
static_assert(sizeof(sph::Kind) == 1);

void write_string_attribute(hid_t obj, const char* name, const std::string& value, const std::string& file) {
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type, std::max<std::size_t>(1, value.size()));
  H5Tset_strpad(type, H5T_STR_NULLPAD);
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle attr(H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  std::string padded = value.empty() ? std::string(1, '\0') : value;
  if (!attr.ok() || H5Awrite(attr, type, padded.data()) < 0)
    throw IoError("cannot write the attribute " + std::string(name) + " to " + file);
}

template <class T>
void write_scalar_attribute(hid_t obj, const char* name, T value, const std::string& file) {
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle attr(H5Acreate2(obj, name, Elem<T>::type(), space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!attr.ok() || H5Awrite(attr, Elem<T>::type(), &value) < 0)
    throw IoError("cannot write the attribute " + std::string(name) + " to " + file);
}

// Whether an attribute exists; a failed query counts as absent.
bool has_attribute(hid_t obj, const char* name) { return H5Aexists(obj, name) > 0; }

std::string read_string_attribute(hid_t obj, const char* name, const std::string& file) {
  if (!has_attribute(obj, name))
    throw IoError("the checkpoint " + file + " must have the attribute " + name + ", got none (not a checkpoint?)");
  Handle attr(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  Handle type(H5Aget_type(attr), H5Tclose);
  if (!attr.ok() || !type.ok() || H5Tget_class(type) != H5T_STRING || H5Tis_variable_str(type) > 0)
    throw IoError("the checkpoint " + file + ": attribute " + name + " must be a fixed-length string");
  const std::size_t size = H5Tget_size(type);
  std::string s(size, '\0');
  Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(mem, size);
  H5Tset_strpad(mem, H5T_STR_NULLPAD);
  if (H5Aread(attr, mem, s.data()) < 0)
    throw IoError("the checkpoint " + file + ": attribute " + name + " cannot be read (damaged?)");
  while (!s.empty() && s.back() == '\0') s.pop_back();
  return s;
}

template <class T>
T read_scalar_attribute(hid_t obj, const char* name, const std::string& file) {
  if (!has_attribute(obj, name))
    throw IoError("the checkpoint " + file + " must have the attribute " + name + ", got none (not a checkpoint?)");
  Handle attr(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  T v{};
  if (!attr.ok() || H5Aread(attr, Elem<T>::type(), &v) < 0)
    throw IoError("the checkpoint " + file + ": attribute " + name + " cannot be read (damaged?)");
  return v;
}

// Writes the state's datasets (the visitor of FluidSystem::visit_state).
class Writer {
 public:
  Writer(hid_t file, std::string path) : file_(file), path_(std::move(path)) {
    lcpl_ = H5Pcreate(H5P_LINK_CREATE);
    H5Pset_create_intermediate_group(lcpl_, 1);
  }
  ~Writer() { H5Pclose(lcpl_); }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  template <class T, class A>
  void array(const std::string& name, const std::vector<T, A>& a, const char* units) {
    write(name, Elem<T>::type(), Elem<T>::n, a.data(), a.size(), sizeof(T) * a.size(), units, true);
  }
  template <class T>
  void value(const std::string& name, const T& x, const char* units) {
    if constexpr (std::is_same_v<T, bool>) {
      const std::uint8_t b = x ? 1 : 0;
      write(name, H5T_NATIVE_UINT8, 1, &b, 1, 1, units, false);
    } else if constexpr (std::is_same_v<T, int>) {
      const std::int32_t i = x;
      write(name, H5T_NATIVE_INT32, 1, &i, 1, 4, units, false);
    } else {
      write(name, Elem<T>::type(), Elem<T>::n, &x, 1, sizeof(T), units, false);
    }
  }
  // A group named after what it holds (a marker group's or a body's name).
  void label(const std::string& group, const std::string& name) {
    std::string g = group;
    if (!g.empty() && g.back() == '/') g.pop_back();
    Handle h(H5Gcreate2(file_, g.c_str(), lcpl_, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
    if (!h.ok()) throw IoError("cannot create the group " + g + " in " + path_);
    write_string_attribute(h, "name", name, path_);
    sum_.add(g);
    sum_.add(name);
  }
  std::uint64_t checksum() const { return sum_.h; }

 private:
  void write(const std::string& name, hid_t type, int comps, const void* data, std::size_t n,
             std::size_t bytes, const char* units, bool is_array) {
    hsize_t dims[2] = {static_cast<hsize_t>(n), static_cast<hsize_t>(comps)};
    const int rank = is_array ? (comps == 1 ? 1 : 2) : 1;
    if (!is_array) dims[0] = static_cast<hsize_t>(comps);
    Handle space(H5Screate_simple(rank, dims, nullptr), H5Sclose);
    Handle dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
    if (is_array && n > 0) {
      hsize_t chunk[2] = {std::min<hsize_t>(dims[0], 1u << 15), dims[1]};
      H5Pset_chunk(dcpl, rank, chunk);
      H5Pset_fletcher32(dcpl);
    }
    Handle ds(H5Dcreate2(file_, name.c_str(), type, space, lcpl_, dcpl, H5P_DEFAULT), H5Dclose);
    if (!ds.ok() || (bytes > 0 && H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0))
      throw IoError("cannot write the dataset " + name + " to " + path_ + " (is the disk full?)");
    write_string_attribute(ds, "units", units, path_);
    sum_.add(name);
    sum_.add(data, bytes);
  }
  hid_t file_;
  std::string path_;
  hid_t lcpl_;
  Checksum sum_;
};

// Reads them back into the live state.
class Reader {
 public:
  Reader(hid_t file, std::string path) : file_(file), path_(std::move(path)) {}

  template <class T, class A>
  void array(const std::string& name, std::vector<T, A>& a, const char*) {
    Handle ds = open(name);
    Handle space(H5Dget_space(ds), H5Sclose);
    const int rank = H5Sget_simple_extent_ndims(space);
    hsize_t dims[2] = {0, 1};
    const int want_rank = Elem<T>::n == 1 ? 1 : 2;
    if (rank != want_rank || H5Sget_simple_extent_dims(space, dims, nullptr) < 0 ||
        (rank == 2 && dims[1] != static_cast<hsize_t>(Elem<T>::n)))
      fail(name, "has the wrong shape");
    same_type(ds, name, Elem<T>::type());
    a.resize(static_cast<std::size_t>(dims[0]));
    if (!a.empty() && H5Dread(ds, Elem<T>::type(), H5S_ALL, H5S_ALL, H5P_DEFAULT, a.data()) < 0)
      fail(name, "cannot be read (damaged: checksum error?)");
    sum_.add(name);
    sum_.add(a.data(), sizeof(T) * a.size());
  }
  template <class T>
  void value(const std::string& name, T& x, const char*) {
    if constexpr (std::is_same_v<T, bool>) {
      std::uint8_t b = 0;
      read_value(name, H5T_NATIVE_UINT8, 1, &b, 1);
      x = b != 0;
    } else if constexpr (std::is_same_v<T, int>) {
      std::int32_t i = 0;
      read_value(name, H5T_NATIVE_INT32, 1, &i, 4);
      x = i;
    } else {
      read_value(name, Elem<T>::type(), Elem<T>::n, &x, sizeof(T));
    }
  }
  void label(const std::string& group, const std::string& name) {
    std::string g = group;
    if (!g.empty() && g.back() == '/') g.pop_back();
    if (H5Lexists(file_, g.c_str(), H5P_DEFAULT) <= 0) fail(g, "is missing (the checkpoint of another scene?)");
    Handle h(H5Gopen2(file_, g.c_str(), H5P_DEFAULT), H5Gclose);
    if (!h.ok()) fail(g, "cannot be opened");
    const std::string got = read_string_attribute(h, "name", path_);
    if (got != name)
      throw InputError("the checkpoint " + path_ + ": " + g + " must be '" + name + "', got '" + got +
                       "' (the checkpoint of another scene?)");
    sum_.add(g);
    sum_.add(name);
  }
  std::uint64_t checksum() const { return sum_.h; }

 private:
  [[noreturn]] void fail(const std::string& name, const std::string& what) const {
    throw IoError("the checkpoint " + path_ + ": " + name + " " + what);
  }
  // "int64", "uint32", "float64", ... of an integer or floating-point type.
  static std::string type_name(hid_t t) {
    const H5T_class_t c = H5Tget_class(t);
    const std::string bits = std::to_string(8 * H5Tget_size(t));
    if (c == H5T_FLOAT) return "float" + bits;
    if (c == H5T_INTEGER) return (H5Tget_sign(t) == H5T_SGN_NONE ? "uint" : "int") + bits;
    return "a type of class " + std::to_string(static_cast<int>(c)) + ", " + bits + " bits";
  }
  // The stored elements must be of the type read: HDF5 would convert between integer types,
  // and a checkpoint of another build (ids of 64 bits before 2026-12-22) would then be refused
  // only by its checksum, as if damaged.
  void same_type(hid_t ds, const std::string& name, hid_t want) const {
    Handle stored(H5Dget_type(ds), H5Tclose);
    if (!stored.ok()) fail(name, "cannot be read (damaged?)");
    Handle native(H5Tget_native_type(stored, H5T_DIR_DEFAULT), H5Tclose);
    if (!native.ok() || H5Tequal(native, want) <= 0)
      fail(name, "holds " + type_name(native.ok() ? native.id : stored.id) + " where this build reads " +
                     type_name(want) + " (a checkpoint written by another build of the engine: restart it with that build)");
  }
  Handle open(const std::string& name) {
    // H5Lexists on a path needs each intermediate link; check them one by one.
    for (std::size_t k = name.find('/'); ; k = name.find('/', k + 1)) {
      const std::string part = k == std::string::npos ? name : name.substr(0, k);
      if (H5Lexists(file_, part.c_str(), H5P_DEFAULT) <= 0) fail(name, "is missing (damaged, or another scene?)");
      if (k == std::string::npos) break;
    }
    Handle ds(H5Dopen2(file_, name.c_str(), H5P_DEFAULT), H5Dclose);
    if (!ds.ok()) fail(name, "cannot be opened (damaged?)");
    return Handle(std::exchange(ds.id, -1), H5Dclose);
  }
  void read_value(const std::string& name, hid_t type, int comps, void* out, std::size_t bytes) {
    Handle ds = open(name);
    Handle space(H5Dget_space(ds), H5Sclose);
    if (H5Sget_simple_extent_npoints(space) != comps) fail(name, "has the wrong size");
    same_type(ds, name, type);
    if (H5Dread(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out) < 0) fail(name, "cannot be read (damaged?)");
    sum_.add(name);
    sum_.add(out, bytes);
  }
  hid_t file_;
  std::string path_;
  Checksum sum_;
};

// The Bullet side and the coupling: the same for writing and reading.
template <class V>
void visit_rigid(V& v, rigid::RigidWorld& rw, std::vector<rigid::RigidWorld::BodySnapshot>& snaps,
                 double& time) {
  v.value("rigid/time", time, "s");
  for (int i = 0; i < rw.body_count(); ++i) {
    rigid::RigidWorld::BodySnapshot& s = snaps[i];
    const std::string at = "rigid/bodies/" + std::to_string(i) + "/";
    v.label(at, rw.name(rigid::BodyId{i}));
    v.value(at + "transform", s.transform, "centre-of-mass transform: basis row-major (1), origin (m)");
    v.value(at + "interpolation_transform", s.interpolation_transform,
            "Bullet's interpolation transform: basis row-major (1), origin (m)");
    v.value(at + "linear_velocity", s.linear_velocity, "m/s (coupled: the half-step velocity)");
    v.value(at + "angular_velocity", s.angular_velocity, "rad/s (coupled: the half-step velocity)");
    v.value(at + "interpolation_linear_velocity", s.interpolation_linear_velocity, "m/s");
    v.value(at + "interpolation_angular_velocity", s.interpolation_angular_velocity, "rad/s");
    v.value(at + "linear_damping", s.linear_damping, "1");
    v.value(at + "angular_damping", s.angular_damping, "1");
    v.value(at + "activation_state", s.activation_state, "Bullet activation state");
    v.value(at + "deactivation_time", s.deactivation_time, "s");
    v.value(at + "prescribed", s.prescribed, "bool: follows a kinematic motion");
    v.value(at + "motion_s0_position", s.s0.position, "m");
    v.value(at + "motion_s0_orientation", s.s0.orientation, "quaternion (x, y, z, w)");
    v.value(at + "motion_s0_velocity", s.s0.velocity, "m/s");
    v.value(at + "motion_s0_angular_velocity", s.s0.angular_velocity, "rad/s");
    v.value(at + "motion_t0", s.t0, "s");
  }
}

// Bullet's contact manifolds (RigidWorld::contacts): the pair and its points' bytes.
template <class V>
void visit_contacts(V& v, std::vector<rigid::RigidWorld::ContactSnapshot>& c) {
  std::int64_t n = static_cast<std::int64_t>(c.size());
  v.value("rigid/contact_count", n, "Bullet contact manifolds between the world's bodies");
  if (n < 0 || n > 1000000) throw IoError("the checkpoint's rigid/contact_count must be in [0, 1e6], got " + std::to_string(n));
  c.resize(static_cast<std::size_t>(n));
  for (std::size_t k = 0; k < c.size(); ++k) {
    const std::string at = "rigid/contacts/" + std::to_string(k) + "/";
    v.value(at + "body0", c[k].body0, "index of rigid/bodies");
    v.value(at + "body1", c[k].body1, "index of rigid/bodies");
    std::vector<std::uint8_t>& p = c[k].points;
    v.array(at + "points", p, "Bullet btManifoldPoint bytes, one per cached contact point");
  }
}

template <class V>
void visit_coupling(V& v, CouplingState& c) {
  v.value("coupling/dt_prev", c.dt_prev, "s");
  std::uint64_t removed = c.removed;
  v.value("coupling/removed", removed, "1");
  c.removed = static_cast<std::size_t>(removed);
  v.array("coupling/v", c.v, "m/s: each coupled body's velocity after the last step");
  v.array("coupling/w", c.w, "rad/s");
}

}  // namespace

Json simulation_keys(const Json& scene) {
  Json j = scene;
  if (j.is_object())
    for (const char* k : {"end_time", "threads", "description", "output"}) j.erase(k);
  return j;
}

void write_checkpoint(const World& world, const std::string& path, const std::string& scene_json,
                      const std::string& output_json) {
  quiet_hdf5();
  const std::string tmp = path + ".tmp";
  // The state is only read: visit_state takes references for the reader's sake.
  World& w = const_cast<World&>(world);
  {
    Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
    // The newest format: it checksums the metadata (the superblock, object headers).
    H5Pset_libver_bounds(fapl, H5F_LIBVER_LATEST, H5F_LIBVER_LATEST);
    // No file locks: the file is written under a temporary name and renamed, and cluster file
    // systems (where preempted jobs run) often refuse them.
    H5Pset_file_locking(fapl, false, true);
    Handle file(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl), H5Fclose);
    if (!file.ok()) throw IoError("cannot create the checkpoint " + tmp + " (is the directory writable?)");
    Writer wr(file, tmp);
    sph::FluidSystem& fl = w.fluid_system();
    fl.visit_state(wr);
    rigid::RigidWorld& rw = w.rigid_world();
    std::vector<rigid::RigidWorld::BodySnapshot> snaps;
    for (int i = 0; i < rw.body_count(); ++i) snaps.push_back(rw.snapshot(rigid::BodyId{i}));
    double rtime = rw.time();
    visit_rigid(wr, rw, snaps, rtime);
    std::vector<rigid::RigidWorld::ContactSnapshot> contacts = rw.contacts();
    visit_contacts(wr, contacts);
    CouplingState c = w.coupling_state();
    visit_coupling(wr, c);
    write_string_attribute(file, "format", kCheckpointFormat, tmp);
    write_string_attribute(file, "engine_version", engine_version(), tmp);
    write_string_attribute(file, "scene", scene_json, tmp);
    write_string_attribute(file, "output", output_json, tmp);
    write_scalar_attribute<double>(file, "time", fl.time(), tmp);
    write_scalar_attribute<std::int64_t>(file, "steps", fl.step_count(), tmp);
    write_scalar_attribute<std::int32_t>(file, "group_count", fl.group_count(), tmp);
    write_scalar_attribute<std::int32_t>(file, "rigid_body_count", rw.body_count(), tmp);
    write_scalar_attribute<std::uint64_t>(file, "checksum_fnv1a64", wr.checksum(), tmp);
    if (H5Fflush(file, H5F_SCOPE_GLOBAL) < 0) throw IoError("cannot flush the checkpoint " + tmp);
    if (H5Fclose(file.id) < 0) {
      file.id = -1;
      throw IoError("cannot close the checkpoint " + tmp + " (is the disk full?)");
    }
    file.id = -1;
  }
  // On disk before it replaces the old one; then the rename itself on disk.
  const int fd = ::open(tmp.c_str(), O_RDONLY);
  if (fd < 0 || ::fsync(fd) != 0) {
    if (fd >= 0) ::close(fd);
    throw IoError("cannot fsync the checkpoint " + tmp + ": " + std::strerror(errno));
  }
  ::close(fd);
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw IoError("renaming " + tmp + " to " + path + " failed: " + ec.message());
  fs::path dir = fs::path(path).parent_path();
  if (dir.empty()) dir = ".";
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}

namespace {

Handle open_checkpoint(const std::string& path) {
  quiet_hdf5();
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw IoError("the checkpoint " + path + " must be a file, got none");
  if (H5Fis_hdf5(path.c_str()) <= 0)
    throw IoError("the checkpoint " + path + " must be an HDF5 file, got something else (damaged or truncated?)");
  Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  H5Pset_file_locking(fapl, false, true);
  Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, fapl), H5Fclose);
  if (!file.ok()) throw IoError("the checkpoint " + path + " cannot be opened (damaged or truncated?)");
  return Handle(std::exchange(file.id, -1), H5Fclose);
}

CheckpointInfo info_of(hid_t file, const std::string& path) {
  CheckpointInfo i;
  i.path = path;
  i.format = read_string_attribute(file, "format", path);
  if (i.format != kCheckpointFormat)
    throw IoError("the checkpoint " + path + " must be of the format '" + kCheckpointFormat + "', got '" +
                  i.format + "'");
  i.engine_version = read_string_attribute(file, "engine_version", path);
  if (i.engine_version != engine_version())
    throw InputError("the checkpoint " + path + " must have been written by engine version " + engine_version() +
                     ", got one of version " + i.engine_version);
  i.scene = read_string_attribute(file, "scene", path);
  i.output = read_string_attribute(file, "output", path);
  i.time = read_scalar_attribute<double>(file, "time", path);
  i.steps = read_scalar_attribute<std::int64_t>(file, "steps", path);
  return i;
}

}  // namespace

CheckpointInfo read_checkpoint_info(const std::string& path) {
  Handle file = open_checkpoint(path);
  return info_of(file, path);
}

void read_checkpoint(World& world, const std::string& path, const std::string& scene_json) {
  Handle file = open_checkpoint(path);
  const CheckpointInfo info = info_of(file, path);
  {
    Json saved, given;
    try {
      saved = simulation_keys(Json::parse(info.scene));
      given = simulation_keys(Json::parse(scene_json));
    } catch (const std::exception& e) {
      throw IoError("the checkpoint " + path + ": its scene must be JSON, got an error: " + e.what());
    }
    if (saved != given) {
      std::string key;
      if (saved.is_object() && given.is_object())
        for (auto it = given.begin(); it != given.end(); ++it)
          if (!saved.contains(it.key()) || saved[it.key()] != it.value()) {
            key = it.key();
            break;
          }
      throw InputError("the checkpoint " + path + " must be of the same scene, got one that differs" +
                       (key.empty() ? std::string() : " in '" + key + "'"));
    }
  }
  sph::FluidSystem& fl = world.fluid_system();
  rigid::RigidWorld& rw = world.rigid_world();
  if (read_scalar_attribute<std::int32_t>(file, "group_count", path) != fl.group_count() ||
      read_scalar_attribute<std::int32_t>(file, "rigid_body_count", path) != rw.body_count())
    throw InputError("the checkpoint " + path + " must have the scene's " + std::to_string(fl.group_count()) +
                     " marker groups and " + std::to_string(rw.body_count()) +
                     " rigid bodies, got other counts (another scene?)");
  Reader rd(file, path);
  try {
    fl.visit_state(rd);
  } catch (const sph::InputError& e) {
    throw IoError("the checkpoint " + path + ": " + e.what());
  }
  std::vector<rigid::RigidWorld::BodySnapshot> snaps(rw.body_count());
  double rtime = 0.0;
  visit_rigid(rd, rw, snaps, rtime);
  std::vector<rigid::RigidWorld::ContactSnapshot> contacts;
  visit_contacts(rd, contacts);
  CouplingState c;
  visit_coupling(rd, c);
  const std::uint64_t sum = read_scalar_attribute<std::uint64_t>(file, "checksum_fnv1a64", path);
  if (sum != rd.checksum())
    throw IoError("the checkpoint " + path + " must match its checksum, got different data (damaged)");
  try {
    fl.restored();
  } catch (const sph::InputError& e) {
    throw IoError("the checkpoint " + path + ": " + e.what());
  }
  for (int i = 0; i < rw.body_count(); ++i) rw.restore(rigid::BodyId{i}, snaps[i]);
  rw.set_time(rtime);
  rw.restore_contacts(contacts);
  world.set_coupling_state(c);
}

}  // namespace fsi

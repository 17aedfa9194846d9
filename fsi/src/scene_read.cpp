// Reading scene files: JSON text to a resolved Scene, every value checked against the table.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "scene_internal.hpp"

namespace fsi {

namespace scene_detail {

// --- errors ---

// Invalid UTF-8 (a string from the C++ or Python API) is shown with U+FFFD, not thrown on.
std::string show(const Json* v) {
  return v ? v->dump(-1, ' ', false, Json::error_handler_t::replace) : std::string("nothing");
}

void fail(const std::string& path, const std::string& expected, const Json* got) {
  throw InputError(path + " must be " + expected + ", got " + show(got));
}

namespace {

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] != b[j - 1])});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

bool array_of(const Json* v, std::size_t n, bool (Json::*is)() const noexcept) {
  if (!v || !v->is_array() || v->size() != n) return false;
  for (const Json& x : *v)
    if (!(x.*is)()) return false;
  return true;
}

}  // namespace

void unknown_key(const std::string& path, const std::string& key, const ObjectSpec& spec) {
  std::string best;
  std::size_t best_d = 3;
  std::string all;
  for (const KeySpec* k : spec.keys) {
    const std::size_t d = edit_distance(key, k->name);
    if (d < best_d) {
      best_d = d;
      best = k->name;
    }
    all += (all.empty() ? "" : ", ") + k->name;
  }
  std::string msg = child_path(path, key) + " is not a known key";
  if (!best.empty()) msg += " (did you mean \"" + best + "\"?)";
  msg += "; expected one of: " + all;
  throw InputError(msg);
}

std::string or_list(const std::string& alternatives) {
  std::vector<std::string> parts;
  std::stringstream ss(alternatives);
  for (std::string p; std::getline(ss, p, '|');) parts.push_back(p);
  std::string out;
  for (std::size_t i = 0; i < parts.size(); ++i)
    out += (i == 0 ? "" : i + 1 == parts.size() ? " or " : ", ") + parts[i];
  return out;
}

std::string child_path(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}

std::string item_path(const std::string& key, std::size_t i) {
  return key + "[" + std::to_string(i) + "]";
}

void check_value(const KeySpec& k, const Json* v, const std::string& path, const std::string& variant) {
  if (k.choices) {
    if (!v || !k.choices->find(*v)) fail(path, k.choices->list(), v);
    return;
  }
  switch (k.type) {
    case Type::Number:
      if (!v || !v->is_number()) fail(path, "a number", v);
      break;
    case Type::Integer: {
      if (!v || !v->is_number()) fail(path, "an integer", v);
      const double x = v->get<double>();
      if (x != std::floor(x) || std::abs(x) > 2e9) fail(path, "an integer", v);
      break;
    }
    case Type::Boolean:
      if (!v || !v->is_boolean()) fail(path, "true or false", v);
      break;
    case Type::String:
      if (!v || !v->is_string()) fail(path, "a string", v);
      break;
    case Type::Vector:
      if (!array_of(v, 3, &Json::is_number)) fail(path, "a 3-vector [x, y, z] of numbers", v);
      break;
    case Type::Bool3:
      if (!array_of(v, 3, &Json::is_boolean)) fail(path, "three booleans [x, y, z]", v);
      break;
    case Type::Quaternion: {
      if (!array_of(v, 4, &Json::is_number)) fail(path, "a quaternion [w, x, y, z] of numbers", v);
      rigid::Quat q;
      from_value(*v, q);
      if (!(q.norm() > 1e-12)) fail(path, "a quaternion of non-zero norm", v);
      break;
    }
    case Type::Object:
      if (!v || !v->is_object()) fail(path, "an object {...}", v);
      break;
    case Type::Array:
      if (!v || !v->is_array()) fail(path, "an array [...]", v);
      break;
  }
  if (const KeyRange* r = k.range_for(variant)) {
    bool inside = true;
    if (v->is_array())
      for (const Json& x : *v) inside = inside && r->contains(x.get<double>());
    else
      inside = r->contains(v->get<double>());
    if (!inside) fail(path, r->text(), v);
  }
}

}  // namespace scene_detail

using namespace scene_detail;

namespace {

// Reads one JSON object against its table: unknown keys, and keys of another variant than the
// selector's, are refused on construction; the getters return the value given, else the
// table's default, checked against the table.
class Reader {
 public:
  Reader(const Json& j, std::string at, const ObjectSpec& spec) : j_(j), path_(std::move(at)), spec_(spec) {
    if (!j.is_object()) fail(path_.empty() ? "the scene" : path_, "an object {...}", &j);
    for (const auto& item : j.items())
      if (!spec.find(item.key())) unknown_key(path_, item.key(), spec);
    if (spec.selector.empty()) return;
    variant_ = string(spec.selector);
    for (const auto& item : j.items()) {
      const KeySpec* k = spec.find(item.key());
      if (!k->applies_to(variant_))
        throw InputError(path(item.key()) + " does not apply to " + spec.variant_what + " \"" + variant_ +
                         "\" (only to " + or_list(k->only) + ")");
    }
  }

  std::string path(const std::string& key) const { return child_path(path_, key); }
  const std::string& path() const { return path_; }
  // The selector's value ("" for objects without variants).
  const std::string& variant() const { return variant_; }

  // The value given (non-null), or nullptr.
  const Json* given(const std::string& key) const {
    spec(key);
    const auto it = j_.find(key);
    if (it == j_.end() || it->is_null()) return nullptr;
    return &*it;
  }
  bool has(const std::string& key) const { return given(key) != nullptr; }
  // The value given, else the default (null if there is none).
  const Json& value(const std::string& key) const {
    if (const Json* v = given(key)) return *v;
    return spec(key).default_value;
  }
  const Json* value_ptr(const std::string& key) const {
    const Json& v = value(key);
    return v.is_null() ? nullptr : &v;
  }
  // The value checked against the table; nullptr for an optional key not given.
  const Json* checked(const std::string& key) const {
    const KeySpec& k = spec(key);
    const Json* v = value_ptr(key);
    if (!v && k.presence == Presence::Optional) return nullptr;
    check_value(k, v, path(key), variant_);
    return v;
  }
  // A key's value; for an optional key, only once has() said it is given.
  template <class V>
  V get(const std::string& key) const {
    const Json* v = checked(key);
    if (!v) throw std::logic_error("scene reader: " + path(key) + " is optional and not given");
    V x{};
    from_value(*v, x);
    return x;
  }
  std::string string(const std::string& key) const { return get<std::string>(key); }
  Vec3 vec3(const std::string& key) const { return get<Vec3>(key); }
  // A choice key's value (the enum's).
  int choice(const std::string& key) const { return spec(key).choices->find(*checked(key))->value; }
  const Json& array(const std::string& key) const { return *checked(key); }

  const KeySpec& spec(const std::string& key) const {
    const KeySpec* k = spec_.find(key);
    if (!k) throw std::logic_error("scene reader: key '" + key + "' missing from the table of " + spec_.name);
    return *k;
  }

 private:
  const Json& j_;
  std::string path_;
  const ObjectSpec& spec_;
  std::string variant_;
};

// Sets every key the table reads alone (Key::set) that applies to the object's variant; entry
// `index` of an array is named by the table's prefix when it has no name.
template <class T>
void read_keys(const Reader& r, const Table<T>& t, T& o, std::size_t index = 0) {
  for (const Key<T>& k : t.keys()) {
    if (!k.set || !k.applies_to(r.variant())) continue;
    const Json* v = r.checked(k.name);
    if (!v) {
      if (!k.name_prefix.empty()) k.set(o, Json(k.name_prefix + std::to_string(index)));
      continue;
    }
    k.set(o, k.choices ? Json(k.choices->find(*v)->value) : *v);
  }
}

void read_fluid(const Reader& r, sph::FluidParams& f) {
  read_keys(r, fluid_table(), f);
  if (f.c0 == 0.0 && f.v_max == 0.0)
    throw InputError(r.path("sound_speed") + " must be > 0, or " + r.path("max_velocity") +
                     " > 0 to derive it from, got sound_speed 0 and max_velocity 0");
}

void require_box(const Reader& r, const Vec3& lo, const Vec3& hi) {
  for (int k = 0; k < 3; ++k)
    if (!(hi[k] > lo[k]))
      throw InputError(r.path("hi") + " must be > " + r.path("lo") + " on every axis, got lo " +
                       to_value(lo).dump() + " and hi " + to_value(hi).dump());
}

// Loads the mesh a block or body names: closed, in its body frame (the convex hull's, `hull`).
MeshDef read_mesh(const Reader& r, const std::string& base_dir, bool hull) {
  namespace fs = std::filesystem;
  MeshDef m;
  fs::path p(r.string("mesh"));
  if (p.is_relative() && !base_dir.empty()) p = fs::path(base_dir) / p;
  m.file = fs::absolute(p).lexically_normal().string();
  m.scale = r.get<double>("scale");
  m.position = r.vec3("position");
  m.orientation = r.get<rigid::Quat>("orientation");
  try {
    load_mesh(m, hull);
  } catch (const InputError& e) {
    throw InputError(r.path("mesh") + ": " + e.what());
  }
  return m;
}

FluidBlockDef read_block(const Reader& r, std::size_t i, const std::string& base_dir) {
  FluidBlockDef b;
  read_keys(r, block_table(), b, i);
  if (static_cast<BlockShape>(r.choice("shape")) == BlockShape::Mesh) b.mesh = read_mesh(r, base_dir, false);
  else require_box(r, b.lo, b.hi);
  return b;
}

WallDef read_wall(const Reader& r, std::size_t i) {
  WallDef w;
  read_keys(r, wall_table(), w, i);
  if (w.type == WallType::Plane) {
    // The extent defaults to the domain's; resolved with the domain.
    w.lo = r.has("lo") ? r.vec3("lo") : Vec3::Constant(std::nan(""));
    w.hi = r.has("hi") ? r.vec3("hi") : Vec3::Constant(std::nan(""));
  } else {
    w.lo = r.vec3("lo");
    w.hi = r.vec3("hi");
    require_box(r, w.lo, w.hi);
  }
  return w;
}

rigid::KinematicMotion read_kinematic(const Reader& r, const Vec3& position) {
  using K = rigid::KinematicMotion;
  switch (static_cast<K::Kind>(r.choice("type"))) {
    case K::Kind::Linear: return K::linear(r.vec3("velocity"));
    case K::Kind::Sinusoidal: return K::sinusoidal(r.vec3("amplitude"), r.get<double>("frequency"), r.get<double>("phase"));
    case K::Kind::Rotation: return K::rotation(r.vec3("angular_velocity"), r.has("pivot") ? r.vec3("pivot") : position);
    default: return K::hold();
  }
}

BodySpec read_body(const Reader& r, std::size_t i, const std::string& base_dir) {
  BodySpec b;
  rigid::BodyDesc& d = b.desc;
  read_keys(r, body_table(), b, i);
  if (d.shape == rigid::ShapeKind::ConvexHull || d.shape == rigid::ShapeKind::Mesh) {
    b.mesh = read_mesh(r, base_dir, d.shape == rigid::ShapeKind::ConvexHull);
    d.mesh = b.mesh->body.mesh;
    rigid::place_file_frame(d, b.mesh->X_WM(), b.mesh->body.X_MB);
  }
  if (r.has("kinematic") && d.motion != rigid::Motion::Kinematic)
    throw InputError(r.path("kinematic") + " applies to a kinematic body only, got motion " +
                     r.value("motion").dump());
  if (d.motion == rigid::Motion::Kinematic)
    d.kinematic = read_kinematic(Reader(r.has("kinematic") ? r.value("kinematic") : Json::object(),
                                        r.path("kinematic"), kinematic_table().spec()),
                                 d.position);
  if (d.motion == rigid::Motion::Dynamic) {
    if (r.has("density") && r.has("mass"))
      throw InputError(r.path("density") + " and " + r.path("mass") +
                       " must not both be given, got density " + r.value("density").dump() +
                       " and mass " + r.value("mass").dump());
    if (!r.has("density") && !r.has("mass"))
      throw InputError(r.path("density") + " or " + r.path("mass") +
                       " must be given for a dynamic body, got neither");
  }
  return b;
}

JointSpec read_joint(const Reader& r, std::size_t i, const Scene& s) {
  JointSpec j;
  read_keys(r, joint_table(), j, i);
  if (s.body_index(j.a) < 0) fail(r.path("a"), "the name of a body", r.value_ptr("a"));
  if (r.has("b")) {
    if (s.body_index(j.b) < 0) fail(r.path("b"), "the name of a body (or absent: the world)", r.value_ptr("b"));
    if (j.b == j.a) fail(r.path("b"), "a body other than a", r.value_ptr("b"));
  }
  if (j.type == rigid::JointKind::Hinge || j.type == rigid::JointKind::Slider) {
    if (!(j.axis.norm() > 1e-12)) fail(r.path("axis"), "a non-zero vector", r.value_ptr("axis"));
    if (j.lower.has_value() != j.upper.has_value())
      throw InputError(r.path(j.lower ? "upper" : "lower") + " must be given with " +
                       r.path(j.lower ? "lower" : "upper") + ", got nothing");
    if (j.lower && !(*j.upper >= *j.lower)) fail(r.path("upper"), ">= lower", r.value_ptr("upper"));
  }
  return j;
}

ProbeDef read_probe(const Reader& r, std::size_t i) {
  ProbeDef p;
  read_keys(r, probe_table(), p, i);
  return p;
}

void read_output(const Reader& r, OutputSpec& o) {
  read_keys(r, output_table(), o);
  if (o.directory.empty()) fail(r.path("directory"), "a non-empty path", r.value_ptr("directory"));
}

// Bounding box of what the scene puts in the domain (fluid, walls with their markers, bodies).
void grow(Vec3& lo, Vec3& hi, const Vec3& a, const Vec3& b) {
  lo = lo.cwiseMin(a);
  hi = hi.cwiseMax(b);
}

double bounding_radius(const rigid::BodyDesc& d) {
  switch (d.shape) {
    case rigid::ShapeKind::Box: return d.half_extents.norm();
    case rigid::ShapeKind::Sphere: return d.radius;
    case rigid::ShapeKind::Cylinder: return std::hypot(d.radius, d.half_height);
    case rigid::ShapeKind::Capsule: return d.radius + d.half_height;
    case rigid::ShapeKind::ConvexHull:
    case rigid::ShapeKind::Mesh: {
      double r = 0.0;
      for (const Vec3& v : d.mesh->vertices) r = std::max(r, v.norm());
      return r;
    }
  }
  return 0.0;
}

void resolve_domain(const Reader& r, Scene& s) {
  sph::Domain& dom = s.solver.domain;
  read_keys(r, domain_table(), dom);
  const bool has_lo = r.has("lo"), has_hi = r.has("hi");
  if (has_lo) dom.lo = r.vec3("lo");
  if (has_hi) dom.hi = r.vec3("hi");
  double margin = 0.0;
  if (!has_lo || !has_hi) {
    const double inf = std::numeric_limits<double>::infinity();
    Vec3 lo = Vec3::Constant(inf), hi = Vec3::Constant(-inf);
    Vec3 flo = lo, fhi = hi;  // fluid only: the periodic extent
    const double dx = s.solver.dx;
    const double support = 2.0 * s.solver.h_over_dx * dx;
    const double layer_depth = std::ceil(support / dx - 1e-9) * dx;
    for (const auto& b : s.fluid_blocks) {
      Vec3 a = b.lo, c = b.hi;
      if (b.mesh) {
        a = Vec3::Constant(inf), c = Vec3::Constant(-inf);
        const Eigen::Isometry3d X_WB = b.mesh->X_WM() * b.mesh->body.X_MB;
        for (const Vec3& v : b.mesh->body.mesh->vertices) grow(a, c, X_WB * v, X_WB * v);
      }
      grow(lo, hi, a, c);
      grow(flo, fhi, a, c);
    }
    for (const auto& w : s.walls) {
      const double depth = w.layers > 0 ? w.layers * dx : layer_depth;
      if (w.type == WallType::Tank) {
        grow(lo, hi, w.lo - Vec3::Constant(depth), w.hi + Vec3::Constant(depth));
        grow(flo, fhi, w.lo, w.hi);
      } else if (w.type == WallType::SolidBox) {
        grow(lo, hi, w.lo, w.hi);
      } else {
        Vec3 a = w.lo, b = w.hi;
        a[w.axis] = b[w.axis] = w.offset;
        a[w.axis] -= w.side > 0 ? depth : 0.0;
        b[w.axis] += w.side > 0 ? 0.0 : depth;
        for (int k = 0; k < 3; ++k)
          if (std::isnan(a[k]) || std::isnan(b[k])) a[k] = inf, b[k] = -inf;  // extent: the domain's
        grow(lo, hi, a, b);
      }
    }
    for (const auto& b : s.bodies) {
      const Vec3 e = Vec3::Constant(bounding_radius(b.desc));
      grow(lo, hi, b.desc.position - e, b.desc.position + e);
    }
    if (!(hi.x() >= lo.x() && hi.y() >= lo.y() && hi.z() >= lo.z()))
      throw InputError(r.path("lo") + " and " + r.path("hi") +
                       " must be given for a scene without fluid blocks, walls or bodies, got nothing");
    margin = r.has("margin") ? r.get<double>("margin") : std::max(4.0 * support, 0.25 * (hi - lo).maxCoeff());
    for (int k = 0; k < 3; ++k) {
      double a = lo[k] - margin, b = hi[k] + margin;
      if (dom.periodic[k]) {
        if (!(fhi[k] > flo[k]))
          throw InputError(r.path("lo") + " and " + r.path("hi") + " must be given along the periodic axis " +
                           "xyz"[k] + " of a scene without fluid blocks or tanks, got nothing");
        a = flo[k], b = fhi[k];
      }
      if (!has_lo) dom.lo[k] = a;
      if (!has_hi) dom.hi[k] = b;
    }
  }
  for (int k = 0; k < 3; ++k)
    if (!(dom.hi[k] > dom.lo[k]))
      throw InputError(r.path("hi") + " must be > " + r.path("lo") + " on every axis, got lo " +
                       to_value(dom.lo).dump() + " and hi " + to_value(dom.hi).dump());
  // Plane walls without an extent span the domain.
  for (auto& w : s.walls)
    for (int k = 0; k < 3; ++k) {
      if (std::isnan(w.lo[k])) w.lo[k] = dom.lo[k];
      if (std::isnan(w.hi[k])) w.hi[k] = dom.hi[k];
    }
}

template <class T, class F>
std::vector<T> read_array(const Reader& r, const std::string& key, F&& f) {
  std::vector<T> out;
  const Json& a = r.array(key);
  const ObjectSpec& spec = object_spec(r.spec(key).object);
  for (std::size_t i = 0; i < a.size(); ++i)
    out.push_back(f(Reader(a[i], child_path(r.path(), item_path(key, i)), spec), i));
  return out;
}

template <class T>
void require_unique_names(const std::vector<T>& items, const std::string& key,
                          std::string (*name_of)(const T&)) {
  for (std::size_t i = 0; i < items.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (name_of(items[i]) == name_of(items[j]))
        throw InputError(item_path(key, i) + ".name must be unique, got \"" + name_of(items[i]) +
                         "\" (also " + item_path(key, j) + ")");
}

}  // namespace

int Scene::body_index(const std::string& name) const {
  for (std::size_t i = 0; i < bodies.size(); ++i)
    if (bodies[i].desc.name == name) return static_cast<int>(i);
  return -1;
}

Scene parse_scene(const Json& j, const std::string& base_dir) {
  const Reader r(j, "", scene_table().spec());
  Scene s;
  read_keys(r, scene_table(), s);
  read_fluid(Reader(r.value("fluid"), "fluid", fluid_table().spec()), s.fluid);
  read_keys(Reader(r.value("solver"), "solver", solver_table().spec()), solver_table(), s.solver);
  s.solver.body_force = s.gravity + s.body_force;
  s.fluid_blocks = read_array<FluidBlockDef>(r, "fluid_blocks", [&](const Reader& br, std::size_t i) { return read_block(br, i, base_dir); });
  s.walls = read_array<WallDef>(r, "walls", read_wall);
  s.bodies = read_array<BodySpec>(r, "bodies", [&](const Reader& br, std::size_t i) { return read_body(br, i, base_dir); });
  s.joints = read_array<JointSpec>(r, "joints", [&](const Reader& jr, std::size_t i) { return read_joint(jr, i, s); });
  s.probes = read_array<ProbeDef>(r, "probes", read_probe);
  require_unique_names<FluidBlockDef>(s.fluid_blocks, "fluid_blocks", [](const FluidBlockDef& b) { return b.name; });
  require_unique_names<WallDef>(s.walls, "walls", [](const WallDef& w) { return w.name; });
  require_unique_names<BodySpec>(s.bodies, "bodies", [](const BodySpec& b) { return b.desc.name; });
  require_unique_names<JointSpec>(s.joints, "joints", [](const JointSpec& x) { return x.name; });
  require_unique_names<ProbeDef>(s.probes, "probes", [](const ProbeDef& p) { return p.name; });
  resolve_domain(Reader(r.value("domain"), "domain", domain_table().spec()), s);
  read_output(Reader(r.value("output"), "output", output_table().spec()), s.output);
  s.solver.threads = s.threads;
  return s;
}

namespace {

// Where a byte offset of `text` lies: 1-based line and column.
std::pair<std::size_t, std::size_t> line_column(const std::string& text, std::size_t offset) {
  offset = std::min(offset, text.size());
  std::size_t line = 1, col = 1;
  for (std::size_t i = 0; i < offset; ++i) {
    if (text[i] == '\n') {
      ++line;
      col = 1;
    } else {
      ++col;
    }
  }
  return {line, col};
}

// Tracks the path of the value being parsed, to name duplicate keys (and a number too large).
class DuplicateKeyCheck {
 public:
  // The path of the value being read: the last key of an object, the index in an array.
  std::string path() const {
    std::string p;
    for (const Level& l : stack_) {
      if (l.array) {
        p += '[';
        p += std::to_string(l.index);
        p += ']';
      } else {
        if (!p.empty()) p += '.';
        p += l.key;
      }
    }
    return p;
  }
  bool operator()(int, Json::parse_event_t e, Json& parsed) {
    using E = Json::parse_event_t;
    switch (e) {
      case E::object_start: stack_.push_back({false, 0, {}, ""}); break;
      case E::array_start: stack_.push_back({true, 0, {}, ""}); break;
      case E::key: {
        Level& l = stack_.back();
        l.key = parsed.get<std::string>();
        if (std::find(l.keys.begin(), l.keys.end(), l.key) != l.keys.end())
          throw InputError(path() + " must be given once, got it twice");
        l.keys.push_back(l.key);
        break;
      }
      case E::object_end:
      case E::array_end:
        stack_.pop_back();
        next();
        break;
      case E::value: next(); break;
    }
    return true;
  }

 private:
  struct Level {
    bool array;
    std::size_t index;
    std::vector<std::string> keys;
    std::string key;
  };
  void next() {
    if (!stack_.empty() && stack_.back().array) ++stack_.back().index;
  }
  std::vector<Level> stack_;
};

}  // namespace

std::string scene_detail::number_overflow_message(const std::string& at, const std::string& what) {
  // nlohmann: "[json.exception.out_of_range.406] number overflow parsing '1e400'"
  const std::size_t q = what.find('\''), r = what.rfind('\'');
  const std::string token = q != std::string::npos && r > q ? what.substr(q + 1, r - q - 1) : what;
  return (at.empty() ? std::string("the value") : at) +
         " must be a number of magnitude below 1.8e308 (a double), got " + token;
}

Json parse_json(const std::string& text, const std::string& source) {
  DuplicateKeyCheck check;
  try {
    return Json::parse(
        text, [&check](int depth, Json::parse_event_t e, Json& parsed) { return check(depth, e, parsed); },
        /*allow_exceptions=*/true, /*ignore_comments=*/false);
  } catch (const Json::out_of_range& e) {
    // A number beyond a double's range (1e400): named by its key.
    throw InputError(source + ": " + scene_detail::number_overflow_message(check.path(), e.what()));
  } catch (const Json::parse_error& e) {
    // nlohmann reports the byte count read; the offending character is the last one read.
    const auto [line, col] = line_column(text, e.byte > 0 ? e.byte - 1 : 0);
    std::string what = e.what();
    const std::size_t colon = what.find(": ", what.find("parse error"));
    if (colon != std::string::npos) what = what.substr(colon + 2);
    throw InputError(source + ":" + std::to_string(line) + ":" + std::to_string(col) +
                     ": JSON syntax error: " + what);
  }
}

Scene parse_scene(const std::string& text, const std::string& source, const std::string& base_dir) {
  return parse_scene(parse_json(text, source), base_dir);
}

std::string read_text_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot read the scene file " + path);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

Scene load_scene(const std::string& path) {
  return parse_scene(read_text_file(path), path, std::filesystem::path(path).parent_path().string());
}

}  // namespace fsi

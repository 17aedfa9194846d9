// Scene files inside fsi/: the table of keys (scene_schema.cpp), the reader (scene_read.cpp),
// the writer (scene_write.cpp) and --set (scene_override.cpp) share what is declared here.
//
// Each key is declared once, as a Key<T> of the table of the object it appears in (T: the
// struct of the resolved Scene the object is read into). The key carries its documentation and
// validation (type, unit, default, ranges, choices) and its binding to T (get for to_json; set,
// for keys the table reads alone, with a value already validated).
#pragma once

#include <array>
#include <functional>
#include <initializer_list>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "fsi/scene.hpp"

namespace fsi::scene_detail {

enum class Type { Number, Integer, Boolean, String, Vector, Quaternion, Bool3, Object, Array };
const char* type_name(Type t);

// --- choices: one table per enum, name <-> value ---

struct Choice {
  Json name;          // what the file says: "tank", or 1 (approach)
  int value;          // the enum's value
  std::string label;  // after the name in errors and docs: 1 (projection)
  std::string about;  // after the name in the docs only
};

class Choices {
 public:
  explicit Choices(std::vector<Choice> entries) : entries_(std::move(entries)) {}
  const std::vector<Choice>& entries() const { return entries_; }
  // The entry of that name; a name of another JSON type (2.0 for 2, 1 for "1") is none.
  const Choice* find(const Json& name) const;
  const Json& name(int value) const;
  // "\"a\", \"b\" or \"c\"", with labels (and abouts) in parentheses.
  std::string list(bool with_about = false) const;

 private:
  std::vector<Choice> entries_;
};

template <class E>
class EnumTable : public Choices {
 public:
  using Choices::Choices;
  using Choices::name;
  const Json& name(E e) const { return Choices::name(static_cast<int>(e)); }
};

// A local name for what is not an enum of the library: a fluid block's shape.
enum class BlockShape { Box, Mesh };

const EnumTable<sph::KernelType>& kernels();
const EnumTable<int>& integrators();
const EnumTable<sph::DensityDiffusion>& density_diffusions();
const EnumTable<sph::NoSlip>& no_slips();
const EnumTable<sph::OutflowPolicy>& outflow_policies();
const EnumTable<sph::BceApproach>& approaches();
const EnumTable<BlockShape>& block_shapes();
const EnumTable<WallType>& wall_types();
const EnumTable<int>& signed_axes();  // "+x", "-x", ... "-z": 2 axis + (side < 0)
const EnumTable<rigid::ShapeKind>& body_shapes();
const EnumTable<rigid::Motion>& motions();
const EnumTable<rigid::KinematicMotion::Kind>& kinematic_types();
const EnumTable<rigid::JointKind>& joint_types();
const EnumTable<ProbeType>& probe_types();
const EnumTable<bool>& encodings();  // false: raw, true: base64

inline int signed_axis_value(int axis, int side) { return 2 * axis + (side < 0); }

// --- values: C++ <-> JSON (the JSON already validated against the key) ---

inline Json to_value(double x) { return x; }
inline Json to_value(int x) { return x; }
inline Json to_value(bool x) { return x; }
inline Json to_value(const std::string& x) { return x; }
inline Json to_value(const Vec3& v) { return Json::array({v.x(), v.y(), v.z()}); }
inline Json to_value(const rigid::Quat& q) { return Json::array({q.w(), q.x(), q.y(), q.z()}); }
inline Json to_value(const std::array<bool, 3>& b) { return Json::array({b[0], b[1], b[2]}); }
inline Json to_value(const std::optional<double>& x) { return x ? Json(*x) : Json(nullptr); }

inline void from_value(const Json& j, double& x) { x = j.get<double>(); }
inline void from_value(const Json& j, int& x) { x = static_cast<int>(j.get<double>()); }
inline void from_value(const Json& j, bool& x) { x = j.get<bool>(); }
inline void from_value(const Json& j, std::string& x) { x = j.get<std::string>(); }
inline void from_value(const Json& j, Vec3& v) { v = Vec3(j[0].get<double>(), j[1].get<double>(), j[2].get<double>()); }
inline void from_value(const Json& j, rigid::Quat& q) {
  q = rigid::Quat(j[0].get<double>(), j[1].get<double>(), j[2].get<double>(), j[3].get<double>());
}
inline void from_value(const Json& j, std::array<bool, 3>& b) { b = {j[0].get<bool>(), j[1].get<bool>(), j[2].get<bool>()}; }
inline void from_value(const Json& j, std::optional<double>& x) {
  x = j.is_null() ? std::nullopt : std::optional<double>(j.get<double>());
}

// What a getter returns for a key that is not written for this object (a dynamic body's
// `kinematic`).
inline Json omitted() { return Json(Json::value_t::discarded); }

// --- keys ---

enum class Presence {
  Default,   // absent: default_value
  Required,  // absent: an error ("got nothing")
  Optional,  // absent: not given (default_note says what that means)
};

// What is known of a key without the type of its object.
struct KeySpec {
  std::string name;
  Type type = Type::Number;
  std::string unit = "-";
  std::string meaning;
  Presence presence = Presence::Default;
  Json default_value;        // Presence::Default
  std::string default_note;  // the others: "required", "auto", "none", ...
  std::string object;        // object / array keys: the child's table
  std::string only;          // "a|b": the selector's values it applies to; empty: all
  std::vector<KeyRange> ranges;
  const Choices* choices = nullptr;
  std::string name_prefix;   // `name` keys: absent in entry i, the name is prefix + i
  bool generic = false;      // read by the table alone (Key<T>::set)

  bool applies_to(const std::string& variant) const;
  // The range for objects of that variant ("" if not known: unconditional ranges only).
  const KeyRange* range_for(const std::string& variant) const;
};

struct ObjectSpec {
  std::string name, selector, about;
  std::string variant_what;  // "a wall of type": errors for keys of another variant
  const Choices* variants = nullptr;  // the selector's
  std::vector<const KeySpec*> keys;
  const KeySpec* find(const std::string& key) const;
};

// Ranges, with helpers that read as the docs do: gt(0), ge(0).le(1).
struct Bound : KeyRange {
  Bound le(double x) const { Bound b = *this; b.max = x; b.max_open = false; return b; }
  Bound lt(double x) const { Bound b = *this; b.max = x; b.max_open = true; return b; }
  Bound on_every_axis() const { Bound b = *this; b.every_axis = true; return b; }
};
inline Bound gt(double x) { Bound b; b.min = x; b.min_open = true; return b; }
inline Bound ge(double x) { Bound b; b.min = x; return b; }

template <class T>
struct Key : KeySpec {
  std::function<Json(const T&)> get;        // for to_json; omitted(): not written
  std::function<void(T&, const Json&)> set;  // generic keys; a choice key gets its value

  // Bound to a field: `ref` is a member pointer, or a generic lambda giving the field of a T.
  template <class Ref>
  Key& field(Ref ref) {
    const auto at = accessor(ref);
    get = [at](const T& o) { return to_value(at(o)); };
    set = [at](T& o, const Json& v) { from_value(v, at(o)); };
    generic = true;
    return *this;
  }
  // Bound to an enum field through its table.
  template <class Ref, class E>
  Key& field(Ref ref, const EnumTable<E>& table) {
    const auto at = accessor(ref);
    choices = &table;
    get = [at, &table](const T& o) { return table.name(at(o)); };
    set = [at](T& o, const Json& v) { at(o) = static_cast<E>(v.get<int>()); };
    generic = true;
    return *this;
  }
  // A choice that is not one enum field (a signed axis is two fields; a block's shape is whether
  // it has a mesh): g gives the value to write, s (if any) sets it.
  Key& choice(const Choices& table, std::function<int(const T&)> g, std::function<void(T&, int)> s) {
    choices = &table;
    get = [g, &table](const T& o) { return table.name(g(o)); };
    if (s) {
      set = [s](T& o, const Json& v) { s(o, v.get<int>()); };
      generic = true;
    }
    return *this;
  }
  // Written by `g`; read by code of the object's own (or set by `s`, which makes it generic).
  Key& writes(std::function<Json(const T&)> g, std::function<void(T&, const Json&)> s = {}) {
    get = std::move(g);
    if (s) {
      set = std::move(s);
      generic = true;
    }
    return *this;
  }
  Key& range(const KeyRange& r) {
    ranges.push_back(r);
    return *this;
  }
  template <class E>
  Key& range(KeyRange r, std::initializer_list<E> variants) {
    r.only = variant_names(variants);
    ranges.push_back(r);
    return *this;
  }
  template <class E>
  Key& only_to(std::initializer_list<E> variants) {
    only = variant_names(variants);
    return *this;
  }
  Key& required(std::string note = "required") {
    presence = Presence::Required;
    default_note = std::move(note);
    return *this;
  }
  Key& optional(std::string note) {
    presence = Presence::Optional;
    default_note = std::move(note);
    return *this;
  }
  Key& child(std::string table) {
    object = std::move(table);
    return *this;
  }
  // The name key of array entries: "block0, block1, ..." when not given.
  template <class Ref>
  Key& indexed_name(const std::string& prefix, Ref ref) {
    name_prefix = prefix;
    presence = Presence::Optional;
    default_note = prefix + "0, " + prefix + "1, ...";
    return field(ref);
  }

  const Choices* selector_choices = nullptr;  // the table's, for only_to() and range()

 private:
  template <class Ref>
  static auto accessor(Ref ref) {
    if constexpr (std::is_member_object_pointer_v<Ref>)
      return [ref](auto& o) -> auto& { return o.*ref; };
    else
      return ref;
  }
  template <class E>
  std::string variant_names(std::initializer_list<E> values) const {
    if (!selector_choices) throw std::logic_error("scene table: " + name + ": variants without a selector");
    std::string s;
    for (E e : values) {
      if (!s.empty()) s += '|';
      s += selector_choices->name(static_cast<int>(e)).template get<std::string>();
    }
    return s;
  }
};

// The keys of one object, read into (and written from) a T.
template <class T>
class Table {
 public:
  using Fill = std::function<void(Table&)>;
  Table(std::string name, std::string about, const Fill& fill) : Table(std::move(name), std::move(about)) {
    fill(*this);
    finish();
  }
  // An object whose `selector` key chooses among variants ("type" of a wall).
  Table(std::string name, std::string about, std::string selector, const Choices& variants,
        std::string variant_what, const Fill& fill)
      : Table(std::move(name), std::move(about)) {
    spec_.selector = std::move(selector);
    spec_.variants = &variants;
    spec_.variant_what = std::move(variant_what);
    fill(*this);
    finish();
  }
  Table(const Table&) = delete;  // spec_ points into keys_
  Table& operator=(const Table&) = delete;

  Key<T>& key(std::string name, Type type, std::string unit, std::string meaning) {
    Key<T>& k = keys_.emplace_back();
    k.name = std::move(name);
    k.type = type;
    k.unit = std::move(unit);
    k.meaning = std::move(meaning);
    k.selector_choices = spec_.variants;
    return k;
  }
  const ObjectSpec& spec() const { return spec_; }
  const std::vector<Key<T>>& keys() const { return keys_; }
  const Key<T>* selector() const { return selector_; }

 private:
  Table(std::string name, std::string about) {
    spec_.name = std::move(name);
    spec_.about = std::move(about);
  }
  // Fills in defaults from a default-constructed T (what the writer writes for it), so that the
  // scene and the C++ API cannot disagree, and checks the table.
  void finish() {
    const T defaults{};
    for (Key<T>& k : keys_) {
      if (k.presence == Presence::Default && k.default_value.is_null()) {
        if (k.type == Type::Object) k.default_value = Json::object();
        else if (k.type == Type::Array) k.default_value = Json::array();
        else if (k.get) k.default_value = k.get(defaults);
        if (k.default_value.is_null() || k.default_value.is_discarded())
          throw std::logic_error("scene table " + spec_.name + ": " + k.name + " has no default");
      }
      if (!k.get) throw std::logic_error("scene table " + spec_.name + ": " + k.name + " is not written");
      for (const Key<T>& other : keys_)
        if (&other != &k && other.name == k.name)
          throw std::logic_error("scene table " + spec_.name + ": " + k.name + " given twice");
      if (k.name == spec_.selector) selector_ = &k;
    }
    for (const Key<T>& k : keys_) spec_.keys.push_back(&k);
  }

  ObjectSpec spec_;
  std::vector<Key<T>> keys_;
  const Key<T>* selector_ = nullptr;
};

// The tables, in the order of the docs.
const Table<Scene>& scene_table();
const Table<sph::FluidParams>& fluid_table();
const Table<sph::SolverSettings>& solver_table();
const Table<sph::Domain>& domain_table();
const Table<FluidBlockDef>& block_table();
const Table<WallDef>& wall_table();
const Table<BodySpec>& body_table();
const Table<rigid::KinematicMotion>& kinematic_table();
const Table<JointSpec>& joint_table();
const Table<ProbeDef>& probe_table();
const Table<OutputSpec>& output_table();
const std::vector<const ObjectSpec*>& object_specs();
const ObjectSpec& object_spec(const std::string& name);

// --- writing ---

template <class T>
Json write_object(const Table<T>& t, const T& o) {
  const std::string variant = t.selector() ? t.selector()->get(o).template get<std::string>() : "";
  Json j = Json::object();
  for (const Key<T>& k : t.keys()) {
    if (!k.applies_to(variant)) continue;
    Json v = k.get(o);
    if (!v.is_discarded()) j[k.name] = std::move(v);
  }
  return j;
}

template <class T>
Json write_array(const Table<T>& t, const std::vector<T>& items) {
  Json a = Json::array();
  for (const T& o : items) a.push_back(write_object(t, o));
  return a;
}

// --- errors ---

std::string show(const Json* v);
// "path must be expected, got value"
[[noreturn]] void fail(const std::string& path, const std::string& expected, const Json* got);
// "path.key is not a known key (did you mean ...?); expected one of: ..."
[[noreturn]] void unknown_key(const std::string& path, const std::string& key, const ObjectSpec& spec);
std::string or_list(const std::string& alternatives);  // "a|b|c" -> "a, b or c"
std::string child_path(const std::string& path, const std::string& key);
std::string item_path(const std::string& key, std::size_t i);
// A number beyond a double's range at path (nlohmann's out_of_range.406 message in `what`):
// "path must be a number of magnitude below 1.8e308 (a double), got 1e400".
std::string number_overflow_message(const std::string& path, const std::string& what);
// Checks a value of key k (null: not given) at path against its type, choices and the range for
// the object's variant; the messages of docs/SCENES.md, "Errors".
void check_value(const KeySpec& k, const Json* v, const std::string& path, const std::string& variant);

}  // namespace fsi::scene_detail

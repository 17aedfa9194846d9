// Shared by the binding's translation units: vector and quaternion conversions, enum names, and
// DefClass, which binds a definition struct with keyword construction and a field-listing repr.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <string>
#include <utility>
#include <vector>

#include "fsi/errors.hpp"
#include "fsi/world.hpp"

namespace sphfsi_py {

namespace py = pybind11;
using fsi::Vec3;
using rigid::Quat;

// The binding hands particle arrays to NumPy as (N, 3) views with a 24-byte row stride.
static_assert(sizeof(Vec3) == 3 * sizeof(double), "Eigen::Vector3d must be three packed doubles");

// Vectors read as read-only arrays: they are copies, and a read-only copy makes
// `body.position[2] = 1.0` fail loudly instead of changing nothing.
py::array_t<double> read_only(py::array_t<double> a);
py::array_t<double> vec_out(const Vec3& v);
py::array_t<double> quat_out(const Quat& q);  // (w, x, y, z)
// Any sequence of 3 numbers; the error names `what`.
Vec3 vec_in(py::handle h, const std::string& what);
// (w, x, y, z), as scene files and Eigen's constructor order them.
Quat quat_in(py::handle h, const std::string& what);
std::array<bool, 3> bool3_in(py::handle h, const std::string& what);

// C++ enums as the strings scene files use for them.
template <class E>
struct EnumNames {
  const char* type;  // "BodyDef.shape" in errors
  std::vector<std::pair<E, const char*>> names;
  bool numbers = false;  // also the enum's own numbers (approach: 1 and 2, as in scene files)

  std::string name(E e) const {
    for (const auto& [v, n] : names)
      if (v == e) return n;
    return "?";
  }
  E value(py::handle h, const std::string& what) const {
    std::string choices;
    for (const auto& [v, n] : names) {
      choices += choices.empty() ? "" : ", ";
      choices += n;
    }
    if (py::isinstance<py::str>(h)) {
      const std::string s = h.cast<std::string>();
      for (const auto& [v, n] : names)
        if (s == n) return v;
    } else if (numbers && py::isinstance<py::int_>(h) && !py::isinstance<py::bool_>(h)) {
      for (const auto& [v, n] : names)
        if (h.cast<long>() == static_cast<long>(v)) return v;
    }
    throw fsi::InputError(what + " must be one of " + choices + ", got " + py::repr(h).cast<std::string>());
  }
};

// Fields set in `__init__(**kwargs)`: unknown names are an InputError with the closest known one.
void set_fields(py::handle self, const std::vector<std::string>& fields, const char* type,
                const py::dict& kwargs);
std::string fields_repr(py::handle self, const std::vector<std::string>& fields, const char* type);

// A definition struct bound with its fields as properties, `T(**kwargs)` and a repr listing them.
template <class T>
class DefClass {
 public:
  DefClass(py::module_& m, const char* name, const char* doc)
      : cls_(m, name, doc), name_(name) {}

  // Numbers, bools, strings, optionals, and nested definitions (returned by reference, so
  // `wd.solver.dx = 0.01` sets the world definition's own field).
  template <class C, class M>
  DefClass& field(const char* name, M C::*member, const char* doc) {
    cls_.def_property(
        name, [member](const T& t) -> const M& { return t.*member; },
        [member](T& t, const M& v) { t.*member = v; }, py::return_value_policy::reference_internal,
        doc);
    fields_.emplace_back(name);
    return *this;
  }
  template <class C>
  DefClass& vec(const char* name, Vec3 C::*member, const char* doc) {
    return converted(name, member, &vec_out, &vec_in, doc);
  }
  template <class C>
  DefClass& quat(const char* name, Quat C::*member, const char* doc) {
    return converted(name, member, &quat_out, &quat_in, doc);
  }
  template <class C, class E>
  DefClass& enumeration(const char* name, E C::*member, const EnumNames<E>& names, const char* doc) {
    const std::string what = name_ + "." + name;
    cls_.def_property(
        name, [member, &names](const T& t) { return names.name(t.*member); },
        [member, &names, what](T& t, py::handle v) { t.*member = names.value(v, what); }, doc);
    fields_.emplace_back(name);
    return *this;
  }
  template <class Get, class Set>
  DefClass& property(const char* name, Get&& get, Set&& set, const char* doc) {
    cls_.def_property(name, std::forward<Get>(get), std::forward<Set>(set), doc);
    fields_.emplace_back(name);
    return *this;
  }

  // Adds the constructor and the repr; call after the last field.
  py::class_<T>& done() {
    const auto fields = fields_;
    const std::string name = name_;
    // The keywords go through the same properties as attribute assignment, so both check alike.
    cls_.def(py::init([fields, name](py::kwargs kw) {
      py::object t = py::cast(T{});
      set_fields(t, fields, name.c_str(), kw);
      return t.cast<T>();
    }));
    cls_.def("__repr__", [fields, name](py::handle self) { return fields_repr(self, fields, name.c_str()); });
    cls_.def("__copy__", [](const T& t) { return T(t); });
    cls_.def("__deepcopy__", [](const T& t, py::dict) { return T(t); });
    cls_.attr("_fields") = py::cast(fields);
    return cls_;
  }
  py::class_<T>& cls() { return cls_; }

 private:
  // A field read through `out` (to a read-only array) and set through `in`, which names the
  // field in its errors.
  template <class C, class V>
  DefClass& converted(const char* name, V C::*member, py::array_t<double> (*out)(const V&),
                      V (*in)(py::handle, const std::string&), const char* doc) {
    const std::string what = name_ + "." + name;
    cls_.def_property(
        name, [member, out](const T& t) { return out(t.*member); },
        [member, in, what](T& t, py::handle v) { t.*member = in(v, what); }, doc);
    fields_.emplace_back(name);
    return *this;
  }

  py::class_<T> cls_;
  std::string name_;
  std::vector<std::string> fields_;
};

// A copy of `def` (or a default T) with the keyword arguments set: `add_body(box, density=600)`.
template <class T>
T with_kwargs(const py::object& def, const py::kwargs& kw) {
  py::type t = py::type::of<T>();
  if (!def.is_none() && !py::isinstance<T>(def))
    throw fsi::InputError("expected a " + t.attr("__name__").cast<std::string>() + " (or its fields as keywords), got " +
                          py::repr(def).cast<std::string>());
  py::object copy = def.is_none() ? py::cast(T{}) : py::cast(T(def.cast<const T&>()));
  set_fields(copy, t.attr("_fields").cast<std::vector<std::string>>(),
             t.attr("__name__").cast<std::string>().c_str(), kw);
  return copy.cast<T>();
}

// The enum tables (defs.cpp) and the parts of the module (defs.cpp, world.cpp, scene.cpp).
extern const EnumNames<rigid::ShapeKind> kShapes;
void bind_defs(py::module_& m);
void bind_world(py::module_& m);
void bind_scene(py::module_& m);

}  // namespace sphfsi_py

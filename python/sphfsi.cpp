// The Python module sphfsi: fsi::World, its definitions and scene files (docs/PYTHON.md).
#include <cmath>
#include <sstream>

#include "common.hpp"
#include "fsi/output.hpp"
#include "sph/particles.hpp"

namespace sphfsi_py {

py::array_t<double> read_only(py::array_t<double> a) {
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

py::array_t<double> vec_out(const Vec3& v) {
  py::array_t<double> a(3);
  auto r = a.mutable_unchecked<1>();
  for (int i = 0; i < 3; ++i) r(i) = v[i];
  return read_only(a);
}

py::array_t<double> quat_out(const Quat& q) {
  py::array_t<double> a(4);
  auto r = a.mutable_unchecked<1>();
  r(0) = q.w();
  r(1) = q.x();
  r(2) = q.y();
  r(3) = q.z();
  return read_only(a);
}

namespace {

std::vector<double> numbers_in(py::handle h, std::size_t n, const std::string& what, const char* expected) {
  const auto fail = [&] {
    throw fsi::InputError(what + " must be " + expected + ", got " + py::repr(h).cast<std::string>());
  };
  if (py::isinstance<py::str>(h) || (!py::isinstance<py::sequence>(h) && !py::isinstance<py::array>(h))) fail();
  py::array_t<double, py::array::c_style | py::array::forcecast> a;
  try {
    a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(h);
  } catch (const py::error_already_set&) {
    fail();
  }
  if (!a || a.ndim() != 1 || static_cast<std::size_t>(a.size()) != n) fail();
  return std::vector<double>(a.data(), a.data() + n);
}

}  // namespace

Vec3 vec_in(py::handle h, const std::string& what) {
  const auto v = numbers_in(h, 3, what, "3 numbers (x, y, z)");
  return Vec3(v[0], v[1], v[2]);
}

Quat quat_in(py::handle h, const std::string& what) {
  const auto v = numbers_in(h, 4, what, "a quaternion (w, x, y, z)");
  return Quat(v[0], v[1], v[2], v[3]);
}

std::array<bool, 3> bool3_in(py::handle h, const std::string& what) {
  if (py::isinstance<py::sequence>(h) && !py::isinstance<py::str>(h) && py::len(h) == 3) {
    std::array<bool, 3> b{};
    bool ok = true;
    for (int i = 0; i < 3; ++i) {
      py::object x = h[py::int_(i)];
      // bool and NumPy's bool_ only: 0 and 1 would hide a vector given by mistake.
      if (py::isinstance<py::bool_>(x) || py::str(py::type::of(x).attr("__name__")).cast<std::string>() == "bool_")
        b[i] = py::bool_(x);
      else
        ok = false;
    }
    if (ok) return b;
  }
  throw fsi::InputError(what + " must be 3 booleans, got " + py::repr(h).cast<std::string>());
}

void set_fields(py::handle self, const std::vector<std::string>& fields, const char* type,
                const py::dict& kwargs) {
  for (const auto& [k, v] : kwargs) {
    const std::string key = py::str(k);
    if (std::find(fields.begin(), fields.end(), key) == fields.end()) {
      std::string m = std::string(type) + " has no field '" + key + "'";
      py::list close = py::module_::import("difflib").attr("get_close_matches")(key, py::cast(fields), 1);
      if (!close.empty()) m += " (did you mean '" + close[0].cast<std::string>() + "'?)";
      throw fsi::InputError(m);
    }
    py::setattr(self, k, v);
  }
}

std::string fields_repr(py::handle self, const std::vector<std::string>& fields, const char* type) {
  std::ostringstream os;
  os << type << "(";
  for (std::size_t i = 0; i < fields.size(); ++i) {
    py::object v = self.attr(fields[i].c_str());
    // Arrays as lists, so that the repr reads as the keywords that would make the object.
    if (py::isinstance<py::array>(v)) v = v.attr("tolist")();
    os << (i ? ", " : "") << fields[i] << "=" << py::repr(v).cast<std::string>();
  }
  os << ")";
  return os.str();
}

}  // namespace sphfsi_py

using namespace sphfsi_py;

namespace {
// The exception classes, for the translator (a plain function: pybind11 takes no closures).
PyObject *g_error, *g_input, *g_state, *g_io;
}  // namespace

PYBIND11_MODULE(sphfsi, m) {
  m.doc() =
      "SPH fluid coupled to Bullet rigid bodies: fsi::World and scene files from Python "
      "(docs/PYTHON.md). SI units throughout.";
  m.attr("__version__") = fsi::engine_version();

  // One hierarchy, as in C++ (fsi/errors.hpp), each also a subclass of the builtin that a
  // Python caller would catch for that kind of failure.
  PyObject* error = g_error = PyErr_NewExceptionWithDoc(
      "sphfsi.Error", "Anything the engine raises (fsi::Error).", PyExc_Exception, nullptr);
  const auto sub = [&](const char* name, PyObject* builtin, const char* doc) {
    py::tuple bases = py::make_tuple(py::handle(error), py::handle(builtin));
    return PyErr_NewExceptionWithDoc(name, doc, bases.ptr(), nullptr);
  };
  PyObject* input = g_input = sub("sphfsi.InputError", PyExc_ValueError,
                        "Bad input: a definition, a scene, an id of another world, a call at the wrong time.");
  PyObject* state = g_state = sub("sphfsi.StateError", PyExc_RuntimeError,
                        "The simulation's state went bad while running (NaN, runaway particles, a collapsing step).");
  PyObject* io = g_io = sub("sphfsi.IoError", PyExc_OSError, "A file could not be read or written.");
  m.attr("Error") = py::handle(error);
  m.attr("InputError") = py::handle(input);
  m.attr("StateError") = py::handle(state);
  m.attr("IoError") = py::handle(io);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const fsi::InputError& e) {
      PyErr_SetString(g_input, e.what());
    } catch (const fsi::StateError& e) {
      PyErr_SetString(g_state, e.what());
    } catch (const fsi::IoError& e) {
      PyErr_SetString(g_io, e.what());
    } catch (const fsi::Error& e) {
      PyErr_SetString(g_error, e.what());
    }
  });

  m.attr("KIND_FLUID") = static_cast<int>(sph::Kind::Fluid);
  m.attr("KIND_WALL") = static_cast<int>(sph::Kind::Wall);
  m.attr("KIND_BODY") = static_cast<int>(sph::Kind::Body);

  bind_defs(m);
  bind_world(m);
  bind_scene(m);
}

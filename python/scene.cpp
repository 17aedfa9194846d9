// Scene files (docs/SCENES.md): load_scene, scene_from_dict, parse_scene, build_world.
#include "common.hpp"
#include "fsi/scene.hpp"

namespace sphfsi_py {

namespace {

// A Python value as scene JSON. Dicts keep their order (ordered_json), so errors and
// to_dict() list keys as the caller wrote them. NumPy arrays and scalars are taken as lists
// and numbers, so a scene can be built from computed values.
fsi::Json to_json(py::handle v, const std::string& path) {
  if (v.is_none()) return nullptr;
  if (py::isinstance<py::bool_>(v)) return v.cast<bool>();
  if (py::isinstance<py::int_>(v)) return v.cast<long long>();
  if (py::isinstance<py::float_>(v)) return v.cast<double>();
  if (py::isinstance<py::str>(v)) return v.cast<std::string>();
  if (py::isinstance<py::dict>(v)) {
    fsi::Json j = fsi::Json::object();
    for (const auto& [k, x] : v.cast<py::dict>()) {
      if (!py::isinstance<py::str>(k))
        throw fsi::InputError((path.empty() ? "the scene" : path) + " has a key that is not a string: " +
                              py::repr(k).cast<std::string>());
      const std::string key = k.cast<std::string>();
      j[key] = to_json(x, path.empty() ? key : path + "." + key);
    }
    return j;
  }
  if (py::isinstance<py::array>(v) || py::hasattr(v, "dtype")) return to_json(v.attr("tolist")(), path);
  if (py::isinstance<py::list>(v) || py::isinstance<py::tuple>(v)) {
    fsi::Json j = fsi::Json::array();
    std::size_t i = 0;
    for (py::handle x : v) j.push_back(to_json(x, path + "[" + std::to_string(i++) + "]"));
    return j;
  }
  throw fsi::InputError((path.empty() ? "the scene" : path) + " must be a number, string, bool, list or dict, got " +
                        py::repr(v).cast<std::string>());
}

py::object to_python(const fsi::Json& j) {
  return py::module_::import("json").attr("loads")(j.dump());
}

}  // namespace

void bind_scene(py::module_& m) {
  using fsi::Scene;
  py::class_<Scene>(m, "Scene",
                    "A scene with every default resolved (fsi::Scene); build_world(scene) makes its World. "
                    "to_dict() gives every key.")
      .def_readwrite("description", &Scene::description)
      .def_readwrite("fluid", &Scene::fluid, "FluidParams (by reference)")
      .def_readwrite("solver", &Scene::solver, "SolverSettings (by reference)")
      .def_property(
          "gravity", [](const Scene& s) { return vec_out(s.gravity); },
          [](Scene& s, py::handle v) { s.gravity = vec_in(v, "Scene.gravity"); }, "m/s^2")
      .def_readwrite("end_time", &Scene::end_time, "s")
      .def_property(
          "threads", [](const Scene& s) { return s.threads; },
          // The reader copies threads into solver.threads, which is what the World uses.
          [](Scene& s, int n) { s.threads = s.solver.threads = n; }, "OpenMP threads; 0: OpenMP's default")
      .def_property_readonly("body_names", [](const Scene& s) {
        std::vector<std::string> v;
        for (const fsi::BodySpec& b : s.bodies) v.push_back(b.desc.name);
        return v;
      })
      .def("to_dict", [](const Scene& s) { return to_python(fsi::to_json(s)); },
           "every key, as scene_from_dict() reads it back")
      .def("to_json", [](const Scene& s, int indent) { return fsi::to_json(s).dump(indent); }, py::arg("indent") = 2);

  m.def("load_scene", &fsi::load_scene, py::arg("path"),
        "Reads a scene file; mesh paths are relative to its directory.");
  m.def(
      "scene_from_dict",
      [](const py::dict& d, const std::string& base_dir) { return fsi::parse_scene(to_json(d, ""), base_dir); },
      py::arg("scene"), py::arg("base_dir") = "",
      "A scene from a dict of the scene file's keys (lists, tuples and NumPy arrays for vectors); mesh paths "
      "relative to base_dir. A key that is not a scene key is an InputError naming it.");
  m.def(
      "parse_scene",
      [](const std::string& text, const std::string& source, const std::string& base_dir) {
        return fsi::parse_scene(text, source, base_dir);
      },
      py::arg("text"), py::arg("source") = "scene", py::arg("base_dir") = "",
      "A scene from JSON text; `source` names it in syntax errors.");
  m.def("build_world", [](const fsi::Scene& s) { return fsi::build_world(s); }, py::arg("scene"), py::call_guard<py::gil_scoped_release>(),
        "The World a scene describes, initialised; its names find the ids (world.find_body(name)).");
}

}  // namespace sphfsi_py

// fsi::World: building, running (with the GIL released), state, and the particle arrays as
// NumPy views and copies; KinematicMotion.callback, which runs Python from inside a step.
#include <cmath>

#include "common.hpp"
#include "sph/particles.hpp"

namespace sphfsi_py {

namespace {

// A Python callable kept by a KinematicMotion. Motions are copied and destroyed inside the
// engine, where the GIL may not be held: the copies share one reference, and the last one
// takes the GIL to drop it.
struct PyFunction {
  std::shared_ptr<py::object> f;
  explicit PyFunction(py::object fn)
      : f(new py::object(std::move(fn)), [](py::object* o) {
          if (Py_IsInitialized()) {
            py::gil_scoped_acquire gil;
            delete o;
          } else {
            o->release();  // at exit, after the interpreter and its objects are gone
            delete o;
          }
        }) {}
};

rigid::BodyState state_from_python(py::handle r, double t) {
  const std::string at = "KinematicMotion.callback(" + py::repr(py::float_(t)).cast<std::string>() + ")";
  rigid::BodyState s;
  if (py::isinstance<fsi::BodyState>(r)) {
    const auto& b = r.cast<const fsi::BodyState&>();
    s = {b.position, b.orientation, b.velocity, b.angular_velocity};
  } else if (py::isinstance<py::sequence>(r) && !py::isinstance<py::str>(r) && py::len(r) == 4) {
    s.position = vec_in(r[py::int_(0)], at + " position");
    s.orientation = quat_in(r[py::int_(1)], at + " orientation");
    s.velocity = vec_in(r[py::int_(2)], at + " velocity");
    s.angular_velocity = vec_in(r[py::int_(3)], at + " angular_velocity");
  } else {
    throw fsi::InputError(at + " must return a BodyState or (position, orientation (w, x, y, z), velocity, "
                          "angular_velocity), got " + py::repr(r).cast<std::string>());
  }
  // Bullet would take a scaled quaternion as a rotation and shear the body: only round-off
  // is forgiven.
  if (!(std::abs(s.orientation.norm() - 1.0) < 1e-6))
    throw fsi::InputError(at + " orientation must be a unit quaternion (w, x, y, z), got norm " +
                          std::to_string(s.orientation.norm()));
  s.orientation.normalize();
  return s;
}

rigid::KinematicMotion callback_motion(py::object f) {
  if (!PyCallable_Check(f.ptr()))
    throw fsi::InputError("KinematicMotion.callback needs a callable f(t), got " + py::repr(f).cast<std::string>());
  PyFunction fn(std::move(f));
  return rigid::KinematicMotion::callback([fn](double t) {
    // step() released the GIL. A Python exception leaves as py::error_already_set, through
    // the engine (which catches only its own errors), and is raised again out of step().
    py::gil_scoped_acquire gil;
    py::object r = (*fn.f)(t);
    return state_from_python(r, t);
  });
}

template <class IdT>
IdT id_arg(const fsi::World& w, py::handle h, const char* kind, IdT (fsi::World::*find)(const std::string&) const) {
  if (py::isinstance<IdT>(h)) return h.cast<IdT>();
  if (py::isinstance<py::str>(h)) {
    const std::string name = h.cast<std::string>();
    const IdT id = (w.*find)(name);
    if (!id.valid()) throw fsi::InputError(std::string("there is no ") + kind + " named '" + name + "'");
    return id;
  }
  throw fsi::InputError(std::string("a ") + kind + " must be given by its id or name, got " + py::repr(h).cast<std::string>());
}
fsi::BodyId body_arg(const fsi::World& w, py::handle h) { return id_arg<fsi::BodyId>(w, h, "body", &fsi::World::find_body); }
fsi::WallId wall_arg(const fsi::World& w, py::handle h) { return id_arg<fsi::WallId>(w, h, "wall", &fsi::World::find_wall); }
fsi::ProbeId probe_arg(const fsi::World& w, py::handle h) { return id_arg<fsi::ProbeId>(w, h, "probe", &fsi::World::find_probe); }

template <class IdT>
std::vector<IdT> all_ids(const fsi::World& w, int (fsi::World::*count)() const, IdT (fsi::World::*at)(int) const) {
  std::vector<IdT> v;
  for (int i = 0; i < (w.*count)(); ++i) v.push_back((w.*at)(i));
  return v;
}

template <class IdT>
py::object id_or_none(IdT id) {
  return id.valid() ? py::cast(id) : py::none();
}

// The particle arrays as they are in the solver: views into its vectors.
struct Particles {
  py::array position, velocity, pressure, density, mass, kind, group, id;
  std::size_t size = 0;
};

template <class T>
py::array view(const py::object& owner, const T* data, std::size_t n, std::size_t columns) {
  std::vector<py::ssize_t> shape{static_cast<py::ssize_t>(n)}, strides{static_cast<py::ssize_t>(columns * sizeof(T))};
  if (columns > 1) {
    shape.push_back(static_cast<py::ssize_t>(columns));
    strides.push_back(sizeof(T));
  }
  py::array a(py::dtype::of<T>(), shape, strides, data, owner);
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

Particles particles(const py::object& self) {
  const fsi::ParticleView v = self.cast<const fsi::World&>().particles();
  Particles p;
  p.size = v.size;
  p.position = view(self, reinterpret_cast<const double*>(v.position), v.size, 3);
  p.velocity = view(self, reinterpret_cast<const double*>(v.velocity), v.size, 3);
  p.pressure = view(self, v.pressure, v.size, 1);
  p.density = view(self, v.density, v.size, 1);
  p.mass = view(self, v.mass, v.size, 1);
  static_assert(sizeof(sph::Kind) == sizeof(std::uint8_t));
  p.kind = view(self, reinterpret_cast<const std::uint8_t*>(v.kind), v.size, 1);
  p.group = view(self, v.group, v.size, 1);
  p.id = view(self, v.id, v.size, 1);
  return p;
}

// The fluid particles' entries of one of the particle arrays, in the solver's order: a fresh
// array (a Vec3 array as Out = double, three columns).
template <class Out, class In>
py::array_t<Out> fluid_copy(const fsi::World& w, const In* fsi::ParticleView::*field) {
  constexpr std::size_t columns = sizeof(In) / sizeof(Out);
  const fsi::ParticleView v = w.particles();
  std::vector<py::ssize_t> shape{static_cast<py::ssize_t>(w.fluid_count())};
  if (columns > 1) shape.push_back(columns);
  py::array_t<Out> a(shape);
  const Out* in = reinterpret_cast<const Out*>(v.*field);
  Out* out = a.mutable_data();
  std::size_t k = 0;
  for (std::size_t i = 0; i < v.size; ++i) {
    if (v.kind[i] != sph::Kind::Fluid) continue;
    if (k == w.fluid_count()) throw fsi::StateError("fluid_count() is below the fluid particles in the arrays");
    std::copy(in + columns * i, in + columns * (i + 1), out + columns * k++);
  }
  return a;
}

}  // namespace

void bind_world(py::module_& m) {
  // KinematicMotion is bound in defs.cpp; its callback lives here, beside what runs it.
  auto km = py::reinterpret_borrow<py::class_<rigid::KinematicMotion>>(py::type::of<rigid::KinematicMotion>());
  km.def_static("callback", &callback_motion, py::arg("f"),
      "Any motion: f(t) returns the centre of mass's (position, orientation (w, x, y, z), velocity, "
      "angular_velocity) or a BodyState at t, the time since the motion was set (s). It is called "
      "from inside step(); an exception it raises comes out of step().");

  py::class_<Particles>(m, "Particles",
                        "Read-only NumPy views of all particles (fluid and markers) in the solver's current "
                        "order. They share the World's memory and are valid only until the next step(), "
                        "advance_to() or add_*(): the solver reorders and resizes its arrays. Copy what you "
                        "keep (np.array(p.position)).")
      .def_readonly("position", &Particles::position, "(N, 3) float64, m")
      .def_readonly("velocity", &Particles::velocity, "(N, 3) float64, m/s (markers: their wall's or body's)")
      .def_readonly("pressure", &Particles::pressure, "(N,) float64, Pa")
      .def_readonly("density", &Particles::density, "(N,) float64, kg/m^3")
      .def_readonly("mass", &Particles::mass, "(N,) float64, kg")
      .def_readonly("kind", &Particles::kind, "(N,) uint8: KIND_FLUID, KIND_WALL, KIND_BODY")
      .def_readonly("group", &Particles::group, "(N,) int16: a marker's group, -1 for fluid")
      .def_readonly("id", &Particles::id, "(N,) uint32: stable across reordering")
      .def("__len__", [](const Particles& p) { return p.size; });

  using fsi::World;
  py::class_<World>(m, "World", "An SPH fluid, Bullet rigid bodies and their coupling (fsi::World).")
      .def(py::init<const fsi::WorldDef&>(), py::arg("definition"))
      .def(
          "add_fluid",
          [](World& w, const py::object& d, const py::kwargs& kw) { return w.add_fluid(with_kwargs<fsi::FluidBlockDef>(d, kw)); },
          py::arg("block") = py::none(), "A FluidBlockDef (or its fields as keywords); returns the particles added.")
      .def(
          "add_wall",
          [](World& w, const py::object& d, const py::kwargs& kw) { return w.add_wall(with_kwargs<fsi::WallDef>(d, kw)); },
          py::arg("wall") = py::none(), "A WallDef (or its fields as keywords); returns its WallId.")
      .def(
          "add_body",
          [](World& w, const py::object& d, const py::object& mesh, const py::kwargs& kw) {
            fsi::BodyDef b = with_kwargs<fsi::BodyDef>(d, kw);
            if (!mesh.is_none()) {
              fsi::MeshDef md = mesh.cast<fsi::MeshDef>();
              if (b.shape != rigid::ShapeKind::Mesh && b.shape != rigid::ShapeKind::ConvexHull)
                throw fsi::InputError("add_body: a mesh is for shape 'mesh' or 'convex_hull', got '" + kShapes.name(b.shape) + "'");
              fsi::load_mesh(md, b.shape == rigid::ShapeKind::ConvexHull);
              b.mesh = md.body.mesh;
              rigid::place_file_frame(b, md.X_WM(), md.body.X_MB);
            }
            return w.add_body(b);
          },
          py::arg("body") = py::none(), py::arg("mesh") = py::none(),
          "A BodyDef (or its fields as keywords); returns its BodyId. Mesh and convex-hull bodies take "
          "mesh=MeshDef(...), whose pose places the file's frame (it sets the body's position and orientation).")
      .def(
          "add_joint",
          [](World& w, const py::object& d, const py::kwargs& kw) { return w.add_joint(with_kwargs<fsi::JointDef>(d, kw)); },
          py::arg("joint") = py::none(), "A JointDef (or its fields as keywords); returns its JointId.")
      .def(
          "add_probe",
          [](World& w, const py::object& d, const py::kwargs& kw) { return w.add_probe(with_kwargs<fsi::ProbeDef>(d, kw)); },
          py::arg("probe") = py::none(), "A ProbeDef (or its fields as keywords); returns its ProbeId.")
      .def(
          "set_motion",
          [](World& w, py::handle b, const py::object& motion) {
            const rigid::KinematicMotion prescribed = py::isinstance<rigid::KinematicMotion>(motion)
                                                  ? motion.cast<rigid::KinematicMotion>()
                                                  : callback_motion(motion);
            w.set_motion(body_arg(w, b), prescribed);
          },
          py::arg("body"), py::arg("motion"),
          "A kinematic body's prescribed motion from now on: a KinematicMotion, or a callable f(t) "
          "(KinematicMotion.callback) with t the time since this call.")
      .def("initialize", &World::initialize, py::call_guard<py::gil_scoped_release>(),
           "Validates the world and computes the first forces (step() does it if not done).")
      .def("step", &World::step, py::call_guard<py::gil_scoped_release>(), "One coupled step; returns its dt, s.")
      .def("advance_to", &World::advance_to, py::arg("t"), py::call_guard<py::gil_scoped_release>(),
           "Steps until time >= t (the last step shortened), s.")
      .def_property_readonly("time", &World::time, "s")
      .def_property_readonly("steps", &World::steps)
      .def_property_readonly("threads", [](const World& w) { return w.fluid_system().threads(); }, "OpenMP threads the fluid uses")
      .def(
          "body_state", [](const World& w, py::handle b) { return w.body_state(body_arg(w, b)); }, py::arg("body"),
          "BodyState at the fluid's time (by id or name)")
      .def(
          "fluid_force", [](const World& w, py::handle b) { return vec_out(w.fluid_force(body_arg(w, b))); },
          py::arg("body"), "on the body, world frame, N")
      .def(
          "fluid_torque", [](const World& w, py::handle b) { return vec_out(w.fluid_torque(body_arg(w, b))); },
          py::arg("body"), "about its centre of mass, N m")
      .def(
          "wall_force", [](const World& w, py::handle x) { return vec_out(w.wall_force(wall_arg(w, x))); },
          py::arg("wall"), "fluid force on a wall with track_force, N")
      .def(
          "wall_torque", [](const World& w, py::handle x) { return vec_out(w.wall_torque(wall_arg(w, x))); },
          py::arg("wall"), "about the wall group's origin, N m")
      .def(
          "read_probe",
          [](const World& w, py::handle p) {
            py::dict d;
            for (const fsi::ProbeReading& r : w.read_probe(probe_arg(w, p))) d[py::str(r.quantity)] = r.value;
            return d;
          },
          py::arg("probe"),
          "{quantity: value}: pressure (Pa), vx, vy, vz (m/s), elevation (m), front (m); NaN where no fluid")
      .def("particles", [](const py::object& self) { return particles(self); },
           "Read-only views of all particles (Particles); invalid after the next step.")
      .def("fluid_positions", [](const World& w) { return fluid_copy<double>(w, &fsi::ParticleView::position); },
           "(n_fluid, 3) copy, m")
      .def("fluid_velocities", [](const World& w) { return fluid_copy<double>(w, &fsi::ParticleView::velocity); },
           "(n_fluid, 3) copy, m/s")
      .def("fluid_pressures", [](const World& w) { return fluid_copy<double>(w, &fsi::ParticleView::pressure); },
           "(n_fluid,) copy, Pa")
      .def("fluid_densities", [](const World& w) { return fluid_copy<double>(w, &fsi::ParticleView::density); },
           "(n_fluid,) copy, kg/m^3")
      .def("fluid_ids", [](const World& w) { return fluid_copy<sph::ParticleId>(w, &fsi::ParticleView::id); },
           "(n_fluid,) uint32 copy: the particles' stable ids, in the order of the other fluid_*() copies")
      .def_property_readonly("fluid_count", &World::fluid_count)
      .def_property_readonly("marker_count", py::overload_cast<>(&World::marker_count, py::const_))
      .def(
          "body_marker_count", [](const World& w, py::handle b) { return w.marker_count(body_arg(w, b)); },
          py::arg("body"))
      .def_property_readonly("fluid_removed_by_bodies", &World::fluid_removed_by_bodies)
      .def_property_readonly("fluid_removed_by_outflow", &World::fluid_removed_by_outflow)
      .def(
          "fluid_in_solids",
          [](const World& w) {
            const fsi::SolidEntries e = w.fluid_in_solids();
            py::dict d;
            d["checked"] = e.checked;
            d["entered"] = e.entered;
            d["through"] = e.through;
            d["deepest"] = e.deepest;
            d["deepest_in"] = e.deepest_in;
            d["deepest_at"] = vec_out(e.deepest_at);
            return d;
          },
          "fluid centres inside walls and coupled bodies now: entered (deeper than dx/2), through "
          "(beyond a wall's marker layers), the deepest beyond a surface (m), its solid's name and position")
      .def(
          "solid_depth",
          [](const World& w, py::handle x) {
            std::string in;
            const double depth = w.solid_depth(vec_in(x, "solid_depth x"), &in);
            return py::make_tuple(depth, depth > 0.0 ? py::object(py::str(in)) : py::object(py::none()));
          },
          py::arg("x"), "(depth, name): how deep x lies inside the walls and coupled bodies, m (<= 0 outside)")
      .def_property_readonly("coupling_seconds", &World::coupling_seconds, "wall time in the coupling, s")
      .def_property_readonly("bodies", [](const World& w) { return all_ids(w, &World::body_count, &World::body); }, "in the order added")
      .def_property_readonly("walls", [](const World& w) { return all_ids(w, &World::wall_count, &World::wall); }, "in the order added")
      .def_property_readonly("probes", [](const World& w) { return all_ids(w, &World::probe_count, &World::probe); }, "in the order added")
      .def_property_readonly("joints", [](const World& w) { return all_ids(w, &World::joint_count, &World::joint); }, "in the order added")
      .def("find_body", [](const World& w, const std::string& n) { return id_or_none(w.find_body(n)); }, py::arg("name"),
           "BodyId, or None")
      .def("find_wall", [](const World& w, const std::string& n) { return id_or_none(w.find_wall(n)); }, py::arg("name"))
      .def("find_probe", [](const World& w, const std::string& n) { return id_or_none(w.find_probe(n)); }, py::arg("name"))
      .def("find_joint", [](const World& w, const std::string& n) { return id_or_none(w.find_joint(n)); }, py::arg("name"))
      .def("name", py::overload_cast<fsi::BodyId>(&World::name, py::const_), py::arg("id"))
      .def("name", py::overload_cast<fsi::WallId>(&World::name, py::const_), py::arg("id"))
      .def("name", py::overload_cast<fsi::ProbeId>(&World::name, py::const_), py::arg("id"))
      .def("name", py::overload_cast<fsi::JointId>(&World::name, py::const_), py::arg("id"))
      .def("coupled", [](const World& w, py::handle b) { return w.coupled(body_arg(w, b)); }, py::arg("body"))
      .def_property_readonly("definition", [](const World& w) { return fsi::WorldDef(w.def()); }, "a copy of its WorldDef")
      .def("__repr__", [](const World& w) {
        return "World(time=" + py::repr(py::float_(w.time())).cast<std::string>() + ", steps=" + std::to_string(w.steps()) +
               ", fluid_count=" + std::to_string(w.fluid_count()) + ", marker_count=" + std::to_string(w.marker_count()) +
               ", bodies=" + std::to_string(w.body_count()) + ")";
      });
}

}  // namespace sphfsi_py

// The definitions (WorldDef and its parts, FluidBlockDef, WallDef, BodyDef, JointDef, ProbeDef,
// MeshDef), the ids and BodyState. Enums are the strings scene files use (docs/SCENES.md).
#include "common.hpp"

namespace sphfsi_py {

const EnumNames<rigid::ShapeKind> kShapes{
    "shape",
    {{rigid::ShapeKind::Box, "box"}, {rigid::ShapeKind::Sphere, "sphere"},
     {rigid::ShapeKind::Cylinder, "cylinder"}, {rigid::ShapeKind::Capsule, "capsule"},
     {rigid::ShapeKind::ConvexHull, "convex_hull"}, {rigid::ShapeKind::Mesh, "mesh"}}};

namespace {

const EnumNames<rigid::Motion> kMotions{
    "motion",
    {{rigid::Motion::Dynamic, "dynamic"}, {rigid::Motion::Static, "static"}, {rigid::Motion::Kinematic, "kinematic"}}};
const EnumNames<sph::BceApproach> kApproaches{
    "approach", {{sph::BceApproach::Adami, "adami"}, {sph::BceApproach::Projection, "projection"}}, true};
const EnumNames<fsi::WallType> kWallTypes{
    "type", {{fsi::WallType::Tank, "tank"}, {fsi::WallType::Plane, "plane"}, {fsi::WallType::SolidBox, "solid_box"}}};
const EnumNames<fsi::ProbeType> kProbeTypes{
    "type", {{fsi::ProbeType::Point, "point"}, {fsi::ProbeType::Elevation, "elevation"}, {fsi::ProbeType::Front, "front"}}};
const EnumNames<rigid::JointKind> kJointKinds{
    "kind",
    {{rigid::JointKind::Fixed, "fixed"}, {rigid::JointKind::Hinge, "hinge"},
     {rigid::JointKind::Slider, "slider"}, {rigid::JointKind::PointToPoint, "point"}}};
const EnumNames<sph::KernelType> kKernels{
    "kernel", {{sph::KernelType::CubicSpline, "cubic_spline"}, {sph::KernelType::WendlandC2, "wendland_c2"}}};
const EnumNames<sph::DensityDiffusion> kDiffusions{
    "density_diffusion",
    {{sph::DensityDiffusion::Auto, "auto"}, {sph::DensityDiffusion::None, "none"}, {sph::DensityDiffusion::Molteni, "molteni"},
     {sph::DensityDiffusion::Fourtakas, "fourtakas"}}};
const EnumNames<sph::NoSlip> kNoSlips{"no_slip", {{sph::NoSlip::Mirror, "mirror"}, {sph::NoSlip::Linear, "linear"}}};
const EnumNames<sph::OutflowPolicy> kOutflows{
    "out_of_domain", {{sph::OutflowPolicy::Remove, "remove"}, {sph::OutflowPolicy::Stop, "stop"}}};

const char* motion_kind(const rigid::KinematicMotion& k) {
  static const char* kinds[] = {"hold", "linear", "sinusoidal", "rotation", "callback"};
  return kinds[static_cast<int>(k.kind())];
}

template <class Tag>
void bind_id(py::module_& m, const char* name) {
  using Id = fsi::Id<Tag>;
  const std::string type = name;
  py::class_<Id>(m, name, "A handle to one thing of a World; the null id (Id()) is falsy.")
      .def(py::init<>())
      .def_readonly("index", &Id::index, "in the order added")
      .def_readonly("generation", &Id::generation, "the world's; 0: null")
      .def("__bool__", &Id::valid)
      .def("__eq__", [](const Id& a, const py::object& b) { return py::isinstance<Id>(b) && a == b.cast<Id>(); })
      .def("__hash__", [](const Id& a) { return py::hash(py::make_tuple(a.index, a.generation)); })
      .def("__repr__", [type](const Id& a) {
        return a.valid() ? type + "(" + std::to_string(a.index) + ")" : type + "()";
      });
}

}  // namespace

void bind_defs(py::module_& m) {
  bind_id<fsi::BodyTag>(m, "BodyId");
  bind_id<fsi::WallTag>(m, "WallId");
  bind_id<fsi::ProbeTag>(m, "ProbeId");
  bind_id<fsi::JointTag>(m, "JointId");

  using sph::FluidParams;
  DefClass<FluidParams>(m, "FluidParams", "The fluid: density, viscosity, equation of state (sph::FluidParams).")
      .field("rho0", &FluidParams::rho0, "reference density, kg/m^3")
      .field("nu", &FluidParams::nu, "kinematic viscosity, m^2/s")
      .field("gamma", &FluidParams::gamma, "Tait exponent")
      .field("c0", &FluidParams::c0, "speed of sound, m/s; 0: c_factor * v_max")
      .field("v_max", &FluidParams::v_max, "stated maximum flow speed, m/s (used when c0 == 0)")
      .field("c_factor", &FluidParams::c_factor, "c0 = c_factor * v_max when c0 == 0")
      .done();

  using sph::Domain;
  DefClass<Domain>(m, "Domain", "The box particles must stay in, m, with its periodic axes.")
      .vec("lo", &Domain::lo, "lower corner, m")
      .vec("hi", &Domain::hi, "upper corner, m")
      .property(
          "periodic", [](const Domain& d) { return py::make_tuple(d.periodic[0], d.periodic[1], d.periodic[2]); },
          [](Domain& d, py::handle v) { d.periodic = bool3_in(v, "Domain.periodic"); }, "per axis")
      .done();

  using sph::SolverSettings;
  DefClass<SolverSettings>(m, "SolverSettings", "Numerics (sph::SolverSettings); dx and domain are required.")
      .field("dx", &SolverSettings::dx, "initial particle spacing, m")
      .field("h_over_dx", &SolverSettings::h_over_dx, "smoothing length h = h_over_dx * dx")
      .enumeration("kernel", &SolverSettings::kernel, kKernels, "cubic_spline | wendland_c2")
      .field("domain", &SolverSettings::domain, "Domain: where particles may be")
      .vec("body_force", &SolverSettings::body_force, "must stay zero in a World (WorldDef.gravity and fluid_body_force)")
      .field("body_force_ramp", &SolverSettings::body_force_ramp, "gravity ramp time, s; 0: off")
      .field("epsilon", &SolverSettings::epsilon, "viscous-term regularisation")
      .field("artificial_viscosity", &SolverSettings::artificial_viscosity, "Monaghan alpha; 0: off")
      .field("xsph", &SolverSettings::xsph, "XSPH coefficient; 0: off")
      .field("shepard_every", &SolverSettings::shepard_every, "density re-initialisation every N steps; 0: off")
      .enumeration("density_diffusion", &SolverSettings::density_diffusion, kDiffusions, "auto | none | molteni | fourtakas")
      .field("diffusion_delta", &SolverSettings::diffusion_delta, "delta of the density diffusion term")
      .field("cfl", &SolverSettings::cfl, "acoustic limit dt <= cfl h / (c0 + |v|max)")
      .field("viscous_factor", &SolverSettings::viscous_factor, "dt <= viscous_factor h^2 / nu")
      .field("force_factor", &SolverSettings::force_factor, "dt <= force_factor sqrt(h / |a|max)")
      .field("fixed_dt", &SolverSettings::fixed_dt, "> 0: this step instead of the adaptive one, s")
      .field("min_dt_ratio", &SolverSettings::min_dt_ratio, "a step below this fraction of the first is a collapse")
      .field("max_speed_ratio", &SolverSettings::max_speed_ratio, "a fluid speed above this multiple of c0 is a runaway")
      .field("marker_contact", &SolverSettings::marker_contact, "body markers feel other groups' markers")
      .enumeration("no_slip", &SolverSettings::no_slip, kNoSlips, "mirror | linear")
      .field("no_slip_beta_max", &SolverSettings::no_slip_beta_max, "no_slip linear: the largest d_m / d_f")
      .field("wall_tension", &SolverSettings::wall_tension, "walls feel the fluid's tension")
      .field("wall_backstop", &SolverSettings::wall_backstop, "fluid past a fixed wall's first marker layer goes no deeper")
      .enumeration("out_of_domain", &SolverSettings::out_of_domain, kOutflows, "remove | stop")
      .field("density_min", &SolverSettings::density_min, "density band's lower end, x rho0")
      .field("density_max", &SolverSettings::density_max, "density band's upper end, x rho0")
      .field("max_lost_fraction", &SolverSettings::max_lost_fraction, "a run that lost more fluid than this stops")
      .field("neighbor_skin", &SolverSettings::neighbor_skin, "neighbour-list skin, x support (None: sph::lattice_skin of h_over_dx)")
      .field("max_list_age", &SolverSettings::max_list_age, "neighbour lists rebuilt at least every N steps")
      .field("threads", &SolverSettings::threads, "OpenMP threads; 0: OpenMP's default (OMP_NUM_THREADS)")
      .done();

  using fsi::WorldDef;
  DefClass<WorldDef>(m, "WorldDef", "What a World is made from (fsi::WorldDef).")
      .field("fluid", &WorldDef::fluid, "FluidParams")
      .field("solver", &WorldDef::solver, "SolverSettings")
      .vec("gravity", &WorldDef::gravity, "fluid and bodies, m/s^2")
      .vec("fluid_body_force", &WorldDef::fluid_body_force, "extra acceleration of the fluid only, m/s^2")
      .done();

  using fsi::MeshDef;
  DefClass<MeshDef>(m, "MeshDef", "A closed .obj or .stl file placed by the pose of the file's frame.")
      .field("file", &MeshDef::file, "path")
      .field("scale", &MeshDef::scale, "file units to m")
      .vec("position", &MeshDef::position, "origin of the file's frame, world, m")
      .quat("orientation", &MeshDef::orientation, "of the file's frame, (w, x, y, z)")
      .done();

  using fsi::FluidBlockDef;
  DefClass<FluidBlockDef>(m, "FluidBlockDef", "A block of fluid: a box (lo, hi) or the inside of a mesh.")
      .field("name", &FluidBlockDef::name, "empty: block0, block1, ...")
      .vec("lo", &FluidBlockDef::lo, "m")
      .vec("hi", &FluidBlockDef::hi, "m")
      // A copy, not a reference: setting None would destroy what a reference pointed to.
      .property(
          "mesh", [](const FluidBlockDef& d) { return d.mesh; },
          [](FluidBlockDef& d, std::optional<MeshDef> mesh) { d.mesh = std::move(mesh); }, "MeshDef or None (a copy)")
      .vec("velocity", &FluidBlockDef::velocity, "initial velocity, m/s")
      .field("hydrostatic", &FluidBlockDef::hydrostatic, "start at the hydrostatic pressure below `surface`")
      .field("surface", &FluidBlockDef::surface, "free-surface height, m; None: the block's top")
      .done();

  using fsi::WallDef;
  DefClass<WallDef>(m, "WallDef", "A tank, plane wall or solid box: BCE markers and static Bullet boxes.")
      .field("name", &WallDef::name, "empty: wall0, wall1, ...")
      .enumeration("type", &WallDef::type, kWallTypes, "tank | plane | solid_box")
      .vec("lo", &WallDef::lo, "tank: the fluid region; solid box: the solid; plane: the extent, m")
      .vec("hi", &WallDef::hi, "m")
      .field("closed_top", &WallDef::closed_top, "tank")
      .field("axis", &WallDef::axis, "plane: normal axis 0, 1, 2")
      .field("side", &WallDef::side, "plane: +1 or -1, the fluid's side")
      .field("offset", &WallDef::offset, "plane: its coordinate along axis, m")
      .enumeration("approach", &WallDef::approach, kApproaches, "adami (Approach 2) | projection (Approach 1)")
      .field("layers", &WallDef::layers, "marker layers; 0: one kernel support")
      .vec("velocity", &WallDef::velocity, "sliding velocity, m/s (plane, solid box)")
      .field("track_force", &WallDef::track_force, "sum the fluid force on it each step")
      .field("collide", &WallDef::collide, "rigid bodies collide with it")
      .field("friction", &WallDef::friction, "of its Bullet boxes")
      .done();

  py::class_<rigid::KinematicMotion>(m, "KinematicMotion", "A kinematic body's prescribed motion.")
      .def(py::init<>())
      .def_static("hold", &rigid::KinematicMotion::hold, "stays at its pose, at rest")
      .def_static(
          "linear", [](py::handle v) { return rigid::KinematicMotion::linear(vec_in(v, "linear: velocity")); },
          py::arg("velocity"), "x = x0 + v t, m/s")
      .def_static(
          "sinusoidal",
          [](py::handle a, double f, double phase) {
            return rigid::KinematicMotion::sinusoidal(vec_in(a, "sinusoidal: amplitude"), f, phase);
          },
          py::arg("amplitude"), py::arg("frequency"), py::arg("phase") = 0.0,
          "x = x0 + A sin(2 pi f t + phase); m, Hz, rad")
      .def_static(
          "rotation",
          [](py::handle w, py::handle pivot) {
            return rigid::KinematicMotion::rotation(vec_in(w, "rotation: angular_velocity"), vec_in(pivot, "rotation: pivot"));
          },
          py::arg("angular_velocity"), py::arg("pivot"), "constant angular velocity (rad/s, world) about a world point")
      .def_property_readonly("kind", &motion_kind, "hold | linear | sinusoidal | rotation | callback")
      .def("__repr__", [](const rigid::KinematicMotion& k) {
        const auto v = [](const Vec3& x) { return py::repr(vec_out(x).attr("tolist")()).cast<std::string>(); };
        const std::string f = std::string("KinematicMotion.") + motion_kind(k);
        switch (k.kind()) {
          case rigid::KinematicMotion::Kind::Linear: return f + "(" + v(k.vector()) + ")";
          case rigid::KinematicMotion::Kind::Sinusoidal:
            return f + "(" + v(k.vector()) + ", " + std::to_string(k.frequency()) + ", " + std::to_string(k.phase()) + ")";
          case rigid::KinematicMotion::Kind::Rotation: return f + "(" + v(k.vector()) + ", " + v(k.pivot()) + ")";
          case rigid::KinematicMotion::Kind::Hold: return f + "()";
          default: return f + "(...)";
        }
      });
  // KinematicMotion.callback is in world.cpp, with the rest of what runs Python from a step.

  using fsi::BodyDef;
  DefClass<BodyDef>(m, "BodyDef", "A rigid body: shape, mass, pose, motion, and its coupling to the fluid.")
      .field("name", &BodyDef::name, "the name find_body() finds")
      .enumeration("shape", &BodyDef::shape, kShapes, "box | sphere | cylinder | capsule | convex_hull | mesh")
      .vec("half_extents", &BodyDef::half_extents, "box half sizes, m")
      .field("radius", &BodyDef::radius, "sphere, cylinder, capsule, m")
      .field("half_height", &BodyDef::half_height, "cylinder, capsule (of the cylinder part) half length along z, m")
      .enumeration("motion", &BodyDef::motion, kMotions, "dynamic | static | kinematic")
      .field("density", &BodyDef::density, "kg/m^3 (used when mass is 0)")
      .field("mass", &BodyDef::mass, "kg; 0: from density")
      .vec("inertia", &BodyDef::inertia, "principal moments, kg m^2; 0: the homogeneous shape's")
      .vec("position", &BodyDef::position, "centre of mass, world, m")
      .quat("orientation", &BodyDef::orientation, "(w, x, y, z)")
      .vec("velocity", &BodyDef::velocity, "m/s")
      .vec("angular_velocity", &BodyDef::angular_velocity, "rad/s")
      .field("friction", &BodyDef::friction, "")
      .field("restitution", &BodyDef::restitution, "")
      .field("margin", &BodyDef::margin, "collision margin, m; 0: automatic")
      .vec("linear_factor", &BodyDef::linear_factor, "per axis, 1: free, 0: locked")
      .vec("angular_factor", &BodyDef::angular_factor, "per axis, 1: free, 0: locked")
      .field("kinematic", &BodyDef::kinematic, "KinematicMotion of a kinematic body")
      .field("coupled", &BodyDef::coupled, "BCE markers on the body; False: Bullet only")
      .enumeration("approach", &BodyDef::approach, kApproaches, "adami | projection")
      .field("layers", &BodyDef::layers, "marker layers; 0: one kernel support")
      .field("remove_overlap", &BodyDef::remove_overlap, "fluid inside the body is removed (else an InputError)")
      .field("relax_fluid", &BodyDef::relax_fluid, "iterations of the fluid's relaxation against the body before the first step; 0: off")
      .done();

  using fsi::JointDef;
  DefClass<JointDef>(m, "JointDef", "A Bullet constraint between two bodies, or a body and the world.")
      .field("name", &JointDef::name, "")
      .enumeration("kind", &JointDef::kind, kJointKinds, "fixed | hinge | slider | point")
      .field("a", &JointDef::a, "BodyId")
      .field("b", &JointDef::b, "BodyId; null: the world")
      .vec("pivot", &JointDef::pivot, "world, m")
      .vec("axis", &JointDef::axis, "world; hinge axis, slider direction")
      .field("lower", &JointDef::lower, "limit, rad or m; None: free")
      .field("upper", &JointDef::upper, "limit, rad or m; None: free")
      .done();

  using fsi::ProbeDef;
  DefClass<ProbeDef>(m, "ProbeDef", "A probe: point (pressure, velocity), elevation or front.")
      .field("name", &ProbeDef::name, "")
      .enumeration("type", &ProbeDef::type, kProbeTypes, "point | elevation | front")
      .vec("position", &ProbeDef::position, "point: where; elevation: (x, y) of the vertical line, m")
      .field("axis", &ProbeDef::axis, "front: the axis the front advances along")
      .field("side", &ProbeDef::side, "front: +1 or -1")
      .vec("lo", &ProbeDef::lo, "front, elevation: region, m")
      .vec("hi", &ProbeDef::hi, "m")
      .done();

  using fsi::BodyState;
  DefClass<BodyState>(m, "BodyState", "A body's centre-of-mass state (also what a motion callback may return).")
      .vec("position", &BodyState::position, "m")
      .quat("orientation", &BodyState::orientation, "(w, x, y, z)")
      .vec("velocity", &BodyState::velocity, "m/s")
      .vec("angular_velocity", &BodyState::angular_velocity, "rad/s")
      .done();
}

}  // namespace sphfsi_py

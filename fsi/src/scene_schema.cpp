// The table of scene keys and the enum tables; the documentation generated from them.
#include <charconv>
#include <sstream>

#include "scene_internal.hpp"

namespace fsi {

namespace scene_detail {

const char* type_name(Type t) {
  switch (t) {
    case Type::Number: return "number";
    case Type::Integer: return "integer";
    case Type::Boolean: return "boolean";
    case Type::String: return "string";
    case Type::Vector: return "vec3";
    case Type::Quaternion: return "quat";
    case Type::Bool3: return "bool3";
    case Type::Object: return "object";
    case Type::Array: return "array";
  }
  return "?";
}

// --- the enum tables ---
//
// The solver's enums are named by sph::to_string, so that the solver's own messages and the
// scene files agree; the tables here list their values and what the docs say of each.

namespace {

// A name the scene gives to an enum value, and what the docs say of it.
template <class E>
Choice entry(const char* name, E value, const char* about = "") {
  return {name, static_cast<int>(value), "", about};
}

template <class E>
std::vector<Choice> named_by_sph(std::initializer_list<std::pair<E, const char*>> values) {
  std::vector<Choice> c;
  for (const auto& [e, about] : values) c.push_back({sph::to_string(e), static_cast<int>(e), "", about});
  return c;
}

}  // namespace

const EnumTable<sph::KernelType>& kernels() {
  static const EnumTable<sph::KernelType> t(
      named_by_sph<sph::KernelType>({{sph::KernelType::CubicSpline, ""}, {sph::KernelType::WendlandC2, ""}}));
  return t;
}
const EnumTable<int>& integrators() {
  static const EnumTable<int> t({entry("verlet", 0, "kick-drift-kick, the only one")});
  return t;
}
const EnumTable<sph::DensityDiffusion>& density_diffusions() {
  using D = sph::DensityDiffusion;
  static const EnumTable<D> t(named_by_sph<D>({{D::Auto, "fourtakas under a body force with no periodic component and no Shepard filter, else none"},
                                               {D::None, ""},
                                               {D::Molteni, "Molteni & Colagrossi 2009"},
                                               {D::Fourtakas, "Fourtakas et al. 2019, hydrostatic part subtracted"}}));
  return t;
}
const EnumTable<sph::NoSlip>& no_slips() {
  using N = sph::NoSlip;
  static const EnumTable<N> t(named_by_sph<N>(
      {{N::Mirror, "TR-2015-09 Eq. (9), 2 v_w - v~"},
       {N::Linear, "v~ continued along the wall normal to the marker's depth, v_w - beta (v~ - v_w), beta = depth / fluid's mean distance"}}));
  return t;
}
const EnumTable<sph::OutflowPolicy>& outflow_policies() {
  using O = sph::OutflowPolicy;
  static const EnumTable<O> t(named_by_sph<O>({{O::Remove, "taken out and counted in run.json"}, {O::Stop, "the run stops"}}));
  return t;
}
// Scene files number the approaches as TR-2015-09 does (sph::to_string's "approach1" is a label).
const EnumTable<sph::BceApproach>& approaches() {
  static const EnumTable<sph::BceApproach> t({{1, static_cast<int>(sph::BceApproach::Projection), "projection", ""},
                                              {2, static_cast<int>(sph::BceApproach::Adami), "Adami", ""}});
  return t;
}
const EnumTable<BlockShape>& block_shapes() {
  static const EnumTable<BlockShape> t({entry("box", BlockShape::Box),
                                        entry("mesh", BlockShape::Mesh)});
  return t;
}
const EnumTable<WallType>& wall_types() {
  static const EnumTable<WallType> t({entry("tank", WallType::Tank, "walls around the fluid region"),
                                      entry("plane", WallType::Plane, "one plane"),
                                      entry("solid_box", WallType::SolidBox, "a solid block; like a body, it takes out the fluid inside it")});
  return t;
}
const EnumTable<int>& signed_axes() {
  static const EnumTable<int> t([] {
    std::vector<Choice> c;
    for (int axis = 0; axis < 3; ++axis)
      for (int side : {1, -1})
        c.push_back({std::string(side > 0 ? "+" : "-") + "xyz"[axis], signed_axis_value(axis, side), "", ""});
    return c;
  }());
  return t;
}
const EnumTable<rigid::ShapeKind>& body_shapes() {
  using S = rigid::ShapeKind;
  static const EnumTable<S> t({entry("box", S::Box),
                               entry("sphere", S::Sphere),
                               entry("cylinder", S::Cylinder, "axis z"),
                               entry("capsule", S::Capsule, "axis z"),
                               entry("convex_hull", S::ConvexHull, "of a mesh's vertices"),
                               entry("mesh", S::Mesh, "a closed triangle mesh")});
  return t;
}
const EnumTable<rigid::Motion>& motions() {
  using M = rigid::Motion;
  static const EnumTable<M> t({entry("dynamic", M::Dynamic, "moved by its forces"),
                               entry("static", M::Static, "fixed"),
                               entry("kinematic", M::Kinematic, "prescribed: see kinematic")});
  return t;
}
const EnumTable<rigid::KinematicMotion::Kind>& kinematic_types() {
  using K = rigid::KinematicMotion::Kind;
  static const EnumTable<K> t({entry("hold", K::Hold, "stays at its initial pose"),
                               entry("linear", K::Linear),
                               entry("sinusoidal", K::Sinusoidal),
                               entry("rotation", K::Rotation)});
  return t;
}
const EnumTable<rigid::JointKind>& joint_types() {
  using J = rigid::JointKind;
  static const EnumTable<J> t({entry("fixed", J::Fixed, "no relative motion"),
                               entry("hinge", J::Hinge, "rotation about axis"),
                               entry("slider", J::Slider, "translation along axis"),
                               entry("point", J::PointToPoint, "a ball joint at pivot")});
  return t;
}
const EnumTable<ProbeType>& probe_types() {
  static const EnumTable<ProbeType> t(
      {entry("point", ProbeType::Point, "pressure, vx, vy, vz"),
       entry("elevation", ProbeType::Elevation, "free-surface height on a vertical line"),
       entry("front", ProbeType::Front, "the fluid's furthest extent along an axis")});
  return t;
}
const EnumTable<bool>& encodings() {
  static const EnumTable<bool> t({entry("raw", false, "appended binary"), entry("base64", true, "inline")});
  return t;
}

const Choice* Choices::find(const Json& name) const {
  for (const Choice& c : entries_) {
    const bool same_type = c.name.is_string() ? name.is_string() : name.is_number_integer();
    if (same_type && c.name == name) return &c;
  }
  return nullptr;
}

const Json& Choices::name(int value) const {
  for (const Choice& c : entries_)
    if (c.value == value) return c.name;
  throw std::logic_error("scene table: no name for the value " + std::to_string(value) + " of " + list());
}

std::string Choices::list(bool with_about) const {
  std::string out;
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    const Choice& c = entries_[i];
    out += (i == 0 ? "" : i + 1 == entries_.size() ? " or " : ", ") + c.name.dump();
    if (!c.label.empty()) out += " (" + c.label + ")";
    if (with_about && !c.about.empty()) out += " (" + c.about + ")";
  }
  return out;
}

bool KeySpec::applies_to(const std::string& variant) const {
  return only.empty() || ("|" + only + "|").find("|" + variant + "|") != std::string::npos;
}

const KeyRange* KeySpec::range_for(const std::string& variant) const {
  for (const KeyRange& r : ranges)
    if (r.only.empty() || (!variant.empty() && ("|" + r.only + "|").find("|" + variant + "|") != std::string::npos))
      return &r;
  return nullptr;
}

const KeySpec* ObjectSpec::find(const std::string& key) const {
  for (const KeySpec* k : keys)
    if (k->name == key) return k;
  return nullptr;
}

// --- the tables ---
//
// Library defaults (FluidParams, SolverSettings, BodyDesc, ...) are those of default-constructed
// structs (Table::finish), so the scene and the C++ API cannot disagree.

namespace {

using enum Type;

template <class M, class C>
auto in_desc(M C::*m) {
  return [m](auto& b) -> auto& { return b.desc.*m; };
}

const MeshDef& mesh_or_none(const std::optional<MeshDef>& m) {
  static const MeshDef none;
  return m ? *m : none;
}

// The mesh file keys of bodies and fluid blocks, for the variants `only` that have one.
template <class T, class E>
void mesh_file_keys(Table<T>& t, std::initializer_list<E> variants) {
  t.key("mesh", String, "-", "mesh file (.obj, .stl), relative to the scene file's directory")
      .required().only_to(variants)
      .writes([](const T& o) { return Json(o.mesh->file); });
  t.key("scale", Number, "-", "file units to m (0.001 for a file in mm)")
      .only_to(variants).range(gt(0))
      .writes([](const T& o) { return to_value(mesh_or_none(o.mesh).scale); });
}

}  // namespace

const Table<Scene>& scene_table() {
  static const Table<Scene> table("scene", "The top level of a scene file.", [](Table<Scene>& t) {
    t.key("description", String, "-", "free text, copied to run.json").field(&Scene::description);
    t.key("fluid", Object, "-", "physical constants of the fluid").child("fluid")
        .writes([](const Scene& s) { return write_object(fluid_table(), s.fluid); });
    t.key("solver", Object, "-", "numerical settings").child("solver")
        .writes([](const Scene& s) { return write_object(solver_table(), s.solver); });
    t.key("gravity", Vector, "m/s^2", "gravity, on the fluid and on the bodies").field(&Scene::gravity);
    t.key("body_force", Vector, "m/s^2",
          "extra volumetric acceleration of the fluid only (a pressure gradient driving a channel flow)")
        .field(&Scene::body_force);
    t.key("domain", Object, "-", "the region particles must stay in, and the periodic axes").child("domain")
        .writes([](const Scene& s) { return write_object(domain_table(), s.solver.domain); });
    t.key("fluid_blocks", Array, "-", "boxes (or closed meshes) filled with fluid").child("fluid_blocks[]")
        .writes([](const Scene& s) { return write_array(block_table(), s.fluid_blocks); });
    t.key("walls", Array, "-", "tanks, plane walls and solid boxes made of BCE markers").child("walls[]")
        .writes([](const Scene& s) { return write_array(wall_table(), s.walls); });
    t.key("bodies", Array, "-", "rigid bodies (Bullet), coupled to the fluid by BCE markers").child("bodies[]")
        .writes([](const Scene& s) { return write_array(body_table(), s.bodies); });
    t.key("joints", Array, "-", "Bullet joints between bodies or a body and the world").child("joints[]")
        .writes([](const Scene& s) { return write_array(joint_table(), s.joints); });
    t.key("probes", Array, "-", "measurements written to probes.csv at every frame").child("probes[]")
        .writes([](const Scene& s) { return write_array(probe_table(), s.probes); });
    t.key("output", Object, "-", "what is written, and how often").child("output")
        .writes([](const Scene& s) { return write_object(output_table(), s.output); });
    t.key("end_time", Number, "s", "simulated time to run to").field(&Scene::end_time).range(ge(0));
    t.key("threads", Integer, "-", "OpenMP threads; 0: OpenMP's default").field(&Scene::threads).range(ge(0));
  });
  return table;
}

const Table<sph::FluidParams>& fluid_table() {
  using F = sph::FluidParams;
  static const Table<F> table("fluid", "Physical constants of the fluid.", [](Table<F>& t) {
    t.key("density", Number, "kg/m^3", "reference density rho0").field(&F::rho0).range(gt(0));
    t.key("viscosity", Number, "m^2/s", "kinematic viscosity nu").field(&F::nu).range(gt(0));
    t.key("gamma", Number, "-", "Tait exponent of the equation of state").field(&F::gamma).range(gt(0));
    t.key("sound_speed", Number, "m/s", "speed of sound c0; 0: sound_speed_factor * max_velocity")
        .field(&F::c0).range(ge(0));
    t.key("max_velocity", Number, "m/s", "the flow's expected maximum speed (used when sound_speed is 0)")
        .field(&F::v_max).range(ge(0));
    t.key("sound_speed_factor", Number, "-", "c0 = sound_speed_factor * max_velocity").field(&F::c_factor).range(gt(0));
  });
  return table;
}

const Table<sph::SolverSettings>& solver_table() {
  using S = sph::SolverSettings;
  static const Table<S> table("solver", "Numerical settings.", [](Table<S>& t) {
    t.key("spacing", Number, "m", "initial particle spacing dx").required().field(&S::dx).range(gt(0));
    t.key("h_over_dx", Number, "-", "smoothing length h = h_over_dx * spacing").field(&S::h_over_dx).range(gt(0));
    t.key("kernel", String, "-", "the smoothing kernel").field(&S::kernel, kernels());
    t.key("integrator", String, "-", "time integrator")
        .choice(integrators(), [](const S&) { return 0; }, [](S&, int) {});
    t.key("epsilon", Number, "-", "viscous-term regularisation, TR-2015-09 Eq. (5)").field(&S::epsilon).range(ge(0));
    t.key("artificial_viscosity", Number, "-", "Monaghan alpha; 0: off").field(&S::artificial_viscosity).range(ge(0));
    t.key("xsph", Number, "-", "XSPH coefficient; 0: off").field(&S::xsph).range(ge(0).le(1));
    t.key("shepard_every", Integer, "steps", "density re-initialisation period; 0: off")
        .field(&S::shepard_every).range(ge(0));
    t.key("density_diffusion", String, "-", "density diffusion in the continuity equation")
        .field(&S::density_diffusion, density_diffusions());
    t.key("density_diffusion_delta", Number, "-", "the diffusion coefficient delta").field(&S::diffusion_delta).range(ge(0));
    t.key("no_slip", String, "-", "no-slip velocity of Approach 2 markers").field(&S::no_slip, no_slips());
    t.key("no_slip_beta_max", Number, "-", "no_slip \"linear\": the largest beta").field(&S::no_slip_beta_max).range(gt(0));
    t.key("wall_tension", Boolean, "-",
          "false: walls and bodies see the fluid's pressure as max(p, 0), so they push fluid off and never pull it in (needed with a free surface); "
          "true: they see p itself (a sealed box with no free surface, whose reference pressure is arbitrary)")
        .field(&S::wall_tension);
    t.key("wall_backstop", Boolean, "-",
          "true: fluid past the first marker layer of a tank, plane wall or solid box (fixed or sliding) or of a box, sphere, "
          "cylinder or capsule body loses the velocity relative to it that takes it deeper, and the solid takes that momentum "
          "(a backstop behind the walls' pressure)")
        .field(&S::wall_backstop);
    t.key("cfl", Number, "-", "acoustic limit dt <= cfl h / (c0 + v_max), v_max the largest fluid speed")
        .field(&S::cfl).range(gt(0).le(1));
    t.key("viscous_factor", Number, "-", "viscous limit dt <= viscous_factor h^2 / nu").field(&S::viscous_factor).range(gt(0));
    t.key("force_factor", Number, "-", "force limit dt <= force_factor sqrt(h / a_max), a_max the largest fluid acceleration")
        .field(&S::force_factor).range(gt(0));
    t.key("fixed_dt", Number, "s", "> 0: this step instead of the adaptive one").field(&S::fixed_dt).range(ge(0));
    t.key("min_dt_ratio", Number, "-", "a step below this fraction of the first one stops the run")
        .field(&S::min_dt_ratio).range(ge(0));
    t.key("max_speed_ratio", Number, "-", "a fluid speed above this multiple of c0 is a runaway (see out_of_domain)")
        .field(&S::max_speed_ratio).range(gt(0));
    t.key("out_of_domain", String, "-", "what becomes of a fluid particle that leaves the domain, runs away or leaves the density band")
        .field(&S::out_of_domain, outflow_policies());
    t.key("density_min", Number, "-", "lower end of the density band, x fluid.density").field(&S::density_min).range(ge(0).lt(1));
    t.key("density_max", Number, "-", "upper end of the density band, x fluid.density").field(&S::density_max).range(gt(1));
    t.key("max_lost_fraction", Number, "-", "the run stops once it has removed more than this fraction of its fluid")
        .field(&S::max_lost_fraction).range(ge(0).le(1));
    t.key("neighbor_skin", Number, "-", "neighbour-list skin, fraction of the support")
        .optional("auto: 0.07, or just inside the first lattice shell past the support (h = 1.5 dx: 0.053, 1.73 dx: 0.041)")
        .field(&S::neighbor_skin).range(ge(0));
    t.key("max_list_age", Integer, "steps", "neighbour lists are rebuilt at least this often").field(&S::max_list_age).range(ge(1));
    t.key("body_force_ramp", Number, "s",
          "the fluid's gravity and body force ramp up over this time (Adami et al. 2012); 0: off. Bodies feel full gravity.")
        .field(&S::body_force_ramp).range(ge(0));
  });
  return table;
}

const Table<sph::Domain>& domain_table() {
  using D = sph::Domain;
  static const Table<D> table("domain", "The region particles must stay in.", [](Table<D>& t) {
    t.key("lo", Vector, "m", "lower corner; auto: the scene's bounding box grown by margin (exact along periodic axes)")
        .optional("auto").writes([](const D& d) { return to_value(d.lo); });
    t.key("hi", Vector, "m", "upper corner; auto as for lo").optional("auto").writes([](const D& d) { return to_value(d.hi); });
    t.key("periodic", Bool3, "-", "periodic along x, y, z").field(&D::periodic);
    // Written as auto: the resolved lo and hi say where the domain is.
    t.key("margin", Number, "m",
          "growth of the automatic domain on non-periodic axes; auto: the larger of 4 kernel supports and 25% of the scene's largest extent")
        .optional("auto").range(ge(0)).writes([](const D&) { return Json(nullptr); });
  });
  return table;
}

const Table<FluidBlockDef>& block_table() {
  using B = FluidBlockDef;
  using enum BlockShape;
  static const Table<B> table(
      "fluid_blocks[]",
      "A box of fluid on the lattice lo + (i + 1/2) spacing, or the inside of a closed mesh (OBJ or STL) on the lattice (i + 1/2) spacing, "
      "every particle at least half a spacing from its surface.",
      "shape", block_shapes(), "a fluid block of shape", [](Table<B>& t) {
        // Read with the mesh it names (a mesh block loads its file).
        t.key("shape", String, "-", "what is filled")
            .choice(block_shapes(), [](const B& b) { return static_cast<int>(b.mesh ? Mesh : Box); }, {});
        t.key("name", String, "-", "name").indexed_name("block", &B::name);
        t.key("lo", Vector, "m", "lower corner").required().only_to({Box}).field(&B::lo);
        t.key("hi", Vector, "m", "upper corner").required().only_to({Box}).field(&B::hi);
        mesh_file_keys(t, {Mesh});
        t.key("position", Vector, "m", "where the file's origin goes, world").only_to({Mesh})
            .writes([](const B& b) { return to_value(mesh_or_none(b.mesh).position); });
        t.key("orientation", Quaternion, "-", "orientation of the file's axes, quaternion [w, x, y, z]").only_to({Mesh})
            .writes([](const B& b) { return to_value(mesh_or_none(b.mesh).orientation); });
        t.key("velocity", Vector, "m/s", "initial velocity").field(&B::velocity);
        t.key("hydrostatic", Boolean, "-", "start at the hydrostatic pressure under gravity + body_force (z component)")
            .field(&B::hydrostatic);
        t.key("surface", Number, "m",
              "free-surface height for the hydrostatic pressure (a mesh block's top: its highest particle + spacing / 2)")
            .optional("the block's top").field(&B::surface);
      });
  return table;
}

const Table<WallDef>& wall_table() {
  using W = WallDef;
  using enum WallType;
  static const Table<W> table(
      "walls[]", "A wall of BCE markers. Keys marked with a type apply to that type only.", "type", wall_types(),
      "a wall of type", [](Table<W>& t) {
        t.key("type", String, "-", "the kind of wall").required().field(&W::type, wall_types());
        t.key("name", String, "-", "name").indexed_name("wall", &W::name);
        // Read by the wall's own code: a plane's extent defaults to the domain's.
        t.key("lo", Vector, "m",
              "tank: lower corner of the fluid region; solid_box: of the solid; plane: lower corner of its extent (the normal component unused)")
            .required("required (plane: the domain's)").writes([](const W& w) { return to_value(w.lo); });
        t.key("hi", Vector, "m", "upper corner, as lo")
            .required("required (plane: the domain's)").writes([](const W& w) { return to_value(w.hi); });
        t.key("closed_top", Boolean, "-", "the tank has a lid").only_to({Tank}).field(&W::closed_top);
        t.key("normal", String, "-", "the side the fluid is on").only_to({Plane})
            .choice(signed_axes(), [](const W& w) { return signed_axis_value(w.axis, w.side); },
                    [](W& w, int c) { w.axis = c / 2, w.side = c % 2 == 0 ? 1 : -1; });
        t.key("offset", Number, "m", "coordinate of the plane along its normal axis").only_to({Plane}).field(&W::offset);
        t.key("approach", Integer, "-", "BCE approach").field(&W::approach, approaches());
        t.key("layers", Integer, "-", "marker layers; 0: one kernel support").field(&W::layers).range(ge(0));
        t.key("velocity", Vector, "m/s",
              "sliding velocity (a moving tank, plate or block: markers and Bullet boxes translate)")
            .field(&W::velocity);
        t.key("track_force", Boolean, "-", "sum the fluid force on the wall (run.json reports it)").field(&W::track_force);
        t.key("collide", Boolean, "-",
              "rigid bodies collide with the wall: Bullet boxes of the markers' thickness behind its surfaces (static, or kinematic for a moving wall)")
            .field(&W::collide);
        t.key("friction", Number, "-", "Bullet friction coefficient of those boxes").field(&W::friction).range(ge(0));
      });
  return table;
}

const Table<BodySpec>& body_table() {
  using B = BodySpec;
  using D = rigid::BodyDesc;
  using enum rigid::ShapeKind;
  static const Table<B> table(
      "bodies[]", "A rigid body. Keys marked with a shape apply to that shape only.", "shape", body_shapes(),
      "a body of shape", [](Table<B>& t) {
        t.key("name", String, "-", "name (joints refer to bodies by name)")
            .indexed_name("body", [](auto& b) -> auto& { return b.desc.name; });
        t.key("shape", String, "-", "the body's shape").required().field(in_desc(&D::shape), body_shapes());
        mesh_file_keys(t, {Mesh, ConvexHull});
        t.key("half_extents", Vector, "m", "half sizes").only_to({Box}).field(in_desc(&D::half_extents)).range(gt(0).on_every_axis());
        t.key("radius", Number, "m", "radius").only_to({Sphere, Cylinder, Capsule}).field(in_desc(&D::radius)).range(gt(0));
        t.key("half_height", Number, "m", "half length along z (capsule: of the cylinder part)")
            .only_to({Cylinder, Capsule}).field(in_desc(&D::half_height))
            .range(gt(0), {Cylinder}).range(ge(0), {Capsule});
        t.key("motion", String, "-", "how the body moves").field(in_desc(&D::motion), motions());
        t.key("kinematic", Object, "-", "prescribed motion of a kinematic body").child("kinematic")
            .optional("{\"type\": \"hold\"}").writes([](const B& b) {
              if (b.desc.motion != rigid::Motion::Kinematic) return omitted();
              if (b.desc.kinematic.kind() == rigid::KinematicMotion::Kind::Callback)
                throw InputError(b.desc.name + ": a callback motion cannot be written to a scene file");
              return write_object(kinematic_table(), b.desc.kinematic);
            });
        // Zero in BodyDesc: not given.
        t.key("density", Number, "kg/m^3", "density (a dynamic body gives density or mass)")
            .optional("none").range(gt(0))
            .writes([](const B& b) { return b.desc.density > 0.0 ? Json(b.desc.density) : Json(nullptr); },
                    [](B& b, const Json& v) { b.desc.density = v.get<double>(); });
        t.key("mass", Number, "kg", "mass (a dynamic body gives density or mass)")
            .optional("none").range(gt(0))
            .writes([](const B& b) { return b.desc.mass > 0.0 ? Json(b.desc.mass) : Json(nullptr); },
                    [](B& b, const Json& v) { b.desc.mass = v.get<double>(); });
        t.key("inertia", Vector, "kg m^2",
              "principal moments of inertia about the centre of mass, body axes; [0, 0, 0]: those of the homogeneous shape")
            .field(in_desc(&D::inertia));
        // A mesh body's pose is its file frame's, written back as given (the body's own is
        // derived from it by the reader).
        t.key("position", Vector, "m",
              "centre of mass, world; mesh and convex_hull: where the file's origin goes (the centre of mass follows from the mesh)")
            .writes([](const B& b) { return to_value(b.mesh ? b.mesh->position : b.desc.position); },
                    [](B& b, const Json& v) { from_value(v, b.desc.position); });
        t.key("orientation", Quaternion, "-", "quaternion [w, x, y, z] (normalised on use); mesh and convex_hull: of the file's axes")
            .writes([](const B& b) { return to_value(b.mesh ? b.mesh->orientation : b.desc.orientation); },
                    [](B& b, const Json& v) { from_value(v, b.desc.orientation); });
        t.key("velocity", Vector, "m/s", "initial velocity of the centre of mass").field(in_desc(&D::velocity));
        t.key("angular_velocity", Vector, "rad/s", "initial angular velocity, world").field(in_desc(&D::angular_velocity));
        t.key("friction", Number, "-", "Bullet friction coefficient").field(in_desc(&D::friction)).range(ge(0));
        t.key("restitution", Number, "-", "Bullet restitution").field(in_desc(&D::restitution)).range(ge(0));
        t.key("margin", Number, "m", "collision margin; 0: 1% of the smallest dimension, at most 4 mm")
            .field(in_desc(&D::margin)).range(ge(0));
        t.key("linear_factor", Vector, "-", "per-axis factor on the linear motion (0: locked)").field(in_desc(&D::linear_factor));
        t.key("angular_factor", Vector, "-", "per-axis factor on the rotation (0: locked)").field(in_desc(&D::angular_factor));
        t.key("coupled", Boolean, "-", "BCE markers couple the body to the fluid; false: Bullet only").field(in_desc(&BodyDef::coupled));
        t.key("approach", Integer, "-", "BCE approach").field(in_desc(&BodyDef::approach), approaches());
        t.key("layers", Integer, "-", "marker layers; 0: one kernel support").field(in_desc(&BodyDef::layers)).range(ge(0));
        t.key("remove_overlap", Boolean, "-", "remove fluid the body overlaps; false: overlap is an error")
            .field(in_desc(&BodyDef::remove_overlap));
        t.key("relax_fluid", Integer, "iterations", "relax the fluid within 4 spacings of the body's markers before the first step; 0: off")
            .field(in_desc(&BodyDef::relax_fluid)).range(ge(0));
      });
  return table;
}

// rigid::KinematicMotion is made by its factories: the reader builds it, the table writes it.
const Table<rigid::KinematicMotion>& kinematic_table() {
  using K = rigid::KinematicMotion;
  using enum rigid::KinematicMotion::Kind;
  static const Table<K> table(
      "kinematic", "The prescribed motion of a kinematic body, from its initial pose.", "type", kinematic_types(),
      "a kinematic motion of type", [](Table<K>& t) {
        t.key("type", String, "-", "the motion")
            .choice(kinematic_types(), [](const K& k) { return static_cast<int>(k.kind()); }, {});
        t.key("velocity", Vector, "m/s", "x = x0 + v t").only_to({Linear}).writes([](const K& k) { return to_value(k.vector()); });
        t.key("amplitude", Vector, "m", "x = x0 + A sin(2 pi f t + phase)").only_to({Sinusoidal})
            .writes([](const K& k) { return to_value(k.vector()); });
        t.key("frequency", Number, "Hz", "f").only_to({Sinusoidal}).required().range(gt(0))
            .writes([](const K& k) { return to_value(k.frequency()); });
        t.key("phase", Number, "rad", "phase").only_to({Sinusoidal}).writes([](const K& k) { return to_value(k.phase()); });
        t.key("angular_velocity", Vector, "rad/s", "constant rate about the pivot").only_to({Rotation})
            .writes([](const K& k) { return to_value(k.vector()); });
        t.key("pivot", Vector, "m", "world point the body turns about").only_to({Rotation}).optional("the body's position")
            .writes([](const K& k) { return to_value(k.pivot()); });
      });
  return table;
}

const Table<JointSpec>& joint_table() {
  using J = JointSpec;
  using enum rigid::JointKind;
  static const Table<J> table("joints[]", "A Bullet joint.", "type", joint_types(), "a joint of type", [](Table<J>& t) {
    t.key("type", String, "-", "the kind of joint").required().field(&J::type, joint_types());
    t.key("name", String, "-", "name").indexed_name("joint", &J::name);
    t.key("a", String, "-", "name of the first body").required().field(&J::a);
    // Empty in JointSpec: the world.
    t.key("b", String, "-", "name of the second body").optional("the world")
        .writes([](const J& j) { return j.b.empty() ? Json(nullptr) : Json(j.b); },
                [](J& j, const Json& v) { j.b = v.get<std::string>(); });
    t.key("pivot", Vector, "m", "joint point, world").field(&J::pivot);
    t.key("axis", Vector, "-", "hinge axis or slider direction, world").only_to({Hinge, Slider}).field(&J::axis);
    t.key("lower", Number, "rad or m", "lower limit (with upper)").only_to({Hinge, Slider}).optional("none").field(&J::lower);
    t.key("upper", Number, "rad or m", "upper limit (with lower)").only_to({Hinge, Slider}).optional("none").field(&J::upper);
  });
  return table;
}

const Table<ProbeDef>& probe_table() {
  using P = ProbeDef;
  using enum ProbeType;
  // The region's default, unbounded, is written as not given.
  const auto region = [](Vec3 P::*corner) {
    return [corner](const P& p) { return p.*corner == P{}.*corner ? Json(nullptr) : to_value(p.*corner); };
  };
  static const Table<P> table(
      "probes[]", "A measurement, one row per quantity per frame in probes.csv.", "type", probe_types(), "a probe of type",
      [&](Table<P>& t) {
        t.key("type", String, "-", "what it measures").required().field(&P::type, probe_types());
        t.key("name", String, "-", "name (the probe column of probes.csv)").indexed_name("probe", &P::name);
        t.key("position", Vector, "m", "point: where; elevation: x and y of the vertical line (z unused)")
            .required().only_to({Point, Elevation}).field(&P::position);
        t.key("axis", String, "-", "the direction the front advances").only_to({Front})
            .choice(signed_axes(), [](const P& p) { return signed_axis_value(p.axis, p.side); },
                    [](P& p, int c) { p.axis = c / 2, p.side = c % 2 == 0 ? 1 : -1; });
        t.key("lo", Vector, "m", "lower corner of the region searched").only_to({Elevation, Front}).optional("unbounded")
            .writes(region(&P::lo), [](P& p, const Json& v) { from_value(v, p.lo); });
        t.key("hi", Vector, "m", "upper corner of the region searched").only_to({Elevation, Front}).optional("unbounded")
            .writes(region(&P::hi), [](P& p, const Json& v) { from_value(v, p.hi); });
      });
  return table;
}

const Table<OutputSpec>& output_table() {
  using O = OutputSpec;
  static const Table<O> table("output", "Output files (in the directory, see docs/SCENES.md).", [](Table<O>& t) {
    t.key("directory", String, "-", "where files go (fsi-run --out overrides)").field(&O::directory);
    t.key("interval", Number, "s", "simulated time between frames").field(&O::interval).range(gt(0));
    t.key("fluid", Boolean, "-", "fluid particles: fluid.pvd + fluid_NNNNNN.vtu").field(&O::fluid);
    t.key("markers", Boolean, "-", "BCE markers: markers.pvd + markers_NNNNNN.vtu").field(&O::markers);
    t.key("surfaces", Boolean, "-", "body surfaces: bodies.pvd + bodies_NNNNNN.vtp").field(&O::surfaces);
    t.key("bodies_csv", Boolean, "-", "bodies.csv").field(&O::bodies_csv);
    t.key("probes_csv", Boolean, "-", "probes.csv").field(&O::probes_csv);
    t.key("encoding", String, "-", "VTK data").field(&O::base64, encodings());
    t.key("checkpoint_interval", Number, "s", "simulated time between checkpoints (checkpoint_NNNNNN.h5, the last two kept); 0: none")
        .field(&O::checkpoint_interval).range(ge(0));
  });
  return table;
}

const std::vector<const ObjectSpec*>& object_specs() {
  static const std::vector<const ObjectSpec*> all = {
      &scene_table().spec(), &fluid_table().spec(), &solver_table().spec(), &domain_table().spec(),
      &block_table().spec(), &wall_table().spec(),  &body_table().spec(),   &kinematic_table().spec(),
      &joint_table().spec(), &probe_table().spec(), &output_table().spec()};
  return all;
}

const ObjectSpec& object_spec(const std::string& name) {
  for (const ObjectSpec* o : object_specs())
    if (o->name == name) return *o;
  throw std::logic_error("scene schema: no object '" + name + "'");
}

}  // namespace scene_detail

// --- the documentation view ---

using namespace scene_detail;

namespace {

std::string number_text(double x) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

// What the docs show in the `allowed` column: the choices with what each means, or the ranges.
std::string allowed_text(const KeySpec& k) {
  if (k.choices) return k.choices->list(true);
  std::string out;
  for (const KeyRange& r : k.ranges) {
    if (!out.empty()) out += "; ";
    if (!r.only.empty()) out += or_list(r.only) + ": ";
    out += r.text();
  }
  return out;
}

KeyDoc doc_of(const KeySpec& k) {
  KeyDoc d{k.name, type_name(k.type), k.unit, k.default_value, k.default_note, k.meaning, k.object, k.only,
           k.ranges, {}, allowed_text(k), k.generic};
  if (k.choices)
    for (const Choice& c : k.choices->entries()) d.choices.push_back(c.name);
  return d;
}

}  // namespace

bool KeyRange::contains(double x) const {
  if (min && !(min_open ? x > *min : x >= *min)) return false;
  if (max && !(max_open ? x < *max : x <= *max)) return false;
  return true;
}

std::string KeyRange::text() const {
  std::string s;
  if (min && max)
    s = "in " + std::string(min_open ? "(" : "[") + number_text(*min) + ", " + number_text(*max) + (max_open ? ")" : "]");
  else if (min)
    s = (min_open ? "> " : ">= ") + number_text(*min);
  else if (max)
    s = (max_open ? "< " : "<= ") + number_text(*max);
  if (every_axis) s += " on every axis";
  return s;
}

const KeyDoc* ObjectDoc::find(const std::string& key) const {
  for (const KeyDoc& k : keys)
    if (k.key == key) return &k;
  return nullptr;
}

const std::vector<ObjectDoc>& scene_schema() {
  static const std::vector<ObjectDoc> schema = [] {
    std::vector<ObjectDoc> s;
    for (const ObjectSpec* o : object_specs()) {
      ObjectDoc d{o->name, o->selector, o->about, {}};
      for (const KeySpec* k : o->keys) d.keys.push_back(doc_of(*k));
      s.push_back(std::move(d));
    }
    return s;
  }();
  return schema;
}

const ObjectDoc& schema_object(const std::string& name) {
  for (const ObjectDoc& o : scene_schema())
    if (o.name == name) return o;
  throw std::logic_error("scene schema: no object '" + name + "'");
}

std::string schema_markdown() {
  std::ostringstream os;
  for (const ObjectDoc& o : scene_schema()) {
    os << "### `" << o.name << "`\n\n" << o.about << "\n\n";
    os << "| key | type | unit | default | allowed | meaning |\n| --- | --- | --- | --- | --- | --- |\n";
    for (const KeyDoc& k : o.keys) {
      std::string def = k.default_note;
      if (!k.default_value.is_null()) def = std::string("`").append(k.default_value.dump()).append("`");
      std::string meaning = k.meaning;
      if (!k.object.empty()) meaning += " (see `" + k.object + "`)";
      if (!k.only.empty()) meaning = "*" + o.selector + " " + or_list(k.only) + ":* " + meaning;
      os << "| `" << k.key << "` | " << k.type << " | " << k.unit << " | " << def << " | " << k.allowed << " | "
         << meaning << " |\n";
    }
    os << "\n";
  }
  return os.str();
}

}  // namespace fsi

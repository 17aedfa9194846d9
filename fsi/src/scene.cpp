// Scene files: the defaults table, the reader, the writer and --set overrides.
#include "fsi/scene.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace fsi {

namespace {

// --- the defaults table ---
//
// Library defaults (FluidParams, SolverSettings, BodyDesc, ...) are read from default-constructed
// structs, so the scene and the C++ API cannot disagree.

Json vec(const Vec3& v) { return Json::array({v.x(), v.y(), v.z()}); }

std::vector<ObjectDoc> make_schema() {
  const sph::FluidParams F;
  const sph::SolverSettings S;
  const rigid::BodyDesc B;
  const BodyDef C;
  const WallDef W;
  const FluidBlockDef FB;
  const JointSpec J;
  const OutputSpec O;
  const Scene SC;
  const Json null = nullptr;
  std::vector<ObjectDoc> s;
  s.push_back({"scene", "", "The top level of a scene file.",
    {
      {"description", "string", "-", "", "", "free text, copied to run.json", "", ""},
      {"fluid", "object", "-", Json::object(), "", "physical constants of the fluid", "fluid", ""},
      {"solver", "object", "-", Json::object(), "", "numerical settings", "solver", ""},
      {"gravity", "vec3", "m/s^2", vec(SC.gravity), "", "gravity, on the fluid and on the bodies", "", ""},
      {"body_force", "vec3", "m/s^2", vec(SC.body_force), "",
       "extra volumetric acceleration of the fluid only (a pressure gradient driving a channel flow)", "", ""},
      {"domain", "object", "-", Json::object(), "", "the region particles must stay in, and the periodic axes", "domain", ""},
      {"fluid_blocks", "array", "-", Json::array(), "", "boxes (or closed meshes) filled with fluid", "fluid_blocks[]", ""},
      {"walls", "array", "-", Json::array(), "", "tanks, plane walls and solid boxes made of BCE markers", "walls[]", ""},
      {"bodies", "array", "-", Json::array(), "", "rigid bodies (Bullet), coupled to the fluid by BCE markers", "bodies[]", ""},
      {"joints", "array", "-", Json::array(), "", "Bullet joints between bodies or a body and the world", "joints[]", ""},
      {"probes", "array", "-", Json::array(), "", "measurements written to probes.csv at every frame", "probes[]", ""},
      {"output", "object", "-", Json::object(), "", "what is written, and how often", "output", ""},
      {"end_time", "number", "s", SC.end_time, "", "simulated time to run to", "", ""},
      {"threads", "integer", "-", SC.threads, "", "OpenMP threads; 0: OpenMP's default", "", ""},
    }});
  s.push_back({"fluid", "", "Physical constants of the fluid.",
    {
      {"density", "number", "kg/m^3", F.rho0, "", "reference density rho0", "", ""},
      {"viscosity", "number", "m^2/s", F.nu, "", "kinematic viscosity nu", "", ""},
      {"gamma", "number", "-", F.gamma, "", "Tait exponent of the equation of state", "", ""},
      {"sound_speed", "number", "m/s", F.c0, "", "speed of sound c0; 0: sound_speed_factor * max_velocity", "", ""},
      {"max_velocity", "number", "m/s", F.v_max, "", "the flow's expected maximum speed (used when sound_speed is 0)", "", ""},
      {"sound_speed_factor", "number", "-", F.c_factor, "", "c0 = sound_speed_factor * max_velocity", "", ""},
    }});
  s.push_back({"solver", "", "Numerical settings.",
    {
      {"spacing", "number", "m", null, "required", "initial particle spacing dx", "", ""},
      {"h_over_dx", "number", "-", S.h_over_dx, "", "smoothing length h = h_over_dx * spacing", "", ""},
      {"kernel", "string", "-", sph::to_string(S.kernel), "", "\"cubic_spline\" or \"wendland_c2\"", "", ""},
      {"integrator", "string", "-", "verlet", "", "time integrator: \"verlet\" (kick-drift-kick, the only one)", "", ""},
      {"epsilon", "number", "-", S.epsilon, "", "viscous-term regularisation, TR-2015-09 Eq. (5)", "", ""},
      {"artificial_viscosity", "number", "-", S.artificial_viscosity, "", "Monaghan alpha; 0: off", "", ""},
      {"xsph", "number", "-", S.xsph, "", "XSPH coefficient in [0, 1]; 0: off", "", ""},
      {"shepard_every", "integer", "steps", S.shepard_every, "", "density re-initialisation period; 0: off", "", ""},
      {"density_diffusion", "string", "-", sph::to_string(S.density_diffusion), "",
       "density diffusion in the continuity equation: \"none\", \"molteni\" (Molteni & Colagrossi 2009) or \"fourtakas\" (Fourtakas et al. 2019, hydrostatic part subtracted)", "", ""},
      {"density_diffusion_delta", "number", "-", S.diffusion_delta, "", "the diffusion coefficient delta", "", ""},
      {"no_slip", "string", "-", sph::to_string(S.no_slip), "",
       "no-slip velocity of Approach 2 markers: \"mirror\" (TR-2015-09 Eq. (9), 2 v_w - v~) or \"linear\" (v~ continued along the wall normal to the marker's depth, v_w - beta (v~ - v_w), beta = depth / fluid's mean distance)", "", ""},
      {"no_slip_beta_max", "number", "-", S.no_slip_beta_max, "", "no_slip \"linear\": the largest beta; > 0", "", ""},
      {"wall_tension", "bool", "-", S.wall_tension, "",
       "false: walls and bodies see the fluid's pressure as max(p, 0), so they push fluid off and never pull it in (needed with a free surface); "
       "true: they see p itself (a sealed box with no free surface, whose reference pressure is arbitrary)", "", ""},
      {"cfl", "number", "-", S.cfl, "", "acoustic limit dt <= cfl h / (c0 + v_max), v_max the largest fluid speed; in (0, 1]", "", ""},
      {"viscous_factor", "number", "-", S.viscous_factor, "", "viscous limit dt <= viscous_factor h^2 / nu", "", ""},
      {"force_factor", "number", "-", S.force_factor, "", "force limit dt <= force_factor sqrt(h / a_max), a_max the largest fluid acceleration", "", ""},
      {"fixed_dt", "number", "s", S.fixed_dt, "", "> 0: this step instead of the adaptive one", "", ""},
      {"min_dt_ratio", "number", "-", S.min_dt_ratio, "", "a step below this fraction of the first one stops the run", "", ""},
      {"max_speed_ratio", "number", "-", S.max_speed_ratio, "", "a fluid speed above this multiple of c0 is a runaway (see out_of_domain)", "", ""},
      {"out_of_domain", "string", "-", sph::to_string(S.out_of_domain), "",
       "a fluid particle that leaves the domain, runs away or leaves the density band: \"remove\" (taken out and counted in run.json) or \"stop\" (the run stops)", "", ""},
      {"density_min", "number", "-", S.density_min, "", "lower end of the density band, x fluid.density; in [0, 1)", "", ""},
      {"density_max", "number", "-", S.density_max, "", "upper end of the density band, x fluid.density; > 1", "", ""},
      {"max_lost_fraction", "number", "-", S.max_lost_fraction, "", "the run stops once it has removed more than this fraction of its fluid; in [0, 1]", "", ""},
      {"neighbor_skin", "number", "-", S.neighbor_skin, "", "neighbour-list skin, fraction of the support", "", ""},
      {"max_list_age", "integer", "steps", S.max_list_age, "", "neighbour lists are rebuilt at least this often", "", ""},
      {"body_force_ramp", "number", "s", S.body_force_ramp, "",
       "the fluid's gravity and body force ramp up over this time (Adami et al. 2012); 0: off. Bodies feel full gravity.", "", ""},
    }});
  s.push_back({"domain", "", "The region particles must stay in.",
    {
      {"lo", "vec3", "m", null, "auto", "lower corner; auto: the scene's bounding box grown by margin (exact along periodic axes)", "", ""},
      {"hi", "vec3", "m", null, "auto", "upper corner; auto as for lo", "", ""},
      {"periodic", "bool3", "-", Json::array({false, false, false}), "", "periodic along x, y, z", "", ""},
      {"margin", "number", "m", null, "auto",
       "growth of the automatic domain on non-periodic axes; auto: the larger of 4 kernel supports and 25% of the scene's largest extent", "", ""},
    }});
  s.push_back({"fluid_blocks[]", "shape",
    "A box of fluid on the lattice lo + (i + 1/2) spacing, or the inside of a closed mesh (OBJ or STL) on the lattice (i + 1/2) spacing, "
    "every particle at least half a spacing from its surface.",
    {
      {"shape", "string", "-", "box", "", "\"box\" or \"mesh\"", "", ""},
      {"name", "string", "-", null, "block0, block1, ...", "name", "", ""},
      {"lo", "vec3", "m", null, "required", "lower corner", "", "box"},
      {"hi", "vec3", "m", null, "required", "upper corner", "", "box"},
      {"mesh", "string", "-", null, "required", "mesh file (.obj, .stl), relative to the scene file's directory", "", "mesh"},
      {"scale", "number", "-", 1.0, "", "file units to m (0.001 for a file in mm)", "", "mesh"},
      {"position", "vec3", "m", vec(Vec3::Zero()), "", "where the file's origin goes, world", "", "mesh"},
      {"orientation", "quat", "-", Json::array({1.0, 0.0, 0.0, 0.0}), "", "orientation of the file's axes, quaternion [w, x, y, z]", "", "mesh"},
      {"velocity", "vec3", "m/s", vec(FB.velocity), "", "initial velocity", "", ""},
      {"hydrostatic", "boolean", "-", FB.hydrostatic, "", "start at the hydrostatic pressure under gravity + body_force (z component)", "", ""},
      {"surface", "number", "m", null, "the block's top", "free-surface height for the hydrostatic pressure (a mesh block's top: its highest particle + spacing / 2)", "", ""},
    }});
  s.push_back({"walls[]", "type", "A wall of BCE markers. Keys marked with a type apply to that type only.",
    {
      {"type", "string", "-", null, "required", "\"tank\", \"plane\" or \"solid_box\"", "", ""},
      {"name", "string", "-", null, "wall0, wall1, ...", "name", "", ""},
      {"lo", "vec3", "m", null, "required (plane: the domain's)",
       "tank: lower corner of the fluid region; solid_box: of the solid; plane: lower corner of its extent (the normal component unused)", "", ""},
      {"hi", "vec3", "m", null, "required (plane: the domain's)", "upper corner, as lo", "", ""},
      {"closed_top", "boolean", "-", W.closed_top, "", "the tank has a lid", "", "tank"},
      {"normal", "string", "-", "+z", "", "the side the fluid is on: \"+x\", \"-x\", \"+y\", \"-y\", \"+z\" or \"-z\"", "", "plane"},
      {"offset", "number", "m", W.offset, "", "coordinate of the plane along its normal axis", "", "plane"},
      {"approach", "integer", "-", static_cast<int>(W.approach), "", "BCE approach: 1 (projection) or 2 (Adami)", "", ""},
      {"layers", "integer", "-", W.layers, "", "marker layers; 0: one kernel support", "", ""},
      {"velocity", "vec3", "m/s", vec(W.velocity), "", "sliding velocity (a moving plate; markers translate)", "", "plane|solid_box"},
      {"track_force", "boolean", "-", W.track_force, "", "sum the fluid force on the wall (run.json reports it)", "", ""},
      {"collide", "boolean", "-", W.collide, "", "rigid bodies collide with the wall: Bullet boxes of the markers' thickness behind its surfaces (static, or kinematic for a moving wall)", "", ""},
      {"friction", "number", "-", W.friction, "", "Bullet friction coefficient of those boxes", "", ""},
    }});
  s.push_back({"bodies[]", "shape", "A rigid body. Keys marked with a shape apply to that shape only.",
    {
      {"name", "string", "-", null, "body0, body1, ...", "name (joints refer to bodies by name)", "", ""},
      {"shape", "string", "-", null, "required", "\"box\", \"sphere\", \"cylinder\", \"capsule\" (axis z), \"mesh\" (a closed triangle mesh) or \"convex_hull\" (of a mesh's vertices)", "", ""},
      {"mesh", "string", "-", null, "required", "mesh file (.obj, .stl), relative to the scene file's directory", "", "mesh|convex_hull"},
      {"scale", "number", "-", 1.0, "", "file units to m (0.001 for a file in mm)", "", "mesh|convex_hull"},
      {"half_extents", "vec3", "m", vec(B.half_extents), "", "half sizes", "", "box"},
      {"radius", "number", "m", B.radius, "", "radius", "", "sphere|cylinder|capsule"},
      {"half_height", "number", "m", B.half_height, "", "half length along z (capsule: of the cylinder part)", "", "cylinder|capsule"},
      {"motion", "string", "-", "dynamic", "", "\"dynamic\", \"static\" or \"kinematic\"", "", ""},
      {"kinematic", "object", "-", null, "{\"type\": \"hold\"}", "prescribed motion of a kinematic body", "kinematic", ""},
      {"density", "number", "kg/m^3", null, "none", "density (a dynamic body gives density or mass)", "", ""},
      {"mass", "number", "kg", null, "none", "mass (a dynamic body gives density or mass)", "", ""},
      {"inertia", "vec3", "kg m^2", vec(B.inertia), "", "principal moments of inertia about the centre of mass, body axes; [0, 0, 0]: those of the homogeneous shape", "", ""},
      {"position", "vec3", "m", vec(B.position), "", "centre of mass, world; mesh and convex_hull: where the file's origin goes (the centre of mass follows from the mesh)", "", ""},
      {"orientation", "quat", "-", Json::array({1.0, 0.0, 0.0, 0.0}), "", "quaternion [w, x, y, z] (normalised on use); mesh and convex_hull: of the file's axes", "", ""},
      {"velocity", "vec3", "m/s", vec(B.velocity), "", "initial velocity of the centre of mass", "", ""},
      {"angular_velocity", "vec3", "rad/s", vec(B.angular_velocity), "", "initial angular velocity, world", "", ""},
      {"friction", "number", "-", B.friction, "", "Bullet friction coefficient", "", ""},
      {"restitution", "number", "-", B.restitution, "", "Bullet restitution", "", ""},
      {"margin", "number", "m", B.margin, "", "collision margin; 0: 1% of the smallest dimension, at most 4 mm", "", ""},
      {"linear_factor", "vec3", "-", vec(B.linear_factor), "", "per-axis factor on the linear motion (0: locked)", "", ""},
      {"angular_factor", "vec3", "-", vec(B.angular_factor), "", "per-axis factor on the rotation (0: locked)", "", ""},
      {"coupled", "boolean", "-", true, "", "BCE markers couple the body to the fluid; false: Bullet only", "", ""},
      {"approach", "integer", "-", static_cast<int>(C.approach), "", "BCE approach: 1 (projection) or 2 (Adami)", "", ""},
      {"layers", "integer", "-", C.layers, "", "marker layers; 0: one kernel support", "", ""},
      {"remove_overlap", "boolean", "-", C.remove_overlap, "", "remove fluid the body overlaps; false: overlap is an error", "", ""},
    }});
  s.push_back({"kinematic", "type", "The prescribed motion of a kinematic body, from its initial pose.",
    {
      {"type", "string", "-", "hold", "", "\"hold\", \"linear\", \"sinusoidal\" or \"rotation\"", "", ""},
      {"velocity", "vec3", "m/s", vec(Vec3::Zero()), "", "x = x0 + v t", "", "linear"},
      {"amplitude", "vec3", "m", vec(Vec3::Zero()), "", "x = x0 + A sin(2 pi f t + phase)", "", "sinusoidal"},
      {"frequency", "number", "Hz", 0.0, "", "f", "", "sinusoidal"},
      {"phase", "number", "rad", 0.0, "", "phase", "", "sinusoidal"},
      {"angular_velocity", "vec3", "rad/s", vec(Vec3::Zero()), "", "constant rate about the pivot", "", "rotation"},
      {"pivot", "vec3", "m", null, "the body's position", "world point the body turns about", "", "rotation"},
    }});
  s.push_back({"joints[]", "type", "A Bullet joint.",
    {
      {"type", "string", "-", null, "required", "\"fixed\", \"hinge\", \"slider\" or \"point\"", "", ""},
      {"name", "string", "-", null, "joint0, joint1, ...", "name", "", ""},
      {"a", "string", "-", null, "required", "name of the first body", "", ""},
      {"b", "string", "-", null, "the world", "name of the second body", "", ""},
      {"pivot", "vec3", "m", vec(J.pivot), "", "joint point, world", "", ""},
      {"axis", "vec3", "-", vec(J.axis), "", "hinge axis or slider direction, world", "", "hinge|slider"},
      {"lower", "number", "rad or m", null, "none", "lower limit (with upper)", "", "hinge|slider"},
      {"upper", "number", "rad or m", null, "none", "upper limit (with lower)", "", "hinge|slider"},
    }});
  s.push_back({"probes[]", "type", "A measurement, one row per quantity per frame in probes.csv.",
    {
      {"type", "string", "-", null, "required",
       "\"point\" (pressure, vx, vy, vz), \"elevation\" (free-surface height on a vertical line) or \"front\" (the fluid's furthest extent along an axis)", "", ""},
      {"name", "string", "-", null, "probe0, probe1, ...", "name (the probe column of probes.csv)", "", ""},
      {"position", "vec3", "m", null, "required", "point: where; elevation: x and y of the vertical line (z unused)", "", "point|elevation"},
      {"axis", "string", "-", "+x", "", "front: the direction it advances, \"+x\", \"-x\", ... \"-z\"", "", "front"},
      {"lo", "vec3", "m", null, "unbounded", "lower corner of the region searched", "", "elevation|front"},
      {"hi", "vec3", "m", null, "unbounded", "upper corner of the region searched", "", "elevation|front"},
    }});
  s.push_back({"output", "", "Output files (in the directory, see docs/SCENES.md).",
    {
      {"directory", "string", "-", O.directory, "", "where files go (fsi-run --out overrides)", "", ""},
      {"interval", "number", "s", O.interval, "", "simulated time between frames", "", ""},
      {"fluid", "boolean", "-", O.fluid, "", "fluid particles: fluid.pvd + fluid_NNNNNN.vtu", "", ""},
      {"markers", "boolean", "-", O.markers, "", "BCE markers: markers.pvd + markers_NNNNNN.vtu", "", ""},
      {"surfaces", "boolean", "-", O.surfaces, "", "body surfaces: bodies.pvd + bodies_NNNNNN.vtp", "", ""},
      {"bodies_csv", "boolean", "-", O.bodies_csv, "", "bodies.csv", "", ""},
      {"probes_csv", "boolean", "-", O.probes_csv, "", "probes.csv", "", ""},
      {"encoding", "string", "-", O.base64 ? "base64" : "raw", "", "VTK data: \"raw\" (appended binary) or \"base64\" (inline)", "", ""},
    }});
  return s;
}

// --- errors ---

std::string show(const Json* v) { return v ? v->dump() : std::string("nothing"); }

[[noreturn]] void fail(const std::string& path, const std::string& expected, const Json* got) {
  throw InputError(path + " must be " + expected + ", got " + show(got));
}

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

[[noreturn]] void unknown_key(const std::string& path, const std::string& key, const ObjectDoc& doc) {
  std::string best;
  std::size_t best_d = 3;
  std::string all;
  for (const KeyDoc& k : doc.keys) {
    const std::size_t d = edit_distance(key, k.key);
    if (d < best_d) { best_d = d; best = k.key; }
    all += (all.empty() ? "" : ", ") + k.key;
  }
  std::string msg = (path.empty() ? key : path + "." + key) + " is not a known key";
  if (!best.empty()) msg += " (did you mean \"" + best + "\"?)";
  msg += "; expected one of: " + all;
  throw InputError(msg);
}

// "a|b|c" -> "a, b or c"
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

// Reads one JSON object against its table: unknown keys are refused on construction; a getter
// returns the value given, else the table's default.
class Reader {
 public:
  Reader(const Json& j, std::string path, const ObjectDoc& doc)
      : j_(j), path_(std::move(path)), doc_(doc) {
    if (!j.is_object()) fail(path_.empty() ? "the scene" : path_, "an object {...}", &j);
    for (const auto& item : j.items())
      if (!doc.find(item.key())) unknown_key(path_, item.key(), doc);
  }

  // Refuses keys that apply to other variants than `variant` (of the selector key).
  void check_variant(const std::string& variant, const std::string& what) const {
    for (const auto& item : j_.items()) {
      const KeyDoc* k = doc_.find(item.key());
      if (k->only.empty()) continue;
      const std::string only = "|" + k->only + "|";
      if (only.find("|" + variant + "|") == std::string::npos)
        throw InputError(path(item.key()) + " does not apply to " + what + " \"" + variant +
                         "\" (only to " + or_list(k->only) + ")");
    }
  }

  std::string path(const std::string& key) const { return child_path(path_, key); }
  const std::string& path() const { return path_; }

  // The value given (non-null), or nullptr.
  const Json* given(const std::string& key) const {
    doc(key);
    const auto it = j_.find(key);
    if (it == j_.end() || it->is_null()) return nullptr;
    return &*it;
  }
  bool has(const std::string& key) const { return given(key) != nullptr; }
  // The value given, else the default (null if the default is null).
  const Json& value(const std::string& key) const {
    if (const Json* v = given(key)) return *v;
    return doc(key).default_value;
  }
  const Json* value_ptr(const std::string& key) const {
    const Json& v = value(key);
    return v.is_null() ? nullptr : &v;
  }

  double number(const std::string& key) const {
    const Json* v = value_ptr(key);
    if (!v || !v->is_number()) fail(path(key), "a number", v);
    return v->get<double>();
  }
  double positive(const std::string& key) const {
    const double x = number(key);
    if (!(x > 0.0)) fail(path(key), "> 0", value_ptr(key));
    return x;
  }
  double non_negative(const std::string& key) const {
    const double x = number(key);
    if (!(x >= 0.0)) fail(path(key), ">= 0", value_ptr(key));
    return x;
  }
  std::optional<double> optional_number(const std::string& key) const {
    if (!has(key)) return std::nullopt;
    return number(key);
  }
  int integer(const std::string& key) const {
    const Json* v = value_ptr(key);
    if (!v || !v->is_number()) fail(path(key), "an integer", v);
    const double x = v->get<double>();
    if (x != std::floor(x) || std::abs(x) > 2e9) fail(path(key), "an integer", v);
    return static_cast<int>(x);
  }
  int non_negative_int(const std::string& key) const {
    const int n = integer(key);
    if (n < 0) fail(path(key), ">= 0", value_ptr(key));
    return n;
  }
  bool boolean(const std::string& key) const {
    const Json* v = value_ptr(key);
    if (!v || !v->is_boolean()) fail(path(key), "true or false", v);
    return v->get<bool>();
  }
  std::string string(const std::string& key) const {
    const Json* v = value_ptr(key);
    if (!v || !v->is_string()) fail(path(key), "a string", v);
    return v->get<std::string>();
  }
  std::string name(const std::string& fallback) const {
    return has("name") ? string("name") : fallback;
  }
  // One of the listed strings; returns its index.
  int choice(const std::string& key, const std::vector<std::string>& options) const {
    const Json* v = value_ptr(key);
    std::string list;
    for (std::size_t i = 0; i < options.size(); ++i)
      list += (i == 0 ? "" : i + 1 == options.size() ? " or " : ", ") + ("\"" + options[i] + "\"");
    if (!v || !v->is_string()) fail(path(key), list, v);
    const auto it = std::find(options.begin(), options.end(), v->get<std::string>());
    if (it == options.end()) fail(path(key), list, v);
    return static_cast<int>(it - options.begin());
  }
  Vec3 vec3(const std::string& key) const {
    const Json* v = value_ptr(key);
    if (!v || !v->is_array() || v->size() != 3 || !(*v)[0].is_number() || !(*v)[1].is_number() ||
        !(*v)[2].is_number())
      fail(path(key), "a 3-vector [x, y, z] of numbers", v);
    return Vec3((*v)[0].get<double>(), (*v)[1].get<double>(), (*v)[2].get<double>());
  }
  std::optional<Vec3> optional_vec3(const std::string& key) const {
    if (!has(key)) return std::nullopt;
    return vec3(key);
  }
  std::array<bool, 3> bool3(const std::string& key) const {
    const Json* v = value_ptr(key);
    if (!v || !v->is_array() || v->size() != 3 || !(*v)[0].is_boolean() || !(*v)[1].is_boolean() ||
        !(*v)[2].is_boolean())
      fail(path(key), "three booleans [x, y, z]", v);
    return {(*v)[0].get<bool>(), (*v)[1].get<bool>(), (*v)[2].get<bool>()};
  }
  rigid::Quat quat(const std::string& key) const {
    const Json* v = value_ptr(key);
    bool ok = v && v->is_array() && v->size() == 4;
    for (std::size_t i = 0; ok && i < 4; ++i) ok = (*v)[i].is_number();
    if (!ok) fail(path(key), "a quaternion [w, x, y, z] of numbers", v);
    const rigid::Quat q((*v)[0].get<double>(), (*v)[1].get<double>(), (*v)[2].get<double>(),
                        (*v)[3].get<double>());
    if (!(q.norm() > 1e-12)) fail(path(key), "a quaternion of non-zero norm", v);
    return q;
  }
  sph::BceApproach approach(const std::string& key) const {
    const Json* v = value_ptr(key);
    if (!v || !v->is_number_integer() || (v->get<int>() != 1 && v->get<int>() != 2))
      fail(path(key), "1 (projection) or 2 (Adami)", v);
    return v->get<int>() == 1 ? sph::BceApproach::Projection : sph::BceApproach::Adami;
  }
  // An array of objects (possibly empty).
  const Json& array(const std::string& key) const {
    const Json& v = value(key);
    if (!v.is_array()) fail(path(key), "an array [...]", &v);
    return v;
  }
  const KeyDoc& doc(const std::string& key) const {
    const KeyDoc* k = doc_.find(key);
    if (!k) throw std::logic_error("scene reader: key '" + key + "' missing from the table of " + doc_.name);
    return *k;
  }

 private:
  const Json& j_;
  std::string path_;
  const ObjectDoc& doc_;
};

// "+x" .. "-z" -> (axis, side)
std::pair<int, int> signed_axis(const Reader& r, const std::string& key) {
  const int c = r.choice(key, {"+x", "-x", "+y", "-y", "+z", "-z"});
  return {c / 2, c % 2 == 0 ? 1 : -1};
}
std::string signed_axis_name(int axis, int side) {
  return std::string(side > 0 ? "+" : "-") + "xyz"[axis];
}

std::string item_path(const std::string& key, std::size_t i) {
  return key + "[" + std::to_string(i) + "]";
}

void read_fluid(const Reader& r, sph::FluidParams& f) {
  f.rho0 = r.positive("density");
  f.nu = r.positive("viscosity");
  f.gamma = r.positive("gamma");
  f.c0 = r.non_negative("sound_speed");
  f.v_max = r.non_negative("max_velocity");
  f.c_factor = r.positive("sound_speed_factor");
  if (f.c0 == 0.0 && f.v_max == 0.0)
    throw InputError(r.path("sound_speed") + " must be > 0, or " + r.path("max_velocity") +
                     " > 0 to derive it from, got sound_speed 0 and max_velocity 0");
}

void read_solver(const Reader& r, sph::SolverSettings& s) {
  s.dx = r.positive("spacing");
  s.h_over_dx = r.positive("h_over_dx");
  s.kernel = r.choice("kernel", {"cubic_spline", "wendland_c2"}) == 0 ? sph::KernelType::CubicSpline
                                                                      : sph::KernelType::WendlandC2;
  r.choice("integrator", {"verlet"});
  s.epsilon = r.non_negative("epsilon");
  s.artificial_viscosity = r.non_negative("artificial_viscosity");
  s.xsph = r.non_negative("xsph");
  if (s.xsph > 1.0) fail(r.path("xsph"), "in [0, 1]", r.value_ptr("xsph"));
  s.shepard_every = r.non_negative_int("shepard_every");
  s.density_diffusion = static_cast<sph::DensityDiffusion>(
      r.choice("density_diffusion", {"none", "molteni", "fourtakas"}));
  s.diffusion_delta = r.non_negative("density_diffusion_delta");
  s.no_slip = r.choice("no_slip", {"mirror", "linear"}) == 0 ? sph::NoSlip::Mirror : sph::NoSlip::Linear;
  s.no_slip_beta_max = r.positive("no_slip_beta_max");
  s.wall_tension = r.boolean("wall_tension");
  s.cfl = r.positive("cfl");
  if (s.cfl > 1.0) fail(r.path("cfl"), "in (0, 1]", r.value_ptr("cfl"));
  s.viscous_factor = r.positive("viscous_factor");
  s.force_factor = r.positive("force_factor");
  s.fixed_dt = r.non_negative("fixed_dt");
  s.min_dt_ratio = r.non_negative("min_dt_ratio");
  s.max_speed_ratio = r.positive("max_speed_ratio");
  s.out_of_domain = r.choice("out_of_domain", {"remove", "stop"}) == 0 ? sph::OutflowPolicy::Remove
                                                                      : sph::OutflowPolicy::Stop;
  s.density_min = r.non_negative("density_min");
  if (s.density_min >= 1.0) fail(r.path("density_min"), "in [0, 1)", r.value_ptr("density_min"));
  s.density_max = r.positive("density_max");
  if (s.density_max <= 1.0) fail(r.path("density_max"), "> 1", r.value_ptr("density_max"));
  s.max_lost_fraction = r.non_negative("max_lost_fraction");
  if (s.max_lost_fraction > 1.0)
    fail(r.path("max_lost_fraction"), "in [0, 1]", r.value_ptr("max_lost_fraction"));
  s.neighbor_skin = r.non_negative("neighbor_skin");
  s.max_list_age = r.integer("max_list_age");
  if (s.max_list_age < 1) fail(r.path("max_list_age"), ">= 1", r.value_ptr("max_list_age"));
  s.body_force_ramp = r.non_negative("body_force_ramp");
}

void require_box(const Reader& r, const Vec3& lo, const Vec3& hi) {
  for (int k = 0; k < 3; ++k)
    if (!(hi[k] > lo[k]))
      throw InputError(r.path("hi") + " must be > " + r.path("lo") + " on every axis, got lo " +
                       vec(lo).dump() + " and hi " + vec(hi).dump());
}

// Loads the mesh a block or body names: closed, in its body frame (the convex hull's, `hull`).
MeshDef read_mesh(const Reader& r, const std::string& base_dir, bool hull) {
  namespace fs = std::filesystem;
  MeshDef m;
  const std::string given = r.string("mesh");
  fs::path p(given);
  if (p.is_relative() && !base_dir.empty()) p = fs::path(base_dir) / p;
  m.file = fs::absolute(p).lexically_normal().string();
  m.scale = r.positive("scale");
  m.position = r.vec3("position");
  m.orientation = r.quat("orientation");
  try {
    load_mesh(m, hull);
  } catch (const InputError& e) {
    throw InputError(r.path("mesh") + ": " + e.what());
  }
  return m;
}

FluidBlockDef read_block(const Reader& r, std::size_t i, const std::string& base_dir) {
  FluidBlockDef b;
  const bool mesh = r.choice("shape", {"box", "mesh"}) == 1;
  r.check_variant(r.string("shape"), "a fluid block of shape");
  b.name = r.name("block" + std::to_string(i));
  if (mesh) {
    b.mesh = read_mesh(r, base_dir, false);
  } else {
    b.lo = r.vec3("lo");
    b.hi = r.vec3("hi");
    require_box(r, b.lo, b.hi);
  }
  b.velocity = r.vec3("velocity");
  b.hydrostatic = r.boolean("hydrostatic");
  b.surface = r.optional_number("surface");
  return b;
}

WallDef read_wall(const Reader& r, std::size_t i) {
  WallDef w;
  w.type = static_cast<WallType>(r.choice("type", {"tank", "plane", "solid_box"}));
  r.check_variant(r.string("type"), "a wall of type");
  w.name = r.name("wall" + std::to_string(i));
  if (w.type == WallType::Plane) {
    // The extent defaults to the domain's; resolved with the domain.
    w.lo = r.has("lo") ? r.vec3("lo") : Vec3::Constant(std::nan(""));
    w.hi = r.has("hi") ? r.vec3("hi") : Vec3::Constant(std::nan(""));
    std::tie(w.axis, w.side) = signed_axis(r, "normal");
    w.offset = r.number("offset");
  } else {
    w.lo = r.vec3("lo");
    w.hi = r.vec3("hi");
    require_box(r, w.lo, w.hi);
  }
  if (w.type == WallType::Tank) w.closed_top = r.boolean("closed_top");
  w.approach = r.approach("approach");
  w.layers = r.non_negative_int("layers");
  if (w.type != WallType::Tank) w.velocity = r.vec3("velocity");
  w.track_force = r.boolean("track_force");
  w.collide = r.boolean("collide");
  w.friction = r.non_negative("friction");
  return w;
}

rigid::KinematicMotion read_kinematic(const Reader& r, const Vec3& position) {
  const int type = r.choice("type", {"hold", "linear", "sinusoidal", "rotation"});
  r.check_variant(r.string("type"), "a kinematic motion of type");
  switch (type) {
    case 1: return rigid::KinematicMotion::linear(r.vec3("velocity"));
    case 2: return rigid::KinematicMotion::sinusoidal(r.vec3("amplitude"), r.non_negative("frequency"), r.number("phase"));
    case 3: return rigid::KinematicMotion::rotation(r.vec3("angular_velocity"), r.has("pivot") ? r.vec3("pivot") : position);
    default: return rigid::KinematicMotion::hold();
  }
}

BodySpec read_body(const Reader& r, std::size_t i, const std::string& base_dir) {
  BodySpec b;
  rigid::BodyDesc& d = b.desc;
  d.shape = static_cast<rigid::ShapeKind>(
      r.choice("shape", {"box", "sphere", "cylinder", "capsule", "convex_hull", "mesh"}));
  r.check_variant(r.string("shape"), "a body of shape");
  d.name = r.name("body" + std::to_string(i));
  switch (d.shape) {
    case rigid::ShapeKind::Box: {
      d.half_extents = r.vec3("half_extents");
      for (int k = 0; k < 3; ++k)
        if (!(d.half_extents[k] > 0.0)) fail(r.path("half_extents"), "> 0 on every axis", r.value_ptr("half_extents"));
      break;
    }
    case rigid::ShapeKind::Sphere: d.radius = r.positive("radius"); break;
    case rigid::ShapeKind::Cylinder:
      d.radius = r.positive("radius");
      d.half_height = r.positive("half_height");
      break;
    case rigid::ShapeKind::Capsule:
      d.radius = r.positive("radius");
      d.half_height = r.non_negative("half_height");
      break;
    case rigid::ShapeKind::ConvexHull:
    case rigid::ShapeKind::Mesh:
      b.mesh = read_mesh(r, base_dir, d.shape == rigid::ShapeKind::ConvexHull);
      d.mesh = b.mesh->body.mesh;
      break;
  }
  const int motion = r.choice("motion", {"dynamic", "static", "kinematic"});
  d.motion = motion == 0 ? rigid::Motion::Dynamic : motion == 1 ? rigid::Motion::Static : rigid::Motion::Kinematic;
  d.position = r.vec3("position");
  d.orientation = r.quat("orientation");
  if (b.mesh) rigid::place_file_frame(d, b.mesh->X_WM(), b.mesh->body.X_MB);
  if (r.has("kinematic") && d.motion != rigid::Motion::Kinematic)
    throw InputError(r.path("kinematic") + " applies to a kinematic body only, got motion " +
                     r.value("motion").dump());
  if (d.motion == rigid::Motion::Kinematic)
    d.kinematic = read_kinematic(Reader(r.has("kinematic") ? r.value("kinematic") : Json::object(),
                                        r.path("kinematic"), schema_object("kinematic")),
                                 d.position);
  if (r.has("density")) d.density = r.positive("density");
  if (r.has("mass")) d.mass = r.positive("mass");
  if (d.motion == rigid::Motion::Dynamic) {
    if (r.has("density") && r.has("mass"))
      throw InputError(r.path("density") + " and " + r.path("mass") +
                       " must not both be given, got density " + r.value("density").dump() +
                       " and mass " + r.value("mass").dump());
    if (!r.has("density") && !r.has("mass"))
      throw InputError(r.path("density") + " or " + r.path("mass") +
                       " must be given for a dynamic body, got neither");
  }
  d.inertia = r.vec3("inertia");
  d.velocity = r.vec3("velocity");
  d.angular_velocity = r.vec3("angular_velocity");
  d.friction = r.non_negative("friction");
  d.restitution = r.non_negative("restitution");
  d.margin = r.non_negative("margin");
  d.linear_factor = r.vec3("linear_factor");
  d.angular_factor = r.vec3("angular_factor");
  b.desc.coupled = r.boolean("coupled");
  b.desc.approach = r.approach("approach");
  b.desc.layers = r.non_negative_int("layers");
  b.desc.remove_overlap = r.boolean("remove_overlap");
  return b;
}

JointSpec read_joint(const Reader& r, std::size_t i, const Scene& s) {
  JointSpec j;
  j.type = static_cast<rigid::JointKind>(r.choice("type", {"fixed", "hinge", "slider", "point"}));
  r.check_variant(r.string("type"), "a joint of type");
  j.name = r.name("joint" + std::to_string(i));
  j.a = r.string("a");
  if (s.body_index(j.a) < 0) fail(r.path("a"), "the name of a body", r.value_ptr("a"));
  if (r.has("b")) {
    j.b = r.string("b");
    if (s.body_index(j.b) < 0) fail(r.path("b"), "the name of a body (or absent: the world)", r.value_ptr("b"));
    if (j.b == j.a) fail(r.path("b"), "a body other than a", r.value_ptr("b"));
  }
  j.pivot = r.vec3("pivot");
  if (j.type == rigid::JointKind::Hinge || j.type == rigid::JointKind::Slider) {
    j.axis = r.vec3("axis");
    if (!(j.axis.norm() > 1e-12)) fail(r.path("axis"), "a non-zero vector", r.value_ptr("axis"));
    j.lower = r.optional_number("lower");
    j.upper = r.optional_number("upper");
    if (j.lower.has_value() != j.upper.has_value())
      throw InputError(r.path(j.lower ? "upper" : "lower") + " must be given with " +
                       r.path(j.lower ? "lower" : "upper") + ", got nothing");
    if (j.lower && !(*j.upper >= *j.lower)) fail(r.path("upper"), ">= lower", r.value_ptr("upper"));
  }
  return j;
}

ProbeDef read_probe(const Reader& r, std::size_t i) {
  ProbeDef p;
  p.type = static_cast<ProbeType>(r.choice("type", {"point", "elevation", "front"}));
  r.check_variant(r.string("type"), "a probe of type");
  p.name = r.name("probe" + std::to_string(i));
  if (p.type != ProbeType::Front) p.position = r.vec3("position");
  if (p.type == ProbeType::Front) std::tie(p.axis, p.side) = signed_axis(r, "axis");
  if (p.type != ProbeType::Point) {
    if (r.has("lo")) p.lo = r.vec3("lo");
    if (r.has("hi")) p.hi = r.vec3("hi");
  }
  return p;
}

void read_output(const Reader& r, OutputSpec& o) {
  o.directory = r.string("directory");
  if (o.directory.empty()) fail(r.path("directory"), "a non-empty path", r.value_ptr("directory"));
  o.interval = r.positive("interval");
  o.fluid = r.boolean("fluid");
  o.markers = r.boolean("markers");
  o.surfaces = r.boolean("surfaces");
  o.bodies_csv = r.boolean("bodies_csv");
  o.probes_csv = r.boolean("probes_csv");
  o.base64 = r.choice("encoding", {"raw", "base64"}) == 1;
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
  dom.periodic = r.bool3("periodic");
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
    margin = r.has("margin") ? r.non_negative("margin")
                             : std::max(4.0 * support, 0.25 * (hi - lo).maxCoeff());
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
                       vec(dom.lo).dump() + " and hi " + vec(dom.hi).dump());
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
  const ObjectDoc& doc = schema_object(r.doc(key).object);
  for (std::size_t i = 0; i < a.size(); ++i)
    out.push_back(f(Reader(a[i], child_path(r.path(), item_path(key, i)), doc), i));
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

// --- the table ---

const KeyDoc* ObjectDoc::find(const std::string& key) const {
  for (const KeyDoc& k : keys)
    if (k.key == key) return &k;
  return nullptr;
}

const std::vector<ObjectDoc>& scene_schema() {
  static const std::vector<ObjectDoc> schema = make_schema();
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
    os << "| key | type | unit | default | meaning |\n| --- | --- | --- | --- | --- |\n";
    for (const KeyDoc& k : o.keys) {
      std::string def = k.default_note;
      if (!k.default_value.is_null()) def = std::string("`").append(k.default_value.dump()).append("`");
      std::string meaning = k.meaning;
      if (!k.object.empty()) meaning += " (see `" + k.object + "`)";
      if (!k.only.empty()) {
        meaning = "*" + o.selector + " " + or_list(k.only) + ":* " + meaning;
      }
      os << "| `" << k.key << "` | " << k.type << " | " << k.unit << " | " << def << " | " << meaning << " |\n";
    }
    os << "\n";
  }
  return os.str();
}

// --- reading ---

int Scene::body_index(const std::string& name) const {
  for (std::size_t i = 0; i < bodies.size(); ++i)
    if (bodies[i].desc.name == name) return static_cast<int>(i);
  return -1;
}


Scene parse_scene(const Json& j, const std::string& base_dir) {
  const Reader r(j, "", schema_object("scene"));
  Scene s;
  s.description = r.string("description");
  read_fluid(Reader(r.value("fluid"), "fluid", schema_object("fluid")), s.fluid);
  read_solver(Reader(r.value("solver"), "solver", schema_object("solver")), s.solver);
  s.gravity = r.vec3("gravity");
  s.body_force = r.vec3("body_force");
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
  resolve_domain(Reader(r.value("domain"), "domain", schema_object("domain")), s);
  read_output(Reader(r.value("output"), "output", schema_object("output")), s.output);
  s.end_time = r.non_negative("end_time");
  s.threads = r.non_negative_int("threads");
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

// Tracks the path of the value being parsed, to name duplicate keys.
class DuplicateKeyCheck {
 public:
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
  std::vector<Level> stack_;
};

}  // namespace

Json parse_json(const std::string& text, const std::string& source) {
  try {
    return Json::parse(text, DuplicateKeyCheck(), /*allow_exceptions=*/true, /*ignore_comments=*/false);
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

// --- writing ---

namespace {

Json approach_json(sph::BceApproach a) { return a == sph::BceApproach::Projection ? 1 : 2; }
Json opt(const std::optional<double>& x) { return x ? Json(*x) : Json(nullptr); }

}  // namespace

Json to_json(const Scene& s) {
  Json j;
  j["description"] = s.description;
  const sph::FluidParams& f = s.fluid;
  j["fluid"] = {{"density", f.rho0}, {"viscosity", f.nu}, {"gamma", f.gamma}, {"sound_speed", f.c0},
                {"max_velocity", f.v_max}, {"sound_speed_factor", f.c_factor}};
  const sph::SolverSettings& st = s.solver;
  j["solver"] = {{"spacing", st.dx}, {"h_over_dx", st.h_over_dx}, {"kernel", sph::to_string(st.kernel)},
                 {"integrator", "verlet"}, {"epsilon", st.epsilon},
                 {"artificial_viscosity", st.artificial_viscosity}, {"xsph", st.xsph},
                 {"shepard_every", st.shepard_every},
                 {"density_diffusion", sph::to_string(st.density_diffusion)},
                 {"density_diffusion_delta", st.diffusion_delta},
                 {"no_slip", sph::to_string(st.no_slip)}, {"no_slip_beta_max", st.no_slip_beta_max},
                 {"wall_tension", st.wall_tension}, {"cfl", st.cfl},
                 {"viscous_factor", st.viscous_factor}, {"force_factor", st.force_factor},
                 {"fixed_dt", st.fixed_dt}, {"min_dt_ratio", st.min_dt_ratio},
                 {"max_speed_ratio", st.max_speed_ratio},
                 {"out_of_domain", sph::to_string(st.out_of_domain)}, {"density_min", st.density_min},
                 {"density_max", st.density_max}, {"max_lost_fraction", st.max_lost_fraction},
                 {"neighbor_skin", st.neighbor_skin},
                 {"max_list_age", st.max_list_age}, {"body_force_ramp", st.body_force_ramp}};
  j["gravity"] = vec(s.gravity);
  j["body_force"] = vec(s.body_force);
  const sph::Domain& d = st.domain;
  j["domain"] = {{"lo", vec(d.lo)}, {"hi", vec(d.hi)},
                 {"periodic", Json::array({d.periodic[0], d.periodic[1], d.periodic[2]})},
                 {"margin", nullptr}};
  j["fluid_blocks"] = Json::array();
  const auto mesh_json = [](Json& o, const MeshDef& m) {
    o["mesh"] = m.file;
    o["scale"] = m.scale;
    o["position"] = vec(m.position);
    o["orientation"] = Json::array({m.orientation.w(), m.orientation.x(), m.orientation.y(), m.orientation.z()});
  };
  for (const auto& b : s.fluid_blocks) {
    Json o;
    o["shape"] = b.mesh ? "mesh" : "box";
    o["name"] = b.name;
    if (b.mesh) {
      mesh_json(o, *b.mesh);
    } else {
      o["lo"] = vec(b.lo);
      o["hi"] = vec(b.hi);
    }
    o["velocity"] = vec(b.velocity);
    o["hydrostatic"] = b.hydrostatic;
    o["surface"] = opt(b.surface);
    j["fluid_blocks"].push_back(o);
  }
  j["walls"] = Json::array();
  for (const auto& w : s.walls) {
    Json o;
    o["type"] = w.type == WallType::Tank ? "tank" : w.type == WallType::Plane ? "plane" : "solid_box";
    o["name"] = w.name;
    o["lo"] = vec(w.lo);
    o["hi"] = vec(w.hi);
    if (w.type == WallType::Tank) o["closed_top"] = w.closed_top;
    if (w.type == WallType::Plane) {
      o["normal"] = signed_axis_name(w.axis, w.side);
      o["offset"] = w.offset;
    }
    o["approach"] = approach_json(w.approach);
    o["layers"] = w.layers;
    if (w.type != WallType::Tank) o["velocity"] = vec(w.velocity);
    o["track_force"] = w.track_force;
    o["collide"] = w.collide;
    o["friction"] = w.friction;
    j["walls"].push_back(o);
  }
  j["bodies"] = Json::array();
  for (const auto& b : s.bodies) {
    const rigid::BodyDesc& bd = b.desc;
    Json o;
    o["name"] = bd.name;
    static const char* shapes[] = {"box", "sphere", "cylinder", "capsule", "convex_hull", "mesh"};
    o["shape"] = shapes[static_cast<int>(bd.shape)];
    if (bd.shape == rigid::ShapeKind::Box) o["half_extents"] = vec(bd.half_extents);
    if (bd.shape == rigid::ShapeKind::Sphere || bd.shape == rigid::ShapeKind::Cylinder ||
        bd.shape == rigid::ShapeKind::Capsule)
      o["radius"] = bd.radius;
    if (b.mesh) {
      o["mesh"] = b.mesh->file;
      o["scale"] = b.mesh->scale;
    }
    if (bd.shape == rigid::ShapeKind::Cylinder || bd.shape == rigid::ShapeKind::Capsule)
      o["half_height"] = bd.half_height;
    o["motion"] = bd.motion == rigid::Motion::Dynamic ? "dynamic" : bd.motion == rigid::Motion::Static ? "static" : "kinematic";
    if (bd.motion == rigid::Motion::Kinematic) {
      const rigid::KinematicMotion& k = bd.kinematic;
      using K = rigid::KinematicMotion::Kind;
      Json m;
      switch (k.kind()) {
        case K::Hold: m["type"] = "hold"; break;
        case K::Linear:
          m["type"] = "linear";
          m["velocity"] = vec(k.vector());
          break;
        case K::Sinusoidal:
          m["type"] = "sinusoidal";
          m["amplitude"] = vec(k.vector());
          m["frequency"] = k.frequency();
          m["phase"] = k.phase();
          break;
        case K::Rotation:
          m["type"] = "rotation";
          m["angular_velocity"] = vec(k.vector());
          m["pivot"] = vec(k.pivot());
          break;
        case K::Callback: throw InputError(bd.name + ": a callback motion cannot be written to a scene file");
      }
      o["kinematic"] = m;
    }
    o["density"] = bd.density > 0.0 ? Json(bd.density) : Json(nullptr);
    o["mass"] = bd.mass > 0.0 ? Json(bd.mass) : Json(nullptr);
    o["inertia"] = vec(bd.inertia);
    // A mesh body's pose is its file frame's, as given.
    const Vec3& x = b.mesh ? b.mesh->position : bd.position;
    const rigid::Quat& q = b.mesh ? b.mesh->orientation : bd.orientation;
    o["position"] = vec(x);
    o["orientation"] = Json::array({q.w(), q.x(), q.y(), q.z()});
    o["velocity"] = vec(bd.velocity);
    o["angular_velocity"] = vec(bd.angular_velocity);
    o["friction"] = bd.friction;
    o["restitution"] = bd.restitution;
    o["margin"] = bd.margin;
    o["linear_factor"] = vec(bd.linear_factor);
    o["angular_factor"] = vec(bd.angular_factor);
    o["coupled"] = b.desc.coupled;
    o["approach"] = approach_json(b.desc.approach);
    o["layers"] = b.desc.layers;
    o["remove_overlap"] = b.desc.remove_overlap;
    j["bodies"].push_back(o);
  }
  j["joints"] = Json::array();
  for (const auto& jt : s.joints) {
    Json o;
    static const char* types[] = {"fixed", "hinge", "slider", "point"};
    o["type"] = types[static_cast<int>(jt.type)];
    o["name"] = jt.name;
    o["a"] = jt.a;
    o["b"] = jt.b.empty() ? Json(nullptr) : Json(jt.b);
    o["pivot"] = vec(jt.pivot);
    if (jt.type == rigid::JointKind::Hinge || jt.type == rigid::JointKind::Slider) {
      o["axis"] = vec(jt.axis);
      o["lower"] = opt(jt.lower);
      o["upper"] = opt(jt.upper);
    }
    j["joints"].push_back(o);
  }
  j["probes"] = Json::array();
  for (const auto& p : s.probes) {
    Json o;
    static const char* types[] = {"point", "elevation", "front"};
    o["type"] = types[static_cast<int>(p.type)];
    o["name"] = p.name;
    if (p.type != ProbeType::Front) o["position"] = vec(p.position);
    if (p.type == ProbeType::Front) o["axis"] = signed_axis_name(p.axis, p.side);
    if (p.type != ProbeType::Point) {
      const bool open_lo = p.lo == ProbeDef{}.lo, open_hi = p.hi == ProbeDef{}.hi;
      o["lo"] = open_lo ? Json(nullptr) : vec(p.lo);
      o["hi"] = open_hi ? Json(nullptr) : vec(p.hi);
    }
    j["probes"].push_back(o);
  }
  const OutputSpec& out = s.output;
  j["output"] = {{"directory", out.directory}, {"interval", out.interval}, {"fluid", out.fluid},
                 {"markers", out.markers}, {"surfaces", out.surfaces}, {"bodies_csv", out.bodies_csv},
                 {"probes_csv", out.probes_csv}, {"encoding", out.base64 ? "base64" : "raw"}};
  j["end_time"] = s.end_time;
  j["threads"] = s.threads;
  return j;
}

// --- overrides ---

void apply_override(Json& scene, const std::string& assignment) {
  const std::string where = "--set " + assignment;
  const std::size_t eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError(where + ": must be key.path=value, got no '='");
  const std::string path = assignment.substr(0, eq), text = assignment.substr(eq + 1);
  Json value;
  try {
    value = Json::parse(text);
  } catch (const Json::parse_error&) {
    value = text;  // not JSON: a string
  }
  // Tokens: keys and [indices].
  struct Token {
    std::string key;
    long index = -1;
  };
  std::vector<Token> tokens;
  for (std::size_t i = 0; i < path.size();) {
    if (path[i] == '.') {
      ++i;
      continue;
    }
    if (path[i] == '[') {
      const std::size_t close = path.find(']', i);
      const std::string n = close == std::string::npos ? "" : path.substr(i + 1, close - i - 1);
      if (n.empty() || n.find_first_not_of("0123456789") != std::string::npos)
        throw InputError(where + ": the index in " + path + " must be a number in [...], got \"" +
                         path.substr(i) + "\"");
      tokens.push_back({"", std::stol(n)});
      i = close + 1;
      continue;
    }
    const std::size_t end = path.find_first_of(".[", i);
    tokens.push_back({path.substr(i, end - i)});
    i = end == std::string::npos ? path.size() : end;
  }
  if (tokens.empty() || tokens[0].index >= 0) throw InputError(where + ": must start with a key, got \"" + path + "\"");
  if (!scene.is_object()) throw InputError(where + ": the scene must be an object");
  const ObjectDoc* doc = &schema_object("scene");
  Json* node = &scene;
  std::string at;  // the path so far
  for (std::size_t t = 0; t < tokens.size(); ++t) {
    const Token& tok = tokens[t];
    if (tok.index >= 0) throw InputError(where + ": " + at + " is not an array, got an index");
    const KeyDoc* k = doc->find(tok.key);
    if (!k) {
      try {
        unknown_key(at, tok.key, *doc);
      } catch (const InputError& e) {
        throw InputError(where + ": " + e.what());
      }
    }
    at = child_path(at, tok.key);
    const bool last = t + 1 == tokens.size();
    if (k->type == "object" && !last) {
      Json& child = (*node)[tok.key];
      if (child.is_null()) child = Json::object();
      if (!child.is_object()) throw InputError(where + ": " + at + " must be an object, got " + child.dump());
      node = &child;
      doc = &schema_object(k->object);
      continue;
    }
    if (k->type == "array" && !last) {
      const Token& idx = tokens[++t];
      if (idx.index < 0) throw InputError(where + ": " + at + " is an array: give an index, " + at + "[i]");
      Json& arr = (*node)[tok.key];
      const std::size_t n = arr.is_array() ? arr.size() : 0;
      if (static_cast<std::size_t>(idx.index) >= n)
        throw InputError(where + ": " + at + " has " + std::to_string(n) + " entries, got index " +
                         std::to_string(idx.index));
      at.append("[").append(std::to_string(idx.index)).append("]");  // (GCC 12 -Wrestrict false positive on "[" + s)
      node = &arr[idx.index];
      doc = &schema_object(k->object);
      if (t + 1 == tokens.size()) {
        *node = value;  // the whole entry
        return;
      }
      continue;
    }
    if (last) {
      (*node)[tok.key] = value;
      return;
    }
    // A component of a vector: key[i] as the last token.
    const Token& idx = tokens[t + 1];
    const std::size_t size = k->type == "vec3" || k->type == "bool3" ? 3 : k->type == "quat" ? 4 : 0;
    if (idx.index < 0 || size == 0 || t + 2 != tokens.size())
      throw InputError(where + ": " + at + " is a " + k->type + ", it has no key \"" + idx.key + "\"");
    if (static_cast<std::size_t>(idx.index) >= size)
      throw InputError(where + ": " + at + " has " + std::to_string(size) + " components, got index " +
                       std::to_string(idx.index));
    Json& v = (*node)[tok.key];
    if (v.is_null()) v = k->default_value;
    if (!v.is_array() || v.size() != size)
      throw InputError(where + ": " + at + " has no value to change a component of (give all of it)");
    v[idx.index] = value;
    return;
  }
}

}  // namespace fsi

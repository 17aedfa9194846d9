// fsi::World: the library's front door. An SPH fluid, Bullet rigid bodies, and their two-way
// coupling through BCE markers (TR-2015-09), in one object.
//
//   fsi::WorldDef def;                       // defaults on every field, SI units
//   def.solver.dx = 0.01;                    // the particle spacing, m (required)
//   def.solver.domain = {{-0.1, -0.1, -0.1}, {0.5, 0.3, 0.4}};   // where particles may be, m
//   def.fluid.c0 = 20.0;                     // speed of sound, m/s
//   fsi::World world(def);                   // or World(def) with def.bullet_world = &yours
//   world.add_fluid({.lo = {0, 0, 0}, .hi = {0.4, 0.2, 0.1}});
//   world.add_wall({.type = fsi::WallType::Tank, .lo = {0, 0, 0}, .hi = {0.4, 0.2, 0.3}});
//   fsi::BodyDef crate;                      // a rigid::BodyDesc plus its coupling
//   crate.half_extents = {0.03, 0.03, 0.03};
//   crate.density = 500;
//   crate.position = {0.2, 0.1, 0.1};
//   const fsi::BodyId id = world.add_body(crate);
//   world.advance_to(1.0);
//   fsi::BodyState s = world.body_state(id);   // velocities at the fluid's time
//
// Definitions (the *Def structs) are what you pass in; what you query (BodyState, forces,
// particle arrays) is live state. Each kind of thing has its own id type with the world's
// generation, so an id of another world is refused with an InputError. Everything thrown
// through World is an fsi::Error (fsi/errors.hpp).
//
// Lower layers: sph::FluidSystem (the fluid, with marker groups for walls and bodies) and
// rigid::RigidWorld (Bullet), reachable through fluid_system() and rigid_world() for what
// World does not wrap.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "fsi/errors.hpp"
#include "rigid/mesh.hpp"
#include "rigid/rigid_world.hpp"
#include "sph/fluid_system.hpp"

class btDiscreteDynamicsWorld;
class btRigidBody;

namespace fsi {

using Vec3 = Eigen::Vector3d;

// --- ids ---

// A handle to a thing of one kind in one World: its index, and the world's generation (every
// World gets its own, never 0), so that an id kept from another world is detected. A
// default-constructed id is null.
template <class Tag>
struct Id {
  std::uint32_t index = 0;
  std::uint32_t generation = 0;
  bool valid() const { return generation != 0; }
  friend bool operator==(const Id&, const Id&) = default;
};
using BodyId = Id<struct BodyTag>;
using WallId = Id<struct WallTag>;
using ProbeId = Id<struct ProbeTag>;
using JointId = Id<struct JointTag>;

// --- definitions ---

struct WorldDef {
  sph::FluidParams fluid;      // density, viscosity, equation of state
  // Numerics. solver.dx (the particle spacing, m) and solver.domain (the box particles must
  // stay in, with its periodic axes) are required; solver.body_force must be left zero: the
  // fluid's acceleration is gravity + fluid_body_force.
  sph::SolverSettings solver;
  Vec3 gravity = Vec3(0, 0, -9.81);   // fluid and bodies, m/s^2; ignored with bullet_world
                                      // (the Bullet world's gravity is used)
  Vec3 fluid_body_force = Vec3::Zero();  // extra acceleration of the fluid only (a channel's
                                         // driving pressure gradient), m/s^2
  // A Bullet world of the caller's (double precision) to attach to, or null for one of our own.
  // The caller keeps ownership of it and of its bodies and must keep it alive as long as the
  // World; World adds its own static wall boxes and bodies to it and removes them when it is
  // destroyed.
  btDiscreteDynamicsWorld* bullet_world = nullptr;
};

// A closed mesh file placed in the world by the pose of the file's frame.
struct MeshDef {
  std::string file;                                   // .obj or .stl
  double scale = 1.0;                                 // file units to m
  Vec3 position = Vec3::Zero();                       // origin of the file's frame, world, m
  rigid::Quat orientation = rigid::Quat::Identity();  // of the file's frame
  // Loaded: the mesh in its body frame and the file-to-body transform (fsi::load_mesh fills
  // it; World loads the file if it is empty).
  rigid::BodyFrameMesh body;
  Eigen::Isometry3d X_WM() const;
};
// Loads m.file into m.body, closed and in its body frame (with hull, its convex hull's);
// InputError naming the file if it cannot be read or is not closed.
void load_mesh(MeshDef& m, bool hull = false);

struct FluidBlockDef {
  std::string name{};  // empty: block0, block1, ...
  // A box filled on the lattice lo + (i + 1/2) dx, or (with `mesh`) the inside of a closed mesh
  // filled on the lattice (i + 1/2) dx at least half a spacing from its surface.
  Vec3 lo = Vec3::Zero(), hi = Vec3::Zero();  // m
  std::optional<MeshDef> mesh{};
  Vec3 velocity = Vec3::Zero();               // initial velocity, m/s
  bool hydrostatic = true;                    // start at the hydrostatic pressure below `surface`
  std::optional<double> surface{};            // free-surface height, m; none: the block's top
};

enum class WallType { Tank, Plane, SolidBox };

// Walls are BCE markers on the fluid's lattice, and (collide) static Bullet boxes of the
// markers' thickness behind the same surfaces, so that bodies rest where the fluid sees a wall.
struct WallDef {
  std::string name{};  // empty: wall0, wall1, ...
  WallType type = WallType::Tank;
  // Tank: the fluid region (no walls along periodic axes; open top unless closed_top). Solid
  // box: the solid. Plane: the extent over the two other axes. m.
  Vec3 lo = Vec3::Zero(), hi = Vec3::Zero();
  bool closed_top = false;                     // tank
  int axis = 2, side = 1;                      // plane: normal axis and sign (fluid on the +side)
  double offset = 0.0;                         // plane: the plane's coordinate along axis, m
  sph::BceApproach approach = sph::BceApproach::Adami;
  int layers = 0;                              // marker layers; 0: one kernel support
  Vec3 velocity = Vec3::Zero();                // sliding velocity of markers and boxes, m/s
  bool track_force = false;                    // sum the fluid force on it each step
  bool collide = true;                         // rigid bodies collide with it
  double friction = rigid::BodyDesc{}.friction;  // of its Bullet boxes
};

// A rigid body: its shape, mass, pose and motion (rigid::BodyDesc, whose fields are named
// BodyDef::density and so on in errors) and how it is coupled to the fluid.
struct BodyDef : rigid::BodyDesc {
  bool coupled = true;         // BCE markers on the body; false: a Bullet-only body
  sph::BceApproach approach = sph::BceApproach::Adami;
  int layers = 0;              // marker layers; 0: one kernel support
  // Fluid inside the body's surface is removed (true) or refused with an InputError (false).
  bool remove_overlap = true;
  // Iterations of the fluid's relaxation against the body's markers before the first step
  // (sph::FluidSystem::relax_fluid_near, the fluid within 4 spacings of its markers); 0: none. 400 lines a
  // sphere 8 spacings across (docs/VALIDATION.md, "Stokes drag").
  int relax_fluid = 0;
};

// A body of the caller's own Bullet world (attached with WorldDef::bullet_world), coupled to
// the fluid. Its collision shape is read from Bullet (box, sphere, cylinder, capsule about any
// axis); the caller keeps ownership of the btRigidBody.
struct BulletBodyDef {
  btRigidBody* body = nullptr;
  std::string name = "body";
  sph::BceApproach approach = sph::BceApproach::Adami;
  int layers = 0;
  bool remove_overlap = true;
};

struct JointDef {
  std::string name = "joint";
  rigid::JointKind kind = rigid::JointKind::Hinge;
  BodyId a;
  BodyId b;                           // null: the world
  Vec3 pivot = Vec3::Zero();          // world, m
  Vec3 axis = Vec3::UnitZ();          // world; hinge axis, slider direction
  std::optional<double> lower, upper; // limits, rad (hinge) or m (slider); none: free
};

enum class ProbeType { Point, Elevation, Front };

struct ProbeDef {
  std::string name = "probe";
  ProbeType type = ProbeType::Point;
  Vec3 position = Vec3::Zero();  // point: where; elevation: (x, y) of the vertical line, m
  int axis = 0, side = 1;        // front: the axis and direction the front advances along
  Vec3 lo = Vec3::Constant(-1e300), hi = Vec3::Constant(1e300);  // front, elevation: region, m
};

// --- state ---

// A body's centre-of-mass state at the fluid's time: Bullet's pose, and for coupled dynamic
// bodies the velocities synchronised from the leapfrog's half-step ones (v^{n+1/2} + dt/2
// a^{n+1}), so that fluid and body momenta add up.
struct BodyState {
  Vec3 position = Vec3::Zero();              // m
  rigid::Quat orientation = rigid::Quat::Identity();
  Vec3 velocity = Vec3::Zero();              // m/s
  Vec3 angular_velocity = Vec3::Zero();      // rad/s
};

// Fluid inside the solids (issue #8, "walls that hold"): the depth of each fluid centre beyond
// the surface of the walls and the coupled bodies. A wall's or body's first marker layer stands
// dx/2 inside its surface, so a centre deeper than that has entered the solid; one beyond all of
// a closed tank's or a plane wall's marker layers has gone through it (nothing holds it there
// any more). Fluid above an open tank's walls, or outside its plan beyond their thickness, has
// spilled over them and is in no solid (so an open tank's "through" is seen only while the
// fluid is still in its walls, as entered). A world whose fluid starts on or past a first
// marker layer is refused before its first step (InputError).
struct SolidEntries {
  std::size_t checked = 0;   // fluid particles looked at (owned by this process)
  std::size_t entered = 0;   // centres deeper than dx/2 in a wall or a coupled body (all processes)
  std::size_t through = 0;   // beyond every marker layer of a wall (all processes)
  double deepest = 0.0;      // the deepest centre beyond a surface, entered or not, m (0: none
                             // beyond one; over all processes)
  std::string deepest_in;    // the wall or body that holds it
  Vec3 deepest_at = Vec3::Zero();
};

struct ProbeReading {
  std::string quantity;  // pressure (Pa), vx, vy, vz (m/s), elevation (m), front (m)
  double value = 0.0;    // NaN where the probe sees no fluid
};

// Read-only views of the particle arrays (fluid and markers, in the solver's current order,
// which changes when the neighbour lists are rebuilt; kind[i] and id[i] say what each is).
struct ParticleView {
  std::size_t size = 0;
  const Vec3* position = nullptr;   // m
  const Vec3* velocity = nullptr;   // m/s (markers: the wall's or body's own velocity)
  const double* pressure = nullptr; // Pa
  const double* density = nullptr;  // kg/m^3
  const double* mass = nullptr;     // kg
  const sph::Kind* kind = nullptr;
  const sph::GroupIndex* group = nullptr;  // a marker's group, -1 for fluid (int16)
  const sph::ParticleId* id = nullptr;     // stable across reordering (uint32)
};

// The two-way coupling's state between steps, for checkpoints: the last coupled step (the next
// kick of a body is (dt_prev + dt)/2 of force), the fluid the bodies displaced, and each coupled
// body's velocities after the last step (a kinematic body's acceleration is their change).
struct CouplingState {
  double dt_prev = 0.0;  // s
  std::size_t removed = 0;
  std::vector<Vec3> v, w;  // m/s, rad/s, per coupled body in the order coupled
};

class World {
 public:
  explicit World(const WorldDef& def);
  // A world around a fluid built with the lower layer (sph::FluidSystem, with its fluid, walls
  // and settings, before its first step): def.fluid and def.solver are not used (the fluid's
  // own are), def.gravity (or def.bullet_world) is the bodies' gravity.
  World(std::unique_ptr<sph::FluidSystem> fluid, const WorldDef& def);
  ~World();
  World(World&&) noexcept;
  World& operator=(World&&) noexcept;
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  // --- building: fluid, walls and bodies before the first step; probes and motions any time ---
  // Returns the number of particles added.
  std::size_t add_fluid(const FluidBlockDef& d);
  WallId add_wall(const WallDef& d);
  BodyId add_body(const BodyDef& d);
  BodyId add_body(const BulletBodyDef& d);
  JointId add_joint(const JointDef& d);
  ProbeId add_probe(const ProbeDef& d);
  // A kinematic body's prescribed motion, starting now from its current state (including a
  // callback: rigid::KinematicMotion::callback).
  void set_motion(BodyId b, const rigid::KinematicMotion& m);

  // --- running ---
  // Validates the world and computes the first forces; step() does it if not done.
  void initialize();
  double step();                // one coupled step; returns dt, s
  void advance_to(double t);    // steps until time() is t (the last two share what is left)
  double time() const;          // s
  std::int64_t steps() const;

  // --- state ---
  BodyState body_state(BodyId b) const;
  Vec3 fluid_force(BodyId b) const;    // on the body, world frame, N (zero if not coupled)
  Vec3 fluid_torque(BodyId b) const;   // about its centre of mass, N m
  Vec3 wall_force(WallId w) const;     // fluid force on a wall with track_force, N
  Vec3 wall_torque(WallId w) const;    // about the wall group's origin, N m
  std::vector<ProbeReading> read_probe(ProbeId p) const;
  ParticleView particles() const;
  std::size_t fluid_count() const;
  std::size_t marker_count() const;
  std::size_t marker_count(BodyId b) const;
  // Fluid particles removed: inside bodies when they were added, and by the outflow policy.
  std::size_t fluid_removed_by_bodies() const;
  std::size_t fluid_removed_by_outflow() const;
  // The fluid inside walls and coupled bodies now (see SolidEntries): a pass over the fluid,
  // one distance query per particle and solid near it. With a domain decomposition every
  // process must call it (the counts are summed over them).
  SolidEntries fluid_in_solids() const;
  // How deep the point x (world frame) lies beyond the surfaces of the walls and coupled bodies,
  // m: > 0 inside one (the deepest of them; `in` its name), <= 0 in the fluid region.
  double solid_depth(const Vec3& x, std::string* in = nullptr) const;
  // Wall seconds spent in the coupling outside the fluid step (forces to Bullet, the Bullet
  // step, body states to the markers).
  double coupling_seconds() const;

  // --- what is in it ---
  int body_count() const;
  int wall_count() const;
  int probe_count() const;
  int joint_count() const;
  BodyId body(int index) const;  // in the order added
  WallId wall(int index) const;
  ProbeId probe(int index) const;
  JointId joint(int index) const;
  // By name (a scene's names): null if there is none.
  BodyId find_body(const std::string& name) const;
  WallId find_wall(const std::string& name) const;
  ProbeId find_probe(const std::string& name) const;
  JointId find_joint(const std::string& name) const;
  const std::string& name(BodyId b) const;
  const std::string& name(WallId w) const;
  const std::string& name(ProbeId p) const;
  const std::string& name(JointId j) const;
  const ProbeDef& probe_def(ProbeId p) const;
  // A body's shape in its body frame (sizes, kind, mesh), and whether it has markers.
  const rigid::BodyDesc& shape(BodyId b) const;
  bool coupled(BodyId b) const;
  // The marker group of a body or wall (sph::FluidSystem::group), and back: the body of a
  // group, null for walls.
  int group(BodyId b) const;
  int group(WallId w) const;
  BodyId body_of_group(int g) const;

  // --- the lower layers ---
  const WorldDef& def() const;
  sph::FluidSystem& fluid_system();
  const sph::FluidSystem& fluid_system() const;
  rigid::RigidWorld& rigid_world();
  const rigid::RigidWorld& rigid_world() const;
  rigid::BodyId rigid_id(BodyId b) const;
  btRigidBody* bullet_body(BodyId b) const;
  // The coupling's state (checkpoints, fsi/checkpoint.hpp).
  CouplingState coupling_state() const;
  void set_coupling_state(const CouplingState& s);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace fsi

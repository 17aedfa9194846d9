#include "fsi/world.hpp"

#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <mutex>
#include <sstream>
#include <utility>

#include "coupling.hpp"
#include "fsi/bce_sampling.hpp"
#include "probes.hpp"
#include "sph/walls.hpp"

namespace fsi {

namespace {

std::uint32_t next_generation() {
  static std::atomic<std::uint32_t> counter{0};
  std::uint32_t g = ++counter;
  if (g == 0) g = ++counter;  // 0 marks a null id
  return g;
}

std::string fmt(const Vec3& v) {
  std::ostringstream os;
  os.precision(9);
  os << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return os.str();
}

// The lower layers' errors as fsi::Errors. `context` names what was being done, for input
// errors whose message does not say it; the lower layers' structs are named as the fields of
// World's definitions that hold them (BodyDesc::density is BodyDef::density,
// SolverSettings::dx is WorldDef::solver.dx).
template <class F>
auto translated(const std::string& context, F&& f) {
  try {
    return f();
  } catch (const Error&) {
    throw;
  } catch (const sph::StateError& e) {
    throw StateError(e.what());
  } catch (const std::invalid_argument& e) {
    std::string m = e.what();
    const auto rename = [&m](const std::string& from, const std::string& to) {
      for (std::size_t k; (k = m.find(from)) != std::string::npos;) m.replace(k, from.size(), to);
    };
    rename("BodyDesc::", "BodyDef::");
    rename("FluidParams::", "WorldDef::fluid.");
    rename("SolverSettings::", "WorldDef::solver.");
    throw InputError(context.empty() ? m : context + ": " + m);
  }
}

}  // namespace

Eigen::Isometry3d MeshDef::X_WM() const {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = orientation.normalized().toRotationMatrix();
  X.translation() = position;
  return X;
}

void load_mesh(MeshDef& m, bool hull) {
  translated("", [&] {
    if (!(m.scale > 0.0))
      throw InputError("MeshDef::scale must be > 0, got " + std::to_string(m.scale));
    rigid::TriangleMesh mesh = rigid::load_mesh(m.file, m.scale);
    if (hull) mesh = rigid::convex_hull(mesh);
    rigid::require_closed(mesh);
    m.body = rigid::to_body_frame(mesh);
    return 0;
  });
}

namespace {

constexpr double kOutside = -std::numeric_limits<double>::infinity();

// x's depth into a tank's walls: how far it lies outside the fluid region along the worst
// walled axis (the markers fill the shell's edges and corners, so this is the depth into the
// lattice there too). Above an open tank's walls there is no wall; outside an open tank's plan
// beyond its walls' thickness is fluid that spilled over them, not in a wall. (A closed tank's
// fluid there, or any under the floor, has gone through.)
double tank_depth(const WallDef& d, const sph::Domain& dom, const Vec3& x, double thickness) {
  const bool open = !d.closed_top && !dom.periodic[2];
  if (open && x.z() > d.hi.z()) return kOutside;
  double depth = kOutside, plan = kOutside;  // plan: outside the tank's plan, along x or y
  for (int k = 0; k < 3; ++k) {
    if (dom.periodic[k]) continue;
    const double out = std::max(d.lo[k] - x[k], k != 2 || d.closed_top ? x[k] - d.hi[k] : kOutside);
    depth = std::max(depth, out);
    if (k != 2) plan = std::max(plan, out);
  }
  if (!open) return depth;
  if (plan > thickness) return kOutside;
  // In an open tank's side wall the fluid may also have come over the rim or down its outer
  // skin (spilled): the depth is from the nearest of the three surfaces, as the wall backstop
  // takes it (sph::solid_depth). A splash landing on the rim was counted 1.2 dx deep from the
  // inner face when it lay at the rim's surface.
  if (depth > 0.0 && plan > 0.0) depth = std::min({depth, d.hi.z() - x.z(), thickness - plan});
  return depth;
}

// x's depth behind a plane wall (fluid on its `side`), within its extent over the other axes.
double plane_depth(const WallDef& d, const sph::Domain& dom, const Vec3& x) {
  for (int k = 0; k < 3; ++k)
    if (k != d.axis && !dom.periodic[k] && !(x[k] >= d.lo[k] && x[k] <= d.hi[k])) return kOutside;
  return d.side > 0 ? d.offset - x[d.axis] : x[d.axis] - d.offset;
}

// x's depth inside a solid box: the distance to its nearest face (< 0 outside).
double box_depth(const Vec3& lo, const Vec3& hi, const Vec3& x) {
  double depth = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) depth = std::min({depth, x[k] - lo[k], hi[k] - x[k]});
  return depth;
}

// The same with some faces buried (in another wall, or past the domain's edge: a column on a
// tank's floor), as the fluid system's backstop takes it (sph::solid_depth): the distance to
// the nearest face that is not buried, the box reaching `seam` past each buried one (between a
// column's foot and the floor's first marker layer lies solid, not fluid); outside, <= 0.
double box_depth(const Vec3& lo, const Vec3& hi, const std::array<bool, 6>& buried, double seam, const Vec3& x) {
  double depth = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    const double below = x[k] - lo[k], above = hi[k] - x[k];
    if (!(below > (buried[2 * k] ? -seam : 0.0)) || !(above > (buried[2 * k + 1] ? -seam : 0.0)))
      return std::min(0.0, box_depth(lo, hi, x));  // outside: as far as the box alone has it
    if (!buried[2 * k]) depth = std::min(depth, below);
    if (!buried[2 * k + 1]) depth = std::min(depth, above);
  }
  return std::isinf(depth) ? box_depth(lo, hi, x) : depth;  // no face open: as the box alone has it
}

}  // namespace

struct World::Impl {
  struct Body {
    std::string name;
    rigid::BodyId rid;
    FsiBodyId fid;  // index -1: not coupled
    rigid::BodyDesc shape;
    int group = -1;
    int relax_fluid = 0;  // BodyDef::relax_fluid, done at the start
    Eigen::Quaterniond q_BS = Eigen::Quaterniond::Identity();  // the shape's frame in the body's
    mutable std::shared_ptr<const ShapeQuery> query;  // built at the first solid pass (build_queries)
  };
  struct Wall {
    std::string name;
    int group = -1;
    // Where its markers stand (the solid's counter, World::solid_depth): the definition, with
    // hi at the markers' extent (a whole number of spacings from lo, as the walls sample it),
    // and the markers' depth behind the surface, m.
    WallDef def{};
    double thickness = 0.0;
  };
  struct Joint {
    std::string name;
    rigid::JointId rid;
  };

  WorldDef def;
  std::uint32_t generation = next_generation();
  std::unique_ptr<rigid::RigidWorld> rigid;
  std::unique_ptr<sph::FluidSystem> fluid;
  std::unique_ptr<FsiSystem> fsi;
  std::vector<Body> bodies;
  std::vector<Wall> walls;
  std::vector<Joint> joints;
  std::vector<ProbeDef> probes;
  std::vector<int> group_body;  // per marker group: the body's index, -1 for walls
  std::size_t blocks = 0;

  template <class Tag>
  Id<Tag> make_id(std::size_t index) const {
    return Id<Tag>{static_cast<std::uint32_t>(index), generation};
  }
  // The index an id refers to; InputError for a null id, one of another world, or out of range.
  template <class Tag>
  std::size_t check(Id<Tag> id, std::size_t count, const char* kind) const {
    if (id.generation != generation || id.index >= count) {
      std::ostringstream os;
      os << kind << " must be one of this world's (generation " << generation << ", " << count
         << " of them), got ";
      if (!id.valid()) os << "a null id";
      else os << "index " << id.index << " of generation " << id.generation;
      throw InputError(os.str());
    }
    return id.index;
  }
  const Body& body(BodyId b) const { return bodies[check(b, bodies.size(), "BodyId")]; }
  BodyId insert(Body b) {
    start_checked = false;  // a new solid: look at the fluid again before the first step
    queries_built = false;
    if (b.group >= 0) {
      if (group_body.size() <= static_cast<std::size_t>(b.group)) group_body.resize(b.group + 1, -1);
      group_body[b.group] = static_cast<int>(bodies.size());
    }
    bodies.push_back(std::move(b));
    return make_id<BodyTag>(bodies.size() - 1);
  }
  static CouplingOptions coupling(sph::BceApproach approach, int layers, bool remove_overlap) {
    CouplingOptions o;
    o.approach = approach;
    o.layers = layers;
    o.remove_overlap = remove_overlap;
    return o;
  }
  const Wall& wall(WallId w) const { return walls[check(w, walls.size(), "WallId")]; }
  template <class Tag>
  Id<Tag> at_index(int index, std::size_t count, const char* kind) const {
    if (index < 0 || static_cast<std::size_t>(index) >= count)
      throw InputError(std::string(kind) + " index must be in [0, " + std::to_string(count) + "), got " +
                       std::to_string(index));
    return make_id<Tag>(index);
  }
  template <class Tag, class List>
  Id<Tag> by_name(const List& list, const std::string& name) const {
    for (std::size_t i = 0; i < list.size(); ++i)
      if (list[i].name == name) return make_id<Tag>(i);
    return {};
  }
  void require_unstepped(const std::string& what) const {
    if (fluid->step_count() > 0)
      throw InputError(what + " must be added before the first step, got it at step " +
                       std::to_string(fluid->step_count()));
  }
  // The Bullet box of a plane wall or solid box, [lo, hi] (static, or kinematic if it slides).
  void add_wall_box(const WallDef& w, const Vec3& lo, const Vec3& hi);
  std::size_t fill_mesh(const MeshDef& m, const Vec3& velocity, double& top);
  // The solids as they stand now, for a pass of deepest_solid: each wall's displacement since
  // the start (sliding walls) and each coupled body's pose (its shape's frame in the world's).
  struct SolidPoses {
    std::vector<Vec3> wall_shift;
    std::vector<std::array<bool, 6>> buried;  // per wall: a solid box's buried faces
    std::vector<Eigen::Quaterniond> q_WS;  // per body (unused for uncoupled ones)
    std::vector<Vec3> p_WS;
  };
  SolidPoses solid_poses() const;
  // Whether x lies in a fixed wall other than k, or out of the domain (a buried face's test).
  bool behind_wall(std::size_t k, const Vec3& x) const;
  // The deepest solid at x (World::solid_depth): its depth (-inf in none), and which (a wall's
  // index, or walls.size() plus a body's index).
  std::pair<double, std::size_t> deepest_solid(const SolidPoses& poses, const Vec3& x) const;
  // World::fluid_in_solids: fluid centres deeper than `entered_at` count as entered.
  SolidEntries solid_entries(double entered_at) const;
  // The coupled bodies' distance queries, built once (a mesh's search structures) on first use,
  // under a lock so that concurrent const queries may build them.
  void build_queries() const;
  mutable std::mutex query_mutex;
  mutable std::atomic<bool> queries_built{false};
  // Before the first step: no fluid may start on or past a wall's or body's first marker layer
  // (an InputError). Anything added before the first step makes it look again.
  void check_start();
  bool start_checked = false;
};

namespace {

sph::SolverSettings fluid_settings(const WorldDef& d, const Vec3& gravity) {
  if (!d.solver.body_force.isZero(0.0))
    throw InputError("WorldDef::solver.body_force must be (0, 0, 0) (set WorldDef::gravity and "
                     "WorldDef::fluid_body_force), got " + fmt(d.solver.body_force));
  sph::SolverSettings s = d.solver;
  s.body_force = gravity + d.fluid_body_force;
  return s;
}

Vec3 gravity_of(const WorldDef& d) {
  if (!d.bullet_world) return d.gravity;
  const btVector3 g = d.bullet_world->getGravity();
  return Vec3(g.x(), g.y(), g.z());
}

}  // namespace

World::World(const WorldDef& def) : impl_(std::make_unique<Impl>()) {
  Impl& w = *impl_;
  w.def = def;
  translated("", [&] {
    const Vec3 g = gravity_of(def);
    if (!g.allFinite()) throw InputError("WorldDef::gravity must be finite, got " + fmt(g));
    w.rigid = def.bullet_world ? std::make_unique<rigid::RigidWorld>(def.bullet_world)
                               : std::make_unique<rigid::RigidWorld>(g);
    w.fluid = std::make_unique<sph::FluidSystem>(def.fluid, fluid_settings(def, g));
    w.fsi = std::make_unique<FsiSystem>(*w.fluid, *w.rigid);
    return 0;
  });
}

World::World(std::unique_ptr<sph::FluidSystem> fluid, const WorldDef& def) : impl_(std::make_unique<Impl>()) {
  Impl& w = *impl_;
  if (!fluid) throw InputError("World: the fluid must not be null, got null");
  if (fluid->step_count() > 0)
    throw InputError("World: the fluid must not have been stepped, got one at step " +
                     std::to_string(fluid->step_count()));
  w.def = def;
  w.def.fluid = fluid->fluid();
  w.def.solver = fluid->settings();
  translated("", [&] {
    const Vec3 g = gravity_of(def);
    if (!g.allFinite()) throw InputError("WorldDef::gravity must be finite, got " + fmt(g));
    w.rigid = def.bullet_world ? std::make_unique<rigid::RigidWorld>(def.bullet_world)
                               : std::make_unique<rigid::RigidWorld>(g);
    w.fluid = std::move(fluid);
    w.fsi = std::make_unique<FsiSystem>(*w.fluid, *w.rigid);
    return 0;
  });
}

World::~World() = default;
World::World(World&&) noexcept = default;
World& World::operator=(World&&) noexcept = default;

std::size_t World::Impl::fill_mesh(const MeshDef& m, const Vec3& velocity, double& top) {
  rigid::BodyDesc shape;
  shape.shape = rigid::ShapeKind::Mesh;
  shape.mesh = m.body.mesh;
  const ShapeQuery q(shape);
  const Eigen::Isometry3d X_WB = m.X_WM() * m.body.X_MB;
  const Eigen::Isometry3d X_BW = X_WB.inverse();
  Eigen::AlignedBox3d box_W;
  for (const Vec3& v : m.body.mesh->vertices) box_W.extend(X_WB * v);
  const double dx = fluid->dx();
  // The world lattice (i + 1/2) dx, the points at least half a spacing inside the surface.
  const Eigen::Array3d lo = (box_W.min().array() / dx - 0.5).floor(), hi = (box_W.max().array() / dx - 0.5).ceil();
  top = -std::numeric_limits<double>::infinity();
  std::size_t added = 0;
  for (double k = lo.z(); k <= hi.z(); ++k)
    for (double j = lo.y(); j <= hi.y(); ++j)
      for (double i = lo.x(); i <= hi.x(); ++i) {
        const Vec3 x_W = dx * Vec3(i + 0.5, j + 0.5, k + 0.5);
        if (!(q.signed_distance(X_BW * x_W) <= -0.5 * dx * (1.0 - 1e-9))) continue;
        fluid->add_fluid(x_W, velocity, fluid->fluid().rho0);
        top = std::max(top, x_W.z() + 0.5 * dx);
        ++added;
      }
  if (added == 0)
    throw InputError("the mesh " + m.file + " must hold a lattice point half a spacing (" +
                     std::to_string(0.5 * dx) + " m) inside it, got none");
  return added;
}

std::size_t World::add_fluid(const FluidBlockDef& d) {
  Impl& w = *impl_;
  const std::string name = d.name.empty() ? "block" + std::to_string(w.blocks) : d.name;
  w.require_unstepped("fluid block '" + name + "'");
  return translated("fluid block '" + name + "'", [&] {
    sph::FluidSystem& fl = *w.fluid;
    const std::size_t first = fl.particles().size();
    double top = d.hi.z();
    std::size_t added = 0;
    if (d.mesh) {
      if (!d.mesh->body.mesh) {
        MeshDef m = *d.mesh;
        load_mesh(m);
        added = w.fill_mesh(m, d.velocity, top);
      } else {
        added = w.fill_mesh(*d.mesh, d.velocity, top);
      }
    } else {
      added = fl.add_fluid_box(d.lo, d.hi, d.velocity);
    }
    ++w.blocks;
    w.start_checked = false;
    // Each block at its own hydrostatic pressure (not with a gravity ramp: the fluid then starts
    // weightless).
    const double g = -fl.settings().body_force.z();
    if (!d.hydrostatic || fl.settings().body_force_ramp > 0.0 || g <= 0.0) return added;
    const double surface = d.surface.value_or(top);
    auto& ps = fl.particles();
    const double dx = fl.dx();
    for (std::size_t k = first; k < ps.size(); ++k) {
      const double p = fl.fluid().rho0 * g * (surface - ps.pos[k].z());
      ps.rho[k] = fl.eos().density(p);
      ps.p[k] = fl.eos().pressure(ps.rho[k]);
      ps.mass[k] = ps.rho[k] * dx * dx * dx;
    }
    return added;
  });
}

void World::Impl::add_wall_box(const WallDef& w, const Vec3& lo, const Vec3& hi) {
  rigid->add_body(wall_box(w.name, lo, hi, w.friction, w.velocity, fluid->settings().domain));
}

WallId World::add_wall(const WallDef& def) {
  Impl& w = *impl_;
  WallDef d = def;
  if (d.name.empty()) d.name = "wall" + std::to_string(w.walls.size());
  w.require_unstepped("wall '" + d.name + "'");
  // Where the markers end: hi snapped to the whole spacings the walls sample from lo (along a
  // plane's normal its slab is set by offset and layers instead).
  const double dx = w.fluid->dx();
  Vec3 marker_hi = d.hi;
  for (int a = 0; a < 3; ++a)
    if (d.type != WallType::Plane || a != d.axis) marker_hi[a] = sph::marker_extent(d.lo[a], d.hi[a], dx);
  // The markers' depth behind the surface (its Bullet slab for a plane).
  const double depth = sph::marker_layers(*w.fluid, d.layers) * dx;
  const int group = translated("", [&] {
    if (d.layers < 0) throw InputError("WallDef::layers must be >= 0, got " + std::to_string(d.layers));
    sph::FluidSystem& fl = *w.fluid;
    sph::WallOptions o;
    o.name = d.name;
    o.approach = d.approach;
    o.layers = d.layers;
    o.velocity = d.velocity;
    o.track_force = d.track_force;
    switch (d.type) {
      case WallType::Tank:
        return d.collide ? w.fsi->add_tank(d.lo, d.hi, d.closed_top, o, d.friction)
                         : sph::add_tank(fl, d.lo, d.hi, d.closed_top, o);
      case WallType::Plane: {
        const int g = sph::add_plane_wall(fl, d.axis, d.side, d.offset, d.lo, d.hi, o);
        if (!d.collide) return g;
        Vec3 lo = d.lo, hi = d.hi;
        lo[d.axis] = d.side > 0 ? d.offset - depth : d.offset;
        hi[d.axis] = d.side > 0 ? d.offset : d.offset + depth;
        w.add_wall_box(d, lo, hi);
        return g;
      }
      case WallType::SolidBox: {
        const int g = sph::add_solid_box(fl, d.lo, d.hi, o);
        // As a body does, the box takes out the fluid inside it (where its markers go), once
        // the box is known to be valid: a refused box leaves the fluid as it was.
        fl.remove_fluid_if([&](const Vec3& x) { return box_depth(d.lo, marker_hi, x) > 1e-9 * dx; });
        if (d.collide) w.add_wall_box(d, d.lo, d.hi);
        return g;
      }
    }
    throw InputError("WallDef::type must be Tank, Plane or SolidBox, got " +
                     std::to_string(static_cast<int>(d.type)));
  });
  Impl::Wall rec{d.name, group, d, 0.0};
  rec.thickness = depth;
  rec.def.hi = marker_hi;
  w.walls.push_back(std::move(rec));
  w.start_checked = false;
  return w.make_id<WallTag>(w.walls.size() - 1);
}

BodyId World::add_body(const BodyDef& d) {
  Impl& w = *impl_;
  if (d.coupled) w.require_unstepped("body '" + d.name + "'");
  Impl::Body b;
  b.name = d.name;
  b.shape = d;
  translated("", [&] {
    if (d.layers < 0) throw InputError("BodyDef::layers must be >= 0, got " + std::to_string(d.layers));
    if (d.relax_fluid < 0)
      throw InputError("BodyDef::relax_fluid must be >= 0 iterations, got " + std::to_string(d.relax_fluid));
    if (d.relax_fluid > 0 && !d.coupled)
      throw InputError("BodyDef::relax_fluid needs a coupled body (its markers), got relax_fluid " +
                       std::to_string(d.relax_fluid) + " with coupled false");
    b.relax_fluid = d.relax_fluid;
    b.rid = w.rigid->add_body(d);
    if (d.coupled) {
      try {
        b.fid = w.fsi->add_body(b.rid, d, Impl::coupling(d.approach, d.layers, d.remove_overlap));
      } catch (...) {
        w.rigid->remove_last_body(b.rid);  // refused: nothing of the body is left behind
        throw;
      }
      b.group = w.fsi->group(b.fid);
    }
    return 0;
  });
  return w.insert(std::move(b));
}

BodyId World::add_body(const BulletBodyDef& d) {
  Impl& w = *impl_;
  w.require_unstepped("body '" + d.name + "'");
  if (!w.def.bullet_world)
    throw InputError("BulletBodyDef '" + d.name + "' needs a world attached to a Bullet world of "
                     "the caller's (WorldDef::bullet_world must not be null), got null");
  if (!d.body) throw InputError("BulletBodyDef::body must not be null, got null (body '" + d.name + "')");
  Impl::Body b;
  b.name = d.name;
  translated("", [&] {
    if (d.layers < 0) throw InputError("BulletBodyDef::layers must be >= 0, got " + std::to_string(d.layers));
    b.fid = w.fsi->add_body(d.body, d.name, Impl::coupling(d.approach, d.layers, d.remove_overlap));
    b.rid = w.fsi->rigid_id(b.fid);
    b.group = w.fsi->group(b.fid);
    const rigid::RigidWorld::ShapeOf shape = w.rigid->shape_of(b.rid);
    b.shape = shape.desc;
    b.q_BS = shape.q_BS;
    return 0;
  });
  return w.insert(std::move(b));
}

JointId World::add_joint(const JointDef& d) {
  Impl& w = *impl_;
  rigid::JointDesc j;
  j.name = d.name;
  j.kind = d.kind;
  j.a = w.body(d.a).rid;
  if (d.b.valid()) j.b = w.body(d.b).rid;
  j.pivot = d.pivot;
  j.axis = d.axis;
  if (d.lower.has_value() != d.upper.has_value())
    throw InputError("JointDef::lower and JointDef::upper must be given together, got only " +
                     std::string(d.lower ? "lower" : "upper") + " (joint '" + d.name + "')");
  if (d.lower) {
    j.lower = *d.lower;
    j.upper = *d.upper;
  }
  const rigid::JointId id = translated("", [&] { return w.rigid->add_joint(j); });
  w.joints.push_back({d.name, id});
  return w.make_id<JointTag>(w.joints.size() - 1);
}

ProbeId World::add_probe(const ProbeDef& d) {
  Impl& w = *impl_;
  if (d.axis < 0 || d.axis > 2)
    throw InputError("ProbeDef::axis must be 0, 1 or 2, got " + std::to_string(d.axis) + " (probe '" + d.name + "')");
  if (d.side != 1 && d.side != -1)
    throw InputError("ProbeDef::side must be +1 or -1, got " + std::to_string(d.side) + " (probe '" + d.name + "')");
  w.probes.push_back(d);
  return w.make_id<ProbeTag>(w.probes.size() - 1);
}

void World::set_motion(BodyId b, const rigid::KinematicMotion& m) {
  const Impl::Body& body = impl_->body(b);
  translated("", [&] {
    impl_->rigid->set_motion(body.rid, m);
    return 0;
  });
}

void World::Impl::check_start() {
  if (start_checked || fluid->step_count() > 0) return;  // a restored run started long ago
  for (Body& b : bodies)
    if (b.relax_fluid > 0) {
      fluid->relax_fluid_near(b.group, b.relax_fluid);
      b.relax_fluid = 0;  // once
    }
  // On the first layer's plane counts too: fluid on the lattice that overlaps a wall stands on
  // its markers, exactly half a spacing in.
  const SolidEntries e = solid_entries(0.5 * fluid->dx() * (1.0 - 1e-6));
  if (e.entered == 0) {
    start_checked = true;
    return;
  }
  std::ostringstream os;
  os << "fluid must not start inside a wall or body, got " << e.entered
     << " fluid particles on or past the first marker layer (half a spacing inside the surface); the deepest "
     << e.deepest / fluid->dx() << " spacings inside '" << e.deepest_in << "' at " << fmt(e.deepest_at)
     << " m (move the fluid block or the solid)";
  throw InputError(os.str());
}

void World::initialize() {
  translated("", [&] {
    impl_->check_start();
    impl_->fluid->initialize();
    return 0;
  });
}

double World::step() {
  return translated("", [&] {
    impl_->check_start();
    return impl_->fsi->step();
  });
}

void World::advance_to(double t) {
  if (!std::isfinite(t)) throw InputError("advance_to: the time must be finite, got " + std::to_string(t));
  translated("", [&] {
    impl_->check_start();
    impl_->fsi->advance_to(t);
    return 0;
  });
}

CouplingState World::coupling_state() const { return impl_->fsi->state(); }
void World::set_coupling_state(const CouplingState& s) {
  translated("", [&] {
    impl_->fsi->set_state(s);
    return 0;
  });
}

double World::time() const { return impl_->fluid->time(); }
std::int64_t World::steps() const { return impl_->fluid->step_count(); }

BodyState World::body_state(BodyId id) const {
  const Impl::Body& b = impl_->body(id);
  const rigid::BodyState s = b.fid.index >= 0 ? impl_->fsi->body_state(b.fid) : impl_->rigid->state(b.rid);
  return BodyState{s.position, s.orientation, s.velocity, s.angular_velocity};
}

Vec3 World::fluid_force(BodyId id) const {
  const Impl::Body& b = impl_->body(id);
  return b.group >= 0 ? impl_->fluid->group(b.group).force : Vec3::Zero();
}
Vec3 World::fluid_torque(BodyId id) const {
  const Impl::Body& b = impl_->body(id);
  return b.group >= 0 ? impl_->fluid->group(b.group).torque : Vec3::Zero();
}

Vec3 World::wall_force(WallId id) const {
  const sph::BoundaryGroup& g = impl_->fluid->group(impl_->wall(id).group);
  if (!g.track_force())
    throw InputError("wall '" + g.name() + "' must have WallDef::track_force set for its force, got false");
  return g.force;
}
Vec3 World::wall_torque(WallId id) const {
  const sph::BoundaryGroup& g = impl_->fluid->group(impl_->wall(id).group);
  if (!g.track_force())
    throw InputError("wall '" + g.name() + "' must have WallDef::track_force set for its torque, got false");
  return g.torque;
}

std::vector<ProbeReading> World::read_probe(ProbeId p) const {
  return fsi::read_probe(*impl_->fluid, probe_def(p));
}

ParticleView World::particles() const {
  const sph::ParticleSet& ps = impl_->fluid->particles();
  ParticleView v;
  v.size = ps.size();
  v.position = ps.pos.data();
  v.velocity = ps.vel.data();
  v.pressure = ps.p.data();
  v.density = ps.rho.data();
  v.mass = ps.mass.data();
  v.kind = ps.kind.data();
  v.group = ps.group.data();
  v.id = ps.id.data();
  return v;
}

std::size_t World::fluid_count() const { return impl_->fluid->fluid_count(); }
std::size_t World::marker_count() const { return impl_->fluid->marker_count(); }
std::size_t World::marker_count(BodyId b) const {
  const Impl::Body& body = impl_->body(b);
  return body.group >= 0 ? impl_->fluid->group(body.group).markers : 0;
}
std::size_t World::fluid_removed_by_bodies() const { return impl_->fsi->removed_fluid(); }
std::size_t World::fluid_removed_by_outflow() const { return impl_->fluid->removed_total(); }
double World::coupling_seconds() const { return impl_->fsi->coupling_seconds(); }

double World::solid_depth(const Vec3& x, std::string* in) const {
  const Impl& w = *impl_;
  const auto [depth, which] = w.deepest_solid(w.solid_poses(), x);
  if (in && depth > 0.0)
    *in = which < w.walls.size() ? w.walls[which].name : w.bodies[which - w.walls.size()].name;
  return depth;
}

World::Impl::SolidPoses World::Impl::solid_poses() const {
  build_queries();
  SolidPoses poses;
  const double t = fluid->time();
  for (const Wall& wall : walls) poses.wall_shift.push_back(wall.def.velocity * t);
  // A solid box's face is buried when the point half a spacing past its middle lies in another
  // fixed wall or out of the domain, as the fluid system's backstop takes it.
  const double half = 0.5 * fluid->dx();
  poses.buried.assign(walls.size(), std::array<bool, 6>{});
  for (std::size_t k = 0; k < walls.size(); ++k) {
    const WallDef& d = walls[k].def;
    if (d.type != WallType::SolidBox) continue;
    for (int face = 0; face < 6; ++face) {
      const int a = face / 2;
      Vec3 p = 0.5 * (d.lo + d.hi);
      p[a] = face % 2 == 0 ? d.lo[a] - half : d.hi[a] + half;
      poses.buried[k][face] = behind_wall(k, p + poses.wall_shift[k]);
    }
  }
  for (const Body& b : bodies) {
    const rigid::BodyState s = b.fid.index >= 0 ? fsi->body_state(b.fid)
                               : b.group >= 0   ? rigid->state(b.rid)
                                                : rigid::BodyState{};
    poses.q_WS.push_back(s.orientation * b.q_BS);
    poses.p_WS.push_back(s.position);
  }
  return poses;
}

bool World::Impl::behind_wall(std::size_t k, const Vec3& x) const {
  const sph::Domain& dom = fluid->settings().domain;
  for (int a = 0; a < 3; ++a)
    if (!dom.periodic[a] && (x[a] < dom.lo[a] || x[a] > dom.hi[a])) return true;
  for (std::size_t o = 0; o < walls.size(); ++o) {
    const WallDef& e = walls[o].def;
    if (o == k || e.velocity != Vec3::Zero()) continue;  // a sliding wall may leave: it buries nothing
    const bool in = e.type == WallType::Tank    ? tank_depth(e, dom, x, walls[o].thickness) > 0.0
                    : e.type == WallType::Plane ? plane_depth(e, dom, x) > 0.0
                                                : box_depth(e.lo, e.hi, x) > 0.0;
    if (in) return true;
  }
  return false;
}

std::pair<double, std::size_t> World::Impl::deepest_solid(const SolidPoses& poses, const Vec3& x) const {
  const Impl& w = *this;
  const sph::Domain& dom = w.fluid->settings().domain;
  double deepest = kOutside;
  std::size_t which = 0;
  const auto take = [&](double depth, std::size_t k) {
    if (depth > deepest) {
      deepest = depth;
      which = k;
    }
  };
  const Vec3 period = dom.hi - dom.lo;
  // r less whole periods along the periodic axes: the nearest image of a separation.
  const auto nearest_image = [&](Vec3 r) {
    for (int a = 0; a < 3; ++a)
      if (dom.periodic[a]) r[a] -= period[a] * std::round(r[a] / period[a]);
    return r;
  };
  for (std::size_t k = 0; k < w.walls.size(); ++k) {
    const WallDef& d = w.walls[k].def;
    // A sliding wall has moved with its markers: x in the wall's frame at its start (a box
    // along a periodic axis: its nearest image; planes and tanks ignore periodic axes).
    const Vec3& shift = poses.wall_shift[k];
    switch (d.type) {
      case WallType::Tank: take(tank_depth(d, dom, x - shift, w.walls[k].thickness), k); break;
      case WallType::Plane: take(plane_depth(d, dom, x - shift), k); break;
      case WallType::SolidBox: {
        const Vec3 centre = 0.5 * (d.lo + d.hi);
        const Vec3 xl = centre + nearest_image(x - shift - centre);
        // From its open faces (outside: as the box alone has it); in the seam past a buried
        // face only where the wall that buries it is behind (not under an overhang, nor in a
        // gap before a wall).
        const double open = box_depth(d.lo, d.hi, poses.buried[k], 0.5 * w.fluid->dx(), xl);
        if (open > 0.0 && !(box_depth(d.lo, d.hi, xl) > 0.0) && !w.behind_wall(k, x))
          take(box_depth(d.lo, d.hi, xl), k);
        else
          take(open, k);
        break;
      }
    }
  }
  for (std::size_t k = 0; k < w.bodies.size(); ++k) {
    const Body& b = w.bodies[k];
    if (b.group < 0) continue;  // a Bullet-only body keeps no fluid out
    const Vec3 r = nearest_image(x - poses.p_WS[k]);
    const Vec3 x_S = poses.q_WS[k].conjugate() * r;  // in the shape's frame
    if (!b.query->bounds().contains(x_S)) continue;
    take(-b.query->signed_distance(x_S), w.walls.size() + k);
  }
  return {deepest, which};
}

void World::Impl::build_queries() const {
  if (queries_built.load(std::memory_order_acquire)) return;
  const std::lock_guard<std::mutex> lock(query_mutex);
  for (const Body& b : bodies)
    if (b.group >= 0 && !b.query) b.query = std::make_shared<const ShapeQuery>(b.shape);
  queries_built.store(true, std::memory_order_release);
}

SolidEntries World::Impl::solid_entries(double entered_at) const {
  const Impl& w = *this;
  const sph::FluidSystem& f = *w.fluid;
  const auto& ps = f.particles();
  SolidEntries e;
  std::int64_t entered = 0, through = 0;
  const SolidPoses poses = solid_poses();
  for (std::size_t i = 0; i < ps.size(); ++i) {
    if (ps.kind[i] != sph::Kind::Fluid || !f.owned(i)) continue;
    ++e.checked;
    const auto [depth, which] = w.deepest_solid(poses, ps.pos[i]);
    if (!(depth > 0.0)) continue;  // in the fluid region
    const bool wall = which < w.walls.size();
    if (depth > e.deepest) {  // the deepest beyond a surface, entered or not
      e.deepest = depth;
      e.deepest_in = wall ? w.walls[which].name : w.bodies[which - w.walls.size()].name;
      e.deepest_at = ps.pos[i];
    }
    if (!(depth > entered_at)) continue;
    ++entered;
    // Beyond every marker layer of a tank or plane wall (a solid box and a body are filled).
    if (wall && w.walls[which].def.type != WallType::SolidBox && depth > w.walls[which].thickness) ++through;
  }
  if (sph::Partition* part = f.partition()) {
    entered = part->sum(entered);
    through = part->sum(through);
    // The deepest over the processes: each one's deepest, its place and its solid, gathered
    // (a record of four doubles and the name), and the deepest taken (the lowest rank's on a tie).
    std::vector<std::byte> mine(4 * sizeof(double) + e.deepest_in.size() + 1);
    const double rec[4] = {e.deepest, e.deepest_at.x(), e.deepest_at.y(), e.deepest_at.z()};
    std::memcpy(mine.data(), rec, sizeof rec);
    std::memcpy(mine.data() + sizeof rec, e.deepest_in.c_str(), e.deepest_in.size() + 1);
    part->gather_all(mine);
    e.deepest = 0.0;
    e.deepest_in.clear();
    e.deepest_at = Vec3::Zero();
    for (std::size_t at = 0; at < mine.size();) {
      double r[4];
      std::memcpy(r, mine.data() + at, sizeof r);
      const char* name = reinterpret_cast<const char*>(mine.data() + at + sizeof r);
      const std::size_t len = std::strlen(name);
      if (r[0] > e.deepest) {
        e.deepest = r[0];
        e.deepest_at = Vec3(r[1], r[2], r[3]);
        e.deepest_in.assign(name, len);
      }
      at += sizeof r + len + 1;
    }
  }
  e.entered = static_cast<std::size_t>(entered);
  e.through = static_cast<std::size_t>(through);
  return e;
}

SolidEntries World::fluid_in_solids() const { return impl_->solid_entries(0.5 * impl_->fluid->dx()); }

int World::body_count() const { return static_cast<int>(impl_->bodies.size()); }
int World::wall_count() const { return static_cast<int>(impl_->walls.size()); }
int World::probe_count() const { return static_cast<int>(impl_->probes.size()); }
int World::joint_count() const { return static_cast<int>(impl_->joints.size()); }


BodyId World::body(int i) const { return impl_->at_index<BodyTag>(i, impl_->bodies.size(), "body"); }
WallId World::wall(int i) const { return impl_->at_index<WallTag>(i, impl_->walls.size(), "wall"); }
ProbeId World::probe(int i) const { return impl_->at_index<ProbeTag>(i, impl_->probes.size(), "probe"); }
JointId World::joint(int i) const { return impl_->at_index<JointTag>(i, impl_->joints.size(), "joint"); }
BodyId World::find_body(const std::string& n) const { return impl_->by_name<BodyTag>(impl_->bodies, n); }
WallId World::find_wall(const std::string& n) const { return impl_->by_name<WallTag>(impl_->walls, n); }
ProbeId World::find_probe(const std::string& n) const { return impl_->by_name<ProbeTag>(impl_->probes, n); }
JointId World::find_joint(const std::string& n) const { return impl_->by_name<JointTag>(impl_->joints, n); }

const std::string& World::name(BodyId b) const { return impl_->body(b).name; }
const std::string& World::name(WallId w) const { return impl_->wall(w).name; }
const std::string& World::name(ProbeId p) const { return probe_def(p).name; }
const std::string& World::name(JointId j) const {
  return impl_->joints[impl_->check(j, impl_->joints.size(), "JointId")].name;
}
const ProbeDef& World::probe_def(ProbeId p) const {
  return impl_->probes[impl_->check(p, impl_->probes.size(), "ProbeId")];
}
const rigid::BodyDesc& World::shape(BodyId b) const { return impl_->body(b).shape; }
bool World::coupled(BodyId b) const { return impl_->body(b).group >= 0; }
int World::group(BodyId b) const { return impl_->body(b).group; }
int World::group(WallId w) const { return impl_->wall(w).group; }
BodyId World::body_of_group(int g) const {
  const std::vector<int>& gb = impl_->group_body;
  if (g < 0 || static_cast<std::size_t>(g) >= gb.size() || gb[g] < 0) return {};
  return impl_->make_id<BodyTag>(gb[g]);
}

const WorldDef& World::def() const { return impl_->def; }
sph::FluidSystem& World::fluid_system() { return *impl_->fluid; }
const sph::FluidSystem& World::fluid_system() const { return *impl_->fluid; }
rigid::RigidWorld& World::rigid_world() { return *impl_->rigid; }
const rigid::RigidWorld& World::rigid_world() const { return *impl_->rigid; }
rigid::BodyId World::rigid_id(BodyId b) const { return impl_->body(b).rid; }
btRigidBody* World::bullet_body(BodyId b) const { return impl_->rigid->bullet_body(impl_->body(b).rid); }

}  // namespace fsi

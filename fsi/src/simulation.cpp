#include "fsi/simulation.hpp"

#include <cmath>
#include <limits>
#include <numbers>

#include "sph/walls.hpp"

namespace fsi {

namespace {

// Runs f; an input error it throws is re-thrown naming the scene entry it came from.
template <class F>
auto at(const std::string& path, F&& f) {
  try {
    return f();
  } catch (const SceneError&) {
    throw;
  } catch (const std::invalid_argument& e) {
    throw SceneError(path + ": " + e.what());
  }
}

std::string item(const char* key, std::size_t i) { return std::string(key) + "[" + std::to_string(i) + "]"; }

}  // namespace

Simulation::Simulation(const Scene& scene) : scene_(scene) { build(); }
Simulation::~Simulation() = default;

void Simulation::add_wall_box(const WallSpec& w, Vec3 lo, Vec3 hi) {
  // Bullet is not periodic: along a periodic axis the box spans the domain three times over.
  const sph::Domain& dom = scene_.solver.domain;
  for (int a = 0; a < 3; ++a)
    if (dom.periodic[a]) {
      const double L = dom.hi[a] - dom.lo[a];
      lo[a] = dom.lo[a] - L;
      hi[a] = dom.hi[a] + L;
    }
  rigid::BodyDesc d;
  d.name = w.name;
  d.shape = rigid::ShapeKind::Box;
  d.half_extents = 0.5 * (hi - lo);
  d.position = 0.5 * (hi + lo);
  d.friction = w.friction;
  d.motion = rigid::Motion::Static;
  if (w.velocity.squaredNorm() > 0.0) {  // a sliding wall: the box slides with the markers
    d.motion = rigid::Motion::Kinematic;
    d.kinematic = rigid::KinematicMotion::linear(w.velocity);
  }
  rigid_->add_body(d);
}

double Simulation::fill_mesh(const MeshSpec& m, const Vec3& velocity) {
  rigid::BodyDesc shape;
  shape.shape = rigid::ShapeKind::Mesh;
  shape.mesh = m.body.mesh;
  const ShapeQuery q(shape);
  const Eigen::Isometry3d X_WB = m.X_WM() * m.body.X_MB;
  const Eigen::Isometry3d X_BW = X_WB.inverse();
  Eigen::AlignedBox3d box_W;
  for (const Vec3& v : m.body.mesh->vertices) box_W.extend(X_WB * v);
  const double dx = fluid_->dx();
  // The world lattice (i + 1/2) dx, the points at least half a spacing inside the surface.
  const Eigen::Array3d lo = (box_W.min().array() / dx - 0.5).floor(), hi = (box_W.max().array() / dx - 0.5).ceil();
  double top = -std::numeric_limits<double>::infinity();
  std::size_t added = 0;
  for (double k = lo.z(); k <= hi.z(); ++k)
    for (double j = lo.y(); j <= hi.y(); ++j)
      for (double i = lo.x(); i <= hi.x(); ++i) {
        const Vec3 x_W = dx * Vec3(i + 0.5, j + 0.5, k + 0.5);
        if (!(q.signed_distance(X_BW * x_W) <= -0.5 * dx * (1.0 - 1e-9))) continue;
        fluid_->add_fluid(x_W, velocity, scene_.fluid.rho0);
        top = std::max(top, x_W.z() + 0.5 * dx);
        ++added;
      }
  if (added == 0)
    throw SceneError("the mesh " + m.file + " holds no lattice point half a spacing (" +
                     std::to_string(0.5 * dx) + " m) inside it");
  return top;
}

void Simulation::build() {
  const Scene& s = scene_;
  fluid_ = at("solver", [&] { return std::make_unique<sph::FluidSystem>(s.fluid, s.solver); });
  rigid_ = std::make_unique<rigid::RigidWorld>(s.gravity);
  fsi_ = std::make_unique<FsiSystem>(*fluid_, *rigid_);
  sph::FluidSystem& fl = *fluid_;
  const double dx = fl.dx();

  // Fluid, each block at its own hydrostatic pressure (not with a gravity ramp: the fluid then
  // starts weightless).
  const double g = -s.solver.body_force.z();
  for (std::size_t i = 0; i < s.fluid_blocks.size(); ++i) {
    const FluidBlockSpec& b = s.fluid_blocks[i];
    const std::size_t first = fl.particles().size();
    double top = b.hi.z();
    if (b.mesh) {
      top = at(item("fluid_blocks", i), [&] { return fill_mesh(*b.mesh, b.velocity); });
    } else {
      at(item("fluid_blocks", i), [&] { return fl.add_fluid_box(b.lo, b.hi, b.velocity); });
    }
    if (!b.hydrostatic || s.solver.body_force_ramp > 0.0 || g <= 0.0) continue;
    const double surface = b.surface.value_or(top);
    auto& ps = fl.particles();
    for (std::size_t k = first; k < ps.size(); ++k) {
      const double p = s.fluid.rho0 * g * (surface - ps.pos[k].z());
      ps.rho[k] = fl.eos().density(p);
      ps.p[k] = fl.eos().pressure(ps.rho[k]);
      ps.mass[k] = ps.rho[k] * dx * dx * dx;
    }
  }

  // Walls: markers for the fluid, and static Bullet boxes (the marker slabs) for the bodies.
  for (std::size_t i = 0; i < s.walls.size(); ++i) {
    const WallSpec& w = s.walls[i];
    sph::WallOptions o;
    o.name = w.name;
    o.approach = w.approach;
    o.layers = w.layers;
    o.velocity = w.velocity;
    o.track_force = w.track_force;
    const std::string path = item("walls", i);
    const double depth = (w.layers > 0 ? w.layers : sph::layers_for_support(fl)) * dx;
    int g_index = -1;
    switch (w.type) {
      case WallType::Tank:
        g_index = at(path, [&] {
          return w.collide ? fsi_->add_tank(w.lo, w.hi, w.closed_top, o, w.friction)
                           : sph::add_tank(fl, w.lo, w.hi, w.closed_top, o);
        });
        break;
      case WallType::Plane: {
        g_index = at(path, [&] { return sph::add_plane_wall(fl, w.axis, w.side, w.offset, w.lo, w.hi, o); });
        if (!w.collide) break;
        Vec3 lo = w.lo, hi = w.hi;
        lo[w.axis] = w.side > 0 ? w.offset - depth : w.offset;
        hi[w.axis] = w.side > 0 ? w.offset : w.offset + depth;
        add_wall_box(w, lo, hi);
        break;
      }
      case WallType::SolidBox:
        g_index = at(path, [&] { return sph::add_solid_box(fl, w.lo, w.hi, o); });
        if (w.collide) add_wall_box(w, w.lo, w.hi);
        break;
    }
    wall_groups_.push_back(g_index);
  }

  // Bodies.
  for (std::size_t i = 0; i < s.bodies.size(); ++i) {
    const BodySpec& b = s.bodies[i];
    const std::string path = item("bodies", i);
    Body body;
    body.id = at(path, [&] { return rigid_->add_body(b.desc); });
    if (b.coupled) body.fsi = at(path, [&] { return fsi_->add_body(body.id, b.desc, b.coupling); });
    bodies_.push_back(body);
  }
  for (std::size_t i = 0; i < s.joints.size(); ++i) {
    const JointSpec& j = s.joints[i];
    rigid::JointDesc d;
    d.name = j.name;
    d.kind = j.type;
    d.a = bodies_.at(s.body_index(j.a)).id;
    if (!j.b.empty()) d.b = bodies_.at(s.body_index(j.b)).id;
    d.pivot = j.pivot;
    d.axis = j.axis;
    if (j.lower) {
      d.lower = *j.lower;
      d.upper = *j.upper;
    }
    at(item("joints", i), [&] { return rigid_->add_joint(d); });
  }

  group_body_.assign(fl.group_count(), -1);
  for (int i = 0; i < body_count(); ++i)
    if (coupled(i)) group_body_[fsi_->group(bodies_[i].fsi)] = i;
  at("the scene", [&] {
    fl.initialize();
    return 0;
  });
}

double Simulation::step() { return fsi_->step(); }

rigid::BodyState Simulation::body_state(int i) const {
  return coupled(i) ? fsi_->body_state(bodies_.at(i).fsi) : rigid_->state(bodies_.at(i).id);
}

Vec3 Simulation::fluid_force(int i) const {
  return coupled(i) ? fsi_->fluid_force(bodies_[i].fsi) : Vec3::Zero();
}
Vec3 Simulation::fluid_torque(int i) const {
  return coupled(i) ? fsi_->fluid_torque(bodies_[i].fsi) : Vec3::Zero();
}
int Simulation::body_of_group(int g) const {
  return g >= 0 && g < static_cast<int>(group_body_.size()) ? group_body_[g] : -1;
}

}  // namespace fsi

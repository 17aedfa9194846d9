#include "coupling.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

namespace fsi {

rigid::BodyDesc wall_box(const std::string& name, Vec3 lo, Vec3 hi, double friction, const Vec3& v,
                         const sph::Domain& dom) {
  Vec3 period = Vec3::Zero();
  for (int a = 0; a < 3; ++a)
    if (dom.periodic[a]) {
      period[a] = dom.hi[a] - dom.lo[a];
      lo[a] = dom.lo[a] - period[a];
      hi[a] = dom.hi[a] + period[a];
    }
  rigid::BodyDesc d;
  d.name = name;
  d.shape = rigid::ShapeKind::Box;
  d.half_extents = 0.5 * (hi - lo);
  d.position = 0.5 * (hi + lo);
  d.friction = friction;
  d.motion = rigid::Motion::Static;
  if (v.squaredNorm() > 0.0) {
    d.motion = rigid::Motion::Kinematic;
    d.kinematic = rigid::KinematicMotion::linear(v, period);
  }
  return d;
}

FsiSystem::FsiSystem(sph::FluidSystem& fluid, rigid::RigidWorld& rigid)
    : fluid_(fluid), rigid_(rigid) {}

FsiBodyId FsiSystem::add_body(rigid::BodyId id, const rigid::BodyDesc& shape,
                              const CouplingOptions& opt) {
  return couple(id, shape, Eigen::Quaterniond::Identity(), opt);
}

FsiBodyId FsiSystem::add_body(btRigidBody* body, const std::string& name, const CouplingOptions& opt) {
  const rigid::BodyId id = rigid_.adopt(body, name);
  try {
    const rigid::RigidWorld::ShapeOf s = rigid_.shape_of(id);
    return couple(id, s.desc, s.q_BS, opt);
  } catch (...) {
    rigid_.remove_last_body(id);  // refused: the rigid world is as it was
    throw;
  }
}

FsiBodyId FsiSystem::couple(rigid::BodyId id, const rigid::BodyDesc& shape,
                            const Eigen::Quaterniond& q_BS, const CouplingOptions& opt) {
  if (fluid_.step_count() > 0) {
    std::ostringstream os;
    os << "body '" << shape.name << "' must be coupled before the first step (the fluid has taken "
       << fluid_.step_count() << " steps)";
    throw rigid::InputError(os.str());
  }
  const double dx = fluid_.dx();
  const int layers = sph::marker_layers(fluid_, opt.layers);
  const ShapeQuery query(shape);  // a mesh's search structures, built once for both uses
  const MarkerSample m = sample_markers(query, dx, layers);
  if (m.pos.empty()) {
    std::ostringstream os;
    os << "body '" << shape.name << "' is too small for markers at spacing " << dx << " m";
    throw rigid::InputError(os.str());
  }
  const rigid::BodyState s = rigid_.state(id);
  // Fluid that the body would overlap: inside its surface (to round-off). Each particle stands
  // for dx^3 of fluid around it, each marker for dx^3 of solid, and the markers fill the shell
  // from the surface inwards (conforming layers at depths (k + 1/2) dx, or the lattice points
  // inside), so keeping every particle outside puts the fluid's volume against the markers'
  // on average, whatever the surface's offset from the lattice. Removing the fluid within dx/2
  // of a curved surface, as the first version did, left a layer of missing fluid dx/2 thick on
  // average along it, which the fluid slipped across: circular Couette flow 5% slower at the
  // rotor and 5% faster at the fixed wall (tests/test_circular_couette.cpp). On a face half-way
  // between lattice planes (a box on the fluid lattice) both rules remove the same particles.
  const Eigen::Quaterniond q_WS = s.orientation * q_BS;
  const Eigen::Matrix3d R_SW = q_WS.toRotationMatrix().transpose();
  const double tol = 1e-9 * dx;
  const auto overlaps = [&](const sph::Vec3& x) {
    return query.closer_than(R_SW * (x - s.position), -tol);
  };
  if (!opt.remove_overlap) {
    const auto& ps = fluid_.particles();
    for (std::size_t i = 0; i < ps.size(); ++i)
      if (ps.kind[i] == sph::Kind::Fluid && overlaps(ps.pos[i])) {
        std::ostringstream os;
        os << "body '" << shape.name << "' overlaps fluid particle " << ps.id[i] << " at ("
           << ps.pos[i].transpose() << "), "
           << -query.signed_distance(R_SW * (ps.pos[i] - s.position))
           << " m inside its surface: fluid must start outside the body";
        throw rigid::InputError(os.str());
      }
  } else {
    removed_ += fluid_.remove_fluid_if(overlaps);
  }
  sph::GroupDef g;
  g.name = shape.name;
  g.approach = opt.approach;
  g.moves = sph::GroupMotion::Body;
  g.initial.p_WG = s.position;
  g.initial.q_WG = s.orientation;
  g.initial.v_WG = s.velocity;
  g.initial.w_WG = s.angular_velocity;
  Body b;
  b.id = id;
  b.dynamic = rigid_.motion(id) == rigid::Motion::Dynamic;
  b.q_BS = q_BS;
  b.group = fluid_.add_group(g);
  b.v = s.velocity;
  b.w = s.angular_velocity;
  for (std::size_t k = 0; k < m.pos.size(); ++k) fluid_.add_marker(b.group, q_BS * m.pos[k], q_BS * m.proj[k]);
  add_body_solid(b.group, shape, q_BS);
  bodies_.push_back(b);
  return FsiBodyId{static_cast<int>(bodies_.size()) - 1};
}

void FsiSystem::add_body_solid(int group, const rigid::BodyDesc& shape, const Eigen::Quaterniond& q_BS) {
  // A box whose axes are the body frame's (up to their order and sign) is a solid box in the
  // group's frame, all six faces facing the fluid and solid throughout: the wall backstop then
  // holds fluid out of it as out of a fixed wall (along the axis of its nearest face),
  // relative to the body's motion. Spheres, cylinders, capsules and turned boxes are a
  // SolidShape: the depth below the surface and the direction away from the nearest surface
  // point. Meshes and convex hulls have their markers' pressure alone (their distance queries
  // are not made to be called from several threads).
  using rigid::ShapeKind;
  if (shape.shape == ShapeKind::Mesh || shape.shape == ShapeKind::ConvexHull) return;
  const Eigen::Matrix3d R = q_BS.toRotationMatrix();
  bool aligned = shape.shape == ShapeKind::Box;
  for (int i = 0; i < 3 && aligned; ++i)
    for (int j = 0; j < 3; ++j) {
      const double a = std::abs(R(i, j));
      if (a > 1e-9 && std::abs(a - 1.0) > 1e-9) aligned = false;
    }
  if (aligned) {
    const Vec3 h = R.cwiseAbs() * shape.half_extents;
    fluid_.add_solid(sph::SolidBox{.lo = -h, .hi = h, .faces = {true, true, true, true, true, true},
                                   .thickness = h.maxCoeff(), .group = group});
    return;
  }
  double reach = 0.0;
  switch (shape.shape) {
    case ShapeKind::Box: reach = shape.half_extents.norm(); break;
    case ShapeKind::Sphere: reach = shape.radius; break;
    case ShapeKind::Cylinder: reach = std::hypot(shape.radius, shape.half_height); break;
    case ShapeKind::Capsule: reach = shape.half_height + shape.radius; break;
    default: return;
  }
  sph::SolidShape solid;
  solid.reach = reach;
  solid.group = group;
  solid.depth = [shape, q_SB = q_BS.conjugate(), q_BS](const Vec3& x_B, Vec3& into) {
    const Vec3 x = q_SB * x_B;
    const double d = -signed_distance(shape, x);
    if (!(d > 0.0)) return d;
    into = q_BS * (x - nearest_surface_point(shape, x)).normalized();
    return d;
  };
  fluid_.add_solid(solid);
}

int FsiSystem::add_tank(const Vec3& lo, const Vec3& hi, bool closed_top, const sph::WallOptions& opt,
                        double friction) {
  const int g = sph::add_tank(fluid_, lo, hi, closed_top, opt);
  // The same surfaces as the markers': the fluid region rounded to whole spacings.
  const double dx = fluid_.dx();
  const double T = sph::marker_layers(fluid_, opt.layers) * dx;
  Vec3 top;
  for (int a = 0; a < 3; ++a) top[a] = sph::marker_extent(lo[a], hi[a], dx);
  const sph::Domain& dom = fluid_.settings().domain;
  // The slabs reach T beyond the fluid region; along a periodic axis wall_box makes them span
  // three periods whatever they are given there.
  const Vec3 ext_lo = lo - Vec3::Constant(T), ext_hi = top + Vec3::Constant(T);
  const auto slab = [&](const std::string& side, const Vec3& a, const Vec3& b) {
    rigid_.add_body(wall_box(opt.name + " " + side, a, b, friction, opt.velocity, dom));
  };
  const double z1 = closed_top ? ext_hi.z() : top.z();
  if (!dom.periodic[2]) {
    slab("floor", ext_lo, Vec3(ext_hi.x(), ext_hi.y(), lo.z()));
    if (closed_top) slab("lid", Vec3(ext_lo.x(), ext_lo.y(), top.z()), ext_hi);
  }
  if (!dom.periodic[0]) {
    slab("x- wall", Vec3(ext_lo.x(), ext_lo.y(), lo.z()), Vec3(lo.x(), ext_hi.y(), z1));
    slab("x+ wall", Vec3(top.x(), ext_lo.y(), lo.z()), Vec3(ext_hi.x(), ext_hi.y(), z1));
  }
  if (!dom.periodic[1]) {
    slab("y- wall", Vec3(lo.x(), ext_lo.y(), lo.z()), Vec3(top.x(), lo.y(), z1));
    slab("y+ wall", Vec3(lo.x(), top.y(), lo.z()), Vec3(top.x(), ext_hi.y(), z1));
  }
  return g;
}

void FsiSystem::check_body(const Body& b) const {
  const rigid::BodyState s = rigid_.state(b.id);
  const sph::Domain& dom = fluid_.settings().domain;
  const double v_max = fluid_.settings().max_speed_ratio * fluid_.eos().c0();
  std::ostringstream what;
  const auto finite = [](const Vec3& v) { return v.allFinite(); };
  if (!finite(s.position) || !std::isfinite(s.orientation.norm()))
    what << "has a non-finite pose: position (" << s.position.transpose() << ")";
  else if (!finite(s.velocity) || !finite(s.angular_velocity))
    what << "has a non-finite velocity (" << s.velocity.transpose() << ") m/s, angular ("
         << s.angular_velocity.transpose() << ") rad/s";
  else if (!b.dynamic)  // a prescribed motion may take a body's centre anywhere
    return;
  else if (!dom.contains(s.position))
    what << "left the domain (" << dom.lo.transpose() << ") - (" << dom.hi.transpose() << ") at ("
         << s.position.transpose() << ")";
  else if (!(s.velocity.norm() <= v_max))
    what << "runs away at " << s.velocity.norm() << " m/s, above " << fluid_.settings().max_speed_ratio
         << " x the speed of sound " << fluid_.eos().c0() << " m/s";
  else
    return;
  std::ostringstream os;
  os << "step " << fluid_.step_count() + 1 << " (t = " << fluid_.time() << " s): body '" << rigid_.name(b.id)
     << "' " << what.str();
  throw sph::StateError(os.str());
}

void FsiSystem::set_group_state(Body& b, double dt) {
  const rigid::BodyState s = rigid_.state(b.id);
  sph::RigidState g = fluid_.group(b.group).state;
  g.p_WG = s.position;
  g.q_WG = s.orientation;
  if (b.dynamic) {
    // Bullet's velocity is the half-step one; predict it at the end of the step with a^n.
    const sph::BoundaryGroup& grp = fluid_.group(b.group);
    const rigid::RigidWorld::Acceleration a = rigid_.acceleration(b.id, grp.force, grp.torque);
    g.v_WG = s.velocity + 0.5 * dt * a.linear;
    g.w_WG = s.angular_velocity + 0.5 * dt * a.angular;
    g.a_WG = a.linear;
    g.alpha_WG = a.angular;
  } else {
    g.v_WG = s.velocity;
    g.w_WG = s.angular_velocity;
    g.a_WG = (s.velocity - b.v) / dt;
    g.alpha_WG = (s.angular_velocity - b.w) / dt;
  }
  fluid_.set_group_state(b.group, g);
  b.v = s.velocity;
  b.w = s.angular_velocity;
}

double FsiSystem::step(double dt_max) {
  if (!fluid_.initialized()) fluid_.initialize();
  const double dt = std::min(fluid_.next_dt(), dt_max);
  const auto start = std::chrono::steady_clock::now();
  // Kick of (dt_prev + dt)/2 with the force at the current time (dt/2 on the first step).
  const double scale = 0.5 * (dt_prev_ + dt) / dt;
  for (Body& b : bodies_) {
    if (!b.dynamic) continue;
    const sph::BoundaryGroup& g = fluid_.group(b.group);
    rigid_.apply(b.id, g.force, g.torque, scale);
  }
  rigid_.step(dt);
  for (const Body& b : bodies_) check_body(b);
  for (Body& b : bodies_) set_group_state(b, dt);
  coupling_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double taken = fluid_.step(dt);
  dt_prev_ = taken;
  return taken;
}

void FsiSystem::advance_to(double t_end) {
  if (!fluid_.initialized()) fluid_.initialize();
  while (fluid_.time() < t_end - 1e-12 * std::abs(t_end)) {
    const double left = t_end - fluid_.time(), dt = fluid_.next_dt();
    step(left <= dt ? left : left < 2.0 * dt ? 0.5 * left : dt);
  }
}

rigid::BodyState FsiSystem::body_state(FsiBodyId id) const {
  const Body& b = bodies_.at(id.index);
  rigid::BodyState s = rigid_.state(b.id);
  if (b.dynamic && dt_prev_ > 0.0) {
    const sph::BoundaryGroup& g = fluid_.group(b.group);
    const rigid::RigidWorld::Acceleration a = rigid_.acceleration(b.id, g.force, g.torque);
    s.velocity += 0.5 * dt_prev_ * a.linear;
    s.angular_velocity += 0.5 * dt_prev_ * a.angular;
  }
  return s;
}

CouplingState FsiSystem::state() const {
  CouplingState s;
  s.dt_prev = dt_prev_;
  s.removed = removed_;
  for (const Body& b : bodies_) {
    s.v.push_back(b.v);
    s.w.push_back(b.w);
  }
  return s;
}

void FsiSystem::set_state(const CouplingState& s) {
  if (s.v.size() != bodies_.size() || s.w.size() != bodies_.size())
    throw rigid::InputError("the coupling state must hold " + std::to_string(bodies_.size()) + " bodies, got " +
                     std::to_string(s.v.size()));
  dt_prev_ = s.dt_prev;
  removed_ = s.removed;
  for (std::size_t i = 0; i < bodies_.size(); ++i) {
    bodies_[i].v = s.v[i];
    bodies_[i].w = s.w[i];
  }
}

Vec3 FsiSystem::fluid_force(FsiBodyId b) const { return fluid_.group(bodies_.at(b.index).group).force; }
Vec3 FsiSystem::fluid_torque(FsiBodyId b) const { return fluid_.group(bodies_.at(b.index).group).torque; }
std::size_t FsiSystem::marker_count(FsiBodyId b) const {
  return fluid_.group(bodies_.at(b.index).group).markers;
}

}  // namespace fsi

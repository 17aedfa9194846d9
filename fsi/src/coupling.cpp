#include "fsi/coupling.hpp"

#include <sstream>

#include "sph/walls.hpp"

namespace fsi {

FsiSystem::FsiSystem(sph::FluidSystem& fluid, rigid::RigidWorld& rigid)
    : fluid_(fluid), rigid_(rigid) {}

FsiBodyId FsiSystem::add_body(rigid::BodyId id, const rigid::BodyDesc& shape,
                              const CouplingOptions& opt) {
  const double dx = fluid_.dx();
  const int layers = opt.layers > 0 ? opt.layers : sph::layers_for_support(fluid_);
  const ShapeQuery query(shape);  // a mesh's search structures, built once for both uses
  const MarkerSample m = sample_markers(query, dx, layers);
  if (m.pos.empty()) {
    std::ostringstream os;
    os << "body '" << shape.name << "' is too small for markers at spacing " << dx << " m";
    throw rigid::InputError(os.str());
  }
  const rigid::BodyState s = rigid_.state(id);
  // Fluid that the body would overlap: closer than half a spacing to its surface.
  const Eigen::Matrix3d R_BW = s.orientation.toRotationMatrix().transpose();
  const auto overlaps = [&](const sph::Vec3& x) {
    return query.closer_than(R_BW * (x - s.position), 0.5 * dx * (1.0 - 1e-6));
  };
  if (!opt.remove_overlap) {
    const auto& ps = fluid_.particles();
    for (std::size_t i = 0; i < ps.size(); ++i)
      if (ps.kind[i] == sph::Kind::Fluid && overlaps(ps.pos[i])) {
        std::ostringstream os;
        os << "body '" << shape.name << "' overlaps fluid particle " << ps.id[i] << " at ("
           << ps.pos[i].transpose() << "): fluid must start at least half a spacing (" << 0.5 * dx
           << " m) outside the body";
        throw rigid::InputError(os.str());
      }
  } else {
    removed_ += fluid_.remove_fluid_if(overlaps);
  }
  sph::BoundaryGroup g;
  g.name = shape.name;
  g.approach = opt.approach;
  g.is_body = true;
  g.state.p_WG = s.position;
  g.state.q_WG = s.orientation;
  g.state.v_WG = s.velocity;
  g.state.w_WG = s.angular_velocity;
  Body b;
  b.id = id;
  b.group = fluid_.add_group(g);
  b.v = s.velocity;
  b.w = s.angular_velocity;
  for (std::size_t k = 0; k < m.pos.size(); ++k) fluid_.add_marker(b.group, m.pos[k], m.proj[k]);
  bodies_.push_back(b);
  return FsiBodyId{static_cast<int>(bodies_.size()) - 1};
}

void FsiSystem::set_group_state(Body& b, double dt) {
  const rigid::BodyState s = rigid_.state(b.id);
  sph::RigidState& g = fluid_.group(b.group).state;
  g.p_WG = s.position;
  g.q_WG = s.orientation;
  g.v_WG = s.velocity;
  g.w_WG = s.angular_velocity;
  g.a_WG = dt > 0.0 ? Vec3((s.velocity - b.v) / dt) : Vec3::Zero();
  g.alpha_WG = dt > 0.0 ? Vec3((s.angular_velocity - b.w) / dt) : Vec3::Zero();
  b.v = s.velocity;
  b.w = s.angular_velocity;
}

double FsiSystem::step() {
  if (fluid_.step_count() == 0 && fluid_.last_dt() == 0.0) fluid_.initialize();
  const double dt = fluid_.next_dt();
  for (Body& b : bodies_) {
    const sph::BoundaryGroup& g = fluid_.group(b.group);
    rigid_.apply(b.id, g.force, g.torque);
  }
  rigid_.step(dt);
  for (Body& b : bodies_) set_group_state(b, dt);
  return fluid_.step(dt);
}

void FsiSystem::advance_to(double t_end) {
  while (fluid_.time() < t_end * (1.0 - 1e-12)) step();
}

Vec3 FsiSystem::fluid_force(FsiBodyId b) const { return fluid_.group(bodies_.at(b.index).group).force; }
Vec3 FsiSystem::fluid_torque(FsiBodyId b) const { return fluid_.group(bodies_.at(b.index).group).torque; }
std::size_t FsiSystem::marker_count(FsiBodyId b) const {
  return fluid_.group(bodies_.at(b.index).group).markers;
}

}  // namespace fsi

#include "fsi/simulation.hpp"

#include <cmath>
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

void Simulation::add_static_box(const std::string& name, const Vec3& lo, const Vec3& hi) {
  rigid::BodyDesc d;
  d.name = name;
  d.shape = rigid::ShapeKind::Box;
  d.motion = rigid::Motion::Static;
  d.half_extents = 0.5 * (hi - lo);
  d.position = 0.5 * (hi + lo);
  rigid_->add_body(d);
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
    at(item("fluid_blocks", i), [&] { return fl.add_fluid_box(b.lo, b.hi, b.velocity); });
    if (!b.hydrostatic || s.solver.body_force_ramp > 0.0 || g <= 0.0) continue;
    const double surface = b.surface.value_or(b.hi.z());
    auto& ps = fl.particles();
    for (std::size_t k = first; k < ps.size(); ++k) {
      const double p = s.fluid.rho0 * g * (surface - ps.pos[k].z());
      ps.rho[k] = fl.eos().density(p);
      ps.p[k] = fl.eos().pressure(ps.rho[k]);
      ps.mass[k] = ps.rho[k] * dx * dx * dx;
    }
  }

  // Walls: markers for the fluid, and static Bullet boxes (the marker slabs) for the bodies.
  const auto& periodic = s.solver.domain.periodic;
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
      case WallType::Tank: {
        g_index = at(path, [&] { return sph::add_tank(fl, w.lo, w.hi, w.closed_top, o); });
        if (!w.collide) break;
        for (int a = 0; a < 3; ++a) {
          if (periodic[a]) continue;
          for (int side = 0; side < 2; ++side) {
            if (a == 2 && side == 1 && !w.closed_top) continue;
            Vec3 lo = w.lo - Vec3::Constant(depth), hi = w.hi + Vec3::Constant(depth);
            for (int k = 0; k < 3; ++k)
              if (periodic[k]) lo[k] = w.lo[k], hi[k] = w.hi[k];
            if (side == 0) hi[a] = w.lo[a];
            else lo[a] = w.hi[a];
            add_static_box(w.name, lo, hi);
          }
        }
        break;
      }
      case WallType::Plane: {
        g_index = at(path, [&] { return sph::add_plane_wall(fl, w.axis, w.side, w.offset, w.lo, w.hi, o); });
        if (!w.collide) break;
        Vec3 lo = w.lo, hi = w.hi;
        lo[w.axis] = w.side > 0 ? w.offset - depth : w.offset;
        hi[w.axis] = w.side > 0 ? w.offset : w.offset + depth;
        add_static_box(w.name, lo, hi);
        break;
      }
      case WallType::SolidBox:
        g_index = at(path, [&] { return sph::add_solid_box(fl, w.lo, w.hi, o); });
        if (w.collide) add_static_box(w.name, w.lo, w.hi);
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
    body.x0 = b.desc.position;
    body.q0 = b.desc.orientation.normalized();
    if (b.coupled) body.fsi = at(path, [&] { return fsi_->add_body(body.id, b.desc, b.coupling); });
    bodies_.push_back(body);
  }
  if (!s.joints.empty())
    throw SceneError("joints[0]: joints are not supported yet by the rigid module");

  group_body_.assign(fl.group_count(), -1);
  for (int i = 0; i < body_count(); ++i)
    if (coupled(i)) group_body_[fsi_->group(bodies_[i].fsi)] = i;
  at("the scene", [&] {
    fl.initialize();
    return 0;
  });
}

void Simulation::prescribe_kinematic(double t) {
  for (int i = 0; i < body_count(); ++i) {
    const BodySpec& b = scene_.bodies[i];
    if (b.desc.motion != rigid::Motion::Kinematic) continue;
    const KinematicSpec& k = b.kinematic;
    const Body& body = bodies_[i];
    rigid::BodyState st;
    st.position = body.x0;
    st.orientation = body.q0;
    switch (k.type) {
      case KinematicType::Hold: break;
      case KinematicType::Linear:
        st.position = body.x0 + k.velocity * t;
        st.velocity = k.velocity;
        break;
      case KinematicType::Sinusoidal: {
        const double w = 2.0 * std::numbers::pi * k.frequency;
        st.position = body.x0 + k.amplitude * std::sin(w * t + k.phase);
        st.velocity = k.amplitude * w * std::cos(w * t + k.phase);
        break;
      }
      case KinematicType::Rotation: {
        const double rate = k.angular_velocity.norm();
        const rigid::Quat R = rate > 0.0 ? rigid::Quat(Eigen::AngleAxisd(rate * t, k.angular_velocity / rate))
                                         : rigid::Quat::Identity();
        st.position = k.pivot + R * (body.x0 - k.pivot);
        st.orientation = (R * body.q0).normalized();
        st.velocity = k.angular_velocity.cross(st.position - k.pivot);
        st.angular_velocity = k.angular_velocity;
        break;
      }
    }
    rigid_->set_kinematic_state(body.id, st);
  }
}

double Simulation::step() {
  prescribe_kinematic(fluid_->time() + fluid_->next_dt());
  return fsi_->step();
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

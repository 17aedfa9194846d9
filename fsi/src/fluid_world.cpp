#include "fsi/fluid_world.hpp"

#include <btBulletDynamicsCommon.h>

namespace fsi {

namespace {

sph::SolverSettings with_gravity(sph::SolverSettings s, const Vec3& g) {
  if (s.body_force.isZero(0.0)) s.body_force = g;
  return s;
}

Vec3 gravity_of(btDiscreteDynamicsWorld* w) {
  if (!w) throw rigid::InputError("FluidWorld: the Bullet world must not be null");
  const btVector3 g = w->getGravity();
  return Vec3(g.x(), g.y(), g.z());
}

}  // namespace

FluidWorld::FluidWorld(btDiscreteDynamicsWorld* world, const sph::FluidParams& fluid,
                       const sph::SolverSettings& numerics)
    : rigid_(std::make_unique<rigid::RigidWorld>(world)),
      fluid_(std::make_unique<sph::FluidSystem>(fluid, with_gravity(numerics, gravity_of(world)))),
      coupling_(std::make_unique<FsiSystem>(*fluid_, *rigid_)) {}

FluidWorld::FluidWorld(const Vec3& gravity, const sph::FluidParams& fluid, sph::SolverSettings numerics)
    : rigid_(std::make_unique<rigid::RigidWorld>(gravity)),
      fluid_(std::make_unique<sph::FluidSystem>(fluid, with_gravity(numerics, gravity))),
      coupling_(std::make_unique<FsiSystem>(*fluid_, *rigid_)) {}

void FluidWorld::set_hydrostatic(double z_surface) {
  const Vec3& g = fluid_->settings().body_force;
  if (g.x() != 0.0 || g.y() != 0.0 || !(g.z() < 0.0)) {
    std::ostringstream os;
    os << "set_hydrostatic: gravity must point along -z (got " << g.transpose() << " m/s^2)";
    throw sph::InputError(os.str());
  }
  fluid_->set_hydrostatic(z_surface, -g.z());
}

}  // namespace fsi

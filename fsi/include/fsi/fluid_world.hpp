// The embedding API: fluid added to a Bullet world in a few lines.
//
//   fsi::FluidWorld fw(&my_bullet_world, water, numerics);  // or FluidWorld(gravity, ...)
//   fw.add_fluid_box(lo, hi);
//   fw.add_tank(lo, hi_with_walls);
//   auto crate = fw.add_body(my_crate_body, "crate", {sph::BceApproach::Adami});
//   while (...) fw.step();          // Bullet is stepped once inside, by the fluid's dt
//
// The user keeps ownership of the Bullet world and of the bodies registered with add_body.
#pragma once

#include <memory>

#include "fsi/coupling.hpp"

class btDiscreteDynamicsWorld;

namespace fsi {

class FluidWorld {
 public:
  // Fluid on the user's Bullet world. The fluid's gravity is the world's gravity unless
  // numerics.body_force is set (a channel's driving force, say).
  FluidWorld(btDiscreteDynamicsWorld* world, const sph::FluidParams& fluid,
             const sph::SolverSettings& numerics);
  // Fluid on a Bullet world of our own, with the given gravity (m/s^2) for fluid and bodies.
  FluidWorld(const Vec3& gravity, const sph::FluidParams& fluid, sph::SolverSettings numerics);

  std::size_t add_fluid_box(const Vec3& lo, const Vec3& hi, const Vec3& v = Vec3::Zero()) {
    return fluid_->add_fluid_box(lo, hi, v);
  }
  // Hydrostatic pressure and density below a free surface at z_surface (fluid at rest).
  void set_hydrostatic(double z_surface);
  int add_tank(const Vec3& lo, const Vec3& hi, bool closed_top = false, const sph::WallOptions& opt = {}) {
    return coupling_->add_tank(lo, hi, closed_top, opt);
  }
  FsiBodyId add_body(btRigidBody* body, const std::string& name, const CouplingOptions& opt = {}) {
    return coupling_->add_body(body, name, opt);
  }
  FsiBodyId add_body(const rigid::BodyDesc& d, const CouplingOptions& opt = {}) {
    return coupling_->add_body(rigid_->add_body(d), d, opt);
  }

  double step() { return coupling_->step(); }  // one coupled step; returns dt, s
  void advance_to(double t) { coupling_->advance_to(t); }
  double time() const { return fluid_->time(); }

  rigid::BodyState body_state(FsiBodyId b) const { return coupling_->body_state(b); }
  Vec3 fluid_force(FsiBodyId b) const { return coupling_->fluid_force(b); }
  Vec3 fluid_torque(FsiBodyId b) const { return coupling_->fluid_torque(b); }

  sph::FluidSystem& fluid() { return *fluid_; }
  rigid::RigidWorld& rigid() { return *rigid_; }
  FsiSystem& coupling() { return *coupling_; }

 private:
  std::unique_ptr<rigid::RigidWorld> rigid_;
  std::unique_ptr<sph::FluidSystem> fluid_;
  std::unique_ptr<FsiSystem> coupling_;
};

}  // namespace fsi

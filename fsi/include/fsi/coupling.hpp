// Two-way coupling of the SPH fluid with Bullet rigid bodies through BCE markers
// (TR-2015-09 Sec. 2). The only place where sph/ and rigid/ meet.
//
// One coupled step of dt (the fluid's step):
//   1. the fluid force and torque on each body (from the last fluid evaluation) go to Bullet;
//   2. Bullet steps once by dt;
//   3. each body's state at the end of the step (centre-of-mass pose, velocities and the
//      accelerations (v^{n+1} - v^n)/dt) is handed to its marker group;
//   4. the fluid steps by dt: its markers take the body's pose, velocity v + w x r and
//      acceleration a + alpha x r + w x (w x r), then their pressure and velocity by Approach
//      1 or 2, and the new fluid force on every body is summed.
#pragma once

#include "fsi/bce_sampling.hpp"
#include "rigid/rigid_world.hpp"
#include "sph/fluid_system.hpp"

namespace fsi {

struct FsiBodyId {
  int index = -1;
};

struct CouplingOptions {
  sph::BceApproach approach = sph::BceApproach::Adami;
  int layers = 0;             // marker layers; 0: one kernel support
  bool remove_overlap = true; // remove fluid closer than dx/2 to the surface; false: refuse it
};

class FsiSystem {
 public:
  FsiSystem(sph::FluidSystem& fluid, rigid::RigidWorld& rigid);

  // Samples BCE markers on the body's shape and couples it. Fluid closer than half a spacing to
  // the surface is removed (or, with remove_overlap = false, refused with an error).
  FsiBodyId add_body(rigid::BodyId body, const rigid::BodyDesc& shape,
                     const CouplingOptions& opt = {});

  double step();  // one coupled step; returns dt, s
  void advance_to(double t_end);

  Vec3 fluid_force(FsiBodyId b) const;   // on the body, world frame, N
  Vec3 fluid_torque(FsiBodyId b) const;  // about its centre of mass, N m
  std::size_t marker_count(FsiBodyId b) const;
  std::size_t removed_fluid() const { return removed_; }
  int group(FsiBodyId b) const { return bodies_.at(b.index).group; }

 private:
  struct Body {
    rigid::BodyId id;
    int group = -1;
    Vec3 v = Vec3::Zero(), w = Vec3::Zero();
  };
  void set_group_state(Body& b, double dt);

  sph::FluidSystem& fluid_;
  rigid::RigidWorld& rigid_;
  std::vector<Body> bodies_;
  std::size_t removed_ = 0;
};

}  // namespace fsi

// Two-way coupling of the SPH fluid with Bullet rigid bodies through BCE markers
// (TR-2015-09 Sec. 2). The only place where sph/ and rigid/ meet.
//
// One coupled step of dt (the fluid's step) is a leapfrog (kick-drift-kick) step for the fluid
// and the bodies together:
//   1. each dynamic body gets the fluid force F^n and torque T^n of the last fluid evaluation,
//      scaled so that Bullet's kick is (dt_prev + dt)/2 (F^n + m g) (dt/2 on the first step):
//      Bullet's semi-implicit Euler step is then exactly the body's half kick, drift and next
//      half kick, with Bullet's velocity the half-step velocity v^{n+1/2};
//   2. Bullet steps once by dt;
//   3. each body's marker group gets the pose at n+1, the velocity predicted at n+1,
//      v^{n+1/2} + dt/2 a^n, and the acceleration a^n (a + alpha x r + w x (w x r) on markers);
//   4. the fluid steps by dt: half kick with -F^n on the fluid, drift, evaluation at n+1 (the
//      new F^{n+1}), half kick with -F^{n+1}.
// Fluid and body receive equal and opposite impulses in every step, so with no other forces the
// total momentum of fluid plus bodies (body velocity taken at the fluid's time, body_state())
// is conserved to round-off whatever the step sizes.
#pragma once

#include <limits>
#include <string>

#include "fsi/bce_sampling.hpp"
#include "fsi/world.hpp"
#include "rigid/rigid_world.hpp"
#include "sph/fluid_system.hpp"
#include "sph/walls.hpp"

namespace fsi {

struct FsiBodyId {
  int index = -1;
};

struct CouplingOptions {
  sph::BceApproach approach = sph::BceApproach::Adami;
  int layers = 0;             // marker layers; 0: one kernel support
  bool remove_overlap = true; // remove the fluid inside the surface; false: refuse it
};

// A wall's Bullet box over [lo, hi]: static, or kinematic if it slides at v with the wall's
// markers. Along the domain's periodic axes the box spans the domain three times over (Bullet
// is not periodic), and a sliding box's position there is wrapped by the period so that it
// keeps covering the domain.
rigid::BodyDesc wall_box(const std::string& name, Vec3 lo, Vec3 hi, double friction, const Vec3& v,
                         const sph::Domain& dom);

class FsiSystem {
 public:
  FsiSystem(sph::FluidSystem& fluid, rigid::RigidWorld& rigid);

  // Samples BCE markers on the body's shape and couples it. Fluid inside the surface is removed
  // (or, with remove_overlap = false, refused with an error), so that the fluid's volume meets
  // the markers' at the surface.
  FsiBodyId add_body(rigid::BodyId body, const rigid::BodyDesc& shape,
                     const CouplingOptions& opt = {});
  // Couples a body of the user's own Bullet world (the rigid world attached to it): its
  // collision shape is read from Bullet (box, sphere, cylinder, capsule about any axis), the
  // user keeps ownership.
  FsiBodyId add_body(btRigidBody* body, const std::string& name, const CouplingOptions& opt = {});

  // A tank in both worlds from one description: BCE markers around the fluid region [lo, hi]
  // (sph::add_tank: no walls along periodic axes, open top unless closed_top) and static Bullet
  // boxes of the markers' thickness behind the same surfaces, so bodies rest on the floor the
  // fluid sees. Returns the marker group.
  int add_tank(const Vec3& lo, const Vec3& hi, bool closed_top, const sph::WallOptions& opt = {},
               double friction = 0.5);

  // One coupled step of the fluid's stable dt, or of dt_max if that is shorter; returns dt, s.
  double step(double dt_max = std::numeric_limits<double>::infinity());
  // Steps until the time is t_end: the last two steps share what is left, so that none is
  // a sliver (a tiny step would make the kinematic bodies' accelerations, a difference of
  // velocities over dt, round-off noise).
  void advance_to(double t_end);

  // A body's state at the fluid's time: Bullet's pose, and its velocities synchronised from
  // Bullet's half-step ones (v^{n+1/2} + dt/2 a^{n+1}).
  rigid::BodyState body_state(FsiBodyId b) const;
  rigid::BodyId rigid_id(FsiBodyId b) const { return bodies_.at(b.index).id; }
  int body_count() const { return static_cast<int>(bodies_.size()); }
  // Wall seconds spent in the coupling outside the fluid step: forces to Bullet, the Bullet
  // step, body states to the marker groups. (Moving the markers and summing their forces are
  // the fluid's boundary_motion, marker_forces and reduction stages.)
  double coupling_seconds() const { return coupling_seconds_; }
  Vec3 fluid_force(FsiBodyId b) const;   // on the body, world frame, N
  Vec3 fluid_torque(FsiBodyId b) const;  // about its centre of mass, N m
  std::size_t marker_count(FsiBodyId b) const;
  std::size_t removed_fluid() const { return removed_; }
  int group(FsiBodyId b) const { return bodies_.at(b.index).group; }

  // The coupling's own state, for a checkpoint (CouplingState in fsi/world.hpp).
  CouplingState state() const;
  void set_state(const CouplingState& s);

 private:
  struct Body {
    rigid::BodyId id;
    int group = -1;
    bool dynamic = false;
    Eigen::Quaterniond q_BS = Eigen::Quaterniond::Identity();  // shape frame -> body frame
    Vec3 v = Vec3::Zero(), w = Vec3::Zero();  // kinematic bodies: last velocities
  };
  // A body's solid for the wall backstop: an aligned box's sph::SolidBox in its group's frame,
  // a sphere's, cylinder's, capsule's or turned box's sph::SolidShape; none for meshes.
  void add_body_solid(int group, const rigid::BodyDesc& shape, const Eigen::Quaterniond& q_BS);
  FsiBodyId couple(rigid::BodyId id, const rigid::BodyDesc& shape, const Eigen::Quaterniond& q_BS,
                   const CouplingOptions& opt);
  void set_group_state(Body& b, double dt);
  // After Bullet's step: a body with a non-finite state, or a dynamic one outside the domain along
  // a non-periodic axis or faster than the fluid's speed limit, stops the run (sph::StateError
  // naming it).
  void check_body(const Body& b) const;

  sph::FluidSystem& fluid_;
  rigid::RigidWorld& rigid_;
  std::vector<Body> bodies_;
  std::size_t removed_ = 0;
  double dt_prev_ = 0.0;  // the last coupled step; 0 before the first
  double coupling_seconds_ = 0.0;
};

}  // namespace fsi

// A coupled simulation built from a Scene: the fluid, the Bullet world and their coupling.
#pragma once

#include <memory>
#include <vector>

#include "fsi/coupling.hpp"
#include "fsi/scene.hpp"

namespace fsi {

class Simulation {
 public:
  // Builds everything the scene describes and initialises the fluid (pressures, forces at t = 0).
  // Build errors are SceneErrors naming the scene entry ("bodies[1]: ...").
  explicit Simulation(const Scene& scene);
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;
  ~Simulation();

  double step();  // one coupled step; returns dt, s

  const Scene& scene() const { return scene_; }
  double time() const { return fluid_->time(); }
  std::int64_t steps() const { return fluid_->step_count(); }
  sph::FluidSystem& fluid() { return *fluid_; }
  const sph::FluidSystem& fluid() const { return *fluid_; }
  rigid::RigidWorld& rigid() { return *rigid_; }
  const rigid::RigidWorld& rigid() const { return *rigid_; }
  FsiSystem& coupling() { return *fsi_; }

  // Scene body i (the index in scene().bodies).
  int body_count() const { return static_cast<int>(bodies_.size()); }
  rigid::BodyId body(int i) const { return bodies_.at(i).id; }
  bool coupled(int i) const { return bodies_.at(i).fsi.index >= 0; }
  // Body i's centre-of-mass state at the fluid's time (for a coupled body the coupling's
  // body_state: Bullet's pose, its half-step velocities synchronised to the fluid's time).
  rigid::BodyState body_state(int i) const;
  // Fluid force (N) and torque about the centre of mass (N m) on body i, world frame; zero for
  // a body without markers.
  Vec3 fluid_force(int i) const;
  Vec3 fluid_torque(int i) const;
  // The scene body whose markers form group g, or -1 (a wall).
  int body_of_group(int g) const;
  // The marker group of scene wall i.
  int wall_group(int i) const { return wall_groups_.at(i); }
  std::size_t removed_fluid() const { return fsi_->removed_fluid(); }

 private:
  struct Body {
    rigid::BodyId id;
    FsiBodyId fsi;
  };
  void build();
  // Fills a mesh with fluid; returns the height of its top (highest particle + dx / 2), m.
  double fill_mesh(const MeshSpec& m, const Vec3& velocity);
  // The Bullet box of a plane wall or solid box, [lo, hi] (static, or kinematic if it slides).
  void add_wall_box(const WallSpec& w, Vec3 lo, Vec3 hi);

  Scene scene_;
  std::unique_ptr<sph::FluidSystem> fluid_;
  std::unique_ptr<rigid::RigidWorld> rigid_;
  std::unique_ptr<FsiSystem> fsi_;
  std::vector<Body> bodies_;
  std::vector<int> wall_groups_;
  std::vector<int> group_body_;  // per marker group: scene body index or -1
};

}  // namespace fsi

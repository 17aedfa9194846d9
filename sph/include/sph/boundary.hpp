// Boundary groups: a wall or a rigid body, each a set of BCE markers that move rigidly.
#pragma once

#include <Eigen/Geometry>
#include <functional>
#include <string>

#include "sph/common.hpp"

namespace sph {

// How a group's markers take their velocity and pressure (TR-2015-09 Sec. 2).
enum class BceApproach {
  // Approach 1: marker velocity is the wall's velocity; pressure projected from the fluid along
  // the wall normal (or, with no projection point, the pressure of the closest fluid particle).
  Projection = 1,
  // Approach 2: Adami et al. 2012 generalized wall, TR-2015-09 Eqs. (9)-(11).
  Adami = 2,
};
const char* to_string(BceApproach a);

// Rigid motion of a group's frame G in the world W.
struct RigidState {
  Vec3 p_WG = Vec3::Zero();                                   // origin of G, m
  Eigen::Quaterniond q_WG = Eigen::Quaterniond::Identity();   // orientation of G
  Vec3 v_WG = Vec3::Zero();      // velocity of G's origin, m/s
  Vec3 w_WG = Vec3::Zero();      // angular velocity, rad/s
  Vec3 a_WG = Vec3::Zero();      // acceleration of G's origin, m/s^2
  Vec3 alpha_WG = Vec3::Zero();  // angular acceleration, rad/s^2
};

// What moves a group's markers.
enum class GroupMotion {
  Fixed,       // they never move (and have no velocity)
  Prescribed,  // `motion` sets the frame after each step; without it the frame keeps its initial
               // velocity and angular velocity (a wall sliding along a periodic axis, say)
  Body,        // a rigid body moved from outside (the coupling, through set_group_state())
};
const char* to_string(GroupMotion m);

// A group as passed to FluidSystem::add_group(): what it is, fixed from then on.
struct GroupDef {
  std::string name;
  BceApproach approach = BceApproach::Adami;
  GroupMotion moves = GroupMotion::Fixed;
  // Sum the fluid force and torque on the group each step (always done for a Body).
  bool track_force = false;
  // The frame G and its motion at the start (a Fixed group: zero velocities).
  RigidState initial;
  // Prescribed only: called with the time after each step's drift, sets the state.
  std::function<void(Real t, RigidState& s)> motion;
};

// A group's live state, read through FluidSystem::group().
struct BoundaryGroup {
  GroupDef def;
  RigidState state;  // the frame now
  // Output of the last evaluation, world frame: fluid force (N) and torque about p_WG (N m);
  // zero unless the group tracks its force.
  Vec3 force = Vec3::Zero();
  Vec3 torque = Vec3::Zero();
  std::size_t markers = 0;

  const std::string& name() const { return def.name; }
  BceApproach approach() const { return def.approach; }
  bool is_body() const { return def.moves == GroupMotion::Body; }
  bool moving() const { return def.moves != GroupMotion::Fixed; }
  bool track_force() const { return def.track_force || is_body(); }
};

}  // namespace sph

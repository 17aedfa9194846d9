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

struct BoundaryGroup {
  std::string name;
  BceApproach approach = BceApproach::Adami;
  bool is_body = false;      // markers of a rigid body moved from outside (the coupling)
  bool moving = false;       // markers follow `state`; false: they never move
  bool track_force = false;  // sum the fluid force and torque on the group each step
  RigidState state;
  // Optional prescribed motion: called with the time after each step's drift, sets `state`.
  // Without it a moving wall translates at state.v_WG.
  std::function<void(Real t, RigidState& s)> motion;

  // Output of the last evaluation, world frame: fluid force (N) and torque about p_WG (N m).
  Vec3 force = Vec3::Zero();
  Vec3 torque = Vec3::Zero();
  std::size_t markers = 0;
};

}  // namespace sph

// Walls made of BCE markers on the fluid lattice: plane slabs, closed tanks and solid boxes.
//
// The lattice is origin + (i + 1/2) dx, the same as the fluid's, so the wall surface lies half
// a spacing beyond the last fluid layer and half a spacing before the first marker layer.
#pragma once

#include <string>

#include "sph/fluid_system.hpp"

namespace sph {

struct WallOptions {
  std::string name = "wall";
  BceApproach approach = BceApproach::Adami;
  int layers = 0;               // marker layers; 0: enough for one kernel support
  Vec3 velocity = Vec3::Zero(); // prescribed translation velocity, m/s (a sliding plate)
  bool track_force = false;     // sum the fluid force on the wall each step
};

// Layers needed to cover one kernel support: ceil(support / dx).
int layers_for_support(const FluidSystem& sys);
// The marker layers of a wall or body asked for `layers` (WallOptions::layers): those, or one
// kernel support's if 0.
int marker_layers(const FluidSystem& sys, int layers);

// Where a wall's markers end along an axis from lo: lo plus the whole number of spacings the
// walls below sample between lo and hi (round((hi - lo) / dx), at least one).
Real marker_extent(Real lo, Real hi, Real dx);

// A plane wall whose fluid side faces +normal (an axis, +-x, +-y or +-z). Markers fill the
// slab of `layers` spacings behind the plane `offset` (coordinate along the axis), over the
// rectangle [lo, hi] of the two other axes. Returns the group index.
int add_plane_wall(FluidSystem& sys, int axis, int side, Real offset, const Vec3& lo,
                   const Vec3& hi, const WallOptions& opt = {});

// A tank: fluid region [lo, hi] (x, y, z), walls on all sides but along periodic axes of the
// domain (a quasi-2D slab); the top (z = hi.z) is open unless closed_top. Each marker projects
// onto the nearest point of the fluid region.
int add_tank(FluidSystem& sys, const Vec3& lo, const Vec3& hi, bool closed_top,
             const WallOptions& opt = {});

// A solid box [lo, hi] (fluid outside), filled with markers at least `layers` deep from its
// surface (all of it if thinner). Each marker projects onto the nearest point of the surface.
int add_solid_box(FluidSystem& sys, const Vec3& lo, const Vec3& hi, const WallOptions& opt = {});

}  // namespace sph

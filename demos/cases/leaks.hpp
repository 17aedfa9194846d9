// Walls that hold (issue #8): a violent 3D dam break in a box tank, closed or open, with an
// optional solid obstacle, and the counter of fluid that gets into or through the walls.
//
// The tank's fluid region is 0.8 x 0.2 x 0.4 m; a column 0.2 x 0.2 x 0.2 m stands in its corner
// against the walls x = 0, y = 0, y = 0.2 and the floor, n particles over its height. The
// obstacle is a solid box 0.06 x 0.06 x 0.15 m at x = 0.5-0.56 in mid-width.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "sph/fluid_system.hpp"

namespace cases {

struct LeakSpec {
  int n = 20;               // particles over the column's height (0.2 m): dx = 0.2 / n
  double h_over_dx = 1.3;
  double alpha = 0.02;      // artificial viscosity
  sph::DensityDiffusion diffusion = sph::DensityDiffusion::Fourtakas;
  bool closed = true;       // a lid on the tank at z = 0.4
  bool obstacle = false;    // the solid box at x = 0.5
  sph::BceApproach approach = sph::BceApproach::Adami;
  double c0 = 25.0;         // speed of sound, m/s (about 14 sqrt(g H), H = 0.2 m)
  int threads = 1;
};

struct LeakGeometry {
  sph::Vec3 lo{0.0, 0.0, 0.0}, hi{0.8, 0.2, 0.4};  // the tank's fluid region, m
  bool closed = true;
  bool obstacle = false;
  sph::Vec3 olo{0.5, 0.07, 0.0}, ohi{0.56, 0.13, 0.15};  // the obstacle, m (its marker extent)
};
LeakGeometry leak_geometry(const LeakSpec& spec);

std::unique_ptr<sph::FluidSystem> make_leak_tank(const LeakSpec& spec);

// Counts the fluid in the walls, looked at after every step (check()). For a fluid centre x,
// its depth is how far it lies beyond the solid's surface: for the tank, the distance outside
// the fluid region along the worst axis (max_k of lo_k - x_k and x_k - hi_k: the markers fill
// the edges and corners of the shell, so this is the depth into the marker lattice there too);
// for the obstacle, the distance to its nearest face from inside. The first marker layer's
// centres lie at depth dx/2, the last at (L - 1/2) dx.
//   past:    depth > dx/2, the centre beyond the first marker layer's plane (into the wall);
//   through: depth > L dx, beyond every marker layer: out of the wall, the fluid has leaked.
// Over an open tank, a particle outside the tank's plan above the walls' top has spilled over
// the wall: it is counted as spilled and left out of the wall counts from then on. A particle
// that disappears (outflow removal) is counted as removed, as spilled or not.
class LeakCounter {
 public:
  LeakCounter(const sph::FluidSystem& sys, const LeakGeometry& geo);
  void check(const sph::FluidSystem& sys);

  long past_now = 0;         // past dx/2 in the last check
  long past_worst = 0;       // most past dx/2 in one check
  long entered = 0;          // distinct particles ever past dx/2
  long through = 0;          // distinct particles ever beyond all layers
  long spilled = 0;          // distinct particles that went over an open tank's walls
  long removed_spilled = 0;  // removed after spilling over the walls
  long removed_inside = 0;   // removed without having spilled: a leak (or a runaway)
  double deepest = 0.0;      // the deepest centre seen, in dx
  double deepest_time = 0.0; // when, s
  sph::Vec3 deepest_at = sph::Vec3::Zero();  // where, m
  int layers = 0;            // marker layers of the tank
  std::vector<std::size_t> new_entries;  // particle indices first past dx/2 in the last check
  // Each particle removed, as the check before its removal saw it.
  struct Removal {
    std::int64_t id = 0;
    double time = 0.0;        // the time of the check that found it gone, s
    sph::Vec3 last_at;        // its last position, m
    double last_depth = 0.0;  // its last depth beyond the solids' surfaces, dx (< 0: in the fluid region)
    double last_rho = 0.0;    // its last density, kg/m^3
    bool spilled = false;
  };
  std::vector<Removal> removals;

  // Depth of x beyond the solids' surfaces, m (<= 0: in the fluid region).
  double depth(const sph::Vec3& x) const;

 private:
  enum : std::uint8_t { kAbsent = 0, kLive = 1, kEntered = 2, kThrough = 4, kSpilled = 8 };
  LeakGeometry geo_;
  double dx_ = 0.0;
  std::int64_t id0_ = 0;
  std::vector<std::uint8_t> state_;  // per fluid id - id0_
  std::vector<std::uint8_t> seen_;
  std::vector<sph::Vec3> last_at_;  // per fluid id - id0_: the last position and density seen
  std::vector<double> last_rho_;
};

}  // namespace cases

// A body in a 3D tank of water at rest, for the resolution studies (issue #8 item 6,
// docs/VALIDATION.md "Resolution studies"): a fixed cube or sphere fully submerged, whose fluid
// force is compared with rho g V, or a box of density 500 kg/m^3 floating, whose draft is
// compared with the Archimedes draft, half its height (validation-data.md Sec. 4).
//
// The body's size is fixed and the spacing is size / across, so only the resolution changes
// from one run to the next; the tank is the body plus `margin` body sizes of fluid on each side
// (and below and above a submerged body, below a floating one).
#pragma once

#include <functional>
#include <string>

#include "sph/fluid_system.hpp"

namespace cases {

enum class BodyCase { Cube, Sphere, Floating };
const char* to_string(BodyCase c);
BodyCase parse_body_case(const std::string& s);  // "cube", "sphere", "floating"; throws

struct BodyTankSpec {
  BodyCase body = BodyCase::Cube;
  int across = 8;         // particles across the body: cube or box side, sphere diameter
  double size = 0.04;     // cube or box side, sphere diameter, m
  double margin = 1.0;    // fluid around the body on each side, in body sizes
  double g = 9.81;        // m/s^2
  double c_factor = 10.0; // c0 = c_factor sqrt(g H)
  sph::BceApproach approach = sph::BceApproach::Adami;
  // Damping of the acoustic waves: artificial viscosity plus the Shepard filter (the tank
  // tests' setting, cases::damped_tank) or plus density diffusion (the default).
  // (Approach 2, cube, 8 across: with the Shepard filter the force still drifts by -0.8% between
  // t = 0.35 and 0.6 s; with Fourtakas diffusion it stays within 0.3% from 0.3 to 1 s.)
  double alpha = 0.1;
  int shepard_every = 0;
  sph::DensityDiffusion diffusion = sph::DensityDiffusion::Fourtakas;
  double t_settle = 0.3;  // the figure is averaged over t_settle..t_end, s
  double t_end = 0.6;     // s
  double release = 0.1;   // floating box: released this fraction of its height above equilibrium
  int threads = 1;
  int relax = 0;          // iterations of the fluid's relaxation against the body (BodyDef::relax_fluid)
};

struct BodyTankResult {
  double figure = 0.0;    // mean vertical fluid force (N), or mean draft (m, see below)
  double expected = 0.0;  // rho g V (N), or half the box's height (m)
  double error = 0.0;     // (figure - expected) / expected
  double min = 0.0, max = 0.0;  // range over the averaging window (force or draft)
  double horizontal = 0.0;      // submerged: magnitude of the mean horizontal force, N
  double max_speed = 0.0;       // floating: largest body speed in the window, m/s
  // Floating: the figure is the draft below the free surface measured away from the box (the
  // mean top of the fluid columns clear of it plus dx/2), averaged over the window. Also: that
  // level (m), and the draft and level that the fluid's volume gives instead (lattice volume
  // dx^3 per particle, so a free surface that stays at the depth filled), m.
  double level = 0.0, volume_draft = 0.0, volume_level = 0.0;
  double dx = 0.0, depth = 0.0, width = 0.0;  // m
  std::size_t fluid = 0, markers = 0, removed = 0;
  long steps = 0;
  double wall_seconds = 0.0;
};

// Runs the case; on_sample(t, value) gets the vertical force or the draft after every step.
BodyTankResult run_body_tank(const BodyTankSpec& spec,
                             const std::function<void(double, double)>& on_sample = {});

}  // namespace cases

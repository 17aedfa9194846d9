// Water at rest in an open tank (validation-data.md Sec. 3), quasi-2D (periodic along y) or 3D.
#pragma once

#include <memory>

#include "sph/fluid_system.hpp"

namespace cases {

struct TankSpec {
  double width = 0.1;     // tank inner width along x, m
  double depth = 0.1;     // water depth H, m
  double height = 0.12;   // tank wall height, m
  double thickness = 0.0; // extent along y, m; 0: a quasi-2D periodic slab of 6 spacings
  int nz = 20;            // particles over the depth
  double g = 9.81;        // gravity, m/s^2
  double nu = 1e-6;       // kinematic viscosity, m^2/s
  double c_factor = 10.0; // c0 = c_factor sqrt(g H)
  double h_over_dx = 1.2;
  sph::KernelType kernel = sph::KernelType::CubicSpline;
  double alpha = 0.0;     // artificial viscosity (Monaghan 2005)
  int shepard_every = 0;  // density re-initialisation period, steps; 0: off
  sph::DensityDiffusion diffusion = sph::SolverSettings{}.density_diffusion;
  double diffusion_delta = sph::SolverSettings{}.diffusion_delta;
  double ramp = 0.0;      // gravity ramp time, s (Adami et al. 2012); 0: start hydrostatic
  sph::BceApproach approach = sph::BceApproach::Adami;
  int threads = 0;
  bool walls = true;      // false: no tank markers (the caller adds the tank, e.g. in both worlds)
};

std::unique_ptr<sph::FluidSystem> make_tank(const TankSpec& spec);

// The settled quasi-2D tank of the hydrostatic and body tests: dx = depth / nz, slab 6 dx thick,
// artificial viscosity 0.1 and Shepard re-initialisation every 20 steps.
TankSpec damped_tank(double width, double depth, double height, int nz, sph::BceApproach a);

struct HydrostaticError {
  double max_layer_error = 0.0;  // largest |layer-mean p - rho g (H - z)| below the top two layers, Pa
  double rms_error = 0.0;        // RMS over particles below the top two layers, Pa
  double max_speed = 0.0;        // m/s
  long crossed = 0;              // fluid particles beyond a wall (below the floor or outside the sides)
};
HydrostaticError hydrostatic_error(const sph::FluidSystem& sys, const TankSpec& spec);

// Pressure noise: the RMS over fluid particles of p_a minus the Shepard-smoothed pressure
// sum_b p_b V_b W_ab / sum_b V_b W_ab (fluid neighbours and a itself), Pa. Smooth fields
// (hydrostatic, an impact's pressure bulb) give a few percent of their curvature times h^2;
// acoustic particle-to-particle noise gives its full amplitude.
double pressure_noise(const sph::FluidSystem& sys);

}  // namespace cases

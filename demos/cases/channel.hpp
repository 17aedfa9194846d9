// Plane channel between walls normal to z, periodic along x and y (TR-2015-09 Sec. 3.1): the
// transient Poiseuille flow (body force) and the transient Couette flow (moving top plate).
#pragma once

#include <memory>
#include <vector>

#include "sph/fluid_system.hpp"

namespace cases {

struct ChannelSpec {
  double L = 1e-3;        // plate distance, m
  double lx = 1e-3;       // periodic length along x, m
  double ly = 0.2e-3;     // periodic length along y, m
  int nz = 30;            // fluid particles across the channel
  double force = 0.1;     // body force along x, m/s^2 (Poiseuille)
  double top_velocity = 0.0;  // top plate speed along x, m/s (Couette)
  double nu = 1e-6;       // kinematic viscosity, m^2/s
  double rho0 = 1000.0;   // density, kg/m^3
  double c_factor = 10.0; // c0 = c_factor * the flow's maximum speed
  double h_over_dx = 1.5;  // cubic spline: the lattice Laplacian is within 0.1% (2.7% low at 1.2)
  sph::KernelType kernel = sph::KernelType::CubicSpline;
  sph::BceApproach approach = sph::BceApproach::Adami;
  sph::DensityDiffusion diffusion = sph::SolverSettings{}.density_diffusion;
  int threads = 0;

  double u_max() const;  // steady maximum speed, m/s
  double exact(double z, double t) const;
};

std::unique_ptr<sph::FluidSystem> make_channel(const ChannelSpec& spec);

// Velocity error of the fluid against the exact solution at the system's time.
struct ProfileError {
  double rms = 0.0;     // RMS of (u_x - u_exact) over all fluid particles, m/s
  double max = 0.0;     // largest |u_x - u_exact|, m/s
  double cross = 0.0;   // RMS of the cross-flow velocity (y, z), m/s
};
ProfileError profile_error(const sph::FluidSystem& sys, const ChannelSpec& spec);

// The profile averaged over each fluid layer: (z, u_sph, u_exact) rows.
std::vector<std::array<double, 3>> layer_profile(const sph::FluidSystem& sys, const ChannelSpec& spec);

}  // namespace cases

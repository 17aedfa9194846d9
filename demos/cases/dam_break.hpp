// The standard 3D dam break of DualSPHysics: a water block 0.4 x 0.67 x 0.3 m in the corner of
// an open tank 1.6 x 0.67 x 0.4 m, with a 0.12 x 0.12 x 0.45 m column at x = 0.9-1.02,
// y = 0.24-0.36 m; c0 = 20 sqrt(g 0.3).
#pragma once

#include <memory>

#include "sph/fluid_system.hpp"

namespace cases {

struct DamBreakSpec {
  double dx = 0.0085;
  double h_over_dx = 1.3;
  double alpha = 0.1;  // artificial viscosity
  sph::BceApproach approach = sph::BceApproach::Adami;
  int threads = 0;
  int max_list_age = 0;  // > 0: overrides SolverSettings::max_list_age
  double neighbor_skin = -1.0;  // >= 0: overrides SolverSettings::neighbor_skin
  bool wall_backstop = sph::SolverSettings{}.wall_backstop;
  sph::DensityDiffusion diffusion = sph::SolverSettings{}.density_diffusion;
};

std::unique_ptr<sph::FluidSystem> make_dam_break(const DamBreakSpec& spec);

}  // namespace cases

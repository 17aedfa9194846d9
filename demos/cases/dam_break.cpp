#include "dam_break.hpp"

#include <cmath>

#include "sph/walls.hpp"

namespace cases {

std::unique_ptr<sph::FluidSystem> make_dam_break(const DamBreakSpec& s) {
  const double g = 9.81;
  sph::FluidParams f;
  f.nu = 1e-6;
  f.c0 = 20.0 * std::sqrt(g * 0.3);
  sph::SolverSettings st;
  st.dx = s.dx;
  st.h_over_dx = s.h_over_dx;
  st.kernel = sph::KernelType::CubicSpline;
  st.artificial_viscosity = s.alpha;
  st.density_diffusion = s.diffusion;
  st.body_force = sph::Vec3(0, 0, -g);
  st.threads = s.threads;
  if (s.max_list_age > 0) st.max_list_age = s.max_list_age;
  if (s.neighbor_skin >= 0.0) st.neighbor_skin = s.neighbor_skin;
  st.wall_backstop = s.wall_backstop;
  const double m = 5.0 * s.dx;
  st.domain.lo = sph::Vec3(-m, -m, -m);
  st.domain.hi = sph::Vec3(1.6 + m, 0.67 + m, 0.6);
  auto sys = std::make_unique<sph::FluidSystem>(f, st);
  sys->add_fluid_box(sph::Vec3(0, 0, 0), sph::Vec3(0.4, 0.67, 0.3));
  sys->set_hydrostatic(0.3, g);
  sph::WallOptions w;
  w.name = "tank";
  w.approach = s.approach;
  sph::add_tank(*sys, sph::Vec3(0, 0, 0), sph::Vec3(1.6, 0.67, 0.4), false, w);
  sph::WallOptions c = w;
  c.name = "column";
  sph::add_solid_box(*sys, sph::Vec3(0.9, 0.24, 0.0), sph::Vec3(1.02, 0.36, 0.45), c);
  return sys;
}

}  // namespace cases

// Small scenes shared by the unit tests.
#pragma once

#include <functional>
#include <memory>
#include <random>

#include "sph/fluid_system.hpp"
#include "sph/walls.hpp"

namespace test_scenes {

// Water of density 1000 kg/m^3 with the given kinematic viscosity (m^2/s) and sound speed (m/s).
inline sph::FluidParams water(double nu, double c0) {
  sph::FluidParams f;
  f.rho0 = 1000.0;
  f.nu = nu;
  f.c0 = c0;
  return f;
}

// A fully periodic box of water, 10^3 particles, with random velocities of up to 0.1 m/s.
inline std::unique_ptr<sph::FluidSystem> periodic_box(int threads, unsigned seed = 7) {
  const sph::FluidParams f = water(1e-4, 5.0);
  sph::SolverSettings s;
  s.dx = 0.01;
  s.threads = threads;
  s.domain.lo = sph::Vec3::Zero();
  s.domain.hi = sph::Vec3::Constant(0.1);
  s.domain.periodic = {true, true, true};
  auto sys = std::make_unique<sph::FluidSystem>(f, s);
  sys->add_fluid_box(s.domain.lo, s.domain.hi);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  for (auto& v : sys->particles().vel) v = sph::Vec3(u(rng), u(rng), u(rng));
  return sys;
}

// A still cube of water on the lattice, 12^3 particles of dx = 0.01 m, no walls, no gravity;
// `change` edits the settings before the system is built.
inline std::unique_ptr<sph::FluidSystem> still_block(const std::function<void(sph::SolverSettings&)>& change = {}) {
  const sph::FluidParams f = water(1e-6, 20.0);
  sph::SolverSettings s;
  s.dx = 0.01;
  s.threads = 1;
  s.domain.lo = sph::Vec3::Constant(-0.02);
  s.domain.hi = sph::Vec3::Constant(0.14);
  if (change) change(s);
  auto sys = std::make_unique<sph::FluidSystem>(f, s);
  sys->add_fluid_box(sph::Vec3::Zero(), sph::Vec3::Constant(0.12));
  return sys;
}

// A small dam break in a closed-bottom tank, under gravity: walls of the given approach,
// XSPH and Shepard filtering on so that every code path runs.
// `change` edits the settings before the system is built.
inline std::unique_ptr<sph::FluidSystem> small_dam_break(
    int threads, sph::BceApproach approach,
    sph::DensityDiffusion diffusion = sph::DensityDiffusion::None,
    const std::function<void(sph::SolverSettings&)>& change = {}) {
  const sph::FluidParams f = water(1e-6, 20.0);
  sph::SolverSettings s;
  s.dx = 0.01;
  s.threads = threads;
  s.body_force = sph::Vec3(0, 0, -9.81);
  s.xsph = 0.05;
  s.shepard_every = 10;
  s.density_diffusion = diffusion;
  s.domain.lo = sph::Vec3(-0.05, -0.05, -0.05);
  s.domain.hi = sph::Vec3(0.45, 0.15, 0.35);
  if (change) change(s);
  auto sys = std::make_unique<sph::FluidSystem>(f, s);
  sys->add_fluid_box(sph::Vec3(0, 0, 0), sph::Vec3(0.15, 0.1, 0.2));
  sys->set_hydrostatic(0.2, 9.81);
  sph::WallOptions w;
  w.approach = approach;
  w.track_force = true;
  sph::add_tank(*sys, sph::Vec3(0, 0, 0), sph::Vec3(0.4, 0.1, 0.3), false, w);
  return sys;
}

// A free block of water (no walls, no gravity) in a domain 5 cm larger on every side, with
// `thrown` particles of its top layer shot upwards at 14, 16, 18, ... m/s (slower ones are held back by the tension
// of the weakly compressible fluid): they leave the domain
// after about 0.01 s, at different steps.
inline std::unique_ptr<sph::FluidSystem> thrown_droplets(int threads, int thrown) {
  sph::FluidParams f;
  f.c0 = 20.0;
  sph::SolverSettings s;
  s.dx = 0.01;
  s.threads = threads;
  s.domain.lo = sph::Vec3::Constant(-0.05);
  s.domain.hi = sph::Vec3::Constant(0.15);
  auto sys = std::make_unique<sph::FluidSystem>(f, s);
  sys->add_fluid_box(sph::Vec3::Zero(), sph::Vec3::Constant(0.1));
  auto& ps = sys->particles();
  for (std::size_t i = 0; i < ps.size() && thrown > 0; i += 7)
    if (ps.pos[i].z() > 0.09) ps.vel[i].z() = 14.0 + 2.0 * --thrown;
  return sys;
}

}  // namespace test_scenes

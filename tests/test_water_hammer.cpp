// A column of water that fills its channel, thrown onto a floor: the one-dimensional water
// hammer. The shock's pressure behind the compression wave (Rankine-Hugoniot for the Tait
// equation, about rho c0 V); and what the floor does
// when the reflected wave comes back as tension (SolverSettings::wall_tension): a floor that
// pulls keeps the column down, one that only pushes lets it rebound whole at about V (the
// bucket scene's column before it kept the walls' tension, docs/DEMOS.md).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "sph/fluid_system.hpp"
#include "sph/walls.hpp"

namespace {

using sph::Vec3;

constexpr double kDx = 0.005, kL = 0.1, kV = 1.0, kC0 = 20.0, kRho0 = 1000.0;

// The column: 6 x 6 spacings, periodic along x and y (so it fills its channel), kL tall, its
// bottom on a plane floor at z = 0, moving down at kV; weightless, artificial viscosity 0.02.
std::unique_ptr<sph::FluidSystem> hammer(bool wall_tension) {
  sph::FluidParams f;
  f.rho0 = kRho0;
  f.c0 = kC0;
  f.nu = 1e-6;
  sph::SolverSettings s;
  s.dx = kDx;
  s.threads = 2;
  s.wall_tension = wall_tension;
  s.density_diffusion = sph::DensityDiffusion::None;
  s.artificial_viscosity = 0.02;  // as the bucket scene
  s.domain.lo = Vec3(0, 0, -0.05);
  s.domain.hi = Vec3(6 * kDx, 6 * kDx, 0.4);
  s.domain.periodic = {true, true, false};
  auto sys = std::make_unique<sph::FluidSystem>(f, s);
  sys->add_fluid_box(Vec3(0, 0, 0), Vec3(6 * kDx, 6 * kDx, kL), Vec3(0, 0, -kV));
  sph::add_plane_wall(*sys, 2, +1, 0.0, s.domain.lo, s.domain.hi);
  return sys;
}

struct Column {
  double lowest = 1e9, mean_vz = 0.0, p_bottom = 0.0;  // p_bottom: mean over z < kL / 4
};
Column look(const sph::FluidSystem& sys) {
  const auto& ps = sys.particles();
  Column c;
  long n = 0, nb = 0;
  for (std::size_t i = 0; i < ps.size(); ++i) {
    if (ps.kind[i] != sph::Kind::Fluid) continue;
    c.lowest = std::min(c.lowest, ps.pos[i].z());
    c.mean_vz += ps.vel[i].z();
    ++n;
    if (ps.pos[i].z() < 0.25 * kL) {
      c.p_bottom += ps.p[i];
      ++nb;
    }
  }
  c.mean_vz /= n;
  c.p_bottom /= nb;
  return c;
}

// The pressure behind the shock that stops the column, for the Tait equation of state
// p = (rho0 c0^2 / 7) ((rho / rho0)^7 - 1) (Rankine-Hugoniot: mass rho0 (S + V) = rho S and
// momentum p = rho0 (S + V) V, S the shock's speed from the floor): 22.0 kPa here, 10% above
// the acoustic rho0 c0 V.
double shock_pressure() {
  const double B = kRho0 * kC0 * kC0 / 7.0;
  double lo = 1.0 + 1e-6, hi = 1.2;  // x = rho / rho0
  for (int k = 0; k < 100; ++k) {
    const double x = 0.5 * (lo + hi);
    const double eos = B * (std::pow(x, 7) - 1.0), momentum = kRho0 * kV * kV * x / (x - 1.0);
    (eos > momentum ? hi : lo) = x;
  }
  return B * (std::pow(lo, 7) - 1.0);
}

}  // namespace

TEST_CASE("water hammer: the shock's pressure, and a floor that pulls keeps the column down",
          "[walls][hammer]") {
  const double p_shock = shock_pressure();
  const double t_wave = kL / kC0;  // the wave's transit, 5 ms
  for (bool tension : {true, false}) {
    auto sys = hammer(tension);
    // Half a transit: the shock has passed the bottom quarter, which is at rest at p_shock.
    sys->advance_to(0.5 * t_wave);
    const Column early = look(*sys);
    // Ten transits later: two and a half periods of a column held at its foot.
    sys->advance_to(10.5 * t_wave);
    const Column late = look(*sys);
    std::printf("water hammer, wall_tension %d: bottom-quarter pressure at t = L/(2 c0) %.0f Pa "
                "(shock %.0f, rho c0 V %.0f); at t = 10.5 L/c0 lowest z %.4f m, mean vz %.3f m/s\n",
                tension, early.p_bottom, p_shock, kRho0 * kC0 * kV, late.lowest, late.mean_vz);
    // Measured +4.4% (the ringing behind a shock that alpha 0.02 barely damps).
    CHECK(early.p_bottom == Approx(p_shock).epsilon(0.08));
    if (tension) {
      // Held at its foot: the column rings in place (its mean speed swings between about -V
      // and V), its foot on the floor and out of it: measured 0.18 dx above the surface.
      // (Without artificial viscosity the held foot is drawn into the floor, 2.4 dx deep at
      // this time: the tension of an undamped ring pulls the first layer through the markers.)
      CHECK(late.lowest < 1.0 * kDx);
      CHECK(late.lowest > -0.5 * kDx);
    } else {
      // Let go: the column leaves the floor once the wave has come back (2 L / c0) and rises
      // at about V (weightless): measured 0.944 m/s, its foot 3.6 dx up.
      CHECK(late.mean_vz > 0.7 * kV);
      CHECK(late.lowest > 2.0 * kDx);
    }
  }
}

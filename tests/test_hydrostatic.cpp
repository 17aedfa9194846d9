// Water at rest in an open tank: hydrostatic pressure, no motion, no leak (validation-data.md
// Sec. 3), both approaches (docs/VALIDATION.md).
//
// The tank starts in the hydrostatic state on the lattice. The lattice is not the particles'
// equilibrium arrangement: they rearrange in the first 0.1 s and the motion this releases is
// damped by Monaghan's artificial viscosity (alpha = 0.1); water's own viscosity would take
// minutes; after 3 s the largest speed is below 1% of sqrt(g H). The density is re-initialised by the Shepard filter every 20 steps, which removes
// most of the pressure noise. Pressure is compared layer by layer (means over dx-thick slices).
#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <cstdio>
#include <map>

#include "cases/tank.hpp"

namespace {

// Settling time, s: the largest speed falls below 1% of sqrt(g H) after about 2.5 s.
constexpr double kSettle = 3.0;

cases::HydrostaticError settle(cases::TankSpec spec, double t_end) {
  spec.alpha = 0.1;
  spec.shepard_every = 20;
  auto sys = cases::make_tank(spec);
  sys->advance_to(t_end);
  const auto e = cases::hydrostatic_error(*sys, spec);
  const double pH = sys->fluid().rho0 * spec.g * spec.depth;
  std::printf("hydrostatic %s %s: t %.2f s, %zu fluid, max layer error %.3f%% of rho g H, RMS %.3f%%, "
              "max speed %.3f%% of sqrt(gH), crossed %ld, steps %lld\n",
              spec.thickness > 0.0 ? "3D" : "quasi-2D", sph::to_string(spec.approach), sys->time(),
              sys->fluid_count(), 100 * e.max_layer_error / pH, 100 * e.rms_error / pH,
              100 * e.max_speed / std::sqrt(spec.g * spec.depth), e.crossed,
              (long long)sys->step_count());
  return e;
}

cases::TankSpec quasi_2d(sph::BceApproach a) {
  cases::TankSpec spec;
  spec.approach = a;
  return spec;
}

}  // namespace

TEST_CASE("hydrostatic tank Approach 2: pressure rho g (H - z) at rest and no leak",
          "[validation][hydrostatic]") {
  const auto spec = quasi_2d(sph::BceApproach::Adami);
  const auto e = settle(spec, kSettle);
  CHECK(e.max_layer_error < 0.02 * 1000.0 * spec.g * spec.depth);
  CHECK(e.max_speed < 0.01 * std::sqrt(spec.g * spec.depth));
  CHECK(e.crossed == 0);
}

// Label long (41 s). Measured: max layer error 0.860% of rho g H, max speed 0.818% of sqrt(gH)
// (7.47% and 7.22% while the Shepard filter read Approach 1's markers' density at their
// projection points: docs/VALIDATION.md).
TEST_CASE("hydrostatic tank Approach 1", "[long][hydrostatic]") {
  const auto spec = quasi_2d(sph::BceApproach::Projection);
  const auto e = settle(spec, kSettle);
  CHECK(e.max_layer_error < 0.02 * 1000.0 * spec.g * spec.depth);
  CHECK(e.max_speed < 0.01 * std::sqrt(spec.g * spec.depth));
  CHECK(e.crossed == 0);
}

TEST_CASE("hydrostatic tank in 3D Approach 2", "[validation][hydrostatic][3d]") {
  cases::TankSpec spec;
  spec.approach = sph::BceApproach::Adami;
  spec.width = 0.05;
  spec.thickness = 0.05;
  spec.depth = 0.05;
  spec.height = 0.06;
  spec.nz = 10;
  const auto e = settle(spec, 0.5);
  CHECK(e.max_layer_error < 0.02 * 1000.0 * spec.g * spec.depth);
  CHECK(e.crossed == 0);
}

TEST_CASE("hydrostatic tank settles with water's viscosity and density diffusion alone",
          "[validation][hydrostatic][diffusion]") {
  // No artificial viscosity, no Shepard filter: Fourtakas density diffusion (delta 0.1) takes
  // the acoustic noise out, water's viscosity (1e-6 m^2/s) what little motion is left.
  for (auto approach : {sph::BceApproach::Adami}) {
    cases::TankSpec spec = quasi_2d(approach);
    spec.diffusion = sph::DensityDiffusion::Fourtakas;
    auto sys = cases::make_tank(spec);
    sys->advance_to(kSettle);
    const auto e = cases::hydrostatic_error(*sys, spec);
    const double pH = 1000.0 * spec.g * spec.depth;
    const double noise = cases::pressure_noise(*sys);
    std::printf("hydrostatic, density diffusion only, %s: max layer error %.3f%% of rho g H, RMS %.3f%%, "
                "noise %.3f%%, max speed %.3f%% of sqrt(gH), crossed %ld\n",
                sph::to_string(approach), 100 * e.max_layer_error / pH, 100 * e.rms_error / pH,
                100 * noise / pH, 100 * e.max_speed / std::sqrt(spec.g * spec.depth), e.crossed);
    CHECK(e.max_layer_error < 0.01 * pH);
    CHECK(e.crossed == 0);
  }
}

// Hidden diagnostic (docs/VALIDATION.md, "Approach 1's contact, per layer"): the pressure of the
// fluid's bottom layers and of the floor's markers in open water, against rho0 g times the depth
// where each stands (a marker of Approach 1 at its projection point on the floor, of Approach 2
// at itself), in the tank of the buoyancy tests (0.2 m wide, water 0.15 m deep, dx = 5 mm),
// averaged over t = 0.8-1.0 s. Away from the side walls (x within 0.05-0.15 m).
// Asserted: the floor's two marker layers within a support of the fluid carry rho0 g depth
// within 1% (with the filter: Approach 2 0.9975-0.9978, Approach 1 0.9955; with Fourtakas
// diffusion both 0.9940-0.9946). Approach 1 with the filter carried 0.9790 while the filter read
// its markers' density at the projection point, not at the marker.
TEST_CASE("the floor's pressure layer by layer in open water", "[.][floor_layers]") {
  for (bool shepard : {true, false})
  for (auto approach : {sph::BceApproach::Adami, sph::BceApproach::Projection}) {
    const double H = 0.15, W = 0.2;
    auto spec = cases::damped_tank(W, H, H + 0.02, 30, approach);
    if (!shepard) {  // Fourtakas density diffusion in place of the Shepard filter
      spec.shepard_every = 0;
      spec.diffusion = sph::DensityDiffusion::Fourtakas;
    }
    std::printf("%s\n", shepard ? "Shepard filter every 20 steps" : "Fourtakas diffusion, no filter");
    auto sys = cases::make_tank(spec);
    const double dx = sys->dx(), rho0 = sys->fluid().rho0, g = spec.g;
    std::map<long, std::array<double, 4>> fluid, marker;  // layer: sum p, sum rho0 g depth, count, sum z
    sys->advance_to(0.8);
    for (int s = 0; s <= 10; ++s) {
      sys->advance_to(0.8 + 0.02 * s);
      const auto& ps = sys->particles();
      for (std::size_t i = 0; i < ps.size(); ++i) {
        const sph::Vec3& x = ps.pos[i];
        if (x.x() < 0.05 || x.x() > 0.15) continue;
        if (ps.kind[i] == sph::Kind::Fluid) {
          if (x.z() > 6 * dx) continue;
          auto& l = fluid[static_cast<long>(std::floor(x.z() / dx))];
          l[0] += ps.p[i];
          l[1] += rho0 * g * (H - x.z());
          l[2] += 1;
          l[3] += x.z();
        } else if (x.z() < 0.0) {
          const sph::Vec3 site = approach == sph::BceApproach::Projection ? ps.proj[ps.row[i]] : x;
          auto& l = marker[static_cast<long>(std::floor(x.z() / dx))];
          l[0] += ps.p[i];
          l[1] += rho0 * g * (H - site.z());
          l[2] += 1;
        }
      }
    }
    for (const auto& [k, l] : marker)
      std::printf("%s marker layer %ld (z %.4f m): p / (rho0 g depth at its site) %.5f (%g samples)\n",
                  sph::to_string(approach), k, (k + 0.5) * dx, l[0] / l[1], l[2]);
    for (const auto& [k, l] : fluid)
      std::printf("%s fluid layer %ld: mean z %.5f m, p / (rho0 g depth) %.5f (%g samples)\n",
                  sph::to_string(approach), k, l[3] / l[2], l[0] / l[1], l[2]);
    for (long k : {-1L, -2L}) {  // the layers within a support of the fluid
      const double ratio = marker.at(k)[0] / marker.at(k)[1];
      INFO(sph::to_string(approach) << (shepard ? ", Shepard" : ", Fourtakas") << ", marker layer " << k
                                    << ": p / (rho0 g depth) " << ratio);
      CHECK(std::abs(ratio - 1.0) < 0.01);
    }
  }
}

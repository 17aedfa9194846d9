// Density diffusion (delta-SPH) in the continuity equation: Molteni & Colagrossi (2009) and
// Fourtakas et al. (2019).
#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <numbers>
#include <string>

#include "scenes.hpp"

namespace {

// A periodic box at rest with the density rho0 (1 + eps sin(k x)), one wavelength along x.
std::unique_ptr<sph::FluidSystem> density_wave(sph::DensityDiffusion d, int n_per_wave) {
  sph::FluidParams f;
  f.c0 = 5.0;
  f.nu = 1e-6;
  sph::SolverSettings s;
  s.dx = 0.01;
  s.threads = 2;
  s.density_diffusion = d;
  s.fixed_dt = 1e-8;  // the continuity term ~ rho div(v_half), v_half = dt/2 a, stays negligible
  s.domain.lo = sph::Vec3::Zero();
  s.domain.hi = sph::Vec3(n_per_wave * s.dx, 0.06, 0.06);
  s.domain.periodic = {true, true, true};
  auto sys = std::make_unique<sph::FluidSystem>(f, s);
  sys->add_fluid_box(s.domain.lo, s.domain.hi);
  const double k = 2.0 * std::numbers::pi / s.domain.hi.x();
  auto& ps = sys->particles();
  for (std::size_t i = 0; i < ps.size(); ++i) ps.rho[i] = 1000.0 * (1.0 + 1e-3 * std::sin(k * ps.pos[i].x()));
  return sys;
}

}  // namespace

TEST_CASE("density diffusion: a density wave decays at delta h c0 k^2", "[diffusion]") {
  // D = delta h c0 lap(rho) = -delta h c0 k^2 (rho - rho0) for a sine wave. Brookshaw's
  // Laplacian on the lattice, 20 and 40 particles per wavelength, h = 1.2 dx; within 4%.
  for (int n : {20, 40}) {
    auto sys = density_wave(sph::DensityDiffusion::Molteni, n);
    sys->initialize();
    const std::vector<double> drho = sys->density_rates();  // at rest: the diffusion term
    const auto& ps = sys->particles();
    const double k = 2.0 * std::numbers::pi / (n * sys->dx());
    const double rate = sys->settings().diffusion_delta * sys->h() * sys->fluid().sound_speed() * k * k;
    double num = 0.0, den = 0.0, net = 0.0, gross = 0.0;
    for (std::size_t i = 0; i < ps.size(); ++i) {
      const double expected = -rate * 1000.0 * 1e-3 * std::sin(k * ps.pos[i].x());
      num += (drho[i] - expected) * (drho[i] - expected);
      den += expected * expected;
      net += ps.mass[i] / ps.rho[i] * drho[i];
      gross += std::abs(ps.mass[i] / ps.rho[i] * drho[i]);
    }
    const double err = std::sqrt(num / den);
    std::printf("density wave, %d per wavelength: relative RMS error of the diffusion rate %.4f, "
                "sum V D %.3g of sum |V D|\n", n, err, net / gross);
    // The error does not fall with the wavelength: it is the lattice's second moment of the
    // kernel at h = 1.2 dx (sum V x_ab (x) grad W + I = 3.2e-2, docs/VALIDATION.md Sec. 2).
    CHECK(err < 0.04);
    // Antisymmetric pair terms: sum_a V_a D_a vanishes, to rounding at rest (measured 3.8e-16
    // and 5.4e-16 of sum |V D|; after a step, 1.6e-8: the continuity term of its kick).
    INFO("net " << net << ", gross " << gross);
    CHECK(std::abs(net) < 1e-12 * gross);
  }
}

TEST_CASE("density diffusion: Fourtakas leaves the hydrostatic state alone, Molteni does not",
          "[diffusion]") {
  // The small dam break's column at its hydrostatic start, at rest: any drho is the diffusion
  // term.
  double max_rate[2] = {};
  int idx = 0;
  for (auto d : {sph::DensityDiffusion::Molteni, sph::DensityDiffusion::Fourtakas}) {
    auto sys = test_scenes::small_dam_break(1, sph::BceApproach::Adami, d,
                                            [](sph::SolverSettings& s) {
                                              s.fixed_dt = 1e-11;
                                              s.xsph = 0.0;
                                              s.shepard_every = 0;
                                            });
    // The equilibrium of the weakly compressible fluid, dp/dz = -rho(p) g (set_hydrostatic
    // takes p = rho0 g (H - z), 0.5% off at the floor here): with the Tait equation,
    // (rho/rho0)^(gamma-1) = 1 + (gamma-1) g (H - z) / c0^2.
    auto& ps = sys->particles();
    for (std::size_t i = 0; i < ps.size(); ++i) {
      if (ps.kind[i] != sph::Kind::Fluid) continue;
      ps.rho[i] = 1000.0 * std::pow(1.0 + 6.0 * 9.81 * (0.2 - ps.pos[i].z()) / 400.0, 1.0 / 6.0);
      ps.p[i] = sys->eos().pressure(ps.rho[i]);
      ps.mass[i] = ps.rho[i] * 1e-6;
    }
    sys->initialize();
    const std::vector<double> drho = sys->density_rates();  // as the first step's continuity pass
    for (std::size_t i = 0; i < ps.size(); ++i)
      if (ps.kind[i] == sph::Kind::Fluid) max_rate[idx] = std::max(max_rate[idx], std::abs(drho[i]));
    ++idx;
  }
  // Molteni's term, 2 delta h c0 rho0 g dz / c0^2 * (the kernel's truncation) at the floor and
  // the free surface: of order delta h g rho0 / c0 = 0.12 kg/m^3/s here.
  std::printf("hydrostatic column: max |drho/dt| Molteni %.4g, Fourtakas %.4g kg/m^3/s\n",
              max_rate[0], max_rate[1]);
  CHECK(max_rate[0] > 0.02);
  // Measured: Molteni 54.8, Fourtakas 1.7e-5 kg/m^3/s (with the slope at rho0, as Fourtakas
  // et al. write it, 1.49: the local slope of FluidSystem::continuity_impl removes that).
  CHECK(max_rate[1] < 1e-5 * max_rate[0]);
}

TEST_CASE("density diffusion: auto is Fourtakas where a hydrostatic state can stand, none elsewhere",
          "[diffusion]") {
  using D = sph::DensityDiffusion;
  const auto resolved = [](sph::Vec3 g, std::array<bool, 3> periodic, int shepard) {
    sph::FluidParams f;
    f.c0 = 10.0;
    sph::SolverSettings s;
    s.dx = 0.01;
    s.body_force = g;
    s.shepard_every = shepard;
    s.domain.lo = sph::Vec3::Zero();
    s.domain.hi = sph::Vec3::Constant(0.1);
    s.domain.periodic = periodic;
    REQUIRE(s.density_diffusion == D::Auto);  // the default (the build option unset)
    return sph::FluidSystem(f, s).settings().density_diffusion;
  };
  const sph::Vec3 g(0, 0, -9.81);
  CHECK(resolved(g, {false, false, false}, 0) == D::Fourtakas);           // a tank, a dam break
  CHECK(resolved(g, {false, true, false}, 0) == D::Fourtakas);            // a quasi-2D slab
  CHECK(resolved(g, {false, false, false}, 20) == D::None);               // the Shepard filter's remedy
  CHECK(resolved(sph::Vec3::Zero(), {false, false, false}, 0) == D::None);  // weightless
  CHECK(resolved(sph::Vec3(0.1, 0, 0), {true, true, false}, 0) == D::None);  // a driven channel
  CHECK(resolved(sph::Vec3(0.1, 0, 0), {true, true, true}, 0) == D::None);   // flow through an array
  CHECK(resolved(sph::Vec3(0.1, 0, -9.81), {true, false, false}, 0) == D::None);
  CHECK(sph::density_diffusion_from_string("auto") == D::Auto);
  CHECK(std::string(sph::to_string(D::Auto)) == "auto");
}

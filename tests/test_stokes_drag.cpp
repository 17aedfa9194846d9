// Stokes drag on a sphere (issue #8, item 5): a sphere held fixed in a fully periodic cubic box
// of fluid driven past it by a uniform body force, at Reynolds number 0.1 (diameter, mean
// velocity). The periodic box is a simple cubic array of spheres, whose Stokes drag is known:
//   F = 6 pi mu a U K(phi),  phi = (4/3) pi a^3 / L^3 (volume fraction),
//   1 / K = 1 - 1.7601 phi^(1/3) + phi - 1.5593 phi^2 + 3.9799 phi^(7/3) - 3.0734 phi^(8/3)
// (Hasimoto 1959, J. Fluid Mech. 5, 317, to phi^(1/3); the further terms Sangani & Acrivos 1982,
// Int. J. Multiphase Flow 8, 343), U the superficial velocity (the volume flux per unit area:
// the fluid's velocity averaged over the whole cell, sphere included). At phi = 0.027 the series
// gives K = 2.006 against Zick & Homsy's (1982, J. Fluid Mech. 115, 13, Table 2) numerical
// 2.008. Why a periodic array rather than a sphere towed through a large box: the correction is
// known to 0.1% (a box's wall correction is not, to 5%, at affordable box sizes), and the
// fluid needs no inflow or outflow. The inertial correction of an array is of order Re^2 (the
// isolated sphere's Oseen 3/16 Re_d is 1.9% at Re_d = 0.1, an upper bound here).
// The sphere is a static Bullet body coupled through fsi::World, its markers in layers
// parallel to the surface (fsi::sample_markers). Figures and the study: docs/VALIDATION.md,
// "Stokes drag".
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <vector>

#include "fsi/world.hpp"
#include "sph/walls.hpp"
#include "hard_bound.hpp"

using fsi::Vec3;

namespace {

constexpr double kPi = std::numbers::pi;

// The drag factor K(phi) of a simple cubic array (Sangani & Acrivos 1982, their series with the
// simple cubic coefficients; Hasimoto 1959 to phi^(1/3)).
double array_drag_factor(double phi) {
  const double c = std::cbrt(phi);
  return 1.0 / (1.0 - 1.7601 * c + phi - 1.5593 * phi * phi + 3.9799 * std::pow(c, 7) -
                3.0734 * std::pow(c, 8));
}

struct DragSpec {
  sph::BceApproach approach = sph::BceApproach::Adami;
  int across = 8;           // particles across the sphere's diameter
  int box = 32;             // the periodic cube's side, spacings
  double d = 0.01;          // sphere diameter, m
  double nu = 1e-3;         // kinematic viscosity, m^2/s
  double rho0 = 1000.0;     // kg/m^3
  double Re = 0.1;          // U d / nu, the target Reynolds number
  // h = 1.5 dx (the cubic spline's lattice Laplacian exact to 0.1%, 2.7% low at 1.2) gave the
  // same drag to 0.4% at 8 across, at twice the cost.
  double h_over_dx = 1.2;
  // The flow establishes itself by viscous diffusion over the cell, in a few L^2 / (4 pi^2 nu)
  // (0.04 s at L = 4 d); the ratio F / U is averaged over the last part of the run.
  // K over [0.1, 0.25] s and over [0.1, 0.15] s agreed to 0.3% (8 across, h = 1.5 dx).
  double t_end = 0.15;      // s
  double t_average = 0.10;  // s
  sph::NoSlip no_slip = sph::NoSlip::Mirror;
  double beta_max = 1.5;
  int relax = 0;    // iterations of the fluid's relaxation against the sphere (BodyDef::relax_fluid)
  int threads = 1;  // test programs run side by side on the shared cores

  double dx() const { return d / across; }
  double L() const { return box * dx(); }
  double a() const { return 0.5 * d; }
  double phi() const { return 4.0 / 3.0 * kPi * std::pow(a(), 3) / std::pow(L(), 3); }
  double U() const { return Re * nu / d; }  // target superficial velocity, m/s
  // The Stokes drag of the array at U, N.
  double F_expected(double U_s) const {
    return 6.0 * kPi * rho0 * nu * a() * U_s * array_drag_factor(phi());
  }
  // Speed of sound: the acoustic step 0.25 h / c0 equal to the viscous one 0.125 h^2 / nu
  // (c0 = 2 nu / h, 1.33 m/s at 8 across, h = 1.2 dx): Mach 0.008, density variations of 1e-4.
  double c0() const { return 2.0 * nu / (h_over_dx * dx()); }
};

struct DragFigures {
  double K = 0.0;           // measured F / (6 pi mu a U_s), time-averaged
  double K_expected = 0.0;  // the array's K(phi)
  double balance = 0.0;     // F / (f M): 1 in a steady state (drag holds the body force)
  double U_s = 0.0;         // superficial velocity, m/s
  double lateral = 0.0;     // |F_y, F_z| / F_x
  double seconds = 0.0;
};

DragFigures run(const DragSpec& s, const char* label) {
  const auto t0 = std::chrono::steady_clock::now();
  const double dx = s.dx(), L = s.L();
  const double K_th = array_drag_factor(s.phi());
  // The body force that holds the target velocity in a steady state: f M = F.
  const double M_fluid = s.rho0 * (1.0 - s.phi()) * L * L * L;
  const double f = s.F_expected(s.U()) / M_fluid;
  sph::FluidParams fp;
  fp.rho0 = s.rho0;
  fp.nu = s.nu;
  fp.c0 = s.c0();
  sph::SolverSettings st;
  st.dx = dx;
  st.h_over_dx = s.h_over_dx;
  st.threads = s.threads;
  st.no_slip = s.no_slip;
  st.no_slip_beta_max = s.beta_max;
  // A fully periodic box has no free surface: its pressure is relative to an arbitrary p = 0,
  // so the walls must see the fluid's tension too (SolverSettings::wall_tension; without it
  // the drag ratio fell from 0.940 to 0.853).
  st.wall_tension = true;
  st.body_force = Vec3(f, 0, 0);
  st.domain.lo = Vec3::Zero();
  st.domain.hi = Vec3::Constant(L);
  st.domain.periodic = {true, true, true};
  fsi::WorldDef wd;
  wd.gravity = Vec3::Zero();
  fsi::World fsi(std::make_unique<sph::FluidSystem>(fp, st), wd);
  sph::FluidSystem& fluid = fsi.fluid_system();
  // The fluid starts in uniform motion at the target interstitial velocity U / (1 - phi): the
  // viscous boundary layer forms in a few L^2 / (4 pi^2 nu), while the cell's mean momentum
  // would take M / (6 pi mu a K) (0.4 s at L = 4 d) to come up from rest.
  fluid.add_fluid_box(st.domain.lo, st.domain.hi, Vec3(s.U() / (1.0 - s.phi()), 0, 0));
  fsi::BodyDef d;
  d.name = "sphere";
  d.shape = rigid::ShapeKind::Sphere;
  d.motion = rigid::Motion::Static;
  d.radius = s.a();
  d.position = Vec3::Constant(0.5 * L);
  d.approach = s.approach;
  d.relax_fluid = s.relax;
  const fsi::BodyId b = fsi.add_body(d);
  fsi.initialize();  // the relaxation, before the fluid's density profile is printed

  const auto& ps = fluid.particles();
  // Superficial velocity: sum over the fluid of V u_x over the cell volume L^3.
  const auto superficial = [&] {
    double q = 0.0;
    for (std::size_t i = 0; i < ps.size(); ++i)
      if (ps.kind[i] == sph::Kind::Fluid) q += ps.mass[i] / ps.rho[i] * ps.vel[i].x();
    return q / (L * L * L);
  };
  // Fluid number density against distance from the surface, over the lattice's (1 / dx^3), in
  // bins of dx / 4 from the surface out to 2 dx: a layer depleted of fluid next to the surface
  // lets the fluid slip (docs/VALIDATION.md, circular Couette, cause 1).
  const auto shells = [&](const char* when) {
    const int nb = 8;
    std::vector<double> count(nb, 0.0);
    const Vec3 c = d.position;
    for (std::size_t i = 0; i < ps.size(); ++i) {
      if (ps.kind[i] != sph::Kind::Fluid) continue;
      const double r = (ps.pos[i] - c).norm();
      const int k = static_cast<int>(std::floor((r - s.a()) / (0.25 * dx)));
      if (k >= 0 && k < nb) count[k] += 1.0;
    }
    std::printf("  fluid density by distance from the surface (%s), bins of dx/4:", when);
    for (int k = 0; k < nb; ++k) {
      const double r0 = s.a() + 0.25 * k * dx, r1 = r0 + 0.25 * dx;
      std::printf(" %.3f", count[k] * dx * dx * dx / (4.0 / 3.0 * kPi * (r1 * r1 * r1 - r0 * r0 * r0)));
    }
    std::printf("\n");
  };
  shells("start");
  double sumF = 0.0, sumU = 0.0, sumT = 0.0, sumFyz = 0.0;
  double next_print = 0.0;
  std::printf("Stokes drag %s, %s: %d across, box %d dx (L/d = %.2f, phi = %.5f, K = %.4f), "
              "%zu fluid, %zu markers, c0 = %.3f m/s, dt = %.3e s, h = %.2f dx, no-slip %s (beta max %.2f), "
              "relaxed %d iterations\n",
              label, sph::to_string(s.approach), s.across, s.box, L / s.d, s.phi(), K_th,
              fluid.fluid_count(), fsi.marker_count(b), s.c0(), fluid.next_dt(), s.h_over_dx,
              sph::to_string(s.no_slip), s.beta_max, s.relax);
  while (fluid.time() < s.t_end * (1.0 - 1e-12)) {
    const double dt = fsi.step();
    const Vec3 F = fsi.fluid_force(b);
    if (fluid.time() >= next_print) {
      const double U_s = superficial();
      std::printf("  t = %.4f s  F_x = %.5e N  U_s = %.5e m/s  K = %.4f\n", fluid.time(), F.x(),
                  U_s, F.x() / (6.0 * kPi * s.rho0 * s.nu * s.a() * U_s));
      next_print += 0.025;
    }
    if (fluid.time() > s.t_average) {
      sumF += dt * F.x();
      sumFyz += dt * std::hypot(F.y(), F.z());
      sumU += dt * superficial();
      sumT += dt;
    }
  }
  shells("end");
  DragFigures out;
  const double F = sumF / sumT, U_s = sumU / sumT;
  out.U_s = U_s;
  out.K = F / (6.0 * kPi * s.rho0 * s.nu * s.a() * U_s);
  out.K_expected = K_th;
  out.balance = F / (f * fluid.fluid_mass());
  out.lateral = sumFyz / sumT / F;
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("  mean over [%.3f, %.3f] s: F_x = %.5e N, U_s = %.5e m/s (Re = %.4f), K = %.4f, "
              "K / K(phi) = %.4f, F / (f M) = %.4f, lateral %.2e\n",
              s.t_average, s.t_end, F, U_s, U_s * s.d / s.nu, out.K, out.K / K_th, out.balance,
              out.lateral);
  std::printf("  %lld steps, %.1f s wall\n", static_cast<long long>(fluid.step_count()), out.seconds);
  return out;
}

}  // namespace

// Target (issue #8): the drag within 5% of the array's Stokes drag. At 8 across the lattice's
// fluid meets the sphere at every offset and its edge is ragged (number density 0.45 of the bulk
// in the first quarter spacing): K / K(phi) = 0.940 with the linear no-slip extrapolation, 0.910
// with Eq. (9)'s mirror, the no-slip surface a sixth to a quarter spacing inside the true one.
// With the fluid relaxed against the markers before the first step (BodyDef::relax_fluid) it
// lines the surface, and K / K(phi) = 0.954 (docs/VALIDATION.md, "Stokes drag").
TEST_CASE("Stokes drag on a sphere in a periodic array: Approach 2, 8 across", "[validation][stokes]") {
  DragSpec s;
  s.no_slip = sph::NoSlip::Linear;
  s.relax = 400;
  const DragFigures r = run(s, "8 across");
  CHECK(r.lateral < 0.01);
  CHECK(r.K / r.K_expected == Approx(1.0).epsilon(0.05));
}

TEST_CASE("Stokes drag on a sphere in a periodic array: Approach 2, 8 across, lattice fluid",
          "[validation][stokes][!mayfail]") {
  // Without the relaxation (the fluid as the lattice leaves it): the 5% target is missed by 1%;
  // a hard bound at the figure reached (0.940) plus a margin.
  DragSpec s;
  s.no_slip = sph::NoSlip::Linear;
  const DragFigures r = run(s, "8 across, lattice fluid");
  HARD_CHECK(r.K / r.K_expected > 0.92);
  HARD_CHECK(r.K / r.K_expected < 1.05);
  CHECK(r.K / r.K_expected == Approx(1.0).epsilon(0.05));
}

TEST_CASE("Stokes drag on a sphere in a periodic array: Approach 2, 12 across", "[long][stokes]") {
  DragSpec s;
  s.no_slip = sph::NoSlip::Linear;
  s.across = 12;
  s.box = 48;
  // Measured: K / K(phi) = 0.956 (Eq. (9)'s mirror: 0.938), 2.7 min on one busy core.
  const DragFigures r = run(s, "12 across");
  CHECK(r.lateral < 0.01);
  CHECK(r.K / r.K_expected == Approx(1.0).epsilon(0.05));
}

// One run with the spec taken from the environment (STOKES_ACROSS, STOKES_BOX, STOKES_H,
// STOKES_APPROACH = 1 or 2, STOKES_LINEAR = 1 for the linear no-slip, STOKES_BETA_MAX,
// STOKES_T_END, STOKES_T_AVERAGE, STOKES_RELAX iterations), for the studies in docs/VALIDATION.md (hidden).
TEST_CASE("Stokes drag: one run from the environment", "[.][stokes_env]") {
  DragSpec s;
  const auto env = [](const char* name, double fallback) {
    const char* v = std::getenv(name);
    return v ? std::atof(v) : fallback;
  };
  s.across = static_cast<int>(env("STOKES_ACROSS", s.across));
  s.box = static_cast<int>(env("STOKES_BOX", 4 * s.across));
  s.h_over_dx = env("STOKES_H", s.h_over_dx);
  s.approach = env("STOKES_APPROACH", 2) == 1 ? sph::BceApproach::Projection : sph::BceApproach::Adami;
  s.t_end = env("STOKES_T_END", s.t_end);
  s.no_slip = env("STOKES_LINEAR", 0) != 0 ? sph::NoSlip::Linear : sph::NoSlip::Mirror;
  s.beta_max = env("STOKES_BETA_MAX", s.beta_max);
  s.t_average = env("STOKES_T_AVERAGE", s.t_average);
  s.relax = static_cast<int>(env("STOKES_RELAX", 0));
  run(s, "study");
}

// The linear no-slip extrapolation (sph::NoSlip::Linear) continues a linear shear flow into a
// plane wall exactly: every wetted marker carries u = gamma z at its own depth z < 0, whatever
// the fluid's distance from the wall. Eq. (9)'s mirror (NoSlip::Mirror) gives the first layer
// -gamma z_f, z_f the fluid's kernel-weighted mean height, instead.
TEST_CASE("linear no-slip extrapolation continues a shear flow into a plane wall", "[stokes][no_slip]") {
  for (double offset : {0.0, 0.3}) {  // the wall surface half a spacing, or 0.2 dx, below the fluid
    DYNAMIC_SECTION("offset " << offset << " dx") {
      const double dx = 1e-3, gamma = 10.0;
      sph::FluidParams fp;
      fp.nu = 1e-4;
      fp.c0 = 1.0;
      sph::SolverSettings st;
      st.dx = dx;
      st.h_over_dx = 1.5;
      st.threads = 1;
      st.no_slip = sph::NoSlip::Linear;
      st.no_slip_beta_max = 100.0;
      st.domain.lo = Vec3(0, 0, -6 * dx);
      st.domain.hi = Vec3(8 * dx, 8 * dx, 12 * dx);
      st.domain.periodic = {true, true, false};
      fsi::WorldDef wd;
  wd.gravity = Vec3::Zero();
  fsi::World fsi(std::make_unique<sph::FluidSystem>(fp, st), wd);
  sph::FluidSystem& fluid = fsi.fluid_system();
      fluid.add_fluid_box(Vec3(0, 0, 0), Vec3(8 * dx, 8 * dx, 10 * dx));
      // The wall surface at z = -offset dx: the markers' slab behind it.
      sph::add_plane_wall(fluid, 2, +1, -offset * dx, st.domain.lo, st.domain.hi);
      auto& ps = fluid.particles();
      for (std::size_t i = 0; i < ps.size(); ++i)
        if (ps.kind[i] == sph::Kind::Fluid) ps.vel[i] = Vec3(gamma * (ps.pos[i].z() + offset * dx), 0, 0);
      fluid.initialize();
      double worst = 0.0;
      int wetted = 0;
      for (std::size_t i = 0; i < ps.size(); ++i) {
        if (ps.kind[i] == sph::Kind::Fluid || ps.pos[i].z() < -offset * dx - 1.6 * dx) continue;  // the two layers the fluid reaches
        const double exact = gamma * (ps.pos[i].z() + offset * dx);  // < 0 inside the wall
        worst = std::max(worst, std::abs(ps.vvis[i].x() - exact) / (gamma * dx));
        ++wetted;
      }
      std::printf("linear no-slip, wall offset %.1f dx: %d markers of the first two layers, "
                  "largest |vvis - gamma z| = %.2e gamma dx\n", offset, wetted, worst);
      CHECK(wetted > 0);
      CHECK(worst < 1e-9);
    }
  }
}

// Buoyant bodies on and near a tank floor (issue #8): a light box started on the floor lifts off
// and floats at its Archimedes draft, and a fixed 3D box near or on the floor feels rho g V.
// Without marker contacts the face pressed against the floor has no fluid to push it, and the
// body is held down (docs/VALIDATION.md, "Bodies near and on walls").
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "cases/tank.hpp"
#include "fsi/world.hpp"

using fsi::Vec3;

namespace {

// The free surface above (x, ly/2) of a quasi-2D tank periodic along y: the height where the
// fluid's kernel-weighted volume fraction sum_b V_b W(x - x_b) falls through 1/2.
double surface_height(const sph::FluidSystem& fluid, double x, double ly, double z_lo, double z_hi) {
  const auto& ps = fluid.particles();
  const sph::Kernel& K = fluid.kernel();
  const double step = 0.02 * fluid.dx();
  double prev = 1.0;
  for (double z = z_lo; z <= z_hi; z += step) {
    double c = 0.0;
    for (std::size_t i = 0; i < ps.size(); ++i) {
      if (ps.kind[i] != sph::Kind::Fluid) continue;
      double dy = std::abs(ps.pos[i].y() - 0.5 * ly);
      dy = std::min(dy, ly - dy);
      const double r = std::sqrt(std::pow(ps.pos[i].x() - x, 2) + dy * dy + std::pow(ps.pos[i].z() - z, 2));
      if (r < K.support()) c += ps.mass[i] / ps.rho[i] * K.W(r);
    }
    if (c < 0.5) return z - step * (0.5 - c) / (prev - c);
    prev = c;
  }
  return z_hi;
}

struct LiftOff {
  double lift_time = -1.0;   // when the bottom first rose one spacing above the floor, s
  double mean_draft = 0.0;   // over the last second, below the measured free surface
  double expected = 0.0;     // Archimedes: (rho_s / rho0) times the box height
  double surface = 0.0;      // measured free surface away from the box, mean over the last second
  double surface_expected = 0.0;
  double max_speed_late = 0.0;  // largest body speed over the last second, m/s
  double early_draft = 0.0;     // over t_early - 1 .. t_early (0: not asked for), m
};

// A quasi-2D box of density rho_s (0.04 x slab x 0.04 m) starts at rest on the floor of a tank
// of still water 0.1 m deep, fully submerged, and is free to move in the x-z plane.
// LIFTOFF_NZ sets the particles over the depth (default 20, the box 8 spacings across), for the
// resolution study of docs/VALIDATION.md.
// t_early > 0 also gives the draft over the second before t_early, to follow the settling.
LiftOff light_box_on_floor(sph::BceApproach approach, double rho_s, double t_end, double t_early = 0.0) {
  const double g = 9.81, W = 0.2, H = 0.1, half = 0.02;
  const char* nz_env = std::getenv("LIFTOFF_NZ");
  const int nz = nz_env ? std::atoi(nz_env) : 20;
  cases::TankSpec spec = cases::damped_tank(W, H, H + 0.03, nz, approach);
  spec.walls = false;  // added below in both worlds, so that Bullet holds the box on the floor
  // Density diffusion instead of the Shepard filter: with the filter the free surface's
  // pressure sits 0.8 mm (0.16 dx) below its kernel surface and the draft came out 4.6% deep;
  // with the Fourtakas term 0.35 mm (docs/VALIDATION.md).
  spec.shepard_every = 0;
  spec.diffusion = sph::DensityDiffusion::Fourtakas;
  // LIFTOFF_DELTA and LIFTOFF_ALPHA change the diffusion's delta and the artificial viscosity,
  // for docs/VALIDATION.md's study of the slow settling.
  if (const char* e = std::getenv("LIFTOFF_DELTA")) spec.diffusion_delta = std::atof(e);
  if (const char* e = std::getenv("LIFTOFF_ALPHA")) spec.alpha = std::atof(e);
  auto fluid_ptr = cases::make_tank(spec);
  sph::FluidSystem& fluid = *fluid_ptr;
  const double dx = fluid.dx(), ly = 6 * dx;
  fsi::WorldDef wd;
  wd.gravity = Vec3(0, 0, -g);
  fsi::World fsi(std::move(fluid_ptr), wd);
  fsi.add_wall({.name = "tank", .type = fsi::WallType::Tank, .lo = Vec3::Zero(), .hi = Vec3(W, ly, H + 0.03),
                .approach = approach, .track_force = true});
  fsi::BodyDef d;
  d.name = "light box";
  d.shape = rigid::ShapeKind::Box;
  d.half_extents = Vec3(half, 0.5 * ly, half);
  d.density = rho_s;
  // Resting on the floor; LIFTOFF_START (m) starts its bottom that high instead, afloat, for
  // docs/VALIDATION.md (the same box without the lift-off's history).
  const char* start_env = std::getenv("LIFTOFF_START");
  d.position = Vec3(0.5 * W, 0.5 * ly, half + (start_env ? std::atof(start_env) : 0.0));
  d.linear_factor = Vec3(1, 0, 1);
  d.angular_factor = Vec3(0, 1, 0);
  d.approach = approach;
  const auto b = fsi.add_body(d);

  LiftOff r;
  r.expected = rho_s / 1000.0 * 2.0 * half;
  // The fluid inside the box was removed at the start; afloat, the box displaces only
  // (rho_s / rho0) of its volume, so the surface falls by the rest over the tank's section.
  const double V = 2.0 * half * ly * 2.0 * half;
  r.surface_expected = H - (1.0 - rho_s / 1000.0) * V / (W * ly);
  double draft_sum = 0.0, surf_sum = 0.0, under_offset = 0.0, first_gap = 0.0, early_sum = 0.0;
  long n = 0, n_under = 0, n_first = 0, n_early = 0;
  // The free surface halfway between the tank wall and the box.
  const auto surface_now = [&] { return surface_height(fluid, 0.25 * W - 0.5 * half, ly, H - 4 * dx, H + 2 * dx); };
  while (fluid.time() < t_end) {
    fsi.step();
    const fsi::BodyState s = fsi.body_state(b);
    if (r.lift_time < 0.0 && s.position.z() - half > dx) r.lift_time = fluid.time();
    if (t_early > 0.0 && fluid.time() >= t_early - 1.0 && fluid.time() < t_early && fluid.step_count() % 20 == 0) {
      early_sum += surface_now() - (s.position.z() - half);
      ++n_early;
    }
    if (fluid.time() < t_end - 1.0) continue;
    r.max_speed_late = std::max(r.max_speed_late, s.velocity.norm());
    if (fluid.step_count() % 20 != 0) continue;
    const double surface = surface_now();
    surf_sum += surface;
    draft_sum += surface - (s.position.z() - half);
    ++n;
    // The fluid under the middle half of the box, within 2.5 spacings of its bottom: its pressure
    // against rho g times its depth below the measured surface, and the first layer's distance.
    const double zb = s.position.z() - half;
    const auto& ps = fluid.particles();
    for (std::size_t i = 0; i < ps.size(); ++i) {
      if (ps.kind[i] != sph::Kind::Fluid) continue;
      const Vec3& x = ps.pos[i];
      if (std::abs(x.x() - s.position.x()) > 0.5 * half || x.z() > zb || x.z() < zb - 2.5 * dx) continue;
      under_offset += ps.p[i] / (1000.0 * g) - (surface - x.z());
      ++n_under;
      if (zb - x.z() < dx) {
        first_gap += zb - x.z();
        ++n_first;
      }
    }
  }
  r.mean_draft = draft_sum / n;
  r.surface = surf_sum / n;
  if (n_early > 0) {
    r.early_draft = early_sum / n_early;
    std::printf("  draft over t = %.1f-%.1f s: %.5f m (error %.2f%%)\n", t_early - 1.0, t_early, r.early_draft,
                100.0 * (r.early_draft - r.expected) / r.expected);
  }
  std::printf("  fluid under the box, within 2.5 dx of its bottom: pressure zero %.2f mm above the measured "
              "surface; the first layer's centres %.3f dx below the bottom\n",
              1000.0 * under_offset / std::max(1L, n_under), first_gap / std::max(1L, n_first) / dx);
  std::printf("light box (%.0f kg/m^3, %d particles over the depth) on the floor, %s: lifted off at t = %.3f s; draft %.5f m over the "
              "last 1 s (Archimedes %.5f m, error %.2f%%); surface %.5f m measured, %.5f m by volume; "
              "max speed %.4f m/s\n",
              rho_s, nz, sph::to_string(approach), r.lift_time, r.mean_draft, r.expected,
              100.0 * (r.mean_draft - r.expected) / r.expected, r.surface, r.surface_expected,
              r.max_speed_late);
  return r;
}

// A box held fixed (Bullet static) at `centre`.
fsi::BodyDef held_box(const char* name, const Vec3& half, const Vec3& centre, sph::BceApproach approach) {
  fsi::BodyDef d;
  d.name = name;
  d.shape = rigid::ShapeKind::Box;
  d.motion = rigid::Motion::Static;
  d.half_extents = half;
  d.position = centre;
  d.approach = approach;
  return d;
}

// A box held fixed in the tank `fluid` (its bottom `gap` above the floor, centred in x and y):
// the mean vertical fluid force over t = t0..t1.
double held_box_force(std::unique_ptr<sph::FluidSystem> fluid_ptr, sph::BceApproach approach,
                      const Vec3& half, const Vec3& centre, double t0, double t1) {
  fsi::World fsi(std::move(fluid_ptr), fsi::WorldDef{});
  const sph::FluidSystem& fluid = fsi.fluid_system();
  const auto b = fsi.add_body(held_box("held box", half, centre, approach));
  fsi.advance_to(t0);
  double sum = 0.0;
  long n = 0;
  while (fluid.time() < t1) {
    fsi.step();
    sum += fsi.fluid_force(b).z();
    ++n;
  }
  return sum / n;
}

// The lift-off tank with the box held fixed, its bottom `gap` above the floor: the fluid force
// averaged over t = 0.3-0.4 s.
double fixed_box_force(sph::BceApproach approach, double gap) {
  const double g = 9.81, W = 0.2, H = 0.1, half = 0.02;
  cases::TankSpec spec = cases::damped_tank(W, H, H + 0.03, 20, approach);
  auto fluid_ptr = cases::make_tank(spec);
  const double dx = fluid_ptr->dx(), ly = 6 * dx;
  const double f = held_box_force(std::move(fluid_ptr), approach, Vec3(half, 0.5 * ly, half), Vec3(0.5 * W, 0.5 * ly, half + gap), 0.3, 0.4);
  const double rgv = 1000.0 * g * 2.0 * half * ly * 2.0 * half;
  std::printf("fixed box %s, gap %.3f dx: force %.5f N = %.4f rho g V\n", sph::to_string(approach),
              gap / dx, f, f / rgv);
  return f;
}

struct Force3D {
  double fz = 0.0, expected = 0.0;
};

// A fixed 3D cube (0.04 m, 8 spacings) in a 3D tank 0.12 x 0.12 m of water 0.07 m deep, its
// bottom `gap` above the floor; the fluid force averaged over t = 0.5-0.6 s.
Force3D cube_near_floor(sph::BceApproach approach, double gap) {
  const double g = 9.81, W = 0.12, H = 0.07, a = 0.02;
  cases::TankSpec spec = cases::damped_tank(W, H, H + 0.02, 14, approach);
  spec.thickness = W;
  auto fluid_ptr = cases::make_tank(spec);
  const double dx = fluid_ptr->dx();
  const double f = held_box_force(std::move(fluid_ptr), approach, Vec3::Constant(a), Vec3(0.5 * W, 0.5 * W, gap + a), 0.5, 0.6);
  Force3D r{f, 1000.0 * g * 8.0 * a * a * a};
  std::printf("3D cube %s, bottom %.1f dx above the floor: fluid force %.5f N, rho g V %.5f N, error %.2f%%\n",
              sph::to_string(approach), gap / dx, r.fz, r.expected,
              100.0 * (r.fz - r.expected) / r.expected);
  return r;
}

}  // namespace

TEST_CASE("a light box started on the floor lifts off and floats at its draft",
          "[long][near_wall][liftoff]") {
  // Target: the Archimedes draft within 2%, once the box has settled: the draft below the
  // measured surface over t = 19-20 s. Measured +1.00% (2026-12-24, 9b4e5b8), lift-off at
  // 0.203 s. The lift-off leaves the fluid under the box short of pressure (0.5 mm of water),
  // which decays over seconds, ten times slower than a real box would settle: the draft was
  // +4.86% over 2.5-3.5 s, +2.77% over 6-7 s, +1.70% over 11-12 s and +1.39% over 19-20 s with
  // the rebuild test before 3c64ea6; with today's, whose rebuilds fall at other steps and so
  // change the sums at the rounding level, +2.07% over 11-12 s and +1.00% over 19-20 s. So the
  // settled figure is asserted, and the settling itself is held by a bound on the draft over
  // 11-12 s at the figures reached plus half a percent. The same box started afloat gives
  // -0.21% over 6-7 s (docs/VALIDATION.md). Without closing the contact gap
  // (FluidSystem::contact_separation) it hovered 0.3 mm above the floor for good.
  const LiftOff r = light_box_on_floor(sph::BceApproach::Adami, 800.0, 20.0, 12.0);
  CHECK(r.lift_time > 0.0);
  CHECK(r.lift_time < 0.5);
  CHECK(r.max_speed_late < 0.02);
  // The surface the draft is measured from is the one the volume balance gives.
  CHECK(r.surface == Approx(r.surface_expected).margin(0.25 * 0.005));
  CHECK(r.mean_draft == Approx(r.expected).epsilon(0.02));
  CHECK(r.early_draft == Approx(r.expected).epsilon(0.026));
}

TEST_CASE("a 3D cube one spacing above and resting on the floor feels rho g V",
          "[long][near_wall][near_wall_3d]") {
  // Measured: Approach 2 -0.22% (one spacing), +1.60% (resting); Approach 1 +0.18% (one spacing;
  // -1.22% before the Shepard filter read its markers at the density of their own depth).
  for (auto [approach, gap_dx] : {std::pair{sph::BceApproach::Adami, 1.0}, std::pair{sph::BceApproach::Adami, 0.0},
                                  std::pair{sph::BceApproach::Projection, 1.0}}) {
    DYNAMIC_SECTION(sph::to_string(approach) << ", gap " << gap_dx << " dx") {
      const Force3D r = cube_near_floor(approach, gap_dx * 0.005);
      CHECK(r.fz == Approx(r.expected).epsilon(0.05));
    }
  }
}

TEST_CASE("a 3D cube resting on the floor feels rho g V Approach 1", "[long][near_wall][near_wall_3d]") {
  // Measured -0.17% since the Shepard filter reads Approach 1's markers at the density of their
  // own depth (-2.34% before; -5.55% before the contact pairs weighed the markers by their
  // lattice volumes, -7.95% before the projection points took the hydrostatic term:
  // docs/VALIDATION.md).
  const Force3D r = cube_near_floor(sph::BceApproach::Projection, 0.0);
  CHECK(r.fz == Approx(r.expected).epsilon(0.05));
}

// The force on the box held at small gaps above the floor, for docs/VALIDATION.md (hidden).
TEST_CASE("fluid force on a box held just above the floor", "[.][gap_scan]") {
  for (double gap_dx : {0.0, 0.05, 0.1, 0.2, 0.5, 1.0}) fixed_box_force(sph::BceApproach::Adami, gap_dx * 0.005);
}

// The lift-off case carried to t = 7 s (LIFTOFF_END: another end), its draft over the last
// second, to follow how the box settles (docs/VALIDATION.md, hidden). LIFTOFF_APPROACH=1 runs
// it with Approach 1.
TEST_CASE("a light box started on the floor, carried to t = 7 s", "[.][liftoff_late]") {
  const char* end_env = std::getenv("LIFTOFF_END");  // another end time, s
  const char* approach_env = std::getenv("LIFTOFF_APPROACH");
  const auto approach = approach_env && std::string(approach_env) == "1" ? sph::BceApproach::Projection
                                                                          : sph::BceApproach::Adami;
  const double end = end_env ? std::atof(end_env) : 7.0;
  const LiftOff r = light_box_on_floor(approach, 800.0, end, end > 12.0 ? 12.0 : 0.0);
  CHECK(r.mean_draft == Approx(r.expected).epsilon(0.02));
}

// The lift-off box held fixed through the free surface, its bottom `depth` below the still
// surface, the fluid on its start lattice: the vertical fluid force over t = 0.3-0.4 s against
// rho g A times the depth below the measured surface, and the pressure of the fluid under the
// box, away from it and (submerged) over it. Measured (docs/VALIDATION.md): Approach 2 +2.03%
// with the face midway between fluid layers, -1.46% with it 0.1 dx above one (Approach 1 +3.98%
// and -3.56%), so the 2% asserted here is missed; the force follows where the fluid's layers
// stand under the face. Hidden: a diagnostic.
TEST_CASE("a box held through the free surface feels rho g A d", "[.][waterline_box]") {
  const double g = 9.81, W = 0.2, H = 0.1, half = 0.02;
  for (auto approach : {sph::BceApproach::Adami, sph::BceApproach::Projection})
    for (double depth : {0.035, 0.032, 0.075}) {  // 0.075: submerged, its top 0.035 m deep
      cases::TankSpec spec = cases::damped_tank(W, H, H + 0.03, 20, approach);
      spec.shepard_every = 0;  // as in the lift-off case
      spec.diffusion = sph::DensityDiffusion::Fourtakas;
      auto fluid_ptr = cases::make_tank(spec);
      const double dx = fluid_ptr->dx(), ly = 6 * dx;
      fsi::World fsi(std::move(fluid_ptr), fsi::WorldDef{});
      const sph::FluidSystem& fluid = fsi.fluid_system();
      const auto b = fsi.add_body(held_box("waterline box", Vec3(half, 0.5 * ly, half),
                                           Vec3(0.5 * W, 0.5 * ly, H - depth + half), approach));
      fsi.advance_to(0.3);
      double sum = 0.0, surf = 0.0;
      long n = 0, ns = 0;
      std::vector<std::pair<double, double>> away, under, over;  // (p, z) samples
      while (fluid.time() < 0.4) {
        fsi.step();
        sum += fsi.fluid_force(b).z();
        ++n;
        if (fluid.step_count() % 20 == 0) {
          surf += surface_height(fluid, 0.25 * W - 0.5 * half, ly, H - 4 * dx, H + 2 * dx);
          ++ns;
          const auto& ps = fluid.particles();
          for (std::size_t i = 0; i < ps.size(); ++i) {
            if (ps.kind[i] != sph::Kind::Fluid) continue;
            const Vec3& x = ps.pos[i];
            const double top = H - depth + 2.0 * half;
            if (std::abs(x.x() - 0.5 * W) < 0.01 && x.z() > top && x.z() < top + 2.5 * dx)
              over.push_back({ps.p[i], x.z()});
            if (x.z() < H - depth - 2.5 * dx || x.z() > H - depth) continue;
            if (std::abs(x.x() - 0.04) < 0.02) away.push_back({ps.p[i], x.z()});
            if (std::abs(x.x() - 0.5 * W) < 0.01) under.push_back({ps.p[i], x.z()});
          }
        }
      }
      const double f = sum / n, zs = surf / ns, zb = H - depth;
      // The mean pressure of the fluid layers just below the box's bottom, under it and away
      // from it, as a depth below the measured surface less the layers' mean depth.
      for (const auto& [what, v] : {std::pair{"away from", &away}, std::pair{"under", &under}, std::pair{"over", &over}}) {
        if (v->empty()) continue;
        double pm = 0.0, zm = 0.0;
        for (const auto& [pp, z] : *v) {
          pm += pp;
          zm += z;
        }
        pm /= v->size();
        zm /= v->size();
        std::printf("  fluid %s the box, mean z %.5f m: p / (rho g) %.5f m, depth below z_s %.5f m "
                    "(pressure zero %.2f mm above z_s)\n", what, zm, pm / (1000.0 * g), zs - zm,
                    1000.0 * (pm / (1000.0 * g) - (zs - zm)));
      }
      const double rgA = 1000.0 * g * 2.0 * half * ly;
      if (depth > 2.0 * half) {  // submerged: rho g V
        std::printf("submerged box %s, bottom %.4f m: force %.5f N against rho g V %.5f N: %+.2f%%\n",
                    sph::to_string(approach), zb, f, rgA * 2.0 * half, 100.0 * (f / (rgA * 2.0 * half) - 1.0));
        continue;
      }
      std::printf("waterline box %s, bottom %.4f m: force %.5f N; rho g A (z_s - z_b) %.5f N (z_s %.5f m): "
                  "ratio %.4f; as a depth %.5f m (%.2f%% of z_s - z_b)\n",
                  sph::to_string(approach), zb, f, rgA * (zs - zb), zs, f / (rgA * (zs - zb)), f / rgA,
                  100.0 * (f / rgA - (zs - zb)) / (zs - zb));
      CHECK(f == Approx(rgA * (zs - zb)).epsilon(0.02));
    }
}

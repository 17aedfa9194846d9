// A box of half the density of water floats at half its height (validation-data.md Sec. 4),
// and stays there, in both approaches.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>

#include "fsi/world.hpp"
#include "cases/tank.hpp"

using fsi::Vec3;

namespace {

struct Float {
  double mean_draft = 0, min_draft = 1e9, max_draft = -1e9, expected = 0, max_speed = 0;
};

Float floating_box(sph::BceApproach approach, double t_end) {
  const double g = 9.81, H = 0.15, W = 0.3, dx = 0.005, ly = 6 * dx, half = 0.025;
  const auto tank = cases::damped_tank(W, H, H + 0.05, static_cast<int>(std::lround(H / dx)), approach);
  auto fluid_ptr = cases::make_tank(tank);
  sph::FluidSystem& fluid = *fluid_ptr;
  fsi::WorldDef wd;
  wd.gravity = Vec3(0, 0, -g);
  fsi::World fsi(std::move(fluid_ptr), wd);
  fsi::BodyDef d;
  d.name = "floating box";
  d.shape = rigid::ShapeKind::Box;
  d.half_extents = Vec3(half, 0.5 * ly, half);
  d.density = 500.0;
  // Released 10% of its height above the equilibrium (centre at the free surface).
  d.position = Vec3(0.5 * W, 0.5 * ly, H + 0.1 * 2.0 * half);
  d.linear_factor = Vec3(1, 0, 1);  // quasi-2D: moves in the x-z plane, turns about y
  d.angular_factor = Vec3(0, 1, 0);
  d.approach = approach;
  const fsi::BodyId id = fsi.add_body(d);
  const rigid::RigidWorld& world = fsi.rigid_world();
  // The fluid the box displaces at equilibrium was removed with the overlap: the free surface
  // stays at H, and the draft is H - (z_centre - half).
  Float r;
  r.expected = 0.5 * 2.0 * half;
  double sum = 0.0;
  int n = 0;
  while (fluid.time() < t_end) {
    fsi.step();
    const auto s = world.state(fsi.rigid_id(id));
    if (fluid.time() < 1.0) continue;  // settling
    const double draft = H - (s.position.z() - half);
    sum += draft;
    ++n;
    r.min_draft = std::min(r.min_draft, draft);
    r.max_draft = std::max(r.max_draft, draft);
    r.max_speed = std::max(r.max_speed, s.velocity.norm());
  }
  r.mean_draft = sum / n;
  std::printf("floating %s: draft mean %.5f m (expected %.5f, error %.2f%%), range %.5f - %.5f m, "
              "max body speed %.4f m/s over t = 1-%.1f s\n",
              sph::to_string(approach), r.mean_draft, r.expected,
              100.0 * (r.mean_draft - r.expected) / r.expected, r.min_draft, r.max_draft,
              r.max_speed, t_end);
  return r;
}

}  // namespace

TEST_CASE("floating box settles at half its height Approach 2", "[validation][floating]") {
  const auto r = floating_box(sph::BceApproach::Adami, 2.0);
  CHECK(r.mean_draft == Approx(r.expected).epsilon(0.03));
  // It stays there: no drift, no blow-up over the 1 s after settling.
  CHECK(r.max_draft - r.min_draft < 0.1 * r.expected);
  CHECK(r.max_speed < 0.05);
}

TEST_CASE("floating box settles at half its height Approach 1", "[validation][floating][long]") {
  // Held to the Approach 2 bounds. Measured: draft -1.85%, range 5.2% of the draft, 0.015 m/s
  // (a reported case, [!mayfail], until the Shepard filter read Approach 1's markers at the
  // density of their own depth: docs/VALIDATION.md).
  const auto r = floating_box(sph::BceApproach::Projection, 3.0);
  CHECK(r.mean_draft == Approx(r.expected).epsilon(0.03));
  CHECK(r.max_draft - r.min_draft < 0.1 * r.expected);
  CHECK(r.max_speed < 0.05);
}

// Archimedes: a fixed box fully submerged in a hydrostatic tank feels rho g V upward
// (validation-data.md Sec. 4), for both approaches.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>

#include "fsi/coupling.hpp"
#include "cases/tank.hpp"

using fsi::Vec3;

namespace {

struct Result {
  Vec3 force, torque;
  double expected;
};

Result submerged_box(sph::BceApproach approach) {
  const double g = 9.81, H = 0.15, W = 0.2, dx = 0.005, ly = 6 * dx;
  const auto tank = cases::damped_tank(W, H, H + 0.02, static_cast<int>(std::lround(H / dx)), approach);
  auto fluid_ptr = cases::make_tank(tank);
  sph::FluidSystem& fluid = *fluid_ptr;
  rigid::RigidWorld world(Vec3(0, 0, -g));
  rigid::BodyDesc d;
  d.name = "submerged box";
  d.shape = rigid::ShapeKind::Box;
  d.motion = rigid::Motion::Static;  // held fixed
  d.half_extents = Vec3(0.02, 0.5 * ly, 0.02);  // spans the periodic slab: a 2D bar
  d.position = Vec3(0.1, 0.5 * ly, 0.07);
  const auto id = world.add_body(d);
  fsi::FsiSystem fsi(fluid, world);
  fsi::CouplingOptions o;
  o.approach = approach;
  const auto b = fsi.add_body(id, d, o);
  fsi.advance_to(0.8);
  // Average over the last 0.2 s: the remaining acoustic oscillation averages out.
  Vec3 F = Vec3::Zero(), T = Vec3::Zero();
  int n = 0;
  while (fluid.time() < 1.0) {
    fsi.step();
    F += fsi.fluid_force(b);
    T += fsi.fluid_torque(b);
    ++n;
  }
  const double V = 0.04 * ly * 0.04;
  Result r{F / n, T / n, 1000.0 * g * V};
  std::printf("buoyancy %s: force (%.5f, %.5f, %.5f) N, rho g V %.5f N, error %.2f%%, torque %.2e N m\n",
              sph::to_string(approach), r.force.x(), r.force.y(), r.force.z(), r.expected,
              100.0 * (r.force.z() - r.expected) / r.expected, r.torque.norm());
  return r;
}

void check(const Result& r) {
  CHECK(r.force.z() == Approx(r.expected).epsilon(0.03));
  CHECK(std::abs(r.force.x()) < 0.03 * r.expected);
  // Torque about the centre: small against rho g V times the box's half size.
  CHECK(r.torque.norm() < 0.03 * r.expected * 0.02);
}

}  // namespace

TEST_CASE("buoyancy of a fixed submerged box Approach 2", "[validation][buoyancy]") {
  check(submerged_box(sph::BceApproach::Adami));
}

TEST_CASE("buoyancy of a fixed submerged box Approach 1", "[validation][buoyancy]") {
  check(submerged_box(sph::BceApproach::Projection));
}

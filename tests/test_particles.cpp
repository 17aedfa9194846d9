// ParticleSet's reorders: every field follows its particle, the markers' and the fluid's rows
// stay in particle order, and a reorder through lent bytes gives what one through the set's own
// buffer gives.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <numeric>
#include <random>
#include <vector>

#include "sph/fluid_system.hpp"
#include "sph/particles.hpp"
#include "sph/walls.hpp"

namespace {

using sph::Kind;
using sph::ParticleSet;
using sph::Vec3;

// A mixed set: fluid, wall markers and body markers interleaved, each with values that name it
// (its index k at creation), in the per-particle, marker and fluid fields.
void fill(ParticleSet& ps, int n) {
  for (int k = 0; k < n; ++k) {
    const Kind kind = k % 3 == 0 ? Kind::Fluid : (k % 3 == 1 ? Kind::Wall : Kind::Body);
    const std::size_t i = ps.add(kind, Vec3(k, 0.5 * k, -k), Vec3(2.0 * k, 0, 0), 1000.0 + k, 0.001 * k,
                                 kind == Kind::Fluid ? -1 : k % 2);
    ps.p[i] = 10.0 * k;
    ps.vvis[i] = Vec3(0, 3.0 * k, 0);
    if (kind == Kind::Fluid) {
      ps.fluid_acc(i) = Vec3(0, 0, 4.0 * k);
    } else {
      ps.acc_wall[ps.row[i]] = Vec3(5.0 * k, 0, 0);
      ps.pos_body[ps.row[i]] = Vec3(0, 6.0 * k, 0);
    }
  }
}

// Particle i of ps holds the values of the particle created k-th (its id); the rows count in
// particle order.
void check_set(const ParticleSet& ps, bool fluid_carried) {
  std::int32_t markers = 0, fluid = 0;
  for (std::size_t i = 0; i < ps.size(); ++i) {
    const double k = static_cast<double>(ps.id[i]);
    INFO("particle " << i << " id " << ps.id[i]);
    REQUIRE(ps.pos[i] == Vec3(k, 0.5 * k, -k));
    REQUIRE(ps.vel[i] == Vec3(2.0 * k, 0, 0));
    REQUIRE(ps.rho[i] == 1000.0 + k);
    REQUIRE(ps.p[i] == 10.0 * k);
    REQUIRE(ps.mass[i] == 0.001 * k);
    REQUIRE(ps.vvis[i] == Vec3(0, 3.0 * k, 0));
    if (ps.kind[i] == Kind::Fluid) {
      REQUIRE(ps.row[i] == ~fluid);
      ++fluid;
      if (fluid_carried) REQUIRE(ps.fluid_acc(i) == Vec3(0, 0, 4.0 * k));
    } else {
      REQUIRE(ps.row[i] == markers);
      ++markers;
      REQUIRE(ps.acc_wall[ps.row[i]] == Vec3(5.0 * k, 0, 0));
      REQUIRE(ps.pos_body[ps.row[i]] == Vec3(0, 6.0 * k, 0));
    }
  }
  CHECK(ps.markers() == static_cast<std::size_t>(markers));
  CHECK(ps.fluid_rows() == static_cast<std::size_t>(fluid));
  CHECK(ps.acc.size() == static_cast<std::size_t>(fluid));
  CHECK(ps.acc_wall.size() == static_cast<std::size_t>(markers));
}

std::vector<std::uint32_t> shuffled(std::size_t n, unsigned seed) {
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  std::mt19937 rng(seed);
  std::shuffle(order.begin(), order.end(), rng);
  return order;
}

}  // namespace

TEST_CASE("a reorder carries every field, the fluid's and the markers' rows in particle order",
          "[particles]") {
  constexpr int kN = 301;
  // Lent bytes for a Vec3 a particle (the fields gathered whole), for fewer Vec3 but a real a
  // particle (the Vec3 fields a component at a time), for fewer reals (the set's own buffer),
  // and none.
  for (const std::size_t reals : {std::size_t{3 * kN}, std::size_t{3 * kN - 1}, std::size_t{kN}, std::size_t{kN - 1},
                                  std::size_t{0}}) {
    INFO("lent bytes for " << reals << " reals");
    ParticleSet ps;
    fill(ps, kN);
    check_set(ps, true);
    std::vector<double> lent(reals, -7.0);
    const std::span<std::byte> bytes(reinterpret_cast<std::byte*>(lent.data()), lent.size() * sizeof(double));
    const std::vector<std::uint32_t> order = shuffled(kN, 11);
    ps.permute(order, 2, bytes);
    check_set(ps, true);
    for (std::size_t i = 0; i < ps.size(); ++i) REQUIRE(ps.id[i] == order[i]);
    // The lent bytes are scratch: the set keeps no pointer into them.
    std::fill(lent.begin(), lent.end(), -9.0);
    check_set(ps, true);
    // A second sort with the fluid's fields dead: they are sized to the fluid, the rest carried.
    ps.permute(shuffled(kN, 12), 2, bytes, false);
    check_set(ps, false);
    // A removal of fluid (every other fluid particle, the rest in order), with the fluid's
    // fields carried: the rows close up and the kept fluid keeps its acceleration.
    for (std::size_t i = 0; i < ps.size(); ++i)
      if (ps.kind[i] == Kind::Fluid) ps.fluid_acc(i) = Vec3(0, 0, 4.0 * ps.id[i]);
    std::vector<std::uint32_t> keep;
    bool drop = false;
    for (std::uint32_t i = 0; i < ps.size(); ++i) {
      if (ps.kind[i] == Kind::Fluid && (drop = !drop)) continue;
      keep.push_back(i);
    }
    const std::size_t fluid_before = ps.fluid_rows();
    ps.permute(keep, 1, bytes);
    check_set(ps, true);
    CHECK(ps.fluid_rows() == fluid_before / 2);
  }
}

TEST_CASE("particles packed and appended keep their fluid and marker rows", "[particles]") {
  ParticleSet a, b;
  fill(a, 40);
  std::vector<std::uint32_t> which;
  for (std::uint32_t i = 0; i < a.size(); i += 2) which.push_back(i);
  std::vector<std::byte> bytes;
  a.pack(which, bytes);
  REQUIRE(bytes.size() == which.size() * a.record_bytes());
  b.append(bytes.data(), which.size());
  REQUIRE(b.size() == which.size());
  check_set(b, true);
}

TEST_CASE("only the fluid carries an acceleration and a summed wall's markers carry the fluid's force",
          "[particles]") {
  // Water at rest in a tank, 0.1 m deep: after 20 steps its markers carry its weight.
  sph::FluidParams f;
  f.rho0 = 1000.0;
  f.nu = 1e-6;
  f.c0 = 20.0;
  sph::SolverSettings s;
  s.dx = 0.01;
  s.threads = 2;
  s.body_force = Vec3(0, 0, -9.81);
  s.artificial_viscosity = 0.02;
  s.domain.lo = Vec3::Constant(-0.05);
  s.domain.hi = Vec3::Constant(0.15);
  sph::FluidSystem sys(f, s);
  sys.add_fluid_box(Vec3::Zero(), Vec3::Constant(0.1));
  sys.set_hydrostatic(0.1, 9.81);
  sph::WallOptions w;
  w.track_force = true;
  const int g = sph::add_tank(sys, Vec3::Zero(), Vec3(0.1, 0.1, 0.12), false, w);
  sys.initialize();
  for (int k = 0; k < 20; ++k) sys.step();
  const ParticleSet& ps = sys.particles();
  CHECK(ps.acc.size() == sys.fluid_count());
  Vec3 F = Vec3::Zero();
  std::size_t first_fluid = ps.size();
  for (std::size_t i = 0; i < ps.size(); ++i) {
    if (ps.kind[i] != Kind::Fluid)
      F += sys.marker_force(i);
    else
      first_fluid = std::min(first_fluid, i);
  }
  const double weight = sys.fluid_mass() * 9.81;
  INFO("force on the tank " << F.transpose() << " N, the fluid's weight " << weight << " N");
  CHECK(-F.z() == Approx(weight).epsilon(0.05));
  CHECK(std::abs(F.x()) < 1e-9 * weight);
  CHECK(std::abs(F.y()) < 1e-9 * weight);
  // The group's force is the sum of its markers' (the order of the sum aside).
  CHECK((F - sys.group(g).force).norm() < 1e-12 * weight);
  CHECK_THROWS_AS(sys.marker_force(first_fluid), std::out_of_range);
}

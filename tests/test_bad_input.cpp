// Bad input gives an error naming the parameter and the value; a bad state stops the step.
#include <catch2/catch.hpp>
#include <limits>

#include "cases/args.hpp"
#include "scenes.hpp"

using Catch::Contains;

namespace {

sph::FluidParams water() {
  sph::FluidParams f;
  f.c0 = 10.0;
  return f;
}
sph::SolverSettings settings() {
  sph::SolverSettings s;
  s.dx = 0.01;
  s.domain.lo = sph::Vec3::Zero();
  s.domain.hi = sph::Vec3::Constant(0.2);
  return s;
}

}  // namespace

TEST_CASE("non-positive parameters are refused with their name and value", "[input]") {
  auto f = water();
  auto s = settings();
  SECTION("spacing") {
    s.dx = -0.01;
    REQUIRE_THROWS_WITH(sph::FluidSystem(f, s), Contains("SolverSettings::dx") && Contains("-0.01"));
    s.dx = 0.0;
    REQUIRE_THROWS_WITH(sph::FluidSystem(f, s), Contains("SolverSettings::dx must be > 0, got 0"));
  }
  SECTION("smoothing length") {
    s.h_over_dx = -1.2;
    REQUIRE_THROWS_WITH(sph::FluidSystem(f, s), Contains("SolverSettings::h_over_dx") && Contains("-1.2"));
  }
  SECTION("density") {
    f.rho0 = 0.0;
    REQUIRE_THROWS_WITH(sph::FluidSystem(f, s), Contains("FluidParams::rho0 must be > 0, got 0"));
  }
  SECTION("viscosity") {
    f.nu = -1e-6;
    REQUIRE_THROWS_WITH(sph::FluidSystem(f, s), Contains("FluidParams::nu") && Contains("-1e-06"));
  }
  SECTION("speed of sound") {
    f.c0 = -3.0;
    REQUIRE_THROWS_WITH(sph::FluidSystem(f, s), Contains("FluidParams::c0") && Contains("-3"));
    f.c0 = 0.0;  // and no stated maximum velocity to derive it from
    REQUIRE_THROWS_WITH(sph::FluidSystem(f, s), Contains("FluidParams::c0") && Contains("v_max"));
    f.v_max = 2.0;  // c0 = 10 v_max is then fine
    REQUIRE_NOTHROW(sph::FluidSystem(f, s));
  }
  SECTION("NaN body force") {
    s.body_force.x() = std::numeric_limits<double>::quiet_NaN();
    REQUIRE_THROWS_WITH(sph::FluidSystem(f, s), Contains("SolverSettings::body_force"));
  }
}

TEST_CASE("a particle outside a non-periodic domain is refused", "[input]") {
  sph::FluidSystem sys(water(), settings());
  sys.add_fluid_box(sph::Vec3::Constant(0.05), sph::Vec3::Constant(0.1));
  sys.add_fluid(sph::Vec3(0.1, 0.3, 0.1), sph::Vec3::Zero(), 1000.0);
  REQUIRE_THROWS_AS(sys.initialize(), sph::InputError);
  REQUIRE_THROWS_WITH(sys.initialize(), Contains("fluid particle 125") &&
                                            Contains("outside the domain") && Contains("0.3"));
}

TEST_CASE("an empty fluid is refused", "[input]") {
  sph::FluidSystem sys(water(), settings());
  REQUIRE_THROWS_WITH(sys.initialize(), Contains("at least one fluid particle, got 0"));
  REQUIRE_THROWS_WITH(sys.step(), Contains("at least one fluid particle"));
}

TEST_CASE("a NaN in the state stops the step naming the step and the particle", "[input]") {
  auto sys = test_scenes::small_dam_break(2, sph::BceApproach::Adami);
  for (int i = 0; i < 5; ++i) sys->step();
  auto& ps = sys->particles();
  std::size_t victim = 0;
  while (ps.kind[victim] != sph::Kind::Fluid) ++victim;
  const auto id = ps.id[victim];
  ps.vel[victim].y() = std::numeric_limits<double>::quiet_NaN();
  try {
    sys->step();
    FAIL("step did not throw");
  } catch (const sph::StateError& e) {
    const std::string msg = e.what();
    INFO(msg);
    CHECK_THAT(msg, Contains("step 6"));
    // The NaN spreads to neighbours within the step; the first bad particle in order is named.
    CHECK_THAT(msg, Contains("fluid particle") && Contains("non-finite"));
    (void)id;
  }
}

TEST_CASE("a step limited to no time is refused, naming the limit", "[input]") {
  auto sys = test_scenes::small_dam_break(1, sph::BceApproach::Adami);
  sys->step();
  const double t = sys->time();
  REQUIRE_THROWS_WITH(sys->step(0.0), Contains("dt_max must be > 0") && Contains("got 0"));
  REQUIRE_THROWS_WITH(sys->step(-1e-4), Contains("dt_max must be > 0"));
  CHECK(sys->time() == t);  // nothing moved
  CHECK(sys->step(1e-5) == Approx(1e-5));
}

TEST_CASE("a runaway particle stops the run with out_of_domain = stop", "[input]") {
  auto sys = test_scenes::small_dam_break(
      2, sph::BceApproach::Adami, sph::DensityDiffusion::None,
      [](sph::SolverSettings& s) { s.out_of_domain = sph::OutflowPolicy::Stop; });
  sys->step();
  auto& ps = sys->particles();
  std::size_t victim = 0;
  while (ps.kind[victim] != sph::Kind::Fluid) ++victim;
  ps.vel[victim] = sph::Vec3(0.0, 0.0, -500.0);  // far above the speed of sound
  REQUIRE_THROWS_WITH(sys->step(), Contains("step 2") &&
                                       (Contains("runs away") || Contains("left the domain") ||
                                        Contains("collapsed")));
}

TEST_CASE("the 32768th boundary group and the id after the 2^32nd are refused, naming the limit", "[input]") {
  sph::FluidSystem sys(water(), settings());
  sph::GroupDef wall;
  for (int g = 0; g < 32767; ++g) sys.add_group(wall);
  const int last = sys.add_group(wall);
  CHECK(last == 32767);
  REQUIRE_THROWS_WITH(sys.add_group(wall), Contains("at most 32768 boundary groups") && Contains("group 32769"));
  // A marker of the last group keeps its index in the 16-bit group field.
  sys.add_marker(last, sph::Vec3(0.1, 0.1, 0.1), sph::Vec3::Constant(std::numeric_limits<double>::quiet_NaN()));
  CHECK(sys.particles().group.back() == 32767);

  sph::ParticleSet ps;
  ps.set_next_id(std::uint64_t{1} << 32);
  ps.set_next_id(ps.next_id() - 1);
  ps.add(sph::Kind::Fluid, sph::Vec3::Zero(), sph::Vec3::Zero(), 1000.0, 1.0);
  CHECK(ps.id.back() == 4294967295u);
  REQUIRE_THROWS_WITH(ps.add(sph::Kind::Fluid, sph::Vec3::Zero(), sph::Vec3::Zero(), 1000.0, 1.0),
                      Contains("particle ids are 32-bit") && Contains("the most is 4294967296"));
  CHECK(ps.size() == 1);  // the refused particle left nothing behind
}

TEST_CASE("a group's definition is kept as given, and an inconsistent one is refused", "[input]") {
  sph::FluidSystem sys(water(), settings());
  sph::GroupDef wall;
  wall.name = "lid";
  wall.track_force = true;
  const int g = sys.add_group(wall);
  // Kept as given: a fixed wall that tracks its force stays fixed, a body always tracks.
  CHECK(sys.group(g).def.moves == sph::GroupMotion::Fixed);
  CHECK(!sys.group(g).moving());
  CHECK(sys.group(g).track_force());
  sph::GroupDef body;
  body.name = "crate";
  body.moves = sph::GroupMotion::Body;
  const int b = sys.add_group(body);
  CHECK(sys.group(b).track_force());
  CHECK(!sys.group(b).def.track_force);
  CHECK(sys.group(b).moving());

  sph::GroupDef sliding = wall;
  sliding.initial.v_WG = sph::Vec3(0.1, 0, 0);
  REQUIRE_THROWS_WITH(sys.add_group(sliding),
                      Contains("group 'lid': GroupDef::initial velocities must be zero for a fixed group") &&
                          Contains("got v_WG (0.1, 0, 0)"));
  sliding.moves = sph::GroupMotion::Prescribed;
  CHECK_NOTHROW(sys.add_group(sliding));
  sph::GroupDef driven = body;
  driven.motion = [](sph::Real, sph::RigidState&) {};
  REQUIRE_THROWS_WITH(sys.add_group(driven),
                      Contains("GroupDef::motion must be empty unless moves is prescribed, got moves body"));
  sph::GroupDef tilted = wall;
  tilted.initial.q_WG.coeffs() << 0.0, 0.0, 0.0, 2.0;
  REQUIRE_THROWS_WITH(sys.add_group(tilted), Contains("GroupDef::initial.q_WG must be a unit quaternion, got norm 2"));
  // Only a body's frame is set from outside.
  CHECK_NOTHROW(sys.set_group_state(b, sph::RigidState{}));
  REQUIRE_THROWS_WITH(sys.set_group_state(g, sph::RigidState{}),
                      Contains("group 'lid' is moved by the coupling only if it is a body, got moves fixed"));
}

TEST_CASE("the demos' numbers are read whole, or refused naming the option and the value",
          "[input]") {
  CHECK(cases::number_arg("--dx", "0.0085") == 0.0085);
  CHECK(cases::number_arg("--alpha", "1e-2") == 0.01);
  CHECK(cases::int_arg("--relax", "400") == 400);
  CHECK(cases::integer_arg("--watch", "5000000000") == 5000000000LL);
  CHECK_THROWS_WITH(cases::number_arg("--dx", "0.01x"), "--dx needs a finite number, got '0.01x'");
  CHECK_THROWS_WITH(cases::number_arg("--dx", ""), "--dx needs a finite number, got ''");
  // strtod reads these whole; a run to t = nan never stops, one to inf never starts.
  CHECK_THROWS_WITH(cases::number_arg("--end", "nan"), "--end needs a finite number, got 'nan'");
  CHECK_THROWS_WITH(cases::number_arg("--tank-time", "inf"), "--tank-time needs a finite number, got 'inf'");
  CHECK_THROWS_WITH(cases::number_arg("--dx", "1e999"), "--dx needs a finite number, got '1e999'");
  CHECK_THROWS_WITH(cases::int_arg("--relax", "abc"), "--relax needs an integer, got 'abc'");
  CHECK_THROWS_WITH(cases::int_arg("--n", "1.5"), "--n needs an integer, got '1.5'");
  CHECK_THROWS_WITH(cases::int_arg("--n", "5000000000"), Contains("within the range of int"));
  // An option's value, or the option named when the command line ends at it.
  char prog[] = "demo", dx[] = "--dx", value[] = "0.01";
  char* argv[] = {prog, dx, value, dx};
  int i = 1;
  CHECK(cases::option_value(4, argv, i) == "0.01");
  CHECK(i == 2);
  i = 3;
  CHECK_THROWS_WITH(cases::option_value(4, argv, i), "--dx needs a value");
}

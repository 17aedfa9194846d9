// fsi::World, the front door: ids per kind with the world's generation, errors that name the C++
// field and are all fsi::Errors, names from a scene, and the lower layers' state behind it.
#include <catch2/catch.hpp>
#include <cmath>

#include "fsi/scene.hpp"
#include "fsi/world.hpp"

using Catch::Contains;
using fsi::Vec3;

namespace {

fsi::WorldDef small_def() {
  fsi::WorldDef def;
  def.fluid.c0 = 5.0;
  def.solver.dx = 0.02;
  def.solver.threads = 1;
  def.solver.domain = {{-0.1, -0.1, -0.1}, {0.3, 0.3, 0.3}};
  return def;
}

fsi::BodyDef crate() {
  fsi::BodyDef d;
  d.name = "crate";
  d.half_extents = Vec3::Constant(0.03);
  d.density = 500.0;
  d.position = Vec3(0.1, 0.1, 0.1);
  return d;
}

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const fsi::Error& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST_CASE("World: input errors name the C++ field, the value and what was expected", "[world][input]") {
  fsi::WorldDef def = small_def();
  def.solver.dx = 0.0;
  CHECK(message_of([&] { fsi::World w(def); }) == "WorldDef::solver.dx must be > 0, got 0");
  REQUIRE_THROWS_AS(fsi::World(def), fsi::InputError);
  def = small_def();
  def.fluid.rho0 = -1.0;
  CHECK(message_of([&] { fsi::World w(def); }) == "WorldDef::fluid.rho0 must be > 0, got -1");
  def = small_def();
  def.solver.body_force = Vec3(0, 0, -9.81);
  CHECK_THAT(message_of([&] { fsi::World w(def); }),
             Contains("WorldDef::solver.body_force must be (0, 0, 0)") && Contains("got (0, 0, -9.81)"));

  fsi::World w(small_def());
  fsi::BodyDef d = crate();
  d.density = -3.0;
  CHECK(message_of([&] { w.add_body(d); }) == "body 'crate': BodyDef::density must be > 0, got -3");
  d = crate();
  d.layers = -1;
  CHECK(message_of([&] { w.add_body(d); }) == "BodyDef::layers must be >= 0, got -1");
  CHECK_THAT(message_of([&] { w.add_body(fsi::BulletBodyDef{.body = nullptr, .name = "mine"}); }),
             Contains("WorldDef::bullet_world must not be null"));
  CHECK(message_of([&] { w.add_probe({.name = "p", .axis = 3}); }) == "ProbeDef::axis must be 0, 1 or 2, got 3 (probe 'p')");
}

TEST_CASE("World: ids carry the world's generation, so a stale or foreign id is refused", "[world][ids]") {
  fsi::World a(small_def()), b(small_def());
  a.add_fluid({.lo = {0, 0, 0}, .hi = {0.2, 0.2, 0.1}});
  b.add_fluid({.lo = {0, 0, 0}, .hi = {0.2, 0.2, 0.1}});
  const fsi::BodyId in_a = a.add_body(crate());
  const fsi::BodyId in_b = b.add_body(crate());
  CHECK(in_a.index == in_b.index);          // the same slot in each world ...
  CHECK(in_a.generation != in_b.generation);  // ... of a different world
  CHECK(in_a != in_b);
  REQUIRE_NOTHROW(a.body_state(in_a));
  CHECK_THAT(message_of([&] { a.body_state(in_b); }),
             Contains("BodyId must be one of this world's") && Contains("of generation"));
  CHECK_THAT(message_of([&] { a.fluid_force(fsi::BodyId{}); }), Contains("got a null id"));
  CHECK_THAT(message_of([&] { a.body(1); }), Contains("body index must be in [0, 1), got 1"));
  // A moved world keeps its ids.
  fsi::World moved = std::move(a);
  CHECK(moved.body_state(in_a).position == Vec3(0.1, 0.1, 0.1));
  CHECK(moved.find_body("crate") == in_a);
  CHECK(!moved.find_body("no such body").valid());
}

TEST_CASE("World: a wall's force needs track_force, and walls, probes and joints are found by name", "[world]") {
  fsi::World w(small_def());
  w.add_fluid({.lo = {0, 0, 0}, .hi = {0.2, 0.2, 0.1}});
  const fsi::WallId tank = w.add_wall({.name = "tank", .type = fsi::WallType::Tank, .lo = {0, 0, 0}, .hi = {0.2, 0.2, 0.2}});
  const fsi::WallId floor = w.add_wall({.name = "plate", .type = fsi::WallType::SolidBox, .lo = {0.05, 0.05, 0.02},
                                        .hi = {0.09, 0.09, 0.04}, .track_force = true});
  const fsi::ProbeId p = w.add_probe({.name = "bottom", .position = {0.1, 0.1, 0.01}});
  CHECK(w.find_wall("tank") == tank);
  CHECK(w.find_probe("bottom") == p);
  CHECK(w.name(floor) == "plate");
  w.step();
  CHECK_THAT(message_of([&] { w.wall_force(tank); }), Contains("must have WallDef::track_force set"));
  // A solid 4 x 4 x 2 cm box under water, the fluid at its hydrostatic start: buoyancy
  // rho g V = 0.314 N up (within the first step's marker extrapolation).
  CHECK(w.wall_force(floor).z() == Approx(1000.0 * 9.81 * 0.04 * 0.04 * 0.02).epsilon(0.3));
  const auto r = w.read_probe(p);
  REQUIRE(r.size() == 4);
  CHECK(r[0].quantity == "pressure");
  // Hydrostatic at 9 cm depth, 1000 kg/m^3: 883 Pa within the start's noise.
  CHECK(r[0].value == Approx(1000.0 * 9.81 * 0.09).epsilon(0.15));
  CHECK_THAT(message_of([&] { w.add_body(crate()); }), Contains("must be added before the first step, got it at step 1"));
}

TEST_CASE("World: a body refused by the coupling leaves nothing behind", "[world][input]") {
  fsi::World w(small_def());
  w.add_fluid({.lo = {0, 0, 0}, .hi = {0.2, 0.2, 0.2}});
  const std::size_t fluid = w.fluid_count();
  fsi::BodyDef d = crate();
  d.remove_overlap = false;  // the crate stands in the fluid: refused
  CHECK_THAT(message_of([&] { w.add_body(d); }), Contains("body 'crate' overlaps fluid particle"));
  CHECK(w.body_count() == 0);
  CHECK(w.rigid_world().body_count() == 0);
  CHECK(w.fluid_system().group_count() == 0);
  CHECK(w.fluid_count() == fluid);
  // The same body, allowed to displace the fluid, is then the first body of both worlds.
  d.remove_overlap = true;
  const fsi::BodyId id = w.add_body(d);
  CHECK(id.index == 0);
  CHECK(w.rigid_world().body_count() == 1);
  CHECK(w.fluid_count() < fluid);
}

TEST_CASE("World: advance_to lands on the time asked for", "[world]") {
  fsi::WorldDef def = small_def();
  def.solver.fixed_dt = 2e-4;  // s: the step count below is then exact
  fsi::World w(def);
  w.add_fluid({.lo = {0, 0, 0}, .hi = {0.2, 0.2, 0.1}});
  w.add_wall({.name = "tank", .type = fsi::WallType::Tank, .lo = {0, 0, 0}, .hi = {0.2, 0.2, 0.2}});
  const fsi::BodyId box = w.add_body(crate());
  w.step();
  const double dt = 2e-4;
  // 3.4 steps ahead: three whole ones would leave 0.4 dt, so the last two share 1.4 dt.
  const double t = w.time() + 3.4 * dt;
  w.advance_to(t);
  CHECK(w.time() == Approx(t).epsilon(1e-12));
  CHECK(w.steps() == 5);
  CHECK(w.fluid_system().last_dt() == Approx(0.7 * dt).epsilon(1e-9));
  CHECK(std::isfinite(w.body_state(box).velocity.z()));
  w.advance_to(t);  // already there: no step
  CHECK(w.steps() == 5);
}

TEST_CASE("World: a state gone bad is an fsi::StateError naming the step", "[world][state]") {
  fsi::WorldDef def = small_def();
  def.solver.fixed_dt = 0.5;  // 0.5 s steps: the fluid falls out of the domain in the first
  def.solver.out_of_domain = sph::OutflowPolicy::Stop;
  fsi::World w(def);
  w.add_fluid({.lo = {0, 0, 0}, .hi = {0.2, 0.2, 0.1}});
  REQUIRE_THROWS_AS(w.step(), fsi::StateError);
}

TEST_CASE("World: a scene's names find the ids of its bodies, walls and probes", "[world][scene]") {
  const fsi::Scene s = fsi::parse_scene(fsi::Json::parse(R"({
    "fluid": {"sound_speed": 5},
    "solver": {"spacing": 0.02},
    "fluid_blocks": [{"lo": [0, 0, 0], "hi": [0.2, 0.2, 0.1]}],
    "walls": [{"type": "tank", "name": "tank", "lo": [0, 0, 0], "hi": [0.2, 0.2, 0.2]}],
    "bodies": [{"name": "crate", "shape": "box", "half_extents": [0.03, 0.03, 0.03], "density": 500, "position": [0.1, 0.1, 0.1]}],
    "probes": [{"name": "p", "type": "point", "position": [0.1, 0.1, 0.05]}],
    "threads": 1
  })"));
  fsi::World w = fsi::build_world(s);
  const fsi::BodyId b = w.find_body("crate");
  REQUIRE(b.valid());
  CHECK(w.body(0) == b);
  CHECK(w.find_wall("tank").valid());
  CHECK(w.find_probe("p").valid());
  CHECK(w.body_state(b).position == Vec3(0.1, 0.1, 0.1));
  CHECK(w.marker_count(b) > 0);
  CHECK(w.body_of_group(w.group(b)) == b);
  CHECK(!w.body_of_group(w.group(w.find_wall("tank"))).valid());
}

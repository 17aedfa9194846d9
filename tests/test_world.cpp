// fsi::World, the front door: ids per kind with the world's generation, errors that name the C++
// field and are all fsi::Errors, names from a scene, and the lower layers' state behind it.
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <map>
#include <memory>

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

TEST_CASE("World: solid_depth measures how deep a point lies in walls and bodies", "[world][solids]") {
  // An open tank (fluid region 0.2 m cube, walls 0.2 m high), a solid box on its floor and a
  // sphere of radius 0.03 m at (0.05, 0.15, 0.1); dx = 0.02 m.
  fsi::World w(small_def());
  w.add_wall({.name = "tank", .type = fsi::WallType::Tank, .lo = Vec3::Zero(), .hi = Vec3::Constant(0.2), .layers = 2});
  w.add_wall({.name = "block", .type = fsi::WallType::SolidBox, .lo = Vec3(0.12, 0.02, 0.0), .hi = Vec3(0.18, 0.08, 0.06)});
  fsi::BodyDef ball;
  ball.name = "ball";
  ball.shape = rigid::ShapeKind::Sphere;
  ball.radius = 0.03;
  ball.density = 800.0;
  ball.position = Vec3(0.05, 0.15, 0.1);
  w.add_body(ball);
  std::string in;
  // In the fluid region, a spacing from every solid: outside them all.
  CHECK(w.solid_depth(Vec3(0.1, 0.15, 0.15), &in) < 0.0);
  // 0.7 dx below the floor, 0.3 dx behind a side wall, and in the corner the deeper of the two.
  CHECK(w.solid_depth(Vec3(0.1, 0.15, -0.014), &in) == Approx(0.014));
  CHECK(in == "tank");
  CHECK(w.solid_depth(Vec3(0.206, 0.15, 0.15), &in) == Approx(0.006));
  CHECK(w.solid_depth(Vec3(-0.01, 0.15, -0.03), &in) == Approx(0.03));
  // Beyond the tank's two marker layers (0.04 m): deeper than the wall's thickness, which
  // fluid_in_solids counts as through.
  CHECK(w.solid_depth(Vec3(0.1, 0.15, -0.05)) == Approx(0.05));
  // Above the open tank's walls, outside its plan: spilled over them, in no solid.
  CHECK(w.solid_depth(Vec3(0.25, 0.15, 0.21)) < 0.0);
  // In an open tank's side wall, the depth is from its nearest surface: a centre a quarter
  // spacing under the rim (come over the top), one a quarter spacing inside the outer skin
  // (spilled fluid running down the outside), one in the middle of the wall (from either face).
  CHECK(w.solid_depth(Vec3(0.22, 0.15, 0.195)) == Approx(0.005));
  CHECK(w.solid_depth(Vec3(0.235, 0.15, 0.1)) == Approx(0.005));
  CHECK(w.solid_depth(Vec3(0.15, 0.22, 0.1)) == Approx(0.02));
  // Inside the solid box: the distance to its nearest face.
  CHECK(w.solid_depth(Vec3(0.15, 0.05, 0.05), &in) == Approx(0.01));
  CHECK(in == "block");
  // It stands on the floor, so its foot is buried: near the foot the depth is from its side,
  // and the seam between the foot and the floor's first marker layer (dx/2 below) is the
  // box's, as the backstop takes it (sph::solid_depth).
  CHECK(w.solid_depth(Vec3(0.125, 0.05, 0.004), &in) == Approx(0.005));
  CHECK(in == "block");
  CHECK(w.solid_depth(Vec3(0.135, 0.05, -0.005), &in) == Approx(0.015));
  CHECK(in == "block");
  // Inside the sphere: radius less the distance from its centre.
  CHECK(w.solid_depth(Vec3(0.05, 0.15, 0.12), &in) == Approx(0.01).margin(1e-9));
  CHECK(in == "ball");
  // Fluid placed in them is counted: 0.7 dx under the floor and 0.6 dx inside the sphere count
  // as entered, 0.3 dx behind the side wall does not (its centre is before the first marker
  // layer's plane); one 2.5 dx under the floor has gone through the floor's two layers.
  sph::FluidSystem& f = w.fluid_system();
  const double rho0 = f.fluid().rho0;
  for (const Vec3& x : {Vec3(0.1, 0.15, 0.1), Vec3(0.1, 0.15, -0.014), Vec3(0.05, 0.15, 0.118),
                        Vec3(0.206, 0.15, 0.15), Vec3(0.1, 0.15, -0.05)})
    f.add_fluid(x, Vec3::Zero(), rho0);
  const fsi::SolidEntries e = w.fluid_in_solids();
  CHECK(e.checked == f.fluid_count());
  CHECK(e.entered == 3);
  CHECK(e.through == 1);
  CHECK(e.deepest == Approx(0.05));
  CHECK(e.deepest_in == "tank");
  // Such a world does not start: fluid inside a solid is an input error, named.
  CHECK_THROWS_WITH(w.step(), Contains("fluid must not start inside a wall or body, got 3 fluid particles") &&
                                  Contains("2.5 spacings inside 'tank'"));
  CHECK(w.steps() == 0);
  // Not once only, and not around it by advance_to.
  CHECK_THROWS_WITH(w.step(), Contains("fluid must not start inside a wall or body"));
  CHECK_THROWS_WITH(w.advance_to(0.01), Contains("fluid must not start inside a wall or body"));
  CHECK(w.steps() == 0);
}

TEST_CASE("World: a solid box takes out the fluid inside it, as a body does", "[world][solids]") {
  fsi::World w(small_def());
  w.add_fluid({.lo = {0, 0, 0}, .hi = {0.2, 0.2, 0.1}});
  const std::size_t before = w.fluid_count();
  w.add_wall({.name = "block", .type = fsi::WallType::SolidBox, .lo = {0.04, 0.04, 0.02}, .hi = {0.1, 0.08, 0.06}});
  // 3 x 2 x 2 lattice cells of 2 cm.
  CHECK(before - w.fluid_count() == 12);
  CHECK(w.fluid_in_solids().deepest == 0.0);
}

TEST_CASE("World: under a solid box's overhang is fluid, in its seam on a floor solid", "[world][solids]") {
  // A cap 0.02 m wider than its pedestal on each side, standing on the floor of World's tank:
  // its bottom face is buried in the pedestal, but under the overhang is fluid; under the
  // pedestal's foot, on the floor, the seam is solid.
  fsi::World w(small_def());
  w.add_wall({.name = "tank", .type = fsi::WallType::Tank, .lo = Vec3::Zero(), .hi = Vec3::Constant(0.2), .layers = 2});
  w.add_wall({.name = "pedestal", .type = fsi::WallType::SolidBox, .lo = Vec3(0.08, 0.04, 0.0), .hi = Vec3(0.12, 0.16, 0.08)});
  w.add_wall({.name = "cap", .type = fsi::WallType::SolidBox, .lo = Vec3(0.04, 0.04, 0.08), .hi = Vec3(0.16, 0.16, 0.12)});
  std::string in;
  CHECK(w.solid_depth(Vec3(0.055, 0.1, 0.075), &in) < 0.0);  // under the overhang, 0.75 dx in
  CHECK(w.solid_depth(Vec3(0.095, 0.1, -0.005), &in) == Approx(0.015));  // the pedestal's seam
  CHECK(in == "pedestal");
}

TEST_CASE("World: a sliding solid box is found where its markers are, across a periodic axis", "[world][solids]") {
  // Periodic along x over [0, 0.4); a solid box [0.32, 0.38] x [0.04, 0.08] x [0.02, 0.06]
  // slides along +x at 1 m/s. At t = 0.05 s it spans [0.37, 0.43]: [0.37, 0.4) and, wrapped,
  // [0, 0.03).
  fsi::WorldDef def = small_def();
  def.gravity = Vec3::Zero();
  def.solver.domain = {{0.0, -0.1, -0.1}, {0.4, 0.3, 0.3}};
  def.solver.domain.periodic = {true, false, false};
  fsi::World w(def);
  w.add_fluid({.lo = {0.0, 0.14, 0.1}, .hi = {0.4, 0.2, 0.16}});
  w.add_wall({.name = "slider", .type = fsi::WallType::SolidBox, .lo = Vec3(0.32, 0.04, 0.02),
              .hi = Vec3(0.38, 0.08, 0.06), .velocity = Vec3(1.0, 0.0, 0.0), .collide = false});
  std::string in;
  CHECK(w.solid_depth(Vec3(0.35, 0.06, 0.04), &in) == Approx(0.02));
  w.advance_to(0.05);
  REQUIRE(w.time() == Approx(0.05));
  // Its old centre is now 0.02 m inside its trailing face; the wrapped part holds x = 0.01 m,
  // 0.02 m from its leading face (and from its faces along y and z).
  CHECK(w.solid_depth(Vec3(0.35, 0.06, 0.04), &in) == Approx(-0.02));
  CHECK(w.solid_depth(Vec3(0.39, 0.06, 0.04), &in) == Approx(0.02));
  CHECK(in == "slider");
  in.clear();
  CHECK(w.solid_depth(Vec3(0.01, 0.06, 0.045), &in) == Approx(0.015));
  CHECK(in == "slider");
}

TEST_CASE("World: a refused solid box leaves the fluid as it was", "[world][solids][input]") {
  fsi::World w(small_def());
  w.add_fluid({.lo = {0, 0, 0}, .hi = {0.2, 0.2, 0.1}});
  const std::size_t before = w.fluid_count();
  // hi below lo along z: refused, and none of the fluid at [0.04, 0.1] x [0.04, 0.08] x [0.06, 0.08]
  // (the one spacing such a box would have sampled) is taken out.
  const fsi::WallDef bad{.name = "bad", .type = fsi::WallType::SolidBox, .lo = {0.04, 0.04, 0.06}, .hi = {0.1, 0.08, 0.02}};
  CHECK_THROWS_AS(w.add_wall(bad), fsi::InputError);
  CHECK(message_of([&] { w.add_wall(bad); }).find("solid box z must have hi > lo, got lo 0.06, hi 0.02") !=
        std::string::npos);
  CHECK(w.fluid_count() == before);
}

TEST_CASE("World: a sliding tank carries a body on its floor, and a periodic sliding floor keeps holding one",
          "[world][walls]") {
  // A Bullet-only box (density 500, 4 cm) resting on a tank floor that slides along +x at
  // 5 cm/s: friction (0.5 on both sides, 0.25 combined in Bullet) brings it to the floor's
  // speed within v / (mu g) = 0.02 s. The tank's Bullet boxes move with its markers.
  {
    fsi::WorldDef def = small_def();
    fsi::World w(def);
    w.add_fluid({.lo = {0, 0, 0}, .hi = {0.2, 0.2, 0.04}});
    w.add_wall({.name = "tank", .type = fsi::WallType::Tank, .lo = {0, 0, 0}, .hi = {0.2, 0.2, 0.2},
                .velocity = Vec3(0.05, 0.0, 0.0)});
    fsi::BodyDef d = crate();
    d.coupled = false;
    d.half_extents = Vec3::Constant(0.02);
    d.position = Vec3(0.1, 0.1, 0.02);
    const fsi::BodyId id = w.add_body(d);
    w.advance_to(0.2);
    const fsi::BodyState s = w.body_state(id);
    CHECK(s.velocity.x() == Approx(0.05).epsilon(0.02));
    CHECK(std::abs(s.position.z() - 0.02) < 1e-3);  // on the floor
    CHECK(s.position.x() - 0.1 == Approx(0.05 * 0.2).epsilon(0.1));
  }
  // A floor sliding at v along a periodic x of 0.4 m (its fluid in a trough of its own beside
  // it), and a Bullet-only box of 4 cm resting on it.
  const auto on_periodic_floor = [](fsi::World& w, Vec3 v, double friction) {
    w.add_fluid({.lo = {0.0, 0.3, 0.0}, .hi = {0.4, 0.4, 0.04}});
    w.add_wall({.name = "trough", .type = fsi::WallType::Tank, .lo = {0.0, 0.3, 0.0}, .hi = {0.4, 0.4, 0.1}});
    w.add_wall({.name = "floor", .type = fsi::WallType::Plane, .lo = {0.0, -0.1, 0.0}, .hi = {0.4, 0.2, 0.0},
                .axis = 2, .side = 1, .offset = 0.0, .velocity = v, .friction = friction});
    fsi::BodyDef d = crate();
    d.coupled = false;
    d.half_extents = Vec3::Constant(0.02);
    d.friction = friction;
    d.position = Vec3(0.1, 0.15, 0.02);
    return w.add_body(d);
  };
  fsi::WorldDef def = small_def();
  def.solver.domain = {{0.0, -0.1, -0.1}, {0.4, 0.5, 0.3}};
  def.solver.domain.periodic = {true, false, false};
  // Frictionless, the floor at 1 m/s: it slides under the box, which stays where it is, also
  // after the floor has moved more than a period (its Bullet box spans three periods and is
  // wrapped by one as it slides).
  {
    fsi::World w(def);
    const fsi::BodyId still = on_periodic_floor(w, Vec3(1.0, 0.0, 0.0), 0.0);
    w.advance_to(0.7);
    const fsi::BodyState s = w.body_state(still);
    CHECK(std::abs(s.position.z() - 0.02) < 1e-3);
    CHECK(std::abs(s.velocity.x()) < 1e-3);
  }
  // With friction, the floor at 0.5 m/s: the box is carried at the floor's speed (up to it by
  // 0.2 s) across a wrap.
  {
    fsi::World w(def);
    const fsi::BodyId carried = on_periodic_floor(w, Vec3(0.5, 0.0, 0.0), rigid::BodyDesc{}.friction);
    double v_min = 1.0, v_max = 0.0;
    while (w.time() < 1.0) {  // the floor's box wraps back a period at t = 0.4 s (slid half a period)
      w.step();
      if (w.time() < 0.3) continue;
      const double v = w.body_state(carried).velocity.x();
      v_min = std::min(v_min, v);
      v_max = std::max(v_max, v);
    }
    // Static friction holds it at the floor's speed. Had Bullet taken the floor's velocity from
    // the jump of its wrapped pose (-0.4 m in a step), friction would have braked the box by
    // mu g dt = 3e-3 m/s in that step.
    CHECK(v_min > 0.4995);
    CHECK(v_max < 0.5005);
    CHECK(std::abs(w.body_state(carried).position.z() - 0.02) < 1e-3);
  }
}

namespace {

// A sphere 8 spacings across in a periodic box of still fluid, its fluid relaxed `iterations`
// times on `threads` threads; the world initialised.
std::unique_ptr<fsi::World> relaxed_sphere(int iterations, int threads) {
  fsi::WorldDef def;
  def.gravity = Vec3::Zero();
  def.fluid.c0 = 1.0;
  def.solver.dx = 1e-3;
  def.solver.h_over_dx = 1.2;
  def.solver.threads = threads;
  def.solver.domain = {{0, 0, 0}, {0.016, 0.016, 0.016}};
  def.solver.domain.periodic = {true, true, true};
  auto w = std::make_unique<fsi::World>(def);
  fsi::FluidBlockDef block;
  block.lo = def.solver.domain.lo;
  block.hi = def.solver.domain.hi;
  block.hydrostatic = false;
  w->add_fluid(block);
  fsi::BodyDef d;
  d.name = "sphere";
  d.shape = rigid::ShapeKind::Sphere;
  d.motion = rigid::Motion::Static;
  d.radius = 0.004;
  d.position = Vec3::Constant(0.008);
  d.relax_fluid = iterations;
  w->add_body(d);
  w->initialize();
  return w;
}

}  // namespace

TEST_CASE("relaxing the fluid against a sphere evens its kernel sums there and moves nothing else",
          "[world][relax]") {
  const auto lattice = relaxed_sphere(0, 1), relaxed = relaxed_sphere(400, 1), two = relaxed_sphere(400, 2);
  const Vec3 c = Vec3::Constant(0.008);
  const double a = 0.004, dx = 1e-3;
  // Over the fluid within 2 spacings of the surface: the kernel sum sum_j V W_ij (fluid and
  // markers, V = dx^3), whose departure from 1 is what the relaxation brings down.
  const auto spread = [&](const fsi::World& w) {
    const sph::FluidSystem& f = w.fluid_system();
    const auto& ps = f.particles();
    double s2 = 0.0;
    int n = 0;
    for (std::size_t i = 0; i < ps.size(); ++i) {
      if (ps.kind[i] != sph::Kind::Fluid || (ps.pos[i] - c).norm() > a + 2.0 * dx) continue;
      double sum = 0.0;
      for (std::size_t j = 0; j < ps.size(); ++j)
        sum += f.kernel().W(f.grid().separation(ps.pos[i], ps.pos[j]).norm());
      s2 += std::pow(sum * dx * dx * dx - 1.0, 2);
      ++n;
    }
    return std::sqrt(s2 / n);
  };
  const double before = spread(*lattice), after = spread(*relaxed);
  INFO("RMS of the kernel sum less 1 within 2 dx of the surface: " << before << " on the lattice, "
                                                                     << after << " relaxed");
  CHECK(after < 0.5 * before);
  // The fluid farther than 5 spacings off the surface did not move; none went inside it; the
  // relaxation is the same on 1 and 2 threads, bit for bit.
  const auto& p0 = lattice->fluid_system().particles();
  const auto& p1 = relaxed->fluid_system().particles();
  const auto& p2 = two->fluid_system().particles();
  REQUIRE(p0.size() == p1.size());
  std::map<sph::ParticleId, Vec3> at_start;
  for (std::size_t i = 0; i < p0.size(); ++i) at_start[p0.id[i]] = p0.pos[i];
  std::map<sph::ParticleId, Vec3> with_two;
  for (std::size_t i = 0; i < p2.size(); ++i) with_two[p2.id[i]] = p2.pos[i];
  int far_moved = 0, moved = 0, inside = 0, differ = 0;
  double deepest = 1e9;
  for (std::size_t i = 0; i < p1.size(); ++i) {
    if (p1.kind[i] != sph::Kind::Fluid) continue;
    const double r = (at_start[p1.id[i]] - c).norm();
    const bool same = p1.pos[i] == at_start[p1.id[i]];
    far_moved += r > a + 5.0 * dx && !same;
    moved += !same;
    inside += (p1.pos[i] - c).norm() < a;
    deepest = std::min(deepest, ((p1.pos[i] - c).norm() - a) / dx);
    differ += !(p1.pos[i] == with_two[p1.id[i]]);
  }
  INFO(moved << " moved; the nearest " << deepest << " dx off the surface");
  CHECK(moved > 100);
  CHECK(far_moved == 0);
  CHECK(inside == 0);
  CHECK(differ == 0);
}

TEST_CASE("a body's fluid relaxation is checked", "[world][relax][input]") {
  fsi::World w(small_def());
  fsi::BodyDef d = crate();
  d.relax_fluid = -1;
  CHECK_THAT(message_of([&] { w.add_body(d); }), Contains("BodyDef::relax_fluid must be >= 0") && Contains("got -1"));
  d.relax_fluid = 10;
  d.coupled = false;
  CHECK_THAT(message_of([&] { w.add_body(d); }), Contains("BodyDef::relax_fluid needs a coupled body"));
  // Once the fluid has stepped, relaxing it would move a running flow.
  const auto sphere = relaxed_sphere(10, 1);
  sphere->step();
  CHECK_THROWS_WITH(sphere->fluid_system().relax_fluid_near(sphere->group(sphere->find_body("sphere")), 10),
                    Contains("only be relaxed before the first step, at step 1"));
}

// Scene files: every documented error gives its documented message (docs/SCENES.md, "Errors"),
// the defaults are the table's, and a scene written back out runs the same simulation bit for bit.
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "fsi/scene.hpp"
#include "fsi/world.hpp"

using Catch::Contains;
using Catch::EndsWith;
using Catch::StartsWith;
using fsi::Json;

namespace {

// A small valid scene to break in one place at a time.
Json base_scene() {
  return Json::parse(R"({
    "fluid": {"sound_speed": 10},
    "solver": {"spacing": 0.02},
    "fluid_blocks": [{"lo": [0, 0, 0], "hi": [0.2, 0.2, 0.1]}],
    "walls": [{"type": "tank", "lo": [0, 0, 0], "hi": [0.3, 0.2, 0.2]}],
    "bodies": [
      {"name": "a", "shape": "box", "half_extents": [0.03, 0.03, 0.03], "density": 500, "position": [0.25, 0.1, 0.1]},
      {"name": "b", "shape": "sphere", "radius": 0.03, "density": 500, "position": [0.1, 0.1, 0.16]},
      {"name": "c", "shape": "cylinder", "radius": 0.03, "half_height": 0.03, "density": 500, "position": [0.1, 0.1, 0.3]}
    ],
    "end_time": 0.01,
    "threads": 1
  })");
}

std::string error_of(const Json& j, const std::string& base_dir = "") {
  try {
    fsi::parse_scene(j, base_dir);
  } catch (const fsi::InputError& e) {
    return e.what();
  }
  return "no error";
}

std::string error_of_text(const std::string& text) {
  try {
    fsi::parse_scene(text, "scene.json");
  } catch (const fsi::InputError& e) {
    return e.what();
  }
  return "no error";
}

std::string override_error(Json j, const std::string& set) {
  try {
    fsi::apply_override(j, set);
  } catch (const fsi::InputError& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST_CASE("a number beyond a double's range is an error naming its key, not a crash", "[scene][input]") {
  CHECK(error_of_text(R"({"end_time": 1e400})") ==
        "scene.json: end_time must be a number of magnitude below 1.8e308 (a double), got 1e400");
  CHECK(error_of_text(R"({"gravity": [0, 0, -1e999]})") ==
        "scene.json: gravity[2] must be a number of magnitude below 1.8e308 (a double), got -1e999");
  const Json j = Json::parse(R"({"end_time": 1})");
  CHECK(override_error(j, "end_time=1e400") ==
        "--set end_time=1e400: end_time must be a number of magnitude below 1.8e308 (a double), got 1e400");
  CHECK(override_error(j, "bodies[99999999999999999999].x=1") ==
        "--set bodies[99999999999999999999].x=1: the index in bodies[99999999999999999999].x must be below "
        "1000000000, got 99999999999999999999");
}

TEST_CASE("an override that is not UTF-8 is an error naming the byte (found by fuzz_set)", "[scene][input]") {
  const Json j = Json::parse(R"({"end_time": 1})");
  // A value that is not JSON is taken as a string; its bytes used to reach the JSON writer of
  // the error message, which threw nlohmann's type_error instead.
  CHECK(override_error(j, "end_time=re\xB6" "00") == "--set end_time=re...: must be UTF-8 text, got the byte 0xB6 at offset 11");
  CHECK(override_error(j, "description=caf\xC3") == "--set description=caf...: must be UTF-8 text, got the byte 0xC3 at offset 15");
  CHECK(override_error(j, "description=\xED\xA0\x80") == "--set description=...: must be UTF-8 text, got the byte 0xED at offset 12");
  Json k = j;
  fsi::apply_override(k, "description=caf\xC3\xA9 \xF0\x9F\x8C\x8A");  // two and four bytes: fine
  CHECK(k["description"] == "caf\xC3\xA9 \xF0\x9F\x8C\x8A");
}

TEST_CASE("an array entry set to a non-object is an error, and a refused override changes nothing (found by fuzz_set)",
          "[scene][input]") {
  const Json j = Json::parse(R"({"bodies": [{"name": "b", "shape": "sphere", "radius": 0.1, "density": 500}]})");
  CHECK(override_error(j, "bodies[0]=sphond") == "--set bodies[0]=sphond: bodies[0] must be an object, got \"sphond\"");
  Json k = j;
  k["bodies"][0] = "sphond";  // as a scene file could have it
  CHECK(override_error(k, "bodies[0].radius=0.13") == "--set bodies[0].radius=0.13: bodies[0] must be an object, got \"sphond\"");
  Json m = j;
  CHECK(override_error(m, "probes[0].type=point") != "no error");
  CHECK(override_error(m, "gravity[7]=1") != "no error");
  CHECK(m == j);  // no key left behind by the refusals
}

TEST_CASE("a scene that would not fit is refused before anything is filled", "[scene][input][resources]") {
  Json j = Json::parse(R"({
    "fluid": {"sound_speed": 20}, "solver": {"spacing": 0.02},
    "fluid_blocks": [{"lo": [0, 0, 0], "hi": [1, 1, 0.5]}],
    "walls": [{"type": "tank", "lo": [0, 0, 0], "hi": [1, 1, 1]}],
    "bodies": [{"name": "ball", "shape": "sphere", "radius": 0.1, "density": 500, "position": [0.5, 0.5, 0.7]}]
  })");
  // The counts are those the world then creates: the fluid exactly (the ball is above it), the
  // markers within 20% (the ball's shell is an estimate).
  const fsi::Scene small = fsi::parse_scene(j);
  const fsi::ResourceEstimate e = fsi::estimate_resources(small);
  const fsi::World w = fsi::build_world(small);
  CHECK(e.fluid == static_cast<double>(w.fluid_count()));
  CHECK(e.markers == Approx(static_cast<double>(w.marker_count())).epsilon(0.2));
  // 350 bytes plus 2.5 per neighbour within the support 2 h per particle (h = 1.2 dx: 58).
  REQUIRE(small.solver.h_over_dx == 1.2);
  CHECK(e.bytes == Approx((e.fluid + e.markers) * (350.0 + 2.5 * 4.0 / 3.0 * M_PI * 2.4 * 2.4 * 2.4)).epsilon(1e-9));

  // A spacing with a zero too many: refused with the counts, at once, not filled.
  j["solver"]["spacing"] = 0.0002;
  const fsi::Scene big = fsi::parse_scene(j);
  REQUIRE_THROWS_WITH(fsi::build_world(big, 1e9),
                      StartsWith("solver.spacing 0.0002 gives 6.25e+10 fluid particles and ") &&
                          Contains("must be at most 4294967295 (32-bit indices)"));
  j["solver"]["spacing"] = 0.004;  // 7.8 million fluid particles and 1 million markers: 4.4 GB
  REQUIRE_THROWS_WITH(fsi::build_world(fsi::parse_scene(j), 1e9),
                      StartsWith("solver.spacing 0.004 gives 7.81e+06 fluid particles and ") &&
                          Contains("(about 4.4 GB)") && EndsWith("GB); --max-memory is 1.0 GB"));
}

TEST_CASE("the base scene of these tests is valid", "[scene]") {
  const fsi::Scene s = fsi::parse_scene(base_scene());
  CHECK(s.bodies.size() == 3);
  CHECK(s.solver.dx == 0.02);
}

TEST_CASE("scene errors name the path, the value and what was expected", "[scene]") {
  Json j = base_scene();
  SECTION("unknown key, top level") {
    j["end_tme"] = 1.0;
    CHECK_THAT(error_of(j), StartsWith("end_tme is not a known key (did you mean \"end_time\"?); expected one of: "
                                       "description, fluid, solver,"));
  }
  SECTION("unknown key in an array entry") {
    j["bodies"][1]["desnity"] = 3;
    CHECK_THAT(error_of(j), StartsWith("bodies[1].desnity is not a known key (did you mean \"density\"?)"));
  }
  SECTION("unknown key without a near match") {
    j["solver"]["zzzzzz"] = 3;
    CHECK_THAT(error_of(j), StartsWith("solver.zzzzzz is not a known key; expected one of: spacing, h_over_dx"));
  }
  SECTION("wrong type") {
    j["solver"]["spacing"] = "0.02";
    CHECK(error_of(j) == "solver.spacing must be a number, got \"0.02\"");
    j["solver"]["spacing"] = 0.02;
    j["bodies"][0]["position"] = {1, 2};
    CHECK(error_of(j) == "bodies[0].position must be a 3-vector [x, y, z] of numbers, got [1,2]");
    j["bodies"][0]["position"] = {0.25, 0.1, 0.1};
    j["output"]["fluid"] = 1;
    CHECK(error_of(j) == "output.fluid must be true or false, got 1");
    j["output"]["fluid"] = true;
    j["solver"]["wall_tension"] = "yes";
    CHECK(error_of(j) == "solver.wall_tension must be true or false, got \"yes\"");
    j["solver"]["wall_tension"] = true;
    CHECK(fsi::parse_scene(j).solver.wall_tension);
    j["threads"] = 1.5;
    CHECK(error_of(j) == "threads must be an integer, got 1.5");
  }
  SECTION("out of range") {
    j["bodies"][2]["density"] = -3;
    CHECK(error_of(j) == "bodies[2].density must be > 0, got -3");
    j["bodies"][2]["density"] = 500;
    j["solver"]["cfl"] = 1.5;
    CHECK(error_of(j) == "solver.cfl must be in (0, 1], got 1.5");
    j["solver"]["cfl"] = 0.25;
    j["fluid"]["viscosity"] = 0;
    CHECK(error_of(j) == "fluid.viscosity must be > 0, got 0");
    j["fluid"]["viscosity"] = 1e-6;
    j["walls"][0]["approach"] = 3;
    CHECK(error_of(j) == "walls[0].approach must be 1 (projection) or 2 (Adami), got 3");
  }
  SECTION("missing required key") {
    j["solver"].erase("spacing");
    CHECK(error_of(j) == "solver.spacing must be a number, got nothing");
    j["solver"]["spacing"] = 0.02;
    j["walls"][0].erase("type");
    CHECK(error_of(j) == "walls[0].type must be \"tank\", \"plane\" or \"solid_box\", got nothing");
  }
  SECTION("not one of the choices") {
    j["walls"][0]["type"] = "tnk";
    CHECK(error_of(j) == "walls[0].type must be \"tank\", \"plane\" or \"solid_box\", got \"tnk\"");
    j["walls"][0]["type"] = "tank";
    j["bodies"][0]["motion"] = "floating";
    CHECK(error_of(j) == "bodies[0].motion must be \"dynamic\", \"static\" or \"kinematic\", got \"floating\"");
  }
  SECTION("a key of another variant") {
    j["walls"][0]["normal"] = "+z";
    CHECK(error_of(j) == "walls[0].normal does not apply to a wall of type \"tank\" (only to plane)");
    j["walls"][0].erase("normal");
    j["bodies"][1]["half_extents"] = {0.1, 0.1, 0.1};
    CHECK(error_of(j) == "bodies[1].half_extents does not apply to a body of shape \"sphere\" (only to box)");
  }
  SECTION("density and mass") {
    j["bodies"][0]["mass"] = 2.0;
    CHECK(error_of(j) == "bodies[0].density and bodies[0].mass must not both be given, got density 500 and mass 2.0");
    j["bodies"][0].erase("mass");
    j["bodies"][0].erase("density");
    CHECK(error_of(j) == "bodies[0].density or bodies[0].mass must be given for a dynamic body, got neither");
  }
  SECTION("names are unique") {
    j["bodies"][2]["name"] = "a";
    CHECK(error_of(j) == "bodies[2].name must be unique, got \"a\" (also bodies[0])");
  }
  SECTION("empty box") {
    j["fluid_blocks"][0]["hi"] = {0.2, 0.0, 0.1};
    CHECK(error_of(j) == "fluid_blocks[0].hi must be > fluid_blocks[0].lo on every axis, got lo [0.0,0.0,0.0] and hi [0.2,0.0,0.1]");
  }
  SECTION("not an object") {
    j["bodies"][0] = 3;
    CHECK(error_of(j) == "bodies[0] must be an object {...}, got 3");
  }
}

TEST_CASE("JSON syntax errors give the line and column", "[scene]") {
  // Line 3 is `  "solver": {"spacing": 0.02,,},`: the second comma is column 30.
  const std::string text = "{\n  \"fluid\": {\"sound_speed\": 10},\n  \"solver\": {\"spacing\": 0.02,,},\n}\n";
  CHECK_THAT(error_of_text(text), StartsWith("scene.json:3:30: JSON syntax error: "));
  // The column of the character where the parse failed: "tru}" is invalid at the "}".
  CHECK_THAT(error_of_text("{\"a\": tru}"), StartsWith("scene.json:1:10: JSON syntax error: ") && Contains("invalid literal"));
  CHECK_THAT(error_of_text("{\n\"a\": 1\n"), StartsWith("scene.json:3:1: JSON syntax error: "));
  // A key given twice is an error too: one of the two would be ignored.
  CHECK(error_of_text("{\"solver\": {\"spacing\": 0.02, \"spacing\": 0.01}}") ==
        "solver.spacing must be given once, got it twice");
  CHECK(error_of_text("{\"bodies\": [{}, {\"name\": \"x\", \"name\": \"y\"}]}") ==
        "bodies[1].name must be given once, got it twice");
}

TEST_CASE("build errors name the scene entry", "[scene]") {
  Json j = base_scene();
  j["bodies"][1]["position"] = {0.1, 0.1, 0.05};  // in the fluid, which it may not remove
  j["bodies"][1]["remove_overlap"] = false;
  const fsi::Scene s = fsi::parse_scene(j);
  REQUIRE_THROWS_AS(fsi::build_world(s), fsi::InputError);
  REQUIRE_THROWS_WITH(fsi::build_world(s), StartsWith("bodies[1]: body 'b' overlaps fluid particle"));
  j = base_scene();
  j["domain"] = {{"lo", {0, 0, 0}}, {"hi", {0.1, 0.3, 0.3}}};  // the fluid sticks out
  REQUIRE_THROWS_WITH(fsi::build_world(fsi::parse_scene(j)), StartsWith("the scene: fluid particle") &&
                                                              Contains("outside the domain"));
}

TEST_CASE("set overrides a key by its path and an unknown path is an error", "[scene]") {
  Json j = base_scene();
  fsi::apply_override(j, "bodies[2].density=700");
  fsi::apply_override(j, "solver.cfl=0.2");          // a key not in the file, default replaced
  fsi::apply_override(j, "output.interval=0.5");      // an object not in the file
  fsi::apply_override(j, "gravity[2]=-1.62");          // a component of a defaulted vector
  fsi::apply_override(j, "description=moon base");     // not JSON: a string
  fsi::apply_override(j, "domain.periodic=[false,true,false]");
  const fsi::Scene s = fsi::parse_scene(j);
  CHECK(s.bodies[2].desc.density == 700.0);
  CHECK(s.solver.cfl == 0.2);
  CHECK(s.output.interval == 0.5);
  CHECK(s.gravity == fsi::Vec3(0, 0, -1.62));
  CHECK(s.description == "moon base");
  CHECK(s.solver.domain.periodic[1]);

  const Json b = base_scene();
  CHECK_THAT(override_error(b, "bodies[0].desnity=3"),
             StartsWith("--set bodies[0].desnity=3: bodies[0].desnity is not a known key (did you mean \"density\"?)"));
  CHECK_THAT(override_error(b, "solvr.cfl=0.2"),
             StartsWith("--set solvr.cfl=0.2: solvr is not a known key (did you mean \"solver\"?)"));
  CHECK(override_error(b, "bodies[3].density=3") == "--set bodies[3].density=3: bodies has 3 entries, got index 3");
  CHECK(override_error(b, "probes[0].name=x") == "--set probes[0].name=x: probes has 0 entries, got index 0");
  CHECK(override_error(b, "gravity[3]=1") == "--set gravity[3]=1: gravity has 3 components, got index 3");
  CHECK(override_error(b, "end_time") == "--set end_time: must be key.path=value, got no '='");
  CHECK(override_error(b, "end_time.x=1") == "--set end_time.x=1: end_time is a number, it has no key \"x\"");
}

TEST_CASE("a scene without a key gets the table's default", "[scene]") {
  const Json in = Json::parse(R"({"fluid": {"sound_speed": 10}, "solver": {"spacing": 0.02},
      "fluid_blocks": [{"lo": [0, 0, 0], "hi": [0.1, 0.1, 0.1]}],
      "walls": [{"type": "plane"}], "bodies": [{"shape": "box", "mass": 1}],
      "probes": [{"type": "front"}], "joints": []})");
  const fsi::Scene s = fsi::parse_scene(in);
  const Json out = fsi::to_json(s);
  // Every key not given that the writer writes and that has a default in the table has that
  // default's value.
  int compared = 0;
  const auto check_object = [&](const Json& o, const std::string& table) {
    const Json* given = nullptr;
    for (const auto& [key, v] : in.items())
      if (table == key || table == key + "[]") given = v.is_array() ? &v[0] : &v;
    if (table == "scene") given = &in;
    for (const fsi::KeyDoc& k : fsi::schema_object(table).keys) {
      if (k.default_value.is_null() || k.type == "object" || k.type == "array" || !o.contains(k.key)) continue;
      if (given && given->contains(k.key)) continue;
      INFO(table << "." << k.key);
      CHECK(o.at(k.key) == k.default_value);
      ++compared;
    }
  };
  check_object(out, "scene");
  check_object(out["fluid"], "fluid");
  check_object(out["solver"], "solver");
  check_object(out["output"], "output");
  check_object(out["fluid_blocks"][0], "fluid_blocks[]");
  check_object(out["walls"][0], "walls[]");
  check_object(out["bodies"][0], "bodies[]");
  check_object(out["probes"][0], "probes[]");
  CHECK(compared > 50);
  // The library's own defaults are the scene's.
  CHECK(s.solver.cfl == sph::SolverSettings{}.cfl);
  CHECK(s.bodies[0].desc.friction == rigid::BodyDesc{}.friction);
  CHECK(s.bodies[0].desc.name == "body0");
  // The plane wall without an extent spans the automatic domain, which holds the fluid block
  // and the body with the margin (4 supports = 0.192 m here).
  const sph::Domain& d = s.solver.domain;
  CHECK(s.walls[0].lo == d.lo);
  CHECK(s.walls[0].hi == d.hi);
  // The body (default: a 0.1 m cube at the origin) counts with its bounding sphere.
  CHECK(d.lo.x() == Approx(-0.05 * std::sqrt(3.0) - 4 * 2 * 1.2 * 0.02));
  CHECK(d.hi.x() == Approx(0.1 + 4 * 2 * 1.2 * 0.02));
}

TEST_CASE("the automatic domain is exact along periodic axes and holds the tank's markers", "[scene]") {
  Json j = base_scene();
  j["domain"]["periodic"] = {false, true, false};
  const fsi::Scene s = fsi::parse_scene(j);
  const sph::Domain& d = s.solver.domain;
  CHECK(d.lo.y() == 0.0);
  CHECK(d.hi.y() == 0.2);
  // Tank markers: 3 layers of 0.02 m (support 2.4 dx) beyond [0, 0.3] x [0, 0.2].
  CHECK(d.lo.x() < -0.06);
  CHECK(d.hi.x() > 0.36);
  REQUIRE_NOTHROW(fsi::build_world(s));
}

TEST_CASE("every key of the table is documented in docs/SCENES.md with its default", "[scene]") {
  std::ifstream in(SPHFSI_DOCS_DIR "/SCENES.md");
  REQUIRE(in);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string doc = ss.str();
  // The generated table (fsi-run --keys) is embedded verbatim.
  CHECK_THAT(doc, Contains(fsi::schema_markdown()));
}

TEST_CASE("the embedded default scene is demos/scenes/dam_break_box.json", "[scene]") {
  std::ifstream in(SPHFSI_SCENES_DIR "/dam_break_box.json");
  REQUIRE(in);
  std::stringstream ss;
  ss << in.rdbuf();
  CHECK(fsi::default_scene_text() == ss.str());
}

namespace {

void require_same_state(fsi::World& a, fsi::World& b) {
  const auto& pa = a.fluid_system().particles();
  const auto& pb = b.fluid_system().particles();
  REQUIRE(pa.size() == pb.size());
  REQUIRE(a.time() == b.time());
  std::size_t differing = 0;
  for (std::size_t i = 0; i < pa.size(); ++i)
    differing += !(pa.id[i] == pb.id[i] && pa.pos[i] == pb.pos[i] && pa.vel[i] == pb.vel[i] &&
                   pa.rho[i] == pb.rho[i] && pa.p[i] == pb.p[i] && pa.mass[i] == pb.mass[i]);
  CHECK(differing == 0);
  for (int i = 0; i < a.body_count(); ++i) {
    const auto sa = a.rigid_world().state(a.rigid_id(a.body(i))), sb = b.rigid_world().state(b.rigid_id(b.body(i)));
    CHECK(sa.position == sb.position);
    CHECK(sa.orientation.coeffs() == sb.orientation.coeffs());
    CHECK(sa.velocity == sb.velocity);
    CHECK(sa.angular_velocity == sb.angular_velocity);
    CHECK(a.fluid_force(a.body(i)) == b.fluid_force(b.body(i)));
  }
}

}  // namespace

TEST_CASE("a scene written back out and read again runs the same simulation bit for bit", "[scene]") {
  Json j = base_scene();
  // Values that do not print short, a kinematic body, an auto domain, probes, a tilted body.
  j["fluid"]["sound_speed"] = 10.0 / 3.0 * 3.1;
  j["solver"]["xsph"] = 0.1 / 3.0;
  j["solver"]["shepard_every"] = 7;
  j["bodies"][0]["orientation"] = {0.9, 0.1, 0.2, 0.3};  // not normalised: normalised on use
  j["bodies"][1]["approach"] = 1;
  j["bodies"][2]["motion"] = "kinematic";
  j["bodies"][2]["position"] = {0.1, 0.1, 0.05};
  j["bodies"][2]["kinematic"] = {{"type", "sinusoidal"}, {"amplitude", {0.01, 0, 0}}, {"frequency", 2.0 / 3.0}};
  j["fluid_blocks"][0]["velocity"] = {0.1, 0.0, -0.05};
  j["probes"] = Json::parse(R"([{"type": "point", "position": [0.1, 0.1, 0.05]}, {"type": "front", "axis": "-x"}])");
  j["joints"] = Json::parse(R"([{"type": "hinge", "a": "b", "pivot": [0.13, 0.1, 0.16], "axis": [0, 1, 0], "lower": -0.5, "upper": 0.5}])");
  const fsi::Scene s1 = fsi::parse_scene(j);
  const Json written = fsi::to_json(s1);
  const fsi::Scene s2 = fsi::parse_scene(fsi::parse_json(written.dump(2)));
  CHECK(fsi::to_json(s2) == written);
  fsi::World a = fsi::build_world(s1);
  fsi::World b = fsi::build_world(s2);
  for (int k = 0; k < 30; ++k) {
    a.step();
    b.step();
  }
  CHECK(a.fluid_system().max_fluid_speed() > 0.05);  // something happened
  require_same_state(a, b);
}

TEST_CASE("joint entries name existing bodies", "[scene]") {
  Json j = base_scene();
  j["joints"] = Json::parse(R"([{"type": "hinge", "a": "nope", "pivot": [0.1, 0.1, 0.1]}])");
  CHECK(error_of(j) == "joints[0].a must be the name of a body, got \"nope\"");
  j["joints"][0]["a"] = "a";
  j["joints"][0]["b"] = "a";
  CHECK(error_of(j) == "joints[0].b must be a body other than a, got \"a\"");
  j["joints"][0].erase("b");
  j["joints"][0]["lower"] = -1;
  CHECK(error_of(j) == "joints[0].upper must be given with joints[0].lower, got nothing");
  j["joints"][0]["upper"] = -2;
  CHECK(error_of(j) == "joints[0].upper must be >= lower, got -2");
  j["joints"][0]["type"] = "fixed";
  CHECK(error_of(j) == "joints[0].lower does not apply to a joint of type \"fixed\" (only to hinge or slider)");
  j["joints"][0].erase("lower");
  j["joints"][0].erase("upper");
  j["bodies"][0]["kinematic"] = {{"type", "hold"}};
  CHECK(error_of(j) == "bodies[0].kinematic applies to a kinematic body only, got motion \"dynamic\"");
}

TEST_CASE("kinematic motions and joints of a scene move the bodies as described", "[scene]") {
  Json j = base_scene();
  j["bodies"][0]["motion"] = "kinematic";
  j["bodies"][0]["kinematic"] = {{"type", "linear"}, {"velocity", {0.0, 0.0, 0.5}}};
  j["bodies"][2]["motion"] = "kinematic";
  j["bodies"][2]["kinematic"] = {{"type", "rotation"}, {"angular_velocity", {0.0, 0.0, 3.0}}, {"pivot", {0.15, 0.1, 0.3}}};
  // Sphere b hangs from a hinge about y through a point 5 cm beside its centre: a pendulum.
  j["joints"] = Json::parse(R"([{"type": "hinge", "a": "b", "pivot": [0.15, 0.1, 0.16], "axis": [0, 1, 0]}])");
  fsi::World sim = fsi::build_world(fsi::parse_scene(j));
  CHECK(sim.rigid_world().joint_count() == 1);
  for (int k = 0; k < 40; ++k) sim.step();
  const double t = sim.time();
  const auto a = sim.body_state(sim.body(0)), b = sim.body_state(sim.body(1)), c = sim.body_state(sim.body(2));
  CHECK((a.position - fsi::Vec3(0.25, 0.1, 0.1 + 0.5 * t)).norm() < 1e-12);
  CHECK((a.velocity - fsi::Vec3(0, 0, 0.5)).norm() < 1e-12);
  // c turns about the vertical through (0.15, 0.1): its centre stays 5 cm from that axis at its
  // height, at the angle 3 t.
  const fsi::Vec3 rc = c.position - fsi::Vec3(0.15, 0.1, 0.3);
  CHECK(rc.norm() == Approx(0.05).epsilon(1e-12));
  CHECK(std::atan2(rc.y(), rc.x()) == Approx(-M_PI + 3.0 * t).epsilon(1e-9));  // from pi, counter-clockwise
  // The pendulum swings in the x-z plane at 5 cm from its pivot (joint error: Bullet's
  // constraint solver, well below a millimetre).
  const fsi::Vec3 rb = b.position - fsi::Vec3(0.15, 0.1, 0.16);
  CHECK(rb.norm() == Approx(0.05).margin(5e-4));
  CHECK(std::abs(rb.y()) < 5e-4);
  CHECK(rb.z() < -1e-3);  // it has started to fall
}

// --- the table: every key it reads alone round-trips, every range and name list is enforced ---

namespace {

// A scene with an entry of every variant of every object (every shape, type and motion), so
// that each key of the table applies somewhere. Joints leave bodies[0] alone, so it may be
// renamed.
Json every_variant_scene() {
  return Json::parse(R"({
    "description": "every variant",
    "fluid": {"sound_speed": 10},
    "solver": {"spacing": 0.02},
    "fluid_blocks": [
      {"name": "box", "lo": [0, 0, 0], "hi": [0.2, 0.2, 0.1], "surface": 0.12},
      {"name": "m", "shape": "mesh", "mesh": "cube.obj", "scale": 0.1, "position": [0.5, 0.1, 0.05]}
    ],
    "walls": [
      {"type": "tank", "lo": [0, 0, 0], "hi": [0.6, 0.2, 0.3]},
      {"type": "plane", "normal": "-x", "offset": 0.6},
      {"type": "solid_box", "lo": [0.3, 0, 0], "hi": [0.35, 0.2, 0.05]}
    ],
    "bodies": [
      {"name": "free", "shape": "box", "half_extents": [0.03, 0.03, 0.03], "density": 500, "position": [0.25, 0.1, 0.1]},
      {"name": "b", "shape": "sphere", "radius": 0.03, "density": 500, "position": [0.1, 0.1, 0.16]},
      {"name": "c", "shape": "cylinder", "radius": 0.03, "half_height": 0.03, "mass": 1, "position": [0.1, 0.1, 0.3]},
      {"name": "d", "shape": "capsule", "radius": 0.02, "half_height": 0.02, "density": 500, "position": [0.4, 0.1, 0.25]},
      {"name": "e", "shape": "mesh", "mesh": "l_shape.obj", "scale": 0.1, "density": 500, "position": [0.45, 0.1, 0.2]},
      {"name": "f", "shape": "convex_hull", "mesh": "icosphere.obj", "scale": 0.03, "density": 500, "position": [0.2, 0.1, 0.25]},
      {"name": "k1", "shape": "box", "motion": "kinematic", "kinematic": {"type": "linear", "velocity": [0.1, 0, 0]}, "position": [0.1, 0.1, 0.5]},
      {"name": "k2", "shape": "box", "motion": "kinematic", "kinematic": {"type": "sinusoidal", "amplitude": [0.1, 0, 0], "frequency": 1}, "position": [0.3, 0.1, 0.5]},
      {"name": "k3", "shape": "box", "motion": "kinematic", "kinematic": {"type": "rotation", "angular_velocity": [0, 0, 1]}, "position": [0.5, 0.1, 0.5]},
      {"name": "k4", "shape": "box", "motion": "kinematic", "position": [0.5, 0.1, 0.7]},
      {"name": "s", "shape": "box", "motion": "static", "position": [0.5, 0.1, 0.9]}
    ],
    "joints": [
      {"type": "hinge", "a": "b", "b": "c", "pivot": [0.2, 0.1, 0.1], "axis": [0, 1, 0], "lower": -1, "upper": 1},
      {"type": "slider", "a": "c", "axis": [1, 0, 0]},
      {"type": "fixed", "a": "d"},
      {"type": "point", "a": "e", "b": "f"}
    ],
    "probes": [
      {"type": "point", "position": [0.1, 0.1, 0.05]},
      {"type": "elevation", "position": [0.1, 0.1, 0], "lo": [0, 0, 0]},
      {"type": "front", "axis": "-y", "hi": [1, 1, 1]}
    ],
    "output": {"interval": 0.1},
    "end_time": 0.5,
    "threads": 1
  })");
}

const std::string kMeshes = SPHFSI_MESHES_DIR;

// An object of the scene: where it is (a JSON pointer and the path errors name) and its table.
struct Place {
  std::string pointer, path;
  const fsi::ObjectDoc* table;
  std::string variant;  // the selector's value, given or default
};

std::vector<Place> places(const Json& j) {
  std::vector<Place> out;
  const auto add = [&](const std::string& pointer, const std::string& path, const std::string& table) {
    const fsi::ObjectDoc& doc = fsi::schema_object(table);
    std::string variant;
    if (!doc.selector.empty()) {
      const Json::json_pointer p(pointer + "/" + doc.selector);
      variant = j.contains(p) ? j.at(p).get<std::string>() : doc.find(doc.selector)->default_value.get<std::string>();
    }
    out.push_back({pointer, path, &doc, variant});
  };
  add("", "", "scene");
  for (const char* o : {"fluid", "solver", "domain", "output"}) add(std::string("/") + o, o, o);
  for (const char* a : {"fluid_blocks", "walls", "bodies", "joints", "probes"})
    for (std::size_t i = 0; i < j.at(a).size(); ++i) {
      const std::string at = std::string(a) + "[" + std::to_string(i) + "]";
      add(std::string("/") + a + "/" + std::to_string(i), at, std::string(a) + "[]");
      if (std::string(a) == "bodies" && j.at(a)[i].contains("kinematic"))
        add("/bodies/" + std::to_string(i) + "/kinematic", at + ".kinematic", "kinematic");
    }
  return out;
}

bool admits(const std::string& only, const std::string& variant) {
  return only.empty() || ("|" + only + "|").find("|" + variant + "|") != std::string::npos;
}

const fsi::KeyRange* range_for(const fsi::KeyDoc& k, const std::string& variant) {
  for (const fsi::KeyRange& r : k.ranges)
    if (admits(r.only, variant)) return &r;
  return nullptr;
}

std::string key_path(const Place& p, const std::string& key) { return p.path.empty() ? key : p.path + "." + key; }

// The first place where the key applies; for a key without a default, one that gives it (a body
// with a mass for `mass`: one with a density too would be refused).
const Place* place_for(const std::vector<Place>& all, const Json& j, const std::string& table, const fsi::KeyDoc& k) {
  const Place* first = nullptr;
  for (const Place& p : all) {
    if (p.table->name != table || !admits(k.only, p.variant)) continue;
    if (k.default_value.is_null() && j.contains(Json::json_pointer(p.pointer + "/" + k.key))) return &p;
    if (!first) first = &p;
  }
  return first;
}

// A valid value other than the one the scene has (given, else the default).
Json other_value(const fsi::KeyDoc& k, const Json& current, const std::string& variant) {
  if (!k.choices.empty()) {
    for (const Json& c : k.choices)
      if (c != current) return c;
    return nullptr;  // one name only
  }
  const fsi::KeyRange* r = range_for(k, variant);
  const auto shifted = [&](double x) {
    if (r && r->min && r->max) {  // inside, away from x
      const double y = x + 0.37 * (*r->max - *r->min);
      return r->contains(y) ? y : x - 0.37 * (*r->max - *r->min);
    }
    if (r && r->min && x + 0.37 <= *r->min) return *r->min + 0.37;
    return x + 0.37;
  };
  if (k.type == "number") return shifted(current.is_number() ? current.get<double>() : 0.0);
  if (k.type == "integer") return (current.is_number() ? current.get<int>() : 0) + 1;
  if (k.type == "boolean") return !current.get<bool>();
  if (k.type == "string") return current.is_string() ? current.get<std::string>() + "_2" : std::string("other");
  if (k.type == "quat") return Json::array({0.9, 0.1, 0.2, 0.3});
  if (k.type == "bool3") return Json::array({!current[0].get<bool>(), current[1], current[2]});
  if (k.type == "vec3") {
    Json v = current.is_array() ? current : Json::array({0.0, 0.0, 0.0});
    for (int c = 0; c < 3; ++c) v[c] = v[c].get<double>() + 0.011 * (c + 1);
    return v;
  }
  return nullptr;
}

}  // namespace

// Keys the table reads alone (KeyDoc::generic) and those with code of their own alike, but for
// two that are not written as given: a mesh file is written as an absolute path, and
// domain.margin as auto (the domain it made is written).
TEST_CASE("every key round-trips through to_json and parse_scene", "[scene][schema]") {
  const Json base = every_variant_scene();
  const std::vector<Place> all = places(base);
  const Json base_out = fsi::to_json(fsi::parse_scene(base, kMeshes));
  // Names that must name other bodies than the entry's own.
  const std::map<std::string, Json> named = {{"joints[].a", "d"}, {"joints[].b", "e"}};
  int tested = 0;
  for (const fsi::ObjectDoc& table : fsi::scene_schema()) {
    for (const fsi::KeyDoc& k : table.keys) {
      if (k.type == "object" || k.type == "array" || k.key == table.selector || k.key == "mesh" ||
          (table.name == "domain" && k.key == "margin"))
        continue;
      const Place* p = place_for(all, base, table.name, k);
      INFO(table.name << "." << k.key);
      REQUIRE(p);  // the scene has an entry the key applies to
      const Json::json_pointer ptr(p->pointer + "/" + k.key);
      const Json current = base.contains(ptr) ? base.at(ptr) : k.default_value;
      const auto it = named.find(table.name + "." + k.key);
      const Json v = it != named.end() ? it->second : other_value(k, current, p->variant);
      INFO(key_path(*p, k.key) << " = " << v.dump());
      if (v.is_null()) continue;  // solver.integrator: nothing else to choose
      CHECK(base_out.at(ptr) != v);
      Json j = base;
      j[ptr] = v;
      const Json out = fsi::to_json(fsi::parse_scene(j, kMeshes));
      CHECK(out.at(ptr) == v);
      CHECK(fsi::to_json(fsi::parse_scene(fsi::parse_json(out.dump()), kMeshes)) == out);
      ++tested;
    }
  }
  CHECK(tested >= 105);
}

TEST_CASE("every range of the table is enforced by the reader and by --set", "[scene][schema]") {
  const Json base = every_variant_scene();
  const std::vector<Place> all = places(base);
  int tested = 0;
  for (const fsi::ObjectDoc& table : fsi::scene_schema()) {
    for (const fsi::KeyDoc& k : table.keys) {
      for (const fsi::KeyRange& r : k.ranges) {
        const Place* p = nullptr;
        for (const Place& q : all)
          if (!p && q.table->name == table.name && admits(k.only, q.variant) && range_for(k, q.variant) == &r) p = &q;
        INFO(table.name << "." << k.key << " " << r.text());
        REQUIRE(p);
        const std::string path = key_path(*p, k.key);
        const Json::json_pointer ptr(p->pointer + "/" + k.key);
        const bool integer = k.type == "integer";
        // Just outside each bound, and on its inside.
        std::vector<std::pair<double, bool>> cases;  // value, inside
        const double step = integer ? 1.0 : 0.0;
        if (r.min) {
          cases.emplace_back(r.min_open ? *r.min : integer ? *r.min - step : std::nextafter(*r.min, -HUGE_VAL), false);
          cases.emplace_back(!r.min_open ? *r.min : integer ? *r.min + step : std::nextafter(*r.min, HUGE_VAL), true);
        }
        if (r.max) {
          cases.emplace_back(r.max_open ? *r.max : integer ? *r.max + step : std::nextafter(*r.max, HUGE_VAL), false);
          cases.emplace_back(!r.max_open ? *r.max : integer ? *r.max - step : std::nextafter(*r.max, -HUGE_VAL), true);
        }
        for (const auto& [x, inside] : cases) {
          Json v = integer ? Json(static_cast<int>(x)) : Json(x);
          if (k.type == "vec3") v = Json::array({x, 1.0, 1.0});  // one component out
          INFO(path << " = " << v.dump());
          Json j = base;
          j[ptr] = v;
          const std::string expected = path + " must be " + r.text() + ", got " + v.dump();
          if (inside) {
            CHECK_THAT(error_of(j, kMeshes), !Contains(path + " must be " + r.text()));
            continue;
          }
          CHECK(error_of(j, kMeshes) == expected);
          // --set says so as it sets the value, where the range does not depend on the variant.
          const std::string set = path + "=" + v.dump();
          if (r.only.empty()) CHECK(override_error(base, set) == "--set " + set + ": " + expected);
          ++tested;
        }
      }
    }
  }
  CHECK(tested > 40);
}

TEST_CASE("the table's defaults are in its ranges and among its names", "[scene][schema]") {
  for (const fsi::ObjectDoc& table : fsi::scene_schema())
    for (const fsi::KeyDoc& k : table.keys) {
      INFO(table.name << "." << k.key);
      if (!k.choices.empty()) {
        CHECK(k.ranges.empty());
        if (!k.default_value.is_null())
          CHECK(std::find(k.choices.begin(), k.choices.end(), k.default_value) != k.choices.end());
      }
      for (const fsi::KeyRange& r : k.ranges) {
        if (!k.default_value.is_number()) continue;
        CHECK(r.contains(k.default_value.get<double>()));
      }
      // The docs show what is allowed.
      CHECK(k.allowed.empty() == (k.choices.empty() && k.ranges.empty()));
    }
}

TEST_CASE("set: a bad name for an enum key lists the names of its enum table", "[scene][schema]") {
  const Json base = every_variant_scene();
  CHECK(override_error(base, "solver.kernel=cubic") ==
        "--set solver.kernel=cubic: solver.kernel must be \"cubic_spline\" or \"wendland_c2\", got \"cubic\"");
  CHECK(override_error(base, "walls[1].normal=up") ==
        "--set walls[1].normal=up: walls[1].normal must be \"+x\", \"-x\", \"+y\", \"-y\", \"+z\" or \"-z\", got \"up\"");
  CHECK(override_error(base, "bodies[0].approach=3") ==
        "--set bodies[0].approach=3: bodies[0].approach must be 1 (projection) or 2 (Adami), got 3");
  // Every choice key, selectors included: the message lists every name, in the table's order.
  int tested = 0;
  for (const Place& p : places(base))
    for (const fsi::KeyDoc& k : p.table->keys) {
      if (k.choices.empty() || !admits(k.only, p.variant)) continue;
      const std::string set = key_path(p, k.key) + "=nope";
      const std::string e = override_error(base, set);
      INFO(e);
      CHECK_THAT(e, StartsWith("--set " + set + ": " + key_path(p, k.key) + " must be ") && Contains(", got \"nope\""));
      std::size_t at = 0;
      for (const Json& c : k.choices) {
        at = e.find(c.dump(), at);
        CHECK(at != std::string::npos);
      }
      ++tested;
    }
  CHECK(tested > 40);
  // The reader gives the same list (the value not set by --set).
  Json j = base;
  j["solver"]["no_slip"] = "slip";
  CHECK(error_of(j, kMeshes) == "solver.no_slip must be \"mirror\" or \"linear\", got \"slip\"");
}

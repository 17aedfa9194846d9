// Mesh bodies and fluid filling a mesh in scene files (meshes/ of the repository).
#include <catch2/catch.hpp>
#include <cmath>
#include <set>

#include "fsi/output.hpp"
#include "fsi/scene.hpp"
#include "fsi/world.hpp"

using Catch::Contains;
using Catch::StartsWith;
using fsi::Json;
using fsi::Vec3;

namespace {

const std::string kMeshDir = SPHFSI_MESHES_DIR;

Json scene_with(const Json& blocks, const Json& bodies) {
  Json j = Json::parse(R"({"fluid": {"sound_speed": 10}, "solver": {"spacing": 0.01}, "threads": 1})");
  j["fluid_blocks"] = blocks;
  j["bodies"] = bodies;
  return j;
}

std::string mesh_scene_error(const Json& j) {
  try {
    fsi::parse_scene(j, kMeshDir);
  } catch (const fsi::InputError& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST_CASE("a mesh body of the cube mesh is the box: mass, markers, pose", "[scene][mesh]") {
  const Json blocks = Json::parse(R"([{"lo": [0, 0, 0], "hi": [0.5, 0.2, 0.05]}])");
  const Json bodies = Json::parse(R"([
    {"name": "box", "shape": "box", "half_extents": [0.05, 0.05, 0.05], "density": 500, "position": [0.1, 0.1, 0.2]},
    {"name": "mesh", "shape": "mesh", "mesh": "cube.obj", "density": 500, "position": [0.3, 0.1, 0.2]},
    {"name": "hull", "shape": "convex_hull", "mesh": "l_shape.obj", "density": 500, "position": [0.4, 0.1, 0.3]},
    {"name": "cup", "shape": "mesh", "mesh": "bucket.obj", "density": 500, "position": [0.2, 0.1, 0.4],
     "orientation": [0.7071067811865476, 0.7071067811865476, 0, 0]}
  ])");
  const fsi::Scene s = fsi::parse_scene(scene_with(blocks, bodies), kMeshDir);
  fsi::World sim = fsi::build_world(s);
  CHECK(sim.rigid_world().mass(sim.rigid_id(sim.body(1))) == Approx(sim.rigid_world().mass(sim.rigid_id(sim.body(0)))).epsilon(1e-12));
  CHECK(sim.rigid_world().mass(sim.rigid_id(sim.body(0))) == Approx(0.5));
  CHECK(sim.marker_count(sim.body(1)) == sim.marker_count(sim.body(0)));
  // The cube's file origin is its centre: the centre of mass is where the file's origin goes.
  CHECK((sim.body_state(sim.body(1)).position - Vec3(0.3, 0.1, 0.2)).norm() < 1e-12);
  // The cup's origin is its bottom centre; turned 90 degrees about x, its centre of mass lies
  // along -y from the origin (the cup's +z), at the height of the origin.
  const rigid::TriangleMesh cup = rigid::load_mesh(kMeshDir + "/bucket.obj");
  const double zc = rigid::mesh_mass_properties(cup).centre.z();
  CHECK(zc > 0.02);
  CHECK((sim.body_state(sim.body(3)).position - Vec3(0.2, 0.1 - zc, 0.4)).norm() < 1e-9);
  // The hull of the L is its prism: (0.1^2 - 0.07^2 / 2) x 0.04 m^3 at 500 kg/m^3.
  CHECK(sim.rigid_world().mass(sim.rigid_id(sim.body(2))) == Approx(500.0 * (0.01 - 0.0049 / 2.0) * 0.04).epsilon(1e-9));
  // Surfaces: the mesh's own triangles, posed.
  const fsi::VtkData v = fsi::bodies_vtk(sim);
  const auto* body = v.cell_array("body");
  REQUIRE(body);
  CHECK(std::count(body->integer.begin(), body->integer.end(), 1) == 12);
  // Written back out: the mesh's absolute path and the file frame's pose; the same scene again.
  const Json out = fsi::to_json(s);
  CHECK(out["bodies"][1]["mesh"] == kMeshDir + "/cube.obj");
  CHECK(out["bodies"][3]["position"] == Json::parse("[0.2, 0.1, 0.4]"));
  CHECK(fsi::to_json(fsi::parse_scene(out)) == out);
}

TEST_CASE("fluid filling a mesh: the cube mesh gives the box block's particles", "[scene][mesh]") {
  const Json box = Json::parse(R"([{"lo": [0, 0, 0], "hi": [0.1, 0.1, 0.1]}])");
  const Json mesh = Json::parse(R"([{"shape": "mesh", "mesh": "cube.obj", "position": [0.05, 0.05, 0.05]}])");
  fsi::World a = fsi::build_world(fsi::parse_scene(scene_with(box, Json::array()), kMeshDir));
  fsi::World b = fsi::build_world(fsi::parse_scene(scene_with(mesh, Json::array()), kMeshDir));
  const auto& pa = a.fluid_system().particles();
  const auto& pb = b.fluid_system().particles();
  REQUIRE(a.fluid_system().fluid_count() == 1000);
  REQUIRE(b.fluid_system().fluid_count() == 1000);
  // The same lattice points at the same hydrostatic pressure (surface: the mesh's top).
  std::map<std::array<long, 3>, double> pressure;
  for (std::size_t i = 0; i < pa.size(); ++i)
    pressure[{std::lround(pa.pos[i].x() / 0.001), std::lround(pa.pos[i].y() / 0.001), std::lround(pa.pos[i].z() / 0.001)}] = pa.p[i];
  std::size_t matched = 0;
  for (std::size_t i = 0; i < pb.size(); ++i) {
    const auto it = pressure.find({std::lround(pb.pos[i].x() / 0.001), std::lround(pb.pos[i].y() / 0.001), std::lround(pb.pos[i].z() / 0.001)});
    matched += it != pressure.end() && std::abs(it->second - pb.p[i]) < 1e-9 * 1000.0;
  }
  CHECK(matched == 1000);
  // A sphere (the icosphere, r = 5 cm) at dx = 1 cm: the particles fill the ball of radius
  // r - dx/2 (half a spacing inside the surface), within the lattice's roughness.
  const Json sphere = Json::parse(R"([{"shape": "mesh", "mesh": "icosphere.obj", "position": [0.2, 0.2, 0.2]}])");
  fsi::World c = fsi::build_world(fsi::parse_scene(scene_with(sphere, Json::array()), kMeshDir));
  const double r = 0.05 - 0.005;
  CHECK(c.fluid_system().fluid_count() * 1e-6 == Approx(4.0 / 3.0 * M_PI * r * r * r).epsilon(0.1));
  for (std::size_t i = 0; i < c.fluid_system().particles().size(); ++i)
    CHECK((c.fluid_system().particles().pos[i] - Vec3(0.2, 0.2, 0.2)).norm() < r + 1e-9);
}

TEST_CASE("mesh errors name the scene entry and the file", "[scene][mesh]") {
  const Json block = Json::parse(R"([{"lo": [0, 0, 0], "hi": [0.1, 0.1, 0.1]}])");
  Json j = scene_with(block, Json::parse(R"([{"shape": "mesh", "mesh": "nope.obj", "density": 500}])"));
  CHECK_THAT(mesh_scene_error(j), StartsWith("bodies[0].mesh: ") && Contains(kMeshDir + "/nope.obj"));
  j = scene_with(block, Json::parse(R"([{"shape": "mesh", "mesh": "cube_open.obj", "density": 500}])"));
  CHECK_THAT(mesh_scene_error(j), StartsWith("bodies[0].mesh: ") && Contains("cube_open.obj"));
  j = scene_with(Json::parse(R"([{"shape": "mesh", "mesh": "cube.obj", "lo": [0, 0, 0]}])"), Json::array());
  CHECK(mesh_scene_error(j) == "fluid_blocks[0].lo does not apply to a fluid block of shape \"mesh\" (only to box)");
  j = scene_with(block, Json::parse(R"([{"shape": "box", "mesh": "cube.obj", "density": 500}])"));
  CHECK(mesh_scene_error(j) == "bodies[0].mesh does not apply to a body of shape \"box\" (only to mesh or convex_hull)");
}

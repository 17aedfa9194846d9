// Walls that hold in the demo scenes (issue #8 item 2, "in any of the demo scenes"): each scene
// of demos/scenes run to its end time, the fluid inside its walls and bodies counted after
// every step (fsi::World::fluid_in_solids: centres past the first marker layer's plane, dx/2
// inside a surface, and beyond every marker layer of a wall). Label long (minutes in all).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <vector>
#include <string>

#include "fsi/scene.hpp"
#include "fsi/world.hpp"

namespace {

struct SceneLeaks {
  std::size_t entered_most = 0, through_most = 0;
  double deepest_dx = 0.0, deepest_t = 0.0;
  std::string deepest_in;
  fsi::Vec3 deepest_at = fsi::Vec3::Zero();
};

// `overrides`: fsi-run's --set assignments, applied in order.
SceneLeaks run_scene(const std::string& name, const std::vector<std::string>& overrides = {},
                     double end_time = 0.0) {
  const std::string path = std::string(SPHFSI_SCENES_DIR) + "/" + name + ".json";
  fsi::Json json = fsi::parse_json(fsi::read_text_file(path), path);
  for (const std::string& o : overrides) fsi::apply_override(json, o);
  fsi::Scene scene = fsi::parse_scene(json, std::filesystem::path(path).parent_path().string());  // as load_scene
  if (end_time > 0.0) scene.end_time = end_time;
  scene.threads = scene.solver.threads = 0;  // all cores
  fsi::World sim = fsi::build_world(scene);
  const double dx = sim.fluid_system().dx();
  SceneLeaks r;
  const auto look = [&] {
    const fsi::SolidEntries e = sim.fluid_in_solids();
    r.entered_most = std::max(r.entered_most, e.entered);
    r.through_most = std::max(r.through_most, e.through);
    if (e.deepest / dx > r.deepest_dx) {
      r.deepest_dx = e.deepest / dx;
      r.deepest_in = e.deepest_in;
      r.deepest_at = e.deepest_at;
      r.deepest_t = sim.time();
    }
  };
  look();
  while (sim.time() < scene.end_time * (1.0 - 1e-12)) {
    sim.step();
    look();
  }
  std::string set;
  for (const std::string& o : overrides) set += " --set " + o;
  std::printf("scene %s%s to t = %.3f s (%lld steps, %zu fluid, %zu removed: out of the domain %zu, too fast %zu, density %zu; backstop %zu): entered at most %zu at once, "
              "through %zu, deepest %.2f dx%s%s (t %.3f s at %.3f %.3f %.3f)\n",
              name.c_str(), set.c_str(), sim.time(), static_cast<long long>(sim.steps()), sim.fluid_count(),
              sim.fluid_system().removed_total(), sim.fluid_system().removed_by_reason()[0],
              sim.fluid_system().removed_by_reason()[1], sim.fluid_system().removed_by_reason()[2], sim.fluid_system().backstopped(), r.entered_most, r.through_most, r.deepest_dx,
              r.deepest_in.empty() ? "" : " in ", r.deepest_in.c_str(), r.deepest_t, r.deepest_at.x(),
              r.deepest_at.y(), r.deepest_at.z());
  return r;
}

}  // namespace

TEST_CASE("demo scenes: no fluid enters a wall or a body", "[long][leaks][scene_leaks]") {
  for (const char* name : {"dam_break_box", "bucket", "dam_break_2d", "flap_gate", "floating_box",
                           "floating_heave_roll", "hydrostatic_tank", "object_drop", "poiseuille_channel",
                           "wave_tank"}) {
    DYNAMIC_SECTION(name) {
      const SceneLeaks r = run_scene(name);
      CHECK(r.through_most == 0);
      CHECK(r.entered_most == 0);
    }
  }
}

// A scene made more violent by hand, counted the same way (hidden): SCENE_LEAKS_SCENE names it
// (default dam_break_box), SCENE_LEAKS_SET holds fsi-run --set assignments separated by
// spaces, SCENE_LEAKS_END the end time (default the scene's). For example
//   SCENE_LEAKS_SET="solver.artificial_viscosity=0 solver.h_over_dx=1.5" SCENE_LEAKS_END=2
//   build/tests/validation_tests "[scene_leaks_env]"
TEST_CASE("a scene given by the environment: no fluid through a wall or a body", "[.][scene_leaks_env]") {
  const char* name = std::getenv("SCENE_LEAKS_SCENE");
  const char* set = std::getenv("SCENE_LEAKS_SET");
  const char* end = std::getenv("SCENE_LEAKS_END");
  std::vector<std::string> overrides;
  if (set) {
    std::istringstream in(set);
    for (std::string o; in >> o;) overrides.push_back(o);
  }
  const SceneLeaks r = run_scene(name ? name : "dam_break_box", overrides, end ? std::stod(end) : 0.0);
  CHECK(r.through_most == 0);
}

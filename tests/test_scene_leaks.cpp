// Walls that hold in the demo scenes (issue #8 item 2, "in any of the demo scenes"): each scene
// of demos/scenes run to its end time, the fluid inside its walls and bodies counted after
// every step (fsi::World::fluid_in_solids: centres past the first marker layer's plane, dx/2
// inside a surface, and beyond every marker layer of a wall). Label long (minutes in all).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdio>
#include <string>

#include "fsi/scene.hpp"
#include "fsi/world.hpp"

namespace {

struct SceneLeaks {
  std::size_t entered_most = 0, through_most = 0;
  double deepest_dx = 0.0;
  std::string deepest_in;
};

SceneLeaks run_scene(const std::string& name) {
  fsi::Scene scene = fsi::load_scene(std::string(SPHFSI_SCENES_DIR) + "/" + name + ".json");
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
    }
  };
  look();
  while (sim.time() < scene.end_time * (1.0 - 1e-12)) {
    sim.step();
    look();
  }
  std::printf("scene %s to t = %.3f s (%lld steps, %zu fluid): entered at most %zu at once, through %zu, "
              "deepest %.2f dx%s%s\n",
              name.c_str(), sim.time(), static_cast<long long>(sim.steps()), sim.fluid_count(), r.entered_most,
              r.through_most, r.deepest_dx, r.deepest_in.empty() ? "" : " in ", r.deepest_in.c_str());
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

// Smoke tests: every scene file in demos/scenes parses, builds and runs a few steps. One test
// case per file, named "smoke: <file>", registered when the test program starts.
#include <catch2/catch.hpp>
#include <cmath>
#include <deque>
#include <filesystem>

#include "fsi/scene.hpp"
#include "fsi/world.hpp"

namespace {

void smoke(const std::string& path) {
  fsi::Scene scene = fsi::load_scene(path);
  CHECK(fsi::to_json(fsi::parse_scene(fsi::to_json(scene))) == fsi::to_json(scene));
  // One thread: test programs run side by side on the shared cores.
  scene.threads = scene.solver.threads = 1;
  fsi::World sim = fsi::build_world(scene);
  CHECK(sim.fluid_system().fluid_count() > 0);
  // No fluid starts beyond the surface of a wall or a body (build_world refuses it only past
  // the first marker layer's plane), nor gets past that plane in the first steps.
  const fsi::SolidEntries e0 = sim.fluid_in_solids();
  CHECK(e0.checked == sim.fluid_system().fluid_count());
  INFO("deepest " << e0.deepest << " m in " << e0.deepest_in);
  CHECK(e0.deepest == 0.0);
  for (int k = 0; k < 3; ++k) sim.step();
  CHECK(sim.time() > 0.0);
  CHECK(std::isfinite(sim.fluid_system().max_fluid_speed()));
  CHECK(sim.fluid_in_solids().entered == 0);
}

class SmokeTest : public Catch::ITestInvoker {
 public:
  explicit SmokeTest(std::string path) : path_(std::move(path)) {}
  void invoke() const override { smoke(path_); }

 private:
  std::string path_;
};

// Names must outlive the registry.
std::deque<std::string>& names() {
  static std::deque<std::string> n;
  return n;
}

const bool registered = [] {
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(SPHFSI_SCENES_DIR))
    if (e.path().extension() == ".json") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  for (const auto& f : files) {
    names().push_back("smoke: " + f.filename().string());
    static std::deque<Catch::AutoReg> regs;
    regs.emplace_back(new SmokeTest(f.string()), CATCH_INTERNAL_LINEINFO, Catch::StringRef(),
                      Catch::NameAndTags(names().back(), "[smoke][scene]"));
  }
  return true;
}();

}  // namespace

TEST_CASE("the scene directory holds the documented example scenes", "[smoke][scene]") {
  (void)registered;
  for (const char* f : {"dam_break_box.json", "hydrostatic_tank.json", "poiseuille_channel.json", "floating_box.json",
                        "flap_gate.json"})
    CHECK(std::filesystem::exists(std::filesystem::path(SPHFSI_SCENES_DIR) / f));
}

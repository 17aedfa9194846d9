// Fuzz target: scene text to a built world, without stepping it (fsi::parse_scene, to_json,
// build_world, which checks the resources first). Beyond not crashing, it checks the
// documented round trip: the resolved scene written out and read again is the same scene
// (to_json is a fixed point).
#include <cstdlib>
#include <iostream>

#include "fsi/scene.hpp"
#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fsi::Scene scene;
  try {
    scene = fsi::parse_scene(fuzz::text(data, size), "fuzz.json", SPHFSI_FUZZ_MESH_BASE);
  } catch (const fsi::Error&) {
    return 0;  // refused with a message: what the reader should do with bad text
  }
  const fsi::Json once = fsi::to_json(scene);
  const fsi::Json twice = fsi::to_json(fsi::parse_scene(once, SPHFSI_FUZZ_MESH_BASE));
  if (once != twice) {
    std::cerr << "to_json(parse_scene(to_json(s))) differs from to_json(s):\n"
              << once.dump(1) << "\n---\n" << twice.dump(1) << "\n";
    std::abort();
  }
  try {
    fsi::World world = fsi::build_world(scene, fuzz::kMaxSceneBytes);  // check_resources first
  } catch (const fsi::Error&) {
  }
  return 0;
}

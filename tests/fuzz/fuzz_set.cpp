// Fuzz target: --set overrides (fsi::apply_override) on the default scene, one per line, then
// the scene read from the result (not built: fuzz_scene builds). Every override is either
// applied or refused with an fsi::Error; an applied one must leave a scene that parse_scene
// reads or refuses with an fsi::Error.
#include <sstream>

#include "fsi/scene.hpp"
#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const fsi::Json base = fsi::parse_json(fsi::default_scene_text(), "default scene");
  fsi::Json scene = base;
  std::istringstream lines(fuzz::text(data, size));
  std::string line;
  while (std::getline(lines, line)) {
    try {
      fsi::apply_override(scene, line);
    } catch (const fsi::Error&) {
    }
  }
  try {
    (void)fsi::parse_scene(scene);
  } catch (const fsi::Error&) {
  }
  return 0;
}

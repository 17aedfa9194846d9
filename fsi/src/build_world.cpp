// A World from a Scene: the scene's definitions added in order, errors named by scene entry.
#include <exception>
#include <optional>

#include "fsi/scene.hpp"

namespace fsi {

namespace {

// Runs f; an input error it throws is re-thrown naming the scene entry it came from. Errors
// that already name one (the reader's) pass as they are.
template <class F>
auto at(const std::string& path, F&& f) {
  try {
    return f();
  } catch (const InputError& e) {
    throw InputError(path + ": " + e.what());
  }
}

std::string item(const char* key, std::size_t i) { return std::string(key) + "[" + std::to_string(i) + "]"; }

}  // namespace

namespace {

// The world of the scene, filled but not initialised.
World fill_world(const Scene& s, double max_memory_bytes) {
  check_resources(s, max_memory_bytes);
  WorldDef def;
  def.fluid = s.fluid;
  def.solver = s.solver;
  // The scene's solver.body_force is resolved to gravity + body_force; the World takes them apart.
  def.solver.body_force = Vec3::Zero();
  def.gravity = s.gravity;
  def.fluid_body_force = s.body_force;
  World world = at("solver", [&] { return World(def); });

  for (std::size_t i = 0; i < s.fluid_blocks.size(); ++i)
    at(item("fluid_blocks", i), [&] { return world.add_fluid(s.fluid_blocks[i]); });
  for (std::size_t i = 0; i < s.walls.size(); ++i)
    at(item("walls", i), [&] { return world.add_wall(s.walls[i]); });
  for (std::size_t i = 0; i < s.bodies.size(); ++i)
    at(item("bodies", i), [&] { return world.add_body(s.bodies[i].desc); });
  for (std::size_t i = 0; i < s.joints.size(); ++i) {
    const JointSpec& j = s.joints[i];
    JointDef d;
    d.name = j.name;
    d.kind = j.type;
    d.a = world.body(s.body_index(j.a));
    if (!j.b.empty()) d.b = world.body(s.body_index(j.b));
    d.pivot = j.pivot;
    d.axis = j.axis;
    d.lower = j.lower;
    d.upper = j.upper;
    at(item("joints", i), [&] { return world.add_joint(d); });
  }
  for (std::size_t i = 0; i < s.probes.size(); ++i)
    at(item("probes", i), [&] { return world.add_probe(s.probes[i]); });
  return world;
}

}  // namespace

World build_world(const Scene& s, double max_memory_bytes, sph::Partition* partition) {
  if (!partition) {
    World world = fill_world(s, max_memory_bytes);
    at("the scene", [&] {
      world.initialize();
      return 0;
    });
    return world;
  }
  // Every process builds the whole scene. One that fails (a mesh file it cannot read) must not
  // leave the others waiting in the first step's exchanges: they agree first, and all stop.
  std::optional<World> made;
  std::exception_ptr failed;
  try {
    made.emplace(fill_world(s, max_memory_bytes));
  } catch (...) {
    failed = std::current_exception();
  }
  if (partition->any(failed != nullptr)) {
    if (failed) std::rethrow_exception(failed);
    throw InputError("the scene could not be built on another process (of " + std::to_string(partition->ranks()) +
                     "), which names the cause");
  }
  made->fluid_system().set_partition(partition);
  at("the scene", [&] {
    made->initialize();
    return 0;
  });
  return std::move(*made);
}

}  // namespace fsi

// Scene files: a JSON description of a coupled fluid / rigid-body simulation (docs/SCENES.md).
//
// Reading a scene resolves every default, so a Scene is complete: to_json(scene) writes it back
// out with every key, and reading that again gives the same simulation, bit for bit. Every key
// (type, unit, default, range, choices, meaning, the field it goes to) lives in one table,
// scene_schema(), which the reader, the writer, --set overrides and the documentation all use.
// A key that is not in the table is an error, never ignored.
#pragma once

#include <array>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "fsi/errors.hpp"
#include "fsi/world.hpp"
#include "rigid/mesh.hpp"
#include "rigid/rigid_world.hpp"
#include "sph/fluid_system.hpp"

namespace fsi {

using Json = nlohmann::ordered_json;

// Bad scene input is an fsi::InputError whose message names the JSON path, the value and what
// was expected:
//   bodies[2].density must be > 0, got -3
//   scene.json:4:17: JSON syntax error: ...

// --- the resolved scene: the World's definitions, with names for what refers to bodies ---

struct BodySpec {
  BodyDef desc;                  // shape, motion (with a kinematic body's prescribed motion),
                                 // mass or density, pose, velocities, contact, coupling
  std::optional<MeshDef> mesh;   // mesh and convex-hull bodies: the file and its placement
};

struct JointSpec {
  std::string name;
  rigid::JointKind type = rigid::JointKind::Hinge;
  std::string a, b;        // body names; b empty: the world
  Vec3 pivot = Vec3::Zero();            // world, m
  Vec3 axis = Vec3(0, 0, 1);            // world; hinge axis, slider direction
  std::optional<double> lower, upper;   // limits, rad or m; none: free
};

struct OutputSpec {
  std::string directory = "out";
  double interval = 0.02;       // s between frames
  bool fluid = true;            // fluid_*.vtu + fluid.pvd
  bool markers = true;          // markers_*.vtu + markers.pvd
  bool surfaces = true;         // bodies_*.vtp + bodies.pvd
  bool bodies_csv = true;
  bool probes_csv = true;
  bool base64 = false;          // inline base64 instead of appended raw binary
  double checkpoint_interval = 0.0;  // s between checkpoints (checkpoint_NNNNNN.h5); 0: none
};

struct Scene {
  std::string description;
  sph::FluidParams fluid;
  sph::SolverSettings solver;   // solver.domain and solver.body_force are resolved here
  Vec3 gravity = Vec3(0, 0, -9.81);   // fluid and bodies, m/s^2
  Vec3 body_force = Vec3::Zero();     // extra acceleration of the fluid only, m/s^2
  std::vector<FluidBlockDef> fluid_blocks;
  std::vector<WallDef> walls;
  std::vector<BodySpec> bodies;
  std::vector<JointSpec> joints;
  std::vector<ProbeDef> probes;
  OutputSpec output;
  double end_time = 1.0;
  int threads = 0;

  // Index of the body of that name, or -1.
  int body_index(const std::string& name) const;
};

// The world a scene describes, initialised (pressures and forces at t = 0). Errors are
// InputErrors naming the scene entry ("bodies[1]: ..."). The scene's names find the ids:
// world.find_body("crate"); its bodies, walls, probes and joints are the world's in order.
// Refuses a scene that would not fit (check_resources) before it allocates anything.
// partition: the fluid's domain decomposition over processes (fsi/mpi.hpp), set before the
// world is initialised; nullptr: one process.
World build_world(const Scene& scene, double max_memory_bytes = 0.0, sph::Partition* partition = nullptr);

// What a scene will create, counted from its definitions before anything is filled: fluid
// particles of its box blocks, markers of its walls and primitive bodies (mesh blocks and mesh
// bodies are not counted), and the memory they need (bytes, from the measured cost per particle).
struct ResourceEstimate {
  double fluid = 0.0;
  double markers = 0.0;
  double bytes = 0.0;
};
ResourceEstimate estimate_resources(const Scene& scene);
// InputError if the estimate passes max_bytes (0: the machine's physical memory), naming the
// counts and bytes, or if the particles would overflow the 32-bit particle indices.
void check_resources(const Scene& scene, double max_bytes = 0.0);
double physical_memory_bytes();

// --- reading and writing ---

// Parses scene text; `source` names it in syntax errors ("scene.json:3:14: ..."). Relative mesh
// paths are relative to `base_dir` (empty: the working directory).
Scene parse_scene(const std::string& text, const std::string& source = "scene",
                  const std::string& base_dir = "");
// Reads a scene from a JSON value (already parsed).
Scene parse_scene(const Json& j, const std::string& base_dir = "");
// Parses JSON text with line:column syntax errors and duplicate keys refused.
Json parse_json(const std::string& text, const std::string& source = "scene");
Scene load_scene(const std::string& path);  // mesh paths relative to the file's directory
std::string read_text_file(const std::string& path);

// The resolved scene with every key; parse_scene(to_json(s)) gives the same simulation.
Json to_json(const Scene& s);

// Applies one "key.path[i].key=value" override (the value parsed as JSON, else taken as a
// string) to raw scene JSON. The path must name a documented key, and a value for a single key
// must have its type, choices and range (InputError otherwise, prefixed "--set key.path=value: ").
void apply_override(Json& scene, const std::string& assignment);

// The embedded default scene (demos/scenes/dam_break_box.json), as text.
const std::string& default_scene_text();

// --- the table: every key, its type, unit, default, range and meaning ---
//
// One table (fsi/src/scene_schema.cpp) describes every key once; the reader, to_json,
// apply_override and schema_markdown all work from it. scene_schema() is its documentation view.

// A bound on a number key (with every_axis, on each component of a vec3).
struct KeyRange {
  std::optional<double> min, max;
  bool min_open = false, max_open = false;  // open: the bound itself is outside
  bool every_axis = false;
  std::string only;  // "a|b": for objects whose selector is a or b only; empty: for all
  bool contains(double x) const;
  std::string text() const;  // "> 0", ">= 1", "in (0, 1]", "> 0 on every axis"
};

struct KeyDoc {
  std::string key;
  std::string type;    // number, integer, boolean, string, vec3, quat, bool3, object, array
  std::string unit;    // SI unit, "-" if none
  Json default_value;  // null: see default_note
  std::string default_note;  // shown when default_value is null ("required", "auto", ...)
  std::string meaning;
  std::string object;  // for object / array keys: the name of the child object's table
  std::string only;    // "a|b": only for objects whose selector (type or shape) is a or b
  std::vector<KeyRange> ranges;  // the first whose `only` admits the object's variant applies
  std::vector<Json> choices;     // the names a choice key takes (strings, or approach's numbers)
  std::string allowed;           // ranges or choices as the docs show them ("" if none)
  // Read and written through its field in the resolved Scene by the table alone (no code of
  // its own: not the mesh keys, the automatic domain, density-or-mass, ...).
  bool generic = false;
};

struct ObjectDoc {
  std::string name;      // "scene", "fluid", "bodies[]", ...
  std::string selector;  // the key that selects the variant ("type", "shape"), if any
  std::string about;
  std::vector<KeyDoc> keys;
  const KeyDoc* find(const std::string& key) const;
};

const std::vector<ObjectDoc>& scene_schema();
const ObjectDoc& schema_object(const std::string& name);
// The table as Markdown (docs/SCENES.md embeds it).
std::string schema_markdown();

}  // namespace fsi

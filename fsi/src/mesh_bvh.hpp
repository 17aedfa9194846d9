// Internal: FCL's bounding-volume tree of a triangle mesh and the nearest-point search in it,
// which live in a module of their own, libsphfsi_mesh_bvh-<version>.so, loaded the first time a
// mesh is queried (MeshQuery). Loading FCL costs a process about 3 MB resident, its relocations
// and symbol tables, whether or not it samples a mesh; most scenes (walls and primitive bodies)
// sample none, and a process that does not, does not load FCL.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "rigid/mesh.hpp"

namespace fsi::internal {

// The module's functions. A tree is built once per mesh and only read after that (from many
// threads at once).
struct BvhApi {
  void* (*build)(const rigid::TriangleMesh& mesh);
  void (*destroy)(void* tree);
  // The nearest surface point to x (3 doubles) within max_distance: point and distance, or
  // distance infinity when no point is that near.
  void (*nearest)(const void* tree, const rigid::TriangleMesh& mesh, const double* x, double max_distance,
                  double* point, double* distance);
};

// The interface's version: a module answers only the version it was built with, and only for
// a rigid::TriangleMesh of the size it knows. Bump it when BvhApi changes.
constexpr int kBvhAbi = 1;

// The module's file name (SPHFSI_MESH_BVH_NAME, from the build).
const char* bvh_module_name();

// The module's functions, loaded on the first call; throws std::runtime_error naming every
// place it looked and why each failed. The places, in order: the file named by the environment
// variable SPHFSI_MESH_BVH; the module in this build tree; the name alone (the runpath of the
// program or library that holds this code, LD_LIBRARY_PATH, the system's directories); the
// directories of that program or library and of the running program, and an installed
// program's library directory beside each.
const BvhApi& bvh_api();

// The same search over `paths` alone, without keeping what it loads (for tests): nullptr and
// `why` (one line per path) when none loads.
const BvhApi* load_bvh_module(const std::vector<std::string>& paths, std::string& why);

}  // namespace fsi::internal

extern "C" {
// The module's one entry point: its functions, or nullptr for another abi or mesh layout.
const fsi::internal::BvhApi* sphfsi_mesh_bvh_api(int abi, std::size_t mesh_bytes);
}

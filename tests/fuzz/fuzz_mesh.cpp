// Fuzz target: the mesh loaders (rigid::parse_mesh, which load_mesh reads files with), then
// what a body made from the mesh goes through: the closedness check, the mass properties, the
// body frame and the convex hull. Built twice, as fuzz_obj and fuzz_stl (SPHFSI_FUZZ_MESH_NAME
// gives the format). Bad meshes are rigid::InputErrors.
#include <cmath>
#include <cstdlib>

#include "fuzz_common.hpp"
#include "rigid/mesh.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  rigid::TriangleMesh mesh;
  try {
    mesh = rigid::parse_mesh(fuzz::text(data, size), SPHFSI_FUZZ_MESH_NAME);
  } catch (const rigid::InputError&) {
    return 0;
  }
  // A loaded mesh is indexed and finite, whatever the file said.
  for (const auto& t : mesh.triangles)
    for (int v : t)
      if (v < 0 || v >= static_cast<int>(mesh.vertices.size())) std::abort();
  for (const auto& v : mesh.vertices)
    if (!v.allFinite()) std::abort();
  try {
    rigid::require_closed(mesh);
    (void)rigid::mesh_mass_properties(mesh);
    (void)rigid::to_body_frame(mesh);
  } catch (const rigid::InputError&) {
  }
  try {
    (void)rigid::convex_hull(mesh);
  } catch (const rigid::InputError&) {
  }
  return 0;
}

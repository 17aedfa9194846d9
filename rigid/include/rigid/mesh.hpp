// Triangle meshes for rigid bodies: loading (OBJ, STL), the closedness check, exact mass
// properties of the enclosed solid, the body frame, and convex hulls.
//
// A body's mesh (BodyDesc::mesh) is given in the BODY frame: origin at the centre of mass, axes
// principal. A mesh from a file is in the file's frame M; to_body_frame() re-expresses it in
// its body frame B and returns the pose X_MB of B in M, and place_file_frame() then sets the
// BodyDesc pose that puts the file's frame where the user wants it:
//
//   rigid::BodyFrameMesh b = rigid::to_body_frame(rigid::load_mesh("meshes/bucket.obj"));
//   rigid::BodyDesc d;
//   d.shape = rigid::ShapeKind::Mesh;
//   d.mesh = b.mesh;
//   rigid::place_file_frame(d, X_WM, b.X_MB);  // the file's origin and axes at X_WM in the world
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "rigid/rigid_world.hpp"

namespace rigid {

// An indexed triangle mesh. Triangles list vertex indices counter-clockwise seen from outside
// (outward normals by the right-hand rule).
struct TriangleMesh {
  std::vector<Vec3> vertices;                 // m
  std::vector<std::array<int, 3>> triangles;  // indices into vertices
  std::string source;                         // file name (or a label), for error messages
};

// Loads an OBJ (through tinyobjloader; polygons are triangulated) or STL (binary or ASCII) file,
// by its extension (.obj, .stl, any case), multiplying coordinates by `scale` (> 0). Vertices
// at exactly the same position are merged, so that an STL file (which has no indices) or an OBJ
// file with repeated seam vertices gives an indexed mesh whose closedness can be checked.
// Throws InputError naming the file for a missing or unreadable file, an unknown extension, a
// malformed file, no triangles, an index out of range or a triangle repeating a vertex.
TriangleMesh load_mesh(const std::string& path, double scale = 1.0);
// The same from the file's bytes, already read: `name` gives the format (its extension) and
// names the mesh in errors. What load_mesh parses with, and what the fuzz target feeds.
TriangleMesh parse_mesh(const std::string& bytes, const std::string& name, double scale = 1.0);

// Throws InputError unless the mesh bounds a solid: every undirected edge used by exactly two
// triangles, in opposite directions (closed, consistently oriented), and the enclosed signed
// volume positive (outward normals). An inside-out mesh is refused, not flipped: it is usually a
// modelling or export error that the user should see. The message names the mesh, an offending
// edge (vertex indices and positions) and how many edges are wrong.
void require_closed(const TriangleMesh& m);

// Mass properties of the homogeneous solid bounded by a closed mesh (require_closed first), in
// the mesh's frame: exact for polyhedra (divergence theorem over the signed tetrahedra of the
// triangles, Mirtich 1996; Eberly, "Polyhedral mass properties").
struct MeshMassProperties {
  double volume = 0.0;                                         // m^3
  Vec3 centre = Vec3::Zero();                                  // centre of mass, m
  Eigen::Matrix3d inertia_per_mass = Eigen::Matrix3d::Zero();  // about the centre, m^2
  Vec3 principal_moments = Vec3::Zero();                       // per unit mass, m^2
  // R_MB: its columns are the principal axes (a right-handed rotation). When the inertia is
  // already diagonal in the mesh's axes (to 1e-12 relative) they are kept (R_MB = identity);
  // otherwise the eigenvectors are ordered and signed to be closest to the mesh's axes.
  Eigen::Matrix3d principal_axes = Eigen::Matrix3d::Identity();
};
MeshMassProperties mesh_mass_properties(const TriangleMesh& m);

// A mesh re-expressed in its body frame B (centre of mass at the origin, principal axes), and
// the pose of B in the mesh's own frame M: p_M = X_MB * p_B.
struct BodyFrameMesh {
  std::shared_ptr<const TriangleMesh> mesh;
  Eigen::Isometry3d X_MB = Eigen::Isometry3d::Identity();
};
BodyFrameMesh to_body_frame(const TriangleMesh& m);  // m closed (require_closed)

// Sets d.position and d.orientation (the centre of mass pose X_WB = X_WM X_MB) so that the
// mesh's file frame M sits at X_WM in the world.
void place_file_frame(BodyDesc& d, const Eigen::Isometry3d& X_WM, const Eigen::Isometry3d& X_MB);

// The convex hull of a mesh's vertices (its triangles are ignored) as a closed, outward
// triangulated mesh whose vertices are input vertices (exactly). Throws InputError when the
// points span no volume (fewer than 4, or all coplanar).
TriangleMesh convex_hull(const TriangleMesh& points);

}  // namespace rigid

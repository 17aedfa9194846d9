// BCE markers sampled on a rigid body's shape, in the body frame (origin at the centre of mass).
#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <vector>

#include "rigid/rigid_world.hpp"

namespace fsi {

using Vec3 = Eigen::Vector3d;

namespace internal {
class MeshQuery;
}

// Distance queries on one body's shape (body frame). For ConvexHull and Mesh shapes it builds
// the mesh's search structures once (a bounding-volume tree and a grid of the triangles); build
// one and query it many times. Copies share them; queries are const and thread-safe.
class ShapeQuery {
 public:
  // Validates the shape (rigid::mass_properties: sizes; a mesh closed and in its body frame).
  explicit ShapeQuery(const rigid::BodyDesc& shape);
  ~ShapeQuery();
  ShapeQuery(const ShapeQuery&);
  ShapeQuery& operator=(const ShapeQuery&);

  // Signed distance of x to the surface, negative inside, m.
  double signed_distance(const Vec3& x) const;
  // The point of the surface nearest to x.
  Vec3 nearest_surface_point(const Vec3& x) const;
  // signed_distance(x) < r, without a distance query for points outside the bounding box by r
  // or more.
  bool closer_than(const Vec3& x, double r) const;
  // The shape's bounding box, body frame, m.
  const Eigen::AlignedBox3d& bounds() const { return bounds_; }
  const rigid::BodyDesc& shape() const { return shape_; }

 private:
  friend struct MarkerSampler;
  rigid::BodyDesc shape_;
  Eigen::AlignedBox3d bounds_;
  std::shared_ptr<const internal::MeshQuery> mesh_;  // ConvexHull (its hull) and Mesh
};

// Signed distance of x (body frame) to the shape's surface: negative inside. For ConvexHull and
// Mesh shapes each call builds the search structures: use a ShapeQuery for many points.
double signed_distance(const rigid::BodyDesc& shape, const Vec3& x);
// The point of the surface nearest to x (body frame). Same remark.
Vec3 nearest_surface_point(const rigid::BodyDesc& shape, const Vec3& x);

struct MarkerSample {
  std::vector<Vec3> pos;   // marker positions, body frame, m
  std::vector<Vec3> proj;  // their Approach 1 projection points on the surface, body frame, m
};

// Markers filling a shell `layers` spacings deep inside the surface (a thin body completely),
// each standing for dx^3 of it, so that the shell's volume from the surface to layers dx deep
// is covered (it meets the fluid's, which keeps its particles outside the surface):
// - box, mesh, convex hull: the lattice (i + 1/2) dx centred on the shape's bounding box, every
//   point with -layers dx < signed distance < 0 (a face half-way between lattice planes has its
//   outer layer dx/2 inside). For meshes the inside test runs once per lattice row (the row's
//   crossings with the triangles), the distance only inside;
// - sphere, cylinder, capsule: layers parallel to the surface at depths (k + 1/2) dx, each
//   covered at about one marker per dx^2 (rings of even counts; a sphere's about its x axis,
//   with a marker at each pole), mirror images of each other through the planes x = 0, y = 0
//   and z = 0 of the body's frame, so the fluid sees a smooth surface instead of a lattice staircase, the outer layer dx/2
//   inside; a core thinner than a spacing is filled with discs, rings or a line of markers.
// Deterministic: the same markers in the same order on every run.
MarkerSample sample_markers(const ShapeQuery& shape, double dx, int layers);
MarkerSample sample_markers(const rigid::BodyDesc& shape, double dx, int layers);

}  // namespace fsi

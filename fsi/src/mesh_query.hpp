// Internal: distance and inside queries on a closed triangle mesh, for marker sampling and the
// overlap test of the coupling.
//
// Unsigned distance and nearest point: a bounding-volume tree of FCL, built once, in a module
// loaded when the first mesh is queried (mesh_bvh.hpp, mesh_bvh.cpp).
//
// Inside or outside: the winding number along the line through the point parallel to x, from
// the signed crossings of the triangles (a crossing counts -1 where the line enters the solid,
// +1 where it leaves). Whether the line passes through a triangle is decided in the y-z plane by
// exact orientation predicates (a floating-point filter, then an exact expansion sum, Shewchuk
// 1997) with a symbolic perturbation of the line (Edelsbrunner and Muecke's simulation of
// simplicity): a line through an edge or a vertex crosses exactly one of the triangles there,
// so the count is right for every line, without jitter. Triangles are binned by their y-z
// bounding boxes on a uniform grid.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <memory>
#include <vector>

#include "rigid/mesh.hpp"

namespace fsi::internal {

using Vec3 = Eigen::Vector3d;

class MeshQuery {
 public:
  // `mesh` must be closed and outward (rigid::require_closed); it is held, not copied.
  explicit MeshQuery(std::shared_ptr<const rigid::TriangleMesh> mesh);
  ~MeshQuery();
  MeshQuery(const MeshQuery&) = delete;
  MeshQuery& operator=(const MeshQuery&) = delete;

  struct Nearest {
    Vec3 point = Vec3::Zero();  // nearest surface point, m
    double distance = 0.0;      // to it, m; infinity when none is closer than the bound
  };
  // The nearest surface point, searched only within max_distance (m).
  Nearest nearest(const Vec3& x, double max_distance = HUGE_VAL) const;
  // Winding number > 0 along the line through x parallel to x (a point on the surface may go
  // either way).
  bool inside(const Vec3& x) const;
  double signed_distance(const Vec3& x) const;  // negative inside, m

  struct Crossing {
    double x;  // m
    int sign;  // +1 leaving the solid going +x, -1 entering
    bool operator<(const Crossing& o) const { return x != o.x ? x < o.x : sign < o.sign; }
  };
  // All crossings of the line {(t, y, z)}, sorted by x: the winding number of a point (x, y, z)
  // is minus the sum of the signs of the crossings before it.
  void crossings(double y, double z, std::vector<Crossing>& out) const;

  const Eigen::AlignedBox3d& bounds() const { return bounds_; }
  const rigid::TriangleMesh& mesh() const { return *mesh_; }

 private:
  // Calls f(crossing) for every triangle the line {(t, y, z)} passes through.
  template <class F>
  void for_each_crossing(double y, double z, F&& f) const;

  struct Bvh;
  std::shared_ptr<const rigid::TriangleMesh> mesh_;
  std::unique_ptr<Bvh> bvh_;
  Eigen::AlignedBox3d bounds_;
  // Grid of the y-z plane: cell (iy, iz) lists triangles whose projected bounding box meets it.
  double y0_ = 0.0, z0_ = 0.0, hy_ = 1.0, hz_ = 1.0;
  int ny_ = 1, nz_ = 1;
  std::vector<int> cell_start_;  // ny_ * nz_ + 1 offsets into cell_triangles_
  std::vector<int> cell_triangles_;
};

}  // namespace fsi::internal

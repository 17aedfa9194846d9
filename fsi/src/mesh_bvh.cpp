// The module libsphfsi_mesh_bvh (mesh_bvh.hpp): FCL's bounding-volume tree of a mesh
// (fcl::BVHModel<OBBRSSd>), searched depth first, nearer child first, with an exact
// point-triangle distance at the leaves (Ericson, Real-Time Collision Detection, Sec. 5.1.5).
// fcl::distance against a sphere is not used: in FCL 0.7 its sphere-triangle test leaves the
// distance unset when the point touches a triangle, and its distance loses half the digits near
// the surface. Compiled with -ffp-contract=off, as the mesh queries are.
#include "mesh_bvh.hpp"

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/math/bv/OBBRSS.h>

#include <array>
#include <cmath>
#include <vector>

namespace fsi::internal {
namespace {

using Vec3 = Eigen::Vector3d;
using Tree = fcl::BVHModel<fcl::OBBRSSd>;

// The point of triangle (a, b, c) nearest to p (Ericson, Real-Time Collision Detection 5.1.5).
Vec3 closest_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return a;
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return a + (d1 / (d1 - d3)) * ab;
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0)
    return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  const double denom = 1.0 / (va + vb + vc);
  return a + (vb * denom) * ab + (vc * denom) * ac;
}

void* build(const rigid::TriangleMesh& m) {
  auto tree = std::make_unique<Tree>();
  std::vector<fcl::Triangle> tris;
  tris.reserve(m.triangles.size());
  for (const auto& t : m.triangles) tris.emplace_back(t[0], t[1], t[2]);
  tree->beginModel(static_cast<int>(tris.size()), static_cast<int>(m.vertices.size()));
  tree->addSubModel(m.vertices, tris);
  tree->endModel();
  return tree.release();
}

void destroy(void* tree) { delete static_cast<Tree*>(tree); }

void nearest(const void* tree, const rigid::TriangleMesh& m, const double* xp, double max_distance, double* point,
             double* distance) {
  const Tree& model = *static_cast<const Tree*>(tree);
  const Vec3 x(xp[0], xp[1], xp[2]);
  // Squared distance from x to a node's oriented box: a lower bound for its triangles.
  const auto bound2 = [&](int i) {
    const fcl::OBBd& obb = model.getBV(i).bv.obb;
    const Vec3 q = obb.axis.transpose() * (x - obb.To);
    return (q.cwiseAbs() - obb.extent).cwiseMax(0.0).squaredNorm();
  };
  Vec3 best_point = Vec3::Zero();
  double best_distance = HUGE_VAL;
  double best2 = max_distance < HUGE_VAL ? max_distance * max_distance : HUGE_VAL;
  struct Entry {
    int node;
    double d2;
  };
  // The stack grows by at most one entry per level; a std::vector takes over past 128 levels.
  std::array<Entry, 128> fixed;
  std::vector<Entry> spill;
  int n = 0;
  const auto push = [&](Entry e) {
    if (n < static_cast<int>(fixed.size())) fixed[n] = e;
    else spill.push_back(e);
    ++n;
  };
  const auto pop = [&]() {
    --n;
    if (n < static_cast<int>(fixed.size())) return fixed[n];
    const Entry e = spill.back();
    spill.pop_back();
    return e;
  };
  push({0, bound2(0)});
  while (n > 0) {
    const Entry e = pop();
    if (e.d2 >= best2) continue;
    const auto& node = model.getBV(e.node);
    if (node.isLeaf()) {
      const auto& t = m.triangles[node.primitiveId()];
      const Vec3 p = closest_on_triangle(x, m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]]);
      const double d2 = (x - p).squaredNorm();
      if (d2 < best2) {
        best2 = d2;
        best_point = p;
        best_distance = std::sqrt(d2);
      }
      continue;
    }
    const Entry l{node.leftChild(), bound2(node.leftChild())};
    const Entry r{node.rightChild(), bound2(node.rightChild())};
    // The nearer child on top, searched first.
    if (l.d2 <= r.d2) {
      if (r.d2 < best2) push(r);
      if (l.d2 < best2) push(l);
    } else {
      if (l.d2 < best2) push(l);
      if (r.d2 < best2) push(r);
    }
  }
  for (int k = 0; k < 3; ++k) point[k] = best_point[k];
  *distance = best_distance;
}

constexpr BvhApi kApi{build, destroy, nearest};

}  // namespace
}  // namespace fsi::internal

extern "C" __attribute__((visibility("default"))) const fsi::internal::BvhApi* sphfsi_mesh_bvh_api(
    int abi, std::size_t mesh_bytes) {
  if (abi != fsi::internal::kBvhAbi || mesh_bytes != sizeof(rigid::TriangleMesh)) return nullptr;
  return &fsi::internal::kApi;
}

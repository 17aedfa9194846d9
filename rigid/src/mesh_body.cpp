#include "mesh_body.hpp"

#include <BulletCollision/Gimpact/btGImpactCollisionAlgorithm.h>
#include <BulletCollision/Gimpact/btGImpactShape.h>
#include <LinearMath/btConvexHullComputer.h>
#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace rigid::internal {

namespace {

static_assert(sizeof(Vec3) == 3 * sizeof(double), "Bullet reads the vertices as packed doubles");
static_assert(sizeof(std::array<int, 3>) == 3 * sizeof(int), "Bullet reads the indices as packed ints");

// Bullet's view of a TriangleMesh (no copy), holding the mesh for as long as the shape lives.
// A base class of the shapes below, so that it is built before them and destroyed after them.
struct MeshArrays {
  std::shared_ptr<const TriangleMesh> mesh;
  btTriangleIndexVertexArray arrays;

  explicit MeshArrays(std::shared_ptr<const TriangleMesh> m) : mesh(std::move(m)) {
    btIndexedMesh part;
    part.m_numTriangles = static_cast<int>(mesh->triangles.size());
    part.m_triangleIndexBase = reinterpret_cast<const unsigned char*>(mesh->triangles.data());
    part.m_triangleIndexStride = static_cast<int>(sizeof(std::array<int, 3>));
    part.m_numVertices = static_cast<int>(mesh->vertices.size());
    part.m_vertexBase = reinterpret_cast<const unsigned char*>(mesh->vertices.data());
    part.m_vertexStride = static_cast<int>(sizeof(Vec3));
    part.m_vertexType = PHY_DOUBLE;
    arrays.addIndexedMesh(part, PHY_INTEGER);
  }
};

class StaticMeshShape : private MeshArrays, public btBvhTriangleMeshShape {
 public:
  explicit StaticMeshShape(std::shared_ptr<const TriangleMesh> m)
      : MeshArrays(std::move(m)), btBvhTriangleMeshShape(&arrays, /*useQuantizedAabbCompression=*/true) {}
};

class MovingMeshShape : private MeshArrays, public btGImpactMeshShape {
 public:
  MovingMeshShape(std::shared_ptr<const TriangleMesh> m, double margin)
      : MeshArrays(std::move(m)), btGImpactMeshShape(&arrays) {
    // RigidWorld sets the margin again, to the same value: the bounds built here stay valid.
    setMargin(margin);
    updateBound();
  }
};

}  // namespace

MassProperties mesh_mass_properties(const BodyDesc& d) {
  const char* kind = d.shape == ShapeKind::Mesh ? "Mesh" : "ConvexHull";
  if (!d.mesh) {
    std::ostringstream os;
    os << "body '" << d.name << "' is a " << kind << " but has no mesh (BodyDesc::mesh is null)";
    throw InputError(os.str());
  }
  const MeshMassProperties p =
      rigid::mesh_mass_properties(d.shape == ShapeKind::Mesh ? *d.mesh : convex_hull(*d.mesh));
  // Bullet takes the centre of mass at the body's origin and its axes as principal.
  const Eigen::Matrix3d& I = p.inertia_per_mass;
  const double size = std::sqrt(I.trace());  // ~ the radius of gyration
  const double off = std::max({std::abs(I(0, 1)), std::abs(I(0, 2)), std::abs(I(1, 2))});
  if (p.centre.norm() > 1e-9 * size || off > 1e-9 * I.trace()) {
    std::ostringstream os;
    os.precision(9);
    os << "body '" << d.name << "' " << kind << " mesh '" << d.mesh->source
       << "' is not in its body frame: centre of mass at (" << p.centre.transpose()
       << ") m, largest off-diagonal inertia " << off << " m^2 per kg (expected the origin and "
       << "principal axes: use rigid::to_body_frame)";
    throw InputError(os.str());
  }
  MassProperties m;
  m.volume = p.volume;
  m.inertia_per_mass = I.diagonal();
  return m;
}

double smallest_extent(const TriangleMesh& m) {
  Eigen::AlignedBox3d b;
  for (const Vec3& v : m.vertices) b.extend(v);
  return b.isEmpty() ? 0.0 : b.sizes().minCoeff();
}

std::unique_ptr<btCollisionShape> make_convex_hull_shape(const BodyDesc& d, double margin) {
  const TriangleMesh& m = *d.mesh;
  btConvexHullComputer hc;
  const double shrunk = hc.compute(m.vertices.data()->data(), static_cast<int>(sizeof(Vec3)),
                                   static_cast<int>(m.vertices.size()), margin, 0.0);
  if (!(shrunk >= margin * (1.0 - 1e-9)) || hc.vertices.size() < 4) {
    std::ostringstream os;
    os << "body '" << d.name << "' collision margin " << margin
       << " m is too large for its convex hull (mesh '" << m.source << "'): expected a margin "
       << "well below the hull's inner radius";
    throw InputError(os.str());
  }
  auto shape = std::make_unique<btConvexHullShape>();
  for (int i = 0; i < hc.vertices.size(); ++i) shape->addPoint(hc.vertices[i], false);
  shape->recalcLocalAabb();
  shape->setMargin(margin);
  return shape;
}

std::unique_ptr<btCollisionShape> make_mesh_shape(const BodyDesc& d, double margin,
                                                  btDiscreteDynamicsWorld& world) {
  if (d.motion == Motion::Static) {
    auto shape = std::make_unique<StaticMeshShape>(d.mesh);
    shape->setMargin(margin);
    return shape;
  }
  auto* dispatcher = dynamic_cast<btCollisionDispatcher*>(world.getDispatcher());
  if (!dispatcher) {
    std::ostringstream os;
    os << "body '" << d.name << "': a dynamic or kinematic Mesh needs the world's dispatcher to "
       << "be a btCollisionDispatcher (to register btGImpactCollisionAlgorithm)";
    throw InputError(os.str());
  }
  btGImpactCollisionAlgorithm::registerAlgorithm(dispatcher);  // idempotent
  return std::make_unique<MovingMeshShape>(d.mesh, margin);
}

}  // namespace rigid::internal

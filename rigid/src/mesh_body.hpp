// Internal: what RigidWorld needs for ConvexHull and Mesh bodies.
#pragma once

#include <memory>

#include "rigid/mesh.hpp"

class btCollisionShape;
class btDiscreteDynamicsWorld;

namespace rigid::internal {

// Volume and principal inertia per unit mass of the hull or closed mesh (require_closed), which
// must be given in the body frame (centre of mass at the origin, principal axes).
MassProperties mesh_mass_properties(const BodyDesc& d);

// btConvexHullShape of the hull shrunk by `margin` (m): Bullet collides a convex hull inflated
// by its margin, so the faces of the collision shape are those of the hull itself (edges and
// corners rounded by the margin), as for Bullet's box.
std::unique_ptr<btCollisionShape> make_convex_hull_shape(const BodyDesc& d, double margin);

// A static mesh: btBvhTriangleMeshShape; a dynamic or kinematic one: btGImpactMeshShape, whose
// collision algorithm is registered on the world's dispatcher (for an attached world, on the
// user's: it handles pairs with a GImpact shape only). The shape refers to the mesh's arrays
// and keeps the mesh alive. Triangles collide with the margin (m) around them.
std::unique_ptr<btCollisionShape> make_mesh_shape(const BodyDesc& d, double margin,
                                                  btDiscreteDynamicsWorld& world);

// Smallest side of the mesh's bounding box, m.
double smallest_extent(const TriangleMesh& m);

}  // namespace rigid::internal

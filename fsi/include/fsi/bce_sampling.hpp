// BCE markers sampled on a rigid body's shape, in the body frame (origin at the centre of mass).
#pragma once

#include <vector>

#include "rigid/rigid_world.hpp"

namespace fsi {

using Vec3 = Eigen::Vector3d;

// Signed distance of x (body frame) to the shape's surface: negative inside.
double signed_distance(const rigid::BodyDesc& shape, const Vec3& x);
// The point of the surface nearest to x (body frame).
Vec3 nearest_surface_point(const rigid::BodyDesc& shape, const Vec3& x);

struct MarkerSample {
  std::vector<Vec3> pos;   // marker positions, body frame, m
  std::vector<Vec3> proj;  // their Approach 1 projection points on the surface, body frame, m
};

// Markers on the lattice (i + 1/2) dx centred on the body, filling a shell `layers` spacings
// deep inside the surface (a thin body completely), the outermost layer half a spacing inside:
// every lattice point with -dx/2 - layers dx < signed distance <= -dx/2.
MarkerSample sample_markers(const rigid::BodyDesc& shape, double dx, int layers);

}  // namespace fsi

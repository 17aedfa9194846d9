#include "fsi/bce_sampling.hpp"

#include <algorithm>
#include <cmath>

namespace fsi {

namespace {

// Half sizes of the shape's bounding box in the body frame.
Vec3 half_bounds(const rigid::BodyDesc& s) {
  switch (s.shape) {
    case rigid::ShapeKind::Box: return s.half_extents;
    case rigid::ShapeKind::Sphere: return Vec3::Constant(s.radius);
    case rigid::ShapeKind::Cylinder: return Vec3(s.radius, s.radius, s.half_height);
    case rigid::ShapeKind::Capsule: return Vec3(s.radius, s.radius, s.half_height + s.radius);
  }
  return Vec3::Zero();
}

}  // namespace

double signed_distance(const rigid::BodyDesc& s, const Vec3& x) {
  switch (s.shape) {
    case rigid::ShapeKind::Box: {
      const Vec3 q = x.cwiseAbs() - s.half_extents;
      return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
    }
    case rigid::ShapeKind::Sphere: return x.norm() - s.radius;
    case rigid::ShapeKind::Cylinder: {
      const double dr = std::hypot(x.x(), x.y()) - s.radius;
      const double dz = std::abs(x.z()) - s.half_height;
      return std::hypot(std::max(dr, 0.0), std::max(dz, 0.0)) + std::min(std::max(dr, dz), 0.0);
    }
    case rigid::ShapeKind::Capsule: {
      const double zc = std::clamp(x.z(), -s.half_height, s.half_height);
      return (x - Vec3(0, 0, zc)).norm() - s.radius;
    }
  }
  return 0.0;
}

Vec3 nearest_surface_point(const rigid::BodyDesc& s, const Vec3& x) {
  switch (s.shape) {
    case rigid::ShapeKind::Box: {
      const Vec3& a = s.half_extents;
      if ((x.cwiseAbs() - a).maxCoeff() > 0.0) return x.cwiseMax(-a).cwiseMin(a);
      int k = 0;  // inside: move to the nearest face
      for (int j = 1; j < 3; ++j)
        if (a[j] - std::abs(x[j]) < a[k] - std::abs(x[k])) k = j;
      Vec3 p = x;
      p[k] = x[k] >= 0.0 ? a[k] : -a[k];
      return p;
    }
    case rigid::ShapeKind::Sphere: {
      const double r = x.norm();
      return r > 0.0 ? Vec3(s.radius / r * x) : Vec3(0, 0, s.radius);
    }
    case rigid::ShapeKind::Cylinder: {
      const double rho = std::hypot(x.x(), x.y());
      const Vec3 radial = rho > 0.0 ? Vec3(x.x() / rho, x.y() / rho, 0.0) : Vec3(1, 0, 0);
      const double cap_z = x.z() >= 0.0 ? s.half_height : -s.half_height;
      if (rho <= s.radius && std::abs(x.z()) <= s.half_height) {  // inside: nearest of side, cap
        if (s.half_height - std::abs(x.z()) < s.radius - rho) return Vec3(x.x(), x.y(), cap_z);
        return Vec3(s.radius * radial.x(), s.radius * radial.y(), x.z());
      }
      // Outside: clamp in cylindrical coordinates.
      const double r = std::min(rho, s.radius);
      return Vec3(r * radial.x(), r * radial.y(), std::clamp(x.z(), -s.half_height, s.half_height));
    }
    case rigid::ShapeKind::Capsule: {
      const Vec3 c(0, 0, std::clamp(x.z(), -s.half_height, s.half_height));
      const Vec3 d = x - c;
      const double r = d.norm();
      return c + (r > 0.0 ? Vec3(s.radius / r * d) : Vec3(s.radius, 0, 0));
    }
  }
  return x;
}

MarkerSample sample_markers(const rigid::BodyDesc& s, double dx, int layers) {
  (void)rigid::mass_properties(s);  // validates the shape's sizes
  const Vec3 hb = half_bounds(s);
  MarkerSample out;
  long n[3];
  for (int k = 0; k < 3; ++k) n[k] = std::max(1L, std::lround(2.0 * hb[k] / dx)) + 2;
  const double tol = 1e-9 * dx;
  for (long k = 0; k < n[2]; ++k)
    for (long j = 0; j < n[1]; ++j)
      for (long i = 0; i < n[0]; ++i) {
        const Vec3 x = dx * (Vec3(i + 0.5, j + 0.5, k + 0.5) - 0.5 * Vec3(n[0], n[1], n[2]));
        const double sd = signed_distance(s, x);
        if (sd > -0.5 * dx + tol || sd <= -0.5 * dx - layers * dx + tol) continue;
        out.pos.push_back(x);
        out.proj.push_back(nearest_surface_point(s, x));
      }
  return out;
}

}  // namespace fsi

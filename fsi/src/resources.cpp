// What a scene will create, counted before anything is allocated: a scene that cannot fit in
// memory (a spacing with a zero too many) is refused with its counts instead of thrashing the
// machine or dying in std::bad_alloc halfway through filling it.
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <sstream>

#include "fsi/scene.hpp"

namespace fsi {

namespace {

constexpr double kPi = 3.14159265358979323846;

// Lattice points lo + (i + 1/2) dx in [lo, hi] along one axis.
double points_along(double lo, double hi, double dx) { return hi > lo ? std::floor((hi - lo) / dx + 0.5) : 0.0; }

double points_in(const Vec3& lo, const Vec3& hi, double dx) {
  return points_along(lo.x(), hi.x(), dx) * points_along(lo.y(), hi.y(), dx) * points_along(lo.z(), hi.z(), dx);
}

// Markers of a solid: at most its volume's lattice points, at most `layers` under its surface.
double shell(double volume, double area, double dx, int layers) {
  return std::min(volume / (dx * dx * dx), area * layers / (dx * dx)) + area / (dx * dx);
}

std::string bytes_text(double b) {
  char buf[32];
  if (b >= 1e12) std::snprintf(buf, sizeof buf, "%.1f TB", b / 1e12);
  else if (b >= 1e9) std::snprintf(buf, sizeof buf, "%.1f GB", b / 1e9);
  else std::snprintf(buf, sizeof buf, "%.0f MB", b / 1e6);
  return buf;
}

}  // namespace

double physical_memory_bytes() {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  return pages > 0 && page > 0 ? static_cast<double>(pages) * static_cast<double>(page) : 0.0;
}

ResourceEstimate estimate_resources(const Scene& s) {
  ResourceEstimate r;
  const double dx = s.solver.dx;
  if (!(dx > 0.0) || !std::isfinite(dx)) return r;  // the reader refuses it with its own message
  const double support = 2.0 * s.solver.h_over_dx;   // kernel support in spacings (all kernels: 2 h)
  const int default_layers = static_cast<int>(std::ceil(support - 1e-9));
  const sph::Domain& dom = s.solver.domain;
  for (const FluidBlockDef& b : s.fluid_blocks)
    if (!b.mesh) r.fluid += points_in(b.lo, b.hi, dx);  // a mesh block is not counted (its file is not read)
  for (const WallDef& w : s.walls) {
    const int L = w.layers > 0 ? w.layers : default_layers;
    const double t = L * dx;
    switch (w.type) {
      case WallType::Tank: {
        Vec3 lo = w.lo, hi = w.hi;
        for (int a = 0; a < 3; ++a)
          if (!dom.periodic[a]) {
            lo[a] -= t;
            hi[a] += a == 2 && !w.closed_top ? 0.0 : t;
          }
        r.markers += points_in(lo, hi, dx) - points_in(w.lo, w.hi, dx);
        break;
      }
      case WallType::Plane: {
        Vec3 lo = w.lo, hi = w.hi;
        lo[w.axis] = 0.0;
        hi[w.axis] = t;
        r.markers += points_in(lo, hi, dx);
        break;
      }
      case WallType::SolidBox: r.markers += points_in(w.lo, w.hi, dx); break;
    }
  }
  for (const BodySpec& b : s.bodies) {
    const BodyDef& d = b.desc;
    if (!d.coupled) continue;
    const int L = d.layers > 0 ? d.layers : default_layers;
    const Vec3 e = d.half_extents;
    const double R = d.radius, H = d.half_height;
    switch (d.shape) {
      case rigid::ShapeKind::Box:
        r.markers += shell(8 * e.prod(), 8 * (e.x() * e.y() + e.y() * e.z() + e.z() * e.x()), dx, L);
        break;
      case rigid::ShapeKind::Sphere: r.markers += shell(4.0 / 3.0 * kPi * R * R * R, 4 * kPi * R * R, dx, L); break;
      case rigid::ShapeKind::Cylinder:
        r.markers += shell(2 * kPi * R * R * H, 2 * kPi * R * (R + 2 * H), dx, L);
        break;
      case rigid::ShapeKind::Capsule:
        r.markers += shell(kPi * R * R * (2 * H + 4.0 / 3.0 * R), 2 * kPi * R * (2 * H + 2 * R), dx, L);
        break;
      case rigid::ShapeKind::ConvexHull:
      case rigid::ShapeKind::Mesh: break;  // not counted: the mesh is read when the body is built
    }
  }
  // Per particle, fluid or marker, from the peaks measured (docs/PERFORMANCE.md, issue #11's
  // fourth part: 412 bytes at h = 1.3 dx, 476 at 1.73 dx, 357 at a million particles; 331, 395
  // and 295 since the fifth part, without moving groups, whose markers carry 48 bytes more):
  // about 350 bytes of arrays, scratch and cell data, and 2.5 bytes per neighbour within the support
  // (the entries of a 16-bit list with its skin and headroom; a packed list, the usual form,
  // takes about half that), so the estimate stays above the peak when the list is not packed.
  const double neighbours = 4.0 / 3.0 * kPi * support * support * support;
  r.bytes = (r.fluid + r.markers) * (350.0 + 2.5 * neighbours);
  return r;
}

void check_resources(const Scene& s, double max_bytes) {
  const ResourceEstimate r = estimate_resources(s);
  const double n = r.fluid + r.markers;
  std::ostringstream counts;
  counts.precision(3);
  counts << "solver.spacing " << s.solver.dx << " gives " << r.fluid << " fluid particles and " << r.markers
         << " markers";
  // The neighbour lists and the cell sort index particles with 32 bits.
  if (n > static_cast<double>(UINT32_MAX))
    throw InputError(counts.str() + ": the particles and markers must be at most 4294967295 (32-bit indices)");
  const double limit = max_bytes > 0.0 ? max_bytes : physical_memory_bytes();
  if (limit > 0.0 && r.bytes > limit)
    throw InputError(counts.str() + " (about " + bytes_text(r.bytes) + "); " +
                     (max_bytes > 0.0 ? "--max-memory is " : "this machine has ") + bytes_text(limit));
}

}  // namespace fsi

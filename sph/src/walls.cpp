#include "sph/walls.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace sph {

using internal::concat;
using internal::fmt;

namespace {

int group_for(FluidSystem& sys, const WallOptions& opt) {
  if (opt.layers < 0)
    throw InputError(concat("wall '", opt.name, "' layers must be >= 0, got ", opt.layers));
  GroupDef g;
  g.name = opt.name;
  g.approach = opt.approach;
  g.track_force = opt.track_force;
  g.initial.v_WG = opt.velocity;
  g.moves = opt.velocity.squaredNorm() > 0.0 ? GroupMotion::Prescribed : GroupMotion::Fixed;
  return sys.add_group(g);
}

// The whole spacings the walls sample between lo and hi (at least one): marker_extent's too.
long spacings(Real lo, Real hi, Real dx) { return std::max(1L, std::lround((hi - lo) / dx)); }

long cells(Real lo, Real hi, Real dx, const char* what) {
  if (!(hi > lo)) throw InputError(concat(what, " must have hi > lo, got lo ", lo, ", hi ", hi));
  return spacings(lo, hi, dx);
}

}  // namespace

Real marker_extent(Real lo, Real hi, Real dx) { return lo + dx * static_cast<Real>(spacings(lo, hi, dx)); }

int layers_for_support(const FluidSystem& sys) {
  return static_cast<int>(std::ceil(sys.kernel().support() / sys.dx() - 1e-9));
}

int marker_layers(const FluidSystem& sys, int layers) { return layers > 0 ? layers : layers_for_support(sys); }

int add_plane_wall(FluidSystem& sys, int axis, int side, Real offset, const Vec3& lo,
                   const Vec3& hi, const WallOptions& opt) {
  if (axis < 0 || axis > 2)
    throw InputError(concat("wall '", opt.name, "' axis must be 0, 1 or 2, got ", axis));
  if (side != 1 && side != -1)
    throw InputError(concat("wall '", opt.name, "' side must be +1 or -1, got ", side));
  const int g = group_for(sys, opt);
  const int layers = marker_layers(sys, opt.layers);
  const Real dx = sys.dx();
  const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
  const long n1 = cells(lo[a1], hi[a1], dx, "plane wall extent");
  const long n2 = cells(lo[a2], hi[a2], dx, "plane wall extent");
  for (int l = 0; l < layers; ++l)
    for (long j = 0; j < n2; ++j)
      for (long i = 0; i < n1; ++i) {
        Vec3 x;
        x[axis] = offset - side * (l + 0.5) * dx;
        x[a1] = lo[a1] + (i + 0.5) * dx;
        x[a2] = lo[a2] + (j + 0.5) * dx;
        Vec3 proj = x;
        proj[axis] = offset;
        sys.add_marker(g, x, proj);
      }
  // The slab behind the plane, its face at the plane.
  SolidBox slab{.lo = lo, .hi = lo, .thickness = layers * dx, .group = g};
  slab.hi[a1] += dx * static_cast<Real>(n1);
  slab.hi[a2] += dx * static_cast<Real>(n2);
  slab.lo[axis] = side > 0 ? offset - layers * dx : offset;
  slab.hi[axis] = side > 0 ? offset : offset + layers * dx;
  slab.faces[2 * axis + (side > 0 ? 1 : 0)] = true;
  sys.add_solid(slab);
  return g;
}

int add_tank(FluidSystem& sys, const Vec3& lo, const Vec3& hi, bool closed_top,
             const WallOptions& opt) {
  const int g = group_for(sys, opt);
  const long L = marker_layers(sys, opt.layers);
  const Real dx = sys.dx();
  const long n[3] = {cells(lo.x(), hi.x(), dx, "tank x"), cells(lo.y(), hi.y(), dx, "tank y"),
                     cells(lo.z(), hi.z(), dx, "tank z")};
  // Along a periodic axis the tank has no walls: it is a slab of the periodic length.
  const auto& periodic = sys.settings().domain.periodic;
  long first[3], last[3];
  for (int a = 0; a < 3; ++a) {
    first[a] = periodic[a] ? 0 : -L;
    last[a] = periodic[a] ? n[a] : n[a] + L;
  }
  if (!closed_top && !periodic[2]) last[2] = n[2];
  const Vec3 top = lo + dx * Vec3(n[0], n[1], n[2]);
  for (long k = first[2]; k < last[2]; ++k)
    for (long j = first[1]; j < last[1]; ++j)
      for (long i = first[0]; i < last[0]; ++i) {
        const bool inside = i >= 0 && i < n[0] && j >= 0 && j < n[1] && k >= 0 && k < n[2];
        if (inside) continue;
        const Vec3 x = lo + dx * Vec3(i + 0.5, j + 0.5, k + 0.5);
        const Vec3 proj = x.cwiseMax(lo).cwiseMin(top);  // nearest point of the fluid region
        sys.add_marker(g, x, proj);
      }
  // The shell around the fluid region: walls on the faces of the axes that are not periodic,
  // but an open top.
  const std::array<bool, 6> faces{!periodic[0], !periodic[0], !periodic[1], !periodic[1], !periodic[2],
                                  closed_top && !periodic[2]};
  sys.add_solid({.lo = lo, .hi = top, .fluid_inside = true, .faces = faces, .thickness = L * dx, .group = g});
  return g;
}

int add_solid_box(FluidSystem& sys, const Vec3& lo, const Vec3& hi, const WallOptions& opt) {
  const int g = group_for(sys, opt);
  const long L = marker_layers(sys, opt.layers);
  const Real dx = sys.dx();
  const long n[3] = {cells(lo.x(), hi.x(), dx, "solid box x"), cells(lo.y(), hi.y(), dx, "solid box y"),
                     cells(lo.z(), hi.z(), dx, "solid box z")};
  const Vec3 top = lo + dx * Vec3(n[0], n[1], n[2]);
  for (long k = 0; k < n[2]; ++k)
    for (long j = 0; j < n[1]; ++j)
      for (long i = 0; i < n[0]; ++i) {
        const long idx[3] = {i, j, k};
        long depth = L;
        for (int a = 0; a < 3; ++a) depth = std::min({depth, idx[a], n[a] - 1 - idx[a]});
        if (depth >= L) continue;
        const Vec3 x = lo + dx * Vec3(i + 0.5, j + 0.5, k + 0.5);
        // Nearest surface point: move to the closest face.
        Real dist = std::numeric_limits<Real>::infinity();
        Vec3 proj = x;
        for (int a = 0; a < 3; ++a) {
          if (x[a] - lo[a] < dist) { dist = x[a] - lo[a]; proj = x; proj[a] = lo[a]; }
          if (top[a] - x[a] < dist) { dist = top[a] - x[a]; proj = x; proj[a] = top[a]; }
        }
        sys.add_marker(g, x, proj);
      }
  // The box, its markers L deep from every face.
  sys.add_solid({.lo = lo, .hi = top, .faces = {true, true, true, true, true, true}, .thickness = L * dx, .group = g});
  return g;
}

}  // namespace sph

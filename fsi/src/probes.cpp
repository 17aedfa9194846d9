#include "probes.hpp"

#include <cmath>
#include <limits>

namespace fsi {

namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();

bool inside(const Vec3& x, const ProbeDef& p) {
  return (x.array() >= p.lo.array()).all() && (x.array() <= p.hi.array()).all();
}

std::vector<ProbeReading> point(const sph::FluidSystem& fluid, const ProbeDef& probe) {
  const auto& ps = fluid.particles();
  const auto& grid = fluid.grid();
  const sph::Kernel& W = fluid.kernel();
  const double support = W.support();
  double wsum = 0.0, p = 0.0;
  Vec3 v = Vec3::Zero();
  // Every fluid particle: a handful of probes per frame cost far less than a step.
  for (std::size_t j = 0; j < ps.size(); ++j) {
    if (ps.kind[j] != sph::Kind::Fluid) continue;
    const double r = grid.separation(probe.position, ps.pos[j]).norm();
    if (r >= support) continue;
    const double w = ps.mass[j] / ps.rho[j] * W.W(r);
    wsum += w;
    p += w * ps.p[j];
    v += w * ps.vel[j];
  }
  if (!(wsum > 0.0)) return {{"pressure", kNaN}, {"vx", kNaN}, {"vy", kNaN}, {"vz", kNaN}};
  p /= wsum;
  v /= wsum;
  return {{"pressure", p}, {"vx", v.x()}, {"vy", v.y()}, {"vz", v.z()}};
}

std::vector<ProbeReading> elevation(const sph::FluidSystem& fluid, const ProbeDef& probe) {
  const auto& ps = fluid.particles();
  const auto& grid = fluid.grid();
  const sph::Kernel& W = fluid.kernel();
  const double support = W.support();
  // The particles within one support of the line: (horizontal distance^2, z, volume).
  struct Near {
    double r2, z, vol;
  };
  std::vector<Near> near;
  double zmin = std::numeric_limits<double>::infinity(), zmax = -zmin;
  for (std::size_t j = 0; j < ps.size(); ++j) {
    if (ps.kind[j] != sph::Kind::Fluid || !inside(ps.pos[j], probe)) continue;
    Vec3 at = probe.position;
    at.z() = ps.pos[j].z();
    const Vec3 d = grid.separation(at, ps.pos[j]);
    const double r2 = d.x() * d.x() + d.y() * d.y();
    if (r2 >= support * support) continue;
    near.push_back({r2, ps.pos[j].z(), ps.mass[j] / ps.rho[j]});
    zmin = std::min(zmin, ps.pos[j].z());
    zmax = std::max(zmax, ps.pos[j].z());
  }
  if (near.empty()) return {{"elevation", kNaN}};
  const auto colour = [&](double z) {
    double c = 0.0;
    for (const Near& n : near) {
      const double dz = z - n.z;
      const double r2 = n.r2 + dz * dz;
      if (r2 < support * support) c += n.vol * W.W(std::sqrt(r2));
    }
    return c;
  };
  // Down from above the highest particle in steps of a tenth of a spacing, then bisect.
  const double step = 0.1 * fluid.dx();
  double hi = zmax + support;
  for (double z = hi; z >= zmin - support; z -= step) {
    if (colour(z) >= 0.5) {
      double lo = z;
      for (int it = 0; it < 40; ++it) {
        const double mid = 0.5 * (lo + hi);
        (colour(mid) >= 0.5 ? lo : hi) = mid;
      }
      return {{"elevation", 0.5 * (lo + hi)}};
    }
    hi = z;
  }
  return {{"elevation", kNaN}};
}

std::vector<ProbeReading> front(const sph::FluidSystem& fluid, const ProbeDef& probe) {
  const auto& ps = fluid.particles();
  double best = -std::numeric_limits<double>::infinity();
  for (std::size_t j = 0; j < ps.size(); ++j) {
    if (ps.kind[j] != sph::Kind::Fluid || !inside(ps.pos[j], probe)) continue;
    best = std::max(best, probe.side * ps.pos[j][probe.axis]);
  }
  return {{"front", std::isfinite(best) ? probe.side * best : kNaN}};
}

}  // namespace

std::vector<ProbeReading> read_probe(const sph::FluidSystem& fluid, const ProbeDef& probe) {
  switch (probe.type) {
    case ProbeType::Point: return point(fluid, probe);
    case ProbeType::Elevation: return elevation(fluid, probe);
    case ProbeType::Front: return front(fluid, probe);
  }
  return {};
}

}  // namespace fsi

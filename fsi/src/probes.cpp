#include "probes.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace fsi {

namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();

bool inside(const Vec3& x, const ProbeDef& p) {
  return (x.array() >= p.lo.array()).all() && (x.array() <= p.hi.array()).all();
}

// The records a probe sums over, from the particles this process owns, gathered from every
// process (a domain decomposition) and sorted by particle id: the sums then run in the same
// order on any number of processes and in any particle order.
template <class T>
void gather_by_id(const sph::FluidSystem& fluid, std::vector<T>& recs) {
  if (sph::Partition* part = fluid.partition()) {
    std::vector<std::byte> bytes(recs.size() * sizeof(T));
    if (!bytes.empty()) std::memcpy(bytes.data(), recs.data(), bytes.size());
    part->gather_all(bytes);
    recs.resize(bytes.size() / sizeof(T));
    if (!recs.empty()) std::memcpy(recs.data(), bytes.data(), recs.size() * sizeof(T));
  }
  std::sort(recs.begin(), recs.end(), [](const T& a, const T& b) { return a.id < b.id; });
}

std::vector<ProbeReading> point(const sph::FluidSystem& fluid, const ProbeDef& probe) {
  const auto& ps = fluid.particles();
  const auto& grid = fluid.grid();
  const sph::Kernel& W = fluid.kernel();
  const double support = W.support();
  struct Rec {
    std::int64_t id;
    double w, p, v[3];
  };
  std::vector<Rec> recs;
  // Every fluid particle: a handful of probes per frame cost far less than a step.
  for (std::size_t j = 0; j < ps.size(); ++j) {
    if (ps.kind[j] != sph::Kind::Fluid || !fluid.owned(j)) continue;
    const double r = grid.separation(probe.position, ps.pos[j]).norm();
    if (r >= support) continue;
    recs.push_back({ps.id[j], ps.mass[j] / ps.rho[j] * W.W(r), ps.p[j], {ps.vel[j].x(), ps.vel[j].y(), ps.vel[j].z()}});
  }
  gather_by_id(fluid, recs);
  double wsum = 0.0, p = 0.0;
  Vec3 v = Vec3::Zero();
  for (const Rec& r : recs) {
    wsum += r.w;
    p += r.w * r.p;
    v += r.w * Vec3(r.v[0], r.v[1], r.v[2]);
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
    std::int64_t id;
    double r2, z, vol;
  };
  std::vector<Near> near;
  for (std::size_t j = 0; j < ps.size(); ++j) {
    if (ps.kind[j] != sph::Kind::Fluid || !fluid.owned(j) || !inside(ps.pos[j], probe)) continue;
    Vec3 at = probe.position;
    at.z() = ps.pos[j].z();
    const Vec3 d = grid.separation(at, ps.pos[j]);
    const double r2 = d.x() * d.x() + d.y() * d.y();
    if (r2 >= support * support) continue;
    near.push_back({ps.id[j], r2, ps.pos[j].z(), ps.mass[j] / ps.rho[j]});
  }
  gather_by_id(fluid, near);
  double zmin = std::numeric_limits<double>::infinity(), zmax = -zmin;
  for (const Near& n : near) {
    zmin = std::min(zmin, n.z);
    zmax = std::max(zmax, n.z);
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
    if (ps.kind[j] != sph::Kind::Fluid || !fluid.owned(j) || !inside(ps.pos[j], probe)) continue;
    best = std::max(best, probe.side * ps.pos[j][probe.axis]);
  }
  if (sph::Partition* part = fluid.partition()) best = part->max(best);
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

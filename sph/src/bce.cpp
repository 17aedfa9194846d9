// BCE marker state: velocity and pressure of wall and body markers from the fluid around them.
#include <cmath>

#include "sph/fluid_system.hpp"

namespace sph {

namespace {

// The kernel-weighted sums over a marker's fluid of Eqs. (9)-(11) (see compute_bce), over its
// list [b, e) (not empty), in blocks of kLanes lanes with partial sums per lane added in lane
// order at the end: vectorised, and in an order fixed by the list alone (thread-count
// independent). Lanes past the end repeat the first entry with weight 0.
struct AdamiSums {
  Real sw, spw;
  Vec3 srw, svw, sr;
};

using internal::kLanes;
using internal::separation_1d;

// kWrap: some axis is periodic (the minimum image; without, the plain difference, the same bits).
template <KernelType KT, bool kWrap, class E, class D>
AdamiSums adami_sums(const Vec3& x, std::uint32_t i, std::uint64_t b, std::uint64_t e, const E* nbr, D decode,
                     const Real* pos, const Real* vel, const Real* rho, const Real* p,
                     bool tension, const Kernel& K, const NeighborGrid& grid) {
  const Real inv_h = 1.0 / K.h(), norm = K.norm();
  const Real Lx = grid.period()[0], Ly = grid.period()[1], Lz = grid.period()[2];
  const Real Hx = grid.half_period()[0], Hy = grid.half_period()[1], Hz = grid.half_period()[2];
  const Real xi = x.x(), yi = x.y(), zi = x.z();
  Real sw[kLanes] = {}, spw[kLanes] = {}, srx[kLanes] = {}, sry[kLanes] = {}, srz[kLanes] = {};
  Real svx[kLanes] = {}, svy[kLanes] = {}, svz[kLanes] = {}, sx[kLanes] = {}, sy[kLanes] = {},
       sz[kLanes] = {};
  const std::uint32_t first = decode(i, nbr[b]);
  for (std::uint64_t k0 = b; k0 < e; k0 += kLanes) {
    const std::uint64_t m = e - k0;
#pragma omp simd
    for (int l = 0; l < kLanes; ++l) {
      const bool valid = static_cast<std::uint64_t>(l) < m;
      const E el = nbr[k0 + l];  // the list is padded: always readable
      const std::uint32_t j = valid ? decode(i, el) : first;
      const Real rx = separation_1d<kWrap>(xi - pos[3 * j], Lx, Hx);
      const Real ry = separation_1d<kWrap>(yi - pos[3 * j + 1], Ly, Hy);
      const Real rz = separation_1d<kWrap>(zi - pos[3 * j + 2], Lz, Hz);
      const Real w = Kernel::W_at<KT>(std::sqrt(rx * rx + ry * ry + rz * rz) * inv_h, norm);
      const Real W = valid ? w : 0.0;
      const Real pj = p[j];
      sw[l] += W;
      spw[l] += (tension ? pj : std::max(pj, 0.0)) * W;
      const Real rw = rho[j] * W;
      srx[l] += rw * rx;
      sry[l] += rw * ry;
      srz[l] += rw * rz;
      svx[l] += W * vel[3 * j];
      svy[l] += W * vel[3 * j + 1];
      svz[l] += W * vel[3 * j + 2];
      sx[l] += W * rx;
      sy[l] += W * ry;
      sz[l] += W * rz;
    }
  }
  AdamiSums s{0.0, 0.0, Vec3::Zero(), Vec3::Zero(), Vec3::Zero()};
  for (int l = 0; l < kLanes; ++l) {
    s.sw += sw[l];
    s.spw += spw[l];
    s.srw += Vec3(srx[l], sry[l], srz[l]);
    s.svw += Vec3(svx[l], svy[l], svz[l]);
    s.sr += Vec3(sx[l], sy[l], sz[l]);
  }
  return s;
}

}  // namespace

void FluidSystem::compute_bce() {
  const std::int64_t n = static_cast<std::int64_t>(ps_.size());
  const Vec3 g = body_force_at(time_);
  const Kernel& K = kernel_;
  const NeighborGrid& grid = *grid_;
  // A marker whose kernel sum is below this sees no fluid and takes the reference state.
  const Real w_min = 1e-9 * K.W(0.0);
  const bool linear = settings_.no_slip == NoSlip::Linear;
  const Real beta_max = settings_.no_slip_beta_max;
  // The markers see the fluid's pressure as max(p, 0) (SolverSettings::wall_tension false), as
  // the fluid-marker pair terms do: the rarefaction of a collapsing column leaves the fluid at
  // its back wall in tension (-600 Pa); extrapolated to the markers (-150 Pa) and in the pair
  // term, it drew that fluid into the wall. The hydrostatic term of Eq. (11) is kept, so a
  // marker above a free surface still continues the fluid's pressure line.
  const bool tension = settings_.wall_tension;
  // Marker contacts (build_contact_list): the last evaluation's marker pressures and wetness,
  // read while this one overwrites them.
  // On whenever marker contacts can occur (a scene setting, the same on every process of a
  // decomposition): then every marker's wetness is written each evaluation, so none is read
  // from an evaluation in which it was not computed.
  const bool contacts = marker_contacts_on();
  if (contacts) {
    p_prev_.resize(ps_.size());
    wet_.resize(ps_.size(), 0.0);
    wet_prev_.resize(ps_.size(), 0.0);
#pragma omp parallel for schedule(static) num_threads(threads_)
    for (std::int64_t i = 0; i < n; ++i) p_prev_[i] = ps_.p[i];
    std::swap(wet_, wet_prev_);
  }

  const Real* pos = ps_.pos.data()->data();
  const bool periodic = grid.period().squaredNorm() > 0.0;
  const Real* vel = ps_.vvis.data()->data();  // the fluid's (predicted) velocity; only fluid is read
  const Real* rho = ps_.rho.data();
  const Real* pf = ps_.p.data();
#pragma omp parallel for schedule(dynamic, 256) num_threads(threads_)
  for (std::int64_t i = 0; i < n; ++i) {
    if (ps_.kind[i] == Kind::Fluid || !owned(i)) continue;  // a ghost's owner sends its state
    const BoundaryGroup& grp = groups_[ps_.group[i]];
    const std::int32_t row = ps_.row[i];  // the marker's row in the marker fields
    const bool spin = grp.state.w_WG.squaredNorm() > 0.0;  // a rotating wall (or body)
    const Vec3 xi = ps_.pos[i];
    const std::uint64_t b = list_.start[i], e = list_.end(i);
    Real p = 0.0;
    Vec3 vvis = ps_.vel[i];
    Real sw_fluid = e == b ? 0.0 : -1.0;  // the fluid's kernel sum at the marker; -1: not yet summed

    if (e == b) {
      // No fluid particle within the list radius: the marker is in no fluid pair (its list is
      // the transpose of the fluid's); the reference state, without the projection search (the
      // deep markers of a body, most of a thick one), unless a marker contact below sets it.
    } else if (grp.approach() == BceApproach::Adami) {
      // TR-2015-09 Eqs. (9)-(11) (Adami et al. 2012 Eqs. (22), (23), (27)), with
      // r_ab = x_marker - x_fluid and the wall acceleration a_w.
      const std::uint32_t ii = static_cast<std::uint32_t>(i);
      const AdamiSums s = with_entries(list_, [&](const auto* entries, auto decode) {
        return K.type() == KernelType::CubicSpline
                   ? (periodic ? adami_sums<KernelType::CubicSpline, true>(xi, ii, b, e, entries, decode, pos, vel, rho, pf, tension, K, grid)
                               : adami_sums<KernelType::CubicSpline, false>(xi, ii, b, e, entries, decode, pos, vel, rho, pf, tension, K, grid))
                   : (periodic ? adami_sums<KernelType::WendlandC2, true>(xi, ii, b, e, entries, decode, pos, vel, rho, pf, tension, K, grid)
                               : adami_sums<KernelType::WendlandC2, false>(xi, ii, b, e, entries, decode, pos, vel, rho, pf, tension, K, grid));
      });
      const Real sw = s.sw, spw = s.spw;
      const Vec3 &srw = s.srw, &svw = s.svw, &sr = s.sr;
      sw_fluid = sw;
      if (sw > w_min) {
        p = (spw + (g - ps_.wall_acc(row)).dot(srw)) / sw;
        // The fluid's mean velocity relative to the wall, reflected through the surface
        // (Eq. (9): 2 v_wall - v_tilde, beta = 1) or continued along the normal (beta = d_m/d_f).
        Real beta = 1.0;
        if (linear && std::isfinite(ps_.proj[row].x())) {
          const Vec3 m = grid.separation(ps_.proj[row], xi);  // marker -> its surface point
          const Real dm = m.norm();
          // The kernel-weighted mean fluid position is xi - sr / sw; its distance outside the
          // surface along the outward normal m / dm:
          const Real df = dm > 0.0 ? -(sr / sw).dot(m) / dm - dm : 0.0;
          beta = dm > 0.0 ? (df * beta_max > dm ? dm / df : beta_max) : 0.0;
        }
        // (Eq. (9) as written when beta = 1, so that the default's results stay bit for bit.)
        vvis = linear ? Vec3(ps_.vel[i] - beta * (svw / sw - ps_.vel[i])) : Vec3(2.0 * ps_.vel[i] - svw / sw);
        // Eq. (9) mirrors the fluid velocity about the wall's velocity at the marker, which is
        // right for a wall in translation. A rotating wall's velocity varies across the
        // kernel (v_w + w x (x - x_marker)), so the mirror is taken in the wall's own frame: the
        // fluid velocities relative to the wall's rigid motion at each fluid particle,
        // v_f - v_w + w x r_wf, are averaged and reflected, and the rigid motion added back at
        // the marker: vvis = 2 v_w - v_tilde - w x (sum W r_wf / sum W). Without this the
        // markers of a cylinder rotating at w carry about w |r_wf| too little, and the fluid
        // slips along it (circular Couette flow, tests/test_circular_couette.cpp).
        if (spin) vvis -= beta * grp.state.w_WG.cross(sr / sw);
      }
    } else {
      // Approach 1: the wall velocity; the pressure projected from the fluid along the wall
      // normal, i.e. the Shepard-interpolated fluid pressure at the marker's point on the wall
      // surface (Lee et al. 2008, TR-2015-09 Fig. 2). Without a projection point, or with no
      // fluid around it, the pressure of the closest fluid particle.
      bool have = false;
      const Vec3 xp = ps_.proj[row];
      if (std::isfinite(xp.x())) {
        // The fluid around the projection point, from the list built with the neighbour list
        // (build_projection_list): it holds every fluid particle within the support, as the
        // neighbour list does, until the next build.
        // Each fluid particle's pressure is carried to the projection point with the
        // hydrostatic term of Eq. (11), p_j + rho_j (g - a_w) . (x_p - x_j): the fluid around a
        // point on a surface lies on one side of it, so the plain Shepard mean is the pressure
        // at the fluid's mean position, not at the surface. Under a face pressed on the floor
        // (a box resting on it) the fluid around the wetted rim stands about a spacing above
        // the floor, and the plain mean, carried under the face by the marker contacts, took
        // 4.9% off the pressure there, 21.7% off the box's rho g V (docs/VALIDATION.md).
        Real sw = 0.0, spw = 0.0;
        Vec3 srw = Vec3::Zero();
        const std::int32_t slot = proj_slot_[i];
        for (std::uint64_t k = proj_list_.start[slot]; k < proj_list_.end(slot); ++k) {
          const std::uint32_t j = proj_list_.index[k];
          const Vec3 r = grid.separation(xp, ps_.pos[j]);
          const Real W = K.W(r.norm());
          sw += W;
          spw += (tension ? ps_.p[j] : std::max(ps_.p[j], 0.0)) * W;
          srw += (ps_.rho[j] * W) * r;
        }
        if (sw > w_min) {
          p = (spw + (g - ps_.wall_acc(row)).dot(srw)) / sw;
          have = true;
        }
      }
      if (!have) {
        Real best = std::numeric_limits<Real>::infinity();
        for (std::uint64_t k = b; k < e; ++k) {
          const std::uint32_t j = list_.at(i, k);
          const Real r2 = grid.separation(xi, ps_.pos[j]).squaredNorm();
          if (r2 < best) {
            best = r2;
            p = tension ? ps_.p[j] : std::max(ps_.p[j], 0.0);
          }
        }
      }
    }
    if (contacts && contact_.counts[i] == 0) {
      // No marker of another group near: wet where the fluid reaches the marker.
      if (sw_fluid < 0.0) {
        sw_fluid = 0.0;
        for (std::uint64_t k = b; k < e; ++k)
          sw_fluid += K.W(grid.separation(xi, ps_.pos[list_.at(i, k)]).norm());
      }
      wet_[i] = sw_fluid > w_min ? 1.0 : 0.0;
    } else if (contacts) {
      // A marker with no fluid in its support (under a body resting on a wall, or on the
      // body's face against it) takes the pressure across the contact: the Shepard mean over
      // the other groups' markers of p_b + rho0 (g - a_w) . (x_a - x_b), Eq. (11)'s hydrostatic
      // term, weighted by the neighbours' wetness (1 for wetted markers). It carries the
      // fluid's pressure in from the contact's wetted rim, one support per step, and reads
      // only the last evaluation's values (thread-count independent). Tension is not carried.
      if (sw_fluid < 0.0) {  // Approach 1 sums at the projection point, not at the marker
        sw_fluid = 0.0;
        for (std::uint64_t k = b; k < e; ++k)
          sw_fluid += K.W(grid.separation(xi, ps_.pos[list_.at(i, k)]).norm());
      }
      if (sw_fluid > w_min) {
        wet_[i] = 1.0;
      } else {
        Real cw = 0.0, cpw = 0.0, w_all = 0.0;
        const Vec3 ga = g - ps_.wall_acc(row);
        // Where each marker's pressure stands: Approach 2's at the marker, Approach 1's at its
        // projection point on the surface (the hydrostatic offset is taken between those).
        const auto site = [&](std::uint32_t m) {
          return groups_[ps_.group[m]].approach() == BceApproach::Projection && std::isfinite(ps_.proj[ps_.row[m]].x())
                     ? ps_.proj[ps_.row[m]] : ps_.pos[m];
        };
        const Vec3 yi = site(static_cast<std::uint32_t>(i));
        for (std::uint64_t k = contact_.start[i]; k < contact_.end(i); ++k) {
          const std::uint32_t j = contact_.index[k];
          const Real W = K.W(grid.separation(xi, ps_.pos[j]).norm());
          w_all += W;
          const Real c = wet_prev_[j] * W;
          cw += c;
          cpw += c * (p_prev_[j] + fluid_.rho0 * ga.dot(grid.separation(yi, site(j))));
        }
        wet_[i] = w_all > w_min ? cw / w_all : 0.0;
        if (cw > w_min) p = std::max(0.0, cpw / cw);
      }
    }
    ps_.p[i] = p;
    ps_.rho[i] = eos_.density(p);  // inverse equation of state
    ps_.vvis[i] = vvis;
  }
}

}  // namespace sph

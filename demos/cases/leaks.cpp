#include "leaks.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "sph/walls.hpp"

namespace cases {

LeakGeometry leak_geometry(const LeakSpec& s) {
  LeakGeometry g;
  g.closed = s.closed;
  g.obstacle = s.obstacle;
  // The markers fill whole lattice cells (sph::add_solid_box): the obstacle's surface is at
  // lo + dx round((hi - lo) / dx), 0.0667 x 0.0533 x 0.1467 m at n 15.
  const double dx = 0.2 / s.n;
  for (int a = 0; a < 3; ++a)
    g.ohi[a] = g.olo[a] + dx * std::max(1L, std::lround((g.ohi[a] - g.olo[a]) / dx));
  return g;
}

std::unique_ptr<sph::FluidSystem> make_leak_tank(const LeakSpec& s) {
  const double g = 9.81, H = 0.2;
  const LeakGeometry geo = leak_geometry(s);
  sph::FluidParams f;
  f.rho0 = 1000.0;
  f.nu = 1e-6;
  f.c0 = s.c0;
  sph::SolverSettings st;
  st.dx = H / s.n;
  st.h_over_dx = s.h_over_dx;
  st.kernel = sph::KernelType::CubicSpline;
  st.artificial_viscosity = s.alpha;
  st.density_diffusion = s.diffusion;
  st.body_force = sph::Vec3(0, 0, -g);
  st.threads = s.threads;
  // Room around the tank's markers (as a scene's automatic domain: 25% of the extent), more
  // above an open tank for the splash.
  const double m = 0.2;
  st.domain.lo = geo.lo - sph::Vec3::Constant(m);
  st.domain.hi = geo.hi + sph::Vec3(m, m, s.closed ? m : 0.4);
  auto sys = std::make_unique<sph::FluidSystem>(f, st);
  sys->add_fluid_box(geo.lo, geo.lo + sph::Vec3(0.2, 0.2, H));
  sys->set_hydrostatic(H, g);
  sph::WallOptions w;
  w.name = "tank";
  w.approach = s.approach;
  sph::add_tank(*sys, geo.lo, geo.hi, s.closed, w);
  if (s.obstacle) {
    sph::WallOptions o = w;
    o.name = "obstacle";
    sph::add_solid_box(*sys, geo.olo, geo.ohi, o);
  }
  return sys;
}

LeakCounter::LeakCounter(const sph::FluidSystem& sys, const LeakGeometry& geo)
    : layers(sph::layers_for_support(sys)), geo_(geo), dx_(sys.dx()) {
  const auto& ps = sys.particles();
  std::int64_t lo = std::numeric_limits<std::int64_t>::max(), hi = -1;
  for (std::size_t i = 0; i < ps.size(); ++i)
    if (ps.kind[i] == sph::Kind::Fluid) lo = std::min<std::int64_t>(lo, ps.id[i]), hi = std::max<std::int64_t>(hi, ps.id[i]);
  id0_ = hi >= lo ? lo : 0;
  state_.assign(hi >= lo ? hi - lo + 1 : 0, kAbsent);
  last_at_.assign(state_.size(), sph::Vec3::Zero());
  last_rho_.assign(state_.size(), 0.0);
  for (std::size_t i = 0; i < ps.size(); ++i)
    if (ps.kind[i] == sph::Kind::Fluid) state_[ps.id[i] - id0_] = kLive;
}

double LeakCounter::depth(const sph::Vec3& x) const {
  double d = -std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    d = std::max(d, geo_.lo[a] - x[a]);
    if (a < 2 || geo_.closed) d = std::max(d, x[a] - geo_.hi[a]);
  }
  // The obstacle stands on the floor, whose face no fluid reaches; the seam between its foot
  // and the floor's first marker layer (dx/2 below) is solid too, measured from the obstacle's
  // faces.
  const bool on_floor = geo_.olo.z() <= geo_.lo.z();
  sph::Vec3 olo = geo_.olo;
  if (on_floor) olo.z() -= 0.5 * dx_;
  if (geo_.obstacle && (x.array() > olo.array()).all() && (x.array() < geo_.ohi.array()).all()) {
    // Nearest face from inside.
    double inside = std::numeric_limits<double>::infinity();
    for (int a = 0; a < 3; ++a) {
      inside = std::min(inside, geo_.ohi[a] - x[a]);
      if (a < 2 || !on_floor) inside = std::min(inside, x[a] - geo_.olo[a]);
    }
    d = std::max(d, inside);
  }
  return d;
}

void LeakCounter::check(const sph::FluidSystem& sys) {
  const auto& ps = sys.particles();
  seen_.assign(state_.size(), 0);
  past_now = 0;
  new_entries.clear();
  for (std::size_t i = 0; i < ps.size(); ++i) {
    if (ps.kind[i] != sph::Kind::Fluid) continue;
    const sph::Vec3& x = ps.pos[i];
    const std::size_t k = static_cast<std::size_t>(ps.id[i] - id0_);
    seen_[k] = 1;
    last_at_[k] = x;
    last_rho_[k] = ps.rho[i];
    std::uint8_t& s = state_[k];
    if (s & kSpilled) continue;
    const bool outside_plan = x.x() < geo_.lo.x() || x.x() > geo_.hi.x() || x.y() < geo_.lo.y() ||
                              x.y() > geo_.hi.y();
    if (!geo_.closed && outside_plan && x.z() > geo_.hi.z()) {
      s |= kSpilled;
      ++spilled;
      continue;
    }
    const double d = depth(x);
    if (d / dx_ > deepest) {
      deepest = d / dx_;
      deepest_time = sys.time();
      deepest_at = x;
    }
    if (d > 0.5 * dx_) {
      ++past_now;
      if (!(s & kEntered)) ++entered, new_entries.push_back(i);
      s |= kEntered;
    }
    if (d > layers * dx_ && !(s & kThrough)) {
      ++through;
      s |= kThrough;
    }
  }
  past_worst = std::max(past_worst, past_now);
  for (std::size_t k = 0; k < state_.size(); ++k) {
    if (!(state_[k] & kLive) || seen_[k]) continue;
    state_[k] &= static_cast<std::uint8_t>(~kLive);
    const bool was_spilled = state_[k] & kSpilled;
    if (was_spilled) ++removed_spilled;
    else ++removed_inside;
    removals.push_back({id0_ + static_cast<std::int64_t>(k), sys.time(), last_at_[k], depth(last_at_[k]) / dx_,
                        last_rho_[k], was_spilled});
  }
}

}  // namespace cases

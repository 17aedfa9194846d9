#include "channel.hpp"

#include <cmath>
#include <map>

#include "sph/exact.hpp"
#include "sph/walls.hpp"

namespace cases {

double ChannelSpec::u_max() const {
  return top_velocity != 0.0 ? std::abs(top_velocity) : sph::exact::poiseuille_umax(L, force, nu);
}

double ChannelSpec::exact(double z, double t) const {
  double u = 0.0;
  if (force != 0.0) u += sph::exact::poiseuille(z, t, L, force, nu);
  if (top_velocity != 0.0) u += sph::exact::couette(z, t, L, top_velocity, nu);
  return u;
}

std::unique_ptr<sph::FluidSystem> make_channel(const ChannelSpec& s) {
  sph::FluidParams f;
  f.rho0 = s.rho0;
  f.nu = s.nu;
  f.v_max = s.u_max();
  f.c_factor = s.c_factor;
  sph::SolverSettings st;
  st.dx = s.L / s.nz;
  st.h_over_dx = s.h_over_dx;
  st.kernel = s.kernel;
  st.density_diffusion = s.diffusion;
  st.body_force = sph::Vec3(s.force, 0.0, 0.0);
  st.threads = s.threads;
  const double margin = 4.0 * st.dx * s.h_over_dx;
  st.domain.lo = sph::Vec3(0.0, 0.0, -margin);
  st.domain.hi = sph::Vec3(s.lx, s.ly, s.L + margin);
  st.domain.periodic = {true, true, false};
  auto sys = std::make_unique<sph::FluidSystem>(f, st);
  sys->add_fluid_box(sph::Vec3(0, 0, 0), sph::Vec3(s.lx, s.ly, s.L));
  sph::WallOptions bottom;
  bottom.name = "bottom";
  bottom.approach = s.approach;
  bottom.track_force = true;
  sph::add_plane_wall(*sys, 2, +1, 0.0, st.domain.lo, st.domain.hi, bottom);
  sph::WallOptions top = bottom;
  top.name = "top";
  top.velocity = sph::Vec3(s.top_velocity, 0.0, 0.0);
  sph::add_plane_wall(*sys, 2, -1, s.L, st.domain.lo, st.domain.hi, top);
  return sys;
}

ProfileError profile_error(const sph::FluidSystem& sys, const ChannelSpec& spec) {
  const auto& ps = sys.particles();
  double se = 0.0, sc = 0.0, mx = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < ps.size(); ++i) {
    if (ps.kind[i] != sph::Kind::Fluid) continue;
    const double e = ps.vel[i].x() - spec.exact(ps.pos[i].z(), sys.time());
    se += e * e;
    sc += ps.vel[i].y() * ps.vel[i].y() + ps.vel[i].z() * ps.vel[i].z();
    mx = std::max(mx, std::abs(e));
    ++n;
  }
  return {std::sqrt(se / n), mx, std::sqrt(sc / n)};
}

std::vector<std::array<double, 3>> layer_profile(const sph::FluidSystem& sys, const ChannelSpec& spec) {
  const auto& ps = sys.particles();
  const double dx = sys.dx();
  std::map<long, std::array<double, 3>> acc;  // layer -> (sum z, sum u, count)
  for (std::size_t i = 0; i < ps.size(); ++i) {
    if (ps.kind[i] != sph::Kind::Fluid) continue;
    const long k = std::lround(ps.pos[i].z() / dx - 0.5);
    auto& a = acc[k];
    a[0] += ps.pos[i].z();
    a[1] += ps.vel[i].x();
    a[2] += 1.0;
  }
  std::vector<std::array<double, 3>> out;
  for (const auto& [k, a] : acc) {
    const double z = a[0] / a[2];
    out.push_back({z, a[1] / a[2], spec.exact(z, sys.time())});
  }
  return out;
}

}  // namespace cases

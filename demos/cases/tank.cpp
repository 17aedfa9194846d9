#include "tank.hpp"

#include <cmath>
#include <map>

#include "sph/exact.hpp"
#include "sph/walls.hpp"

namespace cases {

std::unique_ptr<sph::FluidSystem> make_tank(const TankSpec& s) {
  const double dx = s.depth / s.nz;
  sph::FluidParams f;
  f.nu = s.nu;
  f.c0 = s.c_factor * std::sqrt(s.g * s.depth);
  sph::SolverSettings st;
  st.dx = dx;
  st.h_over_dx = s.h_over_dx;
  st.artificial_viscosity = s.alpha;
  st.shepard_every = s.shepard_every;
  st.density_diffusion = s.diffusion;
  st.diffusion_delta = s.diffusion_delta;
  st.kernel = s.kernel;
  st.body_force = sph::Vec3(0, 0, -s.g);
  st.body_force_ramp = s.ramp;
  st.threads = s.threads;
  const double ly = s.thickness > 0.0 ? s.thickness : 6.0 * dx;
  const double m = 4.0 * dx;
  st.domain.lo = sph::Vec3(-m, s.thickness > 0.0 ? -m : 0.0, -m);
  st.domain.hi = sph::Vec3(s.width + m, s.thickness > 0.0 ? ly + m : ly, s.height + m);
  st.domain.periodic = {false, s.thickness <= 0.0, false};
  auto sys = std::make_unique<sph::FluidSystem>(f, st);
  sys->add_fluid_box(sph::Vec3(0, 0, 0), sph::Vec3(s.width, ly, s.depth));
  if (s.ramp <= 0.0) sys->set_hydrostatic(s.depth, s.g);
  sph::WallOptions w;
  w.name = "tank";
  w.approach = s.approach;
  w.track_force = true;
  if (s.walls) sph::add_tank(*sys, sph::Vec3(0, 0, 0), sph::Vec3(s.width, ly, s.height), false, w);
  return sys;
}

TankSpec damped_tank(double width, double depth, double height, int nz, sph::BceApproach a) {
  TankSpec t;
  t.width = width;
  t.depth = depth;
  t.height = height;
  t.nz = nz;
  t.alpha = 0.1;
  t.shepard_every = 20;
  t.approach = a;
  return t;
}

HydrostaticError hydrostatic_error(const sph::FluidSystem& sys, const TankSpec& spec) {
  const auto& ps = sys.particles();
  const double dx = sys.dx(), rho0 = sys.fluid().rho0;
  const double ly = spec.thickness > 0.0 ? spec.thickness : 6.0 * dx;
  HydrostaticError e;
  std::map<long, std::array<double, 3>> layers;  // sum z, sum p, count
  double se = 0.0;
  long n = 0;
  for (std::size_t i = 0; i < ps.size(); ++i) {
    if (ps.kind[i] != sph::Kind::Fluid) continue;
    const sph::Vec3& x = ps.pos[i];
    e.max_speed = std::max(e.max_speed, ps.vel[i].norm());
    const bool out_y = spec.thickness > 0.0 && (x.y() < 0.0 || x.y() > ly);
    if (x.z() < 0.0 || x.x() < 0.0 || x.x() > spec.width || out_y) ++e.crossed;
    if (x.z() > spec.depth - 2.0 * dx) continue;  // the top two layers
    const double err = ps.p[i] - sph::exact::hydrostatic_pressure(x.z(), spec.depth, rho0, spec.g);
    se += err * err;
    ++n;
    auto& l = layers[std::lround(x.z() / dx - 0.5)];
    l[0] += x.z();
    l[1] += ps.p[i];
    l[2] += 1.0;
  }
  e.rms_error = n ? std::sqrt(se / n) : 0.0;
  for (const auto& [k, l] : layers) {
    if (l[2] < 3) continue;
    const double z = l[0] / l[2];
    const double err = l[1] / l[2] - sph::exact::hydrostatic_pressure(z, spec.depth, rho0, spec.g);
    e.max_layer_error = std::max(e.max_layer_error, std::abs(err));
  }
  return e;
}

double pressure_noise(const sph::FluidSystem& sys) {
  const auto& ps = sys.particles();
  std::vector<std::uint32_t> nb;
  const sph::Kernel& K = sys.kernel();
  double se = 0.0;
  long n = 0;
  for (std::size_t i = 0; i < ps.size(); ++i) {
    if (ps.kind[i] != sph::Kind::Fluid) continue;
    double w = ps.mass[i] / ps.rho[i] * K.W(0.0);
    double pw = ps.p[i] * w;
    sys.neighbors_of(i, nb);
    for (const std::uint32_t j : nb) {
      if (ps.kind[j] != sph::Kind::Fluid) continue;
      const double Wj = ps.mass[j] / ps.rho[j] * K.W(sys.grid().separation(ps.pos[i], ps.pos[j]).norm());
      w += Wj;
      pw += ps.p[j] * Wj;
    }
    const double d = ps.p[i] - pw / w;
    se += d * d;
    ++n;
  }
  return n ? std::sqrt(se / n) : 0.0;
}

}  // namespace cases

#include "body_tank.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "cases/tank.hpp"
#include "fsi/world.hpp"

namespace cases {

const char* to_string(BodyCase c) {
  switch (c) {
    case BodyCase::Cube: return "cube";
    case BodyCase::Sphere: return "sphere";
    case BodyCase::Floating: return "floating";
  }
  return "?";
}

BodyCase parse_body_case(const std::string& s) {
  if (s == "cube") return BodyCase::Cube;
  if (s == "sphere") return BodyCase::Sphere;
  if (s == "floating") return BodyCase::Floating;
  throw std::invalid_argument("body case must be cube, sphere or floating (got \"" + s + "\")");
}

BodyTankResult run_body_tank(const BodyTankSpec& s, const std::function<void(double, double)>& on_sample) {
  if (s.across < 1) throw std::invalid_argument("across must be >= 1 (got " + std::to_string(s.across) + ")");
  if (!(s.t_end > s.t_settle)) throw std::invalid_argument("t_end must be > t_settle");
  const bool floating = s.body == BodyCase::Floating;
  const double L = s.size, dx = L / s.across, rho0 = 1000.0;
  // The margin rounded to whole spacings, so that the tank's walls and the cube's faces lie
  // between lattice planes.
  const double m = std::round(s.margin * s.across) * dx;
  BodyTankResult r;
  r.dx = dx;
  r.width = L + 2.0 * m;
  // Submerged: margin below and above the body; floating: margin below the box's bottom at its
  // Archimedes draft L/2 (the centre at the surface).
  r.depth = floating ? m + 0.5 * L : L + 2.0 * m;

  TankSpec t;
  t.width = r.width;
  t.thickness = r.width;  // 3D
  t.depth = r.depth;
  t.height = r.depth + (floating ? L : 0.25 * L);
  t.nz = static_cast<int>(std::lround(r.depth / dx));
  t.g = s.g;
  t.c_factor = s.c_factor;
  t.alpha = s.alpha;
  t.shepard_every = s.shepard_every;
  t.diffusion = s.diffusion;
  t.approach = s.approach;
  t.threads = s.threads;
  fsi::WorldDef wd;
  wd.gravity = sph::Vec3(0, 0, -s.g);
  fsi::World world(make_tank(t), wd);
  sph::FluidSystem& fluid = world.fluid_system();
  const std::size_t tank_markers = fluid.particles().size() - fluid.fluid_count();

  fsi::BodyDef d;
  d.name = to_string(s.body);
  const sph::Vec3 centre(0.5 * r.width, 0.5 * r.width, floating ? r.depth + s.release * L : m + 0.5 * L);
  d.position = centre;
  if (s.body == BodyCase::Sphere) {
    d.shape = rigid::ShapeKind::Sphere;
    d.radius = 0.5 * L;
    r.expected = rho0 * s.g * std::numbers::pi / 6.0 * L * L * L;
  } else {
    d.shape = rigid::ShapeKind::Box;
    d.half_extents = sph::Vec3::Constant(0.5 * L);
    r.expected = floating ? 0.5 * L : rho0 * s.g * L * L * L;
  }
  if (floating) {
    d.density = 500.0;
    // Heave only: a cube of half the water's density is unstable in roll and pitch (metacentric
    // height L/6 - L/4 < 0), and would turn over rather than settle upright.
    d.linear_factor = sph::Vec3(0, 0, 1);
    d.angular_factor = sph::Vec3::Zero();
  } else {
    d.motion = rigid::Motion::Static;
  }
  d.approach = s.approach;
  d.relax_fluid = s.relax;
  const fsi::BodyId b = world.add_body(d);
  r.fluid = fluid.fluid_count();
  r.markers = world.marker_count(b) + tank_markers;
  r.removed = world.fluid_removed_by_bodies();

  // Floating, the level the fluid's volume gives: the fluid removed where the box starts is not
  // its displacement at equilibrium, so the free surface settles at H + (L^2 d - V_removed) / A
  // (each particle holds dx^3 of the lattice); with d = level - z_bottom solved for d.
  const double A = r.width * r.width, V_removed = static_cast<double>(r.removed) * dx * dx * dx;
  const auto volume_draft = [&](double z_centre) {
    return (r.depth - (z_centre - 0.5 * L) - V_removed / A) / (1.0 - L * L / A);
  };
  // The free surface measured: the mean over the lattice columns clear of the box (further than
  // 3/4 L from its axis) of the highest fluid particle plus dx/2.
  const int nc = static_cast<int>(std::lround(r.width / dx));
  std::vector<double> top(static_cast<std::size_t>(nc * nc));
  const auto measured_level = [&] {
    std::fill(top.begin(), top.end(), -1e300);
    const auto& ps = fluid.particles();
    for (std::size_t i = 0; i < ps.size(); ++i) {
      if (ps.kind[i] != sph::Kind::Fluid) continue;
      const int ix = std::clamp(static_cast<int>(ps.pos[i].x() / dx), 0, nc - 1);
      const int iy = std::clamp(static_cast<int>(ps.pos[i].y() / dx), 0, nc - 1);
      double& z = top[static_cast<std::size_t>(ix * nc + iy)];
      z = std::max(z, ps.pos[i].z());
    }
    double sum = 0.0;
    int n = 0;
    for (int ix = 0; ix < nc; ++ix)
      for (int iy = 0; iy < nc; ++iy) {
        const double cx = (ix + 0.5) * dx - centre.x(), cy = (iy + 0.5) * dx - centre.y();
        if (std::max(std::abs(cx), std::abs(cy)) < 0.75 * L) continue;
        sum += top[static_cast<std::size_t>(ix * nc + iy)];
        ++n;
      }
    return sum / n + 0.5 * dx;
  };
  double sum_level = 0.0, sum_volume_draft = 0.0;

  const auto t0 = std::chrono::steady_clock::now();
  double sum = 0.0;
  sph::Vec3 sum_h = sph::Vec3::Zero();
  long n = 0;
  r.min = 1e300;
  r.max = -1e300;
  while (fluid.time() < s.t_end) {
    world.step();
    ++r.steps;
    const bool window = fluid.time() >= s.t_settle;
    double value;
    if (floating) {
      // The draft below the free surface measured away from the box.
      const fsi::BodyState st = world.body_state(b);
      const double level = measured_level();
      value = level - (st.position.z() - 0.5 * L);
      if (window) {
        r.max_speed = std::max(r.max_speed, st.velocity.norm());
        sum_level += level;
        sum_volume_draft += volume_draft(st.position.z());
      }
    } else {
      const sph::Vec3 F = world.fluid_force(b);
      value = F.z();
      if (window) sum_h += sph::Vec3(F.x(), F.y(), 0.0);
    }
    if (on_sample) on_sample(fluid.time(), value);
    if (!window) continue;
    sum += value;
    ++n;
    r.min = std::min(r.min, value);
    r.max = std::max(r.max, value);
  }
  r.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.figure = sum / n;
  r.error = (r.figure - r.expected) / r.expected;
  r.horizontal = sum_h.norm() / n;
  r.level = sum_level / n;
  r.volume_draft = sum_volume_draft / n;
  r.volume_level = r.depth + (L * L * r.volume_draft - V_removed) / A;
  return r;
}

}  // namespace cases

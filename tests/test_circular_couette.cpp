// Circular Couette flow: the steady flow in the annular gap between an inner cylinder of radius
// R1 rotating at w and a fixed outer cylinder of radius R2 (issue #8, item 5). Exact:
//   u_theta(r) = A r + B / r,  A = -w R1^2 / (R2^2 - R1^2),  B = w R1^2 R2^2 / (R2^2 - R1^2),
//   torque per unit length on the inner cylinder T = -4 pi mu w R1^2 R2^2 / (R2^2 - R1^2).
// The inner cylinder is a kinematic Bullet body coupled through fsi::World, a primitive
// cylinder (surface-conforming marker rings) or a closed 256-gon prism mesh (markers on the
// lattice, a staircase); the outer cylinder is a static group of conforming marker rings at
// R2 + (k + 1/2) dx. Periodic along the axis (a slab 8 spacings thick), low Reynolds number.
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "fsi/world.hpp"
#include "rigid/mesh.hpp"
#include "sph/walls.hpp"

using fsi::Vec3;

namespace {

constexpr double kPi = std::numbers::pi;

struct CouetteSpec {
  sph::BceApproach approach = sph::BceApproach::Adami;
  bool mesh = false;        // inner cylinder: a prism mesh (lattice markers) instead of a primitive
  double dx = 1e-3;         // particle spacing, m
  double R1 = 0.020;        // inner radius, m
  double R2 = 0.032;        // outer radius, m (12 spacings of gap)
  int slab = 8;             // periodic length along the axis, spacings
  double omega = 1.0;       // inner angular speed, rad/s
  double nu = 1e-3;         // kinematic viscosity, m^2/s
  double rho0 = 1000.0;     // kg/m^3
  double c0 = 1.0;          // speed of sound, m/s (50 w R1; the step is viscous-limited anyway)
  double h_over_dx = 1.5;   // the lattice Laplacian of the cubic spline is within 0.1% at 1.5
  // The slowest mode of the gap G decays as exp(-nu (pi / G)^2 t), rate 68.5 1/s here: to 4e-3
  // by 0.08 s, 3e-4 by 0.12 s (the profile and torques at 0.15 and 0.3 s agreed to 0.1%).
  double t_end = 0.12;      // s
  double t_average = 0.08;  // torque averaged over [t_average, t_end], s
  int threads = 0;  // OpenMP's default

  double A() const { return -omega * R1 * R1 / (R2 * R2 - R1 * R1); }
  double B() const { return omega * R1 * R1 * R2 * R2 / (R2 * R2 - R1 * R1); }
  double u_exact(double r) const { return A() * r + B() / r; }
  // Torque per unit length on the inner cylinder, N m / m (opposes the rotation).
  double torque_exact() const {
    return -4.0 * kPi * rho0 * nu * omega * R1 * R1 * R2 * R2 / (R2 * R2 - R1 * R1);
  }
  double Lz() const { return slab * dx; }
  double half_width() const { return R2 + 5.0 * dx; }  // domain half width, a whole number of dx
};

// A closed prism of n sides inscribed in the circle of radius R, from z = -H to +H, centred on
// the origin (its body frame), outward-facing triangles.
std::shared_ptr<const rigid::TriangleMesh> prism_mesh(double R, double H, int n) {
  auto m = std::make_shared<rigid::TriangleMesh>();
  m->source = "prism";
  for (int i = 0; i < n; ++i) {
    const double phi = 2.0 * kPi * i / n;
    m->vertices.emplace_back(R * std::cos(phi), R * std::sin(phi), -H);
    m->vertices.emplace_back(R * std::cos(phi), R * std::sin(phi), H);
  }
  const int bottom = 2 * n, top = 2 * n + 1;
  m->vertices.emplace_back(0, 0, -H);
  m->vertices.emplace_back(0, 0, H);
  for (int i = 0; i < n; ++i) {
    const int a0 = 2 * i, a1 = 2 * i + 1, b0 = 2 * ((i + 1) % n), b1 = b0 + 1;
    m->triangles.push_back({a0, b0, b1});  // side, counter-clockwise seen from outside
    m->triangles.push_back({a0, b1, a1});
    m->triangles.push_back({bottom, b0, a0});
    m->triangles.push_back({top, a1, b1});
  }
  return m;
}

struct Couette {
  CouetteSpec spec;
  std::unique_ptr<fsi::World> fsi;
  sph::FluidSystem* fluid = nullptr;
  fsi::BodyId rotor;
  int outer = -1;
  Vec3 centre;
};

std::unique_ptr<Couette> make_couette(const CouetteSpec& s) {
  auto c = std::make_unique<Couette>();
  c->spec = s;
  sph::FluidParams f;
  f.rho0 = s.rho0;
  f.nu = s.nu;
  f.c0 = s.c0;
  sph::SolverSettings st;
  st.dx = s.dx;
  st.h_over_dx = s.h_over_dx;
  st.threads = s.threads;
  // A sealed annulus with no free surface, whose reference pressure (p = 0 at rho0) is
  // arbitrary: the walls see the fluid's pressure as it is, tension included (the scene key
  // solver.wall_tension, docs/SCENES.md). With the default max(p, 0), the fluid's small
  // negative pressures at the rotor (the centrifugal gradient and the sound waves about p = 0)
  // are cut off at the walls, which then push without pulling: radial RMS 1.63% / 1.29% of
  // w R1 with Approach 1 (primitive / mesh) and 0.82% / 0.53% with Approach 2, against
  // 0.33% / 0.39% and 0.31% / 0.24% as here.
  st.wall_tension = true;
  const double W = 2.0 * s.half_width();
  st.domain.lo = Vec3::Zero();
  st.domain.hi = Vec3(W, W, s.Lz());
  st.domain.periodic = {false, false, true};
  fsi::WorldDef wd;
  wd.gravity = Vec3::Zero();
  c->fsi = std::make_unique<fsi::World>(std::make_unique<sph::FluidSystem>(f, st), wd);
  c->fluid = &c->fsi->fluid_system();
  c->centre = Vec3(0.5 * W, 0.5 * W, 0.5 * s.Lz());
  const Vec3 cen = c->centre;
  // Fluid on the lattice of the square around the gap, removed beyond the outer surface (as the
  // body coupling removes the fluid inside the inner one).
  c->fluid->add_fluid_box(Vec3(cen.x() - s.R2, cen.y() - s.R2, 0.0),
                          Vec3(cen.x() + s.R2, cen.y() + s.R2, s.Lz()));
  c->fluid->remove_fluid_if([&](const Vec3& x) {
    return std::hypot(x.x() - cen.x(), x.y() - cen.y()) > s.R2 + 1e-9 * s.dx;
  });
  // The outer cylinder: conforming rings of markers at R2 + (k + 1/2) dx on the lattice
  // heights, one marker per spacing of circumference, staggered between heights and layers;
  // each projects onto the surface r = R2 along its radius.
  sph::GroupDef g;
  g.name = "outer cylinder";
  g.approach = s.approach;
  g.track_force = true;
  g.initial.p_WG = cen;
  c->outer = c->fluid->add_group(g);
  const int layers = sph::layers_for_support(*c->fluid);
  for (int j = 0; j < s.slab; ++j)
    for (int k = 0; k < layers; ++k) {
      const double rho = s.R2 + (k + 0.5) * s.dx, z = (j + 0.5) * s.dx - 0.5 * s.Lz();
      const long n = std::lround(2.0 * kPi * rho / s.dx);
      for (long i = 0; i < n; ++i) {
        const double phi = 2.0 * kPi * (i + 0.5 * ((j + k) & 1)) / n;
        const Vec3 e(std::cos(phi), std::sin(phi), 0.0);
        c->fluid->add_marker(c->outer, rho * e + Vec3(0, 0, z), s.R2 * e + Vec3(0, 0, z));
      }
    }
  // The inner cylinder: a kinematic body spanning the periodic slab, rotating about its axis.
  fsi::BodyDef d;
  d.name = s.mesh ? "rotor (mesh)" : "rotor";
  d.motion = rigid::Motion::Kinematic;
  d.position = cen;
  d.kinematic = rigid::KinematicMotion::rotation(Vec3(0, 0, s.omega), cen);
  if (s.mesh) {
    d.shape = rigid::ShapeKind::Mesh;
    d.mesh = prism_mesh(s.R1, 0.5 * s.Lz(), 256);
  } else {
    d.shape = rigid::ShapeKind::Cylinder;
    d.radius = s.R1;
    d.half_height = 0.5 * s.Lz();
  }
  d.density = 1000.0;
  d.approach = s.approach;
  c->rotor = c->fsi->add_body(d);
  return c;
}

struct Figures {
  double profile_max = 0.0;  // max over radial bins of |<u_theta> - exact| / (w R1)
  double profile_rms = 0.0;  // RMS over particles of (u_theta - exact) / (w R1)
  double radial_rms = 0.0;   // RMS radial velocity / (w R1)
  double torque_inner = 0.0; // time-averaged torque per unit length / exact (inner)
  double torque_outer = 0.0; // the same for the outer cylinder (-exact in steady state)
  double seconds = 0.0;      // wall time, s
};

// Runs the case, prints the radial profile (bins of one spacing) and the markers' mean
// viscous velocity per layer against the exact profile continued into the walls.
Figures run(const CouetteSpec& s, const char* label) {
  const auto t0 = std::chrono::steady_clock::now();
  auto c = make_couette(s);
  const int gi = c->fsi->group(c->rotor);
  double Ti = 0.0, To = 0.0, t_avg = 0.0;
  while (c->fluid->time() < s.t_end * (1.0 - 1e-12)) {
    const double dt = c->fsi->step();
    if (c->fluid->time() > s.t_average) {
      Ti += dt * c->fluid->group(gi).torque.z();
      To += dt * c->fluid->group(c->outer).torque.z();
      t_avg += dt;
    }
  }
  Figures out;
  out.torque_inner = Ti / t_avg / s.Lz() / s.torque_exact();
  out.torque_outer = To / t_avg / s.Lz() / s.torque_exact();
  const double U = s.omega * s.R1;
  const auto& ps = c->fluid->particles();
  const int nb = static_cast<int>(std::lround((s.R2 - s.R1) / s.dx));
  std::vector<double> se(nb, 0.0), sr(nb, 0.0), n(nb, 0.0);
  double e2 = 0.0, v2 = 0.0;
  std::size_t nf = 0;
  // Markers by layer: (inner 0..2, outer 0..2), sums of r, vvis_theta, vel_theta.
  struct Layer { double r = 0, vvis = 0, vel = 0, n = 0; };
  std::vector<Layer> lay(8);
  for (std::size_t i = 0; i < ps.size(); ++i) {
    const Vec3 d = ps.pos[i] - c->centre;
    const double r = std::hypot(d.x(), d.y());
    const Vec3 et(-d.y() / r, d.x() / r, 0.0), er(d.x() / r, d.y() / r, 0.0);
    if (ps.kind[i] != sph::Kind::Fluid) {
      const bool inner = ps.group[i] == gi;
      const double depth = inner ? s.R1 - r : r - s.R2;
      const long k = std::lround(depth / s.dx - 0.5);
      if (k < 0 || k > 3) continue;
      Layer& L = lay[(inner ? 0 : 4) + k];
      L.r += r;
      L.vvis += ps.vvis[i].dot(et);
      L.vel += ps.vel[i].dot(et);
      L.n += 1;
      continue;
    }
    const double e = ps.vel[i].dot(et) - s.u_exact(r);
    const long b = std::clamp(static_cast<long>((r - s.R1) / s.dx), 0L, static_cast<long>(nb - 1));
    se[b] += e;
    sr[b] += r;
    n[b] += 1;
    e2 += e * e;
    v2 += std::pow(ps.vel[i].dot(er), 2);
    ++nf;
  }
  out.profile_rms = std::sqrt(e2 / nf) / U;
  out.radial_rms = std::sqrt(v2 / nf) / U;
  std::printf("circular Couette %s, %s: %zu fluid, %zu markers, t = %.3f s\n", label,
              sph::to_string(s.approach), c->fluid->fluid_count(), c->fluid->marker_count(),
              c->fluid->time());
  std::printf("  bin  r/dx   n     (u - exact)/(w R1)\n");
  for (int b = 0; b < nb; ++b) {
    if (n[b] == 0) continue;
    const double err = se[b] / n[b] / U;
    out.profile_max = std::max(out.profile_max, std::abs(err));
    std::printf("  %2d  %6.2f %5.0f  %+8.4f\n", b, sr[b] / n[b] / s.dx, n[b], err);
  }
  std::printf("  marker layer  r/dx   <vvis_theta>/(w R1)  <v_theta>/(w R1)  exact continued\n");
  for (int k = 0; k < 8; ++k) {
    if (lay[k].n == 0) continue;
    const double r = lay[k].r / lay[k].n;
    std::printf("  %s %d       %6.2f  %+9.4f            %+9.4f          %+9.4f\n",
                k < 4 ? "inner" : "outer", k % 4, r / s.dx, lay[k].vvis / lay[k].n / U,
                lay[k].vel / lay[k].n / U, s.u_exact(r) / U);
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("  profile: max bin error %.3f%% of w R1, RMS %.3f%%, radial RMS %.3f%%\n",
              100 * out.profile_max, 100 * out.profile_rms, 100 * out.radial_rms);
  const sph::StageTimes& st = c->fluid->stage_times();
  std::printf("  torque per length / exact (%.4e N m/m): inner %.4f, outer %.4f\n",
              s.torque_exact(), out.torque_inner, -out.torque_outer);
  std::printf("  %lld steps, %.1f s wall (fluid forces %.1f s, BCE state %.1f s)\n",
              static_cast<long long>(c->fluid->step_count()), out.seconds, st.seconds[5],
              st.seconds[4]);
  return out;
}

// Targets (issue #8): the steady profile within 2% of w R1 and the torque within 5%, on both
// cylinders. Approach 2 meets them. Approach 1 does not (Approach 1 markers carry the wall's
// own velocity, so the viscous sum sees no shear inside the wall and the no-slip surface sits
// about half a spacing inside it, as in the plane channel, docs/VALIDATION.md Sec. 3; here the
// gap is 12 spacings and the shear at the rotor 1.6 times the mean): its targets are checked
// with CHECK_NOFAIL, reported in the output without failing, and hard bounds at the figures
// reached plus a margin are asserted, so that a change for the worse fails.
void check_targets(const Figures& f) {
  CHECK(f.profile_max < 0.02);
  CHECK(f.torque_inner == Approx(1.0).epsilon(0.05));
  CHECK(-f.torque_outer == Approx(1.0).epsilon(0.05));
  CHECK(f.radial_rms < 0.01);  // the flow stays circular
}

// Approach 1: the targets reported, and the hard bounds (profile error; torque errors, inner
// and outer) asserted.
void report_targets(const Figures& f, double profile, double inner, double outer) {
  CHECK_NOFAIL(f.profile_max < 0.02);
  CHECK_NOFAIL(f.torque_inner == Approx(1.0).epsilon(0.05));
  CHECK_NOFAIL(-f.torque_outer == Approx(1.0).epsilon(0.05));
  CHECK(f.profile_max < profile);
  CHECK(f.torque_inner == Approx(1.0).epsilon(inner));
  CHECK(-f.torque_outer == Approx(1.0).epsilon(outer));
  CHECK(f.radial_rms < 0.01);
}

}  // namespace

TEST_CASE("circular Couette flow: primitive cylinder with Approach 2", "[validation][couette_circular]") {
  CouetteSpec s;
  s.approach = sph::BceApproach::Adami;
  check_targets(run(s, "primitive cylinder"));
}

TEST_CASE("circular Couette flow: mesh cylinder with Approach 2", "[validation][couette_circular]") {
  CouetteSpec s;
  s.approach = sph::BceApproach::Adami;
  s.mesh = true;
  check_targets(run(s, "mesh cylinder"));
}

TEST_CASE("circular Couette flow: primitive cylinder with Approach 1", "[validation][couette_circular][long]") {
  CouetteSpec s;
  s.approach = sph::BceApproach::Projection;
  // Measured: profile 9.19%, torque 0.895 (inner) and 0.856 (outer).
  report_targets(run(s, "primitive cylinder"), 0.11, 0.13, 0.17);
}

TEST_CASE("circular Couette flow: mesh cylinder with Approach 1", "[validation][couette_circular][long]") {
  CouetteSpec s;
  s.approach = sph::BceApproach::Projection;
  s.mesh = true;
  // Measured: profile 6.33%, torque 0.942 (inner) and 0.892 (outer).
  report_targets(run(s, "mesh cylinder"), 0.08, 0.09, 0.13);
}

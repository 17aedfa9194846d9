// BCE markers on bodies and the fluid-body force exchange.
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <random>

#include "fsi/bce_sampling.hpp"
#include "fsi/world.hpp"
#include "sph/walls.hpp"

using Catch::Contains;
using fsi::Vec3;
using rigid::BodyDesc;
using rigid::ShapeKind;

namespace {

// Volume of the shell between the surface and `depth` inside it, exactly: the points at least
// `depth` inside a box, cylinder, capsule or sphere (fsi::signed_distance <= -depth) make the
// same shape shrunk by depth (a capsule keeps its half height), empty once it is thinner.
double shell_volume(const BodyDesc& s, double depth) {
  const double pi = std::numbers::pi;
  const auto volume = [&](double d) {
    const auto at = [&](double a) { return std::max(a - d, 0.0); };
    switch (s.shape) {
      case ShapeKind::Box: return 8.0 * at(s.half_extents.x()) * at(s.half_extents.y()) * at(s.half_extents.z());
      case ShapeKind::Sphere: return 4.0 / 3.0 * pi * std::pow(at(s.radius), 3);
      case ShapeKind::Cylinder: return pi * std::pow(at(s.radius), 2) * 2.0 * at(s.half_height);
      case ShapeKind::Capsule: {
        const double r = at(s.radius);
        return pi * r * r * 2.0 * s.half_height + 4.0 / 3.0 * pi * r * r * r;
      }
      default: FAIL("shell_volume: primitives only");
    }
    return 0.0;
  };
  return volume(0.0) - volume(depth);
}

}  // namespace

TEST_CASE("markers fill a shell one support deep inside each shape", "[fsi][markers]") {
  const double dx = 0.01;
  const int layers = 3;
  BodyDesc box;
  box.shape = ShapeKind::Box;
  box.half_extents = Vec3(0.1, 0.06, 0.05);
  BodyDesc sphere;
  sphere.shape = ShapeKind::Sphere;
  sphere.radius = 0.08;
  BodyDesc cyl;
  cyl.shape = ShapeKind::Cylinder;
  cyl.radius = 0.06;
  cyl.half_height = 0.09;
  BodyDesc cap;
  cap.shape = ShapeKind::Capsule;
  cap.radius = 0.05;
  cap.half_height = 0.06;
  BodyDesc thin;  // thinner than the shell: filled completely
  thin.shape = ShapeKind::Box;
  thin.half_extents = Vec3(0.1, 0.1, 0.02);
  BodyDesc disc;  // a cylinder thinner than the shell
  disc.shape = ShapeKind::Cylinder;
  disc.radius = 0.08;
  disc.half_height = 0.02;
  BodyDesc rod;   // a capsule and a cylinder of radius under the shell's depth
  rod.shape = ShapeKind::Capsule;
  rod.radius = 0.02;
  rod.half_height = 0.1;
  BodyDesc pin = rod;
  pin.shape = ShapeKind::Cylinder;
  BodyDesc ball = sphere;  // a sphere smaller than the shell
  ball.radius = 0.025;
  for (const BodyDesc& s : {box, sphere, cyl, cap, thin, disc, rod, pin, ball}) {
    const auto m = fsi::sample_markers(s, dx, layers);
    // Each marker stands for dx^3 of the shell from the surface to layers*dx deep: on a box
    // whose sides are whole spacings the markers' lattice cells tile it exactly; on the curved
    // shapes each surface-parallel layer carries one marker per dx^2 of its area.
    const double want = shell_volume(s, layers * dx);
    const double got = m.pos.size() * dx * dx * dx;
    INFO("shape " << int(s.shape) << ": " << m.pos.size() << " markers, volume " << got
                  << " m^3, shell " << want << " m^3");
    CHECK(got == Approx(want).epsilon(0.06));
    // Spread out like the fluid: no two markers closer than 0.6 dx.
    double closest = 1.0;
    for (std::size_t i = 0; i < m.pos.size(); ++i)
      for (std::size_t j = i + 1; j < m.pos.size(); ++j)
        closest = std::min(closest, (m.pos[i] - m.pos[j]).norm());
    INFO("closest pair " << closest / dx << " dx");
    CHECK(closest > 0.6 * dx);
    double worst = -1.0;
    for (const Vec3& x : m.pos) worst = std::max(worst, fsi::signed_distance(s, x));
    CHECK(worst <= -0.5 * dx + 1e-12);  // none outside, the outer layer half a spacing in
    for (std::size_t k = 0; k < m.pos.size(); ++k)
      CHECK(std::abs(fsi::signed_distance(s, m.proj[k])) < 1e-12);  // projections on the surface
  }
}

namespace {

// The farthest that a marker's mirror image through x = 0, y = 0 or z = 0 lies from a marker.
double mirror_mismatch(const std::vector<Vec3>& pos) {
  double worst = 0.0;
  for (int axis = 0; axis < 3; ++axis)
    for (const Vec3& x : pos) {
      Vec3 image = x;
      image[axis] = -image[axis];
      double nearest = 1.0;
      for (const Vec3& y : pos) nearest = std::min(nearest, (y - image).norm());
      worst = std::max(worst, nearest);
    }
  return worst;
}

}  // namespace

TEST_CASE("a sphere's markers are their own mirror images through its three planes", "[fsi][markers]") {
  // A sphere centred on a symmetry plane of the fluid's lattice must feel no sideways force from
  // its sampling: its markers are mirrored through x = 0, y = 0 and z = 0, at every radius (a
  // Fibonacci spiral was not, and its relaxed fluid pushed the sphere sideways by 1% of rho g V).
  const double dx = 0.01;
  for (double radius : {0.025, 0.04, 0.0537, 0.08}) {
    BodyDesc sphere;
    sphere.shape = ShapeKind::Sphere;
    sphere.radius = radius;
    const auto m = fsi::sample_markers(sphere, dx, 3);
    const double worst = mirror_mismatch(m.pos);
    INFO("radius " << radius / dx << " dx, " << m.pos.size() << " markers: farthest mirror image "
                   << worst / dx << " dx from a marker");
    CHECK(worst < 1e-12 * dx);
    // Each layer keeps one marker per dx^2 of its sphere to within two.
    for (int k = 0; k < 3; ++k) {
      const double r = radius - (k + 0.5) * dx;
      if (r <= 0.5 * dx) break;
      long on = 0;
      for (const Vec3& x : m.pos) on += std::abs(x.norm() - r) < 1e-9 * dx;
      const double want = 4.0 * std::numbers::pi * r * r / (dx * dx);
      INFO("layer " << k << ": " << on << " markers against " << want);
      CHECK(std::abs(on - want) <= 2.0);
    }
  }
}

TEST_CASE("cylinders' and capsules' markers are their own mirror images through their three planes",
          "[fsi][markers]") {
  // The same for the other curved primitives (axis z), thick and thin: the rings' counts are
  // even and their stagger is the same at both ends (the cylinder's two caps had opposite
  // parities before).
  const double dx = 0.01;
  struct Shape {
    ShapeKind kind;
    double radius, half_height;
  };
  for (const Shape& sh : {Shape{ShapeKind::Cylinder, 0.06, 0.09}, Shape{ShapeKind::Cylinder, 0.08, 0.02},
                          Shape{ShapeKind::Cylinder, 0.02, 0.1}, Shape{ShapeKind::Cylinder, 0.0437, 0.0612},
                          Shape{ShapeKind::Capsule, 0.05, 0.06}, Shape{ShapeKind::Capsule, 0.02, 0.1},
                          Shape{ShapeKind::Capsule, 0.0437, 0.0251}}) {
    BodyDesc s;
    s.shape = sh.kind;
    s.radius = sh.radius;
    s.half_height = sh.half_height;
    const auto m = fsi::sample_markers(s, dx, 3);
    const double worst = mirror_mismatch(m.pos);
    double closest = 1.0;
    for (std::size_t i = 0; i < m.pos.size(); ++i)
      for (std::size_t j = i + 1; j < m.pos.size(); ++j) closest = std::min(closest, (m.pos[i] - m.pos[j]).norm());
    INFO((sh.kind == ShapeKind::Cylinder ? "cylinder" : "capsule") << " radius " << sh.radius / dx
         << " dx, half height " << sh.half_height / dx << " dx, " << m.pos.size()
         << " markers: farthest mirror image " << worst / dx << " dx from a marker, closest pair "
         << closest / dx << " dx");
    CHECK(worst < 1e-12 * dx);
    CHECK(closest > 0.6 * dx);  // spread out like the fluid, as the shell test asks
  }
}

namespace {

struct BoxInBox {
  std::unique_ptr<fsi::World> world;
  sph::FluidSystem* fluid = nullptr;
  fsi::BodyId body;
};

// A free box in a fully periodic box of fluid moving at 0.1 m/s, no gravity.
BoxInBox periodic_push(sph::BceApproach approach, int threads, double fixed_dt = 4e-4) {
  BoxInBox s;
  sph::FluidParams f;
  f.nu = 1e-4;
  f.c0 = 5.0;
  sph::SolverSettings st;
  st.dx = 0.01;
  st.threads = threads;
  st.fixed_dt = fixed_dt;
  st.domain.lo = Vec3::Zero();
  st.domain.hi = Vec3::Constant(0.16);
  st.domain.periodic = {true, true, true};
  auto fluid = std::make_unique<sph::FluidSystem>(f, st);
  fluid->add_fluid_box(st.domain.lo, st.domain.hi, Vec3(0.1, 0.0, 0.0));
  fsi::WorldDef wd;
  wd.gravity = Vec3::Zero();
  s.world = std::make_unique<fsi::World>(std::move(fluid), wd);
  s.fluid = &s.world->fluid_system();
  fsi::BodyDef d;
  d.name = "cube";
  d.shape = ShapeKind::Box;
  d.half_extents = Vec3::Constant(0.03);
  d.density = 1000.0;
  d.position = Vec3::Constant(0.08);
  d.approach = approach;
  s.body = s.world->add_body(d);
  return s;
}

// The total force on the fluid (sum of m a) and the sum of |m a|, its round-off scale.
std::pair<Vec3, double> force_on_fluid(const sph::FluidSystem& fluid) {
  const auto& ps = fluid.particles();
  Vec3 total = Vec3::Zero();
  double scale = 0.0;
  for (std::size_t i = 0; i < ps.size(); ++i) {
    if (ps.kind[i] != sph::Kind::Fluid) continue;
    total += ps.mass[i] * ps.fluid_acc(i);
    scale += ps.mass[i] * ps.fluid_acc(i).norm();
  }
  return {total, scale};
}

}  // namespace

TEST_CASE("fluid-on-body force is minus body-on-fluid force to round-off", "[fsi][momentum]") {
  for (auto approach : {sph::BceApproach::Projection, sph::BceApproach::Adami}) {
    auto s = periodic_push(approach, 2);
    CHECK(s.world->fluid_removed_by_bodies() > 0);
    for (int k = 0; k < 20; ++k) {
      s.world->step();
      // No gravity, no walls: the fluid's total force is the force of the body's markers.
      const auto [on_fluid, scale] = force_on_fluid(*s.fluid);
      const Vec3 on_body = s.world->fluid_force(s.body);
      INFO(sph::to_string(approach) << " step " << k << ": on body " << on_body.transpose()
                                    << ", on fluid " << on_fluid.transpose());
      CHECK(on_body.norm() > 1e-6 * scale);  // the body is being pushed
      CHECK((on_body + on_fluid).norm() < 1e-12 * scale);
    }
  }
}

TEST_CASE("a body whose markers would overlap the fluid is refused when asked", "[fsi][input]") {
  sph::FluidParams f;
  f.c0 = 5.0;
  sph::SolverSettings st;
  st.dx = 0.01;
  st.domain.lo = Vec3::Zero();
  st.domain.hi = Vec3::Constant(0.2);
  fsi::WorldDef wd;
  wd.fluid = f;
  wd.solver = st;
  fsi::World world(wd);
  world.add_fluid({.lo = Vec3::Zero(), .hi = Vec3::Constant(0.2)});
  fsi::BodyDef d;
  d.name = "intruder";
  d.density = 500.0;
  d.position = Vec3::Constant(0.1);
  d.remove_overlap = false;
  REQUIRE_THROWS_AS(world.add_body(d), fsi::InputError);
  REQUIRE_THROWS_WITH(world.add_body(d), Contains("body 'intruder' overlaps fluid particle") &&
                                             Contains(" m inside its surface: fluid must start outside the body"));
  d.remove_overlap = true;
  const std::size_t before = world.fluid_count();
  world.add_body(d);
  const sph::FluidSystem& fluid = world.fluid_system();
  // A 0.1 m cube on the fluid lattice: its 10^3 particles go, and none outside it.
  CHECK(before - fluid.fluid_count() == 1000);
}

TEST_CASE("a kinematic cylinder rotating in fluid: markers move at w x r and the torque opposes",
          "[fsi][kinematic]") {
  sph::FluidParams f;
  f.nu = 1e-4;
  f.c0 = 5.0;
  sph::SolverSettings st;
  st.dx = 0.01;
  st.threads = 2;
  st.domain.lo = Vec3::Zero();
  st.domain.hi = Vec3(0.3, 0.3, 0.06);
  st.domain.periodic = {true, true, true};
  // A sealed periodic box at p = 0 without a free surface: the rotor's acoustic noise of either
  // sign acts on its markers (with the fluid's tension dropped against them, the noise is
  // rectified into a tilt of the torque).
  st.wall_tension = true;
  fsi::WorldDef wd;
  wd.gravity = Vec3::Zero();
  fsi::World w(std::make_unique<sph::FluidSystem>(f, st), wd);
  sph::FluidSystem& fluid = w.fluid_system();
  fluid.add_fluid_box(st.domain.lo, st.domain.hi);
  fsi::BodyDef d;
  d.name = "rotor";
  d.shape = ShapeKind::Cylinder;
  d.motion = rigid::Motion::Kinematic;
  d.radius = 0.06;
  d.half_height = 0.03;  // spans the periodic height: a 2D rotor
  d.position = Vec3(0.15, 0.15, 0.03);
  const fsi::BodyId b = w.add_body(d);
  rigid::RigidWorld& world = w.rigid_world();
  const rigid::BodyId id = w.rigid_id(b);
  const double omega = 2.0;  // rad/s about z
  double worst = 0.0;
  Vec3 torque = Vec3::Zero();
  for (int k = 0; k < 200; ++k) {
    const double t_next = fluid.time() + fluid.next_dt();
    rigid::BodyState s;
    s.position = d.position;
    s.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(omega * t_next, Vec3::UnitZ()));
    s.angular_velocity = Vec3(0, 0, omega);
    world.set_kinematic_state(id, s);
    w.step();
    // Bullet derives a kinematic body's velocities from the change of its pose over the step,
    // so its angular velocity is omega to ~1e-9; the markers must move at exactly w x r with
    // the body's own w.
    const rigid::BodyState now = world.state(id);
    CHECK((now.angular_velocity - Vec3(0, 0, omega)).norm() < 1e-7 * omega);
    const auto& ps = fluid.particles();
    for (std::size_t i = 0; i < ps.size(); ++i) {
      if (ps.kind[i] != sph::Kind::Body) continue;
      const Vec3 r = ps.pos[i] - now.position;
      worst = std::max(worst, (ps.vel[i] - now.angular_velocity.cross(r)).norm());
    }
    torque = w.fluid_torque(b);
  }
  INFO("torque " << torque.transpose() << " N m after " << fluid.time() << " s");
  CHECK(worst < 1e-14);         // v = w x r exactly (to round-off: |v| ~ 0.1 m/s)
  CHECK(torque.z() < 0.0);      // the fluid brakes the rotor
  CHECK(std::abs(torque.z()) > 10.0 * std::hypot(torque.x(), torque.y()));
  CHECK(w.marker_count(b) > 0);
}

TEST_CASE("fluid plus a free body keep their total momentum over 1000 steps of varying length",
          "[fsi][momentum]") {
  // The coupled leapfrog (fsi/coupling.hpp) gives fluid and body equal and opposite impulses in
  // every step, also when the adaptive step changes length.
  for (auto approach : {sph::BceApproach::Projection, sph::BceApproach::Adami}) {
    auto s = periodic_push(approach, 2, 0.0);
    const double m_body = s.world->rigid_world().mass(s.world->rigid_id(s.body));
    const auto total = [&] {
      return Vec3(s.fluid->fluid_momentum() + m_body * s.world->body_state(s.body).velocity);
    };
    const Vec3 P0 = total();
    double worst_pair = 0.0, dt_min = 1e9, dt_max = 0.0;
    for (int k = 0; k < 1000; ++k) {
      const double dt = s.world->step();
      dt_min = std::min(dt_min, dt);
      dt_max = std::max(dt_max, dt);
      const auto [on_fluid, scale] = force_on_fluid(*s.fluid);
      worst_pair = std::max(worst_pair, (s.world->fluid_force(s.body) + on_fluid).norm() / scale);
    }
    const Vec3 v_body = s.world->body_state(s.body).velocity;
    const double drift = (total() - P0).norm() / P0.norm();
    INFO(sph::to_string(approach) << ": momentum drift " << drift << " of " << P0.norm()
                                  << " kg m/s; body at " << v_body.transpose() << " m/s; dt "
                                  << dt_min << " .. " << dt_max << " s; pair " << worst_pair);
    CHECK(v_body.x() > 0.01);        // the fluid has pushed the body along
    CHECK(dt_max > dt_min * 1.001);  // the steps did change length
    CHECK(worst_pair < 1e-12);
    CHECK(drift < 1e-6);
  }
}
TEST_CASE("small curved bodies keep their markers apart at every size", "[fsi][markers]") {
  // Radii and half-heights swept through every fraction of a spacing from 0.3 to 4 dx. A size
  // just over a whole number of spacings leaves a core inside the last layer that is only just
  // over half a spacing deep; its centre or axis markers stood 0.50-0.55 dx from the layer
  // before they were taken out, and a ring of two of radius 0.25-0.3 dx put its pair 0.5-0.6 dx
  // apart.
  const double dx = 0.01;
  int shapes = 0;
  for (ShapeKind kind : {ShapeKind::Sphere, ShapeKind::Cylinder, ShapeKind::Capsule})
    for (int ia = 6; ia <= 80; ++ia)
      for (double b : {0.3, 0.55, 1.02, 1.3, 2.05, 2.5, 3.6}) {
        if (kind == ShapeKind::Sphere && b != 0.3) continue;
        BodyDesc s;
        s.shape = kind;
        s.radius = 0.05 * ia * dx;
        s.half_height = b * dx;
        const auto m = fsi::sample_markers(s, dx, 3);
        double closest = 1.0;
        for (std::size_t i = 0; i < m.pos.size(); ++i)
          for (std::size_t j = i + 1; j < m.pos.size(); ++j) closest = std::min(closest, (m.pos[i] - m.pos[j]).norm());
        const double volume = m.pos.size() * dx * dx * dx / shell_volume(s, 3 * dx);
        INFO("shape " << int(kind) << ", radius " << s.radius / dx << " dx, half height " << b << " dx: "
                      << m.pos.size() << " markers, closest pair " << closest / dx << " dx, volume "
                      << volume << " of the shell's");
        CHECK(closest >= (0.6 - 1e-9) * dx);
        CHECK(mirror_mismatch(m.pos) < 1e-12 * dx);
        // Bodies at least two spacings in radius and half-height keep their volume within 15%
        // (0.87-1.13 over the sweep; the shell test holds larger ones within 6%).
        if (s.radius >= 2.0 * dx && (kind == ShapeKind::Sphere || b >= 2.0)) CHECK(std::abs(volume - 1.0) < 0.15);
        ++shapes;
      }
  CHECK(shapes == 75 * (1 + 7 + 7));
}

TEST_CASE("the backstop hands a free body the momentum it takes from fluid inside it", "[fsi][momentum][backstop]") {
  // A free body 10 dx across (a box, a sphere, a cylinder lying along y) at rest without
  // gravity; a lone fluid particle 0.4 dx inside its -x side, moving in at 2 m/s. With the
  // backstop it goes no deeper than a step's drift past the first marker layer's plane (dx/2
  // deep), and the momentum it loses moves the body: fluid and body keep their total momentum.
  // Without, it goes deeper before the markers' pressure turns it back.
  for (const ShapeKind kind : {ShapeKind::Box, ShapeKind::Sphere, ShapeKind::Cylinder}) {
    std::array<double, 2> deepest_of{};
    Vec3 V_one_thread = Vec3::Zero();
    for (const auto& [backstop, threads] : {std::pair{false, 2}, std::pair{true, 1}, std::pair{true, 2}}) {
      sph::FluidParams f;
      f.c0 = 10.0;
      sph::SolverSettings st;
      st.dx = 0.01;
      st.fixed_dt = 2e-4;
      st.artificial_viscosity = 0.0;
      st.wall_backstop = backstop;
      st.max_lost_fraction = 1.0;
      st.threads = threads;
      st.domain.lo = Vec3::Zero();
      st.domain.hi = Vec3::Constant(0.3);
      fsi::WorldDef wd;
      wd.fluid = f;
      wd.solver = st;
      wd.gravity = Vec3::Zero();
      fsi::World world(wd);
      world.add_fluid({.lo = Vec3::Zero(), .hi = Vec3::Constant(0.02)});  // far off, at rest
      fsi::BodyDef d;
      d.name = "body";
      d.shape = kind;
      d.half_extents = Vec3::Constant(0.05);
      d.radius = 0.05;
      d.half_height = 0.05;
      d.density = 500.0;
      d.position = Vec3::Constant(0.15);
      if (kind == ShapeKind::Cylinder)  // its axis along y: the particle meets its curved side
        d.orientation = rigid::Quat(Eigen::AngleAxisd(std::numbers::pi / 2, Vec3::UnitX()));
      const fsi::BodyId body = world.add_body(d);
      rigid::BodyDesc shape;
      shape.shape = kind;
      shape.half_extents = d.half_extents;
      shape.radius = d.radius;
      shape.half_height = d.half_height;
      const auto depth = [&](const Vec3& x) {
        const fsi::BodyState b = world.body_state(body);
        return -fsi::signed_distance(shape, b.orientation.conjugate() * (x - b.position));
      };
      const Vec3 x0(0.1 + 0.4 * st.dx, 0.152, 0.147);
      world.fluid_system().add_fluid(x0, Vec3(2.0, 0, 0), 1000.0);
      const double M = world.rigid_world().mass(world.rigid_id(body));
      const auto total = [&] { return Vec3(world.fluid_system().fluid_momentum() + M * world.body_state(body).velocity); };
      const Vec3 P0 = total();
      double deepest = depth(x0);
      for (int k = 0; k < 20; ++k) {
        world.step();
        const auto& ps = world.fluid_system().particles();
        for (std::size_t i = 0; i < ps.size(); ++i)
          if (ps.kind[i] == sph::Kind::Fluid && ps.pos[i].x() > 0.05) deepest = std::max(deepest, depth(ps.pos[i]));
      }
      const Vec3 V = world.body_state(body).velocity;
      const double m_in = 1000.0 * std::pow(st.dx, 3);
      INFO("shape " << static_cast<int>(kind) << ", backstop " << backstop << ": deepest " << deepest / st.dx << " dx; body at "
                                  << V.transpose() << " m/s; momentum " << P0.transpose() << " -> "
                                  << total().transpose() << "; turned " << world.fluid_system().backstopped());
      CHECK((total() - P0).norm() < 1e-3 * m_in * 2.0);
      CHECK(V.x() > 0.5 * m_in * 2.0 / M);  // most of the particle's momentum went to the body
      if (backstop) {
        CHECK(deepest <= 0.5 * st.dx + 2e-4 * 2.0);
        CHECK(world.fluid_system().backstopped() > 0);
      }
      deepest_of[backstop] = deepest;
      if (backstop && threads == 1) V_one_thread = V;
      if (backstop && threads == 2) CHECK(V == V_one_thread);  // the same bits on one thread and two
    }
    CHECK(deepest_of[0] > deepest_of[1] + 0.1 * 0.01);
  }
}

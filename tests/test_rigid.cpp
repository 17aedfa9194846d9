// The Bullet layer: exact mass properties, one Bullet step per call, forces, contact, and
// attaching to a world the user owns.
#include <catch2/catch.hpp>
#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "rigid/rigid_world.hpp"

using Catch::Contains;
using rigid::BodyDesc;
using rigid::ShapeKind;
using rigid::Vec3;

namespace {

// Volume and principal inertia per unit mass by counting lattice cells inside the shape: an
// independent check of the closed forms.
rigid::MassProperties by_lattice(const BodyDesc& d, int n) {
  const double R = d.shape == ShapeKind::Box ? d.half_extents.maxCoeff()
                                             : d.radius + d.half_height;
  const double h = 2.0 * R / n, dv = h * h * h;
  double vol = 0.0;
  Vec3 I = Vec3::Zero();
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        const Vec3 x = Vec3(-R, -R, -R) + h * Vec3(i + 0.5, j + 0.5, k + 0.5);
        bool in = false;
        const double rho2 = x.x() * x.x() + x.y() * x.y();
        switch (d.shape) {
          case ShapeKind::Box: in = (x.cwiseAbs() - d.half_extents).maxCoeff() <= 0.0; break;
          case ShapeKind::Sphere: in = x.norm() <= d.radius; break;
          case ShapeKind::Cylinder: in = rho2 <= d.radius * d.radius && std::abs(x.z()) <= d.half_height; break;
          case ShapeKind::Capsule: {
            const double zc = std::clamp(x.z(), -d.half_height, d.half_height);
            in = (x - Vec3(0, 0, zc)).norm() <= d.radius;
            break;
          }
          case ShapeKind::ConvexHull:
          case ShapeKind::Mesh: break;  // test_mesh.cpp
        }
        if (!in) continue;
        vol += dv;
        I += dv * Vec3(x.y() * x.y() + x.z() * x.z(), x.x() * x.x() + x.z() * x.z(), rho2);
      }
  return {vol, I / vol};
}

}  // namespace

TEST_CASE("mass properties of box, sphere, cylinder and capsule match lattice integration",
          "[rigid]") {
  BodyDesc box;
  box.shape = ShapeKind::Box;
  box.half_extents = Vec3(0.03, 0.05, 0.02);
  BodyDesc sphere;
  sphere.shape = ShapeKind::Sphere;
  sphere.radius = 0.04;
  BodyDesc cyl;
  cyl.shape = ShapeKind::Cylinder;
  cyl.radius = 0.03;
  cyl.half_height = 0.05;
  BodyDesc cap;
  cap.shape = ShapeKind::Capsule;
  cap.radius = 0.02;
  cap.half_height = 0.03;
  for (const BodyDesc& d : {box, sphere, cyl, cap}) {
    const auto exact = rigid::mass_properties(d);
    const auto num = by_lattice(d, 160);
    INFO("shape " << int(d.shape));
    CHECK(num.volume == Approx(exact.volume).epsilon(0.01));
    for (int k = 0; k < 3; ++k) CHECK(num.inertia_per_mass[k] == Approx(exact.inertia_per_mass[k]).epsilon(0.01));
  }
}

TEST_CASE("one Bullet step per call: free fall follows semi-implicit Euler exactly", "[rigid]") {
  rigid::RigidWorld world(Vec3(0, 0, -9.81));
  BodyDesc d;
  d.shape = ShapeKind::Sphere;
  d.radius = 0.01;
  d.density = 2000.0;
  d.position = Vec3(0, 0, 1.0);
  const auto b = world.add_body(d);
  CHECK(world.mass(b) == Approx(2000.0 * 4.0 / 3.0 * std::numbers::pi * 1e-6).epsilon(1e-12));
  const double dt = 1e-3;
  const int n = 500;
  for (int i = 0; i < n; ++i) world.step(dt);
  const auto s = world.state(b);
  // One substep per call: v = -g n dt exactly (to round-off), z = z0 - g dt^2 n (n + 1) / 2.
  CHECK(s.velocity.z() == Approx(-9.81 * n * dt).epsilon(1e-12));
  CHECK(s.position.z() == Approx(1.0 - 9.81 * dt * dt * n * (n + 1) / 2.0).epsilon(1e-12));
  CHECK(world.time() == Approx(n * dt).epsilon(1e-12));
}

TEST_CASE("an applied force balancing gravity keeps a body at rest", "[rigid]") {
  rigid::RigidWorld world(Vec3(0, 0, -9.81));
  BodyDesc d;
  d.shape = ShapeKind::Box;
  d.half_extents = Vec3(0.05, 0.02, 0.01);
  d.density = 500.0;
  d.position = Vec3(0.1, 0.2, 0.3);
  const auto b = world.add_body(d);
  for (int i = 0; i < 1000; ++i) {
    world.apply(b, Vec3(0, 0, 9.81 * world.mass(b)), Vec3::Zero());
    world.step(1e-3);
  }
  CHECK(world.state(b).velocity.norm() < 1e-12);
  CHECK((world.state(b).position - d.position).norm() < 1e-12);
  // A torque about z spins it up at T / I_zz.
  const double Izz = world.mass(b) * (0.05 * 0.05 + 0.02 * 0.02) / 3.0;
  for (int i = 0; i < 100; ++i) {
    world.apply(b, Vec3(0, 0, 9.81 * world.mass(b)), Vec3(0, 0, 1e-3));
    world.step(1e-3);
  }
  CHECK(world.state(b).angular_velocity.z() == Approx(1e-3 / Izz * 0.1).epsilon(1e-6));
}

TEST_CASE("a sphere comes to rest on a static floor through contact", "[rigid]") {
  rigid::RigidWorld world(Vec3(0, 0, -9.81));
  BodyDesc floor;
  floor.name = "floor";
  floor.shape = ShapeKind::Box;
  floor.motion = rigid::Motion::Static;
  floor.half_extents = Vec3(0.5, 0.5, 0.05);
  floor.position = Vec3(0, 0, -0.05);  // top at z = 0
  world.add_body(floor);
  BodyDesc ball;
  ball.shape = ShapeKind::Sphere;
  ball.radius = 0.02;
  ball.density = 2000.0;
  ball.position = Vec3(0, 0, 0.1);
  const auto b = world.add_body(ball);
  for (int i = 0; i < 2000; ++i) world.step(1e-3);
  const auto s = world.state(b);
  // Resting on the floor: the centre one radius above it, within a millimetre (margins and
  // Bullet's allowed penetration), and still.
  CHECK(s.position.z() == Approx(0.02).margin(1e-3));
  CHECK(s.velocity.norm() < 1e-3);
}

TEST_CASE("attaching to a user's world leaves the user's world and bodies alone", "[rigid]") {
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher(&config);
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btDiscreteDynamicsWorld user_world(&dispatcher, &broadphase, &solver, &config);
  user_world.setGravity(btVector3(0, 0, -9.81));
  btSphereShape shape(0.05);
  btDefaultMotionState motion(btTransform(btQuaternion::getIdentity(), btVector3(0, 0, 1)));
  btVector3 inertia;
  shape.calculateLocalInertia(1.0, inertia);
  btRigidBody user_body(btRigidBody::btRigidBodyConstructionInfo(1.0, &motion, &shape, inertia));
  user_world.addRigidBody(&user_body);
  {
    rigid::RigidWorld world(&user_world);
    const auto b = world.adopt(&user_body, "user ball");
    BodyDesc d;
    d.shape = ShapeKind::Box;
    d.half_extents = Vec3::Constant(0.01);
    d.density = 1000.0;
    d.position = Vec3(1, 0, 0);
    world.add_body(d);
    CHECK(user_world.getNumCollisionObjects() == 2);
    world.step(0.01);
    CHECK(world.state(b).velocity.z() == Approx(-0.0981).epsilon(1e-12));
  }
  // Our own body is gone with our world; the user's body stays in the user's world.
  CHECK(user_world.getNumCollisionObjects() == 1);
  CHECK(user_world.getCollisionObjectArray()[0] == &user_body);
  user_world.removeRigidBody(&user_body);
}

TEST_CASE("bad bodies are refused naming the body and the value", "[rigid][input]") {
  rigid::RigidWorld world;
  BodyDesc d;
  d.name = "crate";
  d.density = -3.0;
  REQUIRE_THROWS_WITH(world.add_body(d), Contains("body 'crate' density must be > 0 (got -3)"));
  d.density = 0.0;
  d.mass = -1.0;
  REQUIRE_THROWS_WITH(world.add_body(d), Contains("body 'crate' mass must be > 0 (got -1)"));
  d.mass = 1.0;
  d.half_extents.y() = 0.0;
  REQUIRE_THROWS_WITH(world.add_body(d), Contains("body 'crate' half_extents.y must be > 0 (got 0)"));
  REQUIRE_THROWS_WITH(world.state(rigid::BodyId{7}), Contains("body handle 7"));
  REQUIRE_THROWS_WITH(world.step(0.0), Contains("dt must be > 0"));
}

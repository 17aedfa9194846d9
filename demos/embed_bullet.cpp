// Embedding: game or engineering code that already owns a Bullet world adds water to it.
//
// Everything above the "fluid" marker is ordinary Bullet code of the user's; the fluid takes
// a dozen lines. A crate of half the density of water is dropped into a tank of water and
// floats; the program prints its draft and exits non-zero if it is not the Archimedes draft
// within 5% (this program is run by the test suite).
//
//   embed_bullet [--threads N] [--end-time T] [--tolerance F]
//
// F (0.05) is the accepted relative error of the draft. The crate starts 30% short of its draft
// and settles in about a second; a shorter run with a wider F (the installed-package test: 0.2 s,
// 0.2) still checks that the fluid, not the tank's floor, holds the crate up.
#include <btBulletDynamicsCommon.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>

#include "fsi/world.hpp"

namespace {

// A number on the command line, read whole ("--end-time 1s" is refused, not read as 1).
double number_arg(const char* option, const char* value) {
  char* end = nullptr;
  const double x = std::strtod(value, &end);
  if (end == value || *end != '\0' || !std::isfinite(x)) {
    std::fprintf(stderr, "embed_bullet: %s needs a finite number, got '%s'\n", option, value);
    std::exit(2);
  }
  return x;
}

}  // namespace

int main(int argc, char** argv) {
  int threads = 0;
  double t_end = 1.0;
  double tolerance = 0.05;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a != "--threads" && a != "--end-time" && a != "--tolerance") {
      std::fprintf(stderr, "embed_bullet: unknown argument '%s' (expected --threads N, --end-time T, --tolerance F)\n", argv[i]);
      return 2;
    }
    if (i + 1 >= argc) {
      std::fprintf(stderr, "embed_bullet: %s needs a value\n", argv[i]);
      return 2;
    }
    const double v = number_arg(argv[i], argv[i + 1]);
    ++i;
    if (a == "--threads") {
      if (v != std::floor(v) || v < 0 || v > 1024) {
        std::fprintf(stderr, "embed_bullet: --threads needs a whole number from 0 to 1024, got '%s'\n", argv[i]);
        return 2;
      }
      threads = static_cast<int>(v);
    } else if (a == "--end-time") {
      if (!(v >= 0.0)) {  // 0: the scene is set up and checked, not run
        std::fprintf(stderr, "embed_bullet: --end-time needs a time of at least 0 s, got '%s'\n", argv[i]);
        return 2;
      }
      t_end = v;
    } else {
      if (!(v > 0.0)) {
        std::fprintf(stderr, "embed_bullet: --tolerance needs a fraction above 0, got '%s'\n", argv[i]);
        return 2;
      }
      tolerance = v;
    }
  }

  // ---- The user's Bullet world (double-precision Bullet) and a crate of theirs. ----
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher(&config);
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btDiscreteDynamicsWorld world(&dispatcher, &broadphase, &solver, &config);
  world.setGravity(btVector3(0, 0, -9.81));

  const double half = 0.03, crate_density = 500.0;  // a 6 cm cube, half as dense as water
  btBoxShape crate_shape(btVector3(half, half, half));
  crate_shape.setMargin(0.001);
  const double crate_mass = crate_density * 8 * half * half * half;
  btVector3 inertia;
  crate_shape.calculateLocalInertia(crate_mass, inertia);
  // Dropped from 1 cm above where it floats (its centre at the water line).
  btDefaultMotionState crate_motion(btTransform(btQuaternion::getIdentity(), btVector3(0.1, 0.1, 0.11)));
  btRigidBody crate(btRigidBody::btRigidBodyConstructionInfo(crate_mass, &crate_motion, &crate_shape, inertia));
  world.addRigidBody(&crate);

  // ---- fluid: water in a 0.2 m tank, 0.1 m deep, on the user's world. ----
  fsi::WorldDef def;
  def.bullet_world = &world;                  // ours to use, the user's to own
  def.fluid.c0 = 10.0 * std::sqrt(9.81 * 0.1);  // water otherwise: 1000 kg/m^3, 1e-6 m^2/s
  def.solver.dx = 0.01;
  def.solver.artificial_viscosity = 0.1;  // damps the sloshing so the crate settles quickly
  def.solver.shepard_every = 20;
  def.solver.threads = threads;
  def.solver.domain = {{-0.05, -0.05, -0.05}, {0.25, 0.25, 0.25}};
  fsi::World fluid(def);
  fluid.add_fluid({.lo = {0, 0, 0}, .hi = {0.2, 0.2, 0.1}});  // at rest, hydrostatic
  fluid.add_wall({.type = fsi::WallType::Tank, .lo = {0, 0, 0}, .hi = {0.2, 0.2, 0.15}});
  const fsi::BodyId box = fluid.add_body(fsi::BulletBodyDef{.body = &crate, .name = "crate"});
  fluid.advance_to(t_end);
  // ---- end of the fluid part ----

  const fsi::BodyState s = fluid.body_state(box);
  // The fluid the crate displaced at the start was removed, so the surface is at about 0.1 m
  // plus the rise from the crate's submerged volume over the tank's area.
  const double expected = crate_density / 1000.0 * 2 * half;  // Archimedes draft
  const double removed = fluid.fluid_removed_by_bodies() * std::pow(def.solver.dx, 3);
  const double surface = 0.1 - removed / (0.2 * 0.2) + expected * 4 * half * half / (0.2 * 0.2);
  const double draft = surface - (s.position.z() - half);
  std::printf("crate at (%.4f, %.4f, %.4f) m after %.2f s: draft %.4f m, Archimedes %.4f m "
              "(error %.1f%%), speed %.4f m/s\n",
              s.position.x(), s.position.y(), s.position.z(), fluid.time(), draft, expected,
              100.0 * (draft - expected) / expected, s.velocity.norm());
  world.removeRigidBody(&crate);
  return std::abs(draft - expected) < tolerance * expected ? 0 : 1;
}

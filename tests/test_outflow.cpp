// Outflow instead of abort (solver.out_of_domain): a fluid particle that leaves the domain, runs
// away above the speed limit or leaves the density band is removed and counted, and the run goes
// on; a run that loses more than max_lost_fraction of its fluid stops with a clear message.
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "scenes.hpp"

using Catch::Matchers::Contains;

namespace {

// The first fluid particle of the top layer of the small dam break.
std::size_t top_particle(const sph::FluidSystem& sys) {
  const auto& ps = sys.particles();
  for (std::size_t i = 0; i < ps.size(); ++i)
    if (ps.kind[i] == sph::Kind::Fluid && ps.pos[i].z() > 0.19) return i;
  FAIL("no top-layer particle");
  return 0;
}

}  // namespace

TEST_CASE("particles thrown out of the domain are removed, counted, and the run goes on",
          "[outflow]") {
  auto sys = test_scenes::thrown_droplets(2, 3);
  const std::size_t n0 = sys->fluid_count();
  const auto& ps = sys->particles();
  std::vector<std::int64_t> ids;
  for (std::size_t i = 0; i < ps.size(); ++i)
    if (ps.vel[i].z() > 1.0) ids.push_back(ps.id[i]);
  REQUIRE(ids.size() == 3);
  std::vector<std::int64_t> removal_steps;
  for (int s = 0; s < 300; ++s) {
    sys->step();
    if (sys->removed_last_step() > 0) removal_steps.push_back(sys->step_count());
  }
  const std::size_t removed = sys->removed_total();
  INFO("removed " << removed << " at " << removal_steps.size() << " steps");
  CHECK(removed >= 3);
  CHECK(removed <= 10);                // the thrown ones and a few they dragged along
  CHECK(removal_steps.size() >= 2);    // at different steps, the run going on between
  CHECK(sys->removed_by_reason()[sph::kOutOfDomain] == removed);
  CHECK(sys->fluid_count() == n0 - removed);
  for (auto id : ids) CHECK(std::find(ps.id.begin(), ps.id.end(), id) == ps.id.end());
  // The others keep their mass exactly, and the block settles with the lists rebuilt.
  CHECK(sys->fluid_mass() == Approx((1000.0 - removed) * 1e-3).epsilon(1e-12));
  CHECK(sys->max_fluid_speed() < 5.0);
}

TEST_CASE("a runaway particle is removed as too fast, or stops the run with \"stop\"",
          "[outflow][input]") {
  for (auto policy : {sph::OutflowPolicy::Remove, sph::OutflowPolicy::Stop}) {
    DYNAMIC_SECTION(sph::to_string(policy)) {
      auto sys2 = test_scenes::small_dam_break(2, sph::BceApproach::Adami,
                                               sph::DensityDiffusion::None,
                                               [&](sph::SolverSettings& s) { s.out_of_domain = policy; });
      sys2->step();
      auto& ps = sys2->particles();
      const std::size_t victim = top_particle(*sys2);
      ps.vel[victim] = sph::Vec3(30.0, 0.0, 0.0);  // above c0 = 20 m/s
      if (policy == sph::OutflowPolicy::Stop) {
        REQUIRE_THROWS_WITH(sys2->step(), Contains("step 2") && Contains("runs away"));
      } else {
        sys2->step();
        CHECK(sys2->removed_by_reason()[sph::kTooFast] == 1);
        CHECK(sys2->removed_total() == 1);
        CHECK(sys2->max_fluid_speed() < 5.0);
      }
    }
  }
}

TEST_CASE("a particle whose density leaves the band is removed", "[outflow]") {
  auto sys = test_scenes::small_dam_break(1, sph::BceApproach::Adami);
  sys->step();
  auto& ps = sys->particles();
  const std::size_t victim = top_particle(*sys);
  ps.rho[victim] = 2.5 * sys->fluid().rho0;  // above density_max = 2 rho0
  sys->step();
  CHECK(sys->removed_by_reason()[sph::kDensityOutOfBand] == 1);
  CHECK(sys->removed_total() == 1);
}

TEST_CASE("a run that loses more than max_lost_fraction of its fluid stops", "[outflow][input]") {
  sph::FluidParams f;
  f.c0 = 20.0;
  sph::SolverSettings s;
  s.dx = 0.01;
  s.threads = 1;
  s.domain.lo = sph::Vec3(-0.1, -0.1, -0.1);
  s.domain.hi = sph::Vec3(0.2, 0.2, 0.15);
  sph::FluidSystem sys(f, s);
  sys.add_fluid_box(sph::Vec3(0, 0, 0), sph::Vec3(0.1, 0.1, 0.1), sph::Vec3(0, 0, 2));
  try {
    sys.advance_to(1.0);
    FAIL("the run did not stop");
  } catch (const sph::StateError& e) {
    const std::string msg = e.what();
    INFO(msg);
    CHECK_THAT(msg, Contains("fluid particles have been removed") && Contains("of 1000") &&
                        Contains("solver.max_lost_fraction = 0.05") && Contains("out_of_domain"));
  }
  // The first layer (100 particles, 10%) leaves in one step: the run stopped at the first loss
  // past 5%, after the top layer reached z = 0.15 m, 0.05 m away, at 2 m/s.
  CHECK(sys.time() == Approx(0.0275).margin(0.003));
  CHECK(sys.removed_total() > 50);
}

TEST_CASE("outflow settings out of range are refused naming the field", "[outflow][input]") {
  sph::FluidParams f;
  f.c0 = 20.0;
  sph::SolverSettings s;
  s.dx = 0.01;
  s.domain.hi = sph::Vec3::Constant(1.0);
  auto with = [&](auto change) {
    sph::SolverSettings t = s;
    change(t);
    return t;
  };
  REQUIRE_THROWS_WITH(sph::FluidSystem(f, with([](auto& t) { t.density_min = 1.2; })),
                      Contains("SolverSettings::density_min must be in [0, 1), got 1.2"));
  REQUIRE_THROWS_WITH(sph::FluidSystem(f, with([](auto& t) { t.density_max = 0.9; })),
                      Contains("SolverSettings::density_max must be > 1, got 0.9"));
  REQUIRE_THROWS_WITH(sph::FluidSystem(f, with([](auto& t) { t.max_lost_fraction = 2; })),
                      Contains("SolverSettings::max_lost_fraction must be in [0, 1], got 2"));
  REQUIRE_THROWS_WITH(sph::FluidSystem(f, with([](auto& t) { t.diffusion_delta = -1; })),
                      Contains("SolverSettings::diffusion_delta must be >= 0, got -1"));
  REQUIRE_THROWS_WITH(sph::density_diffusion_from_string("delta"),
                      Contains("\"auto\", \"none\", \"molteni\" or \"fourtakas\", got \"delta\""));
}

TEST_CASE("a wall's solid: depth and direction past its faces, edges and corners", "[outflow][backstop]") {
  // The wall backstop's geometry (sph::solid_depth): a tank's shell, open at the top, and a
  // solid box, each 3 cm thick.
  const std::array<bool, 3> none{false, false, false};
  sph::SolidBox tank;
  tank.lo = sph::Vec3::Zero();
  tank.hi = sph::Vec3::Constant(1.0);
  tank.fluid_inside = true;
  tank.faces = {true, true, true, true, true, false};
  tank.thickness = 0.03;
  tank.group = 0;
  sph::Vec3 into;
  CHECK(sph::solid_depth(tank, none, sph::Vec3(0.5, 0.5, -0.007), into) == Approx(0.007));
  CHECK((into - sph::Vec3(0, 0, -1)).norm() < 1e-15);
  // Past an edge: the depth along the worst axis (the markers fill the edge), the direction
  // from the fluid region's nearest point.
  CHECK(sph::solid_depth(tank, none, sph::Vec3(-0.005, -0.01, 0.5), into) == Approx(0.01));
  CHECK(into == sph::Vec3(-1, -1, 0));  // deeper along both axes it lies beyond
  // Nearer the outer skin (spilled fluid outside): deeper is towards the fluid region; nearer
  // the rim of the open top: deeper is down.
  CHECK(sph::solid_depth(tank, none, sph::Vec3(-0.025, 0.5, 0.5), into) == Approx(0.005));
  CHECK(into == sph::Vec3(1, 0, 0));
  CHECK(sph::solid_depth(tank, none, sph::Vec3(-0.012, 0.5, 0.996), into) == Approx(0.004));
  CHECK(into == sph::Vec3(0, 0, -1));
  CHECK(sph::solid_depth(tank, none, sph::Vec3(0.5, 0.5, 0.5), into) == 0.0);     // in the fluid
  CHECK(sph::solid_depth(tank, none, sph::Vec3(-0.01, 0.5, 1.02), into) == 0.0);  // over the open top
  CHECK(sph::solid_depth(tank, none, sph::Vec3(0.5, 0.5, -0.031), into) == 0.0);  // beyond the shell
  // Along a periodic axis the tank has no walls.
  CHECK(sph::solid_depth(tank, {true, false, false}, sph::Vec3(-0.01, 0.5, 0.5), into) == 0.0);
  sph::SolidBox box;
  box.lo = sph::Vec3::Constant(0.4);
  box.hi = sph::Vec3::Constant(0.6);
  box.faces.fill(true);
  box.thickness = 0.03;
  box.group = 0;
  CHECK(sph::solid_depth(box, none, sph::Vec3(0.41, 0.5, 0.45), into) == Approx(0.01));
  CHECK(into == sph::Vec3(1, 0, 0));
  CHECK(sph::solid_depth(box, none, sph::Vec3(0.5, 0.59, 0.5), into) == Approx(0.01));
  CHECK(into == sph::Vec3(0, -1, 0));
  CHECK(sph::solid_depth(box, none, sph::Vec3(0.39, 0.5, 0.5), into) == 0.0);  // outside
  // Standing on a floor (its -z face buried): near the foot the nearest face is the side.
  std::array<bool, 6> floor{};
  floor[4] = true;
  CHECK(sph::solid_depth(box, none, sph::Vec3(0.41, 0.5, 0.403), into, floor) == Approx(0.01));
  CHECK(into == sph::Vec3(1, 0, 0));
  // Below its foot, in the seam down to the floor's first marker layer (seam 5 mm): the box's
  // too, measured from the side. (The leak study's n 40 obstacle: a particle slid in under the
  // foot and came up 0.58 dx inside.) Not past a face that is not buried, nor past the seam.
  CHECK(sph::solid_depth(box, none, sph::Vec3(0.41, 0.5, 0.397), into, floor) == 0.0);
  CHECK(sph::solid_depth(box, none, sph::Vec3(0.41, 0.5, 0.397), into, floor, 0.005) == Approx(0.01));
  CHECK(into == sph::Vec3(1, 0, 0));
  CHECK(sph::solid_depth(box, none, sph::Vec3(0.41, 0.5, 0.394), into, floor, 0.005) == 0.0);
  CHECK(sph::solid_depth(box, none, sph::Vec3(0.41, 0.5, 0.603), into, floor, 0.005) == 0.0);
  // A plane wall's slab, its face at z = 0.6 marked only: nearer its free edge or its back,
  // the particle is left to the markers.
  sph::SolidBox slab = box;
  slab.faces = {false, false, false, false, false, true};
  CHECK(sph::solid_depth(slab, none, sph::Vec3(0.5, 0.5, 0.59), into) == Approx(0.01));
  CHECK(into == sph::Vec3(0, 0, -1));
  CHECK(sph::solid_depth(slab, none, sph::Vec3(0.405, 0.5, 0.58), into) == 0.0);
}

TEST_CASE("walls register the solids the backstop reads", "[outflow][backstop]") {
  // Each wall of sph/walls.hpp: its markers lie in its solid, and half a spacing and more
  // behind its fluid-facing surface is in it, deeper away from the fluid.
  sph::FluidParams f;
  f.c0 = 10.0;
  sph::SolverSettings st;
  st.dx = 0.01;
  st.domain.lo = sph::Vec3::Constant(-0.1);
  st.domain.hi = sph::Vec3::Constant(0.3);
  for (int kind = 0; kind < 8; ++kind) {
    sph::FluidSystem sys(f, st);
    sph::Vec3 probe, want;  // a point 0.7 dx behind the fluid-facing surface, and deeper's sign
    if (kind < 6) {  // plane walls, each axis and side, the plane at 0.05
      const int axis = kind / 2, side = kind % 2 == 0 ? 1 : -1;
      sph::add_plane_wall(sys, axis, side, 0.05, sph::Vec3::Zero(), sph::Vec3::Constant(0.1));
      probe = sph::Vec3::Constant(0.05);
      probe[axis] = 0.05 - side * 0.007;
      want = sph::Vec3::Zero();
      want[axis] = -side;
    } else if (kind == 6) {  // an open tank: the floor
      sph::add_tank(sys, sph::Vec3::Zero(), sph::Vec3::Constant(0.1), false);
      probe = sph::Vec3(0.05, 0.05, -0.007);
      want = sph::Vec3(0, 0, -1);
    } else {  // a solid box: its +x face
      sph::add_solid_box(sys, sph::Vec3::Zero(), sph::Vec3::Constant(0.1));
      probe = sph::Vec3(0.093, 0.05, 0.05);
      want = sph::Vec3(-1, 0, 0);
    }
    REQUIRE(sys.solids().size() == 1);
    const sph::SolidBox& s = sys.solids()[0];
    const auto& ps = sys.particles();
    long outside = 0;
    for (std::size_t i = 0; i < ps.size(); ++i) {
      const sph::Vec3& x = ps.pos[i];
      const bool in = s.fluid_inside ? !((x.array() > s.lo.array()).all() && (x.array() < s.hi.array()).all()) &&
                                           ((x.array() > (s.lo.array() - s.thickness)).all() &&
                                            (x.array() < (s.hi.array() + s.thickness)).all())
                                     : (x.array() > s.lo.array()).all() && (x.array() < s.hi.array()).all();
      outside += !in;
    }
    INFO("wall kind " << kind << ": " << ps.size() << " markers, " << outside << " outside its solid");
    CHECK(outside == 0);
    sph::Vec3 into;
    CHECK(sph::solid_depth(s, st.domain.periodic, probe, into) == Approx(0.007));
    CHECK(into == want);
  }
}

namespace {

// A lone weightless particle by an open tank 0.1 m wide, dx 0.01 m, without artificial
// viscosity, none of its loss stopping the run: the backstop's intruders below.
sph::FluidParams intruder_fluid() {
  sph::FluidParams f;
  f.c0 = 10.0;
  return f;
}
sph::SolverSettings intruder_settings(bool backstop) {
  sph::SolverSettings s;
  s.dx = 0.01;
  s.artificial_viscosity = 0.0;
  s.wall_backstop = backstop;
  s.max_lost_fraction = 1.0;
  s.domain.lo = sph::Vec3::Constant(-0.1);
  s.domain.hi = sph::Vec3::Constant(0.2);
  return s;
}

}  // namespace

TEST_CASE("the wall backstop stops a particle past the first marker layer from going deeper",
          "[outflow][backstop]") {
  // A weightless fluid particle 0.6 dx deep in the floor of a tank, moving down at 1 m/s,
  // without artificial viscosity: an intruder of the leak study (docs/VALIDATION.md, "the whole
  // product of the extremes"). Over its first ten steps: without the backstop it goes on down
  // at about 1 m/s; with it, past the first layer's plane (dx/2 deep), the part of its
  // velocity that takes it deeper is taken away before each drift, so it is never deeper than
  // it started.
  for (bool backstop : {false, true}) {
    const sph::SolverSettings s = intruder_settings(backstop);
    sph::FluidSystem sys(intruder_fluid(), s);
    sph::add_tank(sys, sph::Vec3::Zero(), sph::Vec3::Constant(0.1), false);
    const double z0 = -0.6 * s.dx;
    sys.add_fluid(sph::Vec3(0.055, 0.055, z0), sph::Vec3(0, 0, -1.0), 1000.0);
    REQUIRE(sys.solids().size() == 1);
    REQUIRE(sys.fluid_count() == 1);
    double lowest = z0, elapsed = 0.0;
    for (int k = 0; k < 10; ++k) {
      elapsed += sys.step();
      for (std::size_t i = 0; i < sys.particles().size(); ++i)
        if (sys.particles().kind[i] == sph::Kind::Fluid) lowest = std::min(lowest, sys.particles().pos[i].z());
    }
    INFO("backstop " << backstop << ": lowest " << lowest / s.dx << " dx after " << elapsed << " s, turned "
                     << sys.backstopped());
    REQUIRE(sys.fluid_count() == 1);  // not removed: it was there to be looked at
    if (backstop) {
      CHECK(lowest >= z0);
      CHECK(sys.backstopped() > 0);
    } else {
      CHECK(lowest < z0 - 0.5 * elapsed * 1.0);  // at least half its start speed kept, downwards
      CHECK(sys.backstopped() == 0);
    }
  }
}

TEST_CASE("the wall backstop holds a particle in the seam under a column's foot", "[outflow][backstop]") {
  // A solid column standing on the floor of a tank; a weightless particle in the seam between
  // the column's foot and the floor's first marker layer (z = -dx/4), 0.6 dx in from the
  // column's -x face, moving further in at 1 m/s. In the seam it is in neither solid's box, yet
  // between marker layers: the column's box reaches dx/2 past its buried foot, so it is held.
  const sph::SolverSettings s = intruder_settings(true);
  sph::FluidSystem sys(intruder_fluid(), s);
  sph::add_tank(sys, sph::Vec3::Zero(), sph::Vec3::Constant(0.1), false);
  sph::add_solid_box(sys, sph::Vec3(0.04, 0.03, 0.0), sph::Vec3(0.08, 0.07, 0.05));
  const double x0 = 0.04 + 0.6 * s.dx;
  sys.add_fluid(sph::Vec3(x0, 0.05, -0.25 * s.dx), sph::Vec3(1.0, 0, 0), 1000.0);
  REQUIRE(sys.solids().size() == 2);
  double furthest = x0, elapsed = 0.0;
  for (int k = 0; k < 10; ++k) {
    elapsed += sys.step();
    for (std::size_t i = 0; i < sys.particles().size(); ++i)
      if (sys.particles().kind[i] == sph::Kind::Fluid) furthest = std::max(furthest, sys.particles().pos[i].x());
  }
  INFO("furthest " << (furthest - 0.04) / s.dx << " dx in after " << elapsed << " s, turned " << sys.backstopped());
  REQUIRE(sys.fluid_count() == 1);
  CHECK(furthest <= x0);
  CHECK(sys.backstopped() > 0);
}

TEST_CASE("the wall backstop leaves fluid under an overhang alone", "[outflow][backstop]") {
  // A cap wider than the pedestal it stands on: the cap's bottom face is buried (its middle
  // rests on the pedestal), but under its overhang there is fluid, not solid. A particle there,
  // a quarter spacing under the cap and 0.6 dx in from its -x face, moving in at 1 m/s, keeps
  // going.
  const sph::SolverSettings s = intruder_settings(true);
  sph::FluidSystem sys(intruder_fluid(), s);
  sph::add_tank(sys, sph::Vec3::Zero(), sph::Vec3::Constant(0.1), false);
  sph::add_solid_box(sys, sph::Vec3(0.04, 0.03, 0.0), sph::Vec3(0.06, 0.07, 0.04));   // the pedestal
  sph::add_solid_box(sys, sph::Vec3(0.01, 0.03, 0.04), sph::Vec3(0.09, 0.07, 0.06));  // the cap
  const double x0 = 0.01 + 0.6 * s.dx;
  sys.add_fluid(sph::Vec3(x0, 0.05, 0.04 - 0.25 * s.dx), sph::Vec3(1.0, 0, 0), 1000.0);
  REQUIRE(sys.solids().size() == 3);
  double x = x0, elapsed = 0.0;
  for (int k = 0; k < 10; ++k) {
    elapsed += sys.step();
    for (std::size_t i = 0; i < sys.particles().size(); ++i)
      if (sys.particles().kind[i] == sph::Kind::Fluid) x = sys.particles().pos[i].x();
  }
  INFO("moved " << (x - x0) / s.dx << " dx in " << elapsed << " s, turned " << sys.backstopped());
  REQUIRE(sys.fluid_count() == 1);
  CHECK(x > x0 + 0.5 * elapsed * 1.0);  // at least half its start speed kept
  CHECK(sys.backstopped() == 0);
}

TEST_CASE("the backstop holds fluid out of a moving, turning body and hands it the momentum it takes",
          "[outflow][backstop]") {
  // A body 16 dx across (its markers a box's three layers), turned 30 degrees about z, moving at
  // 0.37 m/s and turning at 2 rad/s, its frame held for the step (no coupling); its solid a box
  // (sph::SolidBox) or a sphere of radius 8 dx (sph::SolidShape). A weightless particle 7 dx
  // below the surface, beyond the reach of the markers (so no pair force acts), moves relative
  // to the body at 1.5 m/s deeper plus 0.5 m/s across. The backstop takes the 1.5 m/s away and
  // leaves the rest; the body's force over the step is the momentum the particle lost, and its
  // torque that momentum's moment about the body's origin.
  for (const bool sphere : {false, true}) {
    const sph::SolverSettings s = intruder_settings(true);
    sph::FluidSystem sys(intruder_fluid(), s);
    const double dx = s.dx, R = 8 * dx;
    const sph::Vec3 h = sph::Vec3::Constant(R);
    sph::GroupDef def;
    def.name = "body";
    def.moves = sph::GroupMotion::Body;
    def.initial.p_WG = sph::Vec3(0.05, 0.05, 0.05);
    def.initial.q_WG = Eigen::Quaterniond(Eigen::AngleAxisd(std::numbers::pi / 6, sph::Vec3::UnitZ()));
    def.initial.v_WG = sph::Vec3(0.3, -0.2, 0.1);
    def.initial.w_WG = sph::Vec3(0.0, 0.0, 2.0);
    const int g = sys.add_group(def);
    for (int k = 0; k < 16; ++k)
      for (int j = 0; j < 16; ++j)
        for (int i = 0; i < 16; ++i) {
          if (std::min({i, j, k, 15 - i, 15 - j, 15 - k}) >= 3) continue;
          const sph::Vec3 x = dx * sph::Vec3(i + 0.5, j + 0.5, k + 0.5) - h;
          sys.add_marker(g, x, sph::Vec3::Constant(std::nan("")));
        }
    // The particle's place in the body's frame, the direction deeper there, and across it.
    sph::Vec3 x_G, into_G, across_G;
    if (sphere) {
      sph::SolidShape shape;
      shape.reach = R;
      shape.group = g;
      shape.depth = [R](const sph::Vec3& x, sph::Vec3& into) {
        into = -x.normalized();
        return R - x.norm();
      };
      sys.add_solid(shape);
      into_G = -sph::Vec3(1, 1, 0).normalized();
      x_G = -(R - 7 * dx) * into_G;
      across_G = 0.4 * sph::Vec3(1, -1, 0).normalized() + sph::Vec3(0, 0, -0.3);
    } else {
      sys.add_solid(sph::SolidBox{.lo = -h, .hi = h, .faces = {true, true, true, true, true, true}, .thickness = R, .group = g});
      x_G = sph::Vec3(-R + 7 * dx, 0.25 * dx, 0.5 * dx);
      into_G = sph::Vec3(1, 0, 0);
      across_G = sph::Vec3(0, 0.4, -0.3);
    }
    REQUIRE(std::abs(across_G.dot(into_G)) < 1e-12);
    const sph::RigidState& f = def.initial;
    const sph::Vec3 x0 = f.p_WG + f.q_WG * x_G;
    const sph::Vec3 r0 = x0 - f.p_WG;
    const sph::Vec3 v_body = f.v_WG + f.w_WG.cross(r0);
    const sph::Vec3 v0 = v_body + f.q_WG * (1.5 * into_G + across_G);
    sys.add_fluid(x0, v0, 1000.0);
    const double dt = sys.step();
    const auto& ps = sys.particles();
    std::size_t i = 0;
    while (ps.kind[i] != sph::Kind::Fluid) ++i;
    const double m = ps.mass[i];
    const sph::Vec3 lost = v0 - ps.vel[i];
    const sph::Vec3 J = sys.group(g).force * dt, L = sys.group(g).torque * dt;
    INFO((sphere ? "sphere" : "box") << ": lost " << lost.transpose() << " m/s; body impulse " << J.transpose()
                                     << ", angular " << L.transpose() << "; turned " << sys.backstopped());
    CHECK(sys.backstopped() == 1);
    CHECK((lost - f.q_WG * (1.5 * into_G)).norm() < 1e-12);  // the part going deeper, exactly
    CHECK((J - m * lost).norm() < 1e-8 * m * lost.norm());   // in whole quanta of 2^-32 m c0
    CHECK((L - r0.cross(m * lost)).norm() < 1e-8 * m * lost.norm() * r0.norm());
  }
}

TEST_CASE("the backstop holds fluid out of a wall sliding along a periodic axis, periods away", "[outflow][backstop]") {
  // A floor sliding at 1 m/s along x, periodic in x and y with a period of 0.1 m; a weightless
  // particle 0.6 dx deep in it moving down at 1 m/s. Over 0.3 s the floor's frame moves three
  // periods, while its markers stay wrapped into the domain: the backstop finds the particle
  // in the floor's image there, and it goes no deeper.
  sph::SolverSettings s = intruder_settings(true);
  s.domain.lo = sph::Vec3(0, 0, -0.1);
  s.domain.hi = sph::Vec3(0.1, 0.1, 0.2);
  s.domain.periodic = {true, true, false};
  s.fixed_dt = 2e-4;
  sph::FluidSystem sys(intruder_fluid(), s);
  sph::WallOptions opt;
  opt.name = "sliding floor";
  opt.velocity = sph::Vec3(1.0, 0, 0);
  sph::add_plane_wall(sys, 2, 1, 0.0, sph::Vec3(0, 0, 0), sph::Vec3(0.1, 0.1, 0), opt);
  const double z0 = -0.6 * s.dx;
  sys.add_fluid(sph::Vec3(0.055, 0.055, z0), sph::Vec3(0, 0, -1.0), 1000.0);
  // And one by the periodic seam of y, where the floor's images meet (its faces there buried).
  sys.add_fluid(sph::Vec3(0.025, 0.002, z0), sph::Vec3(0, 0, -1.0), 1000.0);
  double lowest = z0;
  while (sys.time() < 0.3) {
    sys.step();
    for (std::size_t i = 0; i < sys.particles().size(); ++i)
      if (sys.particles().kind[i] == sph::Kind::Fluid) lowest = std::min(lowest, sys.particles().pos[i].z());
  }
  INFO("lowest " << lowest / s.dx << " dx; the floor's frame at x = " << sys.group(0).state.p_WG.x() << " m; turned "
                 << sys.backstopped());
  REQUIRE(sys.fluid_count() == 2);
  CHECK(sys.group(0).state.p_WG.x() > 0.29);
  CHECK(lowest >= z0);
  CHECK(sys.backstopped() > 0);
}

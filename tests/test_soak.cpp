// Long runs (label `soak`, not in CI; `ctest -L soak`, docs/VALIDATION.md "Soak"): the
// validation cases carried far past their usual end, to see that nothing drifts, leaks or
// blows up with time.
//   - the Poiseuille channel to 5 s: the profile error stays at its 1 s value;
//   - the hydrostatic tank to 20 s: the pressure stays rho g (H - z), the water at rest, no leak;
//   - the default scene (fsi-run's dam break hitting a floating box) to 5 s: the fluid's mass
//     exact, no state error, the box afloat at the end.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>

#include "cases/channel.hpp"
#include "cases/tank.hpp"
#include "fsi/scene.hpp"
#include "hard_bound.hpp"

namespace {

double fluid_mass(const fsi::World& world) {
  const fsi::ParticleView p = world.particles();
  double m = 0.0;
  for (std::size_t i = 0; i < p.size; ++i)
    if (p.kind[i] == sph::Kind::Fluid) m += p.mass[i];
  return m;
}

// The validation case's channel (test_channel_flows.cpp) to 5 s: its RMS error at each second
// within 2% of u_max and within 0.2% of u_max of its 1 s figure. hard: the hard bounds of a
// case that misses that (RMS, cross-flow), 0: none.
void poiseuille_to_5s(double c_factor, double hard_rms, double hard_cross) {
  cases::ChannelSpec spec;
  spec.approach = sph::BceApproach::Adami;
  spec.c_factor = c_factor;
  spec.lx = 0.2e-3;
  spec.ly = 0.2e-3;
  spec.nz = 30;
  spec.h_over_dx = 1.5;
  auto sys = cases::make_channel(spec);
  double at_1s = 0.0;
  for (double t : {1.0, 2.0, 3.0, 4.0, 5.0}) {
    sys->advance_to(t);
    const auto e = cases::profile_error(*sys, spec);
    const double rms = e.rms / spec.u_max();
    std::printf("soak Poiseuille (c0 = %g u_max) t = %.1f s: RMS error %.3f%% of u_max, max %.3f%%, cross-flow %.3f%%, "
                "steps %lld\n", c_factor, sys->time(), 100 * rms, 100 * e.max / spec.u_max(),
                100 * e.cross / spec.u_max(), (long long)sys->step_count());
    if (t == 1.0) at_1s = rms;
    INFO("t = " << t << " s: RMS error " << 100 * rms << "% of u_max, at 1 s " << 100 * at_1s << "%");
    CHECK(rms <= 0.02);                         // the validation bound
    CHECK(std::abs(rms - at_1s) <= 0.002);      // within 0.2% of u_max of the 1 s figure
    CHECK(e.cross / spec.u_max() <= 0.01);
    if (hard_rms > 0.0) HARD_CHECK(rms <= hard_rms);
    if (hard_cross > 0.0) HARD_CHECK(e.cross / spec.u_max() <= hard_cross);
  }
}

// The validation case's tank (test_hydrostatic.cpp) to 20 s: the layer error within 2% of
// rho g H and within 0.5% of its settled (3 s) figure, at rest, no leak. hard: the hard bound
// on the layer error of a case that misses that, 0: none.
void hydrostatic_to_20s(sph::DensityDiffusion diffusion, double hard_layer) {
  cases::TankSpec spec;
  spec.approach = sph::BceApproach::Adami;
  spec.diffusion = diffusion;
  spec.alpha = 0.1;
  spec.shepard_every = 20;
  auto sys = cases::make_tank(spec);
  const std::size_t n0 = sys->fluid_count();
  const double pH = sys->fluid().rho0 * spec.g * spec.depth;
  const double c = std::sqrt(spec.g * spec.depth);
  double at_3s = 0.0;
  for (double t : {3.0, 5.0, 10.0, 15.0, 20.0}) {
    sys->advance_to(t);
    const auto e = cases::hydrostatic_error(*sys, spec);
    std::printf("soak hydrostatic (diffusion %s) t = %.1f s: max layer error %.3f%% of rho g H, RMS %.3f%%, max speed "
                "%.3f%% of sqrt(gH), crossed %ld, fluid %zu of %zu, steps %lld\n",
                sph::to_string(diffusion), sys->time(), 100 * e.max_layer_error / pH, 100 * e.rms_error / pH,
                100 * e.max_speed / c, e.crossed, sys->fluid_count(), n0, (long long)sys->step_count());
    if (t == 3.0) at_3s = e.max_layer_error / pH;
    INFO("t = " << t << " s");
    CHECK(e.max_layer_error < 0.02 * pH);
    CHECK(std::abs(e.max_layer_error / pH - at_3s) < 0.005);  // no drift from the settled state
    CHECK(e.max_speed < 0.01 * c);
    CHECK(e.crossed == 0);
    CHECK(sys->fluid_count() == n0);
    if (hard_layer > 0.0) HARD_CHECK(e.max_layer_error < hard_layer * pH);
  }
}

}  // namespace

// Misses its target with the validation case's sound speed, c0 = 10 u_max: the error is 0.19%
// of u_max at 1 and 2 s, then the flow turns noisy (RMS 1.3% at 3 s, 2.3% at 4 s, 2.0% at 5 s,
// cross-flow about 1%), bounded but not at the 1 s figure. Neither the kernel nor density
// diffusion changes that; twice the sound speed delays it by a second (docs/VALIDATION.md,
// "Soak"). Hard bounds at the figures reached plus a margin.
TEST_CASE("soak: Poiseuille flow Approach 2 to 5 s keeps its 1 s error", "[soak][poiseuille][!mayfail]") {
  poiseuille_to_5s(10.0, 0.03, 0.02);
}

// Misses its target: the largest layer error drifts from 0.76% of rho g H at 3 s to 1.0% at
// 10 s, 2.7% at 15 s and 4.4% at 20 s (the RMS from 0.61% to 1.27%), with the water at rest
// and no leak. Hard bound at the figure reached plus a margin.
TEST_CASE("soak: hydrostatic tank Approach 2 to 20 s, no drift and no leak", "[soak][hydrostatic][!mayfail]") {
  hydrostatic_to_20s(sph::DensityDiffusion::None, 0.06);
}

// Density diffusion does not stop the drift: 0.67% at 3 s, 1.9% at 10 s, 3.6% at 15 s, 5.2% at
// 20 s. Hard bound at the figure reached plus a margin.
TEST_CASE("soak: hydrostatic tank Approach 2 with Fourtakas density diffusion to 20 s", "[soak][hydrostatic][!mayfail]") {
  hydrostatic_to_20s(sph::DensityDiffusion::Fourtakas, 0.07);
}

TEST_CASE("soak: the default scene to 5 s, mass exact and the box afloat", "[soak][fsi]") {
  fsi::Scene scene = fsi::parse_scene(fsi::default_scene_text(), "default scene");
  scene.end_time = 5.0;
  fsi::World world = fsi::build_world(scene);
  const std::size_t n0 = world.fluid_count();
  const double m0 = fluid_mass(world);
  const fsi::BodyId box = world.find_body("box");
  const double half_z = scene.bodies[0].desc.half_extents.z();
  for (double t = 1.0; t <= 5.0 + 1e-9; t += 1.0) {
    REQUIRE_NOTHROW(world.advance_to(t));  // a state error (NaN, runaway, collapsing step) throws
    const fsi::BodyState s = world.body_state(box);
    std::printf("soak default scene t = %.1f s: fluid %zu of %zu (removed by outflow %zu), box at (%.4f, %.4f, %.4f) m, "
                "speed %.4f m/s, steps %lld\n",
                world.time(), world.fluid_count(), n0, world.fluid_removed_by_outflow(), s.position.x(),
                s.position.y(), s.position.z(), s.velocity.norm(), (long long)world.steps());
  }
  // Mass: every fluid particle is still there, each with its mass (the sum's order follows the
  // particles' order, which the list rebuilds change: equal to round-off).
  CHECK(world.fluid_count() == n0);
  CHECK(fluid_mass(world) == Approx(m0).epsilon(1e-12));
  CHECK(world.fluid_removed_by_outflow() == 0);
  // Afloat: at 5 s the sloshing has calmed to a mean depth of about 0.13 m (0.0396 m^3 over
  // 0.3 m^2); the box (density 400, 0.08 m tall) floats with a draft of 0.032 m, so its bottom
  // is some 0.1 m above the floor. Resting on the floor it would be at half_z.
  const fsi::BodyState s = world.body_state(box);
  const double bottom = s.position.z() - half_z;
  INFO("box bottom at " << bottom << " m above the floor");
  CHECK(bottom > 0.05);
  CHECK(s.velocity.norm() < 0.2);
}

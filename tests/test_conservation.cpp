// Conservation in a fully periodic box: mass exactly, linear momentum to round-off.
#include <catch2/catch.hpp>

#include "scenes.hpp"

TEST_CASE("periodic box conserves mass exactly and momentum to round-off", "[conservation]") {
  auto sys = test_scenes::periodic_box(2);
  const double m0 = sys->fluid_mass();
  const sph::Vec3 P0 = sys->fluid_momentum();
  // Scale of the momentum: sum of m |v|. Round-off in the sums is ~1e-16 of it per step.
  double scale = 0.0;
  for (std::size_t i = 0; i < sys->particles().size(); ++i)
    scale += sys->particles().mass[i] * sys->particles().vel[i].norm();
  double worst = 0.0;
  for (int s = 0; s < 100; ++s) {
    sys->step();
    worst = std::max(worst, (sys->fluid_momentum() - P0).norm() / scale);
  }
  INFO("momentum drift / sum m|v| = " << worst);
  CHECK(sys->fluid_mass() == m0);
  CHECK(worst < 1e-13);
  // The flow did something: viscosity and pressure changed the velocities.
  double change = 0.0;
  for (const sph::Vec3& a : sys->particles().acc) change += a.norm();
  CHECK(change > 0.0);
  CHECK(sys->time() > 0.0);
}

// The markers' projection points (24 bytes a marker) are kept only where a pass reads them:
// Approach 1 groups, the linear no-slip, marker contacts between bodies and walls. A scene of
// Approach 2 walls alone frees them at initialize, and steps on as before (the checkpoint tests
// restore such scenes bitwise).
TEST_CASE("projection points are kept only where a pass reads them", "[memory]") {
  const auto kept = [](sph::BceApproach a, sph::NoSlip ns) {
    auto sys = test_scenes::small_dam_break(1, a, sph::DensityDiffusion::None,
                                            [&](sph::SolverSettings& s) { s.no_slip = ns; });
    REQUIRE(sys->particles().has_projections());  // while the scene is built
    sys->initialize();
    const sph::ParticleSet& ps = sys->particles();
    const std::size_t markers = ps.size() - sys->fluid_count();
    CHECK(ps.proj.size() == (ps.has_projections() ? markers : 0));
    return ps.has_projections();
  };
  CHECK_FALSE(kept(sph::BceApproach::Adami, sph::NoSlip::Mirror));
  CHECK(kept(sph::BceApproach::Projection, sph::NoSlip::Mirror));
  CHECK(kept(sph::BceApproach::Adami, sph::NoSlip::Linear));
}

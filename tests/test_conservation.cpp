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
  for (std::size_t i = 0; i < sys->particles().size(); ++i) change += sys->particles().acc[i].norm();
  CHECK(change > 0.0);
  CHECK(sys->time() > 0.0);
}

// Water at rest in an open tank: hydrostatic pressure, no motion, no leak (validation-data.md
// Sec. 3). Approach 2 must pass; Approach 1's figures are reported (docs/VALIDATION.md).
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>

#include "cases/tank.hpp"

namespace {

cases::HydrostaticError settle(cases::TankSpec spec, double t_end) {
  auto sys = cases::make_tank(spec);
  sys->advance_to(t_end);
  const auto e = cases::hydrostatic_error(*sys, spec);
  const double pH = sys->fluid().rho0 * spec.g * spec.depth;
  std::printf("hydrostatic %s: t %.2f s, %zu fluid, max layer error %.3f%% of rho g H, RMS %.3f%%, "
              "max speed %.3f%% of sqrt(gH), crossed %ld, steps %lld\n",
              sph::to_string(spec.approach), sys->time(), sys->fluid_count(),
              100 * e.max_layer_error / pH, 100 * e.rms_error / pH,
              100 * e.max_speed / std::sqrt(spec.g * spec.depth), e.crossed,
              (long long)sys->step_count());
  return e;
}

}  // namespace

TEST_CASE("hydrostatic tank, Approach 2: pressure rho g (H - z), at rest, no leak",
          "[validation][hydrostatic]") {
  cases::TankSpec spec;
  spec.approach = sph::BceApproach::Adami;
  const auto e = settle(spec, 1.0);
  const double pH = 1000.0 * spec.g * spec.depth;
  CHECK(e.max_layer_error < 0.02 * pH);
  CHECK(e.max_speed < 0.01 * std::sqrt(spec.g * spec.depth));
  CHECK(e.crossed == 0);
}

TEST_CASE("hydrostatic tank, Approach 1 (reported)", "[validation][hydrostatic][!mayfail]") {
  cases::TankSpec spec;
  spec.approach = sph::BceApproach::Projection;
  const auto e = settle(spec, 1.0);
  const double pH = 1000.0 * spec.g * spec.depth;
  CHECK(e.max_layer_error < 0.02 * pH);
  CHECK(e.max_speed < 0.01 * std::sqrt(spec.g * spec.depth));
  CHECK(e.crossed == 0);
}

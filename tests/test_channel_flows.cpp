// Transient Poiseuille and Couette flows between BCE-marker walls against the exact series
// (TR-2015-09 Sec. 3.1; validation-data.md Secs. 1 and 2), for Approach 1 and Approach 2.
//
// The channel is 1 mm between plates with 30 particles across, water, periodic in x and y. The
// flow does not vary along x or y, so the periodic slab is 0.2 x 0.2 mm (the report's channel is
// 1 mm long in x; demos/poiseuille_demo runs that one and gives the same errors).
#include <catch2/catch.hpp>

#include "hard_bound.hpp"
#include <cstdio>

#include "cases/channel.hpp"

namespace {

struct Check {
  double t;
  double rms_over_umax;
};

std::vector<Check> run(cases::ChannelSpec spec) {
  spec.lx = 0.2e-3;
  spec.ly = 0.2e-3;
  spec.nz = 30;
  spec.h_over_dx = 1.5;
  auto sys = cases::make_channel(spec);
  std::vector<Check> out;
  for (double t : {0.05, 0.1, 0.2, 0.5, 1.0}) {
    sys->advance_to(t);
    const auto e = cases::profile_error(*sys, spec);
    out.push_back({sys->time(), e.rms / spec.u_max()});
    std::printf("%s %s t = %.2f s: RMS error %.3f%% of u_max, max %.3f%%, cross-flow %.3f%%\n",
                spec.top_velocity != 0.0 ? "Couette" : "Poiseuille", sph::to_string(spec.approach),
                sys->time(), 100 * e.rms / spec.u_max(), 100 * e.max / spec.u_max(),
                100 * e.cross / spec.u_max());
  }
  return out;
}

// hard: the hard bound of a case that misses `bound` ([!mayfail]); 0: none.
void require_within(const std::vector<Check>& checks, double bound, double hard = 0.0) {
  for (const Check& c : checks) {
    INFO("t = " << c.t << " s: RMS error " << 100 * c.rms_over_umax << "% of u_max");
    CHECK(c.rms_over_umax <= bound);
    if (hard > 0.0) HARD_CHECK(c.rms_over_umax <= hard);
  }
}

}  // namespace

TEST_CASE("Poiseuille flow Approach 2 within 2% of u_max", "[validation][poiseuille]") {
  cases::ChannelSpec spec;
  spec.approach = sph::BceApproach::Adami;
  require_within(run(spec), 0.02);
}

// Approach 1 gives the markers the wall's own velocity: the viscous sum then sees no velocity
// gradient inside the wall, the near-wall fluid is under-braked and the no-slip plane sits
// about half a spacing inside the wall, so the flow is some 8% too fast at 30 particles across.
// The bound is kept; docs/VALIDATION.md gives the figures.
TEST_CASE("Poiseuille flow Approach 1 within 2% of u_max", "[long][poiseuille][!mayfail]") {
  cases::ChannelSpec spec;
  spec.approach = sph::BceApproach::Projection;
  require_within(run(spec), 0.02, 0.10);  // measured up to 8.12%
}

TEST_CASE("Couette flow Approach 2 within 2% of the plate speed", "[validation][couette]") {
  cases::ChannelSpec spec;
  spec.force = 0.0;
  spec.top_velocity = 0.0125;
  spec.approach = sph::BceApproach::Adami;
  require_within(run(spec), 0.02);
}

TEST_CASE("Couette flow Approach 1 within 2% of the plate speed", "[long][couette][!mayfail]") {
  cases::ChannelSpec spec;
  spec.force = 0.0;
  spec.top_velocity = 0.0125;
  spec.approach = sph::BceApproach::Projection;
  require_within(run(spec), 0.02, 0.035);  // measured up to 2.62%
}

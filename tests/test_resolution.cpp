// Resolution studies in 3D (issue #8 item 6, docs/VALIDATION.md "Resolution studies"): a fixed
// cube submerged in a tank of water at rest feels rho g V (validation-data.md Sec. 4) within 2%
// at 8 particles across it, and so does a sphere with the fluid relaxed against it. The whole
// study (4, 8 and 16 across, cube, sphere and the floating box) is build/demos/resolution_study.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>

#include "cases/body_tank.hpp"

namespace {

cases::BodyTankResult run(cases::BodyCase body, int across, sph::BceApproach approach, double t_end,
                          double margin = 1.0, int relax = 0) {
  cases::BodyTankSpec s;
  s.margin = margin;
  s.relax = relax;
  s.t_end = t_end;
  s.body = body;
  s.across = across;
  s.approach = approach;
  s.threads = 0;  // OpenMP's default; the result does not depend on it
  const auto r = cases::run_body_tank(s);
  std::printf("%s, %s, %d across: %.5f (expected %.5f, error %+.2f%%), range %.5f - %.5f, "
              "%zu fluid, %ld steps, %.1f s\n",
              cases::to_string(body), sph::to_string(approach), across, r.figure, r.expected,
              100.0 * r.error, r.min, r.max, r.fluid, r.steps, r.wall_seconds);
  return r;
}

}  // namespace

TEST_CASE("3D submerged cube at 8 across feels rho g V within 2% Approach 2", "[validation][resolution]") {
  // A 0.04 m cube, dx = 5 mm, one body size of fluid on each side and above and below it;
  // alpha = 0.1 with Fourtakas density diffusion; the force averaged over t = 0.3-0.45 s (the
  // study's window is 0.3-0.6 s: -0.92%; over 0.3-0.45 s the same run gives -0.89%).
  const auto r = run(cases::BodyCase::Cube, 8, sph::BceApproach::Adami, 0.45);
  CHECK(r.figure == Approx(r.expected).epsilon(0.02));
  // Symmetric tank: no net sideways force (0.5% of rho g V).
  CHECK(r.horizontal < 0.005 * r.expected);
  // Settled: the force stays within 3% of rho g V over the averaging window.
  CHECK(r.max - r.min < 0.03 * r.expected);
}

TEST_CASE("3D submerged sphere at 8 across feels rho g V within 2% with its fluid relaxed",
          "[validation][resolution]") {
  // A sphere 0.04 m across, dx = 5 mm, half a body size of fluid on each side and above and below
  // it, the force averaged over t = 0.3-0.5 s. On the lattice the fluid meets the sphere at every
  // offset and its first layers are ragged: -2.03% at a margin of one body size, +1.45% at half
  // (the study). Relaxed against the markers before the first step (BodyDef::relax_fluid, 400
  // iterations) the fluid lines the surface: +0.05% here, -0.15% at a margin of one body size
  // (2026-12-24, docs/VALIDATION.md "Resolution studies").
  const auto r = run(cases::BodyCase::Sphere, 8, sph::BceApproach::Adami, 0.5, 0.5, 400);
  CHECK(r.figure == Approx(r.expected).epsilon(0.02));
  CHECK(r.horizontal < 0.005 * r.expected);  // 0.27% of rho g V
  CHECK(r.max - r.min < 0.03 * r.expected);  // settled: 1.3% over the window
}

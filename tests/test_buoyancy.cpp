// Archimedes: a fixed box fully submerged in a hydrostatic tank feels rho g V upward
// (validation-data.md Sec. 4), for both approaches.
#include <catch2/catch.hpp>

#include "hard_bound.hpp"
#include <cmath>
#include <cstdio>
#include <utility>
#include <vector>

#include "fsi/world.hpp"
#include "sph/walls.hpp"
#include "cases/tank.hpp"

using fsi::Vec3;

namespace {

struct Result {
  Vec3 force, torque;
  double expected;
};

bool g_faces = false;  // print the face breakdown (the hidden diagnostic case below)
// With g_faces: each column's (lower, upper) half against rho g depth dx ly, last call's.
std::vector<std::pair<double, double>> g_columns;

// gap: the box's bottom above the floor, m; < 0: at mid-depth as the original test.
Result submerged_box(sph::BceApproach approach, double gap = -1.0, bool contact = true) {
  const double g = 9.81, H = 0.15, W = 0.2, dx = 0.005, ly = 6 * dx;
  const auto tank = cases::damped_tank(W, H, H + 0.02, static_cast<int>(std::lround(H / dx)), approach);
  auto tank_spec = tank;
  auto fluid_ptr = [&] {
    if (contact) return cases::make_tank(tank_spec);
    // The same tank with the marker contacts off (the behaviour before issue #8).
    auto sys = cases::make_tank(tank_spec);
    sph::SolverSettings st = sys->settings();
    st.marker_contact = false;
    auto off = std::make_unique<sph::FluidSystem>(sys->fluid(), st);
    const auto& ps = sys->particles();
    for (std::size_t i = 0; i < ps.size(); ++i)
      if (ps.kind[i] == sph::Kind::Fluid) off->add_fluid(ps.pos[i], ps.vel[i], ps.rho[i]);
    sph::WallOptions w;
    w.name = "tank";
    w.approach = approach;
    w.track_force = true;
    sph::add_tank(*off, Vec3(0, 0, 0), Vec3(W, ly, H + 0.02), false, w);
    return off;
  }();
  sph::FluidSystem& fluid = *fluid_ptr;
  fsi::WorldDef wd;
  wd.gravity = Vec3(0, 0, -g);
  fsi::World fsi(std::move(fluid_ptr), wd);
  fsi::BodyDef d;
  d.name = "submerged box";
  d.shape = rigid::ShapeKind::Box;
  d.motion = rigid::Motion::Static;  // held fixed
  d.half_extents = Vec3(0.02, 0.5 * ly, 0.02);  // spans the periodic slab: a 2D bar
  d.position = Vec3(0.1, 0.5 * ly, gap < 0.0 ? 0.07 : gap + 0.02);
  d.approach = approach;
  const auto b = fsi.add_body(d);
  fsi.advance_to(0.8);
  // Average over the last 0.2 s: the remaining acoustic oscillation averages out.
  Vec3 F = Vec3::Zero(), T = Vec3::Zero();
  int n = 0;
  // For the face breakdown (g_faces): the vertical force on the box's markers by where they
  // sit, below the box's mid-height (the bottom and the lower sides) or above, and by layer.
  const int grp = fsi.group(b);
  const double zc = d.position.z();
  double f_low = 0.0, f_high = 0.0, p_bottom = 0.0;
  const double x_lo = d.position.x() - d.half_extents.x();
  const int columns = static_cast<int>(std::lround(2.0 * d.half_extents.x() / dx));
  std::vector<double> col_low(columns), col_high(columns);
  double lay_p[6] = {}, lay_m[6] = {}, lay_r[6] = {};
  int lay_n[6] = {};
  int n_bottom = 0;
  while (fluid.time() < 1.0) {
    fsi.step();
    F += fsi.fluid_force(b);
    T += fsi.fluid_torque(b);
    ++n;
    if (g_faces) {
      const auto& ps = fluid.particles();
      for (std::size_t i = 0; i < ps.size(); ++i) {
        // The box's inner columns, two spacings in from its sides.
        const bool inner = std::abs(ps.pos[i].x() - d.position.x()) < d.half_extents.x() - 2 * dx;
        if (ps.kind[i] != sph::Kind::Fluid && inner) {
          const int layer = static_cast<int>(std::floor((ps.pos[i].z() - (zc - 0.02)) / dx + 3.0));
          if (layer >= 0 && layer < 6) {
            lay_p[layer] += ps.p[i] / (1000.0 * g * (H - ps.pos[i].z()));
            lay_m[layer] += ps.mass[i] / (1000.0 * dx * dx * dx);
            lay_r[layer] += ps.rho[i] / 1000.0;
            ++lay_n[layer];
          }
        }
        if (ps.group[i] != grp) continue;
        const double fz = fluid.marker_force(i).z();
        (ps.pos[i].z() < zc ? f_low : f_high) += fz;
        const int col = static_cast<int>(std::floor((ps.pos[i].x() - x_lo) / dx));
        if (col >= 0 && col < columns) (ps.pos[i].z() < zc ? col_low : col_high)[col] += fz;
        if (ps.pos[i].z() < zc - 0.02 + dx && inner) {
          p_bottom += ps.p[i];
          ++n_bottom;
        }
      }
    }
  }
  if (g_faces) {
    const double depth = H - (zc - 0.02);
    // Against rho g times the faces' depths times their area, and, for the markers' pressure,
    // rho g times the depth of the bottom layer (half a spacing above the face).
    const double area = 0.04 * ly, depth_top = depth - 0.04, depth_layer = depth - 0.5 * dx;
    std::printf("faces %s gap %.4f: lower half %.5f N (%.2f%% of rho g depth A), upper half %.5f N (%.2f%%) (per step); bottom layer's inner markers p %.1f Pa against rho g depth %.1f Pa (%.2f%%)\n",
                sph::to_string(approach), gap, f_low / n, 100.0 * (f_low / n / (1000.0 * g * depth * area) - 1.0),
                f_high / n, 100.0 * (-f_high / n / (1000.0 * g * depth_top * area) - 1.0), p_bottom / std::max(1, n_bottom),
                1000.0 * g * depth_layer, 100.0 * (p_bottom / std::max(1, n_bottom) / (1000.0 * g * depth_layer) - 1.0));
    // Per column of markers across the box: its lower and upper halves' force against the
    // bottom's and the top's rho g depth dx ly; then, per layer of markers (the box's and the
    // floor's) under the box's inner columns, pressure, mass and density.
    const double a = dx * ly;
    std::printf("columns (lower, upper) against rho g depth dx ly:");
    g_columns.clear();
    for (int c = 0; c < columns; ++c) {
      g_columns.emplace_back(col_low[c] / n / (1000.0 * g * depth * a), -col_high[c] / n / (1000.0 * g * depth_top * a));
      std::printf(" (%.3f, %.3f)", g_columns.back().first, g_columns.back().second);
    }
    std::printf("\n");
    for (int l = 0; l < 6; ++l)
      std::printf("layer %d below/above the bottom: p / (rho g depth) %.4f, mass / (rho0 dx^3) %.4f, rho / rho0 %.5f (%d marker-steps)\n", l - 3,
                  lay_p[l] / std::max(1, lay_n[l]), lay_m[l] / std::max(1, lay_n[l]), lay_r[l] / std::max(1, lay_n[l]), lay_n[l]);
  }
  const double V = 0.04 * ly * 0.04;
  Result r{F / n, T / n, 1000.0 * g * V};
  std::printf("buoyancy %s, gap %s, contacts %s: force (%.5f, %.5f, %.5f) N, rho g V %.5f N, error %.2f%%, torque %.2e N m\n",
              sph::to_string(approach), gap < 0 ? "mid-depth" : (std::to_string(gap / dx) + " dx").c_str(),
              contact ? "on" : "off", r.force.x(), r.force.y(), r.force.z(), r.expected,
              100.0 * (r.force.z() - r.expected) / r.expected, r.torque.norm());
  return r;
}

void check(const Result& r) {
  CHECK(r.force.z() == Approx(r.expected).epsilon(0.03));
  CHECK(std::abs(r.force.x()) < 0.03 * r.expected);
  // Torque about the centre: small against rho g V times the box's half size.
  CHECK(r.torque.norm() < 0.03 * r.expected * 0.02);
}

}  // namespace

TEST_CASE("buoyancy of a fixed submerged box Approach 2", "[validation][buoyancy]") {
  check(submerged_box(sph::BceApproach::Adami));
}

// Label long (70 s): the suite's Approach 1 buoyancy is the box one spacing above the floor.
TEST_CASE("buoyancy of a fixed submerged box Approach 1", "[long][buoyancy]") {
  check(submerged_box(sph::BceApproach::Projection));
}

TEST_CASE("buoyancy of a fixed box one spacing above the floor", "[validation][buoyancy][near_wall]") {
  // Issue #8: a body within two spacings of a wall feels rho g V within 5%. Measured -2.27%
  // (Approach 2) and +4.75% (Approach 1; -2.07% before the Shepard filter read its markers at
  // the density of their own depth). Without the marker contacts: see docs/VALIDATION.md.
  for (auto approach : {sph::BceApproach::Adami, sph::BceApproach::Projection}) {
    DYNAMIC_SECTION(sph::to_string(approach)) {
      const Result r = submerged_box(approach, 0.005);
      CHECK(r.force.z() == Approx(r.expected).epsilon(0.05));
    }
  }
}

TEST_CASE("buoyancy of a fixed box resting on the floor", "[long][buoyancy][near_wall]") {
  // No fluid under the box: its bottom markers and the floor's press on each other with the
  // pressure carried in from the wetted rim. Measured +0.79% (Approach 2) and +0.80%
  // (Approach 1; -3.76% while the Shepard filter read Approach 1's markers at the density of
  // their projection points; -6.4% and -10.7% with m / rho in the contact pairs:
  // docs/VALIDATION.md).
  for (auto approach : {sph::BceApproach::Adami, sph::BceApproach::Projection}) {
    DYNAMIC_SECTION(sph::to_string(approach)) {
      const Result r = submerged_box(approach, 0.0);
      CHECK(r.force.z() == Approx(r.expected).epsilon(0.05));
    }
  }
}

// The same with the marker contacts off, for docs/VALIDATION.md (hidden: run by name).
TEST_CASE("buoyancy near the floor without marker contacts", "[.][near_wall_off]") {
  for (double gap_dx : {0.0, 1.0, 2.0}) {
    DYNAMIC_SECTION("gap " << gap_dx << " dx") { submerged_box(sph::BceApproach::Adami, gap_dx * 0.005, false); }
  }
}

// Where the force on a box resting on the floor comes from, both approaches (hidden: run by
// name, for docs/VALIDATION.md): the vertical force on its lower and upper halves, whole and
// per column, the pressure of its bottom layer's inner markers against rho g times their
// depth, and the markers' state per layer under the box; at mid-depth, on the floor and one
// spacing above it.
// Asserted: every inner column's halves carry rho g depth dx ly within 3% (measured 2026-12-24:
// within 1.6%, but Approach 1's lower halves one spacing above the floor, 1.012-1.023). The
// two edge columns carry 0.80-0.83 below and 0.67-0.74 above in every case: reported.
TEST_CASE("face breakdown of a fixed box resting on the floor", "[.][near_wall_faces]") {
  g_faces = true;
  for (auto approach : {sph::BceApproach::Adami, sph::BceApproach::Projection})
    for (double gap : {-1.0, 0.0, 0.005}) {
      submerged_box(approach, gap);
      REQUIRE(g_columns.size() == 8);
      for (std::size_t c = 1; c + 1 < g_columns.size(); ++c) {
        INFO(sph::to_string(approach) << ", gap " << gap << ", column " << c << ": (" << g_columns[c].first << ", "
                                      << g_columns[c].second << ")");
        CHECK(std::abs(g_columns[c].first - 1.0) < 0.03);
        CHECK(std::abs(g_columns[c].second - 1.0) < 0.03);
      }
    }
  g_faces = false;
}

// The bucket test of TR-2015-09 Sec. 3.2 (Fig. 4): a column of water in a bucket, thrown down
// onto the bucket's floor under gravity. Approach 2 must let no particle through the bucket's
// walls or floor; the count for Approach 1 is reported.
#include <catch2/catch.hpp>

#include "hard_bound.hpp"

#include <cmath>
#include <cstdio>
#include <unordered_set>

#include "fsi/bce_sampling.hpp"
#include "fsi/world.hpp"
#include "fsi/bce_sampling.hpp"
#include "rigid/mesh.hpp"

using fsi::Vec3;

namespace {

struct Leak {
  long leaked = 0;      // particles that got through: ever outside the bucket below its rim
  long penetrated = 0;  // particles ever inside the bucket's solid deeper than dx/2
  long spilled = 0;     // particles that went over the rim (not leaks)
  double deepest = 0.0; // deepest a fluid particle got into the solid, m
  double max_floor_pressure = 0.0;
  std::size_t fluid = 0;
};

Leak bucket_drop(sph::BceApproach approach) {
  const double g = 9.81, dx = 0.005, V = 1.0;  // downward speed of the column, m/s
  // meshes/bucket.obj: outer 0.14 x 0.14 x 0.12 m, cavity 0.10 x 0.10 m, floor 0.02 m; its
  // file origin (the bottom centre) put at (0.1, 0.1, 0).
  const Vec3 origin(0.1, 0.1, 0.0);
  const double rim = 0.12, floor_top = 0.02, half_cavity = 0.05;
  sph::FluidParams f;
  f.nu = 1e-6;
  f.c0 = 25.0;  // 10 x the largest speed (V + sqrt(2 g H) ~ 2.3 m/s)
  sph::SolverSettings st;
  st.dx = dx;
  st.artificial_viscosity = 0.02;
  st.body_force = Vec3(0, 0, -g);
  st.threads = 0;  // OpenMP's default (dev.sh runs the validation tests one per core)
  st.domain.lo = Vec3(-0.1, -0.1, -0.1);
  st.domain.hi = Vec3(0.3, 0.3, 0.3);
  fsi::WorldDef wd;
  wd.gravity = Vec3(0, 0, -g);
  fsi::World fsi(std::make_unique<sph::FluidSystem>(f, st), wd);
  sph::FluidSystem& fluid = fsi.fluid_system();
  const Vec3 lo = origin + Vec3(-half_cavity, -half_cavity, floor_top);
  fluid.add_fluid_box(lo, lo + Vec3(0.1, 0.1, 0.08), Vec3(0, 0, -V));

  const rigid::BodyFrameMesh m =
      rigid::to_body_frame(rigid::load_mesh(std::string(SPHFSI_MESH_DIR) + "/bucket.obj"));
  fsi::BodyDef d;
  d.name = "bucket";
  d.shape = rigid::ShapeKind::Mesh;
  d.mesh = m.mesh;
  d.motion = rigid::Motion::Static;
  rigid::place_file_frame(d, Eigen::Isometry3d(Eigen::Translation3d(origin)), m.X_MB);
  d.approach = approach;
  d.remove_overlap = false;  // the column must fit the cavity exactly
  const auto b = fsi.add_body(d);

  Leak r;
  r.fluid = fluid.fluid_count();
  const fsi::ShapeQuery solid(d);
  const fsi::BodyState pose = fsi.body_state(b);
  const Eigen::Matrix3d R_BW = pose.orientation.toRotationMatrix().transpose();
  std::unordered_set<std::uint32_t> leaked, penetrated, spilled;
  const auto& ps = fluid.particles();
  while (fluid.time() < 0.15) {
    fsi.step();
    for (std::size_t i = 0; i < ps.size(); ++i) {
      if (ps.kind[i] != sph::Kind::Fluid) continue;
      const Vec3 x = ps.pos[i] - origin;
      const bool over_cavity = std::abs(x.x()) < half_cavity && std::abs(x.y()) < half_cavity;
      if (over_cavity && x.z() >= floor_top) continue;  // in the cavity or above it
      if (x.z() >= rim) {
        spilled.insert(ps.id[i]);
        continue;
      }
      if (spilled.count(ps.id[i])) continue;
      const double sd = solid.signed_distance(R_BW * (ps.pos[i] - pose.position));
      r.deepest = std::max(r.deepest, -sd);
      if (sd < -0.5 * dx) penetrated.insert(ps.id[i]);
      if (sd > 0.0) leaked.insert(ps.id[i]);  // outside the bucket, below the rim: through
    }
    r.max_floor_pressure = std::max(r.max_floor_pressure, -fsi.fluid_force(b).z() / 0.01);
  }
  r.penetrated = static_cast<long>(penetrated.size());
  r.leaked = static_cast<long>(leaked.size());
  r.spilled = static_cast<long>(spilled.size());
  std::printf("bucket %s: of %zu particles %ld got through the walls or floor, %ld went deeper "
              "than dx/2 into them (deepest %.2f dx), %ld spilled over the rim; peak mean floor "
              "pressure %.0f Pa (rho c0 V = %.0f Pa) by t = %.2f s\n",
              sph::to_string(approach), r.fluid, r.leaked, r.penetrated, r.deepest / dx, r.spilled,
              r.max_floor_pressure, 1000.0 * f.c0 * V, fluid.time());
  return r;
}

}  // namespace

TEST_CASE("bucket drop Approach 2 lets no particle through", "[validation][bucket]") {
  const Leak r = bucket_drop(sph::BceApproach::Adami);
  CHECK(r.leaked == 0);
  // None gets past the outer marker layer (dx/2 inside) by more than half a spacing. (Under the
  // impact a few particles of the bottom layer are pushed down into the gaps of the floor's
  // outer marker layer, exactly dx/2 deep: they are counted in `penetrated` and reported.)
  CHECK(r.deepest < 1.0 * 0.005);
  // The impact was real: the floor felt a large part of the water-hammer pressure rho c0 V.
  CHECK(r.max_floor_pressure > 0.2 * 1000.0 * 25.0 * 1.0);
}

TEST_CASE("bucket drop Approach 1 leak count is reported", "[long][bucket][!mayfail]") {
  // Reported, not required: TR-2015-09 Fig. 4a shows Approach 1 letting particles through.
  // Held to the same bound as Approach 2, so the figure shows in the run.
  const Leak r = bucket_drop(sph::BceApproach::Projection);
  CHECK(r.leaked == 0);
  CHECK(r.deepest < 1.0 * 0.005);
  // Hard bounds: 0 through and 0.90 dx deepest before issue #8.
  HARD_CHECK(r.leaked == 0);
  HARD_CHECK(r.deepest < 1.2 * 0.005);
}

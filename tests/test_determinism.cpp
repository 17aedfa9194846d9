// One and two threads (and, coupled, three and four) give bitwise identical states after 100
// steps.
#include <catch2/catch.hpp>

#include "fsi/scene.hpp"
#include "fsi/world.hpp"
#include "scenes.hpp"

namespace {

void require_identical(const sph::FluidSystem& a, const sph::FluidSystem& b) {
  const auto& pa = a.particles();
  const auto& pb = b.particles();
  REQUIRE(pa.size() == pb.size());
  REQUIRE(a.time() == b.time());
  std::size_t differing = 0;
  for (std::size_t i = 0; i < pa.size(); ++i) {
    const bool same = pa.id[i] == pb.id[i] && pa.pos[i] == pb.pos[i] && pa.vel[i] == pb.vel[i] &&
                      pa.rho[i] == pb.rho[i] && pa.p[i] == pb.p[i] && pa.vvis[i] == pb.vvis[i];
    differing += !same;
  }
  CHECK(differing == 0);
  for (int g = 0; g < a.group_count(); ++g) {
    CHECK(a.group(g).force == b.group(g).force);
    CHECK(a.group(g).torque == b.group(g).torque);
  }
}

}  // namespace

TEST_CASE("1 and 2 threads give bitwise identical states", "[determinism]") {
  SECTION("periodic box") {
    auto a = test_scenes::periodic_box(1);
    auto b = test_scenes::periodic_box(2);
    for (int s = 0; s < 100; ++s) {
      a->step();
      b->step();
    }
    require_identical(*a, *b);
  }
  for (auto approach : {sph::BceApproach::Projection, sph::BceApproach::Adami}) {
    DYNAMIC_SECTION("dam break, " << sph::to_string(approach)) {
      auto a = test_scenes::small_dam_break(1, approach);
      auto b = test_scenes::small_dam_break(2, approach);
      for (int s = 0; s < 100; ++s) {
        a->step();
        b->step();
      }
      CHECK(a->max_fluid_speed() > 0.05);  // the column has started to collapse
      require_identical(*a, *b);
    }
  }
  for (auto diffusion : {sph::DensityDiffusion::Molteni, sph::DensityDiffusion::Fourtakas}) {
    DYNAMIC_SECTION("dam break with density diffusion " << sph::to_string(diffusion)) {
      auto a = test_scenes::small_dam_break(1, sph::BceApproach::Adami, diffusion);
      auto b = test_scenes::small_dam_break(2, sph::BceApproach::Adami, diffusion);
      for (int s = 0; s < 100; ++s) {
        a->step();
        b->step();
      }
      require_identical(*a, *b);
    }
  }
  SECTION("droplets removed by the outflow") {
    auto a = test_scenes::thrown_droplets(1, 3);
    auto b = test_scenes::thrown_droplets(2, 3);
    for (int s = 0; s < 150; ++s) {
      a->step();
      b->step();
    }
    CHECK(a->removed_total() >= 3);
    CHECK(a->removed_total() == b->removed_total());
    require_identical(*a, *b);
  }
}

TEST_CASE("a coupled scene gives bitwise identical states on 1, 2, 3 and 4 threads", "[determinism][fsi]") {
  // A floating box, a flap on a hinge and a kinematic paddle in a quasi-2D tank: Bullet, the
  // joint, the prescribed motion and the force reductions, all in one step.
  const fsi::Json j = fsi::Json::parse(R"({
    "fluid": {"sound_speed": 15}, "solver": {"spacing": 0.01, "artificial_viscosity": 0.1},
    "domain": {"periodic": [false, true, false]},
    "fluid_blocks": [{"lo": [0, 0, 0], "hi": [0.4, 0.06, 0.12]}],
    "walls": [{"type": "tank", "lo": [0, 0, 0], "hi": [0.4, 0.06, 0.25]}],
    "bodies": [
      {"name": "paddle", "shape": "box", "half_extents": [0.015, 0.03, 0.08], "motion": "kinematic",
       "position": [0.04, 0.03, 0.1], "kinematic": {"type": "sinusoidal", "amplitude": [0.01, 0, 0], "frequency": 2}},
      {"name": "box", "shape": "box", "half_extents": [0.03, 0.03, 0.02], "density": 500,
       "position": [0.2, 0.03, 0.13], "linear_factor": [1, 0, 1], "angular_factor": [0, 1, 0]},
      {"name": "flap", "shape": "box", "half_extents": [0.01, 0.03, 0.05], "density": 1200,
       "position": [0.33, 0.03, 0.07], "linear_factor": [1, 0, 1], "angular_factor": [0, 1, 0]}],
    "joints": [{"type": "hinge", "name": "hinge", "a": "flap", "pivot": [0.33, 0.03, 0.12], "axis": [0, 1, 0]}]
  })");
  fsi::Scene scene = fsi::parse_scene(j);
  std::vector<std::unique_ptr<fsi::World>> worlds;
  for (int threads : {1, 2, 3, 4}) {
    scene.threads = threads;
    worlds.push_back(std::make_unique<fsi::World>(fsi::build_world(scene)));
    for (int s = 0; s < 100; ++s) worlds.back()->step();
  }
  const fsi::World& ref = *worlds[0];
  // The run has done something: the paddle moved, the box and the flap felt the water.
  CHECK(ref.body_state(ref.find_body("paddle")).velocity.norm() > 0.01);
  CHECK(ref.body_state(ref.find_body("flap")).angular_velocity.norm() > 0.0);
  for (std::size_t k = 1; k < worlds.size(); ++k) {
    INFO("threads " << k + 1);
    const fsi::World& w = *worlds[k];
    require_identical(ref.fluid_system(), w.fluid_system());
    for (int b = 0; b < ref.body_count(); ++b) {
      const fsi::BodyState sa = ref.body_state(ref.body(b)), sb = w.body_state(w.body(b));
      CHECK(sa.position == sb.position);
      CHECK(sa.orientation.coeffs() == sb.orientation.coeffs());
      CHECK(sa.velocity == sb.velocity);
      CHECK(sa.angular_velocity == sb.angular_velocity);
      CHECK(ref.fluid_force(ref.body(b)) == w.fluid_force(w.body(b)));
    }
  }
}

TEST_CASE("marker fields no group needs are not stored, and storing them changes no bit", "[determinism][memory]") {
  // The tank's walls are fixed (Approach 2, mirror no-slip): their markers need no body-frame
  // positions nor wall accelerations, only the projection points the marker contacts read.
  auto lean = test_scenes::small_dam_break(2, sph::BceApproach::Adami);
  const sph::ParticleSet& p = lean->particles();
  REQUIRE(p.markers() > 0);
  CHECK(p.acc_wall.empty());
  CHECK(p.pos_body.empty());
  CHECK(p.proj_body.empty());
  CHECK(p.proj.size() == p.markers());
  // A prescribed group (with no markers of its own) makes every marker carry its motion fields.
  auto full = test_scenes::small_dam_break(2, sph::BceApproach::Adami);
  sph::GroupDef still;
  still.name = "still";
  still.moves = sph::GroupMotion::Prescribed;
  full->add_group(still);
  REQUIRE(full->particles().acc_wall.size() == full->particles().markers());
  REQUIRE(full->particles().pos_body.size() == full->particles().markers());
  for (int s = 0; s < 60; ++s) {  // with list rebuilds, sorts and the Shepard filter
    lean->step();
    full->step();
  }
  require_identical(*lean, *full);
  CHECK(p.acc_wall.empty());  // the sorts kept the fields that are not stored empty
}

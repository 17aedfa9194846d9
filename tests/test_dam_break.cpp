// Demo 3's dam break (demos/scenes/dam_break_2d.json) against Martin & Moyce (1952): the surge
// front of a column of width a and height 2a on a dry floor (validation-data.md Sec. 5).
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <vector>

#include "fsi/scene.hpp"
#include "fsi/world.hpp"

TEST_CASE("dam break surge front follows Martin and Moyce", "[validation][dam_break]") {
  // Z = front / a against T = t sqrt(2 g / a), a = 2.25 in (Martin & Moyce 1952, Fig. 4 data).
  const std::vector<double> T{0.832, 1.219, 1.997, 2.547, 3.345, 4.034, 4.418, 5.091, 5.685, 6.306};
  const std::vector<double> Z{1.217, 1.474, 2.292, 2.995, 4.134, 4.944, 5.881, 6.980, 7.945, 8.966};
  const double a = 0.1, g = 9.81, scale = std::sqrt(2.0 * g / a);
  fsi::Scene scene = fsi::load_scene(std::string(SPHFSI_SCENES_DIR) + "/dam_break_2d.json");
  fsi::World sim = fsi::build_world(scene);
  const auto& ps = sim.fluid_system().particles();
  const double dx = sim.fluid_system().dx();
  // The front: the furthest fluid particle along +x, plus half a spacing (its extent).
  const auto front = [&] {
    double x = 0.0;
    for (std::size_t i = 0; i < ps.size(); ++i)
      if (ps.kind[i] == sph::Kind::Fluid) x = std::max(x, ps.pos[i].x());
    return x + 0.5 * dx;
  };
  std::vector<double> got;
  double t_prev = 0.0, z_prev = front() / a;
  for (std::size_t k = 0; k < T.size();) {
    sim.step();
    const double t = sim.time() * scale, z = front() / a;
    while (k < T.size() && t >= T[k]) {  // interpolate to the data's T
      got.push_back(z_prev + (z - z_prev) * (T[k] - t_prev) / (t - t_prev));
      ++k;
    }
    t_prev = t;
    z_prev = z;
  }
  double sum = 0.0;
  for (std::size_t k = 0; k < T.size(); ++k) sum += (got[k] - Z[k]) * (got[k] - Z[k]);
  const double rms = std::sqrt(sum / T.size());
  std::printf("dam break: Z at the data's T:");
  for (double z : got) std::printf(" %.3f", z);
  std::printf("; RMS error %.3f (of Z up to %.2f)\n", rms, Z.back());
  CHECK(rms < 0.3);                                  // about 3% of the final Z
  CHECK(std::abs(got.back() - Z.back()) < 0.5);      // and no runaway at the end
}

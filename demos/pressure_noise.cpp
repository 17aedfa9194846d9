// Pressure noise with and without density diffusion (issue #8): the RMS of the particle pressure
// about its Shepard-smoothed field (cases::pressure_noise), in the hydrostatic tank after it has
// settled and in the standard 3D dam break during and after the impact on the column.
//
//   pressure_noise [--tank-time 3] [--dam-dx 0.017] [--dam-time 0.6] [--threads 2]
//                  [--tank 1] [--dam 1]   (0: skip the tank / the dam break cases)
//                  [--from 0]             (skip the variants before this index)
//
// Prints one line per case: the noise as a percentage of rho g H and the largest layer error of
// the tank's pressure.
#include <cmath>
#include <cstdio>
#include <string>

#include "cases/args.hpp"
#include "cases/dam_break.hpp"
#include "cases/tank.hpp"

namespace {

struct Variant {
  const char* name;
  sph::DensityDiffusion diffusion;
  double alpha;
  int shepard;
};

constexpr Variant kVariants[] = {
    {"none, alpha 0.1 + Shepard/20", sph::DensityDiffusion::None, 0.1, 20},
    {"none, alpha 0.1", sph::DensityDiffusion::None, 0.1, 0},
    {"molteni, alpha 0", sph::DensityDiffusion::Molteni, 0.0, 0},
    {"fourtakas, alpha 0", sph::DensityDiffusion::Fourtakas, 0.0, 0},
    {"fourtakas, alpha 0.1", sph::DensityDiffusion::Fourtakas, 0.1, 0},
};

}  // namespace

int run(int argc, char** argv) {
  double tank_time = 3.0, dam_dx = 0.017, dam_time = 0.6;
  int threads = 2, tank = 1, dam = 1, from = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i], v = cases::option_value(argc, argv, i);
    if (a == "--tank-time") tank_time = cases::number_arg(a, v);
    else if (a == "--dam-dx") dam_dx = cases::number_arg(a, v);
    else if (a == "--dam-time") dam_time = cases::number_arg(a, v);
    else if (a == "--threads") threads = cases::int_arg(a, v);
    else if (a == "--tank") tank = cases::int_arg(a, v);
    else if (a == "--dam") dam = cases::int_arg(a, v);
    else if (a == "--from") from = cases::int_arg(a, v);
    else throw std::invalid_argument("unknown option " + a);
  }
  for (const Variant& v : kVariants) {
    if (!tank) break;
    cases::TankSpec spec;  // quasi-2D, 20 particles over 0.1 m, Approach 2
    spec.diffusion = v.diffusion;
    spec.alpha = v.alpha;
    spec.shepard_every = v.shepard;
    spec.threads = threads;
    auto sys = cases::make_tank(spec);
    sys->advance_to(tank_time);
    const double pH = 1000.0 * spec.g * spec.depth;
    const auto e = cases::hydrostatic_error(*sys, spec);
    std::printf("tank  %-30s t %.2f s: noise %.3f%% of rho g H, max layer error %.3f%%, max speed %.2f%% of sqrt(gH)\n",
                v.name, sys->time(), 100.0 * cases::pressure_noise(*sys) / pH,
                100.0 * e.max_layer_error / pH, 100.0 * e.max_speed / std::sqrt(spec.g * spec.depth));
    std::fflush(stdout);
  }
  int index = -1;
  for (const Variant& v : kVariants) {
    if (!dam) break;
    if (++index < from || v.shepard > 0) continue;
    cases::DamBreakSpec spec;
    spec.dx = dam_dx;
    spec.diffusion = v.diffusion;
    spec.alpha = v.alpha;
    spec.threads = threads;
    auto sys = cases::make_dam_break(spec);
    const double pH = 1000.0 * 9.81 * 0.3;
    std::printf("dam   %-30s", v.name);
    try {
      for (double t : {0.2, 0.4, dam_time}) {
        sys->advance_to(t);
        std::printf("  t %.2f s: %.3f%%", t, 100.0 * cases::pressure_noise(*sys) / pH);
      }
      std::printf("  of rho g H; removed %zu\n", sys->removed_total());
    } catch (const std::exception& e) {
      std::printf("  failed: %s\n", e.what());
    }
    std::fflush(stdout);
  }
  return 0;
}

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::invalid_argument& e) {  // an option, or sph::InputError
    std::fprintf(stderr, "pressure_noise: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {  // a run whose state went bad
    std::fprintf(stderr, "pressure_noise: %s\n", e.what());
  }
  return 1;
}

// Throughput benchmark: the standard 3D dam break (DualSPHysics's), K steps per thread count.
//
//   bench_dam_break [--dx 0.0085] [--h-over-dx 1.3] [--steps 100] [--threads 1,2] [--warmup 5]
//                   [--list-age N]   (N = 1: rebuild the neighbour list every step, the worst case)
//                   [--boxes N]      (N floating boxes downstream of the column, coupled through
//                                     Bullet; reports the coupling's share of the step time)
//                   [--diffusion none|molteni|fourtakas] [--alpha A]
//
// Prints particle counts, mean neighbours, steps/s, CPU time per step, fluid-particle-steps/s,
// neighbour interactions/s, wall seconds per simulated second, peak memory and bytes per
// particle, and the time per stage.
#include <sys/resource.h>

#include <time.h>

#include <chrono>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "cases/dam_break.hpp"
#include "cases/tank.hpp"
#include "fsi/world.hpp"

namespace {

// CPU seconds of the process, all threads. On a machine shared with other jobs a 1-thread run's
// CPU time hardly moves when its wall time does (time slices lost to the other jobs).
double cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

double peak_rss_bytes() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return 1024.0 * static_cast<double>(u.ru_maxrss);
}

// Pairs within the kernel support, per fluid particle (the list also holds the skin).
double mean_fluid_neighbours(const sph::FluidSystem& sys) {
  const auto& ps = sys.particles();
  const auto& nl = sys.neighbors();
  const double s2 = sys.kernel().support() * sys.kernel().support();
  double pairs = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < ps.size(); ++i) {
    if (ps.kind[i] != sph::Kind::Fluid) continue;
    ++n;
    for (auto k = nl.start[i]; k < nl.start[i + 1]; ++k)
      pairs += sys.grid().separation(ps.pos[i], ps.pos[nl.index[k]]).squaredNorm() < s2;
  }
  return pairs / n;
}

}  // namespace

int run(int argc, char** argv) {
  cases::DamBreakSpec spec;
  int steps = 100, warmup = 5;
  int list_age = 0;  // > 0: rebuild the neighbour list at least every N steps
  int boxes = 0;
  std::vector<int> threads{1, 2};
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (i + 1 >= argc) { std::fprintf(stderr, "%s needs a value\n", a.c_str()); return 2; }
    const std::string v = argv[++i];
    if (a == "--dx") spec.dx = std::stod(v);
    else if (a == "--h-over-dx") spec.h_over_dx = std::stod(v);
    else if (a == "--steps") steps = std::stoi(v);
    else if (a == "--warmup") warmup = std::stoi(v);
    else if (a == "--list-age") list_age = std::stoi(v);
    else if (a == "--boxes") boxes = std::stoi(v);
    else if (a == "--diffusion") spec.diffusion = sph::density_diffusion_from_string(v);
    else if (a == "--alpha") spec.alpha = std::stod(v);
    else if (a == "--threads") {
      threads.clear();
      std::stringstream ss(v);
      std::string t;
      while (std::getline(ss, t, ',')) threads.push_back(std::stoi(t));
    } else { std::fprintf(stderr, "unknown option %s\n", a.c_str()); return 2; }
  }
  for (int nt : threads) {
    spec.threads = nt;
    spec.max_list_age = list_age;
    // Bodies: 8 cm boxes of half the density of water on the floor downstream of the column,
    // in a row across the tank; Bullet has the tank floor as a static slab.
    fsi::World coupled(cases::make_dam_break(spec), fsi::WorldDef{});
    sph::FluidSystem* sys = &coupled.fluid_system();
    if (boxes > 0) {
      fsi::BodyDef floor;
      floor.name = "floor";
      floor.motion = rigid::Motion::Static;
      floor.half_extents = rigid::Vec3(1.0, 0.5, 0.05);
      floor.position = rigid::Vec3(0.8, 0.335, -0.05);
      floor.coupled = false;
      coupled.add_body(floor);
      for (int b = 0; b < boxes; ++b) {
        fsi::BodyDef d;
        d.name = "box " + std::to_string(b);
        d.half_extents = rigid::Vec3::Constant(0.04);
        d.density = 500.0;
        const int row = b / 5, col = b % 5;
        d.position = rigid::Vec3(1.15 + 0.12 * row, 0.0935 + 0.12 * col, 0.04);
        coupled.add_body(d);
      }
    }
    const auto step = [&] { boxes > 0 ? coupled.step() : sys->step(); };
    for (int s = 0; s < warmup; ++s) step();
    const auto before = sys->stage_times();
    const double c_before = coupled.coupling_seconds();
    const double t0 = sys->time();
    const double cpu_start = cpu_seconds();
    const auto start = std::chrono::steady_clock::now();
    for (int s = 0; s < steps; ++s) step();
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const double cpu = cpu_seconds() - cpu_start;
    const double sim = sys->time() - t0;
    const double nf = static_cast<double>(sys->fluid_count());
    const double nb = mean_fluid_neighbours(*sys);
    const double rss = peak_rss_bytes();
    std::printf("dam break dx %.4g m, h/dx %.3g, threads %d, %d coupled boxes, density diffusion %s, "
                "alpha %.3g\n", spec.dx, spec.h_over_dx, nt, boxes, sph::to_string(spec.diffusion), spec.alpha);
    std::printf("  fluid particles          %zu\n", sys->fluid_count());
    std::printf("  wall markers             %zu\n", sys->marker_count());
    std::printf("  mean neighbours (fluid)  %.1f\n", nb);
    std::printf("  steps per second         %.2f\n", steps / wall);
    std::printf("  CPU per step             %.1f ms (all threads)\n", 1e3 * cpu / steps);
    std::printf("  fluid-particle-steps/s   %.4g\n", nf * steps / wall);
    std::printf("  neighbour interactions/s %.4g\n", nf * nb * steps / wall);
    std::printf("  wall s per simulated s   %.4g (dt %.3g s)\n", wall / sim, sim / steps);
    std::printf("  peak memory              %.1f MB, %.0f bytes per particle\n", rss / 1e6,
                rss / static_cast<double>(sys->particles().size()));
    std::printf("  pressure noise           %.4g Pa (%.3g%% of rho g H), t = %.3g s\n",
                cases::pressure_noise(*sys), 100.0 * cases::pressure_noise(*sys) / (1000.0 * 9.81 * 0.3),
                sys->time());
    std::printf("  list rebuilds            %lld of %d steps\n", (long long)sys->list_builds(), steps + warmup);
    const auto& st = sys->stage_times();
    std::printf("  stage share:");
    for (int k = 0; k < sph::StageTimes::kCount; ++k)
      std::printf(" %s %.1f%%", st.names[k], 100.0 * (st.seconds[k] - before.seconds[k]) / wall);
    std::printf("\n");
    if (boxes > 0) {
      const double c = coupled.coupling_seconds() - c_before;
      std::size_t body_markers = 0;
      for (int b = 0; b < coupled.body_count(); ++b) body_markers += coupled.marker_count(coupled.body(b));
      std::printf("  body markers             %zu\n", body_markers);
      std::printf("  coupling (forces to Bullet, Bullet step, states to markers) %.2f%% of the step, "
                  "%.1f us per step\n", 100.0 * c / wall, 1e6 * c / steps);
    }
    std::fflush(stdout);
  }
  return 0;
}

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_dam_break: %s\n", e.what());
  }
  return 1;
}

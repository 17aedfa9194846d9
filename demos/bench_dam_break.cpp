// Throughput benchmark: the standard 3D dam break (DualSPHysics's), K steps per thread count.
//
//   bench_dam_break [--dx 0.0085] [--h-over-dx 1.3] [--steps 100] [--threads 1,2] [--warmup 5]
//                   [--list-age N]   (N = 1: rebuild the neighbour list every step, the worst case)
//                   [--skin S]       (the neighbour list's skin, a fraction of the support;
//                                     default sph::lattice_skin of h/dx)
//                   [--boxes N]      (N floating boxes downstream of the column, coupled through
//                                     Bullet; reports the coupling's share of the step time)
//                   [--diffusion none|molteni|fourtakas] [--alpha A] [--approach 1|2]
//                   [--end-time T]   (instead of --steps: run from rest to t = T and report wall
//                                     seconds per simulated second, list rebuilds included)
//                   [--sweep N1,N2,...] (cost per particle-step against the fluid particle
//                                     count: the same scene at the spacing that gives ~N fluid
//                                     particles, --steps steps each; "--sweep default" runs
//                                     20k, 60k, 200k, 600k, 2M)
//                   [--memory 1]     (print the engine's heap memory by part)
//                   [--backstop 0|1] (the wall backstop, SolverSettings::wall_backstop; default 1)
//
// Prints particle counts, mean neighbours, steps/s, CPU time per step, fluid-particle-steps/s,
// neighbour interactions/s, wall seconds per simulated second, peak memory and bytes per
// particle, and the time per stage. Peak memory is the process's peak resident set
// (VmHWM) during that mode alone: it is reset (/proc/self/clear_refs) before each mode.
#include <sys/resource.h>

#include <time.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "cases/args.hpp"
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

// The process's peak resident set since the last reset_peak_rss(), from /proc/self/status
// (VmHWM); the lifetime peak of getrusage where /proc is not there.
double peak_rss_bytes() {
  if (std::FILE* f = std::fopen("/proc/self/status", "r")) {
    char line[256];
    double kb = -1.0;
    while (std::fgets(line, sizeof line, f))
      if (std::strncmp(line, "VmHWM:", 6) == 0) kb = std::atof(line + 6);
    std::fclose(f);
    if (kb >= 0.0) return 1024.0 * kb;
  }
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return 1024.0 * static_cast<double>(u.ru_maxrss);
}

// Resets VmHWM to the current resident set (Linux 4.0 and later), so that each mode's peak is
// its own and not the largest earlier mode's.
void reset_peak_rss() {
  if (std::FILE* f = std::fopen("/proc/self/clear_refs", "w")) {
    std::fputs("5", f);
    std::fclose(f);
  }
}

// Pairs within the kernel support, per fluid particle (the list also holds the skin).
double mean_fluid_neighbours(const sph::FluidSystem& sys) {
  const auto& ps = sys.particles();
  std::vector<std::uint32_t> nb;
  const double s2 = sys.kernel().support() * sys.kernel().support();
  double pairs = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < ps.size(); ++i) {
    if (ps.kind[i] != sph::Kind::Fluid) continue;
    ++n;
    sys.neighbors_of(i, nb);
    for (const std::uint32_t j : nb) pairs += sys.grid().separation(ps.pos[i], ps.pos[j]).squaredNorm() < s2;
  }
  return pairs / n;
}

}  // namespace

struct Options {
  cases::DamBreakSpec spec;
  int steps = 100, warmup = 5;
  int list_age = 0;  // > 0: rebuild the neighbour list at least every N steps
  double skin = -1.0;  // >= 0: the list's skin (SolverSettings::neighbor_skin)
  int boxes = 0;
  double end_time = 0.0;       // > 0: run from rest to this time instead of `steps` steps
  std::vector<double> sweep;   // fluid particle counts of the sweep
  bool memory = false;
  std::vector<int> threads{1, 2};
};

// The water block holds 0.4 x 0.67 x 0.3 m of fluid: the spacing that gives about n particles.
double spacing_for(double n) { return std::cbrt(0.4 * 0.67 * 0.3 / n); }

struct Figures {
  double fluid = 0, markers = 0, steps = 0, wall = 0, cpu = 0, sim = 0, peak = 0, rebuilds = 0, layouts = 0;
  double peak_built = 0, peak_init = 0, peak_first = 0;  // the peak once built, initialised, after a step
};

// Builds the scene, runs it, prints its block of figures (unless quiet), returns the figures.
Figures measure(const Options& o, cases::DamBreakSpec spec, int nt, bool quiet) {
  spec.threads = nt;
  spec.max_list_age = o.list_age;
  spec.neighbor_skin = o.skin;
  reset_peak_rss();
  // Bodies: 8 cm boxes of half the density of water on the floor downstream of the column,
  // in a row across the tank; Bullet has the tank floor as a static slab.
  fsi::World coupled(cases::make_dam_break(spec), fsi::WorldDef{});
  sph::FluidSystem* sys = &coupled.fluid_system();
  if (o.boxes > 0) {
    fsi::BodyDef floor;
    floor.name = "floor";
    floor.motion = rigid::Motion::Static;
    floor.half_extents = rigid::Vec3(1.0, 0.5, 0.05);
    floor.position = rigid::Vec3(0.8, 0.335, -0.05);
    floor.coupled = false;
    coupled.add_body(floor);
    for (int b = 0; b < o.boxes; ++b) {
      fsi::BodyDef d;
      d.name = "box " + std::to_string(b);
      d.half_extents = rigid::Vec3::Constant(0.04);
      d.density = 500.0;
      const int row = b / 5, col = b % 5;
      d.position = rigid::Vec3(1.15 + 0.12 * row, 0.0935 + 0.12 * col, 0.04);
      coupled.add_body(d);
    }
  }
  const double peak_built = peak_rss_bytes();
  sys->initialize();  // the first evaluation: the first sort and list build
  const double peak_init = peak_rss_bytes();
  const auto step = [&] { o.boxes > 0 ? coupled.step() : sys->step(); };
  const int warmup = o.end_time > 0.0 ? 0 : o.warmup;
  double peak_first = 0.0;
  for (int s = 0; s < warmup; ++s) {
    step();
    if (s == 0) peak_first = peak_rss_bytes();
  }
  const auto before = sys->stage_times();
  const double c_before = coupled.coupling_seconds();
  const std::int64_t builds_before = sys->list_builds();
  const std::int64_t layouts_before = sys->grid().layouts();
  const double t0 = sys->time();
  const double cpu_start = cpu_seconds();
  const auto start = std::chrono::steady_clock::now();
  int steps = 0;
  if (o.end_time > 0.0) {
    while (sys->time() < o.end_time) {
      step();
      ++steps;
    }
  } else {
    for (; steps < o.steps; ++steps) step();
  }
  Figures f;
  f.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  f.cpu = cpu_seconds() - cpu_start;
  f.sim = sys->time() - t0;
  f.steps = steps;
  f.fluid = static_cast<double>(sys->fluid_count());
  f.markers = static_cast<double>(sys->marker_count());
  f.peak = peak_rss_bytes();
  f.peak_built = peak_built;
  f.peak_init = peak_init;
  f.peak_first = peak_first;
  f.rebuilds = static_cast<double>(sys->list_builds() - builds_before);
  f.layouts = static_cast<double>(sys->grid().layouts() - layouts_before);
  if (quiet) return f;
  const double nf = f.fluid;
  const double nb = mean_fluid_neighbours(*sys);
  const double particles = static_cast<double>(sys->particles().size());
  std::printf("dam break dx %.4g m, h/dx %.3g, threads %d, %d coupled boxes, density diffusion %s, "
              "alpha %.3g, approach %d, skin %.4g\n", spec.dx, spec.h_over_dx, nt, o.boxes,
              sph::to_string(spec.diffusion), spec.alpha, spec.approach == sph::BceApproach::Adami ? 2 : 1,
              sys->neighbor_skin());
  // OpenMP's wait policy sets what each parallel region's start and end cost: with PASSIVE an
  // idle thread sleeps at once and must be woken (on this machine, a virtual one, 12% of the
  // dam break's step on 2 threads; docs/PERFORMANCE.md), ACTIVE spins, unset spins a while.
  const char* policy = std::getenv("OMP_WAIT_POLICY");
  std::printf("  OMP_WAIT_POLICY          %s\n", policy ? policy : "(unset: libgomp spins a while, then sleeps)");
  std::printf("  fluid particles          %zu\n", sys->fluid_count());
  std::printf("  markers                  %zu\n", sys->marker_count());
  std::printf("  mean neighbours (fluid)  %.1f\n", nb);
  if (o.end_time > 0.0) std::printf("  simulated                %.4g s from rest in %d steps\n", f.sim, steps);
  std::printf("  steps per second         %.2f\n", steps / f.wall);
  std::printf("  CPU per step             %.1f ms (all threads)\n", 1e3 * f.cpu / steps);
  std::printf("  fluid-particle-steps/s   %.4g\n", nf * steps / f.wall);
  std::printf("  neighbour interactions/s %.4g\n", nf * nb * steps / f.wall);
  std::printf("  wall s per simulated s   %.4g (mean dt %.3g s)\n", f.wall / f.sim, f.sim / steps);
  std::printf("  peak memory              %.1f MB, %.0f bytes per particle (fluid plus markers)\n",
              f.peak / 1e6, f.peak / particles);
  if (f.peak_first > 0.0)
    std::printf("  peak memory by stage     %.0f bytes per particle once the scene is built, %.0f after the first "
                "evaluation, %.0f after the first step\n",
                f.peak_built / particles, f.peak_init / particles, f.peak_first / particles);
  const double noise = cases::pressure_noise(*sys);
  std::printf("  pressure noise           %.4g Pa (%.3g%% of rho g H), t = %.3g s\n", noise,
              100.0 * noise / (1000.0 * 9.81 * 0.3), sys->time());
  std::printf("  list rebuilds            %.0f of %d steps (%.0f laid out afresh)\n", f.rebuilds, steps, f.layouts);
  const auto& st = sys->stage_times();
  std::printf("  stage share:");
  for (int k = 0; k < sph::StageTimes::kCount; ++k)
    std::printf(" %s %.1f%%", st.names[k], 100.0 * (st.seconds[k] - before.seconds[k]) / f.wall);
  std::printf("\n");
  if (o.memory) {
    std::size_t total = 0;
    std::printf("  heap by part (bytes per particle):");
    for (const sph::MemoryPart& m : sys->memory_use()) {
      total += m.bytes;
      if (m.bytes > 0) std::printf(" %s %.0f,", m.name.c_str(), m.bytes / particles);
    }
    std::printf(" total %.0f\n", total / particles);
  }
  if (o.boxes > 0) {
    const double c = coupled.coupling_seconds() - c_before;
    std::size_t body_markers = 0;
    for (int b = 0; b < coupled.body_count(); ++b) body_markers += coupled.marker_count(coupled.body(b));
    std::printf("  body markers             %zu\n", body_markers);
    std::printf("  coupling (forces to Bullet, Bullet step, states to markers) %.2f%% of the step, "
                "%.1f us per step\n", 100.0 * c / f.wall, 1e6 * c / steps);
  }
  std::fflush(stdout);
  return f;
}

int run(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (i + 1 >= argc) { std::fprintf(stderr, "%s needs a value\n", a.c_str()); return 2; }
    const std::string v = argv[++i];
    const auto list = [&v] {
      std::vector<std::string> out;
      std::stringstream ss(v);
      std::string t;
      while (std::getline(ss, t, ',')) out.push_back(t);
      return out;
    };
    if (a == "--dx") o.spec.dx = cases::number_arg(a, v);
    else if (a == "--h-over-dx") o.spec.h_over_dx = cases::number_arg(a, v);
    else if (a == "--steps") o.steps = cases::int_arg(a, v);
    else if (a == "--warmup") o.warmup = cases::int_arg(a, v);
    else if (a == "--list-age") o.list_age = cases::int_arg(a, v);
    else if (a == "--skin") o.skin = cases::number_arg(a, v);
    else if (a == "--boxes") o.boxes = cases::int_arg(a, v);
    else if (a == "--diffusion") o.spec.diffusion = sph::density_diffusion_from_string(v);
    else if (a == "--alpha") o.spec.alpha = cases::number_arg(a, v);
    else if (a == "--approach") o.spec.approach = cases::int_arg(a, v) == 1 ? sph::BceApproach::Projection : sph::BceApproach::Adami;
    else if (a == "--end-time") o.end_time = cases::number_arg(a, v);
    else if (a == "--memory") o.memory = cases::int_arg(a, v) != 0;
    else if (a == "--backstop") o.spec.wall_backstop = cases::int_arg(a, v) != 0;
    else if (a == "--sweep") {
      o.sweep = v == "default" ? std::vector<double>{2e4, 6e4, 2e5, 6e5, 2e6} : std::vector<double>{};
      if (v != "default")
        for (const std::string& t : list()) o.sweep.push_back(cases::number_arg(a, t));
    } else if (a == "--threads") {
      o.threads.clear();
      for (const std::string& t : list()) o.threads.push_back(cases::int_arg(a, t));
    } else { std::fprintf(stderr, "unknown option %s\n", a.c_str()); return 2; }
  }
  if (o.sweep.empty()) {
    for (int nt : o.threads) measure(o, o.spec, nt, false);
    return 0;
  }
  // The sweep: one line per size and thread count, as CSV on stdout.
  std::printf("target,dx_m,threads,fluid,markers,steps,rebuilds,wall_ns_per_fluid_step,"
              "cpu_ns_per_fluid_step,wall_ns_per_particle_step,peak_MB,peak_bytes_per_particle\n");
  for (double n : o.sweep)
    for (int nt : o.threads) {
      cases::DamBreakSpec spec = o.spec;
      spec.dx = spacing_for(n);
      const Figures f = measure(o, spec, nt, true);
      const double all = f.fluid + f.markers;
      std::printf("%.0f,%.5g,%d,%.0f,%.0f,%.0f,%.0f,%.1f,%.1f,%.1f,%.1f,%.0f\n", n, spec.dx, nt,
                  f.fluid, f.markers, f.steps, f.rebuilds, 1e9 * f.wall / (f.fluid * f.steps),
                  1e9 * f.cpu / (f.fluid * f.steps), 1e9 * f.wall / (all * f.steps), f.peak / 1e6,
                  f.peak / all);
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

// Scaling benchmark of the MPI domain decomposition (docs/SCALE_OUT.md): the standard 3D dam
// break (DualSPHysics's, as bench_dam_break), run under mpirun.
//
//   mpirun -np P bench_mpi [--dx 0.0085] [--weak N] [--steps 40] [--warmup 5] [--threads 1]
//                          [--diffusion none|molteni|fourtakas]
//
// --weak N: the spacing that gives about N fluid particles per process (weak scaling); without
// it the spacing is --dx on any process count (strong scaling). Process 0 prints the particle
// counts, the wall time per step and its split (compute; halo refreshes; migration and ghosts
// at the list rebuilds; the bisection; the collectives: rebuild decision, time step, body
// forces), the largest over the processes of each, and the halo's bytes and messages per step.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "cases/args.hpp"
#include "cases/dam_break.hpp"
#include "fsi/mpi.hpp"
#include "sph/fluid_system.hpp"

namespace {
// The process's resident set now and at its peak (VmRSS, VmHWM), bytes.
void rss_bytes(double& now, double& peak) {
  now = peak = 0.0;
  if (std::FILE* f = std::fopen("/proc/self/status", "r")) {
    char line[256];
    while (std::fgets(line, sizeof line, f)) {
      if (std::strncmp(line, "VmRSS:", 6) == 0) now = 1024.0 * std::atof(line + 6);
      if (std::strncmp(line, "VmHWM:", 6) == 0) peak = 1024.0 * std::atof(line + 6);
    }
    std::fclose(f);
  }
}
}  // namespace

int run(fsi::MpiSession& mpi, int argc, char** argv) {
  cases::DamBreakSpec spec;
  spec.diffusion = sph::DensityDiffusion::Fourtakas;
  int steps = 40, warmup = 5;
  double weak = 0.0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i], v = cases::option_value(argc, argv, i);
    if (a == "--dx") spec.dx = cases::number_arg(a, v);
    else if (a == "--weak") weak = cases::number_arg(a, v);
    else if (a == "--steps") steps = cases::int_arg(a, v);
    else if (a == "--warmup") warmup = cases::int_arg(a, v);
    else if (a == "--threads") spec.threads = cases::int_arg(a, v);
    else if (a == "--diffusion") spec.diffusion = sph::density_diffusion_from_string(v);
    else throw std::invalid_argument("unknown option " + a);
  }
  if (steps < 1 || warmup < 0 || weak < 0.0) {
    std::fprintf(stderr, "bench_mpi: --steps needs at least 1 (got %d), --warmup at least 0 (got %d), "
                 "--weak at least 0 particles a process (got %g)\n", steps, warmup, weak);
    return 2;
  }
  // The water block holds 0.4 x 0.67 x 0.3 m (bench_dam_break's spacing_for).
  if (weak > 0.0) spec.dx = std::cbrt(0.4 * 0.67 * 0.3 / (weak * mpi.ranks()));
  std::unique_ptr<sph::Partition> part;
  if (mpi.ranks() > 1 || std::getenv("OMPI_COMM_WORLD_SIZE")) part = fsi::make_mpi_partition();
  std::unique_ptr<sph::FluidSystem> sys = cases::make_dam_break(spec);
  if (part) sys->set_partition(part.get());
  sys->initialize();
  for (int s = 0; s < warmup; ++s) sys->step();
  fsi::PartitionStats a;
  if (part) a = fsi::partition_stats(*part);
  const auto t0 = std::chrono::steady_clock::now();
  for (int s = 0; s < steps; ++s) sys->step();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  fsi::PartitionStats b;
  if (part) b = fsi::partition_stats(*part);
  // Per process: halo, migration (with the ghosts), bisection, collectives, s per step.
  const double per[4] = {(b.halo_seconds - a.halo_seconds) / steps,
                         (b.migration_seconds - a.migration_seconds - (b.rebalance_seconds - a.rebalance_seconds)) / steps,
                         (b.rebalance_seconds - a.rebalance_seconds) / steps,
                         (b.reduce_seconds - a.reduce_seconds) / steps};
  double mine[6] = {wall / steps, per[0], per[1], per[2], per[3],
                    static_cast<double>(b.halo_bytes - a.halo_bytes) / steps};
  // The largest over the processes: gathered as text (MpiSession has no reductions of its own).
  double rss = 0.0, peak = 0.0;
  rss_bytes(rss, peak);
  char line[256];
  std::snprintf(line, sizeof line, "%.9g %.9g %.9g %.9g %.9g %.9g %.9g %.9g %.9g\n", mine[0], mine[1], mine[2], mine[3],
                mine[4], mine[5], static_cast<double>(b.halo_messages - a.halo_messages) / steps, rss, peak);
  const std::string all = fsi::MpiSession::gather(line);
  if (mpi.rank() != 0) return 0;
  double most[7] = {0, 0, 0, 0, 0, 0, 0}, sum[7] = {0, 0, 0, 0, 0, 0, 0};
  std::size_t at = 0;
  std::string compute = "  compute per process (step - communication):";
  std::string memory = "  resident memory per process at the end:";
  for (int r = 0; r < mpi.ranks(); ++r) {
    double v[9];
    int used = 0;
    std::sscanf(all.c_str() + at, "%lf %lf %lf %lf %lf %lf %lf %lf %lf%n", &v[0], &v[1], &v[2], &v[3], &v[4], &v[5],
                &v[6], &v[7], &v[8], &used);
    at += used + 1;
    char m[64];
    std::snprintf(m, sizeof m, " %.0f (peak %.0f) MB", v[7] / 1e6, v[8] / 1e6);
    memory += m;
    char c[32];
    std::snprintf(c, sizeof c, " %.4f s", v[0] - v[1] - v[2] - v[3] - v[4]);
    compute += c;
    for (int k = 0; k < 7; ++k) {
      most[k] = std::max(most[k], v[k]);
      sum[k] += v[k];
    }
  }
  const double comm = most[1] + most[2] + most[3] + most[4];
  std::printf("bench_mpi: %d processes x %d threads, dx %.6g m, %zu fluid + %zu markers (%.0f fluid per process)\n",
              mpi.ranks(), sys->threads(), spec.dx, sys->fluid_count(), sys->marker_count(),
              static_cast<double>(sys->fluid_count()) / mpi.ranks());
  if (part) {
    std::printf("  owned per process:");
    for (const auto c : b.owned) std::printf(" %lld", static_cast<long long>(c));
    std::printf("  (imbalance %.1f%%)\n  ghosts per process:", 100.0 * b.imbalance);
    for (const auto c : b.ghosts) std::printf(" %lld", static_cast<long long>(c));
    std::printf("\n");
  }
  std::printf("  wall per step %.4f s (slowest process), %.4g fluid-particle-steps/s\n", most[0],
              static_cast<double>(sys->fluid_count()) / most[0]);
  std::printf("  per step, slowest process: halo %.4f s, migration %.4f s, bisection %.4f s, collectives %.4f s"
              " (communication %.1f%% of the step); compute %.4f s\n",
              most[1], most[2], most[3], most[4], 100.0 * comm / most[0], most[0] - comm);
  std::printf("%s\n%s\n", compute.c_str(), memory.c_str());
  std::printf("  halo per step: %.0f bytes and %.1f messages sent per process (mean)\n", sum[5] / mpi.ranks(),
              sum[6] / mpi.ranks());
  return 0;
}

int main(int argc, char** argv) {
  fsi::MpiSession mpi(argc, argv);
  try {
    return run(mpi, argc, argv);
  } catch (const std::invalid_argument& e) {  // an option, or sph::InputError (a bad --dx, say)
    std::fprintf(stderr, "bench_mpi: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {  // a run whose state went bad
    std::fprintf(stderr, "bench_mpi: %s\n", e.what());
  }
  return 1;
}

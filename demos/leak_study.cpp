// Walls that hold (issue #8): violent 3D dam breaks in closed and open tanks, with and without an
// obstacle, counting the fluid that gets into or through the walls (cases::LeakCounter, the
// counter of tests/test_leaks.cpp), checked after every step.
//
//   leak_study [--n 20] [--h-over-dx 1.3] [--alpha 0.02] [--diffusion fourtakas]
//              [--closed 1] [--obstacle 0] [--approach 2] [--c0 25] [--end-time 2]
//              [--threads 1] [--report-every 0.1] [--trace 0] [--watch ID --watch-from T]
//
// The scene is cases::make_leak_tank (demos/cases/leaks.hpp). Prints a line every
// --report-every seconds and a summary line; --trace 1 prints each particle that first gets
// past dx/2 (time, position, velocity, density, pressure) and each one removed (where it was last
// seen); --watch ID prints, every 10 steps from --watch-from T, that particle's state and its
// pressure accelerations from markers and fluid.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

#include "cases/args.hpp"
#include "cases/leaks.hpp"

namespace {

// Diagnostics for --watch: the pressure accelerations of particle i from the markers and from
// the fluid (TR-2015-09 Eq. (5), pressure term), and the kernel sums of each, by brute force.
void watch(const sph::FluidSystem& sys, const cases::LeakCounter& leaks, std::int64_t id) {
  const auto& ps = sys.particles();
  std::size_t i = ps.size();
  for (std::size_t k = 0; k < ps.size(); ++k)
    if (ps.id[k] == id) i = k;
  if (i == ps.size()) return;
  const auto& K = sys.kernel();
  const double pa = ps.p[i] / (ps.rho[i] * ps.rho[i]);
  sph::Vec3 a_m = sph::Vec3::Zero(), a_f = sph::Vec3::Zero();
  double sw_m = 0.0, sw_f = 0.0, pw = 0.0;
  for (std::size_t j = 0; j < ps.size(); ++j) {
    if (j == i) continue;
    const sph::Vec3 d = ps.pos[i] - ps.pos[j];
    const double r = d.norm();
    if (!(r < K.support())) continue;
    const sph::Vec3 a = -ps.mass[j] * (pa + ps.p[j] / (ps.rho[j] * ps.rho[j])) * K.F(r) * d;
    const double V = ps.mass[j] / ps.rho[j];
    if (ps.kind[j] == sph::Kind::Fluid) a_f += a, sw_f += V * K.W(r);
    else a_m += a, sw_m += V * K.W(r), pw += V * K.W(r) * ps.p[j];
  }
  const auto& x = ps.pos[i];
  const sph::Vec3 a_i = ps.kind[i] == sph::Kind::Fluid ? ps.fluid_acc(i) : sph::Vec3::Zero();  // a marker has none
  std::printf("  watch t %.4f id %lld x (%.4f %.4f %.4f) depth %.3f dx v (%.3f %.3f %.3f) rho %.2f "
              "p %.1f | a (%.2f %.2f %.2f) a_p,markers (%.2f %.2f %.2f) a_p,fluid "
              "(%.2f %.2f %.2f) | sum VW markers %.3f fluid %.3f, marker p %.1f\n",
              sys.time(), static_cast<long long>(id), x.x(), x.y(), x.z(), leaks.depth(x) / sys.dx(),
              ps.vel[i].x(), ps.vel[i].y(), ps.vel[i].z(), ps.rho[i], ps.p[i],
              a_i.x(), a_i.y(), a_i.z(), a_m.x(), a_m.y(), a_m.z(), a_f.x(),
              a_f.y(), a_f.z(), sw_m, sw_f, sw_m > 0 ? pw / sw_m : 0.0);
}

}  // namespace

int main(int argc, char** argv) {
  cases::LeakSpec spec;
  double end = 2.0, every = 0.1;
  int approach = 2, trace = 0;
  long long watch_id = -1;
  double watch_from = 0.0;
  std::string diffusion = "fourtakas";
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // a line at a time into a log file too
  for (int i = 1; i < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "-h" || a == "--help" || i + 1 >= argc) {
      std::fprintf(a == "-h" || a == "--help" ? stdout : stderr, "%s%s",
                   a == "-h" || a == "--help" ? "" : ("option " + a + " needs a value\n").c_str(),
                   "usage: leak_study [--n 20] [--h-over-dx 1.3] [--alpha 0.02] [--diffusion fourtakas] [--closed 1]\n"
                   "  [--obstacle 0] [--approach 2] [--c0 25] [--end-time 2] [--threads 1] [--report-every 0.1]\n"
                   "  [--trace 0] [--watch ID --watch-from T]\n");
      return a == "-h" || a == "--help" ? 0 : 2;
    }
    const std::string v = argv[i + 1];
    try {
      if (a == "--n") spec.n = cases::int_arg(a, v);
      else if (a == "--h-over-dx") spec.h_over_dx = cases::number_arg(a, v);
      else if (a == "--alpha") spec.alpha = cases::number_arg(a, v);
      else if (a == "--diffusion") diffusion = v;
      else if (a == "--closed") spec.closed = cases::int_arg(a, v) != 0;
      else if (a == "--obstacle") spec.obstacle = cases::int_arg(a, v) != 0;
      else if (a == "--approach") approach = cases::int_arg(a, v);
      else if (a == "--c0") spec.c0 = cases::number_arg(a, v);
      else if (a == "--end-time") end = cases::number_arg(a, v);
      else if (a == "--threads") spec.threads = cases::int_arg(a, v);
      else if (a == "--report-every") every = cases::number_arg(a, v);
      else if (a == "--trace") trace = cases::int_arg(a, v);
      else if (a == "--watch") watch_id = cases::integer_arg(a, v);
      else if (a == "--watch-from") watch_from = cases::number_arg(a, v);
      else { std::fprintf(stderr, "unknown option %s\n", a.c_str()); return 2; }
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "leak_study: %s\n", e.what());
      return 2;
    }
  }
  char label[256];
  std::snprintf(label, sizeof label, "n %d h/dx %.2f alpha %.3g %s %s%s approach%d", spec.n,
                spec.h_over_dx, spec.alpha, diffusion.c_str(), spec.closed ? "closed" : "open",
                spec.obstacle ? "+obstacle" : "", approach);
  const auto t0 = std::chrono::steady_clock::now();
  const auto wall = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  try {
    spec.diffusion = sph::density_diffusion_from_string(diffusion);
    spec.approach = approach == 1 ? sph::BceApproach::Projection : sph::BceApproach::Adami;
    auto sys = cases::make_leak_tank(spec);
    cases::LeakCounter leaks(*sys, cases::leak_geometry(spec));
    double next = every;
    long steps = 0;
    while (sys->time() < end) {
      sys->step();
      ++steps;
      const std::size_t removed_before = leaks.removals.size();
      leaks.check(*sys);
      const auto& ps = sys->particles();
      if (watch_id >= 0 && sys->time() >= watch_from && steps % 10 == 0) watch(*sys, leaks, watch_id);
      if (trace)
        for (std::size_t i : leaks.new_entries)
          std::printf("  entered: t %.4f id %lld x (%.4f %.4f %.4f) depth %.2f dx v (%.2f %.2f %.2f) "
                      "rho %.1f p %.0f\n",
                      sys->time(), static_cast<long long>(ps.id[i]), ps.pos[i].x(), ps.pos[i].y(),
                      ps.pos[i].z(), leaks.depth(ps.pos[i]) / sys->dx(), ps.vel[i].x(), ps.vel[i].y(),
                      ps.vel[i].z(), ps.rho[i], ps.p[i]);
      if (trace)
        for (std::size_t k = removed_before; k < leaks.removals.size(); ++k) {
          const auto& r = leaks.removals[k];
          std::printf("  removed: t %.4f id %lld, last seen at (%.4f %.4f %.4f) depth %.2f dx rho %.1f%s\n", r.time,
                      static_cast<long long>(r.id), r.last_at.x(), r.last_at.y(), r.last_at.z(), r.last_depth,
                      r.last_rho, r.spilled ? ", spilled" : "");
        }
      if (sys->time() >= next - 1e-12) {
        next += every;
        std::printf("t %.2f steps %ld past %ld entered %ld through %ld deepest %.2f dx spilled %ld "
                    "removed %zu vmax %.2f wall %.0f s\n",
                    sys->time(), steps, leaks.past_now, leaks.entered, leaks.through, leaks.deepest,
                    leaks.spilled, sys->removed_total(), sys->max_fluid_speed(), wall());
      }
    }
    const auto& r = sys->removed_by_reason();
    std::printf("%s: %zu fluid, t %.2f s, %ld steps, past dx/2 now %ld worst %ld, entered %ld, through "
                "%ld, deepest %.2f dx (t %.3f at %.3f %.3f %.3f), spilled %ld, removed %zu (out of domain "
                "%zu, too fast %zu, density %zu; spilled %ld, not spilled %ld), backstopped %zu, wall %.0f s\n",
                label, sys->fluid_count(), sys->time(), steps, leaks.past_now, leaks.past_worst,
                leaks.entered, leaks.through, leaks.deepest, leaks.deepest_time, leaks.deepest_at.x(),
                leaks.deepest_at.y(), leaks.deepest_at.z(), leaks.spilled, sys->removed_total(), r[0],
                r[1], r[2], leaks.removed_spilled, leaks.removed_inside, sys->backstopped(), wall());
  } catch (const std::exception& e) {
    std::printf("%s: failed after %.0f s: %s\n", label, wall(), e.what());
    return 1;
  }
  return 0;
}

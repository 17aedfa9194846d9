// Transient Poiseuille flow of TR-2015-09 Sec. 3.1 (channel 1 x 0.2 x 1 mm, F = 0.1 m/s^2,
// water), for Approach 1 and Approach 2: prints the RMS velocity error against the exact series
// at each check time and writes the layer profiles for the plot.
//
//   poiseuille_demo [--full] [--nz N] [--out FILE.csv] [--approach 1|2|both] [--couette V0]
//                   [--h-over-dx R] [--c-factor C] [--kernel cubic_spline|wendland_c2] [--end T]
//
// By default the periodic slab is 0.2 x 0.2 mm (the flow does not vary along x); --full runs
// the report's 1 mm long channel.
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>

#include "cases/args.hpp"
#include "cases/channel.hpp"

int run(int argc, char** argv) {
  cases::ChannelSpec spec;
  std::string out = "poiseuille_profiles.csv";
  std::string which = "both";
  double t_end = 1.0;
  bool full = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) { std::fprintf(stderr, "%s needs a value\n", a.c_str()); std::exit(2); }
      return argv[++i];
    };
    if (a == "--nz") spec.nz = cases::int_arg(a, next());
    else if (a == "--full") full = true;
    else if (a == "--out") out = next();
    else if (a == "--approach") which = next();
    else if (a == "--couette") { spec.top_velocity = cases::number_arg(a, next()); spec.force = 0.0; }
    else if (a == "--threads") spec.threads = cases::int_arg(a, next());
    else if (a == "--h-over-dx") spec.h_over_dx = cases::number_arg(a, next());
    else if (a == "--c-factor") spec.c_factor = cases::number_arg(a, next());
    else if (a == "--kernel") spec.kernel = sph::kernel_from_string(next());
    else if (a == "--end") t_end = cases::number_arg(a, next());
    else { std::fprintf(stderr, "unknown option %s\n", a.c_str()); return 2; }
  }
  spec.lx = full ? 1e-3 : 0.2e-3;
  const double times[] = {0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 3.0, 4.0, 5.0};  // to --end (soak: 5 s)
  std::ofstream csv(out);
  csv << "approach,t,z,u_sph,u_exact\n";
  const char* title = spec.top_velocity != 0.0 ? "Couette" : "Poiseuille";
  std::printf("Transient %s flow, channel %.2g x %.2g x %.2g mm, %d particles across, h = %.3g dx, "
              "u_max = %.6g m/s\n", title, spec.lx * 1e3, spec.ly * 1e3, spec.L * 1e3, spec.nz,
              spec.h_over_dx, spec.u_max());
  for (int ap = 1; ap <= 2; ++ap) {
    if (which != "both" && which != std::to_string(ap)) continue;
    spec.approach = ap == 1 ? sph::BceApproach::Projection : sph::BceApproach::Adami;
    auto sys = cases::make_channel(spec);
    std::printf("Approach %d: %zu fluid particles, %zu markers\n", ap, sys->fluid_count(), sys->marker_count());
    std::printf("  %8s %14s %14s %14s %8s\n", "t [s]", "RMS/u_max [%]", "max/u_max [%]", "cross/u_max[%]", "steps");
    for (double t : times) {
      if (t > t_end + 1e-12) break;
      sys->advance_to(t);
      const auto e = cases::profile_error(*sys, spec);
      std::printf("  %8.3f %14.4f %14.4f %14.4f %8lld\n", t, 100 * e.rms / spec.u_max(),
                  100 * e.max / spec.u_max(), 100 * e.cross / spec.u_max(), (long long)sys->step_count());
      for (const auto& r : cases::layer_profile(*sys, spec))
        csv << ap << "," << t << "," << r[0] << "," << r[1] << "," << r[2] << "\n";
    }
    const auto& st = sys->stage_times();
    std::printf("  stage seconds:");
    for (int k = 0; k < sph::StageTimes::kCount; ++k) std::printf(" %s %.2f", st.names[k], st.seconds[k]);
    std::printf(" (total %.2f)\n", st.total());
  }
  std::printf("profiles written to %s\n", out.c_str());
  return 0;
}

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::invalid_argument& e) {  // sph::InputError, or a number that did not parse
    std::fprintf(stderr, "poiseuille_demo: bad input: %s\n", e.what());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "poiseuille_demo: %s\n", e.what());
  }
  return 1;
}

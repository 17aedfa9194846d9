// Resolution studies (issue #8 item 6, docs/VALIDATION.md "Resolution studies"): a fixed cube or
// sphere submerged in a 3D tank (fluid force against rho g V) or a box of density 500 floating
// in one (draft against half its height), at a given number of particles across the body.
//
//   resolution_study --case cube|sphere|floating --across 8 [--approach 2] [--threads 1]
//                    [--margin 1] [--size 0.04] [--settle 0.3] [--end 0.6]
//                    [--damping fourtakas|shepard] [--alpha 0.1] [--release 0.1]
//                    [--relax N]       (BodyDef::relax_fluid: the fluid relaxed against the body)
//                    [--series FILE]   (the figure after every step: t, value)
//
// Prints the figure and one CSV line (its damping column ends in "relaxed N" with --relax N):
//   csv,case,approach,across,margin,damping,dx,width,depth,fluid,markers,steps,wall_s,t_settle,t_end,
//       figure,expected,error_pct,min,max,extra,volume_draft_error_pct
// (extra: the horizontal force for a submerged body, N; the largest body speed when floating, m/s;
// volume_draft_error_pct: floating, the draft from the level the fluid's volume gives, error in %).
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>

#include "cases/args.hpp"
#include "cases/body_tank.hpp"

int main(int argc, char** argv) {
  cases::BodyTankSpec s;
  std::string damping = "fourtakas", series;
  bool end_given = false, settle_given = false;
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i], v = cases::option_value(argc, argv, i);
      if (a == "--case") s.body = cases::parse_body_case(v);
      else if (a == "--across") s.across = cases::int_arg(a, v);
      else if (a == "--approach") {
        if (v != "1" && v != "2") throw std::invalid_argument("--approach must be 1 or 2 (got " + v + ")");
        s.approach = v == "1" ? sph::BceApproach::Projection : sph::BceApproach::Adami;
      } else if (a == "--threads") s.threads = cases::int_arg(a, v);
      else if (a == "--margin") s.margin = cases::number_arg(a, v);
      else if (a == "--size") s.size = cases::number_arg(a, v);
      else if (a == "--settle") { s.t_settle = cases::number_arg(a, v); settle_given = true; }
      else if (a == "--end") { s.t_end = cases::number_arg(a, v); end_given = true; }
      else if (a == "--alpha") s.alpha = cases::number_arg(a, v);
      else if (a == "--relax") s.relax = cases::int_arg(a, v);
      else if (a == "--release") s.release = cases::number_arg(a, v);
      else if (a == "--damping") {
        if (v != "shepard" && v != "fourtakas")
          throw std::invalid_argument("--damping must be shepard or fourtakas (got " + v + ")");
        damping = v;
      } else if (a == "--series") series = v;
      else throw std::invalid_argument("unknown option " + a);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "resolution_study: %s\n", e.what());
    return 2;
  }
  if (damping == "shepard") {  // the tank tests' damping (cases::damped_tank)
    s.shepard_every = 20;
    s.diffusion = sph::DensityDiffusion::None;
  }
  if (s.body == cases::BodyCase::Floating) {  // the heave needs longer to settle
    if (!settle_given) s.t_settle = 1.0;
    if (!end_given) s.t_end = 2.0;
  }
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> out(nullptr, &std::fclose);
  if (!series.empty()) {
    out.reset(std::fopen(series.c_str(), "w"));
    if (!out) { std::fprintf(stderr, "resolution_study: cannot write %s\n", series.c_str()); return 2; }
    std::fprintf(out.get(), "t,%s\n", s.body == cases::BodyCase::Floating ? "draft_m" : "force_z_N");
  }
  long k = 0;
  cases::BodyTankResult r;
  try {  // bad input the engine finds (a negative --relax, say) or a run whose state went bad
    r = cases::run_body_tank(s, [&](double t, double v) {
      if (out && k++ % 10 == 0) std::fprintf(out.get(), "%.6f,%.8g\n", t, v);
    });
  } catch (const std::exception& e) {
    std::fprintf(stderr, "resolution_study: %s\n", e.what());
    return 1;
  }
  const bool fl = s.body == cases::BodyCase::Floating;
  // Computed here: run_body_tank leaves BodyTankResult::error at 0 since d4f6cba.
  const double error = (r.figure - r.expected) / r.expected;
  const int approach = s.approach == sph::BceApproach::Adami ? 2 : 1;
  std::printf("%s, Approach %d, %d across (dx = %.5g m), tank %.4g x %.4g m, water %.4g m, %zu fluid, "
              "%zu markers, %zu removed, %ld steps, %.1f s wall\n",
              cases::to_string(s.body), approach, s.across, r.dx, r.width, r.width, r.depth, r.fluid,
              r.markers, r.removed, r.steps, r.wall_seconds);
  std::printf("%s over t = %.2f-%.2f s: %.6g %s (expected %.6g, error %+.2f%%), range %.6g - %.6g, %s %.3g\n",
              fl ? "draft" : "vertical force", s.t_settle, s.t_end, r.figure, fl ? "m" : "N", r.expected,
              100.0 * error, r.min, r.max, fl ? "max body speed (m/s)" : "horizontal force (N)",
              fl ? r.max_speed : r.horizontal);
  if (fl)
    std::printf("free surface measured away from the box: %.6g m; from the volume: level %.6g m, draft %.6g m "
                "(error %+.2f%%)\n",
                r.level, r.volume_level, r.volume_draft, 100.0 * (r.volume_draft - r.expected) / r.expected);
  std::printf("csv,%s,%d,%d,%g,%s,%.6g,%.6g,%.6g,%zu,%zu,%ld,%.1f,%g,%g,%.8g,%.8g,%.4f,%.8g,%.8g,%.4g,%s\n",
              cases::to_string(s.body), approach, s.across, s.margin,
              (s.relax > 0 ? damping + " relaxed " + std::to_string(s.relax) : damping).c_str(), r.dx, r.width,
              r.depth, r.fluid, r.markers, r.steps, r.wall_seconds, s.t_settle, s.t_end, r.figure,
              r.expected, 100.0 * error, r.min, r.max, fl ? r.max_speed : r.horizontal,
              fl ? std::to_string(100.0 * (r.volume_draft - r.expected) / r.expected).c_str() : "");
  return 0;
}

// fsi-run: runs a scene file (docs/SCENES.md), or the embedded default scene without one.
//
//   fsi-run [SCENE.json] [--out DIR] [--threads N] [--end-time T] [--set key.path=value ...]
//           [--checkpoint-every T] [--max-memory M] [--print-scene] [--keys]
//   fsi-run --restart DIR/checkpoint_NNNNNN.h5 [--end-time T] [--threads N]
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <memory>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "fsi/checkpoint.hpp"
#include "fsi/mpi.hpp"
#include "fsi/output.hpp"
#include "fsi/scene.hpp"

namespace {

std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};  // the signal that stopped the run

// SIGINT (Ctrl-C), SIGTERM (a scheduler's preemption) and SIGHUP stop the run at the end of the
// step; SIGTERM and SIGHUP (and SIGINT with --checkpoint-every) then write a checkpoint.
extern "C" void on_signal(int sig) {
  g_signal.store(sig);
  g_stop.store(true);
}

const char* kUsage =
    "usage: fsi-run [SCENE.json] [--out DIR] [--threads N] [--end-time T] [--set key.path=value ...]\n"
    "               [--checkpoint-every T] [--max-memory M] [--print-scene] [--keys]\n"
    "       fsi-run --restart DIR/checkpoint_NNNNNN.h5 [--end-time T] [--threads N]\n"
    "  SCENE.json      the scene (docs/SCENES.md); without one, the embedded default scene:\n"
    "                  a 3D dam break hitting a floating box (demos/scenes/dam_break_box.json)\n"
    "  --out DIR       output directory (default: the scene's output.directory)\n"
    "  --threads N     OpenMP threads (0: OpenMP's default)\n"
    "  --end-time T    simulated time to run to, s\n"
    "  --set k=v       override a scene key by its dotted path, e.g. --set bodies[0].density=600\n"
    "                  or --set solver.spacing=0.01 (the value is JSON, else a string)\n"
    "  --max-memory M  refuse a scene whose particles would need more than M bytes (suffix K, M,\n"
    "                  G or T; default: the machine's physical memory)\n"
    "  --checkpoint-every T  write DIR/checkpoint_NNNNNN.h5 every T simulated seconds, keeping\n"
    "                  the last two (also output.checkpoint_interval); SIGTERM and SIGHUP write\n"
    "                  one and stop (exit 143, 129), as Ctrl-C stops (exit 130)\n"
    "  --restart F     continue the run of checkpoint F in its directory, bit for bit\n"
    "  --print-scene   print the resolved scene (every key) and exit\n"
    "  --keys          print the table of scene keys (Markdown) and exit\n";

// "8G" -> 8e9 bytes; InputError naming the option otherwise.
double parse_bytes(const std::string& text) {
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  const std::string unit = text.substr(used);
  const double scale = unit.empty() ? 1.0 : unit == "K" ? 1e3 : unit == "M" ? 1e6 : unit == "G" ? 1e9 : unit == "T" ? 1e12 : 0.0;
  if (used == 0 || scale == 0.0 || !(v > 0.0) || !std::isfinite(v))
    throw fsi::InputError("--max-memory must be a positive number of bytes with an optional K, M, G or T, got \"" +
                          text + "\"");
  return v * scale;
}

std::string format_duration(double s) {
  char buf[32];
  if (s < 60.0) std::snprintf(buf, sizeof buf, "%.0fs", s);
  else if (s < 3600.0) std::snprintf(buf, sizeof buf, "%dm%02ds", int(s / 60), int(s) % 60);
  else std::snprintf(buf, sizeof buf, "%dh%02dm", int(s / 3600), int(s / 60) % 60);
  return buf;
}

}  // namespace

int main(int argc, char** argv) {
  // Under mpirun: one process of a domain decomposition (docs/SCALE_OUT.md). Process 0 prints
  // the progress; every process prints the errors that are its own.
  fsi::MpiSession mpi(argc, argv);
  if (mpi.rank() != 0 && !std::freopen("/dev/null", "w", stdout)) return 1;
  std::string scene_path, out_dir, restart;
  std::vector<std::string> sets;
  bool print_scene = false;
  double max_memory = 0.0;  // 0: physical memory
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      const auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw fsi::InputError(a + " needs a value");
        return argv[++i];
      };
      if (a == "-h" || a == "--help") {
        std::cout << kUsage;
        return 0;
      } else if (a == "--keys") {
        std::cout << fsi::schema_markdown();
        return 0;
      } else if (a == "--print-scene") {
        print_scene = true;
      } else if (a == "--max-memory") {
        max_memory = parse_bytes(value());
      } else if (a == "--out") {
        out_dir = value();
      } else if (a == "--threads") {
        sets.push_back("threads=" + value());
      } else if (a == "--end-time") {
        sets.push_back("end_time=" + value());
      } else if (a == "--checkpoint-every") {
        sets.push_back("output.checkpoint_interval=" + value());
      } else if (a == "--restart") {
        restart = value();
      } else if (a == "--set") {
        sets.push_back(value());
      } else if (a.rfind("--", 0) == 0) {
        std::cerr << "fsi-run: unknown option " << a << "\n" << kUsage;
        return 2;
      } else if (scene_path.empty()) {
        scene_path = a;
      } else {
        std::cerr << "fsi-run: one scene file only (got " << scene_path << " and " << a << ")\n";
        return 2;
      }
    }
  } catch (const std::exception& e) {
    if (mpi.rank() == 0) std::cerr << "fsi-run: " << e.what() << "\n" << kUsage;
    return 2;
  }

  if (!restart.empty() && !scene_path.empty()) {
    std::cerr << "fsi-run: --restart takes the scene from the checkpoint, got a scene file too (" << scene_path << ")\n";
    return 2;
  }
  fsi::Scene scene;
  fsi::CheckpointInfo checkpoint;
  if (!restart.empty()) {
    try {
      checkpoint = fsi::read_checkpoint_info(restart);
      fsi::Json raw = fsi::parse_json(checkpoint.scene, restart + " (its scene)");
      for (const std::string& s : sets) fsi::apply_override(raw, s);
      scene = fsi::parse_scene(raw, "");
      // The same directory as the run it continues: the checkpoint's (or --out).
      const std::filesystem::path dir = std::filesystem::path(restart).parent_path();
      scene.output.directory = !out_dir.empty() ? out_dir : dir.empty() ? std::string(".") : dir.string();
    } catch (const std::exception& e) {
      if (mpi.rank() == 0) std::cerr << "fsi-run: " << e.what() << "\n";
      return 2;
    }
  } else {
    try {
      const std::string source = scene_path.empty() ? "default scene" : scene_path;
      fsi::Json raw = fsi::parse_json(
          scene_path.empty() ? fsi::default_scene_text() : fsi::read_text_file(scene_path), source);
      for (const std::string& s : sets) fsi::apply_override(raw, s);
      // Mesh files are relative to the scene file's directory (docs/SCENES.md), not to the cwd.
      scene = fsi::parse_scene(raw, scene_path.empty() ? "" : std::filesystem::path(scene_path).parent_path().string());
      if (!out_dir.empty()) scene.output.directory = out_dir;
    } catch (const std::exception& e) {  // fsi::InputError, or anything else the input caused
      if (mpi.rank() == 0) std::cerr << "fsi-run: " << (scene_path.empty() ? "" : scene_path + ": ") << e.what() << "\n";
      return 2;
    }
  }
  if (print_scene) {
    std::cout << fsi::to_json(scene).dump(2) << "\n";
    return 0;
  }

  const bool tty = isatty(STDOUT_FILENO);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::signal(SIGHUP, on_signal);
  try {
    const std::string what = !restart.empty() ? "the run of " + restart
                             : scene_path.empty() ? "the default scene (dam break hitting a floating box)" : scene_path;
    std::printf("fsi-run %s: %s\n", fsi::engine_version(), what.c_str());
    std::fflush(stdout);
    std::unique_ptr<sph::Partition> partition;
    if (mpi.ranks() > 1) partition = fsi::make_mpi_partition();
    fsi::World sim = fsi::build_world(scene, max_memory, partition.get());
    std::unique_ptr<fsi::OutputWriter> writer;
    if (!restart.empty()) {
      try {
        fsi::read_checkpoint(sim, restart, fsi::to_json(scene).dump());
        writer = std::make_unique<fsi::OutputWriter>(sim, scene.output, scene.output.directory, &scene,
                                                     fsi::parse_json(checkpoint.output, restart), restart);
      } catch (const fsi::IoError& e) {  // a damaged checkpoint is the input's fault here
        if (mpi.ranks() > 1) {
          // Maybe this process's alone (a file its node cannot read): the others may be past
          // the read already, so all stop here.
          std::fprintf(stderr, "fsi-run (process %d of %d): %s\n", mpi.rank(), mpi.ranks(), e.what());
          fsi::MpiSession::abort_all(2);
        }
        throw fsi::InputError(e.what());
      }
      std::printf("restarted from %s at t = %.9g s, step %lld\n", restart.c_str(), sim.time(),
                  static_cast<long long>(sim.steps()));
    } else {
      writer = std::make_unique<fsi::OutputWriter>(sim, scene.output, scene.output.directory, &scene);
    }
    fsi::OutputWriter& out = *writer;
    std::printf("%zu fluid particles, %zu markers, %d bodies, %d threads%s; output in %s every %g s\n",
                sim.fluid_count(), sim.marker_count(), sim.body_count(), sim.fluid_system().threads(),
                mpi.ranks() > 1 ? (" x " + std::to_string(mpi.ranks()) + " processes").c_str() : "",
                scene.output.directory.c_str(), scene.output.interval);
    std::fflush(stdout);
    auto last_print = std::chrono::steady_clock::now() - std::chrono::seconds(10);
    int last_frames = 0;
    const auto progress = [&](const fsi::Progress& p) {
      const auto now = std::chrono::steady_clock::now();
      // On a terminal the line is rewritten in place ten times a second; otherwise one line per
      // output frame.
      if (tty ? now - last_print < std::chrono::milliseconds(100) : out.frames() == last_frames) return;
      last_print = now;
      last_frames = out.frames();
      char line[256];
      char removed[48] = "";
      if (p.removed > 0) std::snprintf(removed, sizeof removed, "  removed %zu", p.removed);
      std::snprintf(line, sizeof line,
                    "t = %.4f / %.4g s  step %lld  dt %.3g s  %.3g particle-steps/s%s  left %s",
                    p.time, p.end_time, static_cast<long long>(p.steps), p.dt,
                    p.particle_steps_per_second, removed, format_duration(p.eta_seconds).c_str());
      if (tty) std::printf("\r%s\033[K", line);  // rewrite in place, clear the rest
      else std::printf("%s\n", line);
      std::fflush(stdout);
    };
    // Checkpoints at each multiple of the interval (the first step that reaches it).
    const double every = scene.output.checkpoint_interval;
    double next_checkpoint = every > 0.0 ? std::floor(sim.time() / every * (1.0 + 1e-12)) + 1.0 : 0.0;
    double last_checkpoint_time = restart.empty() ? -1.0 : sim.time();
    const auto checkpoint_now = [&] {
      const std::string path = out.write_checkpoint();
      last_checkpoint_time = sim.time();
      if (tty) std::printf("\n");
      std::printf("checkpoint %s (t = %.9g s, step %lld)\n", path.c_str(), sim.time(),
                  static_cast<long long>(sim.steps()));
      std::fflush(stdout);
    };
    const auto after_step = [&] {
      if (every > 0.0 && sim.time() >= next_checkpoint * every * (1.0 - 1e-12)) {
        checkpoint_now();
        next_checkpoint = std::floor(sim.time() / every * (1.0 + 1e-12)) + 1.0;
      }
    };
    fsi::RunResult r = fsi::run(sim, out, scene.end_time, &g_stop, progress, after_step);
    const int sig = g_signal.load();
    const bool at_stop = r.status == "interrupted" && (sig == SIGTERM || sig == SIGHUP || every > 0.0);
    // At the end too: a later run can go on from there (--restart ... --end-time).
    const bool at_end = r.status == "completed" && every > 0.0;
    if ((at_stop || at_end) && last_checkpoint_time != sim.time()) {
      try {
        checkpoint_now();
      } catch (const std::exception& e) {
        r.status = "failed";
        r.error = std::string("the checkpoint at the ") + (at_stop ? "stop" : "end") + " could not be written: " + e.what();
        try {
          out.write_run_info(r.status, r.error, r.wall_seconds);
        } catch (const std::exception&) {  // the same disk: the message below says why
        }
      }
    }
    if (tty) std::printf("\n");
    std::printf("%s: t = %.6g s, %lld steps, %.1f s wall, %d frames in %s\n", r.status.c_str(),
                sim.time(), static_cast<long long>(sim.steps()), r.wall_seconds, out.frames(),
                out.directory().c_str());
    if (out.solids_entered_most() > 0 && mpi.rank() == 0)
      std::printf("warning: at one frame %zu fluid particles stood past the first marker layer of a wall or body "
                  "(the deepest %.2f spacings inside %s; run.json fluid_in_solids)\n",
                  out.solids_entered_most(), out.solids_deepest() / sim.fluid_system().dx(),
                  out.solids_deepest_in().c_str());
    if (r.status == "failed") {
      if (mpi.ranks() > 1 && !r.on_every_process) {
        // Only this process failed: the others wait for it in an exchange. Its message, then stop all.
        std::fprintf(stderr, "fsi-run (process %d of %d): %s\n", mpi.rank(), mpi.ranks(), r.error.c_str());
        fsi::MpiSession::abort_all(1);
      }
      if (mpi.rank() == 0) std::fprintf(stderr, "fsi-run: %s\n", r.error.c_str());
      return 1;
    }
    if (r.status != "interrupted") return 0;
    return sig == SIGTERM ? 143 : sig == SIGHUP ? 129 : 130;
  } catch (const fsi::InputError& e) {  // the scene, refused while building its world
    // Every process of a decomposition gets here (build_world agrees first): process 0 prints
    // each distinct message once.
    if (tty) std::printf("\n");
    const std::string all = mpi.ranks() > 1 ? fsi::MpiSession::gather(std::string(e.what()) + '\n') : "";
    if (mpi.ranks() == 1) {
      std::fprintf(stderr, "fsi-run: %s\n", e.what());
    } else if (mpi.rank() == 0) {
      std::vector<std::string> seen;
      std::istringstream lines(all);
      for (std::string line; std::getline(lines, line);)
        if (line.find("could not be built on another process") == std::string::npos &&
            std::find(seen.begin(), seen.end(), line) == seen.end()) {
          seen.push_back(line);
          std::fprintf(stderr, "fsi-run: %s\n", line.c_str());
        }
    }
    return 2;
  } catch (const std::exception& e) {
    if (tty) std::printf("\n");
    std::fprintf(stderr, "fsi-run%s: %s\n",
                 mpi.ranks() > 1 ? (" (process " + std::to_string(mpi.rank()) + ")").c_str() : "", e.what());
    if (mpi.ranks() > 1) fsi::MpiSession::abort_all(1);
    return 1;
  }
}

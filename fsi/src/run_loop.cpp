// The run loop: steps to the end time, writing frames at the output interval, stopping cleanly
// on request or on an error of the state.
#include <cmath>
#include <new>
#include <string>

#include "fsi/output.hpp"

namespace fsi {

RunResult run(World& sim, OutputWriter& out, double end_time, const std::atomic<bool>* stop,
              const std::function<void(const Progress&)>& progress, const std::function<void()>& after_step) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  const auto wall = [&] { return std::chrono::duration<double>(Clock::now() - start).count(); };
  const double interval = out.spec().interval;
  RunResult r;
  r.status = "completed";
  const double t0 = sim.time();
  const std::int64_t s0 = sim.steps();
  double next_frame = std::floor(t0 / interval * (1.0 + 1e-12)) + 1.0;  // in intervals
  try {
    if (!out.resumed()) out.write_frame();  // a restart: the run before wrote this time's frame
    out.write_run_info("running", "", wall());
    while (sim.time() < end_time * (1.0 - 1e-12)) {
      // With a domain decomposition every process stops at the same step (a signal reaches
      // them at different times).
      bool stopping = stop && stop->load();
      if (sph::Partition* part = sim.fluid_system().partition()) stopping = part->any(stopping);
      if (stopping) {
        r.status = "interrupted";
        break;
      }
      const double dt = sim.step();
      if (progress) {
        Progress p;
        p.time = sim.time();
        p.end_time = end_time;
        p.dt = dt;
        p.steps = sim.steps();
        p.removed = sim.fluid_removed_by_outflow();
        p.wall_seconds = wall();
        p.particle_steps_per_second =
            p.wall_seconds > 0.0 ? static_cast<double>(sim.fluid_count()) * (sim.steps() - s0) / p.wall_seconds : 0.0;
        const double done = sim.time() - t0;
        p.eta_seconds = done > 0.0 ? std::max(0.0, end_time - sim.time()) * p.wall_seconds / done : 0.0;
        progress(p);
      }
      if (sim.time() >= next_frame * interval * (1.0 - 1e-12)) {
        out.write_frame();
        out.write_run_info("running", "", wall());
        // The next multiple of the interval after now (steps longer than the interval skip some).
        next_frame = std::floor(sim.time() / interval * (1.0 + 1e-12)) + 1.0;
      }
      if (after_step) after_step();
    }
    if (out.last_frame_time() != sim.time()) out.write_frame();
  } catch (const StateError& e) {  // a state gone bad (found on every process alike)
    r.status = "failed";
    r.error = e.what();
    r.on_every_process = true;
  } catch (const Error& e) {  // an input the run met, a file it could not write
    r.status = "failed";
    r.error = e.what();
  } catch (const std::bad_alloc&) {
    r.status = "failed";
    r.error = "out of memory at step " + std::to_string(sim.steps() + 1) + " (t = " + std::to_string(sim.time()) +
              " s): a std::bad_alloc";
  } catch (const std::exception& e) {
    r.status = "failed";
    r.error = std::string("at step ") + std::to_string(sim.steps() + 1) + ": " + e.what();
  }
  r.wall_seconds = wall();
  try {
    out.write_run_info(r.status, r.error, r.wall_seconds);
  } catch (const std::exception& e) {
    // The disk that failed the run may fail run.json too: say so, keep the first reason.
    if (r.status != "failed") r.status = "failed";
    r.error += (r.error.empty() ? "" : "; ") + std::string("run.json could not be written: ") + e.what();
  }
  return r;
}

}  // namespace fsi

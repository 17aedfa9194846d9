// Output of a scene run (docs/SCENES.md, "Output"): ParaView series of VTK XML files, bodies.csv,
// probes.csv and run.json.
//
// Every file is written so that a run stopped at any point leaves readable output: frame files
// are written whole (to a temporary name, then renamed), the .pvd indexes are rewritten the same
// way after each frame, and the CSV files are flushed after each frame.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <fstream>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "fsi/scene.hpp"
#include "fsi/world.hpp"

namespace fsi {

// The engine version (CMake's project version).
const char* engine_version();

// --- VTK XML files ---

enum class VtkEncoding { Raw, Base64 };  // appended raw binary, or inline base64

// A named array of point or cell data: Float64, Int64, Int32 or UInt8 values, `components` per
// entry (stored as double or int64 here, written in the declared type).
struct VtkArray {
  std::string name;
  std::string type = "Float64";
  int components = 1;
  std::vector<double> real;          // Float64
  std::vector<std::int64_t> integer; // the integer types
  std::size_t size() const { return type == "Float64" ? real.size() : integer.size(); }
};

// An unstructured grid of vertex cells (particles) or a polygon surface.
struct VtkData {
  std::vector<Vec3> points;
  std::vector<VtkArray> point_data, cell_data;
  // Polygons (PolyData) as connectivity + offsets; empty for particles (one vertex per point).
  std::vector<std::int64_t> connectivity, offsets;
  const VtkArray* point_array(const std::string& name) const;
  const VtkArray* cell_array(const std::string& name) const;
};

// Writes particles as a .vtu (UnstructuredGrid, a vertex cell per point) or a surface as a .vtp
// (PolyData with polygons). The file is written under a temporary name, then renamed.
void write_vtu(const std::string& path, const VtkData& d, VtkEncoding e);
void write_vtp(const std::string& path, const VtkData& d, VtkEncoding e);
// A parallel index (.pvtu) of the pieces (files relative to its directory) that the processes
// of a domain decomposition wrote, each a .vtu with the point arrays of `like`.
void write_pvtu(const std::string& path, const VtkData& like, const std::vector<std::string>& pieces);
// Reads back a .vtu or .vtp in the layout written above (either encoding). Throws IoError on
// anything else.
VtkData read_vtk(const std::string& path);

// Fluid particles (velocity, pressure, density, id) and markers (velocity, pressure, density,
// id, group, body: the body's index in the world, -1 for walls).
VtkData fluid_vtk(const World& world);
VtkData markers_vtk(const World& world);
// The surfaces of the world's bodies, posed, as polygons (cell data: body; point data: velocity).
VtkData bodies_vtk(const World& world);

// The surface of a body shape in its own frame: vertices and polygons.
struct Surface {
  std::vector<Vec3> vertices;
  std::vector<std::vector<std::int64_t>> polygons;
};
Surface tessellate(const rigid::BodyDesc& shape, int segments = 24);

// A ParaView collection (.pvd) of time steps, rewritten whole after each frame.
class PvdSeries {
 public:
  explicit PvdSeries(std::string path) : path_(std::move(path)) {}
  void add(double time, const std::string& file);  // file relative to the .pvd's directory
  // The entries so far (a checkpoint keeps them), and setting them again on a restart (the file
  // is rewritten with them).
  const std::vector<std::pair<double, std::string>>& entries() const { return entries_; }
  void restore(std::vector<std::pair<double, std::string>> entries);
 private:
  void write() const;
  std::string path_;
  std::vector<std::pair<double, std::string>> entries_;
};

// Writes text to path through a temporary file and a rename.
void write_file_atomically(const std::string& path, const std::string& text);

// --- the writer of a run ---

class OutputWriter {
 public:
  // Creates the directory; opens the CSV files and writes their headers (IoError if it cannot).
  // A world built from a scene passes it, for run.json; the writer keeps references to world
  // and scene.
  OutputWriter(const World& world, const OutputSpec& spec, const std::string& directory,
               const Scene* scene = nullptr);
  // A restart (fsi-run --restart): continues the output of the run whose writer state() a
  // checkpoint kept, in the same directory. Rows of bodies.csv and probes.csv after the
  // checkpoint's time are dropped, the frame numbers and .pvd indices continue, and run.json
  // records the restart (`restart`: the checkpoint, its time and step).
  OutputWriter(const World& world, const OutputSpec& spec, const std::string& directory, const Scene* scene,
               const Json& resume, const std::string& checkpoint_path);

  // The writer's state for a checkpoint: frames, the .pvd entries, the checkpoints written.
  Json state() const;
  // Whether this writer continues a run (its first frame was written before the restart).
  bool resumed() const { return resumed_; }

  // Writes checkpoint_NNNNNN.h5 (NNNNNN counts the run's checkpoints) of the world in the
  // directory and removes all but the last two. Returns its path.
  std::string write_checkpoint();

  // Writes one frame at the simulation's current time.
  void write_frame();
  // Rewrites run.json: status is "running", "completed", "interrupted" or "failed".
  void write_run_info(const std::string& status, const std::string& error, double wall_seconds);

  int frames() const { return frames_; }
  // The fluid inside walls and bodies over the run's frames (run.json's fluid_in_solids): the
  // most fluid centres past dx/2 at one frame, and the deepest beyond a surface (m, its solid).
  std::size_t solids_entered_most() const { return solids_entered_most_; }
  double solids_deepest() const { return solids_deepest_; }
  const std::string& solids_deepest_in() const { return solids_deepest_in_; }
  double last_frame_time() const { return last_time_; }
  const std::string& directory() const { return dir_; }
  const OutputSpec& spec() const { return spec_; }

  static constexpr const char* kBodiesHeader =
      "time,body,x,y,z,qw,qx,qy,qz,vx,vy,vz,wx,wy,wz,fx,fy,fz,tx,ty,tz";
  static constexpr const char* kProbesHeader = "time,probe,quantity,value";

 private:
  // The members both constructors set alike.
  OutputWriter(const World& world, const OutputSpec& spec, const std::string& directory, const Scene* scene,
               bool resumed);

  // A domain decomposition (World::fluid_system().partition()): every process writes its
  // piece of each particle frame (fluid_NNNNNN_rRRRR.vtu) and process 0 the rest (.pvtu, .pvd,
  // CSV, run.json). write_frame() is then collective; write_run_info() is not.
  bool lead() const { return rank_ == 0; }
  void gather_stats();  // collective: the partition's figures for run.json

  const World& world_;
  int rank_ = 0, ranks_ = 1;
  Json partition_info_;  // the partition's figures at the last frame (null without one)
  // The fluid inside walls and bodies (World::fluid_in_solids), looked at with every frame:
  // the last frame's figures and the worst of this run's frames, for run.json.
  Json solids_info_;
  std::size_t solids_frames_ = 0, solids_entered_most_ = 0, solids_through_most_ = 0;
  double solids_deepest_ = 0.0, solids_deepest_time_ = 0.0;
  std::string solids_deepest_in_;
  Vec3 solids_deepest_at_ = Vec3::Zero();
  void check_solids();  // collective with a partition
  OutputSpec spec_;
  const Scene* scene_;
  std::string dir_;
  VtkEncoding encoding_;
  PvdSeries fluid_pvd_, markers_pvd_, bodies_pvd_;
  std::ofstream bodies_csv_, probes_csv_;
  int frames_ = 0;
  double last_time_ = -1.0;
  bool resumed_ = false;
  int checkpoints_ = 0;                  // written by the run, restarts included
  std::vector<std::string> checkpoint_files_;  // the ones kept
  Json restarts_ = Json::array();        // the restarts so far, for run.json
};

// --- the run loop ---

struct Progress {
  double time = 0.0, end_time = 0.0, dt = 0.0;
  std::int64_t steps = 0;
  double particle_steps_per_second = 0.0;  // fluid particles x steps / wall time
  double wall_seconds = 0.0;
  double eta_seconds = 0.0;                // wall time left at the rate so far
  std::size_t removed = 0;                 // fluid particles removed so far (solver.out_of_domain)
};

struct RunResult {
  std::string status;  // "completed", "interrupted" or "failed"
  std::string error;   // the StateError or InputError message when failed
  // The failure is one every process of a domain decomposition met at the same step (a state
  // gone bad, which the fluid's collective check reports on all of them).
  bool on_every_process = false;
  double wall_seconds = 0.0;
};

// Runs to end_time, writing a frame at the start, at each multiple of the output interval (the first
// step that reaches it) and at the end. Stops at the end of the step during which *stop became
// true ("interrupted", the last state written as a frame), or at a StateError / InputError
// ("failed": the output so far stays readable). run.json is rewritten at every frame and at the
// end. progress is called after every step, after_step after it and its frame (where fsi-run
// writes its checkpoints). A writer that resumes a run (resumed()) writes no frame at the start:
// the run before the restart wrote that time's frame, if it had one.
RunResult run(World& world, OutputWriter& out, double end_time, const std::atomic<bool>* stop,
              const std::function<void(const Progress&)>& progress = {},
              const std::function<void()>& after_step = {});

}  // namespace fsi

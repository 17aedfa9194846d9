// The files of a run besides the VTK frames: bodies.csv, probes.csv and run.json
// (OutputWriter), and the atomic write every output file goes through.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <sstream>

#include "fsi/checkpoint.hpp"
#include "fsi/mpi.hpp"
#include "fsi/output.hpp"
#include "output_internal.hpp"

#ifndef SPHFSI_VERSION
#define SPHFSI_VERSION "unknown"
#endif

namespace fsi {

namespace fs = std::filesystem;

const char* engine_version() { return SPHFSI_VERSION; }

std::string shortest_text(double x) {
  if (std::isnan(x)) return "nan";
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

std::string csv_field(const std::string& text) {
  if (text.find_first_of(",\"\r\n") == std::string::npos) return text;
  std::string q = "\"";
  for (char c : text) {
    if (c == '"') q += '"';
    q += c;
  }
  return q + '"';
}

void write_file_atomically(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw IoError("cannot write " + tmp);
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    out.flush();
    if (!out) throw IoError("writing " + tmp + " failed");
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw IoError("renaming " + tmp + " to " + path + " failed: " + ec.message());
}

// --- the writer ---

OutputWriter::OutputWriter(const World& world, const OutputSpec& spec, const std::string& directory,
                           const Scene* scene, bool resumed)
    : world_(world),
      rank_(world.fluid_system().partition() ? world.fluid_system().partition()->rank() : 0),
      ranks_(world.fluid_system().partition() ? world.fluid_system().partition()->ranks() : 1),
      spec_(spec),
      scene_(scene),
      dir_(directory),
      encoding_(spec.base64 ? VtkEncoding::Base64 : VtkEncoding::Raw),
      fluid_pvd_(directory + "/fluid.pvd"),
      markers_pvd_(directory + "/markers.pvd"),
      bodies_pvd_(directory + "/bodies.pvd"),
      resumed_(resumed) {}

OutputWriter::OutputWriter(const World& world, const OutputSpec& spec, const std::string& directory,
                           const Scene* scene)
    : OutputWriter(world, spec, directory, scene, false) {
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (!fs::is_directory(dir_)) throw IoError("the output directory " + dir_ + " must be creatable, got an error: " + ec.message());
  const OutputSpec& o = spec_;
  if (!lead()) return;  // the CSV files are process 0's
  if (o.bodies_csv) {
    bodies_csv_.open(dir_ + "/bodies.csv", std::ios::trunc);
    bodies_csv_ << kBodiesHeader << "\n" << std::flush;
  }
  if (o.probes_csv) {
    probes_csv_.open(dir_ + "/probes.csv", std::ios::trunc);
    probes_csv_ << kProbesHeader << "\n" << std::flush;
  }
  if ((o.bodies_csv && !bodies_csv_) || (o.probes_csv && !probes_csv_))
    throw IoError("the CSV files in " + dir_ + " must be writable, got an error opening them");
}

namespace {

// Keeps the header and the rows of a CSV file whose time (the first field) is at most t.
void drop_rows_after(const std::string& path, double t) {
  std::ifstream in(path);
  if (!in) return;
  std::string line, kept;
  bool header = true;
  while (std::getline(in, line)) {
    if (!header) {
      char* end = nullptr;
      const double row_t = std::strtod(line.c_str(), &end);
      if (end == line.c_str() || !(row_t <= t)) continue;
    }
    header = false;
    kept += line + "\n";
  }
  in.close();
  write_file_atomically(path, kept);
}

std::vector<std::pair<double, std::string>> pvd_entries(const Json& j, double t) {
  std::vector<std::pair<double, std::string>> e;
  for (const Json& x : j)
    if (x.at(0).get<double>() <= t) e.emplace_back(x.at(0).get<double>(), x.at(1).get<std::string>());
  return e;
}

Json pvd_json(const PvdSeries& p) {
  Json j = Json::array();
  for (const auto& [t, f] : p.entries()) j.push_back(Json::array({t, f}));
  return j;
}

}  // namespace

OutputWriter::OutputWriter(const World& world, const OutputSpec& spec, const std::string& directory,
                           const Scene* scene, const Json& resume, const std::string& checkpoint_path)
    : OutputWriter(world, spec, directory, scene, true) {
  if (!fs::is_directory(dir_)) throw IoError("the output directory " + dir_ + " of the restarted run must exist, got none");
  const double t = world_.time();
  try {
    frames_ = resume.at("frames").get<int>();
    last_time_ = resume.at("last_frame_time").get<double>();
    checkpoints_ = resume.at("checkpoints").get<int>();
    checkpoint_files_ = resume.at("checkpoint_files").get<std::vector<std::string>>();
    restarts_ = resume.at("restarts");
    // The .pvd files are process 0's (restore() rewrites them: one writer only).
    if (lead()) {
      fluid_pvd_.restore(pvd_entries(resume.at("pvd").at("fluid"), t));
      markers_pvd_.restore(pvd_entries(resume.at("pvd").at("markers"), t));
      bodies_pvd_.restore(pvd_entries(resume.at("pvd").at("bodies"), t));
    }
  } catch (const Json::exception& e) {
    throw IoError("the checkpoint " + checkpoint_path + ": its output state must hold the writer's, got an error: " +
                  e.what());
  }
  restarts_.push_back({{"checkpoint", checkpoint_path}, {"time", t}, {"steps", world_.steps()}});
  const OutputSpec& o = spec_;
  if (!lead()) return;
  if (o.bodies_csv) {
    const std::string f = dir_ + "/bodies.csv";
    if (fs::exists(f)) drop_rows_after(f, t);
    else std::ofstream(f) << kBodiesHeader << "\n";
    bodies_csv_.open(f, std::ios::app);
  }
  if (o.probes_csv) {
    const std::string f = dir_ + "/probes.csv";
    if (fs::exists(f)) drop_rows_after(f, t);
    else std::ofstream(f) << kProbesHeader << "\n";
    probes_csv_.open(f, std::ios::app);
  }
  if ((o.bodies_csv && !bodies_csv_) || (o.probes_csv && !probes_csv_))
    throw IoError("the CSV files in " + dir_ + " must be writable, got an error opening them");
}

Json OutputWriter::state() const {
  Json j;
  j["frames"] = frames_;
  j["last_frame_time"] = last_time_;
  j["checkpoints"] = checkpoints_;
  j["checkpoint_files"] = checkpoint_files_;
  j["restarts"] = restarts_;
  j["pvd"] = {{"fluid", pvd_json(fluid_pvd_)}, {"markers", pvd_json(markers_pvd_)}, {"bodies", pvd_json(bodies_pvd_)}};
  return j;
}

std::string OutputWriter::write_checkpoint() {
  if (!scene_) throw InputError("a checkpoint needs the run's scene, got a writer without one");
  char name[40];
  std::snprintf(name, sizeof name, "checkpoint_%06d.h5", checkpoints_);
  const std::string path = dir_ + "/" + name;
  ++checkpoints_;
  checkpoint_files_.push_back(name);
  std::vector<std::string> old;
  while (checkpoint_files_.size() > 2) {
    old.push_back(checkpoint_files_.front());
    checkpoint_files_.erase(checkpoint_files_.begin());
  }
  // The new one complete on disk before the oldest goes. With a domain decomposition process 0
  // writes the whole state, gathered (collective; the fluid's own state is back afterwards, its
  // lists rebuilt: sph::FluidSystem::with_whole_state), and the file is the same on any number
  // of processes.
  auto& fluid = const_cast<sph::FluidSystem&>(world_.fluid_system());
  fluid.with_whole_state([&] { fsi::write_checkpoint(world_, path, to_json(*scene_).dump(), state().dump()); });
  if (!lead()) return path;
  for (const std::string& f : old) {
    std::error_code ec;
    fs::remove(dir_ + "/" + f, ec);
  }
  return path;
}

void OutputWriter::write_frame() {
  const OutputSpec& o = spec_;
  const double t = world_.time();
  char name[32];
  const auto file = [&](const char* stem, const char* ext) {
    std::snprintf(name, sizeof name, "%s_%06d.%s", stem, frames_, ext);
    return std::string(name);
  };
  // Particles: one file, or with a decomposition one piece per process and process 0's index.
  const auto particles = [&](const char* stem, const VtkData& d, PvdSeries& pvd) {
    if (ranks_ == 1) {
      const std::string f = file(stem, "vtu");
      write_vtu(dir_ + "/" + f, d, encoding_);
      pvd.add(t, f);
      return;
    }
    const auto piece = [&](int r) {
      char p[48];
      std::snprintf(p, sizeof p, "%s_%06d_r%04d.vtu", stem, frames_, r);
      return std::string(p);
    };
    write_vtu(dir_ + "/" + piece(rank_), d, encoding_);
    // Every piece is in place before the index names it.
    world_.fluid_system().partition()->any(false);
    if (!lead()) return;
    std::vector<std::string> pieces;
    for (int r = 0; r < ranks_; ++r) pieces.push_back(piece(r));
    const std::string f = file(stem, "pvtu");
    write_pvtu(dir_ + "/" + f, d, pieces);
    pvd.add(t, f);
  };
  if (o.fluid) particles("fluid", fluid_vtk(world_), fluid_pvd_);
  if (o.markers && world_.marker_count() > 0) particles("markers", markers_vtk(world_), markers_pvd_);
  // The probes read from every process; everything below is process 0's.
  std::vector<std::vector<ProbeReading>> readings;
  if (o.probes_csv)
    for (int i = 0; i < world_.probe_count(); ++i) readings.push_back(world_.read_probe(world_.probe(i)));
  if (ranks_ > 1) gather_stats();
  check_solids();
  if (!lead()) {
    ++frames_;
    last_time_ = t;
    return;
  }
  if (o.surfaces && world_.body_count() > 0) {
    const std::string f = file("bodies", "vtp");
    write_vtp(dir_ + "/" + f, bodies_vtk(world_), encoding_);
    bodies_pvd_.add(t, f);
  }
  if (o.bodies_csv) {
    for (int i = 0; i < world_.body_count(); ++i) {
      const BodyId b = world_.body(i);
      const BodyState s = world_.body_state(b);
      const Vec3 F = world_.fluid_force(b), T = world_.fluid_torque(b);
      bodies_csv_ << shortest_text(t) << "," << csv_field(world_.name(b));
      for (double x : {s.position.x(), s.position.y(), s.position.z(), s.orientation.w(),
                       s.orientation.x(), s.orientation.y(), s.orientation.z(), s.velocity.x(),
                       s.velocity.y(), s.velocity.z(), s.angular_velocity.x(), s.angular_velocity.y(),
                       s.angular_velocity.z(), F.x(), F.y(), F.z(), T.x(), T.y(), T.z()})
        bodies_csv_ << "," << shortest_text(x);
      bodies_csv_ << "\n";
    }
    bodies_csv_.flush();
    if (!bodies_csv_) throw IoError("writing " + dir_ + "/bodies.csv failed (is the disk full?)");
  }
  if (o.probes_csv) {
    for (int i = 0; i < world_.probe_count(); ++i) {
      const ProbeId p = world_.probe(i);
      for (const ProbeReading& r : readings[i])
        probes_csv_ << shortest_text(t) << "," << csv_field(world_.name(p)) << "," << r.quantity << "," << shortest_text(r.value) << "\n";
    }
    probes_csv_.flush();
    if (!probes_csv_) throw IoError("writing " + dir_ + "/probes.csv failed (is the disk full?)");
  }
  ++frames_;
  last_time_ = t;
}

void OutputWriter::gather_stats() {
  const PartitionStats st = partition_stats(*world_.fluid_system().partition());
  partition_info_ = {{"processes", st.ranks},
                     {"owned", st.owned},
                     {"ghosts", st.ghosts},
                     {"load_imbalance", st.imbalance},
                     {"rebalances", st.rebalances},
                     {"redistributions", st.redistributions},
                     {"process0_seconds",
                      {{"halo", st.halo_seconds},
                       {"migration", st.migration_seconds},
                       {"rebalance", st.rebalance_seconds},
                       {"collectives", st.reduce_seconds}}},
                     {"process0_halo_bytes", st.halo_bytes},
                     {"process0_halo_messages", st.halo_messages}};
}

void OutputWriter::check_solids() {
  const SolidEntries e = world_.fluid_in_solids();
  const double dx = world_.fluid_system().dx();
  ++solids_frames_;
  solids_entered_most_ = std::max(solids_entered_most_, e.entered);
  solids_through_most_ = std::max(solids_through_most_, e.through);
  if (e.deepest > solids_deepest_) {
    solids_deepest_ = e.deepest;
    solids_deepest_time_ = world_.time();
    solids_deepest_in_ = e.deepest_in;
    solids_deepest_at_ = e.deepest_at;
  }
  Json deepest = nullptr;
  if (solids_deepest_ > 0.0)
    deepest = {{"depth_dx", solids_deepest_ / dx},
               {"in", solids_deepest_in_},
               {"time", solids_deepest_time_},
               {"position", {solids_deepest_at_.x(), solids_deepest_at_.y(), solids_deepest_at_.z()}}};
  solids_info_ = {{"frames_checked", solids_frames_},
                  {"entered_now", e.entered},
                  {"through_now", e.through},
                  {"entered_most", solids_entered_most_},
                  {"through_most", solids_through_most_},
                  {"deepest", deepest}};
}

void OutputWriter::write_run_info(const std::string& status, const std::string& error, double wall) {
  if (!lead()) return;
  const sph::FluidSystem& f = world_.fluid_system();
  Json j;
  j["engine"] = {{"name", "sphfsi"}, {"version", engine_version()}};
  j["status"] = status;
  j["error"] = error.empty() ? Json(nullptr) : Json(error);
  j["particles"] = {{"fluid", f.fluid_count()}, {"markers", f.marker_count()},
                    {"fluid_removed_by_bodies", world_.fluid_removed_by_bodies()}};
  // Fluid taken out by solver.out_of_domain = "remove", in all and by reason.
  Json removed = {{"total", f.removed_total()}, {"initial_fluid", f.initial_fluid_count()}};
  for (int k = 0; k < 3; ++k) removed[sph::kOutflowReasons[k]] = f.removed_by_reason()[k];
  j["fluid_removed"] = removed;
  j["bodies"] = world_.body_count();
  j["steps"] = f.step_count();
  j["simulated_time"] = f.time();
  j["wall_time"] = wall;
  j["fluid_particle_steps_per_second"] =
      wall > 0.0 ? static_cast<double>(f.fluid_count()) * static_cast<double>(f.step_count()) / wall : 0.0;
  j["frames"] = frames_;
  j["threads"] = f.threads();
  // The density diffusion the fluid ran with ("auto" resolved: SolverSettings::density_diffusion).
  j["density_diffusion"] = sph::to_string(f.settings().density_diffusion);
  Json stages = Json::object();
  for (int k = 0; k < sph::StageTimes::kCount; ++k) stages[sph::StageTimes::names[k]] = f.stage_times().seconds[k];
  j["stage_seconds"] = stages;
  Json walls = Json::array();
  for (int i = 0; i < world_.wall_count(); ++i) {
    const sph::BoundaryGroup& g = f.group(world_.group(world_.wall(i)));
    if (!g.track_force()) continue;
    walls.push_back({{"name", g.name()}, {"force", {g.force.x(), g.force.y(), g.force.z()}}});
  }
  j["wall_forces"] = walls;
  // Fluid centres past the first marker layer of a wall or body (deeper than dx/2), looked at
  // with every frame; `deepest`, the deepest centre beyond a surface (entered or not) over this
  // run's frames (this process's particles).
  if (!solids_info_.is_null()) j["fluid_in_solids"] = solids_info_;
  if (!partition_info_.is_null()) j["partition"] = partition_info_;
  if (!restarts_.empty()) {
    j["restart"] = restarts_.back();  // this run continues from it
    j["restarts"] = restarts_;
  }
  if (scene_) j["scene"] = to_json(*scene_);
  write_file_atomically(dir_ + "/run.json", j.dump(2) + "\n");
}

}  // namespace fsi

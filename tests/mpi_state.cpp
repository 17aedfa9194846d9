// mpi_state SCENE STEPS OUT [--threads N] [--set k=v ...]: runs a scene for STEPS coupled steps,
// alone or under mpirun (then over the MPI partition, whatever the process count), and writes
// from process 0 the final state of every particle, by id (id, kind, position, velocity,
// density, pressure), then every body's state and the fluid in walls and bodies
// (World::fluid_in_solids), to the binary file OUT. Runs on different
// process and thread counts must give the same bytes (tests/mpi_identical.sh compares them).
// MPI_STATE_DEBUG_ID=N (passed with mpirun -x) prints particle N's neighbours and their state,
// to find where two runs part.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "fsi/mpi.hpp"
#include "fsi/scene.hpp"

namespace {
struct Record {
  std::int64_t id;
  std::int64_t kind;
  double x[3], v[3], rho, p;
};
}  // namespace

int main(int argc, char** argv) {
  fsi::MpiSession mpi(argc, argv);
  if (argc < 4) {
    std::cerr << "usage: mpi_state SCENE STEPS OUT [--threads N] [--set k=v ...]\n";
    return 2;
  }
  try {
    const std::string scene_path = argv[1];
    const long steps = std::stol(argv[2]);
    const std::string out = argv[3];
    fsi::Json raw = fsi::parse_json(fsi::read_text_file(scene_path), scene_path);
    for (int i = 4; i + 1 < argc; i += 2) {
      const std::string a = argv[i];
      if (a == "--threads") fsi::apply_override(raw, std::string("threads=") + argv[i + 1]);
      else if (a == "--set") fsi::apply_override(raw, argv[i + 1]);
      else throw fsi::InputError("unknown option " + a);
    }
    fsi::Scene scene = fsi::parse_scene(raw, std::filesystem::path(scene_path).parent_path().string());
    std::unique_ptr<sph::Partition> partition;
    if (mpi.ranks() > 1 || std::getenv("OMPI_COMM_WORLD_SIZE")) partition = fsi::make_mpi_partition();
    fsi::World sim = fsi::build_world(scene, 0.0, partition.get());
    for (long s = 0; s < steps; ++s) sim.step();

    const sph::FluidSystem& fl = sim.fluid_system();
    const sph::ParticleSet& ps = fl.particles();
    if (const char* dbg = std::getenv("MPI_STATE_DEBUG_ID")) {
      const std::int64_t want = std::stoll(dbg);
      for (std::size_t i = 0; i < ps.size(); ++i)
        if (ps.id[i] == want && fl.owned(i)) {
          std::vector<std::uint32_t> nb;
          fl.neighbors_of(i, nb);
          const sph::Vec3 a_i = ps.kind[i] == sph::Kind::Fluid ? ps.fluid_acc(i) : sph::Vec3::Zero();
          std::fprintf(stderr, "particle %lld rho %.17g acc %.17g %.17g %.17g: %zu neighbours:\n", static_cast<long long>(want), ps.rho[i], a_i.x(), a_i.y(), a_i.z(), nb.size());
          for (const std::uint32_t j : nb) std::fprintf(stderr, "%lld k%d x %.17g %.17g %.17g v %.17g %.17g %.17g vv %.17g %.17g %.17g rho %.17g p %.17g m %.17g\n", static_cast<long long>(ps.id[j]), int(ps.kind[j]), ps.pos[j].x(), ps.pos[j].y(), ps.pos[j].z(), ps.vel[j].x(), ps.vel[j].y(), ps.vel[j].z(), ps.vvis[j].x(), ps.vvis[j].y(), ps.vvis[j].z(), ps.rho[j], ps.p[j], ps.mass[j]);
        }
    }
    std::vector<Record> mine;
    for (std::size_t i = 0; i < ps.size(); ++i) {
      if (!fl.owned(i)) continue;
      Record r{};
      r.id = ps.id[i];
      r.kind = static_cast<std::int64_t>(ps.kind[i]);
      for (int k = 0; k < 3; ++k) {
        r.x[k] = ps.pos[i][k];
        r.v[k] = ps.vel[i][k];
      }
      r.rho = ps.rho[i];
      r.p = ps.p[i];
      mine.push_back(r);
    }
    // The fluid in walls and bodies (collective): the same on every process count.
    const fsi::SolidEntries solids = sim.fluid_in_solids();
    std::string bytes(reinterpret_cast<const char*>(mine.data()), mine.size() * sizeof(Record));
    const std::string all = fsi::MpiSession::gather(bytes);
    if (mpi.rank() == 0) {
      std::vector<Record> recs(all.size() / sizeof(Record));
      if (!recs.empty()) std::memcpy(recs.data(), all.data(), recs.size() * sizeof(Record));
      std::sort(recs.begin(), recs.end(), [](const Record& a, const Record& b) { return a.id < b.id; });
      for (std::size_t k = 1; k < recs.size(); ++k)
        if (recs[k].id == recs[k - 1].id) throw std::runtime_error("particle " + std::to_string(recs[k].id) + " is owned twice");
      std::ofstream f(out, std::ios::binary);
      f.write(reinterpret_cast<const char*>(recs.data()), static_cast<std::streamsize>(recs.size() * sizeof(Record)));
      for (int b = 0; b < sim.body_count(); ++b) {
        const fsi::BodyState s = sim.body_state(sim.body(b));
        const double v[13] = {s.position.x(), s.position.y(), s.position.z(), s.orientation.x(),
                              s.orientation.y(), s.orientation.z(), s.orientation.w(), s.velocity.x(),
                              s.velocity.y(), s.velocity.z(), s.angular_velocity.x(),
                              s.angular_velocity.y(), s.angular_velocity.z()};
        f.write(reinterpret_cast<const char*>(v), sizeof v);
      }
      const double e[6] = {double(solids.entered), double(solids.through), solids.deepest,
                           solids.deepest_at.x(), solids.deepest_at.y(), solids.deepest_at.z()};
      f.write(reinterpret_cast<const char*>(e), sizeof e);
      f.write(solids.deepest_in.c_str(), static_cast<std::streamsize>(solids.deepest_in.size()));
      std::printf("mpi_state: %zu particles, %d bodies, %d processes, t = %.9g s after %ld steps, deepest "
                  "fluid %.3g m beyond a surface in '%s' -> %s\n",
                  recs.size(), sim.body_count(), mpi.ranks(), sim.time(), steps, solids.deepest,
                  solids.deepest_in.c_str(), out.c_str());
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mpi_state (process %d): %s\n", mpi.rank(), e.what());
    if (mpi.ranks() > 1) fsi::MpiSession::abort_all(1);
    return 1;
  }
  return 0;
}

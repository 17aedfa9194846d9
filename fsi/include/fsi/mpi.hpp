// Running one scene over several processes (MPI), when the engine is built with SPHFSI_MPI.
//
// Every process builds the same scene; the fluid's partition (fsi/src/mpi_partition.cpp) then
// splits the domain into one box per process by recursive coordinate bisection over the
// neighbour grid's cells, balanced by particle count, and keeps the results bitwise identical
// to one process's (sph/partition.hpp says how). docs/SCALE_OUT.md has the design and figures.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "sph/partition.hpp"

namespace fsi {

// Whether this build has MPI (SPHFSI_MPI).
bool mpi_built();

// MPI_Init on construction (if MPI is built and not yet initialised), MPI_Finalize on
// destruction. One per process, in main().
class MpiSession {
 public:
  MpiSession(int& argc, char**& argv);
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  int rank() const { return rank_; }
  int ranks() const { return ranks_; }
  // Stops every process with exit code `code` (MPI_Abort), for an error that the other
  // processes cannot learn of at a collective step (one process failed to read a file).
  [[noreturn]] static void abort_all(int code);
  // Whether any process's flag is set (a collective; true where MPI is not built and flag).
  static bool any(bool flag);
  // Concatenates every process's string at process 0, in rank order (others get "").
  static std::string gather(const std::string& s);

 private:
  int rank_ = 0, ranks_ = 1;
  bool owns_ = false;
};

// What the partition measured, for run.json and the benchmark.
struct PartitionStats {
  int ranks = 1;
  std::vector<std::int64_t> owned;  // particles (fluid and markers) per process, at the last rebuild
  std::vector<std::int64_t> ghosts;  // ghosts per process, at the last rebuild
  double imbalance = 0.0;            // of the load (fluid 1, markers 1/8): max / mean - 1
  std::int64_t rebalances = 0;       // bisections after the first
  std::int64_t redistributions = 0;  // list rebuilds (migrations)
  double halo_seconds = 0.0;         // this process: in refresh(), wall s
  double migration_seconds = 0.0;    // in redistribute() outside the bisection
  double rebalance_seconds = 0.0;    // in the bisection
  double reduce_seconds = 0.0;       // in the collectives
  std::int64_t halo_bytes = 0;       // this process: sent by refresh(), in all
  std::int64_t halo_messages = 0;
};

// The fluid's partition over MPI_COMM_WORLD; `imbalance`: rebalance at a rebuild once the
// most loaded process holds more than (1 + imbalance) x the mean load (a fluid particle counts
// 1, a marker 1/8: their costs per step). Throws std::runtime_error
// where MPI is not built.
std::unique_ptr<sph::Partition> make_mpi_partition(double imbalance = 0.10);
// The statistics of a partition made by make_mpi_partition (collective: gathers the counts).
PartitionStats partition_stats(sph::Partition& p);

}  // namespace fsi

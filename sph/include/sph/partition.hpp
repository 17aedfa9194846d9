// What a FluidSystem needs from a domain decomposition over several processes.
//
// sph knows nothing of MPI: fsi implements this interface with it (fsi/src/mpi_partition.cpp).
// A FluidSystem without a partition owns every particle, as in one process.
//
// The contract that keeps a run bitwise identical on any number of processes:
//   - every process builds the same scene, so the first redistribute() only selects;
//   - at each list rebuild (a collective decision), redistribute() hands the particles that left
//     a process's box to their new owners and replaces the ghosts: copies of the other
//     processes' particles within the halo (the list radius and what else reaches across);
//   - the particles are then sorted by cell and id (NeighborGrid::sort), so a particle's
//     neighbours stand in the same order on every process, and plan() pairs each process's
//     ghosts with their owners' particles in that order;
//   - local updates (kick, drift, equation of state, marker motion) run on ghosts too, from the
//     same inputs, and give the same bits; the result of every pass that sums over neighbours
//     is sent to the ghosts (refresh()) before another pass reads it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <vector>

#include "sph/common.hpp"

namespace sph {

class ParticleSet;
class NeighborGrid;

// A per-particle array: particle i's element at data + i * bytes. With fluid_rows (the set's
// row array), an array of the fluid only: fluid particle i's element at data + ~row[i] * bytes,
// and the markers have none (ParticleSet::acc).
struct HaloField {
  void* data;
  std::size_t bytes;
  const std::int32_t* fluid_rows = nullptr;
};

class Partition {
 public:
  virtual ~Partition() = default;
  virtual int rank() const = 0;
  virtual int ranks() const = 0;

  // At a list rebuild, before the sort. halo: how far from a process's box its ghosts reach, m.
  // carried: per-particle arrays kept outside the set (sized like it, or empty), which travel
  // with the particles. owner: each particle's rank, filled here (this rank: owned).
  virtual void redistribute(ParticleSet& ps, const NeighborGrid& grid, Real halo,
                            const std::vector<std::vector<Real>*>& carried,
                            std::vector<std::int32_t>& owner, int threads) = 0;
  // After the sort that follows redistribute() (positions unchanged since): which particles
  // each refresh() sends to which process, and where each ghost's values land.
  virtual void plan(const ParticleSet& ps, const NeighborGrid& grid,
                    const std::vector<std::int32_t>& owner) = 0;
  // Every ghost takes its owner's values of these per-particle fields.
  virtual void refresh(std::initializer_list<HaloField> fields) = 0;

  // Collectives over the processes (exact: they combine by min, max, logical or, integer sum).
  virtual Real min(Real v) = 0;
  virtual Real max(Real v) = 0;
  virtual bool any(bool v) = 0;
  virtual std::int64_t sum(std::int64_t v) = 0;
  // Element-wise sum over the processes in place. Exact where at most one process holds a
  // non-zero value in each element (the per-marker terms of the body force reduction), and
  // where every value and partial sum is an integer below 2^53 (the backstop's impulses).
  virtual void sum_disjoint(std::vector<Real>& v) = 0;
  // Replaces v by the concatenation of every process's v, in rank order, on every process
  // (gather_all) or on process 0 alone (gather_first; the others' v is left empty).
  virtual void gather_all(std::vector<std::byte>& v) = 0;
  virtual void gather_first(std::vector<std::byte>& v) = 0;
  // The next redistribute() starts again from a set that every process holds whole (a
  // checkpoint restored on every process).
  virtual void reset() = 0;
};

}  // namespace sph

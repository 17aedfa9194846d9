// The fluid's domain decomposition over MPI (sph::Partition): recursive coordinate bisection
// of the neighbour grid's cells, balanced by particle count; migration and ghosts at each list
// rebuild; ghost refreshes by non-blocking point-to-point messages. docs/SCALE_OUT.md.
//
// Why our own bisection rather than Zoltan's: the boxes must be unions of whole grid cells, so
// that a particle's owner follows from its cell exactly as the grid computes it (a coordinate
// cut would put a particle on a cut plane on either side, by rounding); a bisection over
// per-cell counts is one histogram and one MPI_Allreduce per cut; and Zoltan (Trilinos) would add
// 22 Debian packages to every install of the engine for that.
#include "fsi/mpi.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>

#include "sph/neighbor_grid.hpp"
#include "sph/particles.hpp"

#ifdef SPHFSI_HAVE_MPI
// The C interface only: OpenMPI's and MPICH's deprecated C++ bindings would need their own
// library.
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>
#endif

namespace fsi {

#ifdef SPHFSI_HAVE_MPI

bool mpi_built() { return true; }

namespace {
// Whether this process was started by an MPI launcher (mpirun, srun): a plain `fsi-run` does
// not initialise MPI, so that a one-process run needs no MPI runtime at all.
bool launched_by_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK", "MPI_LOCALNRANKS"})
    if (std::getenv(v)) return true;
  return false;
}
bool mpi_up() {
  int up = 0, down = 0;
  MPI_Initialized(&up);
  if (up) MPI_Finalized(&down);
  return up && !down;
}
}  // namespace

MpiSession::MpiSession(int& argc, char**& argv) {
  if (!mpi_up() && launched_by_mpi()) {
    MPI_Init(&argc, &argv);
    owns_ = true;
  }
  if (mpi_up()) {
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &ranks_);
  }
}

MpiSession::~MpiSession() {
  if (owns_ && mpi_up()) MPI_Finalize();
}

void MpiSession::abort_all(int code) {
  if (mpi_up()) MPI_Abort(MPI_COMM_WORLD, code);
  std::exit(code);
}

bool MpiSession::any(bool flag) {
  if (!mpi_up()) return flag;
  int v = flag ? 1 : 0;
  MPI_Allreduce(MPI_IN_PLACE, &v, 1, MPI_INT, MPI_LOR, MPI_COMM_WORLD);
  return v != 0;
}

namespace {
// Every process's bytes, concatenated in rank order, at every process (everyone) or at process
// 0 alone (the others get none). The lengths go to every process first, so a total beyond
// MPI's int counts is refused on all of them alike, not on one while the others wait.
std::vector<std::byte> gather_bytes(const void* data, std::size_t n, bool everyone) {
  int rank = 0, ranks = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  std::int64_t len = static_cast<std::int64_t>(n);
  std::vector<std::int64_t> lens64(ranks);
  MPI_Allgather(&len, 1, MPI_INT64_T, lens64.data(), 1, MPI_INT64_T, MPI_COMM_WORLD);
  std::int64_t total = 0;
  std::vector<int> lens(ranks), at(ranks, 0);
  for (int r = 0; r < ranks; ++r) {
    at[r] = static_cast<int>(std::min<std::int64_t>(total, std::numeric_limits<int>::max()));
    lens[r] = static_cast<int>(std::min<std::int64_t>(lens64[r], std::numeric_limits<int>::max()));
    total += lens64[r];
  }
  if (total > std::numeric_limits<int>::max())
    throw std::runtime_error("a gather of " + std::to_string(total) +
                             " bytes over the processes, more than 2 GB: use more processes");
  std::vector<std::byte> all(everyone || rank == 0 ? static_cast<std::size_t>(total) : 0);
  if (everyone)
    MPI_Allgatherv(data, lens[rank], MPI_BYTE, all.data(), lens.data(), at.data(), MPI_BYTE, MPI_COMM_WORLD);
  else
    MPI_Gatherv(data, lens[rank], MPI_BYTE, all.data(), lens.data(), at.data(), MPI_BYTE, 0, MPI_COMM_WORLD);
  return all;
}
}  // namespace

std::string MpiSession::gather(const std::string& s) {
  if (!mpi_up()) return s;
  const std::vector<std::byte> all = gather_bytes(s.data(), s.size(), false);
  return all.empty() ? std::string() : std::string(reinterpret_cast<const char*>(all.data()), all.size());
}

namespace {

// The bisection balances cost, not count: a fluid particle's pair loops (continuity and
// momentum, ~50-100 neighbours each) cost several times a marker's (the BCE sums over its fluid,
// none for the markers deep in a wall). Weights in integer units, measured on the dam break
// (docs/SCALE_OUT.md): a marker counts an eighth of a fluid particle (with a quarter, the
// process holding the water column computed 33% longer than the other; with an eighth, 5%).
constexpr std::int64_t kFluidWeight = 8, kMarkerWeight = 1;
std::int64_t weight_of(sph::Kind k) { return k == sph::Kind::Fluid ? kFluidWeight : kMarkerWeight; }

using sph::Real;
using sph::Vec3;
using Clock = std::chrono::steady_clock;

double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

struct Box {
  std::array<int, 3> lo{}, hi{};  // cells [lo, hi) per axis
  bool holds(const std::array<int, 3>& c) const {
    for (int k = 0; k < 3; ++k)
      if (c[k] < lo[k] || c[k] >= hi[k]) return false;
    return true;
  }
};

class MpiPartition final : public sph::Partition {
 public:
  explicit MpiPartition(double imbalance) : imbalance_(imbalance) {
    if (!mpi_up())
      throw std::runtime_error("the MPI partition needs MPI initialised (start the program with mpirun)");
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &ranks_);
    send_.resize(ranks_);
    recv_.resize(ranks_);
    sb_.resize(ranks_);
    rb_.resize(ranks_);
    ghosts_from_.assign(ranks_, 0);
    stats_.ranks = ranks_;
  }

  int rank() const override { return rank_; }
  int ranks() const override { return ranks_; }

  void redistribute(sph::ParticleSet& ps, const sph::NeighborGrid& grid, Real halo,
                    const std::vector<std::vector<Real>*>& carried, std::vector<std::int32_t>& owner,
                    int threads) override;
  void plan(const sph::ParticleSet& ps, const sph::NeighborGrid& grid,
            const std::vector<std::int32_t>& owner) override;
  void refresh(std::initializer_list<sph::HaloField> fields) override;

  Real min(Real v) override { return reduce(v, MPI_MIN); }
  Real max(Real v) override { return reduce(v, MPI_MAX); }
  bool any(bool v) override {
    const auto t0 = Clock::now();
    int x = v ? 1 : 0;
    MPI_Allreduce(MPI_IN_PLACE, &x, 1, MPI_INT, MPI_LOR, MPI_COMM_WORLD);
    stats_.reduce_seconds += since(t0);
    return x != 0;
  }
  std::int64_t sum(std::int64_t v) override {
    const auto t0 = Clock::now();
    MPI_Allreduce(MPI_IN_PLACE, &v, 1, MPI_INT64_T, MPI_SUM, MPI_COMM_WORLD);
    stats_.reduce_seconds += since(t0);
    return v;
  }
  void sum_disjoint(std::vector<Real>& v) override {
    const auto t0 = Clock::now();
    MPI_Allreduce(MPI_IN_PLACE, v.data(), static_cast<int>(v.size()), MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
    stats_.reduce_seconds += since(t0);
  }

  void gather_all(std::vector<std::byte>& v) override {
    const auto t0 = Clock::now();
    v = gather_bytes(v.data(), v.size(), true);
    stats_.reduce_seconds += since(t0);
  }
  void gather_first(std::vector<std::byte>& v) override {
    const auto t0 = Clock::now();
    v = gather_bytes(v.data(), v.size(), false);
    stats_.reduce_seconds += since(t0);
  }
  void reset() override { first_ = true; }

  PartitionStats stats() {
    PartitionStats s = stats_;
    s.owned.assign(ranks_, 0);
    s.ghosts.assign(ranks_, 0);
    MPI_Allgather(&owned_now_, 1, MPI_INT64_T, s.owned.data(), 1, MPI_INT64_T, MPI_COMM_WORLD);
    MPI_Allgather(&ghosts_now_, 1, MPI_INT64_T, s.ghosts.data(), 1, MPI_INT64_T, MPI_COMM_WORLD);
    std::vector<std::int64_t> load(ranks_);
    MPI_Allgather(&load_now_, 1, MPI_INT64_T, load.data(), 1, MPI_INT64_T, MPI_COMM_WORLD);
    s.imbalance = imbalance_of(load);
    return s;
  }

 private:
  Real reduce(Real v, MPI_Op op) {
    const auto t0 = Clock::now();
    MPI_Allreduce(MPI_IN_PLACE, &v, 1, MPI_DOUBLE, op, MPI_COMM_WORLD);
    stats_.reduce_seconds += since(t0);
    return v;
  }
  static double imbalance_of(const std::vector<std::int64_t>& counts) {
    std::int64_t total = 0, most = 0;
    for (const std::int64_t c : counts) {
      total += c;
      most = std::max(most, c);
    }
    return total > 0 ? static_cast<double>(most) * counts.size() / total - 1.0 : 0.0;
  }
  // The process whose box holds cell c: down the bisection's tree, log2(P) steps.
  int owner_of(const std::array<int, 3>& c) const {
    int node = 0;
    while (tree_[node].rank < 0) node = c[tree_[node].axis] < tree_[node].cut ? tree_[node].left : tree_[node].right;
    return tree_[node].rank;
  }
  // The other processes whose boxes lie within the halo of this one's (periodic axes by the
  // minimum image): the only ones a ghost can come from or go to.
  void find_near(const sph::NeighborGrid& grid);
  // Whether x lies within halo of box b (minimum image along periodic axes; the boxes at the
  // ends of an open axis reach to infinity, since the grid clamps particles beyond it there).
  bool near_box(const Vec3& x, const Box& b, const sph::NeighborGrid& grid) const;
  // Cuts box between processes r0 .. r1-1; returns its node in tree_.
  int bisect(const Box& box, int r0, int r1, const std::vector<std::array<int, 3>>& cells,
             const std::vector<std::int64_t>& weights, bool collective);
  // Sends out[r] to every rank r and receives what each sent into in (by source, in rank order).
  void exchange(const std::vector<std::vector<std::byte>>& out, std::vector<std::byte>& in,
                std::vector<std::size_t>& from);
  // Appends the particles (records, then the carried values) received from each source.
  void append(sph::ParticleSet& ps, const std::vector<std::vector<Real>*>& carried,
              const std::vector<std::byte>& in, const std::vector<std::size_t>& from,
              std::vector<std::int32_t>& owner, bool ghosts);
  void pack(const sph::ParticleSet& ps, const std::vector<std::vector<Real>*>& carried,
            const std::vector<std::uint32_t>& which, std::vector<std::byte>& out) const;

  double imbalance_;
  int rank_ = 0, ranks_ = 1;
  std::vector<Box> boxes_;
  // The bisection: a node cuts along axis at cell plane cut (left: below), or is process rank's box.
  struct Node {
    int axis = 0, cut = 0, left = -1, right = -1, rank = -1;
  };
  std::vector<Node> tree_;
  std::vector<int> near_;  // find_near()
  bool first_ = true;
  Real halo_ = 0.0;
  std::vector<std::vector<std::uint32_t>> send_, recv_;  // per rank: local indices
  std::vector<std::vector<std::byte>> sb_, rb_;         // per rank: refresh buffers
  std::vector<std::int64_t> ghosts_from_;                // per rank: ghosts it sent at the rebuild
  std::int64_t owned_now_ = 0, ghosts_now_ = 0;
  std::int64_t load_now_ = 0;  // the owned particles' weights
  PartitionStats stats_;
};

bool MpiPartition::near_box(const Vec3& x, const Box& b, const sph::NeighborGrid& grid) const {
  const sph::Domain& dom = grid.domain();
  const std::array<int, 3> n = grid.cells();
  const Vec3& cs = grid.cell_size();
  const Real inf = std::numeric_limits<Real>::infinity();
  Real d2 = 0.0;
  for (int k = 0; k < 3; ++k) {
    Real a = dom.lo[k] + b.lo[k] * cs[k], e = dom.lo[k] + b.hi[k] * cs[k];
    const bool periodic = dom.periodic[k];
    if (!periodic && b.lo[k] == 0) a = -inf;
    if (!periodic && b.hi[k] == n[k]) e = inf;
    const auto gap = [&](Real y) { return std::max({a - y, Real(0), y - e}); };
    Real d = gap(x[k]);
    if (periodic) {
      const Real L = dom.hi[k] - dom.lo[k];
      d = std::min({d, gap(x[k] - L), gap(x[k] + L)});
    }
    d2 += d * d;
  }
  return d2 < halo_ * halo_;
}

void MpiPartition::find_near(const sph::NeighborGrid& grid) {
  const sph::Domain& dom = grid.domain();
  const std::array<int, 3> n = grid.cells();
  const Vec3& cs = grid.cell_size();
  const Real inf = std::numeric_limits<Real>::infinity();
  const auto extent = [&](const Box& b, int k, Real& a, Real& e) {
    a = dom.lo[k] + b.lo[k] * cs[k];
    e = dom.lo[k] + b.hi[k] * cs[k];
    if (!dom.periodic[k] && b.lo[k] == 0) a = -inf;
    if (!dom.periodic[k] && b.hi[k] == n[k]) e = inf;
  };
  near_.clear();
  const Box& mine = boxes_[rank_];
  for (int r = 0; r < ranks_; ++r) {
    if (r == rank_) continue;
    Real d2 = 0.0;
    for (int k = 0; k < 3; ++k) {
      Real a1, e1, a2, e2;
      extent(mine, k, a1, e1);
      extent(boxes_[r], k, a2, e2);
      const auto gap = [&](Real shift) { return std::max({a2 + shift - e1, a1 - e2 - shift, Real(0)}); };
      Real d = gap(0.0);
      if (dom.periodic[k]) {
        const Real L = dom.hi[k] - dom.lo[k];
        d = std::min({d, gap(L), gap(-L)});
      }
      d2 += d * d;
    }
    // A little wider than near_box's test: a particle on its box's face is within rounding of it.
    if (d2 < halo_ * halo_ * (1.0 + 1e-9)) near_.push_back(r);
  }
}

int MpiPartition::bisect(const Box& box, int r0, int r1, const std::vector<std::array<int, 3>>& cells,
                         const std::vector<std::int64_t>& weights, bool collective) {
  const int node = static_cast<int>(tree_.size());
  tree_.emplace_back();
  if (r1 - r0 == 1) {
    boxes_[r0] = box;
    tree_[node].rank = r0;
    return node;
  }
  int axis = -1;
  for (int k = 0; k < 3; ++k) {
    const int len = box.hi[k] - box.lo[k];
    if (len >= 2 && (axis < 0 || len > box.hi[axis] - box.lo[axis])) axis = k;
  }
  if (axis < 0)
    throw std::runtime_error("the domain decomposition cannot split a box of one grid cell between " +
                             std::to_string(r1 - r0) + " processes: use fewer processes (mpirun -np)");
  const int len = box.hi[axis] - box.lo[axis];
  std::vector<std::int64_t> h(len, 0);
  for (std::size_t i = 0; i < cells.size(); ++i)
    if (box.holds(cells[i])) h[cells[i][axis] - box.lo[axis]] += weights[i];
  if (collective) MPI_Allreduce(MPI_IN_PLACE, h.data(), len, MPI_INT64_T, MPI_SUM, MPI_COMM_WORLD);
  std::int64_t total = 0;
  for (const std::int64_t v : h) total += v;
  const int nl = (r1 - r0) / 2;
  const double target = static_cast<double>(total) * nl / (r1 - r0);
  int cut = 1;
  double best = std::numeric_limits<double>::infinity();
  std::int64_t acc = 0;
  for (int c = 1; c < len; ++c) {
    acc += h[c - 1];
    const double err = std::abs(static_cast<double>(acc) - target);
    if (err < best) {
      best = err;
      cut = c;
    }
  }
  Box left = box, right = box;
  left.hi[axis] = right.lo[axis] = box.lo[axis] + cut;
  tree_[node].axis = axis;
  tree_[node].cut = box.lo[axis] + cut;
  const int l = bisect(left, r0, r0 + nl, cells, weights, collective);
  const int r = bisect(right, r0 + nl, r1, cells, weights, collective);
  tree_[node].left = l;
  tree_[node].right = r;
  return node;
}

void MpiPartition::pack(const sph::ParticleSet& ps, const std::vector<std::vector<Real>*>& carried,
                        const std::vector<std::uint32_t>& which, std::vector<std::byte>& out) const {
  out.clear();
  ps.pack(which, out);
  // The records' size is not a multiple of 8: the values are copied as bytes, not stored
  // through a misaligned Real*.
  for (const std::vector<Real>* c : carried) {
    const std::size_t at = out.size();
    out.resize(at + which.size() * sizeof(Real));
    for (std::size_t k = 0; k < which.size(); ++k)
      std::memcpy(out.data() + at + k * sizeof(Real), &(*c)[which[k]], sizeof(Real));
  }
}

void MpiPartition::exchange(const std::vector<std::vector<std::byte>>& out, std::vector<std::byte>& in,
                            std::vector<std::size_t>& from) {
  // The sizes travel in 64 bits, and every process learns the largest send and receive
  // before any refuses one over MPI_Alltoallv's int counts: all of them throw, none waits.
  std::vector<std::int64_t> sc64(ranks_), rc64(ranks_);
  std::int64_t totals[2] = {0, 0};  // this process's send and receive, bytes
  for (int r = 0; r < ranks_; ++r) {
    sc64[r] = static_cast<std::int64_t>(out[r].size());
    totals[0] += sc64[r];
  }
  MPI_Alltoall(sc64.data(), 1, MPI_INT64_T, rc64.data(), 1, MPI_INT64_T, MPI_COMM_WORLD);
  for (int r = 0; r < ranks_; ++r) totals[1] += rc64[r];
  MPI_Allreduce(MPI_IN_PLACE, totals, 2, MPI_INT64_T, MPI_MAX, MPI_COMM_WORLD);
  if (totals[0] > std::numeric_limits<int>::max() || totals[1] > std::numeric_limits<int>::max())
    throw std::runtime_error("a migration would send up to " + std::to_string(totals[0]) + " and receive up to " +
                             std::to_string(totals[1]) + " bytes on one process, more than 2 GB: use more processes");
  std::vector<int> sc(ranks_), rc(ranks_), sd(ranks_, 0), rd(ranks_, 0);
  std::vector<std::byte> flat;
  flat.reserve(static_cast<std::size_t>(totals[0]));
  for (int r = 0; r < ranks_; ++r) {
    sd[r] = static_cast<int>(flat.size());
    sc[r] = static_cast<int>(sc64[r]);
    rc[r] = static_cast<int>(rc64[r]);
    flat.insert(flat.end(), out[r].begin(), out[r].end());
  }
  std::size_t rtotal = 0;
  for (int r = 0; r < ranks_; ++r) {
    rd[r] = static_cast<int>(rtotal);
    rtotal += rc[r];
  }
  in.resize(rtotal);
  MPI_Alltoallv(flat.data(), sc.data(), sd.data(), MPI_BYTE, in.data(), rc.data(), rd.data(), MPI_BYTE,
                MPI_COMM_WORLD);
  from.assign(rc.begin(), rc.end());
}

void MpiPartition::append(sph::ParticleSet& ps, const std::vector<std::vector<Real>*>& carried,
                          const std::vector<std::byte>& in, const std::vector<std::size_t>& from,
                          std::vector<std::int32_t>& owner, bool ghosts) {
  const std::size_t per = ps.record_bytes() + carried.size() * sizeof(Real);
  std::size_t at = 0;
  for (int r = 0; r < ranks_; ++r) {
    const std::size_t count = from[r] / per;
    if (count * per != from[r]) throw std::logic_error("a partial particle record arrived");
    if (ghosts) ghosts_from_[r] = static_cast<std::int64_t>(count);
    if (count == 0) continue;
    const std::size_t n0 = ps.size();
    ps.append(in.data() + at, count);
    const std::byte* c0 = in.data() + at + count * ps.record_bytes();
    for (std::size_t a = 0; a < carried.size(); ++a) {
      const std::size_t n1 = carried[a]->size();
      carried[a]->resize(n1 + count);
      std::memcpy(carried[a]->data() + n1, c0 + a * count * sizeof(Real), count * sizeof(Real));
    }
    owner.insert(owner.end(), count, ghosts ? r : rank_);
    (void)n0;
    at += from[r];
  }
}

void MpiPartition::redistribute(sph::ParticleSet& ps, const sph::NeighborGrid& grid, Real halo,
                                const std::vector<std::vector<Real>*>& carried, std::vector<std::int32_t>& owner,
                                int threads) {
  const auto t0 = Clock::now();
  halo_ = halo;
  ++stats_.redistributions;
  const auto select = [&](const std::vector<std::uint32_t>& keep) {
    ps.select(keep, threads);
    for (std::vector<Real>* c : carried) {
      std::vector<Real> kept(keep.size());
      for (std::size_t k = 0; k < keep.size(); ++k) kept[k] = (*c)[keep[k]];
      c->swap(kept);
    }
    std::vector<std::int32_t> o(keep.size());
    for (std::size_t k = 0; k < keep.size(); ++k) o[k] = owner.empty() ? rank_ : owner[keep[k]];
    owner.swap(o);
  };
  std::vector<std::int64_t> weights;
  const auto cells_of = [&](bool owned_only) {
    std::vector<std::array<int, 3>> cells;
    cells.reserve(ps.size());
    weights.clear();
    for (std::size_t i = 0; i < ps.size(); ++i)
      if (!owned_only || owner[i] == rank_) {
        cells.push_back(grid.cell_of(ps.pos[i]));
        weights.push_back(weight_of(ps.kind[i]));
      }
    return cells;
  };
  const Box whole{{0, 0, 0}, grid.cells()};
  std::vector<std::uint32_t> keep;
  if (first_) {
    // Every process built the whole scene: each one cuts the same boxes from the same counts
    // and keeps its own particles and its ghosts, with no message.
    const auto tb = Clock::now();
    boxes_.resize(ranks_);
    const std::vector<std::array<int, 3>> cells = cells_of(false);
    tree_.clear();
    bisect(whole, 0, ranks_, cells, weights, false);
    find_near(grid);
    stats_.rebalance_seconds += since(tb);
    std::vector<std::int32_t> o;
    std::fill(ghosts_from_.begin(), ghosts_from_.end(), 0);
    for (std::size_t i = 0; i < ps.size(); ++i) {
      const int r = owner_of(cells[i]);
      if (r == rank_ || near_box(ps.pos[i], boxes_[rank_], grid)) {
        keep.push_back(static_cast<std::uint32_t>(i));
        o.push_back(r);
        if (r != rank_) ++ghosts_from_[r];
      }
    }
    owner.clear();
    select(keep);
    owner.swap(o);
    first_ = false;
  } else {
    // The ghosts go; owned particles outside this box go to their new owners.
    for (std::size_t i = 0; i < ps.size(); ++i)
      if (owner[i] == rank_) keep.push_back(static_cast<std::uint32_t>(i));
    select(keep);
    std::int64_t mine = 0;
    for (std::size_t i = 0; i < ps.size(); ++i) mine += weight_of(ps.kind[i]);
    std::vector<std::int64_t> counts(ranks_);
    MPI_Allgather(&mine, 1, MPI_INT64_T, counts.data(), 1, MPI_INT64_T, MPI_COMM_WORLD);
    if (imbalance_of(counts) > imbalance_) {
      const auto tb = Clock::now();
      const std::vector<std::array<int, 3>> cells = cells_of(true);
      tree_.clear();
      bisect(whole, 0, ranks_, cells, weights, true);
      ++stats_.rebalances;
      stats_.rebalance_seconds += since(tb);
    }
    std::vector<std::vector<std::uint32_t>> leave(ranks_);
    keep.clear();
    for (std::size_t i = 0; i < ps.size(); ++i) {
      const int r = owner_of(grid.cell_of(ps.pos[i]));
      (r == rank_ ? keep : leave[r]).push_back(static_cast<std::uint32_t>(i));
    }
    std::vector<std::vector<std::byte>> out(ranks_);
    for (int r = 0; r < ranks_; ++r)
      if (!leave[r].empty()) pack(ps, carried, leave[r], out[r]);
    std::vector<std::byte> in;
    std::vector<std::size_t> from;
    exchange(out, in, from);
    select(keep);
    append(ps, carried, in, from, owner, false);
    // Ghosts: this process's particles within the halo of each near box.
    find_near(grid);  // the halo or the boxes may have changed
    for (int r = 0; r < ranks_; ++r) {
      leave[r].clear();
      out[r].clear();
    }
    for (const int r : near_) {
      for (std::size_t i = 0; i < ps.size(); ++i)
        if (near_box(ps.pos[i], boxes_[r], grid)) leave[r].push_back(static_cast<std::uint32_t>(i));
      if (!leave[r].empty()) pack(ps, carried, leave[r], out[r]);
    }
    exchange(out, in, from);
    append(ps, carried, in, from, owner, true);
  }
  owned_now_ = 0;
  load_now_ = 0;
  for (std::size_t i = 0; i < owner.size(); ++i)
    if (owner[i] == rank_) {
      ++owned_now_;
      load_now_ += weight_of(ps.kind[i]);
    }
  ghosts_now_ = static_cast<std::int64_t>(ps.size()) - owned_now_;
  stats_.migration_seconds += since(t0);
}

void MpiPartition::plan(const sph::ParticleSet& ps, const sph::NeighborGrid& grid,
                        const std::vector<std::int32_t>& owner) {
  for (int r = 0; r < ranks_; ++r) {
    send_[r].clear();
    recv_[r].clear();
  }
  for (std::size_t i = 0; i < ps.size(); ++i) {
    const auto u = static_cast<std::uint32_t>(i);
    if (owner[i] != rank_) {
      recv_[owner[i]].push_back(u);
      continue;
    }
    for (const int r : near_)
      if (near_box(ps.pos[i], boxes_[r], grid)) send_[r].push_back(u);
  }
  for (int r = 0; r < ranks_; ++r)
    if (static_cast<std::int64_t>(recv_[r].size()) != ghosts_from_[r])
      throw std::logic_error("process " + std::to_string(rank_) + " holds " + std::to_string(recv_[r].size()) +
                             " ghosts of process " + std::to_string(r) + ", which sent " +
                             std::to_string(ghosts_from_[r]));
}

// Where particle i's element of f stands (sph::HaloField), in elements.
std::size_t element(const sph::HaloField& f, std::uint32_t i) {
  return f.fluid_rows ? static_cast<std::size_t>(~f.fluid_rows[i]) : i;
}

void MpiPartition::refresh(std::initializer_list<sph::HaloField> fields) {
  const auto t0 = Clock::now();
  std::size_t per = 0;
  for (const sph::HaloField& f : fields) per += f.bytes;
  std::vector<MPI_Request> req;
  req.reserve(2 * ranks_);
  for (int r = 0; r < ranks_; ++r) {
    if (recv_[r].empty()) continue;
    rb_[r].resize(recv_[r].size() * per);
    req.emplace_back();
    MPI_Irecv(rb_[r].data(), static_cast<int>(rb_[r].size()), MPI_BYTE, r, 17, MPI_COMM_WORLD, &req.back());
  }
  for (int r = 0; r < ranks_; ++r) {
    const std::vector<std::uint32_t>& s = send_[r];
    if (s.empty()) continue;
    std::vector<std::byte>& b = sb_[r];
    b.resize(s.size() * per);
    std::byte* o = b.data();
    for (const sph::HaloField& f : fields) {
      const std::byte* d = static_cast<const std::byte*>(f.data);
      for (const std::uint32_t i : s) {
        // A field of the fluid only sends zeros for a marker, whose ghost has no element.
        if (f.fluid_rows && f.fluid_rows[i] >= 0)
          std::memset(o, 0, f.bytes);
        else
          std::memcpy(o, d + element(f, i) * f.bytes, f.bytes);
        o += f.bytes;
      }
    }
    req.emplace_back();
    MPI_Isend(b.data(), static_cast<int>(b.size()), MPI_BYTE, r, 17, MPI_COMM_WORLD, &req.back());
    stats_.halo_bytes += static_cast<std::int64_t>(b.size());
    ++stats_.halo_messages;
  }
  MPI_Waitall(static_cast<int>(req.size()), req.data(), MPI_STATUSES_IGNORE);
  for (int r = 0; r < ranks_; ++r) {
    const std::vector<std::uint32_t>& g = recv_[r];
    if (g.empty()) continue;
    const std::byte* in = rb_[r].data();
    for (const sph::HaloField& f : fields) {
      std::byte* d = static_cast<std::byte*>(f.data);
      for (const std::uint32_t i : g) {
        if (!(f.fluid_rows && f.fluid_rows[i] >= 0)) std::memcpy(d + element(f, i) * f.bytes, in, f.bytes);
        in += f.bytes;
      }
    }
  }
  stats_.halo_seconds += since(t0);
}

}  // namespace

std::unique_ptr<sph::Partition> make_mpi_partition(double imbalance) {
  return std::make_unique<MpiPartition>(imbalance);
}

PartitionStats partition_stats(sph::Partition& p) {
  auto* m = dynamic_cast<MpiPartition*>(&p);
  if (!m) throw std::invalid_argument("partition_stats: not a partition from make_mpi_partition");
  return m->stats();
}

#else  // no MPI in this build

bool mpi_built() { return false; }
MpiSession::MpiSession(int&, char**&) {}
MpiSession::~MpiSession() = default;
void MpiSession::abort_all(int code) { std::exit(code); }
bool MpiSession::any(bool flag) { return flag; }
std::string MpiSession::gather(const std::string& s) { return s; }
std::unique_ptr<sph::Partition> make_mpi_partition(double) {
  throw std::runtime_error("this build of the engine has no MPI (configure with -DSPHFSI_MPI=ON and libopenmpi-dev)");
}
PartitionStats partition_stats(sph::Partition&) {
  throw std::runtime_error("this build of the engine has no MPI");
}

#endif

}  // namespace fsi

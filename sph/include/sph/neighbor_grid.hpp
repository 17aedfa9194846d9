// Uniform-grid neighbour search with cells of at least one support radius.
//
// Particles are sorted by cell with a stable counting sort (O(N + cells)), so that the cells'
// particles lie contiguously and the force loop walks memory in order. Periodic axes use the
// minimum image; a periodic length of two or three cells is handled by visiting each distinct
// neighbour cell once, which is exact as long as the length is at least two radii.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <utility>
#include <vector>

#include "sph/common.hpp"

namespace sph {

namespace internal {
// Minimum image along one axis: d shifted by a period where it exceeds half of it; branch-free
// (half is infinite on open axes), so that the pair loops vectorise it.
inline Real min_image(Real d, Real period, Real half) {
  return d - period * (Real(d > half) - Real(d < -half));
}
// One component of a pair's separation in a pair loop: the minimum image where some axis is
// periodic (open axes have period 0, so it returns d there too, bit for bit), d itself where
// none is, which spares the loop six operations per component.
template <bool kWrap>
inline Real separation_1d(Real d, Real period, Real half) {
  if constexpr (kWrap) return min_image(d, period, half);
  return d;
}
// The pair loops' block of lanes (fluid_system.cpp, bce.cpp): each lane keeps its own partial
// sums, added in lane order at the end, so the sums' order is fixed by the list alone.
inline constexpr int kLanes = 8;
}  // namespace internal

struct Domain {
  Vec3 lo = Vec3::Zero();  // lower corner, m
  Vec3 hi = Vec3::Zero();  // upper corner, m
  std::array<bool, 3> periodic{false, false, false};

  Vec3 length() const { return hi - lo; }
  // Throws if a non-periodic coordinate of x lies outside [lo, hi].
  bool contains(const Vec3& x) const;
};

namespace internal {
// Zeroed storage straight from the kernel for arrays of at least kMappedBytes (mmap: its pages
// are zero and take no memory until written; munmap gives them back when freed), calloc below.
void* allocate_zeroed(std::size_t bytes);
void free_zeroed(void* p, std::size_t bytes);
// How many allocations allocate_zeroed has made in this process (every thread's), for the
// allocation tests: they bypass operator new.
std::int64_t zeroed_allocations();
// Whether arrays of kMappedBytes and more are mapped pages (not under AddressSanitizer, whose
// bounds checks need its own allocator, or where mmap is missing).
bool zeroed_pages_mapped();
inline constexpr std::size_t kMappedBytes = std::size_t(1) << 20;
}  // namespace internal

// The allocator of the lists' entries. A list is laid out with room to grow (an eighth of each
// segment), which the builds that follow fill as the flow compresses. Its storage is zeroed by
// the allocation (internal::allocate_zeroed) and its elements are default-initialised rather
// than zeroed, so the room a list has not yet written is not resident: the peak memory of a run
// is that of its largest list, not of its largest layout. A vector grown from empty holds zeros,
// as with std::allocator; grown within its capacity it keeps what was there, and the list build
// writes every entry it reads (its padding included) before a pair loop reads it.
template <class T>
struct ZeroedAllocator {
  using value_type = T;
  ZeroedAllocator() = default;
  template <class U>
  ZeroedAllocator(const ZeroedAllocator<U>&) noexcept {}
  T* allocate(std::size_t n) { return static_cast<T*>(internal::allocate_zeroed(n * sizeof(T))); }
  void deallocate(T* p, std::size_t n) noexcept { internal::free_zeroed(p, n * sizeof(T)); }
  template <class U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;  // default-initialised: a trivial U is left as it is
  }
  template <class U, class... A>
  void construct(U* p, A&&... a) {
    ::new (static_cast<void*>(p)) U(std::forward<A>(a)...);
  }
  template <class U>
  bool operator==(const ZeroedAllocator<U>&) const noexcept {
    return true;
  }
};
template <class T>
using ListArray = std::vector<T, ZeroedAllocator<T>>;

// Neighbours of particle i: entries start[i] .. end(i) = start[i] + counts[i]). The ranges do
// not overlap and need not be in particle order (the list build puts the fluid's lists first
// and the markers' after them).
// The entries are held in one of three forms:
//  - packed (the fluid's lists, when no run of candidate cells holds more than 255 particles):
//    the neighbours of a fluid particle lie in the runs of cells around its cell (a run is up
//    to three cells adjacent along the grid's fastest axis, contiguous in the sort order), and
//    its list holds, for each run with candidates in the fixed order of NeighborGrid::runs_of,
//    a byte with the count of its neighbours in the run and a byte per neighbour with its place
//    in the run; 1 byte per entry, and NeighborGrid::unpack turns it into indices. The markers'
//    lists are then in one of the two forms below, in their own ranges of offset or index;
//  - compact (when every pair lies within 32767 places of the sort order, as a grid sorted
//    along its longest axis gives): neighbour k of i is i + offset[k] - kBias, 2 bytes per entry;
//  - plain: index[k], 4 bytes per entry (the other lists, and a neighbour list that does not
//    fit, for example across a periodic axis).
struct NeighborList {
  static constexpr std::size_t kPadding = 16;  // readable entries past the last list
  static constexpr std::uint32_t kBias = 32768;
  // The ranges are 32-bit (8 bytes a particle, not 16): a list holds fewer than 2^32 entries,
  // about 40 million particles' lists at h = 1.3 dx, far more than a process's memory holds
  // with their state. check_size() refuses a larger one.
  using Range = std::uint32_t;
  std::vector<Range> start;
  // Each list's entries, 16-bit (2 bytes a particle, where an end would take 4): a list holds
  // at most kMaxCount entries, some 250 times a particle's neighbours at h = 2 dx. The list
  // builds refuse a longer one (check_count), which only particles piled onto each other give.
  using Count = std::uint16_t;
  static constexpr std::uint64_t kMaxCount = 65535;
  std::vector<Count> counts;
  std::uint64_t end(std::size_t i) const { return std::uint64_t(start[i]) + counts[i]; }
  // Throws std::runtime_error unless `entries` fit a list's count, naming the list and particle.
  static void check_count(std::uint64_t entries, const char* which, std::size_t i);
  // Throws InputError unless a list of `entries` entries (padding included) fits the ranges.
  static void check_size(std::uint64_t entries, const char* which);
  bool packed = false;                // the fluid's lists are in packed_entries
  bool compact = false;               // the other lists are in offset, else in index
  ListArray<std::uint8_t> packed_entries;
  ListArray<std::uint16_t> offset;  // compact form
  ListArray<std::uint32_t> index;   // plain form
  // Entries held for particle i (packed: bytes, counts included, so at least its neighbours).
  std::size_t count(std::size_t i) const { return counts[i]; }
  std::size_t entries() const { return compact ? offset.size() : index.size(); }
  // Neighbour k (start[i] <= k < end[i]) of particle i, when i's list is not packed (a marker's,
  // or any of a list that is not).
  std::uint32_t at(std::size_t i, std::uint64_t k) const {
    return compact ? static_cast<std::uint32_t>(i + offset[k] - kBias) : index[k];
  }
};

// Calls f(entries, decode) with the list's entry array and a functor decode(i, e) that turns
// particle i's entry e into the neighbour's index, so that a pair loop is compiled once per form;
// for lists that are not packed (the markers', or all of a list that is not).
template <class F>
decltype(auto) with_entries(const NeighborList& l, F&& f) {
  if (l.compact)
    return f(l.offset.data(), [](std::uint32_t i, std::uint16_t e) {
      return static_cast<std::uint32_t>(i + e - NeighborList::kBias);
    });
  return f(l.index.data(), [](std::uint32_t, std::uint32_t e) { return e; });
}

class NeighborGrid {
 public:
  // support: the kernel support, m; radius: the list radius (support plus a skin), m. Throws
  // InputError if the domain is empty or a periodic length is shorter than two supports (the
  // minimum image would then miss neighbours).
  NeighborGrid(const Domain& domain, Real support, Real radius);

  const Domain& domain() const { return domain_; }
  // Bytes allocated for the sort's and the list build's scratch (kept between builds).
  std::size_t scratch_bytes() const;
  Real radius() const { return radius_; }
  // How many times build_list laid the list out afresh (a first build, a new thread count, a
  // segment outgrown, a change of form), each a counting scan and a writing scan.
  std::int64_t layouts() const { return layouts_; }
  // The radius of the list build's single-precision distance filter (radius() widened by its
  // rounding) for staged coordinates up to `extent` from the domain's lower corner (at least
  // the domain's size): the list holds every pair within radius() and may hold pairs up to this.
  Real filter_radius(Real extent = 0.0) const;
  std::array<int, 3> cells() const { return n_; }

  // Minimum-image separation a - b of two points inside the (wrapped) domain; exact for
  // periodic lengths >= 2 radii. Branch-free: half_period_ is infinite on open axes.
  Vec3 separation(const Vec3& a, const Vec3& b) const {
    Vec3 d = a - b;
    for (int k = 0; k < 3; ++k) d[k] = internal::min_image(d[k], period_[k], half_period_[k]);
    return d;
  }

  const Vec3& period() const { return period_; }            // 0 on open axes
  const Vec3& half_period() const { return half_period_; }  // infinite on open axes

  // Wraps x into the domain along periodic axes.
  Vec3 wrap(Vec3 x) const;

  // Order of the particles by cell and, within a cell, by id (new[i] = old[order[i]]): after
  // permuting by it, each cell's particles are contiguous and ascending in id. Also records the
  // cell ranges for that order. The order depends only on the positions and ids, not on the
  // order the particles came in, so that a domain decomposition (whose processes hold the same
  // particles in other orders) lists every particle's neighbours in the same order.
  // The order is held in the staged positions' storage, which a sort makes stale (the next
  // build_list stages them again): it is valid until then, and until then displacements()
  // answers unknown.
  std::span<const std::uint32_t> sort(const std::vector<Vec3>& pos, const std::vector<ParticleId>& id,
                                      int threads);

  // Neighbours within the radius (excluding i itself), visiting cells in a fixed order, for
  // positions already in the order of the last sort(). Where marker_flags is given, a particle
  // i with marker_flags[i] != 0 gets only neighbours j with marker_flags[j] == 0.
  // scratch: room the caller may lend for the markers' counts (threads x particles entries,
  // its contents lost); where it is shorter the grid uses arrays of its own, kept between builds.
  void build_list(const std::vector<Vec3>& pos, const std::uint8_t* marker_flags,
                  NeighborList& list, int threads, std::span<std::uint32_t> scratch = {});
  // Whether build_list filters candidates 16 at a time (AVX-512 builds; on by default) or one
  // at a time, as builds without AVX-512 always do. The two give the same list; the switch is
  // there so that a test can show it on a machine that has AVX-512.
  void set_vector_filter(bool on) { vector_filter_ = on; }

  // How far the particles have moved since the last build_list, for the rebuild test. A pair
  // not in a list was farther apart than the list radius at the build; it can have come within
  // the radius only if the two have moved apart by more than the skin, |d_i - d_j| > skin. Two
  // bounds on |d_i - d_j| over all pairs are kept: twice the largest |d| (which a flow at rest
  // but for one fast jet sets), and the diagonal of the box that holds every d (which a flow
  // moving as a whole keeps small: a translation moves no pair apart).
  struct Displacements {
    Vec3 lo = Vec3::Constant(std::numeric_limits<Real>::infinity());  // the box of the d
    Vec3 hi = Vec3::Constant(-std::numeric_limits<Real>::infinity());
    Real largest = 0.0;   // the largest |d|
    Real rounding = 0.0;  // a bound on any one d's error (the staged positions' rounding)
    bool unknown = false; // no build since the last sort, another particle count, or a NaN

    // Points tracked besides the particles (Approach 1's projection points), exact.
    void add(const Vec3& d) {
      lo = lo.cwiseMin(d);
      hi = hi.cwiseMax(d);
      largest = std::max(largest, d.norm());
      unknown = unknown || !std::isfinite(d.squaredNorm());
    }
    // An upper bound on |d_i - d_j| over every two particles or points: infinite if unknown.
    Real apart() const;
  };
  // Order-independent (minima and maxima only), so thread-count independent. The positions the
  // build staged (single precision) stand for those at the build, and their rounding counts in
  // `rounding`, so a bound below the skin is exact.
  Displacements displacements(const std::vector<Vec3>& pos, int threads) const;
  // The positions the last build staged, per axis, m from the domain's lower corner (a
  // checkpoint saves them, so that a restart rebuilds where the saved run would have).
  std::vector<float>& staged(int axis) { return axis == 0 ? px_ : axis == 1 ? py_ : pz_; }
  std::size_t staged_count() const { return px_.size(); }

  // The packed lists' decoder keeps the runs of the cell it met last: particles sorted by cell
  // share them (a pair loop over consecutive particles finds each cell's runs once).
  static constexpr int kMaxRuns = 27;
  struct RunCache {
    std::uint32_t lo = 1, hi = 0;  // the cell's particles, [lo, hi)
    int runs = 0;                  // its runs with candidates, and where each begins
    std::array<std::uint32_t, kMaxRuns> base{};
  };
  // Particle i's neighbours (from a list this grid built last, or its checkpoint) as particle
  // indices, in the list's order, into out (room for l.count(i) + kUnpackSlack of them);
  // returns their count.
  // scanned: i is not a marker (build_list's marker_flags), so its list is packed if l is.
  std::size_t neighbours(const NeighborList& l, std::uint32_t i, bool scanned, std::uint32_t* out,
                         RunCache& cache) const {
    const std::uint64_t b = l.start[i], e = l.end(i);
    if (l.packed && scanned) return unpack(l, i, out, cache);
    std::size_t m = 0;
    for (std::uint64_t k = b; k < e; ++k) out[m++] = l.at(i, k);
    return m;
  }
  // The packed list of particle i as indices; returns their count. Runs are unpacked sixteen
  // entries at a time (one vector), so out needs kUnpackSlack places past the list's count, and
  // the list's bytes may be read up to 15 past a run's end (NeighborList::kPadding).
  static constexpr std::size_t kUnpackSlack = 16;
  std::size_t unpack(const NeighborList& l, std::uint32_t i, std::uint32_t* __restrict out,
                     RunCache& cache) const {
    if (!(i >= cache.lo && i < cache.hi)) find_runs(i, cache);
    const std::uint8_t* __restrict p = l.packed_entries.data() + l.start[i];
    std::uint32_t* __restrict o = out;
    for (int r = 0; r < cache.runs; ++r) {
      const unsigned c = *p++;
      const std::uint32_t b = cache.base[r];
      for (unsigned k = 0; k < c; k += 16)
        for (unsigned e = 0; e < 16; ++e) o[k + e] = b + p[k + e];
      o += c;
      p += c;
    }
    return static_cast<std::size_t>(o - out);
  }
  // The cells' ranges in the sort order (cells + 1 entries; a checkpoint saves them with a
  // packed list, which needs them to unpack).
  std::vector<std::uint32_t>& cell_starts() { return cell_start_; }
  // For a restored list of n particles: throws InputError unless the cells' ranges cover them
  // in order, and (check_packed) particle i's packed list reads within its range and its runs.
  void check_cells(std::size_t n) const;
  void check_packed(const NeighborList& l, std::uint32_t i) const;

  // Calls f(j, d) for every particle j within the radius of point x (d = x - pos[j]).
  template <class F>
  void for_each_near(const Vec3& x, const std::vector<Vec3>& pos, F&& f) const {
    const std::array<int, 3> c = cell_of(x);
    std::array<int, 3> lo_n[3];
    std::array<int, 3> cnt{};
    for (int k = 0; k < 3; ++k) cnt[k] = neighbor_cells(k, c[k], lo_n[k]);
    const Real r2 = radius_ * radius_;
    for (int a = 0; a < cnt[2]; ++a)
      for (int b = 0; b < cnt[1]; ++b)
        for (int e = 0; e < cnt[0]; ++e) {
          const std::size_t cell = flat(lo_n[0][e], lo_n[1][b], lo_n[2][a]);
          for (std::uint32_t j = cell_start_[cell]; j < cell_start_[cell + 1]; ++j) {
            const Vec3 d = separation(x, pos[j]);
            if (d.squaredNorm() < r2) f(j, d);
          }
        }
  }

  // The cell holding point x (clamped into the grid along open axes, wrapped along periodic ones).
  std::array<int, 3> cell_of(const Vec3& x) const;
  const Vec3& cell_size() const { return cell_size_; }

 private:
  // The cell's index in the sort: axes ordered fast_ (stride 1), then the middle one, then the
  // slowest, which is the axis with the most cells, so that the three slabs of cells around a
  // particle hold as few particles as the grid allows (the list stores neighbours as 16-bit
  // offsets from the first of them, NeighborList).
  std::size_t flat(int i, int j, int k) const {
    return static_cast<std::size_t>(i) * stride_[0] + static_cast<std::size_t>(j) * stride_[1] +
           static_cast<std::size_t>(k) * stride_[2];
  }
  // The distinct cells next to (and including) cell c along axis k; returns their count.
  int neighbor_cells(int k, int c, std::array<int, 3>& out) const;
  // The runs of candidate cells around cell c, in the list's fixed order: run m is particles
  // j0[m] .. j1[m]) (up to three cells adjacent along the fastest axis). Returns their count.
  int runs_of(const std::array<int, 3>& c, std::uint32_t* j0, std::uint32_t* j1) const;
  // The cell holding particle i in the sort order, and its runs with candidates, into cache.
  void find_runs(std::uint32_t i, RunCache& cache) const;

  Domain domain_;
  Real radius_;
  std::array<int, 3> n_{};
  std::array<int, 3> axis_{0, 1, 2};        // the axes from the fastest to the slowest in flat()
  std::array<std::size_t, 3> stride_{};     // flat()'s stride per axis (x, y, z)
  Vec3 cell_size_, inv_cell_size_;
  Vec3 period_, inv_period_;  // zero along non-periodic axes
  Vec3 half_period_;          // infinite along non-periodic axes
  // Scratch of sort() and build_list(), kept from one build to the next so that a rebuild
  // allocates only where a buffer must grow past its capacity.
  std::vector<std::uint32_t> cell_start_;  // size cells + 1
  std::vector<std::uint32_t> cell_fill_;   // the sort's insertion points, per cell
  // The list's layout (build_list): per thread, its segment's start and capacity, and the
  // entries its chunk took in the last scan; the room after the segments for the markers' lists.
  std::vector<std::uint64_t> seg_begin_, seg_cap_, seg_used_;
  std::uint64_t markers_cap_ = 0;
  bool vector_filter_ = true;  // set_vector_filter
  std::int64_t layouts_ = 0;
  bool wide_ = false;  // the last build met a pair too far apart in the order for 16-bit offsets
  bool long_ = false;  // the last build met a run of over 255 candidates (no packed list)
  // Positions staged for the list build's distance filter: single precision, from the domain's
  // lower corner (the filter's radius carries the rounding, so no pair within it is missed).
  // Kept until the next sort: they tell how far the particles have moved since the build. The
  // sort, which comes only when they have moved too far, keeps its cell of each particle in
  // px_'s storage and the order it returns in py_'s (8 bytes a particle less than arrays of
  // their own); stale_ says so until build_list stages the positions again.
  std::vector<float> px_, py_, pz_;
  bool stale_ = false;
  // Per thread: its chunk's entries per marker, then its offsets in the markers' lists (where
  // build_list's caller lends no room for them).
  std::vector<std::vector<std::uint32_t>> fill_;
  std::vector<std::uint32_t*> counts_;  // per thread: where its counts stand (fill_ or lent)
  std::vector<std::vector<std::uint32_t>> unpacked_;  // per thread: a fluid list, unpacked
};

}  // namespace sph

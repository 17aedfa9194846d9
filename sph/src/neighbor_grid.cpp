#include "sph/neighbor_grid.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>
#include <stdexcept>
#include <omp.h>
#if defined(__unix__) || defined(__APPLE__)
#include <sys/mman.h>
#define SPHFSI_MMAP 1
#endif
#if defined(__SANITIZE_ADDRESS__)
#define SPHFSI_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define SPHFSI_ASAN 1
#endif
#endif
#if defined(__AVX512F__) && defined(__AVX512VL__) && defined(__AVX512BW__) && defined(__AVX512VBMI2__)
#include <immintrin.h>
#define SPHFSI_LIST_AVX512 1
#endif

namespace sph {

using internal::concat;

namespace internal {
// Under AddressSanitizer every size comes from calloc, whose bounds it checks.
#if defined(SPHFSI_MMAP) && !defined(SPHFSI_ASAN)
constexpr bool kMapped = true;
#else
constexpr bool kMapped = false;
#endif

std::atomic<std::int64_t> zeroed_count{0};

std::int64_t zeroed_allocations() { return zeroed_count.load(std::memory_order_relaxed); }

bool zeroed_pages_mapped() { return kMapped; }

void* allocate_zeroed(std::size_t bytes) {
  zeroed_count.fetch_add(1, std::memory_order_relaxed);
  if (bytes == 0) bytes = 1;
#ifdef SPHFSI_MMAP
  if (kMapped && bytes >= kMappedBytes) {
    void* p = ::mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (p == MAP_FAILED) throw std::bad_alloc();
    return p;
  }
#endif
  void* p = std::calloc(bytes, 1);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}

void free_zeroed(void* p, std::size_t bytes) {
  if (p == nullptr) return;
  if (bytes == 0) bytes = 1;
#ifdef SPHFSI_MMAP
  if (kMapped && bytes >= kMappedBytes) {
    ::munmap(p, bytes);
    return;
  }
#endif
  std::free(p);
}
}  // namespace internal

namespace {

// The list build's distance filter: whether candidate (dx, dy, dz) (float, minimum image
// already taken) lies within the filter radius. The sum is written with explicit fused
// multiply-adds so that the scalar filter and the vectorised one below give the same list.
inline bool within(float dx, float dy, float dz, float r2) {
  return std::fma(dz, dz, std::fma(dy, dy, dx * dx)) < r2;
}

#ifdef SPHFSI_LIST_AVX512
// The filter on 16 candidates j, j + 1, ... of particle i at once (lanes outside `valid` are
// off): the mask of those within r2, the minimum image and the test as in `within`.
struct Filter16 {
  __m512 xi, yi, zi, Lx, Ly, Lz, Hx, Hy, Hz, nHx, nHy, nHz, r2, one;

  Filter16(float x, float y, float z, float lx, float ly, float lz, float hx, float hy, float hz, float rr)
      : xi(_mm512_set1_ps(x)), yi(_mm512_set1_ps(y)), zi(_mm512_set1_ps(z)), Lx(_mm512_set1_ps(lx)),
        Ly(_mm512_set1_ps(ly)), Lz(_mm512_set1_ps(lz)), Hx(_mm512_set1_ps(hx)), Hy(_mm512_set1_ps(hy)),
        Hz(_mm512_set1_ps(hz)), nHx(_mm512_set1_ps(-hx)), nHy(_mm512_set1_ps(-hy)), nHz(_mm512_set1_ps(-hz)),
        r2(_mm512_set1_ps(rr)), one(_mm512_set1_ps(1.0f)) {}

  // d - L (float(d > H) - float(d < -H)), as the scalar filter computes it.
  __m512 image(__m512 d, __m512 L, __m512 H, __m512 nH) const {
    const __m512 t = _mm512_sub_ps(_mm512_maskz_mov_ps(_mm512_cmp_ps_mask(d, H, _CMP_GT_OQ), one),
                                   _mm512_maskz_mov_ps(_mm512_cmp_ps_mask(d, nH, _CMP_LT_OQ), one));
    return _mm512_sub_ps(d, _mm512_mul_ps(L, t));
  }

  __mmask16 operator()(const float* X, const float* Y, const float* Z, std::uint32_t j, __mmask16 valid) const {
    const __m512 dx = image(_mm512_sub_ps(xi, _mm512_maskz_loadu_ps(valid, X + j)), Lx, Hx, nHx);
    const __m512 dy = image(_mm512_sub_ps(yi, _mm512_maskz_loadu_ps(valid, Y + j)), Ly, Hy, nHy);
    const __m512 dz = image(_mm512_sub_ps(zi, _mm512_maskz_loadu_ps(valid, Z + j)), Lz, Hz, nHz);
    const __m512 d2 = _mm512_fmadd_ps(dz, dz, _mm512_fmadd_ps(dy, dy, _mm512_mul_ps(dx, dx)));
    return _mm512_mask_cmp_ps_mask(valid, d2, r2, _CMP_LT_OQ);
  }
};
#endif

}  // namespace

bool Domain::contains(const Vec3& x) const {
  for (int k = 0; k < 3; ++k)
    if (!periodic[k] && !(x[k] >= lo[k] && x[k] <= hi[k])) return false;
  return true;
}

void NeighborList::check_size(std::uint64_t entries, const char* which) {
  if (entries > std::numeric_limits<Range>::max())
    throw InputError(internal::concat("the ", which, " would hold ", entries, " entries, more than the ",
                                      std::numeric_limits<Range>::max(),
                                      " its 32-bit ranges reach: run fewer particles per process (mpirun -np N)"));
}

void NeighborList::check_count(std::uint64_t entries, const char* which, std::size_t i) {
  if (entries > kMaxCount)
    throw std::runtime_error(internal::concat("the ", which, " of particle ", i, " would hold at least ", entries,
                                              " entries, more than the ", kMaxCount,
                                              " a list holds: particles piled onto each other (a state gone bad)"));
}

NeighborGrid::NeighborGrid(const Domain& domain, Real support, Real radius)
    : domain_(domain), radius_(radius) {
  require_positive("kernel support", support);
  require_positive("neighbour search radius", radius);
  static const char* axis = "xyz";
  const Vec3 L = domain.length();
  for (int k = 0; k < 3; ++k) {
    if (!(L[k] > 0.0))
      throw InputError(concat("domain length along ", axis[k], " must be > 0, got ", L[k],
                              " from lo ", domain.lo[k], " to hi ", domain.hi[k]));
    if (domain.periodic[k] && L[k] < 2.0 * support * (1.0 - 1e-12))
      throw InputError(concat("periodic length along ", axis[k], " must be at least two kernel "
                              "supports (", 2.0 * support, " m), got ", L[k], " m"));
    const double cells = std::floor(L[k] / radius);
    if (cells > 1e6)
      throw InputError(concat("domain length along ", axis[k], " is ", L[k],
                              " m, more than a million cells of ", radius, " m"));
    n_[k] = std::max(1, static_cast<int>(cells));
    cell_size_[k] = L[k] / n_[k];
    inv_cell_size_[k] = 1.0 / cell_size_[k];
    period_[k] = domain.periodic[k] ? L[k] : 0.0;
    inv_period_[k] = domain.periodic[k] ? 1.0 / L[k] : 0.0;
    half_period_[k] = domain.periodic[k] ? 0.5 * L[k] : std::numeric_limits<Real>::infinity();
  }
  // The slowest axis is the one with the most cells; the other two keep their x, y, z order.
  int slow = 2;
  for (int k = 1; k >= 0; --k)
    if (n_[k] > n_[slow]) slow = k;
  int m = 0;
  for (int k = 0; k < 3; ++k)
    if (k != slow) axis_[m++] = k;
  axis_[2] = slow;
  stride_[axis_[0]] = 1;
  stride_[axis_[1]] = static_cast<std::size_t>(n_[axis_[0]]);
  stride_[axis_[2]] = static_cast<std::size_t>(n_[axis_[0]]) * n_[axis_[1]];
  const double total = double(n_[0]) * n_[1] * n_[2];
  if (total > 2e8)
    throw InputError(concat("neighbour grid would have ", total, " cells (domain ",
                            internal::fmt(L), " m, cell ", radius, " m); expected at most 2e8"));
  cell_start_.assign(static_cast<std::size_t>(total) + 1, 0);
}

std::size_t NeighborGrid::scratch_bytes() const {
  std::size_t b = (cell_start_.capacity() + cell_fill_.capacity()) *
                      sizeof(std::uint32_t) +
                  (px_.capacity() + py_.capacity() + pz_.capacity()) * sizeof(float);
  for (const auto& s : fill_) b += s.capacity() * sizeof(std::uint32_t);
  for (const auto& s : unpacked_) b += s.capacity() * sizeof(std::uint32_t);
  return b;
}

NeighborGrid::Displacements NeighborGrid::displacements(const std::vector<Vec3>& pos, int threads) const {
  Displacements out;
  if (stale_ || px_.size() != pos.size()) {
    out.unknown = true;
    return out;
  }
  // A staged coordinate s = float(x - lo) is within |s| 2^-24 of x - lo; the bound below takes
  // twice that per component (and the norm's sum of them), which also covers the double
  // arithmetic here.
  const double ulp2 = std::ldexp(1.0, -23);
  const Vec3 lo = domain_.lo;
  constexpr Real inf = std::numeric_limits<Real>::infinity();
  Real worst = 0.0, err_max = 0.0;
  Real lx = inf, ly = inf, lz = inf, hx = -inf, hy = -inf, hz = -inf;
  bool bad = false;
  const std::int64_t n = static_cast<std::int64_t>(pos.size());
#pragma omp parallel for schedule(static) num_threads(std::max(1, threads)) \
    reduction(max : worst, err_max, hx, hy, hz) reduction(min : lx, ly, lz) reduction(|| : bad)
  for (std::int64_t i = 0; i < n; ++i) {
    const Real sx = px_[i], sy = py_[i], sz = pz_[i];
    const Real dx = internal::min_image(pos[i].x() - lo.x() - sx, period_[0], half_period_[0]);
    const Real dy = internal::min_image(pos[i].y() - lo.y() - sy, period_[1], half_period_[1]);
    const Real dz = internal::min_image(pos[i].z() - lo.z() - sz, period_[2], half_period_[2]);
    const Real err = ulp2 * (std::abs(sx) + std::abs(sy) + std::abs(sz));
    const Real d2 = dx * dx + dy * dy + dz * dz;
    bad = bad || !std::isfinite(d2);
    worst = std::max(worst, std::sqrt(d2));
    err_max = std::max(err_max, err);
    lx = std::min(lx, dx), ly = std::min(ly, dy), lz = std::min(lz, dz);
    hx = std::max(hx, dx), hy = std::max(hy, dy), hz = std::max(hz, dz);
  }
  out.lo = Vec3(lx, ly, lz);
  out.hi = Vec3(hx, hy, hz);
  out.largest = worst;
  out.rounding = err_max;
  out.unknown = bad;
  return out;
}

Real NeighborGrid::Displacements::apart() const {
  if (unknown) return std::numeric_limits<Real>::infinity();
  if (!(lo.x() <= hi.x())) return 0.0;  // nothing moved: no particle, no point
  // Each computed d is within `rounding` of the true one, so either bound takes it twice.
  return std::min(2.0 * largest, (hi - lo).norm()) + 2.0 * rounding;
}

Vec3 NeighborGrid::wrap(Vec3 x) const {
  for (int k = 0; k < 3; ++k) {
    if (!domain_.periodic[k]) continue;
    const Real L = period_[k];
    x[k] -= L * std::floor((x[k] - domain_.lo[k]) * inv_period_[k]);
    if (x[k] >= domain_.hi[k]) x[k] -= L;  // round-off guard
  }
  return x;
}

Real NeighborGrid::filter_radius(Real extent) const {
  extent = std::max(extent, domain_.length().maxCoeff());
  for (int k = 0; k < 3; ++k)
    if (domain_.periodic[k]) extent = std::max(extent, period_[k]);
  // Rounding: each staged coordinate and period is within extent 2^-24 of its value, the
  // differences and the minimum image add as much again per term, the squares and sums a few
  // units of the radius's last place: 8 extent 2^-24 per component (sqrt(3) of that in the
  // distance) plus 2^-20 of the radius bounds the float distance's error. The filter's radius
  // is widened by it, so every pair within radius_ is listed, and a few beyond it (as the skin
  // lists pairs beyond the support, whose terms vanish).
  const double ulp = std::ldexp(1.0, -24);
  return radius_ * (1.0 + 16.0 * ulp) + 14.0 * extent * ulp;
}

std::array<int, 3> NeighborGrid::cell_of(const Vec3& x) const {
  std::array<int, 3> c;
  for (int k = 0; k < 3; ++k) {
    // Converted to int only when in range: a NaN or a far-away position (which the state check
    // then names) must not reach the conversion, whose result would be undefined.
    const double f = std::floor((x[k] - domain_.lo[k]) * inv_cell_size_[k]);
    const int n = n_[k];
    int i = 0;  // NaN and -inf: the first cell
    if (f >= 0.0 && f < n) {
      i = static_cast<int>(f);
    } else if (domain_.periodic[k] && std::isfinite(f)) {
      double m = std::fmod(f, static_cast<double>(n));
      if (m < 0.0) m += n;
      i = std::min(static_cast<int>(m), n - 1);
    } else if (f >= n) {
      i = n - 1;
    }
    c[k] = i;
  }
  return c;
}

int NeighborGrid::neighbor_cells(int k, int c, std::array<int, 3>& out) const {
  int m = 0;
  for (int o = -1; o <= 1; ++o) {
    int i = c + o;
    if (domain_.periodic[k]) {
      i = (i + n_[k]) % n_[k];
    } else if (i < 0 || i >= n_[k]) {
      continue;
    }
    bool seen = false;
    for (int t = 0; t < m; ++t) seen = seen || out[t] == i;
    if (!seen) out[m++] = i;
  }
  return m;
}

std::span<const std::uint32_t> NeighborGrid::sort(const std::vector<Vec3>& pos,
                                                  const std::vector<ParticleId>& id, int threads) {
  const std::size_t n = pos.size();
  // The staged positions' arrays lend their storage (NeighborGrid's members).
  static_assert(sizeof(float) == sizeof(std::uint32_t));
  stale_ = true;
  px_.resize(n);
  py_.resize(n);
  std::uint32_t* const cell_of_particle = internal::lend_storage<std::uint32_t>(px_).data();
  std::uint32_t* const order = internal::lend_storage<std::uint32_t>(py_).data();
  const std::int64_t ni = static_cast<std::int64_t>(n);
#pragma omp parallel for schedule(static) num_threads(threads)
  for (std::int64_t i = 0; i < ni; ++i) {
    const auto c = cell_of(pos[i]);
    cell_of_particle[i] = static_cast<std::uint32_t>(flat(c[0], c[1], c[2]));
  }
  // Stable counting sort.
  std::fill(cell_start_.begin(), cell_start_.end(), 0u);
  for (std::size_t i = 0; i < n; ++i) ++cell_start_[cell_of_particle[i] + 1];
  for (std::size_t c = 1; c < cell_start_.size(); ++c) cell_start_[c] += cell_start_[c - 1];
  cell_fill_.assign(cell_start_.begin(), cell_start_.end() - 1);
  for (std::size_t i = 0; i < n; ++i)
    order[cell_fill_[cell_of_particle[i]]++] = static_cast<std::uint32_t>(i);
  // Within each cell, by id: an insertion sort, as a cell holds a few particles and most of
  // them kept their order since the last sort.
  const std::int64_t cells = static_cast<std::int64_t>(cell_start_.size()) - 1;
#pragma omp parallel for schedule(dynamic, 4096) num_threads(threads)
  for (std::int64_t c = 0; c < cells; ++c) {
    std::uint32_t* o = order;
    const std::uint32_t b = cell_start_[c], e = cell_start_[c + 1];
    for (std::uint32_t k = b + 1; k < e; ++k) {
      const std::uint32_t v = o[k];
      const ParticleId key = id[v];
      std::uint32_t q = k;
      while (q > b && id[o[q - 1]] > key) {
        o[q] = o[q - 1];
        --q;
      }
      o[q] = v;
    }
  }
  return {order, n};
}

int NeighborGrid::runs_of(const std::array<int, 3>& c, std::uint32_t* j0, std::uint32_t* j1) const {
  std::array<int, 3> nb[3];
  std::array<int, 3> cnt{};
  for (int k = 0; k < 3; ++k) cnt[k] = neighbor_cells(k, c[k], nb[k]);
  // Cells adjacent along the fast axis are adjacent in memory: merged into runs (at most 3
  // cells, sorted by insertion).
  const int fa = axis_[0], ma = axis_[1], sa = axis_[2];
  int xs[3];
  for (int a = 0; a < cnt[fa]; ++a) {
    int v = nb[fa][a], p = a;
    while (p > 0 && xs[p - 1] > v) {
      xs[p] = xs[p - 1];
      --p;
    }
    xs[p] = v;
  }
  int run_lo[3], run_hi[3], runs = 0;
  for (int a = 0; a < cnt[fa]; ++a) {
    if (runs > 0 && xs[a] == run_hi[runs - 1] + 1) {
      run_hi[runs - 1] = xs[a];
    } else {
      run_lo[runs] = run_hi[runs] = xs[a];
      ++runs;
    }
  }
  int m = 0;
  for (int sc = 0; sc < cnt[sa]; ++sc)
    for (int mc = 0; mc < cnt[ma]; ++mc)
      for (int r = 0; r < runs; ++r) {
        const std::size_t cell0 = nb[sa][sc] * stride_[sa] + nb[ma][mc] * stride_[ma];
        j0[m] = cell_start_[cell0 + run_lo[r]];
        j1[m] = cell_start_[cell0 + run_hi[r] + 1];
        ++m;
      }
  return m;
}

void NeighborGrid::check_cells(std::size_t n) const {
  const std::size_t cells = static_cast<std::size_t>(n_[0]) * n_[1] * n_[2];
  if (cell_start_.size() != cells + 1)
    throw InputError(concat("restored neighbors/cell_start must have ", cells + 1, " entries (the grid's cells + 1), got ",
                            cell_start_.size()));
  if (cell_start_.front() != 0 || cell_start_.back() != n)
    throw InputError(concat("restored neighbors/cell_start must run from 0 to ", n, ", got ", cell_start_.front(),
                            " to ", cell_start_.back()));
  for (std::size_t c = 0; c < cells; ++c)
    if (cell_start_[c + 1] < cell_start_[c])
      throw InputError(concat("restored neighbors/cell_start must not decrease, got ", cell_start_[c], " then ",
                              cell_start_[c + 1], " at cell ", c));
}

void NeighborGrid::check_packed(const NeighborList& l, std::uint32_t i) const {
  RunCache cache;
  find_runs(i, cache);
  std::uint64_t at = l.start[i];
  const std::uint64_t end = l.end(i);
  int r = 0;
  while (r < cache.runs && at < end) {
    const unsigned c = l.packed_entries[at++];
    if (at + c > end)
      throw InputError(concat("restored neighbors/packed_entries of particle ", i, " must hold its runs within ",
                              l.start[i], " to ", end, ", got a run of ", c, " at ", at - 1));
    for (unsigned k = 0; k < c; ++k)
      if (cache.base[r] + l.packed_entries[at + k] >= cell_start_.back())
        throw InputError(concat("restored neighbors/packed_entries of particle ", i, " must give particles < ",
                                cell_start_.back(), ", got ", cache.base[r] + l.packed_entries[at + k]));
    at += c;
    ++r;
  }
  if (r != cache.runs || at != end)
    throw InputError(concat("restored neighbors/packed_entries of particle ", i, " must hold one count per run of ",
                            "its cell (", cache.runs, ") and end at ", end, ", got ", r, " runs ending at ", at));
}

void NeighborGrid::find_runs(std::uint32_t i, RunCache& cache) const {
  // The last cell whose range starts at or before i (cell_start_ does not decrease; the cell
  // after it starts beyond i, so i is in it).
  const auto it = std::upper_bound(cell_start_.begin(), cell_start_.end(), i);
  std::size_t flat_cell = static_cast<std::size_t>(it - cell_start_.begin()) - 1;
  cache.lo = cell_start_[flat_cell];
  cache.hi = cell_start_[flat_cell + 1];
  std::array<int, 3> c;
  c[axis_[2]] = static_cast<int>(flat_cell / stride_[axis_[2]]);
  flat_cell %= stride_[axis_[2]];
  c[axis_[1]] = static_cast<int>(flat_cell / stride_[axis_[1]]);
  c[axis_[0]] = static_cast<int>(flat_cell % stride_[axis_[1]]);
  std::uint32_t j0[kMaxRuns], j1[kMaxRuns];
  const int m = runs_of(c, j0, j1);
  cache.runs = 0;
  for (int r = 0; r < m; ++r)
    if (j1[r] > j0[r]) cache.base[cache.runs++] = j0[r];
}

void NeighborGrid::build_list(const std::vector<Vec3>& pos,
                              const std::uint8_t* is_marker, NeighborList& list,
                              int threads, std::span<std::uint32_t> scratch) {
  // Particles that are not markers scan the cells around them. Markers want only their fluid
  // neighbours, which is the transpose of the fluid's marker neighbours (the distance test is
  // symmetric), so they do not scan at all: walls are often half of all particles.
  //
  // The fluid's lists are written in place, one segment per thread (below), and the markers'
  // lists follow them (or stand in their own array, beside packed fluid lists): the list holds
  // each entry once, with no copy of it built on the side.
  const std::size_t n = pos.size();
  const int nt = std::max(1, threads);
  list.start.resize(n);  // every entry is written below
  list.counts.resize(n);

  // Positions staged as three arrays of floats, from the domain's lower corner, for the
  // distance filter below (sixteen lanes of AVX-512 instead of eight, half the bytes).
  px_.resize(n);
  py_.resize(n);
  pz_.resize(n);
  stale_ = false;
  const Vec3 lo = domain_.lo;
  Real extent = 0.0;  // the largest |coordinate - lo|
#pragma omp parallel for schedule(static) num_threads(nt) reduction(max : extent)
  for (std::int64_t i = 0; i < static_cast<std::int64_t>(n); ++i) {
    const Vec3 d = pos[i] - lo;
    px_[i] = static_cast<float>(d.x());
    py_[i] = static_cast<float>(d.y());
    pz_[i] = static_cast<float>(d.z());
    extent = std::max(extent, d.cwiseAbs().maxCoeff());
  }
  // The filter's radius follows from the domain's size, the same for any subset of the
  // particles (the processes of a domain decomposition list the same pairs); only particles
  // beyond the domain (a body's markers that left it) widen it.
  const float r2 = static_cast<float>(std::pow(filter_radius(extent), 2));
  const float* X = px_.data();
  const float* Y = py_.data();
  const float* Z = pz_.data();
  const float Lx = static_cast<float>(period_[0]), Ly = static_cast<float>(period_[1]),
              Lz = static_cast<float>(period_[2]);
  const float Hx = static_cast<float>(half_period_[0]), Hy = static_cast<float>(half_period_[1]),
              Hz = static_cast<float>(half_period_[2]);

  // One scan of the fluid's lists. The particles are cut into contiguous chunks, eight per
  // thread, taken by the threads as they come free; chunk t is scanned into its own segment of
  // the list, [seg_begin_[t], seg_begin_[t] + seg_cap_[t]) of the fluid's array, sized from the
  // last build's count with an eighth more: no copy of the list is made on the side, and no
  // chunk waits for another. (One chunk per thread left the faster core idle: on the 2-core
  // test machine one core ran up to 22% slower than the other, each alone, and which one
  // changed over the day; docs/PERFORMANCE.md.) A chunk whose segment is too small goes on counting without writing.
  // The segments' layout depends on the thread count; each particle's list does not. Returns
  // whether every segment held its chunk.
  //
  // The fluid's entries are written packed (NeighborList) while no run of candidate cells holds
  // more than 255 particles, else compact (16-bit offsets from the particle) while every run
  // lies within NeighborList::kBias - 1 places of the particle, else plain; the markers' lists
  // are compact or plain by the same reach. A scan that meets a run too long or too far marks
  // the build so, and the list is laid out again in the form that fits.
#ifdef SPHFSI_LIST_AVX512
  const bool vector = vector_filter_;
#endif
  const std::size_t segs = nt == 1 ? 1 : 8 * static_cast<std::size_t>(nt);
  const int nseg = static_cast<int>(segs);
  if (seg_cap_.size() != segs) {
    seg_cap_.assign(segs, 0);
    seg_begin_.assign(segs, 0);
  }
  seg_used_.assign(segs, 0);
  std::uint64_t to_markers = 0;
  bool compact = !wide_, packed = !long_;
  constexpr std::uint32_t bias = NeighborList::kBias;
  bool narrow_all = true;  // every run of candidates within the offsets' reach (last scan)
  bool short_all = true;   // every run of at most 255 candidates (last scan)
  const auto scan = [&](bool write) {
    bool fits = true, narrow = true, short_runs = true;
    std::uint64_t over = n;  // the first particle whose list outgrows its count
    to_markers = 0;
#pragma omp parallel for schedule(dynamic, 1) num_threads(nt) reduction(&& : fits, narrow, short_runs) \
    reduction(+ : to_markers) reduction(min : over)
    for (int t = 0; t < nseg; ++t) {
      const std::size_t b = n * t / segs, e = n * (t + 1) / segs;
      const std::uint64_t base = seg_begin_[t];
      std::uint64_t cap = write ? seg_cap_[t] : 0;
      std::uint8_t* o8 = packed ? list.packed_entries.data() + base : nullptr;
      std::uint16_t* o16 = !packed && compact ? list.offset.data() + base : nullptr;
      std::uint32_t* o32 = !packed && !compact ? list.index.data() + base : nullptr;
      std::uint64_t used = 0;
      std::uint32_t run0[kMaxRuns], run1[kMaxRuns];
      for (std::size_t i = b; i < e; ++i) {
        list.start[i] = base + used;
        if (is_marker && is_marker[i]) {
          list.counts[i] = 0;
          continue;
        }
        const float xi = X[i], yi = Y[i], zi = Z[i];
        const int runs = runs_of(cell_of(pos[i]), run0, run1);
        const std::uint32_t ii = static_cast<std::uint32_t>(i);
        // Whether candidate j is a neighbour of i (minimum image, within the radius).
        const auto near = [&](std::uint32_t j) {
          float dx = xi - X[j], dy = yi - Y[j], dz = zi - Z[j];
          dx -= Lx * (float(dx > Hx) - float(dx < -Hx));
          dy -= Ly * (float(dy > Hy) - float(dy < -Hy));
          dz -= Lz * (float(dz > Hz) - float(dz < -Hz));
          return within(dx, dy, dz, r2) & (j != i);
        };
#ifdef SPHFSI_LIST_AVX512
        // The same filter on 16 candidates at a time, the neighbours' entries written with a
        // compressing store (the scalar loop below writes every candidate and advances past
        // those within the radius, one at a time: 15% of a 1-thread run's time went there).
        const Filter16 near16(xi, yi, zi, Lx, Ly, Lz, Hx, Hy, Hz, r2);
        // The mask of candidates j .. j + 15 (below j1) that are neighbours of i.
        const auto near_block = [&](std::uint32_t j, std::uint32_t j1) {
          const std::uint32_t m = std::min<std::uint32_t>(16, j1 - j);
          __mmask16 in = near16(X, Y, Z, j, _cvtu32_mask16((1u << m) - 1u));
          if (ii >= j && ii < j + 16) in &= _cvtu32_mask16(~(1u << (ii - j)));
          return in;
        };
#endif
        for (int r = 0; r < runs; ++r) {
          const std::uint32_t j0 = run0[r], j1 = run1[r];
          if (j1 == j0) continue;  // no candidates: no count byte either (find_runs skips it)
          if (j0 + bias < ii + 1 || j1 > ii + bias) narrow = false;
          if (j1 - j0 > 255) short_runs = false;
          const std::uint64_t head = packed ? 1 : 0;  // the run's count byte
#ifdef SPHFSI_LIST_AVX512
          // The run's neighbours, 16 candidates at a time: visit(j, in) sees the candidates
          // j .. j + 15 in mask `in` with `used` at their first entry (a compressing store writes
          // the form's entries there), and `used` then advances past them.
          const auto each_block = [&](auto visit) {
            for (std::uint32_t j = j0; j < j1; j += 16) {
              const __mmask16 in = near_block(j, j1);
              visit(j, in);
              used += static_cast<unsigned>(__builtin_popcount(_cvtmask16_u32(in)));
            }
          };
#endif
          if (used + head + (j1 - j0) > cap || (packed ? !short_runs : compact && !narrow)) {
            // Counting only (a sizing scan, a segment that is full, or a build whose form
            // met a run it cannot hold).
            cap = 0;
            used += head;
#ifdef SPHFSI_LIST_AVX512
            if (vector) {
              each_block([&](std::uint32_t j, __mmask16 in) {
                if (is_marker)
                  for (unsigned m = _cvtmask16_u32(in); m != 0; m &= m - 1)
                    to_markers += is_marker[j + static_cast<unsigned>(__builtin_ctz(m))] != 0;
              });
              continue;
            }
#endif
            for (std::uint32_t j = j0; j < j1; ++j) {
              const bool in = near(j);
              used += in;
              to_markers += in & (is_marker ? is_marker[j] != 0 : false);
            }
            continue;
          }
#ifdef SPHFSI_LIST_AVX512
          if (vector && packed) {
            const std::uint64_t at = used++;
            each_block([&](std::uint32_t j, __mmask16 in) {
              const __m128i off = _mm_add_epi8(_mm_setr_epi8(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15),
                                               _mm_set1_epi8(static_cast<char>(j - j0)));
              _mm_mask_compressstoreu_epi8(o8 + used, in, off);
            });
            o8[at] = static_cast<std::uint8_t>(used - at - 1);
          } else if (vector && compact) {
            each_block([&](std::uint32_t j, __mmask16 in) {
              const __m256i off = _mm256_add_epi16(
                  _mm256_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15),
                  _mm256_set1_epi16(static_cast<short>(static_cast<std::uint16_t>(j + bias - ii))));
              _mm256_mask_compressstoreu_epi16(o16 + used, in, off);
            });
          } else if (vector) {
            each_block([&](std::uint32_t j, __mmask16 in) {
              const __m512i idx = _mm512_add_epi32(
                  _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15),
                  _mm512_set1_epi32(static_cast<int>(j)));
              _mm512_mask_compressstoreu_epi32(o32 + used, in, idx);
            });
          } else
#endif
          // Branch-free: write every candidate, advance past the ones within the radius.
          if (packed) {
            const std::uint64_t at = used++;
            for (std::uint32_t j = j0; j < j1; ++j) {
              o8[used] = static_cast<std::uint8_t>(j - j0);
              used += near(j);
            }
            o8[at] = static_cast<std::uint8_t>(used - at - 1);
          } else if (compact) {
            for (std::uint32_t j = j0; j < j1; ++j) {
              o16[used] = static_cast<std::uint16_t>(j + bias - ii);
              used += near(j);
            }
          } else {
            for (std::uint32_t j = j0; j < j1; ++j) {
              o32[used] = j;
              used += near(j);
            }
          }
        }
        const std::uint64_t count = base + used - list.start[i];
        list.counts[i] = static_cast<NeighborList::Count>(count);
        if (count > NeighborList::kMaxCount) over = std::min<std::uint64_t>(over, i);
      }
      seg_used_[t] = used;
      fits = fits && write && cap > 0 && used <= seg_cap_[t];
    }
    // (A scan that does not fit is redone in the form that does, whose counts are checked:
    // a sizing scan's packed count holds a byte per run more than a compact list.)
    if (fits && over < n) NeighborList::check_count(NeighborList::kMaxCount + 1, "neighbour list", over);
    narrow_all = narrow;
    short_all = short_runs;
    if (!narrow) compact = false;
    if (!short_runs) packed = false;
    return fits;
  };
  // The lists' whole allocations are usable: earlier builds left their sizes at their own need.
  // The fluid's array, and the markers' (the same one unless the fluid's is packed).
  const auto marker_storage = [&]() -> std::size_t {
    return compact ? list.offset.size() : list.index.size();
  };
  const auto fluid_storage = [&]() -> std::size_t {
    return packed ? list.packed_entries.size() : marker_storage();
  };
  const auto free_all = [&] {
    ListArray<std::uint8_t>().swap(list.packed_entries);
    ListArray<std::uint16_t>().swap(list.offset);
    ListArray<std::uint32_t>().swap(list.index);
  };
  {
    // Keep the arrays of this build's forms (at their capacity), free the others.
    ListArray<std::uint8_t> p8;
    ListArray<std::uint16_t> p16;
    ListArray<std::uint32_t> p32;
    if (packed) p8.swap(list.packed_entries);
    if (compact) p16.swap(list.offset);
    else p32.swap(list.index);
    free_all();
    list.packed_entries.swap(p8);
    list.offset.swap(p16);
    list.index.swap(p32);
    list.packed_entries.resize(list.packed_entries.capacity());
    list.offset.resize(list.offset.capacity());
    list.index.resize(list.index.capacity());
  }
  const auto lay_out = [&](std::uint64_t markers) {
    // Segments of the measured sizes with an eighth more (and room for a few runs of
    // candidates), the markers' lists after them or in their own array; fresh allocations
    // (nothing is kept).
    ++layouts_;
    std::uint64_t at = 0;
    for (std::size_t t = 0; t < segs; ++t) {
      seg_begin_[t] = at;
      seg_cap_[t] = seg_used_[t] + seg_used_[t] / 8 + 4096;
      at += seg_cap_[t];
    }
    markers_cap_ = markers + markers / 8;
    free_all();
    const std::uint64_t marker_room = (packed ? 0 : at) + markers_cap_ + NeighborList::kPadding;
    NeighborList::check_size(std::max(marker_room, at + NeighborList::kPadding), "neighbour list");
    if (packed) list.packed_entries.resize(at + NeighborList::kPadding);
    if (compact)
      list.offset.resize(marker_room);
    else
      list.index.resize(marker_room);
  };
  const auto fluid_end = [&] { return seg_begin_.back() + seg_cap_.back(); };
  const bool laid_out =
      seg_cap_.back() > 0 &&
      (packed ? fluid_end() + NeighborList::kPadding <= fluid_storage() &&
                    markers_cap_ + NeighborList::kPadding <= marker_storage()
              : fluid_end() + markers_cap_ + NeighborList::kPadding <= marker_storage());
  if (!laid_out || !scan(true)) {
    // The first build, a new thread count, a chunk grown past its segment, or a build whose
    // form does not fit: count (the fluid's entries per chunk, and those that are markers,
    // which the markers' lists will take; a count also finds which forms fit), lay the list
    // out afresh, and scan again. (A count in the packed form counts a byte per run too: a
    // form that is not packed gets that much more room.)
    compact = packed = true;  // tried afresh with each layout: the count finds whether they fit
    scan(false);
    compact = narrow_all;
    packed = short_all;
    lay_out(to_markers);
    if (!scan(true))  // (its counts are checked only by a scan that fits)
      throw std::logic_error("neighbour list: a scan of a fresh layout must fit it");
  }
  wide_ = !compact;
  long_ = !packed;
  list.compact = compact;
  list.packed = packed;

  // Where the markers' lists begin: after the fluid's, or at the start of their own array.
  std::uint64_t total = packed ? 0 : fluid_end();
  if (is_marker) {
    // Marker lists, the transpose of the fluid's marker entries, in ascending fluid order. The
    // fluid is split into one contiguous chunk per thread; each thread counts its chunk's
    // entries per marker, each marker gets its range after the fluid's lists (in particle
    // order) with thread t's part after those of threads before it, and each thread then fills
    // its parts in its chunk's order: the same lists as a serial transpose, on any thread count.
    // The pairs are those of the fluid's lists, so a compact list's markers fit it too.
    std::vector<std::uint32_t*>& tcount = counts_;
    tcount.resize(nt);  // allocates only when the thread count grows
    const bool lent = scratch.size() >= static_cast<std::size_t>(nt) * n;
    if (!lent) fill_.resize(std::max<std::size_t>(fill_.size(), nt));
    for (int t = 0; t < nt; ++t) {
      if (!lent) fill_[t].resize(n);
      tcount[t] = lent ? scratch.data() + static_cast<std::size_t>(t) * n : fill_[t].data();
    }
    unpacked_.resize(std::max<std::size_t>(unpacked_.size(), nt));
    std::size_t longest = 0;
    for (std::size_t i = 0; i < n; ++i) longest = std::max<std::size_t>(longest, list.count(i));
    for (auto& u : unpacked_)
      if (u.size() < longest + kUnpackSlack) u.resize(longest + longest / 8 + kUnpackSlack);
    const int team = nt;  // chunks; a loop over them, so any number of threads does them all
    const NeighborList& l = list;
#pragma omp parallel for schedule(static, 1) num_threads(nt)
    for (int t = 0; t < team; ++t) {
      std::uint32_t* const c = tcount[t];
      std::uint32_t* nb = unpacked_[t].data();
      RunCache cache;
      std::fill(c, c + n, 0u);
      const std::size_t b = n * t / team, e = n * (t + 1) / team;
      for (std::size_t i = b; i < e; ++i) {
        if (is_marker[i]) continue;
        const std::size_t m = neighbours(l, static_cast<std::uint32_t>(i), true, nb, cache);
        for (std::size_t k = 0; k < m; ++k)
          if (is_marker[nb[k]]) ++c[nb[k]];
      }
    }
    // The markers' entries outgrew the room the last layout left them (the fluid spreads over
    // the walls): the list is laid out afresh and the fluid scanned again. Growing it in place
    // would hold the old and the new list at once, which set the run's peak memory.
    std::uint64_t marker_entries = 0;
#pragma omp parallel for schedule(static) num_threads(nt) reduction(+ : marker_entries)
    for (std::int64_t i = 0; i < static_cast<std::int64_t>(n); ++i)
      if (is_marker[i])
        for (int t = 0; t < team; ++t) marker_entries += tcount[t][i];
    if (total + marker_entries + NeighborList::kPadding > marker_storage()) {
      lay_out(marker_entries);
      if (!scan(true) || compact != list.compact || packed != list.packed)
        throw std::logic_error("neighbour list: a rescan of the same positions must fit its layout");
      total = packed ? 0 : fluid_end();
    }
    for (std::size_t i = 0; i < n; ++i) {
      if (!is_marker[i]) continue;
      list.start[i] = total;
      for (int t = 0; t < team; ++t) {
        const std::uint32_t c = tcount[t][i];
        tcount[t][i] = static_cast<std::uint32_t>(total - list.start[i]);  // thread t's offset
        total += c;
      }
      NeighborList::check_count(total - list.start[i], "neighbour list", i);
      list.counts[i] = static_cast<NeighborList::Count>(total - list.start[i]);
    }
#pragma omp parallel for schedule(static, 1) num_threads(nt)
    for (int t = 0; t < team; ++t) {
      std::uint32_t* const at = tcount[t];
      std::uint32_t* nb = unpacked_[t].data();
      RunCache cache;
      const std::size_t b = n * t / team, e = n * (t + 1) / team;
      for (std::size_t i = b; i < e; ++i) {
        if (is_marker[i]) continue;
        const std::size_t m = neighbours(list, static_cast<std::uint32_t>(i), true, nb, cache);
        for (std::size_t k = 0; k < m; ++k) {
          const std::uint32_t j = nb[k];
          if (!is_marker[j]) continue;
          const std::uint64_t slot = list.start[j] + at[j]++;
          if (compact)
            list.offset[slot] = static_cast<std::uint16_t>(i + bias - j);
          else
            list.index[slot] = static_cast<std::uint32_t>(i);
        }
      }
    }
  }
  // Padded so that vectorised loops may read a whole block of lanes past a particle's end.
  if (packed) {
    list.packed_entries.resize(fluid_end() + NeighborList::kPadding);
    std::fill(list.packed_entries.end() - NeighborList::kPadding, list.packed_entries.end(), std::uint8_t(0));
  }
  if (compact) {
    list.offset.resize(total + NeighborList::kPadding);
    std::fill(list.offset.end() - NeighborList::kPadding, list.offset.end(), std::uint16_t(0));
  } else {
    list.index.resize(total + NeighborList::kPadding);
    std::fill(list.index.end() - NeighborList::kPadding, list.index.end(), 0u);
  }
}

}  // namespace sph

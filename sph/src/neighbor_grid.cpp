#include "sph/neighbor_grid.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <omp.h>

namespace sph {

using internal::concat;

bool Domain::contains(const Vec3& x) const {
  for (int k = 0; k < 3; ++k)
    if (!periodic[k] && !(x[k] >= lo[k] && x[k] <= hi[k])) return false;
  return true;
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
  const double total = double(n_[0]) * n_[1] * n_[2];
  if (total > 2e8)
    throw InputError(concat("neighbour grid would have ", total, " cells (domain ",
                            internal::fmt(L), " m, cell ", radius, " m); expected at most 2e8"));
  cell_start_.assign(static_cast<std::size_t>(total) + 1, 0);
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

void NeighborGrid::sort(const std::vector<Vec3>& pos, std::vector<std::uint32_t>& order,
                        int threads) {
  const std::size_t n = pos.size();
  cell_of_particle_.resize(n);
  const std::int64_t ni = static_cast<std::int64_t>(n);
#pragma omp parallel for schedule(static) num_threads(threads)
  for (std::int64_t i = 0; i < ni; ++i) {
    const auto c = cell_of(pos[i]);
    cell_of_particle_[i] = static_cast<std::uint32_t>(flat(c[0], c[1], c[2]));
  }
  // Stable counting sort.
  std::fill(cell_start_.begin(), cell_start_.end(), 0u);
  for (std::size_t i = 0; i < n; ++i) ++cell_start_[cell_of_particle_[i] + 1];
  for (std::size_t c = 1; c < cell_start_.size(); ++c) cell_start_[c] += cell_start_[c - 1];
  order.resize(n);
  cell_fill_.assign(cell_start_.begin(), cell_start_.end() - 1);
  for (std::size_t i = 0; i < n; ++i)
    order[cell_fill_[cell_of_particle_[i]]++] = static_cast<std::uint32_t>(i);
}

void NeighborGrid::build_list(const std::vector<Vec3>& pos,
                              const std::uint8_t* is_marker, NeighborList& list,
                              int threads) {
  // Particles that are not markers scan the cells around them. Markers want only their fluid
  // neighbours, which is the transpose of the fluid's marker neighbours (the distance test is
  // symmetric), so they do not scan at all: walls are often half of all particles.
  const std::size_t n = pos.size();
  const Real r2 = radius_ * radius_;
  const int nt = std::max(1, threads);
  std::vector<std::vector<std::uint32_t>>& part = scratch_;
  part.resize(std::max<std::size_t>(part.size(), nt));
  used_.assign(nt, 0);
  std::vector<std::uint32_t>& count = count_;
  count.assign(n, 0);
  std::vector<std::size_t>& chunk_begin = chunk_begin_;
  chunk_begin.assign(nt + 1, n);

  // Positions staged as three arrays for the distance filter below.
  px_.resize(n);
  py_.resize(n);
  pz_.resize(n);
#pragma omp parallel for schedule(static) num_threads(nt)
  for (std::int64_t i = 0; i < static_cast<std::int64_t>(n); ++i) {
    px_[i] = pos[i].x();
    py_[i] = pos[i].y();
    pz_[i] = pos[i].z();
  }
  const Real* X = px_.data();
  const Real* Y = py_.data();
  const Real* Z = pz_.data();
  const Real Lx = period_[0], Ly = period_[1], Lz = period_[2];
  const Real Hx = half_period_[0], Hy = half_period_[1], Hz = half_period_[2];

#pragma omp parallel num_threads(nt)
  {
    const int t = omp_get_thread_num();
    const int team = omp_get_num_threads();
    // Contiguous chunks: chunk t's lists are appended in particle order.
    const std::size_t b = n * t / team, e = n * (t + 1) / team;
    chunk_begin[t] = b;
    std::vector<std::uint32_t>& out = part[t];
    std::size_t used = 0;
    std::array<int, 3> nb[3];
    std::array<int, 3> cnt{};
    for (std::size_t i = b; i < e; ++i) {
      if (is_marker && is_marker[i]) continue;
      const Real xi = X[i], yi = Y[i], zi = Z[i];
      const auto c = cell_of(pos[i]);
      for (int k = 0; k < 3; ++k) cnt[k] = neighbor_cells(k, c[k], nb[k]);
      // Cells adjacent along x are adjacent in memory: merge them into runs (at most 3 cells,
      // sorted by insertion).
      int xs[3];
      for (int a = 0; a < cnt[0]; ++a) {
        int v = nb[0][a], p = a;
        while (p > 0 && xs[p - 1] > v) {
          xs[p] = xs[p - 1];
          --p;
        }
        xs[p] = v;
      }
      int run_lo[3], run_hi[3], runs = 0;
      for (int a = 0; a < cnt[0]; ++a) {
        if (runs > 0 && xs[a] == run_hi[runs - 1] + 1) {
          run_hi[runs - 1] = xs[a];
        } else {
          run_lo[runs] = run_hi[runs] = xs[a];
          ++runs;
        }
      }
      const std::size_t before = used;
      for (int zc = 0; zc < cnt[2]; ++zc)
        for (int yc = 0; yc < cnt[1]; ++yc)
          for (int r = 0; r < runs; ++r) {
            const std::uint32_t j0 = cell_start_[flat(run_lo[r], nb[1][yc], nb[2][zc])];
            const std::uint32_t j1 = cell_start_[flat(run_hi[r], nb[1][yc], nb[2][zc]) + 1];
            if (used + (j1 - j0) > out.size())
              out.resize(std::max<std::size_t>(2 * out.size(), used + (j1 - j0) + 4096));
            std::uint32_t* o = out.data();
            // Branch-free: write every candidate, advance past the ones within the radius.
            for (std::uint32_t j = j0; j < j1; ++j) {
              Real dx = xi - X[j], dy = yi - Y[j], dz = zi - Z[j];
              dx -= Lx * (Real(dx > Hx) - Real(dx < -Hx));
              dy -= Ly * (Real(dy > Hy) - Real(dy < -Hy));
              dz -= Lz * (Real(dz > Hz) - Real(dz < -Hz));
              o[used] = j;
              used += (dx * dx + dy * dy + dz * dz < r2) & (j != i);
            }
          }
      count[i] = static_cast<std::uint32_t>(used - before);
    }
    used_[t] = used;
    if (t == team - 1) chunk_begin[team] = n;
  }
  // Marker lists: count the fluid that sees each marker (integer sums: order-independent).
  if (is_marker) {
    for (int t = 0; t < nt; ++t) {
      const std::uint32_t* out = part[t].data();
      for (std::size_t k = 0; k < used_[t]; ++k)
        if (is_marker[out[k]]) ++count[out[k]];
    }
  }
  list.start.assign(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i) list.start[i + 1] = list.start[i] + count[i];
  // Padded so that vectorised loops may read a whole block of lanes past a particle's end.
  internal::resize_with_headroom(list.index, list.start[n] + NeighborList::kPadding);
  std::fill(list.index.end() - NeighborList::kPadding, list.index.end(), 0u);
  // Scanned lists into place, in parallel by chunk.
#pragma omp parallel for schedule(static, 1) num_threads(nt)
  for (int t = 0; t < nt; ++t) {
    const std::vector<std::uint32_t>& out = part[t];
    std::size_t at = 0;
    for (std::size_t i = chunk_begin[t]; i < chunk_begin[t + 1] && i < n; ++i) {
      if (is_marker && is_marker[i]) continue;
      std::copy(out.begin() + at, out.begin() + at + count[i], list.index.begin() + list.start[i]);
      at += count[i];
    }
  }
  if (!is_marker) return;
  // Transposed lists of the markers, filled in ascending fluid order (deterministic).
  std::vector<std::uint32_t>& fill = fill_;
  fill.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (is_marker[i]) continue;
    for (std::uint64_t k = list.start[i]; k < list.start[i + 1]; ++k) {
      const std::uint32_t j = list.index[k];
      if (is_marker[j]) list.index[list.start[j] + fill[j]++] = static_cast<std::uint32_t>(i);
    }
  }
}

}  // namespace sph

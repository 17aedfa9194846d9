// Neighbour search against brute force, with and without periodic axes, including periodic
// lengths of only two or three cells.
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <optional>
#include <random>
#include <set>
#include <string>
#if defined(__linux__)
#include <sys/mman.h>
#include <unistd.h>
#endif

#include "scenes.hpp"
#include "sph/fluid_system.hpp"
#include "sph/neighbor_grid.hpp"

using sph::Domain;
using sph::NeighborGrid;
using sph::NeighborList;
using sph::Vec3;

namespace {

// Brute-force neighbours by the explicit nearest image: those within r, and those within
// reach >= r, from one pass over the particles (the sanitizer stage's time). The squared
// distance is a sum over the axes, so the least over the 27 shifts is the sum of each axis's
// least over its shifts -L, 0, L (0 alone on an open axis).
struct Brute {
  std::set<std::uint32_t> within, reach;
};
Brute brute(const std::vector<Vec3>& x, std::size_t i, double r, double reach, const Domain& d) {
  Brute out;
  const Vec3 L = d.length();
  for (std::size_t j = 0; j < x.size(); ++j) {
    if (j == i) continue;
    double best = 0.0;
    for (int k = 0; k < 3; ++k) {
      const double dk = x[i][k] - x[j][k];
      double b = dk * dk;
      if (d.periodic[k]) b = std::min({b, (dk + L[k]) * (dk + L[k]), (dk - L[k]) * (dk - L[k])});
      best += b;
    }
    if (best < r * r) out.within.insert(static_cast<std::uint32_t>(j));
    if (best < reach * reach) out.reach.insert(static_cast<std::uint32_t>(j));
  }
  return out;
}

// The forms of a list's entries (NeighborList).
enum class Form { Any, Plain, Compact, Packed };

// every: the particles checked (each every-th, brute force costing n per particle); form: the
// form the list must take.
void check_against_brute(const Domain& dom, double r, int n, unsigned seed, int every = 1,
                         Form form = Form::Any) {
  std::mt19937_64 rng(seed);
  std::vector<Vec3> x(n);
  for (auto& p : x)
    for (int k = 0; k < 3; ++k)
      p[k] = std::uniform_real_distribution<double>(dom.lo[k], dom.hi[k])(rng);
  NeighborGrid grid(dom, r, r);
  // Ids in a random order, so that the sort's order within a cell (by id) differs from the
  // particles' order.
  std::vector<sph::ParticleId> id(n);
  for (int i = 0; i < n; ++i) id[i] = 7 * i;
  std::shuffle(id.begin(), id.end(), rng);
  const auto sorted_order = grid.sort(x, id, 2);
  const std::vector<std::uint32_t> order(sorted_order.begin(), sorted_order.end());
  std::vector<Vec3> sorted(n);
  for (int i = 0; i < n; ++i) sorted[i] = x[order[i]];
  // The order is a permutation that groups cells, ascending in id within a cell.
  std::vector<std::uint32_t> check = order;
  std::sort(check.begin(), check.end());
  std::vector<std::uint32_t> identity(n);
  std::iota(identity.begin(), identity.end(), 0u);
  REQUIRE(check == identity);
  long out_of_order = 0;  // neighbours in the order within a cell whose ids descend
  for (int i = 1; i < n; ++i) {
    const auto a = grid.cell_of(sorted[i - 1]), b = grid.cell_of(sorted[i]);
    if (a == b && !(id[order[i - 1]] < id[order[i]])) ++out_of_order;
  }
  REQUIRE(out_of_order == 0);
  NeighborList list;
  grid.build_list(sorted, nullptr, list, 2);
  if (form != Form::Any) {
    REQUIRE(list.packed == (form == Form::Packed));
    if (form != Form::Packed) REQUIRE(list.compact == (form == Form::Compact));
  }
  std::size_t total = 0;
  std::vector<std::uint32_t> nb;
  NeighborGrid::RunCache cache;
  for (int i = 0; i < n; i += every) {
    std::multiset<std::uint32_t> got;
    nb.resize(list.count(i) + NeighborGrid::kUnpackSlack);
    const std::size_t m = grid.neighbours(list, static_cast<std::uint32_t>(i), true, nb.data(), cache);
    got.insert(nb.begin(), nb.begin() + static_cast<std::ptrdiff_t>(m));
    // Every particle within r, each once; the build's single-precision filter may add some
    // within its rounding beyond r (a millionth of the domain's size), no farther.
    const Brute b = brute(sorted, i, r, r + 1e-6 * dom.length().maxCoeff(), dom);
    const std::set<std::uint32_t>& want = b.within;
    const std::set<std::uint32_t>& reach = b.reach;
    INFO("particle " << i);
    const std::set<std::uint32_t> once(got.begin(), got.end());
    REQUIRE(once.size() == got.size());
    REQUIRE(std::includes(once.begin(), once.end(), want.begin(), want.end()));
    REQUIRE(std::includes(reach.begin(), reach.end(), once.begin(), once.end()));
    total += want.size();
  }
  CHECK(total > std::size_t(n / every));  // the sets were not trivially empty

  // The filter one candidate at a time (builds without AVX-512) gives the same list, entry for
  // entry, as the 16-wide one: same form, same ranges, same bytes.
  NeighborGrid scalar(dom, r, r);
  const auto order2 = scalar.sort(x, id, 2);
  REQUIRE(std::equal(order2.begin(), order2.end(), order.begin(), order.end()));
  scalar.set_vector_filter(false);
  NeighborList one;
  scalar.build_list(sorted, nullptr, one, 2);
  REQUIRE(one.packed == list.packed);
  REQUIRE(one.compact == list.compact);
  REQUIRE(one.start == list.start);
  REQUIRE(one.counts == list.counts);
  // One assertion for all particles (the first that differs named), not two per particle: the
  // sanitizer stage's time.
  long first_differing = -1, differing = 0;
  std::vector<std::uint32_t> a, b;
  for (int i = 0; i < n; ++i) {
    a.resize(list.count(i) + NeighborGrid::kUnpackSlack);
    b.resize(a.size());
    const std::size_t ma = grid.neighbours(list, static_cast<std::uint32_t>(i), true, a.data(), cache);
    NeighborGrid::RunCache cache2;  // fresh each time: the decoder without a cached cell too
    const std::size_t mb = scalar.neighbours(one, static_cast<std::uint32_t>(i), true, b.data(), cache2);
    if (ma != mb || !std::equal(a.begin(), a.begin() + static_cast<std::ptrdiff_t>(ma), b.begin())) {
      if (first_differing < 0) first_differing = i;
      ++differing;
    }
  }
  INFO(differing << " particles' lists differ, the first particle " << first_differing);
  REQUIRE(differing == 0);
}

}  // namespace

TEST_CASE("neighbour grid matches brute force without periodic axes", "[neighbours]") {
  Domain d;
  d.lo = Vec3(-0.1, 0.0, 0.2);
  d.hi = Vec3(0.5, 0.3, 0.65);
  check_against_brute(d, 0.07, 1500, 1);
}

TEST_CASE("neighbour grid matches brute force with periodic axes", "[neighbours]") {
  Domain d;
  d.lo = Vec3(0.0, 0.0, 0.0);
  d.hi = Vec3(0.4, 0.3, 0.5);
  SECTION("x and y periodic") {
    d.periodic = {true, true, false};
    check_against_brute(d, 0.06, 1500, 2);
  }
  SECTION("all periodic") {
    d.periodic = {true, true, true};
    check_against_brute(d, 0.06, 1500, 3);
  }
  SECTION("periodic length of 2.5 supports (two cells)") {
    d.hi = Vec3(0.4, 0.15, 0.5);
    d.periodic = {false, true, false};
    check_against_brute(d, 0.06, 1200, 4);
  }
  SECTION("periodic length of exactly two supports") {
    d.hi = Vec3(0.12, 0.3, 0.5);
    d.periodic = {true, false, true};
    check_against_brute(d, 0.06, 800, 5);
  }
  SECTION("periodic length of three cells") {
    d.hi = Vec3(0.4, 0.19, 0.5);
    d.periodic = {true, true, true};
    check_against_brute(d, 0.06, 1200, 6);
  }
}

TEST_CASE("neighbour lists packed, in 16-bit offsets, and in plain indices", "[neighbours]") {
  // The sort orders cells along the axis with the most cells last, so that a particle's
  // neighbours lie within a few slabs of cells of it. The list is packed (a byte per entry)
  // while no run of candidate cells holds more than 255 particles, across periodic axes too;
  // else compact (16-bit offsets) when every run of candidates lies within 32767 places, and
  // plain otherwise.
  Domain d;
  d.lo = Vec3::Zero();
  d.hi = Vec3(3.0, 0.15, 0.15);  // 60 x 2 x 2 cells (at least the radius across)
  REQUIRE(NeighborGrid(d, 0.05, 0.05).cells() == std::array<int, 3>{60, 2, 2});
  SECTION("a long box, 83 particles a cell (60 x 2 x 2 cells, 167 a run of two): packed") {
    check_against_brute(d, 0.05, 20000, 7, 499, Form::Packed);
  }
  SECTION("the same, periodic along its length: packed (runs wrap)") {
    d.periodic = {true, false, false};
    check_against_brute(d, 0.05, 20000, 8, 499, Form::Packed);
  }
  SECTION("250 particles a cell: compact, its slabs of cells across the length small") {
    check_against_brute(d, 0.05, 60000, 9, 499, Form::Compact);
  }
  SECTION("the same, periodic along its length: plain (pairs across the wrap)") {
    d.periodic = {true, false, false};
    check_against_brute(d, 0.05, 60000, 10, 499, Form::Plain);
  }
}

TEST_CASE("a periodic length shorter than two supports is refused", "[neighbours]") {
  Domain d;
  d.lo = Vec3::Zero();
  d.hi = Vec3(1.0, 0.11, 1.0);
  d.periodic = {false, true, false};
  REQUIRE_THROWS_WITH(NeighborGrid(d, 0.06, 0.06),
                      Catch::Contains("periodic length along y") && Catch::Contains("0.11"));
  d.periodic = {false, false, false};
  REQUIRE_NOTHROW(NeighborGrid(d, 0.06, 0.06));
}

TEST_CASE("minimum image separation", "[neighbours]") {
  Domain d;
  d.lo = Vec3::Zero();
  d.hi = Vec3(1.0, 1.0, 1.0);
  d.periodic = {true, false, false};
  NeighborGrid g(d, 0.1, 0.1);
  const Vec3 s = g.separation(Vec3(0.95, 0.5, 0.5), Vec3(0.02, 0.4, 0.1));
  CHECK(s.x() == Approx(-0.07).epsilon(1e-12));
  CHECK(s.y() == Approx(0.1).epsilon(1e-12));
  CHECK(s.z() == Approx(0.4).epsilon(1e-12));
  CHECK(g.wrap(Vec3(1.25, 0.5, 0.5)).x() == Approx(0.25).epsilon(1e-12));
  CHECK(g.wrap(Vec3(-0.25, 0.5, 0.5)).x() == Approx(0.75).epsilon(1e-12));
}

TEST_CASE("a neighbour list beyond its 32-bit ranges is refused, naming it", "[neighbours][input]") {
  CHECK_NOTHROW(NeighborList::check_size(std::numeric_limits<std::uint32_t>::max(), "neighbour list"));
  REQUIRE_THROWS_WITH(NeighborList::check_size(std::uint64_t(1) << 32, "neighbour list"),
                      Catch::Matchers::StartsWith("the neighbour list would hold 4294967296 entries, more than the 4294967295") &&
                          Catch::Matchers::Contains("fewer particles per process"));
}

TEST_CASE("a list longer than its 16-bit count is refused, naming the particle", "[neighbours][input]") {
  CHECK_NOTHROW(NeighborList::check_count(NeighborList::kMaxCount, "neighbour list", 3));
  REQUIRE_THROWS_WITH(NeighborList::check_count(65536, "neighbour list", 3),
                      Catch::Matchers::StartsWith("the neighbour list of particle 3 would hold at least 65536 entries, "
                                                  "more than the 65535"));
  // A fluid particle inside a cloud of markers within its radius (markers do not scan: the
  // fluid's list holds them all, and each marker's list the one fluid particle): with 65,536
  // markers the build refuses it rather than wrap its count; with 65,535 the count is exact.
  const double r = 0.1;
  const Domain d{Vec3(-1, -1, -1), Vec3(1, 1, 1), {false, false, false}};
  const auto build = [&](int markers, NeighborList& list) {
    std::vector<Vec3> x(markers + 1, Vec3::Zero());
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(-0.05, 0.05);  // all within 0.0866 < r of each other
    for (int k = 1; k <= markers; ++k) x[k] = Vec3(u(rng), u(rng), u(rng));
    std::vector<std::uint32_t> id(x.size());
    std::iota(id.begin(), id.end(), 0u);
    NeighborGrid grid(d, r, r);
    const auto order = grid.sort(x, id, 1);
    std::vector<Vec3> sorted(x.size());
    std::vector<std::uint8_t> marker(x.size());
    std::size_t fluid = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      sorted[i] = x[order[i]];
      marker[i] = order[i] != 0;
      if (order[i] == 0) fluid = i;
    }
    grid.build_list(sorted, marker.data(), list, 1);
    return fluid;
  };
  NeighborList list;
  REQUIRE_THROWS_WITH(build(65536, list), Catch::Matchers::Contains("would hold at least 65536 entries"));
  const std::size_t fluid = build(65535, list);
  CHECK(list.count(fluid) == NeighborList::kMaxCount);
}

// The default skin (sph::lattice_skin) keeps the list radius just inside the first shell of the
// particles' cubic lattice past the support: at h = 1.73 dx the 24 lattice points at sqrt(13) dx
// (1.042 supports) are left out, which a skin of 0.07 holds though no step uses them while the
// lattice lasts. A fluid particle inside a block on the lattice holds exactly the lattice points
// within the list radius.
TEST_CASE("the default skin leaves out the lattice shell past the support", "[neighbours]") {
  CHECK(sph::lattice_skin(1.3) == 0.07);  // sqrt(8) dx is 1.088 supports out
  CHECK(sph::lattice_skin(1.2) == 0.07);  // sqrt(6) dx is 1.021 supports out, within 0.03
  const auto interior_count = [](double h_over_dx, std::optional<double> skin) {
    auto block = test_scenes::still_block([&](sph::SolverSettings& s) {
      s.h_over_dx = h_over_dx;
      s.neighbor_skin = skin;
    });
    sph::FluidSystem& sys = *block;
    sys.initialize();
    const auto& ps = sys.particles();
    std::size_t centre = 0;
    for (std::size_t i = 0; i < ps.size(); ++i)
      if ((ps.pos[i] - Vec3(0.065, 0.065, 0.065)).norm() < 1e-9) centre = i;
    REQUIRE((ps.pos[centre] - Vec3(0.065, 0.065, 0.065)).norm() < 1e-9);
    std::vector<std::uint32_t> nb;
    sys.neighbors_of(centre, nb);
    const double radius = sys.kernel().support() * (1.0 + sys.neighbor_skin()) / 0.01;  // in dx
    return std::pair{nb.size(), radius};
  };
  // Lattice points (i, j, k) != 0 with i^2 + j^2 + k^2 <= n.
  const auto lattice_points = [](int n) {
    std::size_t c = 0;
    for (int i = -6; i <= 6; ++i)
      for (int j = -6; j <= 6; ++j)
        for (int k = -6; k <= 6; ++k) c += i * i + j * j + k * k <= n && (i || j || k);
    return c;
  };
  const auto [held, radius] = interior_count(1.73, std::nullopt);
  CHECK(radius > 3.46 * 1.03);
  CHECK(radius < std::sqrt(13.0));
  CHECK(held == lattice_points(12));
  const auto [held_07, radius_07] = interior_count(1.73, 0.07);
  CHECK(radius_07 > std::sqrt(13.0));
  CHECK(held_07 == lattice_points(13));
  CHECK(held_07 - held == 24);
}

TEST_CASE("a list's storage is zero when it grows from empty, and its unwritten room takes no memory",
          "[neighbours][memory]") {
  // 8 MiB of entries, of which the first quarter is written, as a list laid out with room to
  // grow writes the front of each segment.
  const std::size_t n = 8 * sph::internal::kMappedBytes / sizeof(std::uint32_t);
  sph::ListArray<std::uint32_t> v(n);
  std::fill(v.begin(), v.begin() + n / 4, 7u);
#if defined(__linux__)
  // The array's resident pages (mincore): about a quarter, those written. (Not with transparent
  // huge pages always on, where a write takes a whole 2 MB page, nor from AddressSanitizer's
  // allocator, in the sanitizer stage.)
  std::string thp;
  if (std::FILE* f = std::fopen("/sys/kernel/mm/transparent_hugepage/enabled", "r")) {
    char buf[128] = {};
    thp = std::fgets(buf, sizeof buf, f) ? buf : "";
    std::fclose(f);
  }
  const long page = sysconf(_SC_PAGESIZE);
  const auto lo = reinterpret_cast<std::uintptr_t>(v.data()) / page * page;
  const auto hi = reinterpret_cast<std::uintptr_t>(v.data() + n);
  std::vector<unsigned char> in((hi - lo + page - 1) / page);
  REQUIRE(mincore(reinterpret_cast<void*>(lo), hi - lo, in.data()) == 0);
  const long pages = static_cast<long>(in.size());
  const long resident = std::count_if(in.begin(), in.end(), [](unsigned char c) { return c & 1; });
  INFO(resident << " of " << pages << " pages resident; transparent huge pages " << thp);
  if (sph::internal::zeroed_pages_mapped() && thp.find("[always]") == std::string::npos) {
    CHECK(resident <= pages / 4 + 2);
    CHECK(resident >= pages / 4 - 1);
  }
#endif
  // The zeros are checked last: reading the room maps the kernel's shared zero page, which
  // mincore counts as resident (the process's resident set does not).
  CHECK(std::all_of(v.begin() + n / 4, v.end(), [](std::uint32_t e) { return e == 0; }));
}

TEST_CASE("the rebuild test's bound: a list not rebuilt still holds every pair within the support",
          "[neighbours]") {
  // Particles moved after the build by a translation larger than the skin plus a small random
  // part. The displacements' box bounds how far any two moved apart (the translation moves no
  // pair apart), where twice the largest displacement, the bound before 2026-12-24, would ask
  // for a rebuild; every pair now within the support must still be in the list.
  const double support = 0.05, skin = 0.07, radius = support * (1.0 + skin);
  const auto run = [&](Domain dom, Vec3 shift, unsigned seed) {
    std::mt19937_64 rng(seed);
    const int n = 1500;
    std::vector<Vec3> x(n);
    for (auto& p : x)
      for (int k = 0; k < 3; ++k) p[k] = std::uniform_real_distribution<double>(dom.lo[k], dom.hi[k])(rng);
    NeighborGrid grid(dom, support, radius);
    std::vector<sph::ParticleId> id(n);
    std::iota(id.begin(), id.end(), 0);
    const auto order = grid.sort(x, id, 2);
    std::vector<Vec3> sorted(n);
    for (int i = 0; i < n; ++i) sorted[i] = x[order[i]];
    CHECK(grid.displacements(sorted, 2).unknown);  // sorted, not yet staged by a build
    NeighborList list;
    grid.build_list(sorted, nullptr, list, 2);
    {
      const NeighborGrid::Displacements at_build = grid.displacements(sorted, 2);
      REQUIRE_FALSE(at_build.unknown);
      CHECK(at_build.apart() < 1e-5 * support);  // the staged positions' rounding alone (2e-7 m)
    }
    // Each particle moves by shift plus up to a fifth of the skin's length at random: no two
    // apart by more than 0.4 of it.
    const double jitter = 0.2 * skin * support;
    std::vector<Vec3> moved = sorted, d(n);
    for (int i = 0; i < n; ++i) {
      Vec3 r;
      do {
        for (int k = 0; k < 3; ++k) r[k] = std::uniform_real_distribution<double>(-1.0, 1.0)(rng);
      } while (r.squaredNorm() > 1.0);
      d[i] = shift + jitter * r;
      moved[i] = grid.wrap(sorted[i] + d[i]);
    }
    const NeighborGrid::Displacements got = grid.displacements(moved, 2);
    REQUIRE_FALSE(got.unknown);
    double apart = 0.0;  // the largest |d_i - d_j|, by brute force
    for (int i = 0; i < n; ++i)
      for (int j = i + 1; j < n; ++j) apart = std::max(apart, (d[i] - d[j]).norm());
    INFO("largest displacement " << got.largest << " m, bound " << got.apart() << " m, pairs apart by "
                                 << apart << " m, skin " << skin * support << " m");
    CHECK(got.largest > 0.5 * skin * support);  // the old test would have rebuilt
    CHECK(got.apart() >= apart);                // a bound
    CHECK(got.apart() < 1.2 * 2.0 * std::sqrt(3.0) * jitter);  // the box's diagonal, not 2 |shift|
    REQUIRE(got.apart() <= skin * support);
    long missing = 0, first = -1;
    std::vector<std::uint32_t> nb;
    NeighborGrid::RunCache cache;
    for (int i = 0; i < n; ++i) {
      nb.resize(list.count(i) + NeighborGrid::kUnpackSlack);
      const std::size_t m = grid.neighbours(list, static_cast<std::uint32_t>(i), true, nb.data(), cache);
      const std::set<std::uint32_t> listed(nb.begin(), nb.begin() + static_cast<std::ptrdiff_t>(m));
      for (std::uint32_t j : brute(moved, i, support, support, dom).within)
        if (!listed.count(j)) {
          ++missing;
          if (first < 0) first = i;
        }
    }
    INFO(missing << " pairs within the support not listed, the first at particle " << first);
    CHECK(missing == 0);
    // One NaN position makes the answer unknown: the step rebuilds and its state check names it.
    moved[7].x() = std::numeric_limits<double>::quiet_NaN();
    CHECK(grid.displacements(moved, 2).unknown);
    CHECK(std::isinf(grid.displacements(moved, 2).apart()));
  };
  Domain dom;
  dom.lo = Vec3(0.0, 0.0, 0.0);
  dom.hi = Vec3(0.3, 0.25, 0.35);
  SECTION("open box") { run(dom, Vec3(0.004, -0.002, 0.003), 11); }
  SECTION("periodic axes, the shift carrying particles across them") {
    dom.periodic = {true, false, true};
    run(dom, Vec3(0.0045, 0.0, -0.004), 12);
  }
}

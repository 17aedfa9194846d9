// No heap allocation in a step once the lists are built (issue #9).
//
// This executable (alloc_tests, on its own so that no other test runs under the hook) replaces
// the global operator new and delete with counting versions. Counting is switched on only
// around the stepping loops, so Catch2 and the building of the scenes are not counted; it
// counts every thread (the OpenMP workers too). Bullet does not allocate through operator new
// but through btAlignedAlloc (malloc underneath), so its allocations are counted apart through
// Bullet's own hook, btAlignedAllocSetCustom. The OpenMP runtime (libgomp) allocates with
// malloc, outside both counts: it is not our code.
#include <catch2/catch.hpp>

#include <LinearMath/btAlignedAllocator.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <string>

#include "fsi/scene.hpp"
#include "fsi/world.hpp"
#include "scenes.hpp"
#include "sph/neighbor_grid.hpp"

namespace {

std::atomic<bool> counting{false};
std::atomic<long> news{0}, new_bytes{0}, bullet_allocs{0}, bullet_bytes{0};

void* counted(std::size_t n) {
  if (counting.load(std::memory_order_relaxed)) {
    news.fetch_add(1, std::memory_order_relaxed);
    new_bytes.fetch_add(static_cast<long>(n), std::memory_order_relaxed);
  }
  return std::malloc(n ? n : 1);
}

void* counted_aligned(std::size_t n, std::align_val_t a) {
  const std::size_t al = std::max(static_cast<std::size_t>(a), sizeof(void*));
  if (counting.load(std::memory_order_relaxed)) {
    news.fetch_add(1, std::memory_order_relaxed);
    new_bytes.fetch_add(static_cast<long>(n), std::memory_order_relaxed);
  }
  void* p = nullptr;
  return posix_memalign(&p, al, n ? n : 1) == 0 ? p : nullptr;
}

void* bullet_alloc(std::size_t n) {
  if (counting.load(std::memory_order_relaxed)) {
    bullet_allocs.fetch_add(1, std::memory_order_relaxed);
    bullet_bytes.fetch_add(static_cast<long>(n), std::memory_order_relaxed);
  }
  return std::malloc(n);
}
void bullet_free(void* p) { std::free(p); }

struct Counts {
  long news = 0, new_bytes = 0, bullet = 0, bullet_bytes = 0;
};

// Runs f with counting on; what it allocated.
template <class F>
Counts count_in(F&& f) {
  // Bullet's memory before the hook was set came from malloc too: freeing it here is safe.
  btAlignedAllocSetCustom(bullet_alloc, bullet_free);
  news = new_bytes = bullet_allocs = bullet_bytes = 0;
  // The neighbour lists' entries come from their own allocator (mmap or calloc, not operator
  // new: sph::ZeroedAllocator), which counts its allocations: they are added to news.
  const std::int64_t zeroed = sph::internal::zeroed_allocations();
  counting = true;
  f();
  counting = false;
  const long lists = static_cast<long>(sph::internal::zeroed_allocations() - zeroed);
  return Counts{news.load() + lists, new_bytes.load(), bullet_allocs.load(), bullet_bytes.load()};
}

void print(const std::string& what, const Counts& c, int steps) {
  std::printf("%s: %ld operator-new allocations (%ld bytes), Bullet %ld (%ld bytes) in %d steps\n",
              what.c_str(), c.news, c.new_bytes, c.bullet, c.bullet_bytes, steps);
}

// A function the optimiser cannot see through, so the allocation in the hook's own check is
// not elided (new/delete pairs may be).
[[gnu::noinline]] void allocate_once() {
  static int* volatile keep = nullptr;
  keep = new int(1);
  delete keep;
}

constexpr int kWarmup = 12, kSteps = 100;

// A collapsing column (tests/scenes.hpp: 3,000 fluid particles, 12,000 wall markers): the flow
// moves and its lists are rebuilt every 4 steps at the latest, with XSPH, Shepard filtering
// (every 10 steps: the warm-up has one) and density diffusion on.
void dam_break(int threads, sph::BceApproach approach) {
  auto sys = test_scenes::small_dam_break(threads, approach, sph::DensityDiffusion::Fourtakas,
                                          [](sph::SolverSettings& s) { s.max_list_age = 4; });
  for (int s = 0; s < kWarmup; ++s) sys->step();
  const auto builds = sys->list_builds();
  const Counts c = count_in([&] {
    for (int s = 0; s < kSteps; ++s) sys->step();
  });
  print(std::string("dam break, ") + sph::to_string(approach) + ", " + std::to_string(threads) +
            " threads",
        c, kSteps);
  CHECK(sys->list_builds() - builds >= kSteps / 4);
  CHECK(c.news == 0);
}

// demos/scenes/floating_box.json in a tank half as wide and about half as deep, 2,900 fluid
// particles (at the scene's spacing: its periodic width of 6 spacings allows no coarser one),
// its lists rebuilt every 4 steps at the latest and Shepard filtering every 10.
void floating_box(const char* what, int threads, std::initializer_list<const char*> body) {
  fsi::Json j = fsi::parse_json(fsi::read_text_file(std::string(SPHFSI_SCENES_DIR) + "/floating_box.json"));
  for (const char* o : {"solver.max_list_age=4", "solver.shepard_every=10",
                        "fluid_blocks[0].hi=[0.15,0.03,0.08]", "walls[0].hi=[0.15,0.03,0.12]"})
    fsi::apply_override(j, o);
  fsi::apply_override(j, "threads=" + std::to_string(threads));
  for (const char* o : body) fsi::apply_override(j, o);
  fsi::World sim = fsi::build_world(fsi::parse_scene(j, SPHFSI_SCENES_DIR));
  for (int s = 0; s < kWarmup; ++s) sim.step();
  const auto builds = sim.fluid_system().list_builds();
  const Counts c = count_in([&] {
    for (int s = 0; s < kSteps; ++s) sim.step();
  });
  print(std::string(what) + ", " + std::to_string(threads) + " threads", c, kSteps);
  CHECK(sim.fluid_system().list_builds() - builds >= kSteps / 4);
  CHECK(c.news == 0);
  // Bullet's own allocator: nothing either. (Bullet's constraint solver grows its pools when
  // the number of contact points rises past what it has seen, 8 allocations of 4 kB in all
  // when the box first lands on the floor: hence the box that starts on the floor.)
  CHECK(c.bullet == 0);
}

}  // namespace

void* operator new(std::size_t n) {
  if (void* p = counted(n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) {
  if (void* p = counted(n)) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t n, const std::nothrow_t&) noexcept { return counted(n); }
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept { return counted(n); }
void* operator new(std::size_t n, std::align_val_t a) {
  if (void* p = counted_aligned(n, a)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n, std::align_val_t a) {
  if (void* p = counted_aligned(n, a)) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  return counted_aligned(n, a);
}
void* operator new[](std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  return counted_aligned(n, a);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }

TEST_CASE("the counting hook sees an allocation", "[alloc]") {
  CHECK(count_in([] { allocate_once(); }).news == 1);
  CHECK(count_in([] {}).news == 0);
  // A list's entries, small (calloc) and large (mapped pages), are counted too.
  CHECK(count_in([] { sph::ListArray<std::uint32_t> v(10); }).news == 1);
  CHECK(count_in([] { sph::ListArray<std::uint32_t> v(sph::internal::kMappedBytes); }).news == 1);
}

TEST_CASE("a fluid tank with walls allocates nothing in 100 steps with list rebuilds", "[alloc]") {
  dam_break(2, sph::BceApproach::Adami);
}

TEST_CASE("fluid leaving the domain is removed without allocating", "[alloc][outflow]") {
  // Particles thrown out of the domain at different steps: each removal reorders the fluid and
  // rebuilds the lists, all within the buffers' capacity (the set only shrinks).
  auto sys = test_scenes::thrown_droplets(2, 3);
  for (int s = 0; s < 10; ++s) sys->step();
  REQUIRE(sys->removed_total() == 0);
  const Counts c = count_in([&] {
    for (int s = 0; s < 140; ++s) sys->step();
  });
  print("thrown droplets", c, 140);
  CHECK(sys->removed_total() >= 3);
  CHECK(c.news == 0);
}

TEST_CASE("a coupled floating body allocates nothing in 100 steps", "[alloc][fsi]") {
  floating_box("floating box", 2, {"bodies[0].position=[0.075,0.015,0.085]"});
}

TEST_CASE("a coupled body resting on the floor allocates nothing in 100 steps", "[alloc][fsi]") {
  // Three times as dense as water, on the tank's floor from the start: marker contacts with
  // the wall markers, and a Bullet contact. The tank's walls are of Approach 1 here, so that
  // its pressure search runs too.
  floating_box("box on the floor, Approach 1 walls", 1,
               {"bodies[0].density=3000", "bodies[0].position=[0.075,0.015,0.025]", "walls[0].approach=1"});
}

// Basic types and the error helpers shared by the SPH module.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <span>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

// The libraries are built with Eigen's alignment capped at 16 bytes (why: CMakeLists.txt) and
// the sphfsi:: targets and sphfsi.pc pass the cap on: code compiled with another cap lays out
// the public structs that hold a Quaterniond or an Isometry3d differently and corrupts memory.
#if EIGEN_MAX_STATIC_ALIGN_BYTES != 16 || EIGEN_MAX_ALIGN_BYTES != 16
#error "sphfsi: compile with -DEIGEN_MAX_ALIGN_BYTES=16 -DEIGEN_MAX_STATIC_ALIGN_BYTES=16, as the libraries are (link sphfsi::fsi or use pkg-config --cflags sphfsi); the defines must come before any Eigen header"
#endif

namespace sph {

using Real = double;
using Vec3 = Eigen::Vector3d;
// A particle's stable id. 32 bits, as DualSPHysics's: a scene of four billion particles would
// need a terabyte; ParticleSet::add refuses the id after the last.
using ParticleId = std::uint32_t;
// A marker's boundary group (a wall or a body; -1 for fluid), 16 bits a particle: a scene has
// up to 32,767 groups (FluidSystem::add_group refuses the next).
using GroupIndex = std::int16_t;

// Thrown for bad user input: the message names the thing, the value and what was expected.
class InputError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// Thrown when a running simulation's state goes bad (NaN, runaway particle, collapsing step).
class StateError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

namespace internal {
template <class... Args>
std::string concat(const Args&... args) {
  std::ostringstream os;
  os.precision(9);
  (os << ... << args);
  return os.str();
}
inline std::string fmt(const Vec3& v) {
  return concat("(", v.x(), ", ", v.y(), ", ", v.z(), ")");
}
// Sizes v to n; when that takes more than its capacity, reserves an eighth more. The pair lists
// are rebuilt every few steps with a length that varies with the flow: with the headroom they
// stop reallocating once they have seen their working size.
template <class V>
void resize_with_headroom(V& v, std::size_t n) {
  if (n > v.capacity()) v.reserve(n + n / 8);
  v.resize(n);
}
// The storage of an array whose values are dead for a while (an array the next pass writes
// before it reads), lent as scratch of trivially copyable T: as many whole T as its bytes hold.
// Its values are lost; the caller says in a comment why none is read before it is written again.
template <class T, class U>
std::span<T> lend_storage(std::vector<U>& v) {
  static_assert(std::is_trivially_copyable_v<T>);  // U may be a fixed-size Eigen vector
  static_assert(alignof(U) >= alignof(T));
  return {reinterpret_cast<T*>(v.data()), v.size() * sizeof(U) / sizeof(T)};
}
}  // namespace internal

// require_positive("fluid.density", rho) throws "fluid.density must be > 0, got -3".
inline void require_positive(const char* name, Real value) {
  if (!(value > 0.0))
    throw InputError(internal::concat(name, " must be > 0, got ", value));
}
inline void require_non_negative(const char* name, Real value) {
  if (!(value >= 0.0))
    throw InputError(internal::concat(name, " must be >= 0, got ", value));
}

}  // namespace sph

// Error-message text for rigid/ (private). rigid/ does not depend on sph/, whose
// sph::internal::concat does the same for the fluid.
#pragma once

#include <sstream>
#include <string>

namespace rigid::internal {

// The arguments streamed one after another, numbers with 9 significant digits.
template <class... Args>
std::string concat(const Args&... args) {
  std::ostringstream os;
  os.precision(9);
  (os << ... << args);
  return os.str();
}

}  // namespace rigid::internal

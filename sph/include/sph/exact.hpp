// Exact solutions used for validation (validation-data.md; Morris, Fox & Zhu 1997).
#pragma once

#include <cmath>
#include <numbers>

#include "sph/common.hpp"

namespace sph::exact {

// Transient Poiseuille flow between plates z = 0 and z = L driven by a body force F, from rest.
inline Real poiseuille(Real z, Real t, Real L, Real F, Real nu) {
  const Real pi = std::numbers::pi;
  Real u = F / (2.0 * nu) * z * (L - z);
  for (int n = 0; n < 10000; ++n) {
    const Real k = 2.0 * n + 1.0;
    const Real decay = std::exp(-k * k * pi * pi * nu * t / (L * L));
    const Real term = 4.0 * F * L * L / (nu * pi * pi * pi * k * k * k) * std::sin(k * pi * z / L) * decay;
    u -= term;
    if (decay < 1e-17 && n > 2) break;
  }
  return u;
}
inline Real poiseuille_umax(Real L, Real F, Real nu) { return F * L * L / (8.0 * nu); }

// Transient Couette flow: plate z = 0 fixed, plate z = L moving at V0 from t = 0.
inline Real couette(Real z, Real t, Real L, Real V0, Real nu) {
  const Real pi = std::numbers::pi;
  Real u = V0 * z / L;
  for (int n = 1; n < 100000; ++n) {
    const Real decay = std::exp(-nu * n * n * pi * pi * t / (L * L));
    u += 2.0 * V0 / (n * pi) * ((n % 2) ? -1.0 : 1.0) * std::sin(n * pi * z / L) * decay;
    if (decay < 1e-17) break;
  }
  return u;
}

// Hydrostatic pressure below a free surface at depth H - z.
inline Real hydrostatic_pressure(Real z, Real H, Real rho0, Real g) { return rho0 * g * (H - z); }

}  // namespace sph::exact

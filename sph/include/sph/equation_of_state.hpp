// Tait equation of state, TR-2015-09 Eq. (6), and its inverse.
#pragma once

#include <algorithm>
#include <cmath>

#include "sph/common.hpp"

namespace sph {

class TaitEos {
 public:
  TaitEos() = default;
  TaitEos(Real rho0, Real c0, Real gamma)
      : rho0_(rho0), c0_(c0), gamma_(gamma), b_(c0 * c0 * rho0 / gamma), inv_gamma_(1.0 / gamma) {}

  Real rho0() const { return rho0_; }
  Real c0() const { return c0_; }
  Real gamma() const { return gamma_; }

  // p = c^2 rho0 / gamma ((rho/rho0)^gamma - 1)
  Real pressure(Real rho) const {
    const Real r = rho / rho0_;
    return b_ * (gamma_ == 7.0 ? pow7(r) - 1.0 : std::pow(r, gamma_) - 1.0);
  }
  // rho / c(rho)^2 = (rho0 / c0^2) (rho0 / rho)^(gamma - 2), s^2/m^2: dp/drho = c^2, so this is
  // the density's rise per unit of pressure times rho (the Fourtakas term's hydrostatic slope).
  Real hydrostatic_slope(Real rho) const {
    const Real x = rho0_ / rho;
    return rho0_ / (c0_ * c0_) * (gamma_ == 7.0 ? pow5(x) : std::pow(x, gamma_ - 2.0));
  }
  // rho = rho0 (1 + p / B)^(1/gamma); tension beyond -B (the EOS's floor) is clamped.
  Real density(Real p) const {
    const Real base = std::max(1.0 + p / b_, 1e-6);
    return rho0_ * std::pow(base, inv_gamma_);
  }

 private:
  static Real pow5(Real r) {
    const Real r2 = r * r;
    return r2 * r2 * r;
  }
  static Real pow7(Real r) {
    const Real r2 = r * r;
    return r2 * r2 * r2 * r;
  }
  Real rho0_ = 1000.0, c0_ = 1.0, gamma_ = 7.0, b_ = 1.0, inv_gamma_ = 1.0 / 7.0;
};

}  // namespace sph

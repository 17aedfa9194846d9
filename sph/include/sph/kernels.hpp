// Smoothing kernels with compact support 2h (3D).
#pragma once

#include <cmath>
#include <numbers>

#include "sph/common.hpp"

namespace sph {

enum class KernelType { CubicSpline, WendlandC2 };

const char* to_string(KernelType k);
KernelType kernel_from_string(const std::string& name);  // "cubic_spline" | "wendland_c2"

// A kernel of characteristic length h. W(r) and the gradient factor F(r) = (dW/dr)/r, so that
// grad_a W_ab = F(|x_ab|) x_ab. Both vanish for r >= 2h.
class Kernel {
 public:
  Kernel(KernelType type, Real h);

  KernelType type() const { return type_; }
  Real h() const { return h_; }
  Real support() const { return 2.0 * h_; }

  Real W(Real r) const {
    const Real q = r * inv_h_;
    if (q >= 2.0) return 0.0;
    if (type_ == KernelType::CubicSpline) {
      // TR-2015-09 Eq. (1).
      const Real a = 2.0 - q;
      const Real b = 1.0 - q;
      return norm_ * (q < 1.0 ? a * a * a - 4.0 * b * b * b : a * a * a);
    }
    // Wendland C2 (Wendland 1995; Dehnen & Aly 2012), support 2h.
    const Real a = 1.0 - 0.5 * q;
    const Real a2 = a * a;
    return norm_ * a2 * a2 * (2.0 * q + 1.0);
  }

  // (dW/dr) / r; finite at r = 0.
  Real F(Real r) const {
    const Real q = r * inv_h_;
    if (q >= 2.0) return 0.0;
    if (type_ == KernelType::CubicSpline) {
      const Real a = 2.0 - q;
      if (q < 1.0) {
        // d/dq [(2-q)^3 - 4(1-q)^3] = -3(2-q)^2 + 12(1-q)^2 = 9q^2 - 12q  ->  divided by q: 9q - 12
        return norm_ * inv_h_ * inv_h_ * (9.0 * q - 12.0);
      }
      return -3.0 * norm_ * a * a * inv_h_ / r;
    }
    // d/dq [(1-q/2)^4 (2q+1)] = -5 q (1-q/2)^3  ->  divided by q: -5 (1-q/2)^3
    const Real a = 1.0 - 0.5 * q;
    return -5.0 * norm_ * a * a * a * inv_h_ * inv_h_;
  }

 private:
  KernelType type_;
  Real h_, inv_h_, norm_;
};

}  // namespace sph

// Smoothing kernels with compact support 2h (3D).
#pragma once

#include <algorithm>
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
  Real norm_inv_h2() const { return norm_inv_h2_; }  // normalisation / h^2
  Real norm() const { return norm_; }                // normalisation, 1/m^3

  Real W(Real r) const {
    const Real q = r * inv_h_;
    return type_ == KernelType::CubicSpline ? W_at<KernelType::CubicSpline>(q, norm_)
                                            : W_at<KernelType::WendlandC2>(q, norm_);
  }

  // W at q = r/h for the kernel KT (cubic spline: TR-2015-09 Eq. (1); Wendland C2: Wendland
  // 1995, Dehnen & Aly 2012, support 2h), written for vectorised loops (selects, no jumps); W(r)
  // calls it.
  template <KernelType KT>
  static Real W_at(Real q, Real norm) {
    if constexpr (KT == KernelType::CubicSpline) {
      const Real a = 2.0 - q;
      const Real b = 1.0 - q;
      const Real w = norm * (q < 1.0 ? a * a * a - 4.0 * b * b * b : a * a * a);
      return q >= 2.0 ? 0.0 : w;
    } else {
      const Real a = 1.0 - 0.5 * q;
      const Real a2 = a * a;
      const Real w = norm * a2 * a2 * (2.0 * q + 1.0);
      return q >= 2.0 ? 0.0 : w;
    }
  }

  // (dW/dr) / r; finite at r = 0. Branch-free (selects, no jumps) for the pair loops.
  Real F(Real r) const {
    const Real q = r * inv_h_;
    if (type_ == KernelType::CubicSpline) {
      // q < 1: d/dq [(2-q)^3 - 4(1-q)^3] / q = 9q - 12;  1 <= q < 2: -3 (2-q)^2 / q.
      const Real a = std::max(2.0 - q, 0.0);
      const Real inner = 9.0 * q - 12.0;
      const Real outer = -3.0 * a * a / std::max(q, 1.0);
      return norm_inv_h2_ * (q < 1.0 ? inner : outer);
    }
    // d/dq [(1-q/2)^4 (2q+1)] / q = -5 (1-q/2)^3
    const Real a = std::max(1.0 - 0.5 * q, 0.0);
    return -5.0 * norm_inv_h2_ * a * a * a;
  }

 private:
  KernelType type_;
  Real h_, inv_h_, norm_, norm_inv_h2_;
};

}  // namespace sph

#include "sph/kernels.hpp"

namespace sph {

Kernel::Kernel(KernelType type, Real h) : type_(type), h_(h) {
  require_positive("kernel.h", h);
  inv_h_ = 1.0 / h;
  const Real h3 = h * h * h;
  norm_ = type == KernelType::CubicSpline ? 1.0 / (4.0 * std::numbers::pi * h3)
                                          : 21.0 / (16.0 * std::numbers::pi * h3);
  norm_inv_h2_ = norm_ * inv_h_ * inv_h_;
}

const char* to_string(KernelType k) {
  return k == KernelType::CubicSpline ? "cubic_spline" : "wendland_c2";
}

KernelType kernel_from_string(const std::string& name) {
  if (name == "cubic_spline") return KernelType::CubicSpline;
  if (name == "wendland_c2") return KernelType::WendlandC2;
  throw InputError("kernel must be \"cubic_spline\" or \"wendland_c2\", got \"" + name + "\"");
}

}  // namespace sph

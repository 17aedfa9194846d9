// Kernel properties: partition of unity and gradient consistency on a lattice, the gradient
// against finite differences, and the normalisation integral.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "sph/kernels.hpp"

using sph::Kernel;
using sph::KernelType;
using sph::Vec3;

namespace {

// Lattice sums about a point x0 on a unit-volume lattice of spacing dx.
struct LatticeSums {
  double sumW = 0.0;
  Vec3 sumGrad = Vec3::Zero();
  Eigen::Matrix3d moment = Eigen::Matrix3d::Zero();  // sum V x_ab (x) grad_a W_ab
};

LatticeSums lattice_sums(const Kernel& K, double dx, const Vec3& x0) {
  LatticeSums s;
  const int n = static_cast<int>(std::ceil(K.support() / dx)) + 2;
  const double V = dx * dx * dx;
  for (int i = -n; i <= n; ++i)
    for (int j = -n; j <= n; ++j)
      for (int k = -n; k <= n; ++k) {
        const Vec3 xb = dx * Vec3(i, j, k);
        const Vec3 d = x0 - xb;
        const double r = d.norm();
        s.sumW += V * K.W(r);
        const Vec3 g = K.F(r) * d;
        s.sumGrad += V * g;
        s.moment += V * d * g.transpose();
      }
  return s;
}

}  // namespace

TEST_CASE("kernel: partition of unity and zero gradient sum on a lattice", "[kernel]") {
  struct Case { KernelType type; double h_over_dx; double tol; double grad_tol; double moment_tol; };
  // The lattice sum of W deviates from 1 by the kernel's discretisation error on the lattice;
  // these bounds are a little above that error for each case (e.g. 8e-4 for the cubic spline
  // at h = 1.2 dx, 5e-4 for Wendland C2 at h = 2 dx).
  const Case cases[] = {{KernelType::CubicSpline, 1.2, 2e-3, 0.03, 0.04},
                        {KernelType::CubicSpline, 1.5, 3e-3, 0.012, 0.025},
                        {KernelType::WendlandC2, 2.0, 1e-3, 0.003, 0.003}};
  for (const Case& c : cases) {
    const double dx = 0.01;
    const Kernel K(c.type, c.h_over_dx * dx);
    INFO("kernel " << sph::to_string(c.type) << " h/dx " << c.h_over_dx);
    const auto s = lattice_sums(K, dx, Vec3::Zero());
    CHECK(s.sumW == Approx(1.0).margin(c.tol));
    // At a lattice site the gradient sum vanishes by symmetry, to round-off.
    CHECK(s.sumGrad.norm() * K.h() < 1e-12);
    // First-order consistency: sum V x_ab (x) grad W_ab = -I (integration by parts).
    CHECK((s.moment + Eigen::Matrix3d::Identity()).norm() < c.moment_tol);
    // Off the lattice, the sum of V grad W is the gradient of a near-constant field: small
    // compared with the scale 1/h of a single term.
    const auto off = lattice_sums(K, dx, Vec3(0.31, 0.17, 0.43) * dx);
    // It is the gradient of the lattice sum of W, exactly: compare with central differences.
    const double e = 1e-6 * dx;
    Vec3 fd;
    for (int k = 0; k < 3; ++k) {
      Vec3 step = Vec3::Zero();
      step[k] = e;
      fd[k] = (lattice_sums(K, dx, Vec3(0.31, 0.17, 0.43) * dx + step).sumW -
               lattice_sums(K, dx, Vec3(0.31, 0.17, 0.43) * dx - step).sumW) / (2.0 * e);
    }
    CHECK((off.sumGrad - fd).norm() * K.h() < 1e-6);
    std::printf("%s h/dx %.2f: |sum V W - 1| %.2e, |sum V gradW| h %.2e, |moment + I| %.2e\n",
                sph::to_string(c.type), c.h_over_dx, std::abs(s.sumW - 1.0),
                off.sumGrad.norm() * K.h(), (s.moment + Eigen::Matrix3d::Identity()).norm());
    CHECK(off.sumGrad.norm() * K.h() < c.grad_tol);
    CHECK(off.sumW == Approx(1.0).margin(2.0 * c.tol + 2e-3));
  }
}

TEST_CASE("kernel: gradient matches finite differences of W", "[kernel]") {
  for (KernelType type : {KernelType::CubicSpline, KernelType::WendlandC2}) {
    const Kernel K(type, 0.013);
    const double h = K.h();
    for (double q = 0.05; q < 2.0; q += 0.0517) {
      const double r = q * h, eps = 1e-6 * h;
      const double fd = (K.W(r + eps) - K.W(r - eps)) / (2.0 * eps);
      INFO(sph::to_string(type) << " q = " << q);
      CHECK(K.F(r) * r == Approx(fd).epsilon(1e-6).margin(1e-6 * std::abs(K.W(0.0)) / h));
    }
    // Zero at the support radius (up to the round-off of q = r / h) and beyond it.
    CHECK(std::abs(K.W(2.0 * h)) < 1e-12 * K.W(0.0));
    CHECK(std::abs(K.F(2.0 * h) * h) < 1e-12 * K.W(0.0));
    CHECK(K.W(2.5 * h) == 0.0);
    CHECK(K.F(2.5 * h) == 0.0);
  }
}

TEST_CASE("kernel: cubic spline is TR-2015-09 Eq. (1)", "[kernel]") {
  const double h = 0.02;
  const Kernel K(KernelType::CubicSpline, h);
  const double c = 1.0 / (4.0 * std::numbers::pi * h * h * h);
  CHECK(K.W(0.0) == Approx(c * (8.0 - 4.0)).epsilon(1e-14));
  CHECK(K.W(0.5 * h) == Approx(c * (std::pow(1.5, 3) - 4.0 * std::pow(0.5, 3))).epsilon(1e-14));
  CHECK(K.W(1.5 * h) == Approx(c * std::pow(0.5, 3)).epsilon(1e-14));
}

TEST_CASE("kernel: normalisation integral is 1", "[kernel]") {
  for (KernelType type : {KernelType::CubicSpline, KernelType::WendlandC2}) {
    const Kernel K(type, 0.7);
    // 4 pi int_0^2h W r^2 dr by Simpson's rule (the integrand is piecewise polynomial).
    const int n = 20000;
    const double a = 0.0, b = K.support(), dr = (b - a) / n;
    double s = 0.0;
    for (int i = 0; i <= n; ++i) {
      const double r = a + i * dr;
      const double w = (i == 0 || i == n) ? 1.0 : (i % 2 ? 4.0 : 2.0);
      s += w * K.W(r) * r * r;
    }
    s *= 4.0 * std::numbers::pi * dr / 3.0;
    INFO(sph::to_string(type));
    CHECK(s == Approx(1.0).epsilon(1e-9));
  }
}

// Compiled with -ffp-contract=off: the predicates below rely on each product and sum being
// rounded on its own (no fused multiply-add other than the explicit std::fma).
#include "mesh_query.hpp"

#include "mesh_bvh.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace fsi::internal {

namespace {

using Vec2 = Eigen::Vector2d;

// Sum of doubles held exactly as a non-overlapping expansion, components of increasing
// magnitude (Shewchuk 1997, Grow-Expansion with zero elimination).
struct Expansion {
  std::array<double, 16> e{};
  int n = 0;
  void add(double b) {
    double q = b;
    int m = 0;
    for (int i = 0; i < n; ++i) {
      const double s = q + e[i];  // Two-Sum: s + err = q + e[i] exactly
      const double bv = s - q;
      const double av = s - bv;
      const double err = (q - av) + (e[i] - bv);
      if (err != 0.0) e[m++] = err;
      q = s;
    }
    e[m++] = q;
    n = m;
  }
  void add_product(double a, double b) {
    const double p = a * b;
    add(std::fma(a, b, -p));  // Two-Product: p + err = a b exactly
    add(p);
  }
  int sign() const {
    for (int i = n - 1; i >= 0; --i)
      if (e[i] != 0.0) return e[i] > 0.0 ? 1 : -1;
    return 0;
  }
};

// Sign of the orientation of (a, b, p): +1 counter-clockwise, exactly (Shewchuk's orient2d:
// the floating-point value when its error bound allows, else the exact expansion of
// a0 b1 - a1 b0 + b0 p1 - b1 p0 + p0 a1 - p1 a0).
int orient_exact(const Vec2& a, const Vec2& b, const Vec2& p) {
  const double left = (a[0] - p[0]) * (b[1] - p[1]);
  const double right = (a[1] - p[1]) * (b[0] - p[0]);
  const double det = left - right;
  if ((left > 0.0 && right <= 0.0) || (left < 0.0 && right >= 0.0)) return det > 0.0 ? 1 : -1;
  // (Both products zero: a zero factor, or underflow; the exact sum decides.)
  if (left != 0.0 || right != 0.0) {
    constexpr double eps = std::numeric_limits<double>::epsilon() / 2.0;  // 2^-53
    constexpr double bound = (3.0 + 16.0 * eps) * eps;                    // Shewchuk's ccwerrboundA
    if (std::abs(det) >= bound * (std::abs(left) + std::abs(right))) return det > 0.0 ? 1 : -1;
  }
  Expansion x;
  x.add_product(a[0], b[1]);
  x.add_product(-a[1], b[0]);
  x.add_product(b[0], p[1]);
  x.add_product(-b[1], p[0]);
  x.add_product(p[0], a[1]);
  x.add_product(-p[1], a[0]);
  return x.sign();
}

// The same with p moved by (eps, eps^2), eps -> 0+ (simulation of simplicity): never zero for
// a != b, and antisymmetric in (a, b), so that the two triangles of an edge agree on the side.
int orient_perturbed(const Vec2& a, const Vec2& b, const Vec2& p) {
  const int s = orient_exact(a, b, p);
  if (s != 0) return s;
  // d/d(eps) of (b - a) x (p + (eps, eps^2) - a) = -(b1 - a1) + 2 eps (b0 - a0).
  if (b[1] != a[1]) return b[1] > a[1] ? -1 : 1;
  if (b[0] != a[0]) return b[0] > a[0] ? 1 : -1;
  return 0;
}

Vec2 yz(const Vec3& v) { return Vec2(v.y(), v.z()); }

}  // namespace

// The module's tree (mesh_bvh.hpp).
struct MeshQuery::Bvh {
  const BvhApi& api = bvh_api();
  void* tree = nullptr;
  ~Bvh() {
    if (tree) api.destroy(tree);
  }
};

MeshQuery::MeshQuery(std::shared_ptr<const rigid::TriangleMesh> mesh)
    : mesh_(std::move(mesh)), bvh_(std::make_unique<Bvh>()) {
  const rigid::TriangleMesh& m = *mesh_;
  for (const Vec3& v : m.vertices) bounds_.extend(v);

  bvh_->tree = bvh_->api.build(m);

  // Cells of about half a typical triangle's size, at most 1024 a side.
  const int nt = static_cast<int>(m.triangles.size());
  const double ly = std::max(bounds_.sizes().y(), 1e-300), lz = std::max(bounds_.sizes().z(), 1e-300);
  const double h = std::sqrt(ly * lz / nt) * 0.5;
  ny_ = std::clamp(static_cast<int>(std::ceil(ly / h)), 1, 1024);
  nz_ = std::clamp(static_cast<int>(std::ceil(lz / h)), 1, 1024);
  y0_ = bounds_.min().y();
  z0_ = bounds_.min().z();
  hy_ = ly / ny_;
  hz_ = lz / nz_;
  const auto cell = [](double v, double v0, double hv, int nv) {
    return std::clamp(static_cast<int>(std::floor((v - v0) / hv)), 0, nv - 1);
  };
  std::vector<std::array<int, 4>> range(nt);  // iy0, iy1, iz0, iz1
  cell_start_.assign(static_cast<std::size_t>(ny_) * nz_ + 1, 0);
  for (int t = 0; t < nt; ++t) {
    double ylo = HUGE_VAL, yhi = -HUGE_VAL, zlo = HUGE_VAL, zhi = -HUGE_VAL;
    for (int v : m.triangles[t]) {
      ylo = std::min(ylo, m.vertices[v].y());
      yhi = std::max(yhi, m.vertices[v].y());
      zlo = std::min(zlo, m.vertices[v].z());
      zhi = std::max(zhi, m.vertices[v].z());
    }
    // The cell function is monotone, so a line inside the box finds the triangle in its cell.
    range[t] = {cell(ylo, y0_, hy_, ny_), cell(yhi, y0_, hy_, ny_), cell(zlo, z0_, hz_, nz_),
                cell(zhi, z0_, hz_, nz_)};
    for (int iz = range[t][2]; iz <= range[t][3]; ++iz)
      for (int iy = range[t][0]; iy <= range[t][1]; ++iy) ++cell_start_[iz * ny_ + iy + 1];
  }
  for (std::size_t c = 1; c < cell_start_.size(); ++c) cell_start_[c] += cell_start_[c - 1];
  cell_triangles_.resize(cell_start_.back());
  std::vector<int> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (int t = 0; t < nt; ++t)
    for (int iz = range[t][2]; iz <= range[t][3]; ++iz)
      for (int iy = range[t][0]; iy <= range[t][1]; ++iy) cell_triangles_[fill[iz * ny_ + iy]++] = t;
}

MeshQuery::~MeshQuery() = default;

MeshQuery::Nearest MeshQuery::nearest(const Vec3& x, double max_distance) const {
  Nearest best;
  bvh_->api.nearest(bvh_->tree, *mesh_, x.data(), max_distance, best.point.data(), &best.distance);
  return best;
}

template <class F>
void MeshQuery::for_each_crossing(double y, double z, F&& f) const {
  if (!(y >= bounds_.min().y() && y <= bounds_.max().y() && z >= bounds_.min().z() &&
        z <= bounds_.max().z()))
    return;
  const auto cell = [](double v, double v0, double hv, int nv) {
    return std::clamp(static_cast<int>(std::floor((v - v0) / hv)), 0, nv - 1);
  };
  const int c = cell(z, z0_, hz_, nz_) * ny_ + cell(y, y0_, hy_, ny_);
  const rigid::TriangleMesh& m = *mesh_;
  const Vec2 p(y, z);
  for (int k = cell_start_[c]; k < cell_start_[c + 1]; ++k) {
    const auto& t = m.triangles[cell_triangles_[k]];
    const Vec3 &A = m.vertices[t[0]], &B = m.vertices[t[1]], &C = m.vertices[t[2]];
    const Vec2 a = yz(A), b = yz(B), c2 = yz(C);
    // The sign of the normal's x component: +1 where the line leaves the solid.
    const int s = orient_exact(a, b, c2);
    if (s == 0) continue;  // seen edge-on: the perturbed line misses it
    if (orient_perturbed(a, b, p) != s || orient_perturbed(b, c2, p) != s ||
        orient_perturbed(c2, a, p) != s)
      continue;
    // Where: barycentric weights from the (rounded) sub-areas, clamped to the triangle.
    const auto area = [](const Vec2& u, const Vec2& v, const Vec2& w) {
      return (v[0] - u[0]) * (w[1] - u[1]) - (v[1] - u[1]) * (w[0] - u[0]);
    };
    const double wa = std::max(0.0, s * area(b, c2, p)), wb = std::max(0.0, s * area(c2, a, p)),
                 wc = std::max(0.0, s * area(a, b, p));
    const double sum = wa + wb + wc;
    const double x = sum > 0.0 ? (wa * A.x() + wb * B.x() + wc * C.x()) / sum : (A.x() + B.x() + C.x()) / 3.0;
    f(Crossing{x, s});
  }
}

bool MeshQuery::inside(const Vec3& x) const {
  int winding = 0;
  for_each_crossing(x.y(), x.z(), [&](const Crossing& c) {
    if (c.x < x.x()) winding -= c.sign;
  });
  return winding > 0;
}

double MeshQuery::signed_distance(const Vec3& x) const {
  const double d = nearest(x).distance;
  return inside(x) ? -d : d;
}

void MeshQuery::crossings(double y, double z, std::vector<Crossing>& out) const {
  out.clear();
  for_each_crossing(y, z, [&](const Crossing& c) { out.push_back(c); });
  std::sort(out.begin(), out.end());
}

}  // namespace fsi::internal

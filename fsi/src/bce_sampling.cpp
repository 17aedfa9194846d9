#include "fsi/bce_sampling.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numbers>

#include "mesh_query.hpp"

namespace fsi {

namespace {

bool is_mesh(const rigid::BodyDesc& s) {
  return s.shape == rigid::ShapeKind::ConvexHull || s.shape == rigid::ShapeKind::Mesh;
}

// Half sizes of the shape's bounding box in the body frame.
Vec3 half_bounds(const rigid::BodyDesc& s) {
  switch (s.shape) {
    case rigid::ShapeKind::Box: return s.half_extents;
    case rigid::ShapeKind::Sphere: return Vec3::Constant(s.radius);
    case rigid::ShapeKind::Cylinder: return Vec3(s.radius, s.radius, s.half_height);
    case rigid::ShapeKind::Capsule: return Vec3(s.radius, s.radius, s.half_height + s.radius);
    case rigid::ShapeKind::ConvexHull:
    case rigid::ShapeKind::Mesh: break;  // from the mesh
  }
  return Vec3::Zero();
}

double analytic_signed_distance(const rigid::BodyDesc& s, const Vec3& x) {
  switch (s.shape) {
    case rigid::ShapeKind::Box: {
      const Vec3 q = x.cwiseAbs() - s.half_extents;
      return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
    }
    case rigid::ShapeKind::Sphere: return x.norm() - s.radius;
    case rigid::ShapeKind::Cylinder: {
      const double dr = std::hypot(x.x(), x.y()) - s.radius;
      const double dz = std::abs(x.z()) - s.half_height;
      return std::hypot(std::max(dr, 0.0), std::max(dz, 0.0)) + std::min(std::max(dr, dz), 0.0);
    }
    case rigid::ShapeKind::Capsule: {
      const double zc = std::clamp(x.z(), -s.half_height, s.half_height);
      return (x - Vec3(0, 0, zc)).norm() - s.radius;
    }
    case rigid::ShapeKind::ConvexHull:
    case rigid::ShapeKind::Mesh: break;  // MeshQuery
  }
  return 0.0;
}

Vec3 analytic_nearest_surface_point(const rigid::BodyDesc& s, const Vec3& x) {
  switch (s.shape) {
    case rigid::ShapeKind::Box: {
      const Vec3& a = s.half_extents;
      if ((x.cwiseAbs() - a).maxCoeff() > 0.0) return x.cwiseMax(-a).cwiseMin(a);
      int k = 0;  // inside: move to the nearest face
      for (int j = 1; j < 3; ++j)
        if (a[j] - std::abs(x[j]) < a[k] - std::abs(x[k])) k = j;
      Vec3 p = x;
      p[k] = x[k] >= 0.0 ? a[k] : -a[k];
      return p;
    }
    case rigid::ShapeKind::Sphere: {
      const double r = x.norm();
      return r > 0.0 ? Vec3(s.radius / r * x) : Vec3(0, 0, s.radius);
    }
    case rigid::ShapeKind::Cylinder: {
      const double rho = std::hypot(x.x(), x.y());
      const Vec3 radial = rho > 0.0 ? Vec3(x.x() / rho, x.y() / rho, 0.0) : Vec3(1, 0, 0);
      const double cap_z = x.z() >= 0.0 ? s.half_height : -s.half_height;
      if (rho <= s.radius && std::abs(x.z()) <= s.half_height) {  // inside: nearest of side, cap
        if (s.half_height - std::abs(x.z()) < s.radius - rho) return Vec3(x.x(), x.y(), cap_z);
        return Vec3(s.radius * radial.x(), s.radius * radial.y(), x.z());
      }
      // Outside: clamp in cylindrical coordinates.
      const double r = std::min(rho, s.radius);
      return Vec3(r * radial.x(), r * radial.y(), std::clamp(x.z(), -s.half_height, s.half_height));
    }
    case rigid::ShapeKind::Capsule: {
      const Vec3 c(0, 0, std::clamp(x.z(), -s.half_height, s.half_height));
      const Vec3 d = x - c;
      const double r = d.norm();
      return c + (r > 0.0 ? Vec3(s.radius / r * d) : Vec3(s.radius, 0, 0));
    }
    case rigid::ShapeKind::ConvexHull:
    case rigid::ShapeKind::Mesh: break;  // MeshQuery
  }
  return x;
}

}  // namespace

ShapeQuery::ShapeQuery(const rigid::BodyDesc& shape) : shape_(shape) {
  (void)rigid::mass_properties(shape_);  // validates the sizes, the mesh and its frame
  if (shape_.shape == rigid::ShapeKind::Mesh) {
    mesh_ = std::make_shared<const internal::MeshQuery>(shape_.mesh);
  } else if (shape_.shape == rigid::ShapeKind::ConvexHull) {
    mesh_ = std::make_shared<const internal::MeshQuery>(
        std::make_shared<const rigid::TriangleMesh>(rigid::convex_hull(*shape_.mesh)));
  }
  if (mesh_) {
    bounds_ = mesh_->bounds();
  } else {
    const Vec3 hb = half_bounds(shape_);
    bounds_ = Eigen::AlignedBox3d(-hb, hb);
  }
}

ShapeQuery::~ShapeQuery() = default;
ShapeQuery::ShapeQuery(const ShapeQuery&) = default;
ShapeQuery& ShapeQuery::operator=(const ShapeQuery&) = default;

double ShapeQuery::signed_distance(const Vec3& x) const {
  return mesh_ ? mesh_->signed_distance(x) : analytic_signed_distance(shape_, x);
}

Vec3 ShapeQuery::nearest_surface_point(const Vec3& x) const {
  return mesh_ ? mesh_->nearest(x).point : analytic_nearest_surface_point(shape_, x);
}

bool ShapeQuery::closer_than(const Vec3& x, double r) const {
  // Outside the bounding box the distance to the surface is at least the distance to the box.
  const double to_box = bounds_.exteriorDistance(x);
  if (to_box > 0.0 && to_box >= r) return false;
  return signed_distance(x) < r;
}

double signed_distance(const rigid::BodyDesc& s, const Vec3& x) {
  return is_mesh(s) ? ShapeQuery(s).signed_distance(x) : analytic_signed_distance(s, x);
}

Vec3 nearest_surface_point(const rigid::BodyDesc& s, const Vec3& x) {
  return is_mesh(s) ? ShapeQuery(s).nearest_surface_point(x) : analytic_nearest_surface_point(s, x);
}

// Surface-conforming layers for the curved primitives (axis z, body frame).
class ConformingSampler {
 public:
  ConformingSampler(const rigid::BodyDesc& s, double dx, MarkerSample& out) : s_(s), dx_(dx), out_(out) {}

  void sphere(int layers) {
    for (int k = 0; k < layers; ++k) {
      const double r = s_.radius - (k + 0.5) * dx_;
      if (thin(r)) {  // the core: one marker at the centre
        const std::size_t from = out_.pos.size();
        add(Vec3::Zero());
        drop_crowded(from);
        return;
      }
      spherical(Vec3::Zero(), r);
    }
  }

  void cylinder(int layers) {
    const double a = s_.radius, b = s_.half_height;
    for (int k = 0; k < layers; ++k) {
      const double d = (k + 0.5) * dx_, rho = a - d, zeta = b - d;
      if (thin(rho) || thin(zeta)) {  // the rest is at most two spacings thick
        const double rc = a - k * dx_, zc = b - k * dx_;
        const std::size_t from = out_.pos.size();
        if (thin(rho)) {  // a rod
          core(-zc, zc, rc);
        } else {  // a disc: planes of concentric rings
          const long n = std::max(1L, std::lround(2.0 * zc / dx_));
          for (long j = 0; j < n; ++j) disc(-zc + (j + 0.5) * 2.0 * zc / n, rc - 0.5 * dx_, mirrored(j, n - 1));
        }
        drop_crowded(from);
        return;
      }
      disc(zeta, rho, 0);
      disc(-zeta, rho, 0);
      const long n = std::max(0L, std::lround(2.0 * zeta / dx_) - 1);  // side rings between the caps
      for (long j = 1; j <= n; ++j) ring(-zeta + j * 2.0 * zeta / (n + 1), rho, mirrored(j, n + 1));
    }
  }

  void capsule(int layers) {
    const double a = s_.radius, h = s_.half_height;
    for (int k = 0; k < layers; ++k) {
      const double r = a - (k + 0.5) * dx_;
      if (thin(r)) {  // the core, its round ends as half a radius of full section
        const double rc = a - k * dx_;
        const std::size_t from = out_.pos.size();
        core(-h - 0.5 * rc, h + 0.5 * rc, rc);
        drop_crowded(from);
        return;
      }
      // Rings at equal steps of arc length along the profile (pole, hemisphere, side,
      // hemisphere, pole), each with one marker per spacing of its circumference.
      const double quarter = 0.5 * std::numbers::pi * r, length = 2.0 * quarter + 2.0 * h;
      const long n = std::max(1L, std::lround(length / dx_));
      for (long j = 0; j < n; ++j) {
        const double t = (j + 0.5) * length / n;
        double z, rho;
        if (t < quarter) {
          z = -h - r * std::cos(t / r);
          rho = r * std::sin(t / r);
        } else if (t <= quarter + 2.0 * h) {
          z = -h + (t - quarter);
          rho = r;
        } else {
          const double th = (t - quarter - 2.0 * h) / r;
          z = h + r * std::sin(th);
          rho = r * std::cos(th);
        }
        ring(z, rho, mirrored(j, n - 1));
      }
    }
  }

 private:
  // A layer at depth (k + 1/2) dx whose radius or half-height v is at most half a spacing: what
  // is left is a core at most two spacings across, filled by core() or disc(). Sizes that are
  // whole spacings make v exactly dx/2, a tie that rounding (or an FMA contracting a - (k + 1/2)
  // dx) would break either way; taken the other way, the next layer put a disc or a slice half
  // a spacing from this one. Hence the margin.
  bool thin(double v) const { return v <= (0.5 + 1e-9) * dx_; }
  // The stagger parity of slice or ring j of 0..last, the same for j and its mirror last - j,
  // so that the sampling is symmetric about the shape's middle plane.
  static int mirrored(long j, long last) { return static_cast<int>(std::min(j, last - j) & 1); }
  void add(const Vec3& x) {
    out_.pos.push_back(x);
    out_.proj.push_back(analytic_nearest_surface_point(s_, x));
  }
  // Takes out the core's markers (those from index `from` on) that stand nearer than 0.6 dx to a
  // layer's marker placed before them. A core is what is left inside the last layer; when that
  // layer is just over half a spacing deep (a radius or half-height just over a whole number of
  // spacings), the core's few markers would crowd it, at 0.5-0.6 dx. Mirror images are at the
  // same distances, so the sampling stays symmetric.
  void drop_crowded(std::size_t from) {
    const double reach = 0.6 * dx_;
    auto cell = [reach](const Vec3& x) {
      return std::array<long, 3>{std::lround(std::floor(x.x() / reach)), std::lround(std::floor(x.y() / reach)),
                                 std::lround(std::floor(x.z() / reach))};
    };
    std::map<std::array<long, 3>, std::vector<std::size_t>> layers;  // the markers before `from`, by cell
    for (std::size_t i = 0; i < from; ++i) layers[cell(out_.pos[i])].push_back(i);
    auto crowded = [&](const Vec3& x) {
      const auto c = cell(x);
      for (long i = -1; i <= 1; ++i)
        for (long j = -1; j <= 1; ++j)
          for (long k = -1; k <= 1; ++k) {
            const auto it = layers.find({c[0] + i, c[1] + j, c[2] + k});
            if (it == layers.end()) continue;
            for (std::size_t m : it->second)
              if ((out_.pos[m] - x).norm() < reach * (1.0 - 1e-9)) return true;  // a tie keeps both images
          }
      return false;
    };
    std::size_t kept = from;
    for (std::size_t i = from; i < out_.pos.size(); ++i) {
      if (crowded(out_.pos[i])) continue;
      out_.pos[kept] = out_.pos[i];
      out_.proj[kept] = out_.proj[i];
      ++kept;
    }
    out_.pos.resize(kept);
    out_.proj.resize(kept);
  }
  // A core of radius rc <= dx along the axis from z0 to z1: slices one spacing apart, each with
  // pi rc^2 / dx^2 markers (on the axis, and an even number on a ring at 0.7 rc).
  void core(double z0, double z1, double rc) {
    const long n = std::max(1L, std::lround((z1 - z0) / dx_));
    const long m = std::max(1L, std::lround(std::numbers::pi * rc * rc / (dx_ * dx_)));
    for (long j = 0; j < n; ++j) {
      const double z = z0 + (j + 0.5) * (z1 - z0) / n;
      // An odd count puts one on the axis, so that the ring's count is even and the slice is
      // its own mirror image through x = 0 and y = 0.
      if (m & 1) add(Vec3(0, 0, z));
      const long ring = m & ~1L;
      for (long i = 0; i < ring; ++i) {
        const double phi = 2.0 * std::numbers::pi * (i + 0.5 * mirrored(j, n - 1)) / ring;
        add(Vec3(0.7 * rc * std::cos(phi), 0.7 * rc * std::sin(phi), z));
      }
    }
  }
  // A ring of radius rho at height z, one marker per spacing, staggered by half a spacing
  // between neighbouring rings. The count is even, so that the ring is its own mirror image
  // through x = 0 and y = 0 (as the sphere's, below). A ring of two stands at least 0.35 dx
  // out, so that its pair is no nearer than 0.7 dx.
  void ring(double z, double rho, int parity) {
    if (rho < 0.25 * dx_) {
      add(Vec3(0, 0, z));
      return;
    }
    const long n = std::max(2L, 2 * std::lround(std::numbers::pi * rho / dx_));
    if (n == 2) rho = std::max(rho, 0.35 * dx_);
    const double off = (parity & 1) ? 0.5 : 0.0;
    for (long i = 0; i < n; ++i) {
      const double phi = 2.0 * std::numbers::pi * (i + off) / n;
      add(Vec3(rho * std::cos(phi), rho * std::sin(phi), z));
    }
  }
  // A disc of radius rho at height z: rings rho, rho - dx, ... and a centre marker when the
  // last ring would be inside half a spacing.
  void disc(double z, double rho, int parity) {
    int i = 0;
    for (double r = rho; r >= 0.25 * dx_; r -= dx_, ++i) ring(z, r, parity + i);
    if (rho - i * dx_ > -0.75 * dx_ && rho - (i - 1) * dx_ >= 0.75 * dx_) add(Vec3(0, 0, z));
  }
  // A sphere of radius r about c: a marker at each pole and rings of latitude between them,
  // one spacing apart along the meridian (polar angles j pi / nb), each ring with one marker per
  // dx^2 of its band's area. The rings of the two hemispheres mirror each other, and each holds
  // an even number of markers at azimuths 2 pi (i + 0 or 1/2) / m: so the markers are mirror
  // images of each other through the planes x = 0, y = 0 and z = 0, and a sphere centred on a
  // symmetry plane of the fluid's lattice feels no sideways force from its sampling. (A
  // Fibonacci spiral, as even, has no mirror symmetry: a relaxed sphere felt 1% of rho g V
  // sideways.) Counts are rounded cumulatively from the pole, so the whole sphere keeps
  // 4 pi r^2 / dx^2 markers to within two. The poles are on the x axis, away from where a
  // body rests under gravity along -z: with a pole at the contact point (its single marker,
  // the nearest ring a spacing away) the heavy sphere at rest carried 5.4% more than rho g V,
  // against 2.6-4.3% with the contact elsewhere on the rings (docs/VALIDATION.md).
  void spherical(const Vec3& c, double r) {
    const double pi = std::numbers::pi, area = 4.0 * pi * r * r / (dx_ * dx_);
    const long nb = std::max(2L, std::lround(pi * r / dx_));
    const auto even = [](double x) { return 2 * std::max(0L, std::lround(0.5 * x)); };
    // Markers from the pole to ring j's band's far edge (the cap's area, in dx^2): the pole's
    // one and the rings' even counts.
    const auto upto = [&](long j) {
      return 1 + even(0.5 * area * (1.0 - std::cos(pi * (j + 0.5) / nb)) - 1.0);
    };
    const long total = 2 + even(area - 2.0);
    for (long j = 0; j <= nb; ++j) {
      const long k = std::min(j, nb - j);  // the ring's mirror in the upper hemisphere
      if (k == 0) {
        add(c + Vec3(j == 0 ? r : -r, 0, 0));
        continue;
      }
      const long m = 2 * k == nb ? total - 2 * upto(k - 1) : upto(k) - upto(k - 1);
      if (m <= 0) continue;
      const double theta = pi * k / nb, off = (k & 1) ? 0.5 : 0.0;
      const double along = 2 * k == nb ? 0.0 : (j == k ? 1.0 : -1.0) * std::cos(theta);
      const double rho = std::sin(theta);
      for (long i = 0; i < m; ++i) {
        const double phi = 2.0 * pi * (i + off) / m;
        add(c + r * Vec3(along, rho * std::cos(phi), rho * std::sin(phi)));
      }
    }
  }

  const rigid::BodyDesc& s_;
  double dx_;
  MarkerSample& out_;
};

struct MarkerSampler {
  static MarkerSample sample(const ShapeQuery& q, double dx, int layers) {
    if (!q.mesh_) {
      MarkerSample out;
      ConformingSampler c(q.shape_, dx, out);
      switch (q.shape_.shape) {
        case rigid::ShapeKind::Sphere: c.sphere(layers); return out;
        case rigid::ShapeKind::Cylinder: c.cylinder(layers); return out;
        case rigid::ShapeKind::Capsule: c.capsule(layers); return out;
        default: break;  // boxes on the lattice, below
      }
    }
    const Vec3 centre = q.bounds().center(), size = q.bounds().sizes();
    MarkerSample out;
    long n[3];
    for (int k = 0; k < 3; ++k) n[k] = std::max(1L, std::lround(size[k] / dx)) + 2;
    // Every lattice point inside the surface (signed distance < 0, to round-off) down to
    // `layers` spacings: the complement of the fluid lattice, which keeps the points outside
    // (FsiSystem removes those inside). With the band (-L dx, 0) the markers' cells fill the shell
    // from the surface to L dx deep on average, whatever the surface's offset from the lattice,
    // so no gap of missing volume opens between the fluid and the markers. (A band that ends
    // dx/2 inside, with the fluid removed dx/2 outside, left a gap of one spacing on average on a
    // curved surface and made the fluid slip along it: circular Couette flow,
    // tests/test_circular_couette.cpp.) On a face half-way between lattice planes both bands
    // give the same markers.
    const double tol = 1e-9 * dx;
    const double inner = -layers * dx - tol, outer = -tol;
    const internal::MeshQuery* mesh = q.mesh_.get();
    std::vector<internal::MeshQuery::Crossing> row;
    const auto point = [&](long i, long j, long k) {
      return Vec3(centre + dx * (Vec3(i + 0.5, j + 0.5, k + 0.5) - 0.5 * Vec3(n[0], n[1], n[2])));
    };
    for (long k = 0; k < n[2]; ++k)
      for (long j = 0; j < n[1]; ++j) {
        if (!mesh) {
          for (long i = 0; i < n[0]; ++i) {
            const Vec3 x = point(i, j, k);
            const double sd = analytic_signed_distance(q.shape_, x);
            if (sd > outer || sd <= inner) continue;
            out.pos.push_back(x);
            out.proj.push_back(analytic_nearest_surface_point(q.shape_, x));
          }
          continue;
        }
        // A mesh: the winding number along the row from its crossings, the distance only for
        // points inside, searched no deeper than the shell.
        const Vec3 x0 = point(0, j, k);
        mesh->crossings(x0.y(), x0.z(), row);
        if (row.empty()) continue;
        int winding = 0;
        std::size_t next = 0;
        for (long i = 0; i < n[0]; ++i) {
          const Vec3 x = point(i, j, k);
          while (next < row.size() && row[next].x < x.x()) winding -= row[next++].sign;
          if (winding <= 0) continue;
          const internal::MeshQuery::Nearest near = mesh->nearest(x, -inner);
          const double sd = -near.distance;
          if (sd > outer || sd <= inner) continue;
          out.pos.push_back(x);
          out.proj.push_back(near.point);
        }
      }
    return out;
  }
};

MarkerSample sample_markers(const ShapeQuery& q, double dx, int layers) {
  return MarkerSampler::sample(q, dx, layers);
}

MarkerSample sample_markers(const rigid::BodyDesc& s, double dx, int layers) {
  return MarkerSampler::sample(ShapeQuery(s), dx, layers);
}

}  // namespace fsi


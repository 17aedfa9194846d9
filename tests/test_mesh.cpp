// Triangle-mesh and convex-hull bodies: loading, closedness, exact mass properties, the body
// frame, markers and signed distance against the analytic shapes, Bullet contact, bad input.
#include <catch2/catch.hpp>
#include <btBulletDynamicsCommon.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>

#include "../fsi/src/mesh_bvh.hpp"
#include "fsi/bce_sampling.hpp"
#include "fsi/world.hpp"
#include "rigid/mesh.hpp"

using Catch::Contains;
using rigid::BodyDesc;
using rigid::ShapeKind;
using rigid::TriangleMesh;
using rigid::Vec3;
using Mat3 = Eigen::Matrix3d;

namespace {

const std::string dir = SPHFSI_MESH_DIR;

std::shared_ptr<const TriangleMesh> body_mesh(const std::string& file) {
  return rigid::to_body_frame(rigid::load_mesh(dir + "/" + file)).mesh;
}

// Volume, first and second moments (int x dV, int x x^T dV) of an axis-aligned box.
struct Moments {
  double v = 0.0;
  Vec3 s1 = Vec3::Zero();
  Mat3 s2 = Mat3::Zero();
  Moments& add(const Vec3& lo, const Vec3& hi, double sign = 1.0) {
    const Vec3 size = hi - lo, c = 0.5 * (lo + hi);
    const double vol = sign * size.prod();
    v += vol;
    s1 += vol * c;
    s2 += vol * (Mat3(size.cwiseProduct(size).asDiagonal()) / 12.0 + c * c.transpose());
    return *this;
  }
  Vec3 centre() const { return s1 / v; }
  Mat3 inertia_per_mass() const {
    const Mat3 C = s2 / v - centre() * centre().transpose();
    return C.trace() * Mat3::Identity() - C;
  }
};

void check_mass_properties(const rigid::MeshMassProperties& p, const Moments& want) {
  INFO("volume " << p.volume << " m^3, centre " << p.centre.transpose() << " m");
  CHECK(p.volume == Approx(want.v).epsilon(1e-12));
  CHECK((p.centre - want.centre()).norm() < 1e-14);
  const Mat3 I = want.inertia_per_mass();
  CHECK((p.inertia_per_mass - I).cwiseAbs().maxCoeff() < 1e-12 * I.trace());
}

// Winding number of a closed mesh about x from the solid angles of its triangles (Van Oosterom
// and Strackee 1983): an inside test independent of the ray crossings used by the library.
double winding_number(const TriangleMesh& m, const Vec3& x) {
  double omega = 0.0;
  for (const auto& t : m.triangles) {
    const Vec3 a = m.vertices[t[0]] - x, b = m.vertices[t[1]] - x, c = m.vertices[t[2]] - x;
    const double la = a.norm(), lb = b.norm(), lc = c.norm();
    omega += 2.0 * std::atan2(a.dot(b.cross(c)), la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la);
  }
  return omega / (4.0 * std::numbers::pi);
}

// Smallest distance from the origin to a triangle's plane (the radius of the inscribed sphere
// of a convex mesh around the origin).
double inradius(const TriangleMesh& m) {
  double r = HUGE_VAL;
  for (const auto& t : m.triangles) {
    const Vec3 &a = m.vertices[t[0]], &b = m.vertices[t[1]], &c = m.vertices[t[2]];
    r = std::min(r, std::abs(a.dot((b - a).cross(c - a).normalized())));
  }
  return r;
}

std::filesystem::path temp_dir() {
  const auto d = std::filesystem::temp_directory_path() / ("sphfsi_test_mesh_" + std::to_string(::getpid()));
  std::filesystem::create_directories(d);
  return d;
}

std::string write_file(const std::filesystem::path& d, const std::string& name, const std::string& text) {
  const std::string path = (d / name).string();
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

}  // namespace

TEST_CASE("cube, bucket and L-shape meshes have the exact mass properties of their solids", "[mesh]") {
  const auto cube = rigid::mesh_mass_properties(rigid::load_mesh(dir + "/cube.obj"));
  check_mass_properties(cube, Moments().add(Vec3::Constant(-0.05), Vec3::Constant(0.05)));
  CHECK(cube.inertia_per_mass(0, 0) == Approx(0.01 / 6.0).epsilon(1e-12));  // a^2 / 6
  CHECK(cube.principal_axes == Mat3::Identity());

  // Non-convex: the cup is the outer box less the cavity; the L two boxes.
  const auto bucket = rigid::mesh_mass_properties(rigid::load_mesh(dir + "/bucket.obj"));
  check_mass_properties(bucket, Moments()
                                    .add(Vec3(-0.07, -0.07, 0.0), Vec3(0.07, 0.07, 0.12))
                                    .add(Vec3(-0.05, -0.05, 0.02), Vec3(0.05, 0.05, 0.12), -1.0));
  CHECK(bucket.volume == Approx(1.352e-3).epsilon(1e-12));
  CHECK(bucket.centre.z() == Approx(0.07112 / 1.352).epsilon(1e-12));  // (V_o z_o - V_c z_c) / V
  const auto l = rigid::mesh_mass_properties(rigid::load_mesh(dir + "/l_shape.obj"));
  check_mass_properties(l, Moments()
                               .add(Vec3(0.0, 0.0, 0.0), Vec3(0.1, 0.04, 0.03))
                               .add(Vec3(0.0, 0.0, 0.03), Vec3(0.03, 0.04, 0.1)));
  // Its principal axes: a right-handed rotation diagonalising the inertia.
  const Mat3& R = l.principal_axes;
  CHECK((R.transpose() * R - Mat3::Identity()).norm() < 1e-14);
  CHECK(R.determinant() == Approx(1.0).epsilon(1e-14));
  const Mat3 D = R.transpose() * l.inertia_per_mass * R;
  CHECK((D - Mat3(l.principal_moments.asDiagonal())).cwiseAbs().maxCoeff() < 1e-15 * D.trace());
}

TEST_CASE("icosphere: the polyhedron's volume, and an inertia within the bounds of its caps", "[mesh]") {
  const TriangleMesh m = rigid::load_mesh(dir + "/icosphere.obj");
  REQUIRE(m.triangles.size() == 1280);
  const auto p = rigid::mesh_mass_properties(m);
  const double R = 0.05, r = inradius(m), pi = std::numbers::pi;
  // The polyhedral volume independently, as pyramids from the centre: sum of area x height / 3.
  double pyramids = 0.0;
  for (const auto& t : m.triangles) {
    const Vec3 &a = m.vertices[t[0]], &b = m.vertices[t[1]], &c = m.vertices[t[2]];
    const Vec3 n = (b - a).cross(c - a);
    pyramids += 0.5 * n.norm() * a.dot(n.normalized()) / 3.0;
  }
  // The polyhedron is the ball less thin caps lying between the radii r and R. Its inertia is
  // isotropic (icosahedral symmetry), I = 2/3 int rho^2 dV per unit density, so removing the
  // caps' volume dV removes between 2/3 r^2 dV and 2/3 R^2 dV from the ball's 8 pi R^5 / 15.
  const double v_ball = 4.0 / 3.0 * pi * std::pow(R, 3), dv = v_ball - p.volume;
  const double I_ball = 8.0 * pi / 15.0 * std::pow(R, 5);
  INFO("inradius " << r << " m; volume " << p.volume << " m^3 = ball x " << p.volume / v_ball
                   << "; I/m " << p.principal_moments.x() << " m^2 = 2/5 R^2 x " << p.principal_moments.x() / (0.4 * R * R)
                   << "; I in [" << I_ball - 2.0 / 3.0 * R * R * dv << ", " << I_ball - 2.0 / 3.0 * r * r * dv
                   << "]: " << p.volume * p.principal_moments.x());
  CHECK(p.volume == Approx(pyramids).epsilon(1e-12));
  CHECK(p.volume > 4.0 / 3.0 * pi * std::pow(r, 3));
  CHECK(dv > 0.0);
  for (int k = 0; k < 3; ++k) {
    const double I = p.volume * p.principal_moments[k];
    CHECK(I >= I_ball - 2.0 / 3.0 * R * R * dv);
    CHECK(I <= I_ball - 2.0 / 3.0 * r * r * dv);
  }
  CHECK(p.centre.norm() < 1e-17);
  CHECK((p.inertia_per_mass - p.principal_moments.x() * Mat3::Identity()).cwiseAbs().maxCoeff() <
        1e-14 * p.principal_moments.x());
}

TEST_CASE("a moved mesh has the same principal moments, the moved centre, and places as in the file",
          "[mesh]") {
  const TriangleMesh l = rigid::load_mesh(dir + "/l_shape.obj");
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  X.translation() = Vec3(1.5, -2.0, 0.7);
  TriangleMesh moved = l;
  for (Vec3& v : moved.vertices) v = X * v;
  const auto p = rigid::mesh_mass_properties(l), q = rigid::mesh_mass_properties(moved);
  CHECK(q.volume == Approx(p.volume).epsilon(1e-12));
  CHECK((q.centre - X * p.centre).norm() < 1e-13);
  const Mat3 R = X.linear();
  CHECK((q.inertia_per_mass - R * p.inertia_per_mass * R.transpose()).cwiseAbs().maxCoeff() <
        1e-12 * p.inertia_per_mass.trace());
  Vec3 a = p.principal_moments, b = q.principal_moments;
  std::sort(a.data(), a.data() + 3);
  std::sort(b.data(), b.data() + 3);
  INFO("principal moments per unit mass " << a.transpose() << " m^2");
  CHECK((a - b).norm() < 1e-12 * a.norm());

  // In its body frame: centre at the origin, inertia diagonal (what Bullet assumes).
  const rigid::BodyFrameMesh bf = rigid::to_body_frame(moved);
  const auto pb = rigid::mesh_mass_properties(*bf.mesh);
  CHECK(pb.centre.norm() < 1e-15);
  CHECK((pb.inertia_per_mass - Mat3(pb.inertia_per_mass.diagonal().asDiagonal())).cwiseAbs().maxCoeff() <
        1e-14 * pb.inertia_per_mass.trace());
  // Placing the file frame M at X_WM puts every vertex where X_WM puts the file's vertex.
  Eigen::Isometry3d X_WM = Eigen::Isometry3d::Identity();
  X_WM.linear() = Eigen::AngleAxisd(-1.1, Vec3(0.3, -1, 0.2).normalized()).toRotationMatrix();
  X_WM.translation() = Vec3(0.2, 0.3, 0.4);
  BodyDesc d;
  rigid::place_file_frame(d, X_WM, bf.X_MB);
  double worst = 0.0;
  for (std::size_t i = 0; i < moved.vertices.size(); ++i)
    worst = std::max(worst, (d.position + d.orientation * bf.mesh->vertices[i] - X_WM * moved.vertices[i]).norm());
  CHECK(worst < 1e-14);
}

TEST_CASE("OBJ, ASCII STL and binary STL of the same cube give the same mesh and mass properties",
          "[mesh]") {
  const TriangleMesh obj = rigid::load_mesh(dir + "/cube.obj");
  const TriangleMesh ascii = rigid::load_mesh(dir + "/cube_ascii.stl");
  const TriangleMesh binary = rigid::load_mesh(dir + "/cube.stl");
  for (const TriangleMesh* m : {&obj, &ascii, &binary}) {
    INFO(m->source);
    CHECK(m->vertices.size() == 8);  // STL's 36 corners merged
    CHECK(m->triangles.size() == 12);
    REQUIRE_NOTHROW(rigid::require_closed(*m));
  }
  const auto po = rigid::mesh_mass_properties(obj), pa = rigid::mesh_mass_properties(ascii),
             pb = rigid::mesh_mass_properties(binary);
  CHECK(pa.volume == Approx(po.volume).epsilon(1e-15));
  CHECK((pa.inertia_per_mass - po.inertia_per_mass).norm() < 1e-15 * po.inertia_per_mass.norm());
  // Binary STL stores float32: 0.05 m becomes 0.0500000007 m.
  CHECK(pb.volume == Approx(po.volume).epsilon(1e-7));
  CHECK((pb.inertia_per_mass - po.inertia_per_mass).norm() < 1e-7 * po.inertia_per_mass.norm());
  // Polygons are triangulated: the cube written with quadrilaterals.
  const auto tmp = temp_dir();
  const std::string quads = write_file(tmp, "quads.obj",
                                       "v -0.05 -0.05 -0.05\nv 0.05 -0.05 -0.05\nv 0.05 0.05 -0.05\nv -0.05 0.05 -0.05\n"
                                       "v -0.05 -0.05 0.05\nv 0.05 -0.05 0.05\nv 0.05 0.05 0.05\nv -0.05 0.05 0.05\n"
                                       "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 4 8 7 3\nf 1 5 8 4\nf 2 3 7 6\n");
  const TriangleMesh q = rigid::load_mesh(quads);
  std::filesystem::remove_all(tmp);
  CHECK(q.triangles.size() == 12);
  CHECK(rigid::mesh_mass_properties(q).volume == Approx(po.volume).epsilon(1e-15));
  CHECK((rigid::mesh_mass_properties(q).inertia_per_mass - po.inertia_per_mass).norm() < 1e-15 * po.inertia_per_mass.norm());
  // A scale: 2x the size, 8x the volume, 4x the inertia per mass.
  const auto p2 = rigid::mesh_mass_properties(rigid::load_mesh(dir + "/cube.obj", 2.0));
  CHECK(p2.volume == Approx(8.0 * po.volume).epsilon(1e-14));
  CHECK(p2.principal_moments.x() == Approx(4.0 * po.principal_moments.x()).epsilon(1e-14));
}

TEST_CASE("the convex hull of a mesh: the L's hull is its prism, the cube's hull the cube", "[mesh]") {
  const TriangleMesh l = rigid::load_mesh(dir + "/l_shape.obj");
  const TriangleMesh hl = rigid::convex_hull(l);
  REQUIRE_NOTHROW(rigid::require_closed(hl));
  // The L's outline (0,0) (0.1,0) (0.1,0.03) (0.03,0.1) (0,0.1) x 0.04 m: area 0.1^2 - 0.07^2 / 2.
  CHECK(rigid::mesh_mass_properties(hl).volume == Approx((0.01 - 0.0049 / 2.0) * 0.04).epsilon(1e-12));
  CHECK(hl.vertices.size() == 10);  // the reflex corner is gone
  BodyDesc hull;
  hull.shape = ShapeKind::ConvexHull;
  hull.mesh = body_mesh("cube.obj");
  BodyDesc box;
  box.half_extents = Vec3::Constant(0.05);
  const auto a = rigid::mass_properties(hull), b = rigid::mass_properties(box);
  CHECK(a.volume == Approx(b.volume).epsilon(1e-12));
  CHECK((a.inertia_per_mass - b.inertia_per_mass).norm() < 1e-12 * b.inertia_per_mass.norm());
}

TEST_CASE("markers on the mesh cube are those of the analytic box", "[mesh][markers]") {
  BodyDesc box;
  box.shape = ShapeKind::Box;
  box.half_extents = Vec3::Constant(0.05);
  BodyDesc mesh;
  mesh.shape = ShapeKind::Mesh;
  mesh.mesh = body_mesh("cube.obj");
  BodyDesc hull = mesh;
  hull.shape = ShapeKind::ConvexHull;
  for (const auto& [dx, layers] : {std::pair{0.01, 3}, std::pair{0.007, 2}, std::pair{0.0125, 4}}) {
    const auto want = fsi::sample_markers(box, dx, layers);
    for (const BodyDesc* d : {&mesh, &hull}) {
      const auto got = fsi::sample_markers(*d, dx, layers);
      INFO("dx " << dx << ", " << layers << " layers, shape " << int(d->shape) << ": " << got.pos.size()
                 << " markers, box " << want.pos.size());
      REQUIRE(got.pos.size() == want.pos.size());
      double worst = 0.0, worst_proj = 0.0;
      for (std::size_t k = 0; k < got.pos.size(); ++k) {
        worst = std::max(worst, (got.pos[k] - want.pos[k]).norm());
        // The projection: on the box's surface, at the distance of the box's (ties between faces
        // may pick another face).
        worst_proj = std::max({worst_proj, std::abs(fsi::signed_distance(box, got.proj[k])),
                               std::abs((got.proj[k] - got.pos[k]).norm() - (want.proj[k] - want.pos[k]).norm())});
      }
      INFO("worst position difference " << worst << " m, projection " << worst_proj << " m");
      CHECK(worst < 1e-12);
      CHECK(worst_proj < 1e-12);
    }
  }
}

TEST_CASE("icosphere markers fill the band from the surface to L dx inside and none lie outside", "[mesh][markers]") {
  const double dx = 0.005, R = 0.05, pi = std::numbers::pi;
  const int layers = 3;
  BodyDesc d;
  d.shape = ShapeKind::Mesh;
  d.mesh = body_mesh("icosphere.obj");
  const fsi::ShapeQuery q(d);
  const auto m = fsi::sample_markers(q, dx, layers);
  // The band for the sphere of the polyhedron's volume, and the markers of that analytic sphere.
  const double v = rigid::mass_properties(d).volume, r_eq = std::cbrt(3.0 * v / (4.0 * pi));
  const auto ball = [&](double r) { return 4.0 / 3.0 * pi * r * r * r; };
  // The lattice points inside, down to L dx: their cells fill the shell from the surface to
  // L dx deep (the fluid keeps the points outside; bce_sampling.hpp). On average over the
  // lattice's offset: the exact sphere of radius r_eq on this lattice (centred between lattice
  // points) has 2848 points in the band, 4.2% more (a lattice centred a quarter spacing off
  // has 0.01% more), and the icosphere gets the same 2848.
  const double band = ball(r_eq) - ball(r_eq - layers * dx);
  BodyDesc sphere;
  sphere.shape = ShapeKind::Sphere;
  sphere.radius = r_eq;
  const auto ms = fsi::sample_markers(sphere, dx, layers);
  const double got = m.pos.size() * dx * dx * dx;
  INFO(m.pos.size() << " markers, volume " << got << " m^3; band " << band << " m^3 (error "
                    << got / band - 1.0 << "); analytic sphere of radius " << r_eq << " m: "
                    << ms.pos.size() << " markers");
  CHECK(got == Approx(band).epsilon(0.05));
  // None outside: by the library's distance, and independently by the spheres around the
  // polyhedron (|x| < R; the surface beyond the inradius r, so |x| > r - L dx).
  const double r = inradius(*d.mesh);
  double worst = -1.0, far = 0.0, near = 1.0, off = 0.0;
  for (std::size_t k = 0; k < m.pos.size(); ++k) {
    worst = std::max(worst, q.signed_distance(m.pos[k]));
    far = std::max(far, m.pos[k].norm());
    near = std::min(near, m.pos[k].norm());
    off = std::max(off, std::abs(q.signed_distance(m.proj[k])));
  }
  CHECK(worst < 0.0);
  CHECK(far < R);
  CHECK(near > r - layers * dx);
  CHECK(off < 1e-12);  // projection points on the surface
}

TEST_CASE("signed distance of the mesh cube is the analytic box's, inside and outside", "[mesh]") {
  BodyDesc box;
  box.shape = ShapeKind::Box;
  box.half_extents = Vec3::Constant(0.05);
  BodyDesc mesh;
  mesh.shape = ShapeKind::Mesh;
  mesh.mesh = body_mesh("cube.obj");
  BodyDesc hull = mesh;
  hull.shape = ShapeKind::ConvexHull;
  const fsi::ShapeQuery qm(mesh), qh(hull);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.09, 0.09);
  double worst = 0.0, worst_point = 0.0;
  int inside = 0;
  for (int i = 0; i < 4000; ++i) {
    const Vec3 x(u(rng), u(rng), u(rng));
    const double want = fsi::signed_distance(box, x);
    inside += want < 0.0;
    for (const fsi::ShapeQuery* q : {&qm, &qh}) {
      worst = std::max(worst, std::abs(q->signed_distance(x) - want));
      const Vec3 p = q->nearest_surface_point(x);
      worst_point = std::max({worst_point, std::abs(fsi::signed_distance(box, p)), std::abs((p - x).norm() - std::abs(want))});
    }
  }
  INFO(inside << " of 4000 points inside; worst distance error " << worst << " m, nearest point " << worst_point << " m");
  CHECK(inside > 500);
  CHECK(worst < 1e-9);
  CHECK(worst_point < 1e-9);
  // Lines through the cube's edges, vertices and face diagonals (the triangles' shared edges):
  // the inside test must count each crossing once.
  const double ys[] = {-0.1, -0.05, -0.025, 0.0, 0.025, 0.05, 0.1};
  const double xs[] = {-0.2, -0.07, -0.049, -0.03, 0.0, 0.01, 0.0499, 0.06, 0.2};
  int wrong = 0;
  for (double y : ys)
    for (double z : ys)
      for (double x : xs) {
        const Vec3 p(x, y, z);
        const double want = fsi::signed_distance(box, p);
        if (std::abs(want) < 1e-12) continue;  // on the surface: either sign
        wrong += std::abs(qm.signed_distance(p) - want) > 1e-12;
      }
  CHECK(wrong == 0);
}

TEST_CASE("inside test agrees with the solid-angle winding number on lines through vertices and edges",
          "[mesh]") {
  for (const char* file : {"icosphere.obj", "bucket.obj", "l_shape.obj"}) {
    BodyDesc d;
    d.shape = ShapeKind::Mesh;
    d.mesh = body_mesh(file);
    const fsi::ShapeQuery q(d);
    const TriangleMesh& m = *d.mesh;
    // Lines parallel to x through every vertex and edge midpoint (in y-z), at several x.
    std::vector<Eigen::Vector2d> lines;
    for (const Vec3& v : m.vertices) lines.emplace_back(v.y(), v.z());
    for (const auto& t : m.triangles)
      for (int j = 0; j < 3; ++j) {
        const Vec3 mid = 0.5 * (m.vertices[t[j]] + m.vertices[t[(j + 1) % 3]]);
        lines.emplace_back(mid.y(), mid.z());
      }
    const Eigen::AlignedBox3d& b = q.bounds();
    int tested = 0, wrong = 0, in = 0;
    for (std::size_t i = 0; i < lines.size(); i += (lines.size() > 600 ? 7 : 1))
      for (double f : {-0.1, 0.13, 0.37, 0.5, 0.71, 0.96, 1.1}) {
        const Vec3 x(b.min().x() + f * b.sizes().x(), lines[i].x(), lines[i].y());
        const double sd = q.signed_distance(x);
        if (std::abs(sd) < 1e-9) continue;  // on the surface
        const double w = winding_number(m, x);
        ++tested;
        in += w > 0.5;
        wrong += (sd < 0.0) != (w > 0.5);
      }
    INFO(file << ": " << tested << " points, " << in << " inside");
    CHECK(tested > 300);
    CHECK(in > 30);
    CHECK(wrong == 0);
  }
}

namespace {

struct Drop {
  rigid::RigidWorld world{Vec3(0, 0, -9.81)};
  rigid::BodyId body;
  void floor() {
    BodyDesc f;
    f.name = "floor";
    f.motion = rigid::Motion::Static;
    f.half_extents = Vec3(0.5, 0.5, 0.05);
    f.position = Vec3(0, 0, -0.05);  // top at z = 0
    world.add_body(f);
  }
};

}  // namespace

TEST_CASE("a dynamic mesh cube and a convex-hull L come to rest on a static box at their height",
          "[mesh][rigid]") {
  SECTION("mesh cube (GImpact)") {
    Drop s;
    s.floor();
    BodyDesc d;
    d.name = "mesh cube";
    d.shape = ShapeKind::Mesh;
    d.mesh = body_mesh("cube.obj");
    d.density = 500.0;
    d.position = Vec3(0, 0, 0.08);
    const auto b = s.world.add_body(d);
    CHECK(s.world.mass(b) == Approx(0.5).epsilon(1e-12));
    for (int i = 0; i < 1500; ++i) s.world.step(1e-3);
    const auto st = s.world.state(b);
    const double margin = 0.001;  // 1% of 0.1 m: the triangles collide this far out
    INFO("rests at z = " << st.position.z() << " m (0.05 + margin " << margin << ")");
    CHECK(st.position.z() == Approx(0.05 + margin).margin(0.3 * margin));
    CHECK(st.velocity.norm() < 1e-3);
    CHECK(std::abs(st.orientation.angularDistance(rigid::Quat::Identity())) < 1e-2);
  }
  SECTION("convex hull of the L, placed as in its file") {
    Drop s;
    s.floor();
    const rigid::BodyFrameMesh bf = rigid::to_body_frame(rigid::convex_hull(rigid::load_mesh(dir + "/l_shape.obj")));
    BodyDesc d;
    d.name = "hull";
    d.shape = ShapeKind::ConvexHull;
    d.mesh = bf.mesh;
    d.density = 800.0;
    Eigen::Isometry3d X_WM = Eigen::Isometry3d::Identity();
    X_WM.translation() = Vec3(0, 0, 0.03);  // the L's bottom face 3 cm above the floor
    rigid::place_file_frame(d, X_WM, bf.X_MB);
    const auto b = s.world.add_body(d);
    for (int i = 0; i < 1500; ++i) s.world.step(1e-3);
    const auto st = s.world.state(b);
    Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
    X_WB.linear() = st.orientation.toRotationMatrix();
    X_WB.translation() = st.position;
    const Eigen::Isometry3d X_WM_rest = X_WB * bf.X_MB.inverse();
    INFO("file frame at rest: origin " << X_WM_rest.translation().transpose() << " m");
    // The hull is shrunk by the margin for Bullet, which adds it back: its faces are the hull's.
    CHECK(std::abs(X_WM_rest.translation().z()) < 3e-4);
    CHECK((X_WM_rest.linear().col(2) - Vec3::UnitZ()).norm() < 1e-3);  // upright (it may turn about z)
    CHECK(st.velocity.norm() < 1e-3);
  }
  SECTION("a sphere in the static bucket rests on the cavity floor") {
    Drop s;
    BodyDesc bucket;
    bucket.name = "bucket";
    bucket.shape = ShapeKind::Mesh;
    bucket.motion = rigid::Motion::Static;
    const rigid::BodyFrameMesh bf = rigid::to_body_frame(rigid::load_mesh(dir + "/bucket.obj"));
    bucket.mesh = bf.mesh;
    rigid::place_file_frame(bucket, Eigen::Isometry3d::Identity(), bf.X_MB);  // bottom on z = 0
    s.world.add_body(bucket);
    BodyDesc ball;
    ball.shape = ShapeKind::Sphere;
    ball.radius = 0.02;
    ball.density = 1000.0;
    ball.position = Vec3(0.01, -0.01, 0.09);
    const auto b = s.world.add_body(ball);
    for (int i = 0; i < 1500; ++i) s.world.step(1e-3);
    const auto st = s.world.state(b);
    // Bullet's sphere-triangle contact ignores the mesh's margin: the sphere touches the floor.
    INFO("rests at " << st.position.transpose() << " m");
    CHECK(st.position.z() == Approx(0.02 + 0.02).margin(3e-4));
    CHECK(st.velocity.norm() < 1e-3);
  }
}

TEST_CASE("a mesh body in an attached world collides through the user's dispatcher", "[mesh][rigid]") {
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher(&config);
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btDiscreteDynamicsWorld user_world(&dispatcher, &broadphase, &solver, &config);
  user_world.setGravity(btVector3(0, 0, -9.81));
  double z = 0.0;
  {
    rigid::RigidWorld world(&user_world);
    BodyDesc f;
    f.motion = rigid::Motion::Static;
    f.half_extents = Vec3(0.5, 0.5, 0.05);
    f.position = Vec3(0, 0, -0.05);
    world.add_body(f);
    BodyDesc d;
    d.shape = ShapeKind::Mesh;
    d.mesh = body_mesh("cube.obj");
    d.density = 500.0;
    d.position = Vec3(0, 0, 0.08);
    const auto b = world.add_body(d);  // registers btGImpactCollisionAlgorithm on `dispatcher`
    for (int i = 0; i < 1000; ++i) world.step(1e-3);
    z = world.state(b).position.z();
  }
  INFO("rests at z = " << z << " m");
  CHECK(z == Approx(0.051).margin(3e-4));  // not through the floor
  CHECK(user_world.getNumCollisionObjects() == 0);
}

TEST_CASE("a mesh body in fluid: the same overlap removal and markers as the analytic box", "[mesh][fsi]") {
  const auto run = [](const BodyDesc& d) {
    sph::FluidParams f;
    f.c0 = 5.0;
    sph::SolverSettings st;
    st.dx = 0.01;
    st.domain.lo = Vec3::Zero();
    st.domain.hi = Vec3::Constant(0.2);
    auto fluid = std::make_unique<sph::FluidSystem>(f, st);
    fluid->add_fluid_box(Vec3::Zero(), Vec3::Constant(0.2));
    fsi::World world(std::move(fluid), fsi::WorldDef{});
    const std::size_t before = world.fluid_count();
    fsi::BodyDef def;
    static_cast<BodyDesc&>(def) = d;
    const fsi::BodyId b = world.add_body(def);
    return std::pair{before - world.fluid_count(), world.marker_count(b)};
  };
  BodyDesc box;
  box.name = "box";
  box.density = 500.0;
  box.half_extents = Vec3::Constant(0.05);
  box.position = Vec3::Constant(0.1);
  BodyDesc mesh = box;
  mesh.name = "mesh";
  mesh.shape = ShapeKind::Mesh;
  mesh.mesh = body_mesh("cube.obj");
  const auto [removed_box, markers_box] = run(box);
  const auto [removed_mesh, markers_mesh] = run(mesh);
  CHECK(removed_box == 1000);  // the 10^3 fluid particles of the 0.1 m cube
  CHECK(removed_mesh == removed_box);
  CHECK(markers_mesh == markers_box);
}

TEST_CASE("the mesh module: a path that does not load is named with the reason, and a mesh query loads FCL",
          "[mesh][input]") {
  std::string why;
  const fsi::internal::BvhApi* none =
      fsi::internal::load_bvh_module({"/nonexistent/libsphfsi_mesh_bvh.so", "/etc/hostname"}, why);
  CHECK(none == nullptr);
  CHECK_THAT(why, Catch::Contains("/nonexistent/libsphfsi_mesh_bvh.so: no such file") &&
                      Catch::Contains("/etc/hostname: "));
  // A query loads the module (from this build tree) and FCL with it; its tree answers as the
  // analytic box does (a point 0.02 m above the cube of half-side 0.05 m).
  BodyDesc mesh;
  mesh.shape = ShapeKind::Mesh;
  mesh.mesh = body_mesh("cube.obj");
  const fsi::ShapeQuery q(mesh);
  CHECK(q.signed_distance(Vec3(0.0, 0.0, 0.07)) == Approx(0.02).epsilon(1e-12));
  std::ifstream maps("/proc/self/maps");
  const std::string all((std::istreambuf_iterator<char>(maps)), std::istreambuf_iterator<char>());
  CHECK(all.find(fsi::internal::bvh_module_name()) != std::string::npos);
  CHECK(all.find("libfcl") != std::string::npos);
}

TEST_CASE("bad meshes are refused naming the file and the problem", "[mesh][input]") {
  const auto tmp = temp_dir();
  REQUIRE_THROWS_AS(rigid::load_mesh(dir + "/missing.obj"), rigid::InputError);
  REQUIRE_THROWS_WITH(rigid::load_mesh(dir + "/missing.obj"), Contains("missing.obj") && Contains("no such file"));
  REQUIRE_THROWS_WITH(rigid::load_mesh(dir + "/cube.ply"),
                      Contains("cube.ply") && Contains("unknown extension '.ply' (expected .obj or .stl)"));
  const std::string empty_obj = write_file(tmp, "empty.obj", "");
  REQUIRE_THROWS_WITH(rigid::load_mesh(empty_obj), Contains("empty.obj") && Contains("the file is empty"));
  const std::string empty_stl = write_file(tmp, "empty.stl", "");
  REQUIRE_THROWS_WITH(rigid::load_mesh(empty_stl), Contains("empty.stl") && Contains("the file is empty"));
  const std::string points = write_file(tmp, "points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
  REQUIRE_THROWS_WITH(rigid::load_mesh(points), Contains("points.obj") && Contains("has no triangles"));
  const std::string repeat = write_file(tmp, "repeat.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 2\n");
  REQUIRE_THROWS_WITH(rigid::load_mesh(repeat), Contains("repeat.obj") && Contains("triangle 0 is degenerate"));
  const std::string range = write_file(tmp, "range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
  REQUIRE_THROWS_WITH(rigid::load_mesh(range), Contains("range.obj") && Contains("vertex index 8 (expected 0 to 2)"));
  const std::string stl = write_file(tmp, "bad.stl", "solid x\n facet normal 0 0 1\n outer loop\n vertex 0 0 zero\n");
  REQUIRE_THROWS_WITH(rigid::load_mesh(stl), Contains("bad.stl") && Contains("line 4: expected a number, got 'zero'"));
  REQUIRE_THROWS_WITH(rigid::load_mesh(dir + "/cube.obj", -1.0), Contains("cube.obj") && Contains("scale must be > 0"));

  REQUIRE_THROWS_WITH(rigid::require_closed(rigid::load_mesh(dir + "/cube_open.obj")),
                      Contains("cube_open.obj") && Contains("is not closed: edge (") &&
                          Contains("used by 1 triangle") && Contains("; 4 open edges"));
  TriangleMesh inverted = rigid::load_mesh(dir + "/cube.obj");
  for (auto& t : inverted.triangles) std::swap(t[1], t[2]);
  REQUIRE_THROWS_WITH(rigid::require_closed(inverted), Contains("cube.obj") && Contains("inside out"));

  BodyDesc d;
  d.name = "cup";
  d.shape = ShapeKind::Mesh;
  REQUIRE_THROWS_WITH(rigid::mass_properties(d), Contains("body 'cup' is a Mesh but has no mesh"));
  d.mesh = std::make_shared<const TriangleMesh>(rigid::load_mesh(dir + "/bucket.obj"));  // file frame
  REQUIRE_THROWS_WITH(rigid::mass_properties(d), Contains("body 'cup' Mesh mesh '") && Contains("bucket.obj") &&
                                                     Contains("is not in its body frame") && Contains("to_body_frame"));
  d.mesh = std::make_shared<const TriangleMesh>(rigid::load_mesh(dir + "/cube_open.obj"));
  rigid::RigidWorld world;
  REQUIRE_THROWS_WITH(world.add_body(d), Contains("cube_open.obj") && Contains("not closed"));
  std::filesystem::remove_all(tmp);
}

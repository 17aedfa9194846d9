#include "rigid/mesh.hpp"

#include <LinearMath/btConvexHullComputer.h>
#include <tiny_obj_loader.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <bit>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>

#include "message.hpp"

namespace rigid {

namespace {

using internal::concat;

std::string fmt(const Vec3& v) { return concat("(", v.x(), ", ", v.y(), ", ", v.z(), ")"); }

// A mesh as read from a file, before welding: positions and triangles of indices into them.
struct RawMesh {
  std::vector<Vec3> positions;
  std::vector<std::array<int, 3>> triangles;
};

RawMesh parse_obj(const std::string& path, const std::string& text) {
  tinyobj::ObjReaderConfig config;
  config.triangulate = true;
  config.vertex_color = false;
  tinyobj::ObjReader reader;
  // From the text we read: no material files are looked for.
  if (!reader.ParseFromString(text, "", config)) {
    std::string err = reader.Error();
    while (!err.empty() && (err.back() == '\n' || err.back() == '\r')) err.pop_back();
    throw InputError(concat("mesh '", path, "' is not a readable OBJ file: ", err));
  }
  const tinyobj::attrib_t& attrib = reader.GetAttrib();
  RawMesh raw;
  const std::size_t nv = attrib.vertices.size() / 3;
  raw.positions.reserve(nv);
  for (std::size_t i = 0; i < nv; ++i)
    raw.positions.emplace_back(attrib.vertices[3 * i], attrib.vertices[3 * i + 1],
                               attrib.vertices[3 * i + 2]);
  for (const tinyobj::shape_t& shape : reader.GetShapes()) {
    std::size_t k = 0;
    for (std::size_t f = 0; f < shape.mesh.num_face_vertices.size(); ++f) {
      const int n = shape.mesh.num_face_vertices[f];
      if (n != 3)
        throw InputError(concat("mesh '", path, "': face ", raw.triangles.size() + 1, " of shape '",
                                shape.name, "' has ", n, " vertices (expected a polygon of 3 or more)"));
      std::array<int, 3> t{};
      for (int j = 0; j < 3; ++j) t[j] = shape.mesh.indices[k + j].vertex_index;
      raw.triangles.push_back(t);
      k += 3;
    }
  }
  return raw;
}

bool is_binary_stl(const std::string& bytes) {
  if (bytes.size() < 84) return false;
  std::uint32_t n = 0;
  std::memcpy(&n, bytes.data() + 80, 4);
  return bytes.size() == 84 + 50 * static_cast<std::uint64_t>(n);
}

RawMesh parse_binary_stl(const std::string& bytes) {
  static_assert(std::endian::native == std::endian::little, "binary STL reader assumes little-endian");
  std::uint32_t n = 0;
  std::memcpy(&n, bytes.data() + 80, 4);
  RawMesh raw;
  raw.positions.reserve(3 * std::size_t{n});
  for (std::uint32_t f = 0; f < n; ++f) {
    const char* rec = bytes.data() + 84 + 50 * std::size_t{f};
    std::array<int, 3> t{};
    for (int j = 0; j < 3; ++j) {
      float c[3];
      std::memcpy(c, rec + 12 * (j + 1), 12);  // after the facet normal
      t[j] = static_cast<int>(raw.positions.size());
      raw.positions.emplace_back(c[0], c[1], c[2]);
    }
    raw.triangles.push_back(t);
  }
  return raw;
}

// ASCII STL: solid [name] { facet normal n n n  outer loop  vertex x y z (x3)  endloop
// endfacet }* endsolid [name], possibly several solids. The normals are not used.
class AsciiStlParser {
 public:
  AsciiStlParser(const std::string& path, const std::string& text) : path_(path), text_(text) {}

  RawMesh parse() {
    RawMesh raw;
    std::string tok = next();
    if (tok != "solid") fail("'solid'", tok);
    skip_line();  // the solid's name
    while (true) {
      tok = next();
      if (tok == "facet") {
        expect("normal");
        for (int k = 0; k < 3; ++k) number();
        expect("outer");
        expect("loop");
        std::array<int, 3> t{};
        for (int j = 0; j < 3; ++j) {
          expect("vertex");
          Vec3 p;
          for (int k = 0; k < 3; ++k) p[k] = number();
          t[j] = static_cast<int>(raw.positions.size());
          raw.positions.push_back(p);
        }
        tok = next();
        if (tok != "endloop") fail("'endloop' (a facet has 3 vertices)", tok);
        expect("endfacet");
        raw.triangles.push_back(t);
      } else if (tok == "endsolid") {
        skip_line();
        tok = next();
        if (tok.empty()) return raw;
        if (tok != "solid") fail("'solid' or the end of the file", tok);
        skip_line();
      } else if (tok.empty()) {
        return raw;  // a missing 'endsolid' is tolerated
      } else {
        fail("'facet' or 'endsolid'", tok);
      }
    }
  }

 private:
  [[noreturn]] void fail(const std::string& expected, const std::string& got) const {
    throw InputError(concat("mesh '", path_, "' is not a valid ASCII STL file: line ", line_,
                            ": expected ", expected, ", got ",
                            got.empty() ? std::string("the end of the file") : "'" + got + "'"));
  }
  std::string next() {
    while (pos_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[pos_]))) {
      if (text_[pos_] == '\n') ++line_;
      ++pos_;
    }
    const std::size_t b = pos_;
    while (pos_ < text_.size() && !std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
    return text_.substr(b, pos_ - b);
  }
  void skip_line() {
    while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
  }
  void expect(const char* word) {
    const std::string t = next();
    if (t != word) fail(concat("'", word, "'"), t);
  }
  double number() {
    const std::string t = next();
    double v = 0.0;
    const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (t.empty() || ec != std::errc() || end != t.data() + t.size())
      fail("a number", t);
    return v;
  }

  const std::string& path_;
  const std::string& text_;
  std::size_t pos_ = 0;
  int line_ = 1;
};

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

// The format from the name's extension (".obj" or ".stl"); InputError for another or a bad scale.
std::string check_format(const std::string& path, double scale) {
  if (!(scale > 0.0) || !std::isfinite(scale))
    throw InputError(concat("mesh '", path, "': scale must be > 0 and finite, got ", scale));
  const std::string ext = lower(std::filesystem::path(path).extension().string());
  if (ext != ".obj" && ext != ".stl")
    throw InputError(concat("mesh '", path, "': unknown extension '", ext,
                            "' (expected .obj or .stl)"));
  return ext;
}

}  // namespace

TriangleMesh load_mesh(const std::string& path, double scale) {
  check_format(path, scale);
  std::error_code ec;
  if (!std::filesystem::exists(path, ec))
    throw InputError(concat("mesh '", path, "': no such file"));
  if (!std::filesystem::is_regular_file(path, ec))
    throw InputError(concat("mesh '", path, "' is not a regular file"));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(concat("mesh '", path, "' cannot be opened for reading"));
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw InputError(concat("mesh '", path, "' could not be read"));
  return parse_mesh(bytes, path, scale);
}

TriangleMesh parse_mesh(const std::string& bytes, const std::string& path, double scale) {
  const std::string ext = check_format(path, scale);
  if (bytes.empty())
    throw InputError(concat("mesh '", path, "': the file is empty (expected a triangle mesh)"));

  RawMesh raw;
  if (ext == ".obj") {
    raw = parse_obj(path, bytes);
  } else if (is_binary_stl(bytes)) {
    raw = parse_binary_stl(bytes);
  } else {
    std::size_t b = 0;
    while (b < bytes.size() && std::isspace(static_cast<unsigned char>(bytes[b]))) ++b;
    if (bytes.compare(b, 5, "solid") != 0) {
      std::string binary = concat(bytes.size(), " bytes, shorter than the 84-byte header");
      if (bytes.size() >= 84) {
        std::uint32_t n = 0;
        std::memcpy(&n, bytes.data() + 80, 4);
        binary = concat(bytes.size(), " bytes, expected 84 + 50 n = ", 84 + 50 * std::uint64_t{n},
                        " for the n = ", n, " triangles of its header");
      }
      throw InputError(concat("mesh '", path, "' is neither a binary STL file (", binary,
                              ") nor an ASCII one (starting with 'solid')"));
    }
    raw = AsciiStlParser(path, bytes).parse();
  }

  if (raw.triangles.empty())
    throw InputError(concat("mesh '", path, "' has no triangles (expected a closed triangle mesh)"));
  const int nv = static_cast<int>(raw.positions.size());
  for (int i = 0; i < nv; ++i)
    if (!raw.positions[i].allFinite())
      throw InputError(concat("mesh '", path, "': vertex ", i, " ", fmt(raw.positions[i]),
                              " has a non-finite coordinate"));
  for (std::size_t t = 0; t < raw.triangles.size(); ++t)
    for (int j = 0; j < 3; ++j)
      if (raw.triangles[t][j] < 0 || raw.triangles[t][j] >= nv)
        throw InputError(concat("mesh '", path, "': triangle ", t, " has vertex index ",
                                raw.triangles[t][j], " (expected 0 to ", nv - 1, ")"));

  // Merge vertices at exactly the same position (in the order of first use).
  TriangleMesh m;
  m.source = path;
  std::map<std::array<double, 3>, int> index;
  std::vector<int> remap(nv, -1);
  for (const auto& t : raw.triangles)
    for (int j : t) {
      if (remap[j] >= 0) continue;
      const Vec3& p = raw.positions[j];
      const auto [it, added] = index.try_emplace({p.x(), p.y(), p.z()}, static_cast<int>(m.vertices.size()));
      if (added) m.vertices.push_back(scale * p);
      remap[j] = it->second;
    }
  m.triangles.reserve(raw.triangles.size());
  for (std::size_t t = 0; t < raw.triangles.size(); ++t) {
    const auto& r = raw.triangles[t];
    const std::array<int, 3> w{remap[r[0]], remap[r[1]], remap[r[2]]};
    if (w[0] == w[1] || w[1] == w[2] || w[2] == w[0])
      throw InputError(concat("mesh '", path, "': triangle ", t, " is degenerate: its vertices ",
                              fmt(raw.positions[r[0]]), ", ", fmt(raw.positions[r[1]]), ", ",
                              fmt(raw.positions[r[2]]), " repeat a position (expected three distinct vertices)"));
    m.triangles.push_back(w);
  }
  return m;
}

namespace {

Eigen::AlignedBox3d bounds(const TriangleMesh& m) {
  Eigen::AlignedBox3d b;
  for (const Vec3& v : m.vertices) b.extend(v);
  return b;
}

void require_indices(const TriangleMesh& m) {
  const int nv = static_cast<int>(m.vertices.size());
  if (m.triangles.empty()) throw InputError(concat("mesh '", m.source, "' has no triangles"));
  for (std::size_t t = 0; t < m.triangles.size(); ++t)
    for (int j = 0; j < 3; ++j)
      if (m.triangles[t][j] < 0 || m.triangles[t][j] >= nv)
        throw InputError(concat("mesh '", m.source, "': triangle ", t, " has vertex index ",
                                m.triangles[t][j], " (expected 0 to ", nv - 1, ")"));
}

// Signed volume and the first and second moments of the enclosed solid about the point r:
// the sum over triangles (a, b, c) of the signed tetrahedra (r, a, b, c). For a tetrahedron with
// one vertex at the origin and the others a, b, c (V = a.(b x c)/6):
//   int x dV = V (a + b + c) / 4,   int x x^T dV = V/20 (a a^T + b b^T + c c^T + s s^T), s = a + b + c.
struct Moments {
  double volume = 0.0;
  Vec3 first = Vec3::Zero();
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();
};
Moments moments_about(const TriangleMesh& m, const Vec3& r) {
  Moments mo;
  for (const auto& t : m.triangles) {
    const Vec3 a = m.vertices[t[0]] - r, b = m.vertices[t[1]] - r, c = m.vertices[t[2]] - r;
    const double v = a.dot(b.cross(c)) / 6.0;
    const Vec3 s = a + b + c;
    mo.volume += v;
    mo.first += (v / 4.0) * s;
    mo.second += (v / 20.0) * (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose());
  }
  return mo;
}

}  // namespace

void require_closed(const TriangleMesh& m) {
  require_indices(m);
  // Each directed edge as (low, high, forward?); sorted, an undirected edge is one run.
  struct Use {
    int lo, hi;
    bool forward;
    bool operator<(const Use& o) const {
      return lo != o.lo ? lo < o.lo : hi != o.hi ? hi < o.hi : forward < o.forward;
    }
  };
  std::vector<Use> uses;
  uses.reserve(3 * m.triangles.size());
  for (std::size_t t = 0; t < m.triangles.size(); ++t)
    for (int j = 0; j < 3; ++j) {
      const int a = m.triangles[t][j], b = m.triangles[t][(j + 1) % 3];
      if (a == b)
        throw InputError(concat("mesh '", m.source, "': triangle ", t, " repeats vertex ", a,
                                " (expected three distinct vertices)"));
      uses.push_back(Use{std::min(a, b), std::max(a, b), a < b});
    }
  std::sort(uses.begin(), uses.end());
  std::size_t open = 0, crowded = 0, same_direction = 0;
  std::string first;  // the first offending edge, described
  for (std::size_t i = 0; i < uses.size();) {
    std::size_t j = i;
    int forward = 0;
    while (j < uses.size() && uses[j].lo == uses[i].lo && uses[j].hi == uses[i].hi) forward += uses[j++].forward;
    const std::size_t n = j - i;
    const char* what = nullptr;
    if (n == 1) {
      ++open;
      what = "is used by 1 triangle (an open edge)";
    } else if (n > 2) {
      ++crowded;
      what = "is used by more than 2 triangles";
    } else if (forward != 1) {
      ++same_direction;
      what = "is used twice in the same direction (inconsistent orientation)";
    }
    if (what && first.empty()) {
      const int a = uses[i].lo, b = uses[i].hi;
      first = concat("edge (", a, ", ", b, ") from ", fmt(m.vertices[a]), " to ", fmt(m.vertices[b]), " ",
                     what, ", expected 2 triangles using it in opposite directions");
      if (n > 2) first = concat(first, " (", n, " use it)");
    }
    i = j;
  }
  if (!first.empty())
    throw InputError(concat("mesh '", m.source, "' is not closed: ", first, "; ", open,
                            " open edges, ", crowded, " edges used by more than 2 triangles, ",
                            same_direction, " edges oriented inconsistently"));
  const Eigen::AlignedBox3d box = bounds(m);
  const double volume = moments_about(m, box.center()).volume;
  const double scale = box.sizes().prod();
  if (!(std::abs(volume) > 1e-12 * scale))
    throw InputError(concat("mesh '", m.source, "' encloses no volume (", volume,
                            " m^3, its bounding box ", scale, " m^3): expected a solid"));
  if (volume < 0.0)
    throw InputError(concat("mesh '", m.source, "' is inside out: its enclosed volume is negative (",
                            volume, " m^3), its triangles face inward; reverse the vertex order "
                            "of every triangle (counter-clockwise seen from outside)"));
}

MeshMassProperties mesh_mass_properties(const TriangleMesh& m) {
  require_closed(m);
  // About the centre of the bounding box, for accuracy when the mesh is far from its origin.
  const Vec3 r = bounds(m).center();
  const Moments mo = moments_about(m, r);
  MeshMassProperties p;
  p.volume = mo.volume;
  const Vec3 c = mo.first / mo.volume;  // centre relative to r
  p.centre = r + c;
  const Eigen::Matrix3d C = mo.second / mo.volume - c * c.transpose();  // per unit mass, about the centre
  Eigen::Matrix3d I = C.trace() * Eigen::Matrix3d::Identity() - C;
  I = 0.5 * (I + I.transpose()).eval();
  p.inertia_per_mass = I;

  const double off = std::max({std::abs(I(0, 1)), std::abs(I(0, 2)), std::abs(I(1, 2))});
  if (off <= 1e-12 * I.trace()) {
    p.principal_axes.setIdentity();
    p.principal_moments = I.diagonal();
    return p;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(I);
  const Eigen::Matrix3d E = es.eigenvectors();
  const Vec3 ev = es.eigenvalues();
  // Of the 6 orders of the eigenvectors, with signs making the diagonal positive and the
  // rotation right-handed, the one closest to the mesh's own axes (largest trace).
  std::array<int, 3> perm{0, 1, 2};
  double best = -1e300;
  do {
    Eigen::Matrix3d R;
    for (int k = 0; k < 3; ++k) {
      R.col(k) = E.col(perm[k]);
      if (R(k, k) < 0.0) R.col(k) = -R.col(k);
    }
    if (R.determinant() < 0.0) {
      int w = 0;
      for (int k = 1; k < 3; ++k)
        if (std::abs(R(k, k)) < std::abs(R(w, w))) w = k;
      R.col(w) = -R.col(w);
    }
    if (R.trace() > best) {
      best = R.trace();
      p.principal_axes = R;
      for (int k = 0; k < 3; ++k) p.principal_moments[k] = ev[perm[k]];
    }
  } while (std::next_permutation(perm.begin(), perm.end()));
  return p;
}

BodyFrameMesh to_body_frame(const TriangleMesh& m) {
  const MeshMassProperties p = mesh_mass_properties(m);
  const Eigen::Matrix3d& R_MB = p.principal_axes;
  auto b = std::make_shared<TriangleMesh>();
  b->source = m.source;
  b->triangles = m.triangles;
  b->vertices.reserve(m.vertices.size());
  for (const Vec3& v_M : m.vertices) b->vertices.push_back(R_MB.transpose() * (v_M - p.centre));
  BodyFrameMesh out;
  out.mesh = std::move(b);
  out.X_MB.linear() = R_MB;
  out.X_MB.translation() = p.centre;
  return out;
}

void place_file_frame(BodyDesc& d, const Eigen::Isometry3d& X_WM, const Eigen::Isometry3d& X_MB) {
  const Eigen::Isometry3d X_WB = X_WM * X_MB;
  d.position = X_WB.translation();
  d.orientation = Quat(X_WB.linear()).normalized();
}

TriangleMesh convex_hull(const TriangleMesh& points) {
  const std::size_t n = points.vertices.size();
  const auto flat = [&] {
    return InputError(concat("the convex hull of mesh '", points.source, "' (", n,
                             " points) has no volume: expected at least 4 points not in one plane"));
  };
  if (n < 4) throw flat();
  for (std::size_t i = 0; i < n; ++i)
    if (!points.vertices[i].allFinite())
      throw InputError(concat("mesh '", points.source, "': vertex ", i, " ", fmt(points.vertices[i]),
                              " has a non-finite coordinate"));
  static_assert(sizeof(Vec3) == 3 * sizeof(double), "Vec3 must be three packed doubles");
  btConvexHullComputer hc;
  hc.compute(points.vertices.data()->data(), static_cast<int>(sizeof(Vec3)), static_cast<int>(n), 0.0, 0.0);
  if (hc.faces.size() < 4) throw flat();
  TriangleMesh h;
  h.source = points.source;
  // Hull vertices are the input points themselves (btConvexHullComputer quantises internally,
  // so its own coordinates are not used).
  std::vector<int> index(hc.vertices.size(), -1);
  const auto vertex = [&](int v) {
    if (index[v] < 0) {
      index[v] = static_cast<int>(h.vertices.size());
      h.vertices.push_back(points.vertices[hc.original_vertex_index[v]]);
    }
    return index[v];
  };
  for (int f = 0; f < hc.faces.size(); ++f) {
    const btConvexHullComputer::Edge* e0 = &hc.edges[hc.faces[f]];
    std::vector<int> poly;
    const btConvexHullComputer::Edge* e = e0;
    do {
      poly.push_back(vertex(e->getSourceVertex()));
      e = e->getNextEdgeOfFace();
    } while (e != e0);
    for (std::size_t k = 1; k + 1 < poly.size(); ++k) h.triangles.push_back({poly[0], poly[k], poly[k + 1]});
  }
  const Eigen::AlignedBox3d box = bounds(h);
  const double volume = moments_about(h, box.center()).volume;
  if (!(std::abs(volume) > 1e-12 * box.sizes().prod())) throw flat();
  if (volume < 0.0)
    for (auto& t : h.triangles) std::swap(t[1], t[2]);
  return h;
}

}  // namespace rigid

// VTK XML files (particles as .vtu, surfaces as .vtp, both encodings), their reader, and the
// ParaView .pvd series.
#include <cmath>
#include <cstring>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "fsi/output.hpp"
#include "output_internal.hpp"

namespace fsi {

namespace {

// --- binary blocks ---

std::size_t type_size(const std::string& t) {
  if (t == "Float64" || t == "Int64" || t == "UInt64") return 8;
  if (t == "Int32") return 4;
  if (t == "UInt8") return 1;
  throw IoError("VTK type " + t + " is not one this writer uses");
}

std::string bytes_of(const VtkArray& a) {
  const std::size_t n = a.size(), s = type_size(a.type);
  std::string out(n * s, '\0');
  for (std::size_t i = 0; i < n; ++i) {
    char* p = out.data() + i * s;
    if (a.type == "Float64") {
      std::memcpy(p, &a.real[i], 8);
    } else if (a.type == "Int64") {
      std::memcpy(p, &a.integer[i], 8);
    } else if (a.type == "Int32") {
      const auto v = static_cast<std::int32_t>(a.integer[i]);
      std::memcpy(p, &v, 4);
    } else {
      const auto v = static_cast<std::uint8_t>(a.integer[i]);
      std::memcpy(p, &v, 1);
    }
  }
  return out;
}

void from_bytes(VtkArray& a, const char* p, std::size_t nbytes) {
  const std::size_t s = type_size(a.type), n = nbytes / s;
  for (std::size_t i = 0; i < n; ++i, p += s) {
    if (a.type == "Float64") {
      double v;
      std::memcpy(&v, p, 8);
      a.real.push_back(v);
    } else if (a.type == "Int64") {
      std::int64_t v;
      std::memcpy(&v, p, 8);
      a.integer.push_back(v);
    } else if (a.type == "Int32") {
      std::int32_t v;
      std::memcpy(&v, p, 4);
      a.integer.push_back(v);
    } else {
      std::uint8_t v;
      std::memcpy(&v, p, 1);
      a.integer.push_back(v);
    }
  }
}

const char kB64[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

std::string base64(const std::string& in) {
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const unsigned v = (std::uint8_t(in[i]) << 16) | (std::uint8_t(in[i + 1]) << 8) | std::uint8_t(in[i + 2]);
    out += kB64[v >> 18];
    out += kB64[(v >> 12) & 63];
    out += kB64[(v >> 6) & 63];
    out += kB64[v & 63];
  }
  if (i < in.size()) {
    unsigned v = std::uint8_t(in[i]) << 16;
    if (i + 1 < in.size()) v |= std::uint8_t(in[i + 1]) << 8;
    out += kB64[v >> 18];
    out += kB64[(v >> 12) & 63];
    out += i + 1 < in.size() ? kB64[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

std::string unbase64(const std::string& in) {
  std::string out;
  unsigned acc = 0;
  int bits = 0;
  for (char c : in) {
    const char* p = std::strchr(kB64, c);
    if (c == '=' || c == '\0' || !p) continue;  // padding and whitespace
    acc = (acc << 6) | static_cast<unsigned>(p - kB64);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out += static_cast<char>((acc >> bits) & 0xff);
    }
  }
  return out;
}

std::string with_header(const std::string& data) {
  const std::uint64_t n = data.size();
  std::string block(8, '\0');
  std::memcpy(block.data(), &n, 8);
  return block + data;
}

// Collects the data arrays of one file: their XML tags and, for appended data, the bytes.
class VtkBody {
 public:
  explicit VtkBody(VtkEncoding e) : e_(e) {}
  std::string array(const std::string& name, const std::string& type, int components,
                    const std::string& bytes) {
    std::ostringstream os;
    os << "<DataArray type=\"" << type << "\" Name=\"" << name << "\" NumberOfComponents=\""
       << components << "\" format=\"" << (e_ == VtkEncoding::Raw ? "appended" : "binary") << "\"";
    if (e_ == VtkEncoding::Raw) {
      os << " offset=\"" << appended_.size() << "\"/>\n";
      appended_ += with_header(bytes);
    } else {
      os << ">\n" << base64(with_header(bytes)) << "\n</DataArray>\n";
    }
    return os.str();
  }
  std::string array(const VtkArray& a) { return array(a.name, a.type, a.components, bytes_of(a)); }
  std::string tail() const {
    if (e_ != VtkEncoding::Raw) return "</VTKFile>\n";
    return "<AppendedData encoding=\"raw\">\n_" + appended_ + "\n</AppendedData>\n</VTKFile>\n";
  }

 private:
  VtkEncoding e_;
  std::string appended_;
};

VtkArray points_array(const std::vector<Vec3>& pts) {
  VtkArray a{"Points", "Float64", 3, {}, {}};
  a.real.reserve(3 * pts.size());
  for (const Vec3& p : pts) a.real.insert(a.real.end(), {p.x(), p.y(), p.z()});
  return a;
}

std::string data_section(VtkBody& body, const char* tag, const std::vector<VtkArray>& arrays) {
  std::string s = std::string("<") + tag + ">\n";
  for (const VtkArray& a : arrays) s += body.array(a);
  return s + "</" + tag + ">\n";
}

VtkArray ints(const std::string& name, const std::string& type, std::vector<std::int64_t> v) {
  VtkArray a{name, type, 1, {}, std::move(v)};
  return a;
}

void write_vtk(const std::string& path, const VtkData& d, VtkEncoding e, bool poly) {
  VtkBody body(e);
  std::ostringstream os;
  const std::size_t n = d.points.size();
  const std::size_t cells = poly ? d.offsets.size() : n;
  os << "<?xml version=\"1.0\"?>\n<VTKFile type=\"" << (poly ? "PolyData" : "UnstructuredGrid")
     << "\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n<"
     << (poly ? "PolyData" : "UnstructuredGrid") << ">\n<Piece NumberOfPoints=\"" << n << "\" ";
  if (poly) os << "NumberOfVerts=\"0\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"" << cells << "\">\n";
  else os << "NumberOfCells=\"" << cells << "\">\n";
  os << data_section(body, "PointData", d.point_data);
  os << data_section(body, "CellData", d.cell_data);
  os << "<Points>\n" << body.array(points_array(d.points)) << "</Points>\n";
  if (poly) {
    os << "<Polys>\n" << body.array(ints("connectivity", "Int64", d.connectivity))
       << body.array(ints("offsets", "Int64", d.offsets)) << "</Polys>\n";
  } else {
    std::vector<std::int64_t> conn(n), off(n), types(n, 1);  // VTK_VERTEX
    for (std::size_t i = 0; i < n; ++i) conn[i] = static_cast<std::int64_t>(i), off[i] = static_cast<std::int64_t>(i + 1);
    os << "<Cells>\n" << body.array(ints("connectivity", "Int64", conn))
       << body.array(ints("offsets", "Int64", off)) << body.array(ints("types", "UInt8", types))
       << "</Cells>\n";
  }
  os << "</Piece>\n</" << (poly ? "PolyData" : "UnstructuredGrid") << ">\n" << body.tail();
  write_file_atomically(path, os.str());
}

std::string attribute(const std::string& tag, const std::string& name) {
  const std::string key = " " + name + "=\"";
  const std::size_t a = tag.find(key);
  if (a == std::string::npos) return "";
  const std::size_t b = tag.find('"', a + key.size());
  return tag.substr(a + key.size(), b - a - key.size());
}

}  // namespace

const VtkArray* VtkData::point_array(const std::string& name) const {
  for (const VtkArray& a : point_data)
    if (a.name == name) return &a;
  return nullptr;
}
const VtkArray* VtkData::cell_array(const std::string& name) const {
  for (const VtkArray& a : cell_data)
    if (a.name == name) return &a;
  return nullptr;
}

void write_vtu(const std::string& path, const VtkData& d, VtkEncoding e) { write_vtk(path, d, e, false); }

void write_pvtu(const std::string& path, const VtkData& like, const std::vector<std::string>& pieces) {
  std::ostringstream x;
  x << "<?xml version=\"1.0\"?>\n"
    << "<VTKFile type=\"PUnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
    << "  <PUnstructuredGrid GhostLevel=\"0\">\n    <PPointData>\n";
  for (const VtkArray& a : like.point_data)
    x << "      <PDataArray type=\"" << a.type << "\" Name=\"" << a.name << "\" NumberOfComponents=\""
      << a.components << "\"/>\n";
  x << "    </PPointData>\n    <PPoints>\n      <PDataArray type=\"Float64\" NumberOfComponents=\"3\"/>\n"
    << "    </PPoints>\n";
  for (const std::string& p : pieces) x << "    <Piece Source=\"" << p << "\"/>\n";
  x << "  </PUnstructuredGrid>\n</VTKFile>\n";
  write_file_atomically(path, x.str());
}
void write_vtp(const std::string& path, const VtkData& d, VtkEncoding e) { write_vtk(path, d, e, true); }

VtkData read_vtk(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("cannot read " + path);
  std::ostringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  // Appended data starts after the '_' that follows <AppendedData ...>.
  std::size_t base = std::string::npos;
  const std::size_t app = text.find("<AppendedData");
  if (app != std::string::npos) base = text.find('_', app) + 1;
  const std::string xml = text.substr(0, app);
  VtkData d;
  std::string section;
  for (std::size_t pos = 0; (pos = xml.find('<', pos)) != std::string::npos;) {
    const std::size_t end = xml.find('>', pos);
    const std::string tag = xml.substr(pos, end - pos + 1);
    pos = end;
    for (const char* s : {"PointData", "CellData", "Points", "Cells", "Polys"})
      if (tag.rfind(std::string("<") + s, 0) == 0 && (tag[std::strlen(s) + 1] == '>' || tag[std::strlen(s) + 1] == ' '))
        section = s;
    if (tag.rfind("<DataArray", 0) != 0) continue;
    VtkArray a;
    a.name = attribute(tag, "Name");
    a.type = attribute(tag, "type");
    const std::string nc = attribute(tag, "NumberOfComponents");
    a.components = nc.empty() ? 1 : std::stoi(nc);
    const std::string format = attribute(tag, "format");
    std::string block;
    if (format == "appended") {
      if (base == std::string::npos) throw IoError(path + ": appended array without AppendedData");
      const std::size_t off = base + std::stoull(attribute(tag, "offset"));
      std::uint64_t nbytes;
      std::memcpy(&nbytes, text.data() + off, 8);
      block = text.substr(off + 8, nbytes);
    } else if (format == "binary") {
      const std::size_t close = xml.find("</DataArray>", end);
      const std::string raw = unbase64(xml.substr(end + 1, close - end - 1));
      std::uint64_t nbytes;
      std::memcpy(&nbytes, raw.data(), 8);
      block = raw.substr(8, nbytes);
    } else {
      throw IoError(path + ": DataArray format '" + format + "' is not read here");
    }
    from_bytes(a, block.data(), block.size());
    if (section == "PointData") d.point_data.push_back(a);
    else if (section == "CellData") d.cell_data.push_back(a);
    else if (section == "Points") {
      for (std::size_t i = 0; i + 2 < a.real.size(); i += 3) d.points.emplace_back(a.real[i], a.real[i + 1], a.real[i + 2]);
    } else if (section == "Polys" || section == "Cells") {
      if (a.name == "connectivity") d.connectivity = a.integer;
      if (a.name == "offsets") d.offsets = a.integer;
    }
  }
  if (xml.find("UnstructuredGrid") != std::string::npos) d.connectivity.clear(), d.offsets.clear();
  return d;
}

// --- what is written ---

namespace {

VtkArray real_array(const std::string& name, int components) { return VtkArray{name, "Float64", components, {}, {}}; }
VtkArray int_array(const std::string& name, const std::string& type) { return VtkArray{name, type, 1, {}, {}}; }

VtkData particles_vtk(const World& world, bool markers) {
  const auto& ps = world.fluid_system().particles();
  VtkData d;
  VtkArray vel = real_array("velocity", 3), p = real_array("pressure", 1), rho = real_array("density", 1);
  VtkArray id = int_array("id", "Int64"), group = int_array("group", "Int32"), body = int_array("body", "Int32");
  const sph::FluidSystem& fl = world.fluid_system();
  for (std::size_t i = 0; i < ps.size(); ++i) {
    if (sph::is_marker(ps.kind[i]) != markers || !fl.owned(i)) continue;  // ghosts: their owner writes them
    d.points.push_back(ps.pos[i]);
    vel.real.insert(vel.real.end(), {ps.vel[i].x(), ps.vel[i].y(), ps.vel[i].z()});
    p.real.push_back(ps.p[i]);
    rho.real.push_back(ps.rho[i]);
    id.integer.push_back(ps.id[i]);
    if (markers) {
      group.integer.push_back(ps.group[i]);
      const BodyId b = world.body_of_group(ps.group[i]);
      body.integer.push_back(b.valid() ? static_cast<std::int64_t>(b.index) : -1);
    }
  }
  d.point_data = {vel, p, rho, id};
  if (markers) {
    d.point_data.push_back(group);
    d.point_data.push_back(body);
  }
  return d;
}

// A surface of revolution about z through the profile points (r, z); r = 0 ends are poles.
Surface lathe(const std::vector<std::pair<double, double>>& profile, int segments) {
  Surface s;
  std::vector<std::vector<std::int64_t>> rings;
  for (const auto& [r, z] : profile) {
    std::vector<std::int64_t> ring;
    const int n = r > 0.0 ? segments : 1;
    for (int k = 0; k < n; ++k) {
      const double a = 2.0 * std::numbers::pi * k / segments;
      ring.push_back(static_cast<std::int64_t>(s.vertices.size()));
      s.vertices.emplace_back(r * std::cos(a), r * std::sin(a), z);
    }
    rings.push_back(ring);
  }
  for (std::size_t q = 0; q + 1 < rings.size(); ++q) {
    const auto& A = rings[q];
    const auto& B = rings[q + 1];
    for (int k = 0; k < segments; ++k) {
      const int k1 = (k + 1) % segments;
      if (A.size() == 1 && B.size() == 1) continue;
      if (A.size() == 1) s.polygons.push_back({A[0], B[k1], B[k]});
      else if (B.size() == 1) s.polygons.push_back({A[k], A[k1], B[0]});
      else s.polygons.push_back({A[k], A[k1], B[k1], B[k]});
    }
  }
  return s;
}

}  // namespace

Surface tessellate(const rigid::BodyDesc& d, int segments) {
  switch (d.shape) {
    case rigid::ShapeKind::Box: {
      Surface s;
      const Vec3& e = d.half_extents;
      for (int k = 0; k < 8; ++k)
        s.vertices.emplace_back((k & 1 ? 1 : -1) * e.x(), (k & 2 ? 1 : -1) * e.y(), (k & 4 ? 1 : -1) * e.z());
      s.polygons = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
      return s;
    }
    case rigid::ShapeKind::Sphere:
    case rigid::ShapeKind::Capsule: {
      const double r = d.radius, h = d.shape == rigid::ShapeKind::Capsule ? d.half_height : 0.0;
      std::vector<std::pair<double, double>> prof;
      const int n = segments / 2;
      for (int k = 0; k <= n; ++k) {  // lower hemisphere, pole first
        const double a = -0.5 * std::numbers::pi + 0.5 * std::numbers::pi * k / n;
        prof.emplace_back(k == 0 ? 0.0 : k == n ? r : r * std::cos(a), -h + r * std::sin(a));
      }
      for (int k = h > 0.0 ? 0 : 1; k <= n; ++k) {  // upper hemisphere
        const double a = 0.5 * std::numbers::pi * k / n;
        prof.emplace_back(k == n ? 0.0 : r * std::cos(a), h + r * std::sin(a));
      }
      return lathe(prof, segments);
    }
    case rigid::ShapeKind::Cylinder:
      return lathe({{0.0, -d.half_height}, {d.radius, -d.half_height}, {d.radius, d.half_height},
                    {0.0, d.half_height}},
                   segments);    case rigid::ShapeKind::ConvexHull:  // the mesh given for a hull is the hull (scene files)
    case rigid::ShapeKind::Mesh: {
      Surface s;
      s.vertices = d.mesh->vertices;
      for (const auto& t : d.mesh->triangles) s.polygons.push_back({t[0], t[1], t[2]});
      return s;
    }
  }
  return {};
}

VtkData fluid_vtk(const World& world) { return particles_vtk(world, false); }
VtkData markers_vtk(const World& world) { return particles_vtk(world, true); }

VtkData bodies_vtk(const World& world) {
  VtkData d;
  VtkArray body = int_array("body", "Int32"), vel = real_array("velocity", 3);
  for (int i = 0; i < world.body_count(); ++i) {
    const Surface s = tessellate(world.shape(world.body(i)));
    const BodyState st = world.body_state(world.body(i));
    const Eigen::Matrix3d R = st.orientation.toRotationMatrix();
    const std::int64_t first = static_cast<std::int64_t>(d.points.size());
    for (const Vec3& v : s.vertices) {
      const Vec3 r_W = R * v;
      d.points.push_back(st.position + r_W);
      const Vec3 u = st.velocity + st.angular_velocity.cross(r_W);
      vel.real.insert(vel.real.end(), {u.x(), u.y(), u.z()});
    }
    for (const auto& poly : s.polygons) {
      for (std::int64_t k : poly) d.connectivity.push_back(first + k);
      d.offsets.push_back(static_cast<std::int64_t>(d.connectivity.size()));
      body.integer.push_back(i);
    }
  }
  d.point_data = {vel};
  d.cell_data = {body};
  return d;
}

void PvdSeries::add(double time, const std::string& file) {
  entries_.emplace_back(time, file);
  write();
}

void PvdSeries::restore(std::vector<std::pair<double, std::string>> entries) {
  entries_ = std::move(entries);
  if (!entries_.empty()) write();
}

void PvdSeries::write() const {
  std::ostringstream os;
  os << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n<Collection>\n";
  for (const auto& [t, f] : entries_)
    os << "<DataSet timestep=\"" << shortest_text(t) << "\" group=\"\" part=\"0\" file=\"" << f << "\"/>\n";
  os << "</Collection>\n</VTKFile>\n";
  write_file_atomically(path_, os.str());
}

}  // namespace fsi

// Output: VTK files read back give the written data; bodies.csv and probes.csv have the
// documented columns and values consistent with the state; a run stopped early leaves readable
// output.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "fsi/bce_sampling.hpp"
#include "fsi/output.hpp"
#include "fsi/scene.hpp"
#include "fsi/world.hpp"

using Catch::Contains;
using fsi::Json;
using fsi::Vec3;
namespace fs = std::filesystem;

namespace {

std::string temp_dir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("sphfsi_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p.string();
}

std::vector<std::vector<std::string>> read_csv(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> row;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) row.push_back(cell);
    rows.push_back(row);
  }
  return rows;
}

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Water at rest, depth H = 0.1 m, in a quasi-2D tank; a floating box when `box`.
fsi::Scene tank_scene(bool box) {
  Json j = Json::parse(R"({
    "fluid": {"sound_speed": 10},
    "solver": {"spacing": 0.01, "artificial_viscosity": 0.1},
    "threads": 1,
    "domain": {"periodic": [false, true, false]},
    "fluid_blocks": [{"name": "water", "lo": [0, 0, 0], "hi": [0.2, 0.06, 0.1]}],
    "walls": [{"type": "tank", "lo": [0, 0, 0], "hi": [0.2, 0.06, 0.15]}],
    "probes": [
      {"name": "p_mid", "type": "point", "position": [0.05, 0.03, 0.05]},
      {"name": "p_low", "type": "point", "position": [0.05, 0.03, 0.025]},
      {"name": "surface", "type": "elevation", "position": [0.05, 0.03, 0]},
      {"name": "right", "type": "front", "axis": "+x"},
      {"name": "left", "type": "front", "axis": "-x", "hi": [1, 1, 0.05]}
    ]
  })");
  if (box)
    j["bodies"] = Json::parse(R"([{"name": "box", "shape": "box", "half_extents": [0.02, 0.03, 0.02],
        "density": 500, "position": [0.15, 0.03, 0.1], "linear_factor": [1, 0, 1], "angular_factor": [0, 1, 0],
        "angular_velocity": [0, 0.5, 0], "velocity": [0.05, 0, 0]}])");
  return fsi::parse_scene(j);
}

// The index of the body whose markers form group g, -1 for a wall (the markers file's "body").
std::int64_t body_index(const fsi::World& sim, int g) {
  const fsi::BodyId b = sim.body_of_group(g);
  return b.valid() ? static_cast<std::int64_t>(b.index) : -1;
}

void check_same_particles(const fsi::VtkData& d, const fsi::World& sim, bool markers) {
  const auto& ps = sim.fluid_system().particles();
  const auto* vel = d.point_array("velocity");
  const auto* p = d.point_array("pressure");
  const auto* rho = d.point_array("density");
  const auto* id = d.point_array("id");
  REQUIRE(vel);
  REQUIRE(p);
  REQUIRE(rho);
  REQUIRE(id);
  CHECK(vel->components == 3);
  const auto* group = d.point_array("group");
  const auto* body = d.point_array("body");
  if (markers) {
    REQUIRE(group);
    REQUIRE(body);
  }
  std::size_t k = 0, differing = 0;
  for (std::size_t i = 0; i < ps.size(); ++i) {
    if (sph::is_marker(ps.kind[i]) != markers) continue;
    REQUIRE(k < d.points.size());
    bool same = d.points[k] == ps.pos[i] && Vec3(vel->real[3 * k], vel->real[3 * k + 1], vel->real[3 * k + 2]) == ps.vel[i] &&
                p->real[k] == ps.p[i] && rho->real[k] == ps.rho[i] && id->integer[k] == ps.id[i];
    if (markers)
      same = same && group->integer[k] == ps.group[i] && body->integer[k] == body_index(sim, ps.group[i]);
    differing += !same;
    ++k;
  }
  CHECK(k == d.points.size());
  CHECK(differing == 0);
}

}  // namespace

TEST_CASE(".vtu files read back give the particle data, bit for bit", "[output]") {
  const fsi::Scene scene = tank_scene(true);
  fsi::World sim = fsi::build_world(scene);
  for (int k = 0; k < 5; ++k) sim.step();
  const std::string dir = temp_dir("vtu");
  for (auto enc : {fsi::VtkEncoding::Raw, fsi::VtkEncoding::Base64}) {
    DYNAMIC_SECTION((enc == fsi::VtkEncoding::Raw ? "appended raw" : "inline base64")) {
      fsi::write_vtu(dir + "/f.vtu", fsi::fluid_vtk(sim), enc);
      fsi::write_vtu(dir + "/m.vtu", fsi::markers_vtk(sim), enc);
      const fsi::VtkData f = fsi::read_vtk(dir + "/f.vtu");
      CHECK(f.points.size() == sim.fluid_system().fluid_count());
      check_same_particles(f, sim, false);
      const fsi::VtkData m = fsi::read_vtk(dir + "/m.vtu");
      CHECK(m.points.size() == sim.fluid_system().marker_count());
      check_same_particles(m, sim, true);
      // The box's markers carry its body index 0, the tank's -1.
      const auto* body = m.point_array("body");
      const auto boxed = std::count(body->integer.begin(), body->integer.end(), 0);
      CHECK(static_cast<std::size_t>(boxed) == sim.marker_count(sim.body(0)));
      CHECK(!fs::exists(dir + "/f.vtu.tmp"));
    }
  }
  fs::remove_all(dir);
}

TEST_CASE("body surfaces are the shapes, posed", "[output]") {
  for (auto shape : {rigid::ShapeKind::Box, rigid::ShapeKind::Sphere, rigid::ShapeKind::Cylinder, rigid::ShapeKind::Capsule}) {
    rigid::BodyDesc d;
    d.shape = shape;
    d.half_extents = Vec3(0.1, 0.2, 0.3);
    d.radius = 0.1;
    d.half_height = 0.2;
    const fsi::Surface s = fsi::tessellate(d, 16);
    // Every vertex lies on the surface: signed distance zero (the sampling's own shape function).
    double worst = 0.0;
    for (const Vec3& v : s.vertices) worst = std::max(worst, std::abs(fsi::signed_distance(d, v)));
    CHECK(worst < 1e-12);
    // Closed: every edge is shared by exactly two polygons, in opposite directions.
    std::map<std::pair<std::int64_t, std::int64_t>, int> edges;
    for (const auto& poly : s.polygons)
      for (std::size_t k = 0; k < poly.size(); ++k) ++edges[{poly[k], poly[(k + 1) % poly.size()]}];
    int unmatched = 0;
    for (const auto& [e, n] : edges) unmatched += n != 1 || !edges.count({e.second, e.first});
    CHECK(unmatched == 0);
    // Outward: the signed volume (divergence theorem over fan triangles) is the shape's volume
    // within the faceting error.
    double volume = 0.0;
    for (const auto& poly : s.polygons)
      for (std::size_t k = 1; k + 1 < poly.size(); ++k)
        volume += s.vertices[poly[0]].dot(s.vertices[poly[k]].cross(s.vertices[poly[k + 1]])) / 6.0;
    CHECK(volume == Approx(rigid::mass_properties(d).volume).epsilon(shape == rigid::ShapeKind::Box ? 1e-12 : 0.06));
  }
  // Posed by the body's state in the .vtp.
  const fsi::Scene scene = tank_scene(true);
  fsi::World sim = fsi::build_world(scene);
  for (int k = 0; k < 20; ++k) sim.step();
  const std::string dir = temp_dir("vtp");
  fsi::write_vtp(dir + "/b.vtp", fsi::bodies_vtk(sim), fsi::VtkEncoding::Raw);
  const fsi::VtkData b = fsi::read_vtk(dir + "/b.vtp");
  REQUIRE(b.points.size() == 8);
  CHECK(b.offsets.size() == 6);
  const fsi::BodyState st = sim.body_state(sim.body(0));
  double worst = 0.0;
  for (const Vec3& x : b.points) {
    const Vec3 local = st.orientation.conjugate() * (x - st.position);
    worst = std::max(worst, (local.cwiseAbs() - Vec3(0.02, 0.03, 0.02)).cwiseAbs().maxCoeff());
  }
  CHECK(worst < 1e-12);
  fs::remove_all(dir);
}

TEST_CASE("bodies.csv has the documented columns and the bodies' state", "[output]") {
  const fsi::Scene scene = tank_scene(true);
  fsi::World sim = fsi::build_world(scene);
  const std::string dir = temp_dir("bodies");
  fsi::OutputWriter out(sim, scene.output, dir, &scene);
  out.write_frame();
  for (int k = 0; k < 10; ++k) sim.step();
  out.write_frame();
  const auto rows = read_csv(dir + "/bodies.csv");
  REQUIRE(rows.size() == 3);
  std::string header;
  for (const auto& c : rows[0]) header += (header.empty() ? "" : ",") + c;
  CHECK(header == "time,body,x,y,z,qw,qx,qy,qz,vx,vy,vz,wx,wy,wz,fx,fy,fz,tx,ty,tz");
  const auto& r = rows[2];
  REQUIRE(r.size() == 21);
  const auto v = [&](int k) { return std::stod(r[k]); };
  const fsi::BodyState s = sim.body_state(sim.body(0));
  const Vec3 F = sim.fluid_force(sim.body(0)), T = sim.fluid_torque(sim.body(0));
  // Written at full precision: equal to the bit.
  CHECK(v(0) == sim.time());
  CHECK(r[1] == "box");
  CHECK(Vec3(v(2), v(3), v(4)) == s.position);
  CHECK(s.position == sim.rigid_world().state(sim.rigid_id(sim.body(0))).position);  // Bullet's pose
  CHECK(Eigen::Vector4d(v(5), v(6), v(7), v(8)) == Eigen::Vector4d(s.orientation.w(), s.orientation.x(), s.orientation.y(), s.orientation.z()));
  CHECK(Vec3(v(9), v(10), v(11)) == s.velocity);
  CHECK(Vec3(v(12), v(13), v(14)) == s.angular_velocity);
  CHECK(Vec3(v(15), v(16), v(17)) == F);
  CHECK(Vec3(v(18), v(19), v(20)) == T);
  // And physically sensible: the box sits in the water, the fluid pushes it up by about its
  // displaced weight (half submerged at rest: rho g V / 2 of a 0.04 x 0.06 x 0.04 m box,
  // 0.47 N, while it moves through the surface: within a factor 2 this early).
  CHECK(F.z() > 0.2);
  CHECK(F.z() < 1.0);
  fs::remove_all(dir);
}

TEST_CASE("probes.csv: a point probe in a tank at rest reads rho g (H - z)", "[output]") {
  const fsi::Scene scene = tank_scene(false);
  fsi::World sim = fsi::build_world(scene);
  const std::string dir = temp_dir("probes");
  fsi::OutputWriter out(sim, scene.output, dir, &scene);
  out.write_frame();
  for (int k = 0; k < 150; ++k) sim.step();  // about 0.03 s
  out.write_frame();
  const auto rows = read_csv(dir + "/probes.csv");
  REQUIRE(rows.size() >= 2);
  CHECK(rows[0] == std::vector<std::string>{"time", "probe", "quantity", "value"});
  std::map<std::pair<std::string, std::string>, std::vector<double>> values;  // (probe, quantity) -> per frame
  for (std::size_t k = 1; k < rows.size(); ++k) {
    REQUIRE(rows[k].size() == 4);
    values[{rows[k][1], rows[k][2]}].push_back(std::stod(rows[k][3]));
  }
  // 5 probes: 4 + 4 + 1 + 1 + 1 quantities, 2 frames.
  CHECK(rows.size() == 1 + 2 * 11);
  const double rho_g = 1000.0 * 9.81, H = 0.1, dx = 0.01;
  // At t = 0 the state is exactly hydrostatic: the Shepard interpolation of a linear field on a
  // symmetric lattice is exact to round-off in the interior.
  CHECK(values[{"p_mid", "pressure"}][0] == Approx(rho_g * (H - 0.05)).epsilon(1e-9));
  CHECK(values[{"p_low", "pressure"}][0] == Approx(rho_g * (H - 0.025)).epsilon(1e-9));
  CHECK(std::abs(values[{"p_mid", "vz"}][0]) < 1e-12);
  // The colour function is 1/2 half a spacing... at the free surface: within a tenth of dx.
  CHECK(values[{"surface", "elevation"}][0] == Approx(H).margin(0.1 * dx));
  // Fronts: the outermost particle centres, half a spacing inside the walls.
  CHECK(values[{"right", "front"}][0] == Approx(0.2 - 0.5 * dx).margin(1e-12));
  CHECK(values[{"left", "front"}][0] == Approx(0.5 * dx).margin(1e-12));
  // After 0.03 s of running the fluid is still close to rest: within 5% of rho g H (the
  // acoustic oscillation of the start), and the surface within a quarter spacing.
  CHECK(values[{"p_mid", "pressure"}][1] == Approx(rho_g * (H - 0.05)).margin(0.05 * rho_g * H));
  CHECK(values[{"p_low", "pressure"}][1] == Approx(rho_g * (H - 0.025)).margin(0.05 * rho_g * H));
  CHECK(values[{"surface", "elevation"}][1] == Approx(H).margin(0.25 * dx));
  CHECK(std::abs(values[{"p_mid", "vx"}][1]) < 0.05);
  fs::remove_all(dir);
}

TEST_CASE("a run writes a valid .pvd series and run.json, and a stopped run stays readable", "[output]") {
  fsi::Scene scene = tank_scene(true);
  scene.output.interval = 0.002;
  fsi::World sim = fsi::build_world(scene);
  const std::string dir = temp_dir("run");
  fsi::OutputWriter out(sim, scene.output, dir, &scene);
  std::atomic<bool> stop{false};
  int calls = 0;
  const auto r = fsi::run(sim, out, 1.0, &stop, [&](const fsi::Progress& p) {
    CHECK(p.dt > 0.0);
    if (++calls == 25) stop = true;  // as SIGINT would
  });
  CHECK(r.status == "interrupted");
  CHECK(sim.steps() == 25);  // stopped at the end of the step during which the flag was set
  // Frames at t = 0, every 0.002 s, and the state where it stopped.
  const int expected = 1 + static_cast<int>(std::floor(sim.time() / 0.002 * (1 + 1e-12))) + 1;
  CHECK(out.frames() >= expected - 1);
  CHECK(out.frames() <= expected);
  for (const char* series : {"fluid", "markers", "bodies"}) {
    const std::string pvd = slurp(dir + "/" + series + ".pvd");
    CHECK_THAT(pvd, Contains("<VTKFile type=\"Collection\"") && Contains("</VTKFile>"));
    int listed = 0;
    for (std::size_t pos = 0; (pos = pvd.find("file=\"", pos)) != std::string::npos; ++listed) {
      pos += 6;
      const std::string f = pvd.substr(pos, pvd.find('"', pos) - pos);
      CHECK(fs::exists(dir + "/" + f));
    }
    CHECK(listed == out.frames());
  }
  const Json run = Json::parse(slurp(dir + "/run.json"));
  CHECK(run["status"] == "interrupted");
  CHECK(run["steps"] == 25);
  CHECK(run["particles"]["fluid"] == sim.fluid_system().fluid_count());
  CHECK(run["particles"]["markers"] == sim.fluid_system().marker_count());
  CHECK(run["engine"]["version"] == fsi::engine_version());
  CHECK(run["simulated_time"].get<double>() == sim.time());
  CHECK(fsi::parse_scene(run["scene"]).solver.dx == 0.01);  // the resolved scene reads back
  // The fluid in the walls, looked at with every frame: none in a tank at rest.
  CHECK(run["fluid_in_solids"]["frames_checked"] == out.frames());
  CHECK(run["fluid_in_solids"]["entered_most"] == 0);
  CHECK(run["fluid_in_solids"]["through_most"] == 0);
  CHECK(run["fluid_in_solids"]["deepest"].is_null());
  for (const auto& e : fs::directory_iterator(dir)) CHECK(e.path().extension() != ".tmp");
  fs::remove_all(dir);
}

TEST_CASE("a state that goes bad stops the run with the error, output readable", "[output]") {
  // Fluid thrown upwards at 2 m/s in a domain that ends 5 cm above it.
  Json j = Json::parse(R"({
    "fluid": {"sound_speed": 20}, "solver": {"spacing": 0.01, "out_of_domain": "stop"}, "gravity": [0, 0, 0],
    "domain": {"lo": [-0.1, -0.1, -0.1], "hi": [0.2, 0.2, 0.15]},
    "fluid_blocks": [{"lo": [0, 0, 0], "hi": [0.1, 0.1, 0.1], "velocity": [0, 0, 2]}],
    "output": {"interval": 0.01}, "threads": 1
  })");
  const fsi::Scene scene = fsi::parse_scene(j);
  fsi::World sim = fsi::build_world(scene);
  const std::string dir = temp_dir("bad");
  fsi::OutputWriter out(sim, scene.output, dir, &scene);
  const auto r = fsi::run(sim, out, 1.0, nullptr);
  CHECK(r.status == "failed");
  CHECK_THAT(r.error, Contains("step ") && Contains("(t = ") && Contains("fluid particle") && Contains("left the domain"));
  CHECK(sim.time() < 0.05);
  const Json run = Json::parse(slurp(dir + "/run.json"));
  CHECK(run["status"] == "failed");
  CHECK(run["error"] == r.error);
  const fsi::VtkData first = fsi::read_vtk(dir + "/fluid_000000.vtu");
  CHECK(first.points.size() == 1000);
  CHECK_THAT(slurp(dir + "/fluid.pvd"), Contains("fluid_000000.vtu") && Contains("</VTKFile>"));
  fs::remove_all(dir);
}

TEST_CASE("removed fluid is counted in run.json, and losing too much stops the run", "[output][outflow]") {
  // As above with the default policy: the particles are removed as they leave, until more than
  // 5% of the fluid is gone.
  Json j = Json::parse(R"({
    "fluid": {"sound_speed": 20}, "solver": {"spacing": 0.01}, "gravity": [0, 0, 0],
    "domain": {"lo": [-0.1, -0.1, -0.1], "hi": [0.2, 0.2, 0.15]},
    "fluid_blocks": [{"lo": [0, 0, 0], "hi": [0.1, 0.1, 0.1], "velocity": [0, 0, 2]}],
    "output": {"interval": 0.01}, "threads": 1
  })");
  const fsi::Scene scene = fsi::parse_scene(j);
  fsi::World sim = fsi::build_world(scene);
  const std::string dir = temp_dir("removed");
  fsi::OutputWriter out(sim, scene.output, dir, &scene);
  const auto r = fsi::run(sim, out, 1.0, nullptr);
  CHECK(r.status == "failed");
  CHECK_THAT(r.error, Contains("fluid particles have been removed") && Contains("max_lost_fraction"));
  const Json run = Json::parse(slurp(dir + "/run.json"));
  CHECK(run["fluid_removed"]["total"] == sim.fluid_system().removed_total());
  CHECK(run["fluid_removed"]["out_of_domain"] == sim.fluid_system().removed_total());
  CHECK(run["fluid_removed"]["initial_fluid"] == 1000);
  CHECK(run["particles"]["fluid"].get<std::size_t>() == 1000 - sim.fluid_system().removed_total());
  fs::remove_all(dir);
}

namespace {

// One CSV record split by RFC 4180: quoted fields may hold commas, "" is a quote.
std::vector<std::string> csv_record(const std::string& line) {
  std::vector<std::string> out(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted && c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
      out.back() += '"';
      ++i;
    } else if (c == '"') {
      quoted = !quoted;
    } else if (c == ',' && !quoted) {
      out.emplace_back();
    } else {
      out.back() += c;
    }
  }
  return out;
}

}  // namespace

TEST_CASE("a name with a comma or a quote is quoted in bodies.csv and probes.csv (RFC 4180)", "[output]") {
  fsi::Scene scene = tank_scene(true);
  scene.bodies[0].desc.name = "box, \"big\"";
  fsi::World sim = fsi::build_world(scene);
  const std::string dir = temp_dir("quoted");
  fsi::OutputWriter out(sim, scene.output, dir, &scene);
  sim.step();
  out.write_frame();
  std::ifstream in(dir + "/bodies.csv");
  std::string header, row;
  std::getline(in, header);
  std::getline(in, row);
  CHECK_THAT(row, Contains(",\"box, \"\"big\"\"\","));
  const auto fields = csv_record(row);
  REQUIRE(fields.size() == 21);
  CHECK(fields[1] == "box, \"big\"");
  CHECK(std::stod(fields[2]) == sim.body_state(sim.body(0)).position.x());
  fs::remove_all(dir);
}

TEST_CASE("a body that runs away stops the run naming the body and the step", "[output][state]") {
  fsi::Scene scene = tank_scene(true);
  scene.bodies[0].desc.velocity = Vec3(0, 0, 60);  // m/s: six times the speed of sound
  fsi::World sim = fsi::build_world(scene);
  const std::string dir = temp_dir("runaway");
  fsi::OutputWriter out(sim, scene.output, dir, &scene);
  const auto r = fsi::run(sim, out, 1.0, nullptr);
  CHECK(r.status == "failed");
  CHECK_THAT(r.error, Contains("step 1 (t = 0 s): body 'box' runs away at 59.9") && Contains("x the speed of sound 10 m/s"));
  CHECK(Json::parse(slurp(dir + "/run.json"))["status"] == "failed");
  fs::remove_all(dir);
}

TEST_CASE("an output file that cannot be written fails the run, run.json says why", "[output][io]") {
  const fsi::Scene scene = tank_scene(false);
  fsi::World sim = fsi::build_world(scene);
  const std::string dir = temp_dir("unwritable");
  fsi::OutputWriter out(sim, scene.output, dir, &scene);
  // A directory where the second frame's temporary file would go: the write fails, as a full
  // disk would make it (and whatever the user's permissions, which root ignores).
  fs::create_directories(dir + "/fluid_000001.vtu.tmp");
  const auto r = fsi::run(sim, out, 1.0, nullptr);
  CHECK(r.status == "failed");
  CHECK_THAT(r.error, Contains("cannot write " + dir + "/fluid_000001.vtu.tmp"));
  const Json run = Json::parse(slurp(dir + "/run.json"));
  CHECK(run["status"] == "failed");
  CHECK(run["error"] == r.error);
  // What was written before stays: the first frame, its series index.
  CHECK(fsi::read_vtk(dir + "/fluid_000000.vtu").points.size() == sim.fluid_system().fluid_count());
  CHECK(sim.time() > 0.0);
  fs::remove_all(dir);
}

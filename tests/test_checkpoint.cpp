// Checkpoint and exact restart (fsi/checkpoint.hpp): a run of 2K steps, and the same run
// checkpointed after K steps and continued from the file by a freshly built world, give bitwise
// identical fluid arrays and body rows; damaged files and other versions or scenes are refused.
#include <hdf5.h>

#include <catch2/catch.hpp>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <fstream>
#include <string>
#include <vector>

#include "fsi/checkpoint.hpp"
#include "fsi/output.hpp"
#include "fsi/scene.hpp"

namespace {

namespace fs = std::filesystem;

std::string temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("sphfsi_ckpt_" + name + "_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d.string();
}

fsi::Json scene_json(const std::string& file, const std::vector<std::string>& sets) {
  // Appended, not joined with +: GCC 12 at -O3 flags the rvalue operator+ here with a false
  // -Warray-bounds.
  std::string path = SPHFSI_SCENES_DIR;
  path.append("/").append(file);
  fsi::Json j = fsi::parse_json(fsi::read_text_file(path), file);
  for (const std::string& s : sets) fsi::apply_override(j, s);
  j["threads"] = 1;
  return j;
}

// Every particle array the output and the next step read, as bytes.
std::vector<unsigned char> fluid_bytes(const fsi::World& w) {
  const sph::ParticleSet& p = w.fluid_system().particles();
  std::vector<unsigned char> b;
  const auto put = [&b](const auto& v) {
    const auto* c = reinterpret_cast<const unsigned char*>(v.data());
    b.insert(b.end(), c, c + v.size() * sizeof(v[0]));
  };
  put(p.pos), put(p.vel), put(p.rho), put(p.p), put(p.mass), put(p.id), put(p.acc), put(p.vvis);
  return b;
}

// The bodies.csv row of each body: pose, synchronised velocities, fluid force and torque.
std::vector<double> body_rows(const fsi::World& w) {
  std::vector<double> r{w.time()};
  for (int i = 0; i < w.body_count(); ++i) {
    const fsi::BodyId b = w.body(i);
    const fsi::BodyState s = w.body_state(b);
    const fsi::Vec3 F = w.fluid_force(b), T = w.fluid_torque(b);
    for (double x : {s.position.x(), s.position.y(), s.position.z(), s.orientation.w(), s.orientation.x(),
                     s.orientation.y(), s.orientation.z(), s.velocity.x(), s.velocity.y(), s.velocity.z(),
                     s.angular_velocity.x(), s.angular_velocity.y(), s.angular_velocity.z(), F.x(), F.y(),
                     F.z(), T.x(), T.y(), T.z()})
      r.push_back(x);
  }
  return r;
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

struct Restart {
  int rows = 0, rows_identical = 0;
  bool fluid_identical = false;
  double max_position_difference = 0.0;  // m, over bodies, at the end
  std::int64_t list_builds_after = 0;    // neighbour-list rebuilds after the restart
};

// Runs 2K steps straight, and K steps + checkpoint + K steps in a world built anew.
Restart restart_case(const std::string& name, const fsi::Json& j, int K,
                     const std::function<void(fsi::World&)>& after_read = {}, int restart_threads = 1) {
  const std::string dir = temp_dir(name);
  const std::string path = dir + "/checkpoint_000001.h5";
  const fsi::Scene scene = fsi::parse_scene(j);
  const std::string text = fsi::to_json(scene).dump();

  fsi::World a = fsi::build_world(scene);
  std::vector<std::vector<double>> rows_a;
  for (int k = 0; k < 2 * K; ++k) {
    a.step();
    if (k >= K) rows_a.push_back(body_rows(a));
  }

  std::int64_t builds_at_checkpoint = 0;
  {
    fsi::World b = fsi::build_world(scene);
    for (int k = 0; k < K; ++k) b.step();
    fsi::write_checkpoint(b, path, text, "");
    builds_at_checkpoint = b.fluid_system().list_builds();
  }
  fsi::Json jc = j;
  jc["threads"] = restart_threads;  // not a key of the simulation: results do not depend on it
  const fsi::Scene scene_c = fsi::parse_scene(jc);
  fsi::World c = fsi::build_world(scene_c);
  fsi::read_checkpoint(c, path, fsi::to_json(scene_c).dump());
  if (after_read) after_read(c);
  Restart r;
  for (int k = K; k < 2 * K; ++k) {
    c.step();
    const std::vector<double> row = body_rows(c);
    ++r.rows;
    r.rows_identical += same_bits(row, rows_a[k - K]);
  }
  r.fluid_identical = fluid_bytes(a) == fluid_bytes(c) && a.time() == c.time() && a.steps() == c.steps();
  r.list_builds_after = c.fluid_system().list_builds() - builds_at_checkpoint;
  for (int i = 0; i < a.body_count(); ++i)
    r.max_position_difference = std::max(
        r.max_position_difference, (a.body_state(a.body(i)).position - c.body_state(c.body(i)).position).norm());
  fs::remove_all(dir);
  return r;
}

fsi::Json small_dam_break() {
  return scene_json("dam_break_box.json", {"solver.spacing=0.025"});
}

}  // namespace

TEST_CASE("checkpoint: a dam break with a floating box continues bitwise after a restart", "[checkpoint]") {
  const Restart r = restart_case("dam", small_dam_break(), 120);
  INFO("rows " << r.rows << ", identical " << r.rows_identical << ", body position difference "
               << r.max_position_difference << " m, list builds after the restart " << r.list_builds_after);
  CHECK(r.list_builds_after > 0);
  CHECK(r.fluid_identical);
  CHECK(r.rows_identical == r.rows);
}

TEST_CASE("checkpoint: a run on one thread restarted on two continues bitwise", "[checkpoint]") {
  const Restart r = restart_case("threads", small_dam_break(), 60, {}, 2);
  CHECK(r.fluid_identical);
  CHECK(r.rows_identical == r.rows);
}

TEST_CASE("checkpoint: a periodic channel continues bitwise after a restart", "[checkpoint]") {
  // The Poiseuille channel, coarser and wider along y (two supports must fit the period).
  const fsi::Json j = scene_json("poiseuille_channel.json",
                                 {"solver.spacing=1e-4", "fluid_blocks[0].hi=[1e-3, 8e-4, 1e-3]"});
  const Restart r = restart_case("channel", j, 120);
  CHECK(r.fluid_identical);
  CHECK(r.rows_identical == r.rows);
}

TEST_CASE("checkpoint: a flap gate on a hinge continues bitwise after a restart", "[checkpoint]") {
  // demos/scenes/flap_gate.json, coarser, and wider along y for the period.
  const fsi::Json j = scene_json("flap_gate.json",
                                 {"solver.spacing=0.01", "fluid_blocks[0].hi=[0.2, 0.05, 0.2]",
                                  "walls[0].hi=[0.6, 0.05, 0.3]", "bodies[0].half_extents=[0.01, 0.025, 0.11]",
                                  "bodies[0].position=[0.21, 0.025, 0.115]", "joints[0].pivot=[0.21, 0.025, 0.225]"});
  const Restart r = restart_case("flap", j, 120);
  INFO("rows " << r.rows << ", identical " << r.rows_identical << ", list builds after the restart "
               << r.list_builds_after);
  CHECK(r.fluid_identical);
  CHECK(r.rows_identical == r.rows);
}

TEST_CASE("checkpoint: a wave tank with a kinematic piston continues bitwise after a restart", "[checkpoint]") {
  const fsi::Json j = scene_json("wave_tank.json",
                                 {"solver.spacing=0.02", "fluid_blocks[0].hi=[1.2, 0.1, 0.12]",
                                  "walls[0].hi=[1.2, 0.1, 0.25]", "bodies[0].half_extents=[0.02, 0.05, 0.11]",
                                  "bodies[0].position=[0.05, 0.05, 0.11]", "bodies[1].half_extents=[0.04, 0.05, 0.02]",
                                  "bodies[1].position=[0.85, 0.05, 0.12]"});
  const Restart r = restart_case("wave", j, 120);
  INFO("rows " << r.rows << ", identical " << r.rows_identical);
  CHECK(r.fluid_identical);
  CHECK(r.rows_identical == r.rows);
}

TEST_CASE("checkpoint: the bitwise comparison sees a piece of state left out", "[checkpoint]") {
  // The control of the cases above: the coupling's last step not restored (dt_prev = 0 makes the
  // bodies' next kick dt/2 instead of (dt_prev + dt)/2): the rows then differ.
  const Restart r = restart_case("control", small_dam_break(), 20, [](fsi::World& w) {
    fsi::CouplingState c = w.coupling_state();
    c.dt_prev = 0.0;
    w.set_coupling_state(c);
  });
  CHECK(r.rows_identical < r.rows);
  CHECK_FALSE(r.fluid_identical);
}

TEST_CASE("checkpoint: boxes resting in Bullet contact continue bitwise after a restart", "[checkpoint]") {
  // Bullet's contact manifolds (their points and warm-starting impulses) are in the checkpoint:
  // a box on the tank floor, and a second box stacked on it, continue bit for bit.
  fsi::Json j = scene_json("dam_break_box.json", {"solver.spacing=0.025", "bodies[0].density=2500",
                                                   "bodies[0].position=[0.7, 0.15, 0.04]"});
  SECTION("one box on the floor") {}
  SECTION("two boxes stacked on the floor") {
    fsi::Json top = j["bodies"][0];
    top["name"] = "top";
    top["position"] = {0.7, 0.15, 0.1201};
    top["density"] = 1500;
    j["bodies"].push_back(top);
  }
  // The contacts at the checkpoint's step: a manifold with points for each resting pair.
  {
    fsi::World w = fsi::build_world(fsi::parse_scene(j));
    for (int k = 0; k < 120; ++k) w.step();
    int touching = 0;
    for (const auto& c : w.rigid_world().contacts()) touching += !c.points.empty();
    CHECK(touching == static_cast<int>(j["bodies"].size()));
  }
  const Restart r = restart_case("contact", j, 120);
  INFO("resting in contact: " << r.rows_identical << " of " << r.rows << " rows bitwise after the restart, fluid "
       << (r.fluid_identical ? "bitwise" : "not bitwise") << ", body positions differ by "
       << r.max_position_difference << " m");
  CHECK(r.fluid_identical);
  CHECK(r.rows_identical == r.rows);
}

TEST_CASE("checkpoint: a damaged or truncated file is refused, naming it", "[checkpoint]") {
  const std::string dir = temp_dir("damaged");
  const std::string path = dir + "/checkpoint_000000.h5";
  const fsi::Scene scene = fsi::parse_scene(small_dam_break());
  const std::string text = fsi::to_json(scene).dump();
  {
    fsi::World w = fsi::build_world(scene);
    for (int k = 0; k < 5; ++k) w.step();
    fsi::write_checkpoint(w, path, text);
  }
  REQUIRE(fs::exists(path));
  REQUIRE_FALSE(fs::exists(path + ".tmp"));
  const auto size = fs::file_size(path);
  std::vector<char> bytes(size);
  {
    std::ifstream in(path, std::ios::binary);
    in.read(bytes.data(), static_cast<std::streamsize>(size));
  }
  const auto refused = [&](const std::string& file) {
    fsi::World w = fsi::build_world(scene);
    try {
      fsi::read_checkpoint(w, file, text);
    } catch (const fsi::IoError& e) {
      INFO(e.what());
      CHECK(std::string(e.what()).find(file) != std::string::npos);
      return true;
    }
    return false;
  };
  SECTION("truncated to half") {
    const std::string t = dir + "/truncated.h5";
    std::ofstream(t, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(size / 2));
    CHECK(refused(t));
  }
  SECTION("truncated by its last bytes") {
    const std::string t = dir + "/short.h5";
    std::ofstream(t, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(size - 100));
    CHECK(refused(t));
  }
  SECTION("bytes changed anywhere") {
    // Flip one byte at each of several places through the file: each damaged copy is refused.
    int refusals = 0, tries = 0;
    for (double at : {0.1, 0.3, 0.5, 0.7, 0.9}) {
      std::vector<char> d = bytes;
      d[static_cast<std::size_t>(at * static_cast<double>(size))] ^= 0x5a;
      const std::string t = dir + "/flipped.h5";
      std::ofstream(t, std::ios::binary).write(d.data(), static_cast<std::streamsize>(size));
      ++tries;
      refusals += refused(t);
    }
    CHECK(refusals == tries);
  }
  SECTION("not an HDF5 file") {
    const std::string t = dir + "/text.h5";
    std::ofstream(t) << "not a checkpoint\n";
    CHECK(refused(t));
  }
  SECTION("missing") { CHECK(refused(dir + "/none.h5")); }
  fs::remove_all(dir);
}

TEST_CASE("checkpoint: another engine version or another scene is refused", "[checkpoint]") {
  const std::string dir = temp_dir("version");
  const std::string path = dir + "/checkpoint_000000.h5";
  const fsi::Scene scene = fsi::parse_scene(small_dam_break());
  const std::string text = fsi::to_json(scene).dump();
  {
    fsi::World w = fsi::build_world(scene);
    w.step();
    fsi::write_checkpoint(w, path, text);
  }
  SECTION("another engine version") {
    // Rewrite the attribute as a later engine would have written it.
    hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    REQUIRE(f >= 0);
    H5Adelete(f, "engine_version");
    const std::string v = "99.0.0";
    hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, v.size());
    hid_t space = H5Screate(H5S_SCALAR);
    hid_t a = H5Acreate2(f, "engine_version", type, space, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, type, v.data());
    H5Aclose(a), H5Sclose(space), H5Tclose(type), H5Fclose(f);
    fsi::World w = fsi::build_world(scene);
    CHECK_THROWS_WITH(fsi::read_checkpoint(w, path, text),
                      Catch::Contains(path) && Catch::Contains("engine version") && Catch::Contains("99.0.0"));
    CHECK_THROWS_AS(fsi::read_checkpoint_info(path), fsi::InputError);
  }
  SECTION("ids stored as int64, as builds before 32-bit ids wrote them") {
    hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    REQUIRE(f >= 0);
    hid_t ds = H5Dopen2(f, "particles/id", H5P_DEFAULT);
    REQUIRE(ds >= 0);
    hid_t space = H5Dget_space(ds);
    const hssize_t n = H5Sget_simple_extent_npoints(space);
    std::vector<std::uint32_t> ids(static_cast<std::size_t>(n));
    REQUIRE(H5Dread(ds, H5T_NATIVE_UINT32, H5S_ALL, H5S_ALL, H5P_DEFAULT, ids.data()) >= 0);
    H5Dclose(ds);
    H5Ldelete(f, "particles/id", H5P_DEFAULT);
    const std::vector<std::int64_t> wide(ids.begin(), ids.end());
    ds = H5Dcreate2(f, "particles/id", H5T_NATIVE_INT64, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    REQUIRE(H5Dwrite(ds, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, wide.data()) >= 0);
    H5Dclose(ds), H5Sclose(space), H5Fclose(f);
    fsi::World w = fsi::build_world(scene);
    CHECK_THROWS_WITH(fsi::read_checkpoint(w, path, text),
                      Catch::Contains(path) && Catch::Contains("particles/id holds int64 where this build reads uint32"));
  }
  SECTION("another scene") {
    fsi::Json other = small_dam_break();
    other["bodies"][0]["density"] = 500;
    const fsi::Scene s2 = fsi::parse_scene(other);
    fsi::World w = fsi::build_world(s2);
    CHECK_THROWS_WITH(fsi::read_checkpoint(w, path, fsi::to_json(s2).dump()),
                      Catch::Contains(path) && Catch::Contains("same scene") && Catch::Contains("bodies"));
  }
  SECTION("the same scene to another end time and thread count") {
    fsi::Json same = small_dam_break();
    same["end_time"] = 7.0;
    same["threads"] = 2;
    same["output"]["interval"] = 0.5;
    const fsi::Scene s2 = fsi::parse_scene(same);
    fsi::World w = fsi::build_world(s2);
    CHECK_NOTHROW(fsi::read_checkpoint(w, path, fsi::to_json(s2).dump()));
    CHECK(w.steps() == 1);
  }
  fs::remove_all(dir);
}

// Checkpoints: the complete state of a World in an HDF5 file, from which a run continues
// bit for bit as if it had never stopped (docs/SCENES.md, "Checkpoints and restart").
//
// The file holds one dataset per field, named after it (particles/pos, integrator/last_dt,
// neighbors/index, groups/3/p_WG, rigid/bodies/2/linear_velocity, coupling/dt_prev, ...), each
// with a "units" attribute, and as attributes of the root: the engine version, the scene (the
// resolved scene's JSON text), the output writer's state (JSON text), the time and step count,
// and a checksum over every dataset. Datasets are stored with HDF5's Fletcher-32 filter and the
// file with metadata checksums, so that `h5dump` and h5py read it and a damaged file is found.
#pragma once

#include <cstdint>
#include <string>

#include "fsi/scene.hpp"
#include "fsi/world.hpp"

namespace fsi {

// 2: neighbour lists with ends, projection lists; 3: the neighbour list's 16-bit form
inline constexpr const char* kCheckpointFormat = "sphfsi-checkpoint 5";

// A checkpoint's root attributes.
struct CheckpointInfo {
  std::string path;
  std::string format;          // kCheckpointFormat
  std::string engine_version;  // engine_version() of the run that wrote it
  std::string scene;           // the scene's JSON text (to_json(scene).dump())
  std::string output;          // the output writer's state, JSON text ("" if none)
  double time = 0.0;           // s
  std::int64_t steps = 0;
};

// Writes world's state to `path`: to path + ".tmp" first, then fsync and rename, so that
// `path` is either the old file or the complete new one. `scene_json` and `output_json` are
// stored as attributes. IoError if the file cannot be written.
void write_checkpoint(const World& world, const std::string& path, const std::string& scene_json,
                      const std::string& output_json = "");

// Reads and checks a checkpoint's attributes: IoError naming the file if it is not a readable,
// complete checkpoint; InputError if another engine version wrote it.
CheckpointInfo read_checkpoint_info(const std::string& path);

// Restores `world`, built from the checkpoint's scene (build_world), to the saved state.
// Refuses (InputError, naming the file) a checkpoint of another scene (compared without the
// keys that do not change the simulation: end_time, threads, description, output) or of
// another engine version, and (IoError) a damaged or truncated file. A refused file may leave
// `world` partly restored: build it again before using it.
void read_checkpoint(World& world, const std::string& path, const std::string& scene_json);

// The scene's keys that decide the simulation: `scene` without end_time, threads, description
// and output (what two runs must share for a checkpoint of one to continue the other).
Json simulation_keys(const Json& scene);

}  // namespace fsi

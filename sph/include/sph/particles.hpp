// Particle state, struct-of-arrays: one contiguous array per field.
//
// Every per-particle field is registered in ParticleSet::fields(), and every marker field in
// marker_fields(), the places that sorting, resizing and output walk, so that none can be
// forgotten. Marker fields hold one row per marker, not per particle: marker i's row is row[i],
// and the rows stand in the markers' particle order (a sort or a removal keeps them so). Fluid
// fields (fluid_fields(), the acceleration) likewise hold one row per fluid particle, in the
// fluid's particle order: fluid particle i's row is fluid_row(i) = ~row[i].
#pragma once

#include <cstddef>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "sph/common.hpp"

namespace sph {

enum class Kind : std::uint8_t {
  Fluid = 0,
  Wall = 1,  // marker of a static or prescribed-motion wall
  Body = 2,  // marker of a rigid body driven from outside (the coupling)
};

inline bool is_marker(Kind k) { return k != Kind::Fluid; }

class ParticleSet {
 public:
  // --- state of every particle ---
  std::vector<Vec3> pos;          // position, world frame, m
  std::vector<Vec3> vel;          // velocity, m/s (markers: the wall's own velocity)
  std::vector<Real> rho;          // density, kg/m^3
  std::vector<Real> p;            // pressure, Pa
  std::vector<Real> mass;         // mass, kg
  std::vector<Kind> kind;         // fluid, wall marker or body marker
  std::vector<GroupIndex> group;  // boundary group index of a marker; -1 for fluid
  std::vector<ParticleId> id;     // stable id, survives reordering


  // Velocity in the viscous term, m/s: a marker's no-slip velocity (TR-2015-09 Eq. 9), a fluid
  // particle's own velocity (the force loop reads one array for both). Within a step, vel holds
  // a fluid particle's half-step velocity and vvis its predicted velocity, which the evaluation
  // reads (FluidSystem::step); from the continuity pass to the drift, a fluid particle's
  // vvis.x() holds its drho/dt (FluidSystem::density_rates gives the rates).
  std::vector<Vec3> vvis;
  // A marker's row in the marker fields below (>= 0); a fluid particle's, ~r (< 0), where r is
  // its row in the fluid fields (fluid_row). The force loop tells fluid from marker by its sign.
  std::vector<std::int32_t> row;

  // --- fluid fields: one row per fluid particle, in the fluid's particle order ---
  // dv/dt, m/s^2. A marker has none: no pass reads a static wall's, and the coupling's fluid
  // force on a body's markers is FluidSystem's (marker_force); half the particles of a tank
  // are markers, so this keeps 12 bytes a particle off the dam break.
  std::vector<Vec3> acc;
  std::int32_t fluid_row(std::size_t i) const { return ~row[i]; }
  // Fluid particle i's acceleration (i must be fluid).
  const Vec3& fluid_acc(std::size_t i) const { return acc[static_cast<std::size_t>(~row[i])]; }
  Vec3& fluid_acc(std::size_t i) { return acc[static_cast<std::size_t>(~row[i])]; }

  // --- marker fields: one row per marker, in the markers' particle order ---
  // A field no marker needs is kept empty (keep_marker_fields): the motion fields while no group
  // moves, the projection points while no pass reads them.
  std::vector<Vec3> acc_wall;     // wall acceleration at the marker, m/s^2 (Eq. 11)
  std::vector<Vec3> pos_body;     // marker position in its group's frame, m
  std::vector<Vec3> proj_body;    // Approach 1 projection point in the group's frame, m (NaN: none)
  std::vector<Vec3> proj;         // Approach 1 projection point, world frame, m

  std::size_t size() const { return pos.size(); }
  std::size_t markers() const { return rows_; }
  std::size_t fluid_rows() const { return fluid_rows_; }

  // Which marker fields are kept: `motion` acc_wall and pos_body (and proj_body with
  // `projection`), `projection` proj. A field turned off is emptied and freed; one turned on
  // gets for every marker the neutral value add() gives (zero, the position, NaN), which is
  // right for markers whose group has no motion or no projection.
  void keep_marker_fields(bool motion, bool projection);
  bool has_motion_fields() const { return motion_; }
  bool has_projections() const { return projection_; }
  // The wall acceleration at a marker of row r (zero while no group moves).
  Vec3 wall_acc(std::int32_t r) const { return motion_ ? acc_wall[r] : Vec3::Zero(); }

  // A registered field: its name, and how to resize it and gather it through a permutation.
  struct Field {
    std::string name;
    std::function<void(std::size_t)> resize;
    // Gathers the field through a permutation: through the set's buffer, or through `narrow`
    // (not null: 8 bytes for each entry of the permutation).
    std::function<void(std::span<const std::uint32_t>, int threads, std::byte* narrow)> permute;
    std::function<std::size_t()> bytes;  // the array's allocation (capacity), bytes
    std::function<void()> shrink;        // frees the allocation beyond the array's size
    const void* array;                   // the member array itself
    std::size_t elem;                    // bytes per element (trivially copyable)
    std::function<std::byte*()> data;    // the array's first element
  };
  const std::vector<Field>& fields() const { return fields_; }
  const std::vector<Field>& marker_fields() const { return marker_fields_; }
  const std::vector<Field>& fluid_fields() const { return fluid_fields_; }

  // Numbers the markers' and the fluid's rows in particle order (after a checkpoint restored
  // the fields).
  void renumber_rows();

  // Appends one particle; marker fields get neutral values.
  std::size_t add(Kind k, const Vec3& x, const Vec3& v, Real rho0, Real m, std::int32_t grp = -1);

  // The id the next added particle gets (a checkpoint saves and restores it).
  std::uint64_t next_id() const { return next_id_; }
  void set_next_id(std::uint64_t n) { next_id_ = n; }

  // Bytes allocated for the reorder buffer (kept between sorts).
  std::size_t buffer_bytes() const;
  // Frees what the fields hold beyond their size (the growth of add()), and the buffer.
  void shrink_to_fit();

  // Reorders every registered field so that new[i] = old[order[i]].
  // lent: bytes whose contents the caller no longer needs, which serve as the reorder buffer:
  // if they hold order.size() Vec3 (the old neighbour list, at a rebuild), the fields are
  // gathered as they are; if they hold order.size() reals (a dead array of reals), the Vec3
  // fields one component at a time (three gathers each). With fewer, the set's own buffer
  // serves, and is kept for the next reorder. carry_fluid false: the fluid fields' values are
  // dead (the next evaluation writes acc for every fluid particle before it reads it), so they
  // are only resized to the fluid that is kept.
  void permute(std::span<const std::uint32_t> order, int threads, std::span<std::byte> lent = {},
               bool carry_fluid = true);

  // Like permute, but `keep` may leave markers out (a domain decomposition hands them to another
  // process): their rows go with them. keep must be ascending.
  void select(const std::vector<std::uint32_t>& keep, int threads);

  // Whole particles as bytes, for sending to another process: record_bytes() per particle, its
  // per-particle fields in fields() order, then its marker row (zeros for fluid), then its fluid
  // row (zeros for a marker).
  std::size_t record_bytes() const;
  void pack(const std::vector<std::uint32_t>& which, std::vector<std::byte>& out) const;
  // Appends `count` particles packed by pack() (of a set built from the same scene); markers get
  // new rows at the end.
  void append(const std::byte* in, std::size_t count);

  ParticleSet();
  // The registry holds pointers to the member arrays: a set is neither copied nor moved.
  ParticleSet(const ParticleSet&) = delete;
  ParticleSet& operator=(const ParticleSet&) = delete;

 private:
  template <class T>
  void register_field(std::vector<Field>& to, const char* name, std::vector<T>& f);
  void register_all();
  void permute_fields(std::span<const std::uint32_t> order, int threads, std::span<std::byte> lent,
                      bool carry_fluid, bool drop_markers);

  std::vector<Field> fields_;
  std::vector<Field> marker_fields_;
  std::vector<Field> fluid_fields_;
  std::vector<std::uint32_t> row_order_;  // scratch of permute: the markers' old rows, new order
  // The reorder buffer: a Vec3 field is gathered into it and then swapped with it, so the
  // buffer holds the field's old array for the next field; smaller fields are gathered into its
  // bytes and copied back. A re-sort thus allocates nothing once the buffer has the set's size.
  std::vector<Vec3> reorder_;
  std::uint64_t next_id_ = 0;  // the id of the next particle (ids are ParticleId; add() checks)
  std::size_t rows_ = 0;  // markers (rows of the marker fields)
  std::size_t fluid_rows_ = 0;  // fluid particles (rows of the fluid fields)
  bool motion_ = true, projection_ = true;
};

}  // namespace sph

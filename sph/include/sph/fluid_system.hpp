// The weakly compressible SPH fluid with BCE-marker walls and bodies (TR-2015-09).
//
// Configuration (FluidParams, SolverSettings) is kept apart from state (ParticleSet and the
// groups). One step runs these stages in order:
//   kick+drift -> boundary motion -> sort+neighbours -> equation of state -> BCE state
//   -> fluid forces -> marker forces -> group force reduction -> kick -> state check
#pragma once

#include <array>
#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sph/boundary.hpp"
#include "sph/equation_of_state.hpp"
#include "sph/kernels.hpp"
#include "sph/neighbor_grid.hpp"
#include "sph/particles.hpp"
#include "sph/partition.hpp"

namespace sph {

struct FluidParams {
  Real rho0 = 1000.0;  // reference density, kg/m^3
  Real nu = 1e-6;      // kinematic viscosity, m^2/s
  Real gamma = 7.0;    // Tait exponent
  Real c0 = 0.0;       // speed of sound, m/s; if 0 it is c_factor * v_max
  Real v_max = 0.0;    // stated maximum flow speed, m/s (used when c0 == 0)
  Real c_factor = 10.0;

  Real sound_speed() const { return c0 > 0.0 ? c0 : c_factor * v_max; }
  Real mu() const { return rho0 * nu; }  // dynamic viscosity, Pa s
};

// Density diffusion in the continuity equation (delta-SPH), which removes the acoustic noise that
// weak compressibility puts into the pressure.
enum class DensityDiffusion {
  None,
  // Molteni & Colagrossi (2009): D_a = 2 delta h c0 sum_b V_b (rho_a - rho_b) F_ab r^2/(r^2+eta^2).
  Molteni,
  // Fourtakas et al. (2019): the same with the hydrostatic part of rho_a - rho_b subtracted, so
  // that a fluid at rest under gravity is left alone, near walls and free surfaces too.
  Fourtakas,
  // The default: Fourtakas where a hydrostatic state can stand under the body force, that is,
  // the body force is not zero and has no component along a periodic axis (a tank, a dam
  // break, a body in a basin under gravity), unless the Shepard filter is on (the older remedy
  // for the same noise, which it is not combined with); None otherwise (a weightless or
  // periodic flow: there Fourtakas's term has no hydrostatic part to subtract and acts as
  // Molteni's, docs/VALIDATION.md). FluidSystem resolves it when it is constructed.
  Auto,
};
const char* to_string(DensityDiffusion d);
DensityDiffusion density_diffusion_from_string(const std::string& name);  // "none" | ...
// The default of SolverSettings::density_diffusion (and of the scene key): Auto, or the build
// option SPHFSI_DEFAULT_DENSITY_DIFFUSION, so that the suite can be run with a fixed choice.
DensityDiffusion default_density_diffusion();

// What happens to a fluid particle that leaves the domain along a closed axis, runs away above
// the speed limit, or whose density leaves the band [density_min, density_max] x rho0.
enum class OutflowPolicy {
  Remove,  // the particle is taken out of the simulation and counted (DualSPHysics's behaviour)
  Stop,    // the run stops with a StateError naming the particle
};
const char* to_string(OutflowPolicy o);
OutflowPolicy outflow_from_string(const std::string& name);  // "remove" | "stop"
// The velocity Approach 2 markers carry into the viscous term (their no-slip velocity).
enum class NoSlip {
  // TR-2015-09 Eq. (9) (Adami et al. 2012 Eq. (22)): the fluid's Shepard-mean velocity mirrored
  // about the wall velocity, 2 v_w - v~. Exact when the fluid's kernel-weighted mean position
  // lies as far outside the surface as the marker lies inside it.
  Mirror,
  // The same mean continued linearly along the wall normal: v_w - beta (v~ - v_w), with
  // beta = d_m / d_f the marker's depth over the fluid's mean distance from the surface (as
  // Morris et al. 1997 do per pair), at most no_slip_beta_max. Needs the marker's projection
  // point on the surface (markers without one use Mirror).
  Linear,
};
const char* to_string(NoSlip n);
NoSlip no_slip_from_string(const std::string& name);  // "mirror" | "linear"

enum OutflowReason { kOutOfDomain = 0, kTooFast = 1, kDensityOutOfBand = 2 };
inline constexpr std::array<const char*, 3> kOutflowReasons{"out_of_domain", "too_fast",
                                                            "density_out_of_band"};

// The checkpoint's datasets of the list build's staged positions (NeighborGrid::staged).
inline constexpr std::array<const char*, 3> kStagedNames{"neighbors/staged_x", "neighbors/staged_y",
                                                         "neighbors/staged_z"};

struct SolverSettings {
  Real dx = 0.0;          // initial particle spacing, m
  Real h_over_dx = 1.2;   // smoothing length h = h_over_dx * dx
  KernelType kernel = KernelType::CubicSpline;
  Domain domain;          // particles must stay inside along non-periodic axes

  Vec3 body_force = Vec3::Zero();  // volumetric acceleration (gravity), m/s^2
  // Adami et al. 2012 Sec. 6 ramp: g(t) = g (sin((-0.5 + t/T) pi) + 1) / 2 for t < T; 0: off.
  Real body_force_ramp = 0.0;      // s

  Real epsilon = 0.01;     // viscous-term regularisation, TR-2015-09 Eq. (5)
  // Monaghan (2005) artificial viscosity alpha, added to Eq. (5) for approaching pairs; 0: off.
  // Free-surface scenes with water's tiny viscosity need it (or a viscous fluid) to settle.
  Real artificial_viscosity = 0.0;
  Real xsph = 0.0;         // XSPH coefficient zeta, Eq. (8); 0 disables
  int shepard_every = 0;   // density re-initialisation every N steps; 0: off
  DensityDiffusion density_diffusion = default_density_diffusion();
  Real diffusion_delta = 0.1;  // delta of the density diffusion term, dimensionless

  Real cfl = 0.25;           // acoustic limit dt <= cfl h / (c0 + |v|max)
  Real viscous_factor = 0.125;  // dt <= viscous_factor h^2 / nu
  Real force_factor = 0.25;     // dt <= force_factor sqrt(h / |a|max)
  Real fixed_dt = 0.0;          // > 0: use this step instead of the adaptive one, s
  Real min_dt_ratio = 1e-4;     // a step below this fraction of the first one is a collapse
  Real max_speed_ratio = 1.0;   // a fluid speed above this multiple of c0 is a runaway
  // A body's markers feel the pressure of other groups' markers (walls, other bodies) within
  // the support, as they would feel the fluid that those markers displace; markers that no
  // fluid reaches (a body resting on a wall) take the pressure of their wetted neighbours
  // across the contact plus the hydrostatic difference. See compute_bce.
  bool marker_contact = true;
  NoSlip no_slip = NoSlip::Mirror;  // Approach 2 markers' no-slip velocity
  Real no_slip_beta_max = 1.5;      // NoSlip::Linear: the largest d_m / d_f
  // The fluid's tension does not act across a wall (false, the default): walls and bodies see
  // the fluid's pressure as max(p, 0), in the markers' extrapolation (Eq. (11), whose
  // hydrostatic term is kept) and in the fluid-marker pair term of Eq. (5), so fluid in tension
  // next to a wall is not drawn into it (the leaks of violent dam breaks, docs/VALIDATION.md
  // "Walls that hold in violent flows"). true: the plain terms, for fluid without a free
  // surface whose reference pressure is arbitrary (a sealed or fully periodic box at p = 0,
  // where acoustic noise of either sign must reach the walls unrectified).
  bool wall_tension = false;
  // A fluid particle past the first marker layer's plane of a wall or a body that registered
  // its solid (add_solid: tanks, plane walls and solid boxes do, fixed or sliding, and the
  // coupling for box, sphere, cylinder and capsule bodies) loses the part of its velocity
  // relative to the solid that takes it deeper
  // (true, the default). A backstop behind the walls' pressure: inside a wall and in tension a
  // particle feels no force from the compression-only wall, and without viscosity nothing
  // brakes it (docs/VALIDATION.md, "Walls that hold in violent flows"). The momentum a
  // particle loses goes to the solid's group: its force (of a group that tracks it) holds the
  // step's backstop impulse over dt, so a body takes what the fluid gives up.
  bool wall_backstop = true;

  // Particles out of the domain, above the speed limit or outside the density band.
  OutflowPolicy out_of_domain = OutflowPolicy::Remove;
  Real density_min = 0.5;       // the band's lower end, x rho0 (DualSPHysics RhopOutMin: 0.7)
  Real density_max = 2.0;       // the band's upper end, x rho0 (DualSPHysics RhopOutMax: 1.3)
  Real max_lost_fraction = 0.05;  // a run that has removed more of its fluid than this stops

  // Neighbour lists hold pairs within support (1 + skin) and are rebuilt, with a re-sort by
  // cell, once two particles may have moved apart by the skin (the bound of
  // NeighborGrid::Displacements), or every max_list_age steps. Not given:
  // lattice_skin(h_over_dx), 0.07 or just less (docs/PERFORMANCE.md, issue #11's eighth part).
  std::optional<Real> neighbor_skin;
  int max_list_age = 50;

  int threads = 0;  // OpenMP threads; 0: OpenMP's default
};

// The neighbour list's default skin for h = h_over_dx dx: 0.07 (with the list build vectorised,
// its extra rebuilds cost less than the shorter lists save), or less where a shell of the
// particles' cubic lattice of spacing dx lies between the support and support x 1.07, so that
// the list radius stays just inside that shell (down to 0.03). Particles start on that lattice
// and walls keep their markers on it, so such a shell puts all its points in every list, and
// no step uses them until the lattice has broken up: h = 1.73 dx puts the 24 lattice points at
// sqrt(13) dx, 1.042 supports out, in a skin of 0.07 (0.041 leaves them out), h = 1.5 dx the 24
// at sqrt(10) dx (0.053). At h = 1.2 and 1.3 dx (0.07) no shell lies there.
Real lattice_skin(Real h_over_dx);

// Wall time per stage, s, accumulated since construction.
struct StageTimes {
  static constexpr int kCount = 9;
  static constexpr std::array<const char*, kCount> names{
      "integrate", "boundary_motion", "sort", "neighbours", "eos_bce", "fluid_forces",
      "marker_forces", "reduction", "check"};
  std::array<double, kCount> seconds{};
  double total() const;
};

// A wall's or a box body's solid as a box in its group's frame, for the wall backstop
// (SolverSettings::wall_backstop).
// fluid_inside (a tank): the fluid region is [lo, hi] and the solid its shell `thickness`
// deep beyond the faces marked in `faces`; a point beyond an unmarked face (an open top) is
// outside the solid, except along a periodic axis, which has no faces. Otherwise the solid is
// [lo, hi] itself, its marked faces facing the fluid (a solid box all six, a plane wall's slab
// the one at its plane), filled `thickness` deep from them. Faces: -x, +x, -y, +y, -z, +z.
struct SolidBox {
  Vec3 lo = Vec3::Zero(), hi = Vec3::Zero();
  bool fluid_inside = false;
  std::array<bool, 6> faces{};
  Real thickness = 0.0;  // m
  int group = -1;        // the markers' group, whose frame the box is in
};

// A body's solid of any other shape, for the wall backstop: depth(x, into) is how deep x (in
// the group's frame) lies below the surface, m (<= 0 outside), and sets `into` to the unit
// direction deeper there (away from the nearest surface point); it is called from several
// threads at once. No point of the solid is farther than `reach` from the frame's origin.
struct SolidShape {
  std::function<Real(const Vec3& x, Vec3& into)> depth;
  Real reach = 0.0;  // m
  int group = -1;    // a body's group
};

// How deep x lies in s from the surface it came in by, m (0: not in it, beyond its thickness,
// or come in by a surface that does not face the fluid), and along which axes deeper is (into:
// +1, -1 or 0 per axis). A tank's shell: from the fluid region along the worst axis (deeper:
// away from it along every axis it lies beyond), or from the shell's outer skin or the rim of
// an open top, whichever is nearest. A box: from its nearest face that is not buried (another
// solid or the domain's edge behind it), which must be a marked one; a box reaches `seam` past
// each buried face (the fluid's side of the first marker layer of the solid that buries it:
// between a column's foot and a floor's markers lies solid, not fluid). Whether that solid is
// behind such a point (not an overhang of the face) is the caller's to check.
Real solid_depth(const SolidBox& s, const std::array<bool, 3>& periodic, const Vec3& x, Vec3& into,
                 const std::array<bool, 6>& buried = {}, Real seam = 0.0);

// Heap memory held by a FluidSystem, by part: allocations (capacities), bytes.
struct MemoryPart {
  std::string name;
  std::size_t bytes = 0;
};

class FluidSystem {
 public:
  FluidSystem(const FluidParams& fluid, const SolverSettings& settings);
  FluidSystem(const FluidSystem&) = delete;
  FluidSystem& operator=(const FluidSystem&) = delete;

  // --- building the scene (before the first step) ---
  // A group of markers as `def` describes it; returns its index. Markers are added with
  // add_marker(). The def is kept as given (group(g).def); an inconsistent one (a fixed group
  // with a velocity, a motion on a group that is not prescribed) is refused.
  int add_group(const GroupDef& def);
  // A marker of group g at x_G in the group's frame, with an optional Approach 1 projection
  // point in the same frame (NaN: use the closest fluid particle).
  void add_marker(int g, const Vec3& x_G, const Vec3& proj_G);
  // A solid, in its group's frame, for the wall backstop (SolverSettings::wall_backstop;
  // add_tank, add_plane_wall and add_solid_box register theirs, the coupling a box body's).
  // The backstop acts for every group's solid: a moving one's (a body's, a prescribed
  // wall's) faces are never buried, and the velocity it cuts is relative to the solid's.
  void add_solid(const SolidBox& s);
  const std::vector<SolidBox>& solids() const { return solids_; }
  // A body's solid of another shape (a sphere, cylinder, capsule or turned box: the coupling
  // registers them), for the wall backstop: the velocity cut is the part along `into`.
  void add_solid(const SolidShape& s);
  const std::vector<SolidShape>& solid_shapes() const { return solid_shapes_; }
  // A fluid particle of the lattice volume dx^3 at density rho.
  void add_fluid(const Vec3& x, const Vec3& v, Real rho);
  // Fills the box [lo, hi] with fluid on the lattice lo + (i + 1/2) dx, at rest, density rho0.
  std::size_t add_fluid_box(const Vec3& lo, const Vec3& hi, const Vec3& v = Vec3::Zero());
  // Sets fluid density and pressure to the hydrostatic state below a free surface at
  // z_surface under gravity g (m/s^2, downwards positive), and masses to rho dx^3.
  void set_hydrostatic(Real z_surface, Real g);

  // Removes the fluid particles for which inside(x) is true (before the first step): fluid that
  // a body's markers would overlap. Returns how many.
  std::size_t remove_fluid_if(const std::function<bool(const Vec3&)>& inside);

  // Before the first step: moves the fluid within `band` spacings of group g's markers (4: some
  // 3.5 spacings off the surface, the outer markers half a spacing inside it) down the
  // gradient of its kernel sum, dr = -0.2 h^2 sum_j V_j grad W_ij (at most dx/20 an iteration),
  // `iterations` times, the markers and the fluid farther off held. A lattice of fluid meets a
  // curved surface at every offset, leaving a ragged edge whose number density next to the
  // surface is half the bulk's; relaxed, the fluid lines the surface as the markers do (the
  // particle relaxation of body-fitted particle generators, e.g. Zhu, Hu & Adams 2021). Fluid
  // whose kernel sum is below 0.95 (a free surface) is not moved. Deterministic (sums in a
  // fixed order of the particles' positions). Returns the largest shift of the last iteration, m.
  Real relax_fluid_near(int g, int iterations, Real band = 4.0);

  // Validates the scene and computes the first rates. Called by the first step() if needed.
  void initialize();
  bool initialized() const { return initialized_; }

  // Shares the domain with other processes (every one of them builds the same scene and sets
  // its partition before initialize()); not owned, must outlive the system. nullptr: this
  // process owns every particle.
  void set_partition(Partition* p);
  // The partition is not part of the system's state: its collectives may be called through
  // a const system (output and probes do, on every process alike).
  Partition* partition() const { return partition_; }
  // Whether this process owns particle i (else it is a ghost: a copy of another process's
  // particle within the halo, which neither output nor sums count).
  bool owned(std::size_t i) const { return owner_.empty() || owner_[i] == rank_; }

  // --- running ---
  Real step();                  // one step; returns its dt, s
  Real step(Real dt_max);       // one step of at most dt_max, s (the coupling fixes the step)
  void advance_to(Real t_end);  // steps until time() is t_end (the last two share what is left)
  // The step the next step() would take, s. Computed with the state check at the end of each
  // step and kept until the state is changed through this class (particles(), the add_ and
  // set_ functions, update_group_markers), so the coupling's call before each step costs
  // nothing.
  Real next_dt() const;

  // --- state and configuration ---
  const FluidParams& fluid() const { return fluid_; }
  const SolverSettings& settings() const { return settings_; }
  const Kernel& kernel() const { return kernel_; }
  const TaitEos& eos() const { return eos_; }
  const NeighborGrid& grid() const { return *grid_; }
  const NeighborList& neighbors() const { return list_; }
  // drho/dt of every particle (0 for markers) in the present state, as a step's continuity
  // pass gives it (Eq. (4) with density diffusion), for diagnostics: a step keeps the rates no
  // longer than its drift. Needs the lists of the last evaluation (after initialize()).
  std::vector<Real> density_rates();
  // Particle i's neighbours in the list (within the list's radius, in the list's order) into
  // out, whatever the list's form; returns their count.
  std::size_t neighbors_of(std::size_t i, std::vector<std::uint32_t>& out) const {
    out.resize(list_.count(i) + NeighborGrid::kUnpackSlack);
    NeighborGrid::RunCache cache;
    const std::size_t m = grid_->neighbours(list_, static_cast<std::uint32_t>(i), ps_.kind[i] == Kind::Fluid,
                                            out.data(), cache);
    out.resize(m);
    return m;
  }
  // Mutable access counts as a change of the state: the next step checks it again before it
  // starts (a NaN put in is then named before the pair loops spread it). A change written
  // through a reference kept from before the last step() is only seen by the check at the end
  // of the next step.
  ParticleSet& particles() {
    state_checked_ = false;
    return ps_;
  }
  const ParticleSet& particles() const { return ps_; }
  // The fluid's force on marker i of the last evaluation, N: the pair forces of Eq. (5) summed
  // over its fluid neighbours (and, for a body's marker, the other groups' markers pressing on
  // it); zero for a marker whose group's force is not summed (BoundaryGroup::track_force), for
  // another process's (a ghost), and after a restore until the next step. Throws
  // std::out_of_range unless i is a marker.
  Vec3 marker_force(std::size_t i) const;
  const BoundaryGroup& group(int g) const { return groups_.at(g); }
  // Sets the frame of a Body group (the coupling, before each step); update_group_markers()
  // then moves its markers.
  void set_group_state(int g, const RigidState& s);
  int group_count() const { return static_cast<int>(groups_.size()); }
  Real time() const { return time_; }
  std::int64_t step_count() const { return steps_; }
  Real last_dt() const { return last_dt_; }
  Real h() const { return kernel_.h(); }
  // The neighbour list's skin, a fraction of the support (SolverSettings::neighbor_skin).
  Real neighbor_skin() const { return skin_; }
  Real dx() const { return settings_.dx; }
  // Over all processes (with a partition; particles() holds this process's and its ghosts).
  std::size_t fluid_count() const { return partition_ ? n_fluid_global_ : n_fluid_; }
  std::size_t marker_count() const { return partition_ ? n_markers_global_ : ps_.size() - n_fluid_; }
  // Fluid particles removed by the outflow policy: in the last step, and in all.
  std::size_t removed_last_step() const { return removed_last_; }
  std::size_t removed_total() const { return removed_total_; }
  // Fluid velocities the wall backstop has turned since construction (on this process; not
  // part of the saved state).
  std::size_t backstopped() const { return backstopped_; }
  std::size_t initial_fluid_count() const { return n_fluid_initial_; }
  // Removed in all, by reason: out of the domain, above the speed limit, density out of band.
  const std::array<std::size_t, 3>& removed_by_reason() const { return removed_by_reason_; }
  int threads() const { return threads_; }
  const StageTimes& stage_times() const { return times_; }
  // What the particle arrays, the neighbour lists and the scratch kept between steps hold now,
  // by part (the ParticleSet fields one by one). Their sum is most of the process's memory.
  std::vector<MemoryPart> memory_use() const;
  std::int64_t list_builds() const { return list_builds_; }
  Vec3 body_force_at(Real t) const;
  // Moves a moving group's markers to its current `state` (the coupling calls this after it
  // changed group(g).state); positions, velocities, accelerations and projection points.
  void update_group_markers(int g);

  // --- checkpoint and restart ---
  // Calls v.array(name, std::vector<T>&, unit) and v.value(name, T&, unit) for every part of
  // the state that a later step reads: the particle arrays (in their current order), the
  // integrator's and the neighbour lists' state, the groups' frames and forces, the counters.
  // A writer reads them; a reader resizes and fills them and then calls restored(). Scratch
  // that every step recomputes before reading it is left out.
  template <class V>
  void visit_state(V& v);
  // After visit_state filled the state: the system is initialised at it, so that the next
  // step() continues exactly where the saved run stood. A state without neighbour lists
  // (neighbors/age -1: a checkpoint of a domain decomposition), or any state restored on a
  // decomposition, gets its lists built here from the restored positions, as the run that
  // wrote it built them when it wrote it (with_whole_state).
  void restored();
  // For a checkpoint of a domain decomposition (collective): rebuilds the lists now (on one
  // process too, the run that continues from the checkpoint does the same), then calls
  // write() on process 0 with the whole state in this system: every process's particles
  // (in no particular order), without lists (neighbors/age -1). The process's own state is
  // back when it returns. Without a partition: calls write() with the state as it is.
  void with_whole_state(const std::function<void()>& write);

  // Total linear momentum of the fluid, kg m/s, and the fluid's mass, kg (of the particles this
  // process owns).
  Vec3 fluid_momentum() const;
  Real fluid_mass() const;
  // Kinetic energy-free diagnostic: largest fluid speed, m/s.
  Real max_fluid_speed() const;

 private:
  Real step_limited(Real dt_max);
  void evaluate();  // sort, neighbours, EOS, BCE, forces, reduction at the current state
  void sort_and_search();
  void compute_pressure();
  void compute_bce();
  void compute_pair_inputs();  // p / rho^2, m / rho, fluid vvis = vel
  void compute_fluid_rates();
  void stage_for_build();  // sizes the pair loops' per-thread staging for the current lists
  template <KernelType KT>
  void fluid_rates_impl();
  void compute_xsph();
  // Calls f(i, nb, nn) for every fluid particle i with its nn neighbours' indices nb, in
  // parallel (dynamic chunks), whatever the list's form.
  template <class F>
  void for_each_fluid_list(F&& f);
  // The continuity pass: drho/dt of each owned fluid particle i into out[i * stride] (markers'
  // and ghosts' places untouched). With `kick` > 0 the step's first kick, v += kick a for the
  // fluid (and the wall backstop when `backstop`), is done first, in the pass that takes the
  // hydrostatic slopes (one parallel region a step fewer); returns the velocities the backstop
  // turned.
  std::size_t compute_continuity(Real dt, Real* out, std::size_t stride, Real kick = 0.0, bool backstop = false);
  template <KernelType KT, bool kDiffuse>
  std::size_t continuity_impl(Real dt, Real* out, std::size_t stride, Real kick, bool backstop);
  void compute_marker_forces();
  template <KernelType KT>
  void marker_forces_impl();
  void build_contact_list();  // body markers <-> markers of other groups, within the list radius
  // Whether marker contacts are computed (SolverSettings::marker_contact and a body group).
  bool marker_contacts_on() const;
  // Frees the markers' projection points if no pass reads them (at initialize and restore).
  void drop_unread_projections();
  // Approach 1 markers' fluid within the list radius of their projection points, built with
  // the neighbour list, so that compute_bce does not search the grid for them every step.
  void build_projection_list();
  // Reorders the per-particle marker state kept outside ParticleSet (wet_) as ParticleSet was:
  // new[i] = old[order[i]].
  void carry_marker_state(std::span<const std::uint32_t> order);
  void reduce_group_forces();
  // The place of each marker in its group, by id (for sums in an order that no decomposition or
  // sort changes): slot = id - group_id_lo_[g] where the group's ids are contiguous, else the
  // rank of its id in group_ids_[g].
  std::size_t group_slot(int g, ParticleId id) const;
  void index_group_slots();
  // With a partition: the rebuild's migration and ghosts, before the sort.
  void redistribute(const std::vector<std::vector<Real>*>& extra = {});
  // The rebuild of sort_and_search: migration and ghosts, the sort, the lists. With
  // step_state, also the arrays the next step reads before its evaluation (volume_, xsph_),
  // for a rebuild outside the evaluation.
  void rebuild_lists(bool step_state);
  void count_global();  // n_fluid_global_, n_markers_global_ (collective)
  // The separation x_i - x_j of body marker i from another group's marker j across a contact,
  // with the gap between their surfaces closed where neither marker sees fluid.
  Vec3 contact_separation(std::uint32_t i, std::uint32_t j) const;
  // (p_i + p_j) / rho0^2: the pressure factor of a marker contact pair.
  Real contact_pressures(std::size_t i, std::size_t j) const;
  void shepard_filter();
  // One pass over the particles: the first bad one (-1: none) and the largest fluid |v|^2
  // and |a|^2, which give the free step.
  struct StateScan {
    std::int64_t bad;
    Real v2, a2;
  };
  StateScan scan_state() const;
  // The step's second kick, v += half a for the fluid, in the same pass as the scan (one
  // parallel region a step fewer): each particle is kicked, then scanned.
  StateScan kick_and_scan(Real half);
  template <class Self>
  static StateScan scan_state_of(Self& self, Real half);  // kicks only through a non-const self
  Real free_dt(Real v2, Real a2) const;  // the adaptive step for those maxima, s
  // Throws StateError naming `step` if the scanned state is bad; else returns the free step.
  Real check_state(std::int64_t step, const StateScan& s) const;
  std::string describe_bad(std::int64_t step, std::size_t i) const;  // check_state's message for particle i
  // Why fluid particle i, moving at v, must leave the run (an index of kOutflowReasons); -1 if
  // it may stay.
  int outflow_reason(std::size_t i, const Vec3& v) const;
  void remove_outflow();  // applies the outflow policy after the drift
  // The wall backstop (SolverSettings::wall_backstop) on fluid i's v^{n+1/2}: how many of its
  // velocities it turned. The momentum taken from an owned particle is added, in units of
  // backstop_quantum(), to its solid's group's terms in backstop_terms_ (this thread's row).
  int backstop(std::size_t i);
  // The impulse and angular impulse (about p_WG) one unit of backstop_terms_ stands for: kg m/s
  // and kg m^2/s. The terms are integers, so their sum depends neither on the threads nor on
  // the processes that add them.
  std::array<Real, 2> backstop_quantum() const;
  // Takes cut_W (world frame) from owned-or-ghost fluid i's velocity, and gives the momentum to
  // group g's backstop terms (r: i's offset from the group's origin); returns 1 if counted.
  int take_into_solid(std::size_t i, int g, const Vec3& r, const Vec3& cut_W);

  Partition* partition_ = nullptr;
  int rank_ = 0;
  std::vector<std::int32_t> owner_;  // with a partition: each particle's rank; else empty
  std::size_t n_fluid_global_ = 0, n_markers_global_ = 0;
  std::vector<ParticleId> group_id_lo_;              // per group: its smallest marker id
  std::vector<std::vector<ParticleId>> group_ids_;    // per group: sorted ids (if not contiguous)
  std::vector<Real> reduce_terms_;                    // per tracked marker: force, torque terms
  std::vector<std::size_t> reduce_base_;              // per group: its first term in reduce_terms_
  std::vector<std::vector<Real>> xsph_split_;         // rebuild_lists: xsph_ as three arrays

  FluidParams fluid_;
  SolverSettings settings_;
  Kernel kernel_;
  TaitEos eos_;
  std::unique_ptr<NeighborGrid> grid_;
  ParticleSet ps_;
  NeighborList list_;
  // Marker contacts: a body marker's markers of other groups, and a wall marker's body markers
  // (the transpose), within the list radius. Empty without bodies or with marker_contact off.
  NeighborList contact_;
  std::vector<std::uint32_t> contact_count_;
  // build_contact_list's scratch, kept between builds: the body markers' own lists and the
  // transpose's insertion points.
  std::vector<std::uint64_t> contact_body_start_;
  std::vector<std::uint32_t> contact_body_index_, contact_fill_;
  // Projection lists (build_projection_list): proj_markers_[k] is the k-th Approach 1 marker
  // with a projection point (ascending particle index), proj_slot_[i] that k for particle i
  // (-1: none; empty when there is no such marker), proj_list_ its fluid (start and count by
  // k), proj_at_build_[k] its projection point when the list was built (proj_found_: the
  // build's count of it).
  std::vector<std::uint32_t> proj_markers_;
  std::vector<std::int32_t> proj_slot_;
  NeighborList proj_list_;
  std::vector<std::uint32_t> proj_found_;
  std::vector<Vec3> proj_at_build_;
  std::vector<Real> wet_, wet_prev_;  // 1: a marker with fluid in its support; else the
                                      // confidence of its pressure carried across a contact
  std::vector<Real> p_prev_;          // marker pressures of the last evaluation, Pa
  std::vector<Real> wet_scratch_;     // carry_marker_state's buffer, kept between reorders
  // 1 / (-sum_d V d_x dW/dx(d)) over the lattice: the marker-marker pressure force across a
  // contact is that sum times p A, 3.2% short at h = 1.2 dx (cubic spline); this restores it.
  Real contact_scale_ = 1.0;
  Real inv_rho0_sq_ = 0.0;  // 1 / rho0^2
  Real skin_ = 0.07;           // the neighbour list's skin (SolverSettings::neighbor_skin or lattice_skin)
  std::vector<BoundaryGroup> groups_;
  // The XSPH velocity correction of the last evaluation per particle, m/s, which the next drift
  // adds (TR-2015-09 Eq. (8)); empty when SolverSettings::xsph is 0. Not reordered with the
  // particles: every evaluation recomputes it after its sort, before the next drift reads it.
  std::vector<Vec3> xsph_;
  // p / rho^2 per particle, scratch of the force loops; between them and the next evaluation,
  // the continuity pass keeps the hydrostatic slopes rho / c(rho)^2 in it (Fourtakas term).
  std::vector<Real> p_over_rho2_;
  std::vector<Real> volume_;        // m / rho per particle, scratch of the force loops
  std::vector<Real> shepard_scratch_;
  // Per marker row (ParticleSet::row): sum over its fluid pairs of x_ab x a_ab / 2, m^2/s^2, the moment that moves
  // each pair force to the pair's midpoint in the torque reduction (compute_marker_forces).
  std::vector<Vec3> pair_moment_;
  // Per marker row, while a group's force is summed: the fluid's force on the marker / its
  // mass, m/s^2 (compute_marker_forces; reduce_group_forces sums it). Emptied by a reorder
  // outside the evaluation (rebuild_lists(true)).
  std::vector<Vec3> marker_acc_;
  // The bytes of the neighbour list's entries, lent as scratch while the list is dead: from a
  // sort to the list build that follows it, and from a removal (remove_outflow) to the
  // rebuild of the next evaluation.
  std::span<std::byte> dead_list_bytes();
  // Per thread (omp_get_thread_num): the pair loops' staging of a particle's neighbours,
  // kept across steps at the largest size needed so far.
  std::vector<std::vector<Real>> staging_;
  std::vector<std::vector<std::uint32_t>> unpacked_;  // per thread: a packed list, unpacked
  std::int64_t staged_for_build_ = -1;  // the list build the staging was last sized for
  int list_age_ = -1;               // steps since the list was built; -1: none yet
  std::int64_t list_builds_ = 0;
  StageTimes times_;

  int threads_ = 1;
  bool initialized_ = false;
  std::size_t n_fluid_ = 0;
  std::size_t n_fluid_initial_ = 0;
  std::size_t removed_last_ = 0, removed_total_ = 0;
  std::vector<SolidBox> solids_;
  std::vector<bool> solid_in_world_;  // per solid: its group's frame is the world's
  std::vector<std::array<bool, 6>> solid_buried_;  // per solid: its faces with a solid behind them
  // Whether x_W lies in a fixed solid other than k, or out of the domain (a buried face's test).
  bool behind_solid(std::size_t k, const Vec3& x_W) const;
  std::vector<SolidShape> solid_shapes_;    // bodies' solids of other shapes
  std::size_t backstopped_ = 0;
  // Per thread (a row of 6 per group, rows of whole multiples of 64 bytes): the step's backstop impulse
  // and angular impulse on each group, in units of backstop_quantum(); summed and cleared by
  // reduce_group_forces, which adds them over backstop_dt_ to the groups' force and torque.
  std::vector<std::int64_t> backstop_terms_;
  std::size_t backstop_row_ = 0;
  Real backstop_dt_ = 0.0;
  std::string backstop_bad_;  // an impulse out of range this step (take_into_solid), named
  std::array<std::size_t, 3> removed_by_reason_{};
  Real time_ = 0.0;
  std::int64_t steps_ = 0;
  Real last_dt_ = 0.0;
  Real first_dt_ = 0.0;
  // The state passed check_state since it last changed, and checked_dt_ is its free step.
  bool state_checked_ = false;
  Real checked_dt_ = 0.0;
};


template <class V>
void FluidSystem::visit_state(V& v) {
  ParticleSet& p = ps_;
  v.array("particles/pos", p.pos, "m");
  v.array("particles/vel", p.vel, "m/s");
  v.array("particles/rho", p.rho, "kg/m^3");
  v.array("particles/p", p.p, "Pa");
  v.array("particles/mass", p.mass, "kg");
  v.array("particles/kind", p.kind, "0 fluid, 1 wall marker, 2 body marker");
  v.array("particles/group", p.group, "marker group index, -1 for fluid");
  v.array("particles/id", p.id, "stable particle id");
  v.array("fluid/acc", p.acc, "m/s^2, one row per fluid particle in particle order");
  v.array("particles/vvis", p.vvis, "m/s");
  // One row per marker, in the markers' particle order (ParticleSet::row, not saved, is
  // renumbered on restore).
  v.array("markers/acc_wall", p.acc_wall, "m/s^2");
  v.array("markers/pos_body", p.pos_body, "m");
  v.array("markers/proj_body", p.proj_body, "m");
  v.array("markers/proj", p.proj, "m");
  std::uint64_t next_id = p.next_id();
  v.value("particles/next_id", next_id, "1");
  p.set_next_id(next_id);
  // The integrator's per-particle state beyond the arrays: m / rho of the last evaluation (the
  // next continuity step reads it; a Shepard filter changes it after the evaluation).
  v.array("integrator/volume", volume_, "m^3");
  v.array("integrator/xsph", xsph_, "m/s (empty without XSPH)");
  v.array("integrator/p_over_rho2", p_over_rho2_, "m^5/(kg s^2)");
  v.value("integrator/time", time_, "s");
  v.value("integrator/steps", steps_, "1");
  v.value("integrator/last_dt", last_dt_, "s");
  v.value("integrator/first_dt", first_dt_, "s");
  v.value("integrator/state_checked", state_checked_, "bool");
  v.value("integrator/checked_dt", checked_dt_, "s: the next step's free dt");
  v.value("integrator/n_fluid", n_fluid_, "1");
  v.value("integrator/n_fluid_initial", n_fluid_initial_, "1");
  v.value("integrator/removed_last", removed_last_, "1");
  v.value("integrator/removed_total", removed_total_, "1");
  v.value("integrator/removed_out_of_domain", removed_by_reason_[0], "1");
  v.value("integrator/removed_too_fast", removed_by_reason_[1], "1");
  v.value("integrator/removed_density_out_of_band", removed_by_reason_[2], "1");
  // The neighbour lists (reused across steps until a rebuild) and what decides the rebuild.
  v.array("neighbors/start", list_.start, "index into neighbors/index");
  v.array("neighbors/counts", list_.counts, "entries of the list from neighbors/start");
  v.value("neighbors/packed", list_.packed, "bool: the fluid's lists in neighbors/packed_entries");
  v.array("neighbors/packed_entries", list_.packed_entries,
          "per run of candidate cells: a count, then each neighbour's place in the run (packed lists)");
  v.array("neighbors/cell_start", grid_->cell_starts(), "first particle of each cell in the sort order");
  v.value("neighbors/compact", list_.compact, "bool: entries in neighbors/offset, else neighbors/index");
  v.array("neighbors/offset", list_.offset, "neighbour of particle i: i + offset - 32768 (compact lists)");
  v.array("neighbors/index", list_.index, "particle index (plain lists)");
  for (int k = 0; k < 3; ++k)
    v.array(kStagedNames[k], grid_->staged(k), "m from the domain's lower corner, single precision, at the build");
  v.value("neighbors/age", list_age_, "steps since the build; -1: none");
  v.value("neighbors/builds", list_builds_, "1");
  v.array("projections/markers", proj_markers_, "particle index of each Approach 1 marker with a projection point");
  v.array("projections/slot", proj_slot_, "index into projections/markers per particle, -1: none");
  v.array("projections/start", proj_list_.start, "index into projections/index");
  v.array("projections/counts", proj_list_.counts, "entries of the list from projections/start");
  v.array("projections/index", proj_list_.index, "particle index");
  v.array("projections/at_build", proj_at_build_, "m");
  v.array("contacts/start", contact_.start, "index into contacts/index");
  v.array("contacts/counts", contact_.counts, "entries of the list from contacts/start");
  v.array("contacts/index", contact_.index, "particle index");
  v.array("contacts/wet", wet_, "1");
  v.array("contacts/wet_prev", wet_prev_, "1");
  v.array("contacts/p_prev", p_prev_, "Pa");
  for (std::size_t g = 0; g < groups_.size(); ++g) {
    BoundaryGroup& grp = groups_[g];
    const std::string at = "groups/" + std::to_string(g) + "/";
    v.label(at, grp.def.name);
    v.value(at + "p_WG", grp.state.p_WG, "m");
    v.value(at + "q_WG", grp.state.q_WG, "quaternion (x, y, z, w)");
    v.value(at + "v_WG", grp.state.v_WG, "m/s");
    v.value(at + "w_WG", grp.state.w_WG, "rad/s");
    v.value(at + "a_WG", grp.state.a_WG, "m/s^2");
    v.value(at + "alpha_WG", grp.state.alpha_WG, "rad/s^2");
    v.value(at + "force", grp.force, "N");
    v.value(at + "torque", grp.torque, "N m");
    v.value(at + "markers", grp.markers, "1");
  }
}

}  // namespace sph

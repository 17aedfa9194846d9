#include "sph/fluid_system.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <span>
#include <stdexcept>
#include <limits>
#include <numbers>
#include <type_traits>
#include <unordered_map>
#include <omp.h>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace sph {

using internal::concat;
using internal::fmt;

namespace {

using Clock = std::chrono::steady_clock;

// Adds the wall time of a scope to one stage.
class StageTimer {
 public:
  StageTimer(StageTimes& t, int stage) : t_(t), stage_(stage), start_(Clock::now()) {}
  ~StageTimer() {
    t_.seconds[stage_] += std::chrono::duration<double>(Clock::now() - start_).count();
  }

 private:
  StageTimes& t_;
  int stage_;
  Clock::time_point start_;
};

enum Stage { kIntegrate, kMotion, kSort, kNeighbours, kEosBce, kFluid, kMarker, kReduce, kCheck };

FluidParams validated(const FluidParams& f) {
  require_positive("FluidParams::rho0", f.rho0);
  require_positive("FluidParams::nu", f.nu);
  require_positive("FluidParams::gamma", f.gamma);
  if (!(f.c0 >= 0.0)) throw InputError(concat("FluidParams::c0 must be > 0, got ", f.c0));
  if (f.c0 == 0.0) {
    if (!(f.v_max > 0.0) || !(f.c_factor > 0.0))
      throw InputError(concat("FluidParams::c0 must be > 0, or FluidParams::v_max and "
                              "FluidParams::c_factor both > 0, got c0 ", f.c0,
                              ", v_max ", f.v_max, ", c_factor ", f.c_factor));
  }
  return f;
}

const SolverSettings& validated(const SolverSettings& s) {
  require_positive("SolverSettings::dx", s.dx);
  require_positive("SolverSettings::h_over_dx", s.h_over_dx);
  require_non_negative("SolverSettings::epsilon", s.epsilon);
  require_non_negative("SolverSettings::artificial_viscosity", s.artificial_viscosity);
  if (!(s.xsph >= 0.0 && s.xsph <= 1.0))
    throw InputError(concat("SolverSettings::xsph must be in [0, 1], got ", s.xsph));
  if (s.shepard_every < 0)
    throw InputError(concat("SolverSettings::shepard_every must be >= 0, got ", s.shepard_every));
  if (!(s.cfl > 0.0 && s.cfl <= 1.0))
    throw InputError(concat("SolverSettings::cfl must be in (0, 1], got ", s.cfl));
  require_positive("SolverSettings::viscous_factor", s.viscous_factor);
  require_positive("SolverSettings::force_factor", s.force_factor);
  require_non_negative("SolverSettings::fixed_dt", s.fixed_dt);
  require_non_negative("SolverSettings::body_force_ramp", s.body_force_ramp);
  require_non_negative("SolverSettings::diffusion_delta", s.diffusion_delta);
  if (!(s.density_min >= 0.0 && s.density_min < 1.0))
    throw InputError(concat("SolverSettings::density_min must be in [0, 1), got ", s.density_min));
  if (!(s.density_max > 1.0))
    throw InputError(concat("SolverSettings::density_max must be > 1, got ", s.density_max));
  if (!(s.max_lost_fraction >= 0.0 && s.max_lost_fraction <= 1.0))
    throw InputError(concat("SolverSettings::max_lost_fraction must be in [0, 1], got ",
                            s.max_lost_fraction));
  if (s.threads < 0) throw InputError(concat("SolverSettings::threads must be >= 0, got ", s.threads));
  for (int k = 0; k < 3; ++k)
    if (!std::isfinite(s.body_force[k]))
      throw InputError(concat("SolverSettings::body_force must be finite, got ", fmt(s.body_force)));
  return s;
}

// The settings a FluidSystem runs with: validated, DensityDiffusion::Auto resolved.
SolverSettings prepared(const SolverSettings& given) {
  SolverSettings s = validated(given);
  if (s.density_diffusion == DensityDiffusion::Auto) {
    bool hydrostatic = !s.body_force.isZero(0.0) && s.shepard_every == 0;
    for (int k = 0; k < 3; ++k)
      if (s.domain.periodic[k] && s.body_force[k] != 0.0) hydrostatic = false;
    s.density_diffusion = hydrostatic ? DensityDiffusion::Fourtakas : DensityDiffusion::None;
  }
  return s;
}

const char* kind_name(Kind k) {
  switch (k) {
    case Kind::Fluid: return "fluid particle";
    case Kind::Wall: return "wall marker";
    case Kind::Body: return "body marker";
  }
  return "particle";
}

bool finite(const Vec3& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }

}  // namespace

double StageTimes::total() const {
  double s = 0.0;
  for (double x : seconds) s += x;
  return s;
}

std::vector<MemoryPart> FluidSystem::memory_use() const {
  std::vector<MemoryPart> parts;
  for (const ParticleSet::Field& f : ps_.fields()) parts.push_back({"particles/" + f.name, f.bytes()});
  for (const ParticleSet::Field& f : ps_.marker_fields()) parts.push_back({"markers/" + f.name, f.bytes()});
  for (const ParticleSet::Field& f : ps_.fluid_fields()) parts.push_back({"fluid/" + f.name, f.bytes()});
  parts.push_back({"particles/reorder buffers", ps_.buffer_bytes()});
  const auto bytes = [](const auto& v) { return v.capacity() * sizeof(v[0]); };
  parts.push_back({"neighbours/start, counts", bytes(list_.start) + bytes(list_.counts)});
  // The packed fluid lists, and the other lists (the markers', or all of an unpacked list).
  parts.push_back({"neighbours/packed", bytes(list_.packed_entries)});
  parts.push_back({"neighbours/index", bytes(list_.index) + bytes(list_.offset)});
  parts.push_back({"neighbours/grid scratch", grid_ ? grid_->scratch_bytes() : 0});
  parts.push_back({"contacts", bytes(contact_.start) + bytes(contact_.counts) + bytes(contact_.index) + bytes(contact_count_) +
                                   bytes(contact_body_start_) + bytes(contact_body_index_) +
                                   bytes(contact_fill_) + bytes(wet_) + bytes(wet_prev_) +
                                   bytes(p_prev_) + bytes(wet_scratch_)});
  parts.push_back({"pair inputs (p/rho^2 or rho/c^2, m/rho)", bytes(p_over_rho2_) + bytes(volume_)});
  parts.push_back({"pair moments, marker forces", bytes(pair_moment_) + bytes(marker_acc_)});
  parts.push_back({"xsph", bytes(xsph_)});
  parts.push_back({"projection lists (Approach 1)", bytes(proj_markers_) + bytes(proj_slot_) +
                                                       bytes(proj_list_.start) + bytes(proj_list_.counts) +
                                                       bytes(proj_list_.index) + bytes(proj_at_build_) +
                                                       bytes(proj_found_)});
  std::size_t staging = 0;
  for (const auto& b : staging_) staging += bytes(b);
  for (const auto& b : unpacked_) staging += bytes(b);
  parts.push_back({"momentum staging", staging});
  parts.push_back({"other scratch (shepard)", bytes(shepard_scratch_)});
  return parts;
}

Real lattice_skin(Real h_over_dx) {
  constexpr Real kSkin = 0.07, kLeast = 0.03;
  constexpr Real kInside = 0.999;  // the list radius as a fraction of the shell's
  const Real support = 2.0 * h_over_dx;  // in dx (both kernels)
  // The lattice's distances sqrt(n), n = i^2 + j^2 + k^2, in dx, from the first past the
  // least skin on: the first that a skin of kSkin would hold sets a smaller one.
  const int n_hi = static_cast<int>(std::ceil(support * support * (1.0 + kSkin) * (1.0 + kSkin)));
  for (int n = 1; n <= n_hi; ++n) {
    bool on_lattice = false;
    for (int i = 0; i * i <= n && !on_lattice; ++i)
      for (int j = 0; i * i + j * j <= n && !on_lattice; ++j) {
        const int k2 = n - i * i - j * j;
        const int k = static_cast<int>(std::lround(std::sqrt(Real(k2))));
        on_lattice = k * k == k2;
      }
    const Real r = std::sqrt(Real(n));
    if (!on_lattice || !(kInside * r > support * (1.0 + kLeast))) continue;
    return r < support * (1.0 + kSkin) ? kInside * r / support - 1.0 : kSkin;
  }
  return kSkin;
}

const char* to_string(DensityDiffusion d) {
  switch (d) {
    case DensityDiffusion::None: return "none";
    case DensityDiffusion::Molteni: return "molteni";
    case DensityDiffusion::Fourtakas: return "fourtakas";
    case DensityDiffusion::Auto: return "auto";
  }
  return "none";
}

DensityDiffusion default_density_diffusion() {
#ifdef SPHFSI_DEFAULT_DENSITY_DIFFUSION
  static const DensityDiffusion d = density_diffusion_from_string(SPHFSI_DEFAULT_DENSITY_DIFFUSION);
  return d;
#else
  return DensityDiffusion::Auto;
#endif
}

const char* to_string(NoSlip n) {
  switch (n) {
    case NoSlip::Mirror: return "mirror";
    case NoSlip::Linear: return "linear";
  }
  return "?";
}

NoSlip no_slip_from_string(const std::string& name) {
  if (name == "mirror") return NoSlip::Mirror;
  if (name == "linear") return NoSlip::Linear;
  throw InputError("no_slip must be \"mirror\" or \"linear\", got \"" + name + "\"");
}

DensityDiffusion density_diffusion_from_string(const std::string& name) {
  if (name == "none") return DensityDiffusion::None;
  if (name == "molteni") return DensityDiffusion::Molteni;
  if (name == "fourtakas") return DensityDiffusion::Fourtakas;
  if (name == "auto") return DensityDiffusion::Auto;
  throw InputError("solver.density_diffusion must be \"auto\", \"none\", \"molteni\" or \"fourtakas\", got \"" +
                   name + "\"");
}

const char* to_string(OutflowPolicy o) { return o == OutflowPolicy::Remove ? "remove" : "stop"; }

OutflowPolicy outflow_from_string(const std::string& name) {
  if (name == "remove") return OutflowPolicy::Remove;
  if (name == "stop") return OutflowPolicy::Stop;
  throw InputError("solver.out_of_domain must be \"remove\" or \"stop\", got \"" + name + "\"");
}

const char* to_string(BceApproach a) {
  return a == BceApproach::Projection ? "approach1" : "approach2";
}

const char* to_string(GroupMotion m) {
  switch (m) {
    case GroupMotion::Fixed: return "fixed";
    case GroupMotion::Prescribed: return "prescribed";
    case GroupMotion::Body: return "body";
  }
  return "?";
}

FluidSystem::FluidSystem(const FluidParams& fluid, const SolverSettings& settings)
    : fluid_(validated(fluid)),
      settings_(prepared(settings)),
      kernel_(settings.kernel, settings.h_over_dx * settings.dx),
      eos_(fluid.rho0, fluid_.sound_speed(), fluid.gamma) {
  if (settings_.neighbor_skin) require_non_negative("SolverSettings::neighbor_skin", *settings_.neighbor_skin);
  skin_ = settings_.neighbor_skin ? *settings_.neighbor_skin : lattice_skin(settings_.h_over_dx);
  if (settings_.max_list_age < 1)
    throw InputError(concat("SolverSettings::max_list_age must be >= 1, got ", settings_.max_list_age));
  grid_ = std::make_unique<NeighborGrid>(settings_.domain, kernel_.support(),
                                         kernel_.support() * (1.0 + skin_));
  threads_ = settings_.threads > 0 ? settings_.threads : omp_get_max_threads();
  staging_.resize(threads_);
  // The lattice's second moment of the kernel gradient, -sum_d V d_x^2 F(|d|) (1 in the
  // continuum): markers of two groups lie on lattices, and the pressure force across their
  // contact is this sum times p A.
  const Real dx = settings_.dx;
  const int reach = static_cast<int>(std::ceil(kernel_.support() / dx));
  Real m = 0.0;
  for (int i = -reach; i <= reach; ++i)
    for (int j = -reach; j <= reach; ++j)
      for (int k = -reach; k <= reach; ++k) {
        const Real r = dx * std::sqrt(Real(i * i + j * j + k * k));
        if (r > 0.0 && r < kernel_.support()) m -= dx * dx * dx * (dx * i) * (dx * i) * kernel_.F(r);
      }
  contact_scale_ = m > 0.0 ? 1.0 / m : 1.0;
  inv_rho0_sq_ = 1.0 / (fluid_.rho0 * fluid_.rho0);
  // The marker fields that some pass reads (add_group turns on the rest as groups need them):
  // the projection points for the marker contacts and the linear no-slip.
  ps_.keep_marker_fields(false, settings_.marker_contact || settings_.no_slip == NoSlip::Linear);
}

int FluidSystem::add_group(const GroupDef& def) {
  if (initialized_) throw InputError("groups must be added before the first step");
  const RigidState& s = def.initial;
  const std::string who = def.name.empty() ? std::string("GroupDef") : concat("group '", def.name, "': GroupDef");
  if (groups_.size() > static_cast<std::size_t>(std::numeric_limits<GroupIndex>::max()))
    throw InputError(concat(who, ": a scene holds at most ", std::numeric_limits<GroupIndex>::max() + 1,
                            " boundary groups (walls and bodies), this would be group ", groups_.size() + 1));
  if (!finite(s.p_WG) || !finite(s.v_WG) || !finite(s.w_WG) || !finite(s.a_WG) || !finite(s.alpha_WG) ||
      !std::isfinite(s.q_WG.norm()))
    throw InputError(concat(who, "::initial must be finite, got p_WG ", fmt(s.p_WG), ", v_WG ", fmt(s.v_WG),
                            ", w_WG ", fmt(s.w_WG)));
  if (std::abs(s.q_WG.norm() - 1.0) > 1e-6)
    throw InputError(concat(who, "::initial.q_WG must be a unit quaternion, got norm ", s.q_WG.norm()));
  if (def.motion && def.moves != GroupMotion::Prescribed)
    throw InputError(concat(who, "::motion must be empty unless moves is prescribed, got moves ",
                            to_string(def.moves)));
  if (def.moves == GroupMotion::Fixed &&
      (s.v_WG.squaredNorm() > 0.0 || s.w_WG.squaredNorm() > 0.0 || s.a_WG.squaredNorm() > 0.0 ||
       s.alpha_WG.squaredNorm() > 0.0))
    throw InputError(concat(who, "::initial velocities must be zero for a fixed group, got v_WG ", fmt(s.v_WG),
                            ", w_WG ", fmt(s.w_WG), " (moves = prescribed makes the group move)"));
  BoundaryGroup g;
  g.def = def;
  g.state = def.initial;
  groups_.push_back(std::move(g));
  // A moving group's markers need their body-frame positions and wall accelerations; an
  // Approach 1 group's, their projection points. (Markers added before have neither motion
  // nor a projection that is read: the neutral values serve them.)
  ps_.keep_marker_fields(ps_.has_motion_fields() || def.moves != GroupMotion::Fixed,
                         ps_.has_projections() || def.approach == BceApproach::Projection);
  return static_cast<int>(groups_.size()) - 1;
}

void FluidSystem::set_group_state(int g, const RigidState& s) {
  if (g < 0 || g >= group_count())
    throw InputError(concat("marker group must be in [0, ", group_count(), "), got ", g));
  if (!groups_[g].is_body())
    throw InputError(concat("group '", groups_[g].name(), "' is moved by the coupling only if it is a body, got moves ",
                            to_string(groups_[g].def.moves)));
  groups_[g].state = s;
  state_checked_ = false;
}

void FluidSystem::add_marker(int g, const Vec3& x_G, const Vec3& proj_G) {
  if (g < 0 || g >= group_count())
    throw InputError(concat("marker group must be in [0, ", group_count(), "), got ", g));
  if (!finite(x_G)) throw InputError(concat("marker position must be finite, got ", fmt(x_G)));
  const BoundaryGroup& grp = groups_[g];
  const Real m = fluid_.rho0 * std::pow(settings_.dx, 3);
  const Vec3 x_W = grp.state.q_WG * x_G + grp.state.p_WG;
  const std::size_t i = ps_.add(grp.is_body() ? Kind::Body : Kind::Wall, x_W, grp.state.v_WG,
                                fluid_.rho0, m, g);
  const std::int32_t r = ps_.row[i];
  if (ps_.has_motion_fields()) ps_.pos_body[r] = x_G;
  if (ps_.has_projections()) {
    if (ps_.has_motion_fields()) ps_.proj_body[r] = proj_G;
    ps_.proj[r] = finite(proj_G) ? Vec3(grp.state.q_WG * proj_G + grp.state.p_WG) : proj_G;
  }
  ++groups_[g].markers;
  initialized_ = false;
  state_checked_ = false;
}

namespace {

bool strictly_inside(const SolidBox& s, const Vec3& x) {
  return (x.array() > s.lo.array()).all() && (x.array() < s.hi.array()).all();
}

}  // namespace

void FluidSystem::add_solid(const SolidBox& s) {
  if (s.group < 0 || s.group >= group_count())
    throw InputError(concat("solid's group must be in [0, ", group_count(), "), got ", s.group));
  if (!finite(s.lo) || !finite(s.hi) || !(s.hi.array() > s.lo.array()).all())
    throw InputError(concat("solid of group '", groups_[s.group].def.name, "' must have finite lo < hi, got lo ",
                            fmt(s.lo), ", hi ", fmt(s.hi)));
  require_positive("solid's thickness", s.thickness);
  solids_.push_back(s);
  const BoundaryGroup& grp = groups_[s.group];
  const RigidState& f = grp.state;  // a fixed group's frame never changes
  solid_in_world_.push_back(!grp.moving() && f.p_WG == Vec3::Zero() &&
                            f.q_WG.coeffs() == Eigen::Quaterniond::Identity().coeffs());
  // A box's face is buried when the point half a spacing beyond its middle lies in another
  // fixed solid or out of the domain (a column standing on a tank's floor, a plane wall's edges
  // against the tank's walls): no fluid comes in by it. Solids added later bury faces too, so
  // all are looked at again. A moving solid's faces are never buried by another solid: it may
  // leave. A box that spans a periodic axis (a plane wall's slab, a sliding floor) has no faces
  // along it: its images meet there, so both are buried, fixed or moving (else next to them the
  // nearest face would be one that does not face the fluid, and nothing would hold fluid there).
  solid_buried_.assign(solids_.size(), std::array<bool, 6>{});
  const Domain& dom = settings_.domain;
  for (std::size_t k = 0; k < solids_.size(); ++k) {
    const SolidBox& b = solids_[k];
    if (b.fluid_inside) continue;
    const RigidState& fk = groups_[b.group].state;
    const bool aligned = fk.q_WG.coeffs() == Eigen::Quaterniond::Identity().coeffs();
    for (int face = 0; face < 6; ++face) {
      const int a = face / 2;
      const Real L = dom.hi[a] - dom.lo[a];
      if (dom.periodic[a] && aligned && b.hi[a] - b.lo[a] >= L * (1.0 - 1e-9)) {
        solid_buried_[k][face] = true;
        continue;
      }
      if (groups_[b.group].moving()) continue;
      Vec3 p = 0.5 * (b.lo + b.hi);
      p[a] = face % 2 == 0 ? b.lo[a] - 0.5 * settings_.dx : b.hi[a] + 0.5 * settings_.dx;
      solid_buried_[k][face] = behind_solid(k, solid_in_world_[k] ? p : Vec3(fk.q_WG * p + fk.p_WG));
    }
  }
}

void FluidSystem::add_solid(const SolidShape& s) {
  if (s.group < 0 || s.group >= group_count() || !groups_[s.group].is_body())
    throw InputError(concat("solid shape's group must be a body's, got ", s.group));
  if (!s.depth) throw InputError(concat("solid shape of body '", groups_[s.group].def.name, "' must have a depth function"));
  require_positive("solid shape's reach", s.reach);
  solid_shapes_.push_back(s);
}

bool FluidSystem::behind_solid(std::size_t k, const Vec3& x_W) const {
  const Domain& dom = settings_.domain;
  for (int a = 0; a < 3; ++a)
    if (!dom.periodic[a] && (x_W[a] < dom.lo[a] || x_W[a] > dom.hi[a])) return true;
  for (std::size_t o = 0; o < solids_.size(); ++o) {
    const SolidBox& t = solids_[o];
    if (o == k || groups_[t.group].moving()) continue;  // a moving wall may leave: it buries nothing
    const RigidState& f = groups_[t.group].state;
    const Vec3 x = solid_in_world_[o] ? x_W : Vec3(f.q_WG.conjugate() * (x_W - f.p_WG));
    Vec3 into;
    if (t.fluid_inside ? solid_depth(t, dom.periodic, x, into) > 0.0 : strictly_inside(t, x)) return true;
  }
  return false;
}

Real solid_depth(const SolidBox& s, const std::array<bool, 3>& periodic, const Vec3& x, Vec3& into,
                 const std::array<bool, 6>& buried, Real seam) {
  into = Vec3::Zero();
  bool in_box = strictly_inside(s, x);
  if (!in_box && !s.fluid_inside && seam > 0.0) {
    // Across a buried face, the seam between it and the first marker layer of the solid that
    // buries it (a column's foot on a floor) is the solid's too.
    in_box = true;
    for (int a = 0; a < 3 && in_box; ++a)
      in_box = x[a] > s.lo[a] - (buried[2 * a] ? seam : 0.0) && x[a] < s.hi[a] + (buried[2 * a + 1] ? seam : 0.0);
  }
  if (s.fluid_inside) {
    if (in_box) return 0.0;  // in the fluid region (most fluid, at once)
    // Beyond the fluid region's marked faces: the offset u from its nearest point.
    Vec3 u = Vec3::Zero();
    for (int a = 0; a < 3; ++a) {
      if (periodic[a]) continue;
      const bool below = x[a] < s.lo[a], above = x[a] > s.hi[a];
      if ((below && !s.faces[2 * a]) || (above && !s.faces[2 * a + 1])) return 0.0;  // over an open top
      if (below) u[a] = x[a] - s.lo[a];
      if (above) u[a] = x[a] - s.hi[a];
    }
    // The depth from the fluid region along the worst axis, as the markers fill the shell's
    // edges and corners; the shell's other surfaces are its outer skin and, under an open top,
    // its rim. The nearest of the three is the side the particle came in by.
    int worst = 0;
    for (int a = 1; a < 3; ++a)
      if (std::abs(u[a]) > std::abs(u[worst])) worst = a;
    const Real inner = std::abs(u[worst]);
    if (!(inner > 0.0) || inner > s.thickness) return 0.0;
    const Real outer = s.thickness - inner;
    const Real rim = !s.faces[5] && !periodic[2] ? s.hi.z() - x.z() : std::numeric_limits<Real>::infinity();
    if (inner <= outer && inner <= rim) {
      // Deeper is away from the fluid region along every axis it lies beyond.
      for (int a = 0; a < 3; ++a) into[a] = u[a] > 0.0 ? 1.0 : u[a] < 0.0 ? -1.0 : 0.0;
      return inner;
    }
    if (rim <= outer) {  // over the rim of an open top: deeper is down
      into.z() = -1.0;
      return rim;
    }
    into[worst] = u[worst] > 0.0 ? -1.0 : 1.0;  // from outside: deeper is towards the fluid region
    return outer;
  }
  if (!in_box) return 0.0;
  // The nearest face that is not buried in another solid: the side the particle came in by.
  // Only a marked face (one that faces the fluid) gives a depth; nearer an unmarked one (a
  // plane wall's back or free edge), the particle is left to the markers' pressure.
  Real depth = std::numeric_limits<Real>::infinity();
  int face = -1;
  for (int f = 0; f < 6; ++f) {
    if (buried[f]) continue;
    const int a = f / 2;
    const Real d = f % 2 == 0 ? x[a] - s.lo[a] : s.hi[a] - x[a];
    if (d < depth) depth = d, face = f;
  }
  if (face < 0 || !s.faces[face] || depth > s.thickness) return 0.0;
  into[face / 2] = face % 2 == 0 ? 1.0 : -1.0;
  return depth;
}

int FluidSystem::backstop(std::size_t i) {
  // A fluid centre past the first marker layer's plane (dx/2 beyond the surface) of a wall
  // (fixed or sliding) or a body loses the part of its half-step velocity relative to the solid that takes
  // it deeper, so that it drifts no further in; the solid's pressure then has it to push out.
  // A wall's markers sum the same from either side of their middle, so past it their pressure
  // would push an intruder out through the back; the solid's own faces say where the fluid is
  // at any depth, edges and corners.
  const Real first_layer = 0.5 * settings_.dx;
  int turned = 0;
  for (std::size_t k = 0; k < solids_.size(); ++k) {
    const SolidBox& s = solids_[k];
    const BoundaryGroup& grp = groups_[s.group];
    const RigidState& f = grp.state;
    // The walls' own frame is the world's (solid_in_world_): then no transform per particle.
    const bool world = solid_in_world_[k];
    const bool moving = grp.moving(), body = grp.is_body();
    // A moving frame: the offset from its origin by the nearest image, as its markers'.
    // (A body's or a sliding wall's origin may be periods away: it is wrapped first.)
    const Vec3 r = moving ? grid_->separation(ps_.pos[i], grid_->wrap(f.p_WG)) : Vec3(ps_.pos[i] - f.p_WG);
    if (body && r.squaredNorm() > s.lo.cwiseAbs().cwiseMax(s.hi.cwiseAbs()).squaredNorm())
      continue;  // beyond the farthest corner of the body's box: cheaper than the rotation
    Vec3 x = world ? ps_.pos[i] : Vec3(f.q_WG.conjugate() * r);
    if (moving && !body && f.q_WG.coeffs() == Eigen::Quaterniond::Identity().coeffs()) {
      // A sliding wall spans or repeats along a periodic axis: the image of x in its first
      // period from lo (a wall wider than the period covers all of it).
      for (int a = 0; a < 3; ++a) {
        const Real L = grid_->period()[a];
        if (settings_.domain.periodic[a] && L > 0.0) x[a] -= L * std::floor((x[a] - s.lo[a]) / L);
      }
    }
    Vec3 into;
    if (!(solid_depth(s, settings_.domain.periodic, x, into, solid_buried_[k], first_layer) > first_layer)) continue;
    // In the seam past a buried face: the box's only where the solid that buries it is behind
    // (under an overhang of the face, or in a gap narrower than dx/2 before a wall, is fluid).
    if (!s.fluid_inside && !strictly_inside(s, x) && !behind_solid(k, ps_.pos[i])) continue;
    // The drift's velocity (v^{n+1/2} and any XSPH term) relative to the solid's at x loses,
    // along each axis on which it takes the particle deeper, its component there: so the depth
    // along no axis grows (at an edge or corner two or three of them). In a rotated frame,
    // along the frame's axes.
    Vec3 drift_W = xsph_.empty() ? ps_.vel[i] : Vec3(ps_.vel[i] + xsph_[i]);
    if (moving) drift_W -= f.v_WG + f.w_WG.cross(r);
    const Vec3 drift = world ? drift_W : Vec3(f.q_WG.conjugate() * drift_W);
    Vec3 cut = Vec3::Zero();
    for (int a = 0; a < 3; ++a)
      if (drift[a] * into[a] > 0.0) cut[a] = drift[a];
    if (cut == Vec3::Zero()) continue;
    turned += take_into_solid(i, s.group, r, world ? cut : Vec3(f.q_WG * cut));
  }
  // Bodies of other shapes: the drift relative to the body loses its part along the direction
  // deeper, if it takes the particle deeper.
  for (const SolidShape& s : solid_shapes_) {
    const RigidState& f = groups_[s.group].state;
    const Vec3 r = grid_->separation(ps_.pos[i], grid_->wrap(f.p_WG));
    if (r.squaredNorm() >= s.reach * s.reach) continue;
    Vec3 into;
    if (!(s.depth(f.q_WG.conjugate() * r, into) > first_layer)) continue;
    const Vec3 drift = (xsph_.empty() ? ps_.vel[i] : Vec3(ps_.vel[i] + xsph_[i])) - f.v_WG - f.w_WG.cross(r);
    const Vec3 into_W = f.q_WG * into;
    const Real deeper = drift.dot(into_W);
    if (deeper > 0.0) turned += take_into_solid(i, s.group, r, deeper * into_W);
  }
  return turned;
}

int FluidSystem::take_into_solid(std::size_t i, int g, const Vec3& r, const Vec3& cut_W) {
  ps_.vel[i] -= cut_W;
  if (!owned(i)) return 0;  // a ghost's owner counts it and hands its momentum on
  const BoundaryGroup& grp = groups_[g];
  if (!grp.track_force()) return 1;
  // The momentum the particle lost goes to the solid, in whole quanta (backstop_quantum).
  const std::array<Real, 2> q = backstop_quantum();
  const Vec3 J = ps_.mass[i] * cut_W, L = r.cross(J);
  std::int64_t* row = backstop_terms_.data() + static_cast<std::size_t>(omp_get_thread_num()) * backstop_row_ +
                      6 * static_cast<std::size_t>(g);
  for (int a = 0; a < 3; ++a) {
    const Real jq = J[a] / q[0], lq = L[a] / q[1];
    // 2^40 quanta is a particle's momentum at 2^8 x the speed of sound: a state gone bad, which
    // the step names after the pass (an exception may not leave the parallel region).
    if (!(std::abs(jq) < 0x1p40 && std::abs(lq) < 0x1p40)) {
#pragma omp critical(sph_backstop_bad)
      if (backstop_bad_.empty())
        backstop_bad_ = concat("the wall backstop's impulse on '", grp.def.name, "' from fluid particle ", ps_.id[i],
                               " at ", fmt(ps_.pos[i]), " is out of range: ", fmt(J), " kg m/s");
      return 1;
    }
    row[a] += std::llround(jq);
    row[3 + a] += std::llround(lq);
  }
  return 1;
}

std::array<Real, 2> FluidSystem::backstop_quantum() const {
  // 2^-32 of a particle's momentum at the speed of sound, and that times a length no arm about
  // a group's origin much exceeds (the domain's largest extent, or its farthest coordinate: a
  // fixed wall's origin is the world's): an event is at most 2^40 quanta (take_into_solid),
  // and a step's sum of them on a process below 2^52 (checked), so that it and the processes'
  // sum of them hold exactly in a double.
  const Real dx = settings_.dx;
  const Real J = std::ldexp(fluid_.rho0 * dx * dx * dx * eos_.c0(), -32);
  const Domain& d = settings_.domain;
  const Real arm = std::max({(d.hi - d.lo).maxCoeff(), d.lo.cwiseAbs().maxCoeff(), d.hi.cwiseAbs().maxCoeff()});
  return {J, J * arm};
}

void FluidSystem::add_fluid(const Vec3& x, const Vec3& v, Real rho) {
  require_positive("fluid particle density", rho);
  if (!finite(x) || !finite(v))
    throw InputError(concat("fluid particle position and velocity must be finite, got ", fmt(x),
                            ", ", fmt(v)));
  ps_.add(Kind::Fluid, x, v, rho, rho * std::pow(settings_.dx, 3));
  ++n_fluid_;
  initialized_ = false;
  state_checked_ = false;
}

std::size_t FluidSystem::add_fluid_box(const Vec3& lo, const Vec3& hi, const Vec3& v) {
  const Real dx = settings_.dx;
  std::array<long, 3> n{};
  for (int k = 0; k < 3; ++k) {
    if (!(hi[k] > lo[k]))
      throw InputError(concat("fluid box must have hi > lo on every axis, got lo ", fmt(lo),
                              ", hi ", fmt(hi)));
    n[k] = std::lround((hi[k] - lo[k]) / dx);
    n[k] = std::max(1L, n[k]);
  }
  std::size_t added = 0;
  for (long k = 0; k < n[2]; ++k)
    for (long j = 0; j < n[1]; ++j)
      for (long i = 0; i < n[0]; ++i) {
        add_fluid(lo + dx * Vec3(i + 0.5, j + 0.5, k + 0.5), v, fluid_.rho0);
        ++added;
      }
  return added;
}

void FluidSystem::set_hydrostatic(Real z_surface, Real g) {
  const Real dx3 = std::pow(settings_.dx, 3);
  for (std::size_t i = 0; i < ps_.size(); ++i) {
    if (ps_.kind[i] != Kind::Fluid) continue;
    const Real p = fluid_.rho0 * g * (z_surface - ps_.pos[i].z());
    ps_.rho[i] = eos_.density(p);
    ps_.p[i] = eos_.pressure(ps_.rho[i]);
    ps_.mass[i] = ps_.rho[i] * dx3;
  }
  state_checked_ = false;
}

Vec3 FluidSystem::body_force_at(Real t) const {
  const Real T = settings_.body_force_ramp;
  if (T <= 0.0 || t >= T) return settings_.body_force;
  return settings_.body_force * 0.5 * (std::sin((-0.5 + t / T) * std::numbers::pi) + 1.0);
}

void FluidSystem::initialize() {
  backstop_terms_.clear();  // a step that threw may have left its impulses
  backstop_bad_.clear();
  if (n_fluid_ == 0)
    throw InputError("the fluid must hold at least one fluid particle, got 0");
  const Domain& d = settings_.domain;
  for (std::size_t i = 0; i < ps_.size(); ++i) {
    if (!d.contains(ps_.pos[i]))
      throw InputError(concat(kind_name(ps_.kind[i]), " ", ps_.id[i], " at ", fmt(ps_.pos[i]),
                              " is outside the domain ", fmt(d.lo), " - ", fmt(d.hi),
                              " along a non-periodic axis"));
    ps_.pos[i] = grid_->wrap(ps_.pos[i]);
  }
  for (int g = 0; g < group_count(); ++g)
    if (groups_[g].moving()) update_group_markers(g);
  if (steps_ == 0) n_fluid_initial_ = n_fluid_;
  index_group_slots();
  if (partition_) {
    n_fluid_global_ = n_fluid_;
    n_markers_global_ = ps_.size() - n_fluid_;
  }
  drop_unread_projections();
  ps_.shrink_to_fit();  // the scene is built: the arrays' growth while adding is not needed
#if defined(__GLIBC__)
  // The arrays' old allocations, freed, stay resident in the allocator's heap; what the first
  // evaluation allocates next (the lists) does not fit all of them, and the process held 8
  // bytes a particle more at its peak (the dam break of bench_dam_break).
  malloc_trim(0);
#endif
  // The fluid's viscous velocity is its velocity (in a step, the predicted one).
  for (std::size_t i = 0; i < ps_.size(); ++i)
    if (ps_.kind[i] == Kind::Fluid) ps_.vvis[i] = ps_.vel[i];
  evaluate();
  if (partition_) {
    // The first evaluation kept this process's particles and ghosts of the whole scene that
    // every process built: the rest of its memory goes back.
    ps_.shrink_to_fit();
    wet_.shrink_to_fit();
  }
  state_checked_ = false;
  initialized_ = true;
}

void FluidSystem::drop_unread_projections() {
  // The projection points are kept while the scene is built (a body group added after the walls
  // makes the marker contacts read the walls' points too); once it is built, a scene that no
  // pass reads them from (no Approach 1 group, no marker contacts, the mirror no-slip) gives
  // them back: 24 bytes a marker, 12 a particle on the dam break.
  bool read = settings_.no_slip == NoSlip::Linear || marker_contacts_on();
  for (const BoundaryGroup& g : groups_) read = read || g.approach() == BceApproach::Projection;
  if (!read) ps_.keep_marker_fields(ps_.has_motion_fields(), false);
}

void FluidSystem::update_group_markers(int g) {
  state_checked_ = false;
  const RigidState& s = groups_.at(g).state;
  const Eigen::Matrix3d R = s.q_WG.toRotationMatrix();
  const std::int64_t n = static_cast<std::int64_t>(ps_.size());
  const bool projections = ps_.has_projections();
#pragma omp parallel for schedule(static) num_threads(threads_)
  for (std::int64_t i = 0; i < n; ++i) {
    if (ps_.group[i] != g) continue;
    const std::int32_t r = ps_.row[i];
    const Vec3 r_W = R * ps_.pos_body[r];
    ps_.pos[i] = grid_->wrap(s.p_WG + r_W);
    ps_.vel[i] = s.v_WG + s.w_WG.cross(r_W);
    ps_.acc_wall[r] = s.a_WG + s.alpha_WG.cross(r_W) + s.w_WG.cross(s.w_WG.cross(r_W));
    if (projections && finite(ps_.proj_body[r])) ps_.proj[r] = grid_->wrap(s.p_WG + R * ps_.proj_body[r]);
  }
}

Real FluidSystem::next_dt() const {
  if (settings_.fixed_dt > 0.0) return settings_.fixed_dt;
  if (state_checked_) return checked_dt_;
  const StateScan s = scan_state();
  return free_dt(s.v2, s.a2);
}

Real FluidSystem::free_dt(Real v2, Real a2) const {
  const Real h = kernel_.h();
  Real dt = settings_.cfl * h / (eos_.c0() + std::sqrt(v2));
  dt = std::min(dt, settings_.viscous_factor * h * h / fluid_.nu);
  if (a2 > 0.0) dt = std::min(dt, settings_.force_factor * std::sqrt(h / std::sqrt(a2)));
  return dt;
}

Real FluidSystem::step() { return step_limited(std::numeric_limits<Real>::infinity()); }
Real FluidSystem::step(Real dt_max) {
  if (!(dt_max > 0.0)) throw InputError(concat("FluidSystem::step: dt_max must be > 0 s, got ", dt_max));
  return step_limited(dt_max);
}

std::size_t FluidSystem::remove_fluid_if(const std::function<bool(const Vec3&)>& inside) {
  if (initialized_ && steps_ > 0) throw InputError("fluid can only be removed before the first step");
  std::vector<std::uint32_t> keep;
  keep.reserve(ps_.size());
  std::size_t removed = 0;
  for (std::size_t i = 0; i < ps_.size(); ++i) {
    if (ps_.kind[i] == Kind::Fluid && inside(ps_.pos[i])) {
      ++removed;
      continue;
    }
    keep.push_back(static_cast<std::uint32_t>(i));
  }
  if (removed == 0) return 0;
  ps_.permute(keep, threads_, {}, false);  // the first step's evaluation computes acc
  for (Vec3& a : ps_.acc) a.setZero();
  n_fluid_ -= removed;
  initialized_ = false;
  state_checked_ = false;
  list_age_ = -1;
  return removed;
}

namespace {

// Points hashed into cubic cells of side c (minimum-image distances on periodic axes), for the
// set-up's queries over a few particles; each cell's points in the order they were added.
class CellHash {
 public:
  CellHash(const NeighborGrid& grid, const Domain& dom, Real c) : grid_(grid), lo_(dom.lo), c_(c) {
    for (int k = 0; k < 3; ++k) {
      periodic_[k] = dom.periodic[k];
      n_[k] = periodic_[k] ? std::max<std::int64_t>(1, static_cast<std::int64_t>(std::floor(dom.length()[k] / c))) : 0;
    }
  }
  void add(std::uint32_t i, const Vec3& x) { cells_[key(cell(x))].push_back(i); }
  // f(j) for every point j added whose cell is within one of x's (the caller tests distances).
  template <class F>
  void near(const Vec3& x, F&& f) const {
    const std::array<std::int64_t, 3> c = cell(x);
    std::array<std::int64_t, 27> seen;  // the cells visited: on short periods one comes round twice
    int n_seen = 0;
    for (int a = -1; a <= 1; ++a)
      for (int b = -1; b <= 1; ++b)
        for (int e = -1; e <= 1; ++e) {
          const std::int64_t k = key({c[0] + a, c[1] + b, c[2] + e});
          if (std::find(seen.begin(), seen.begin() + n_seen, k) != seen.begin() + n_seen) continue;
          seen[n_seen++] = k;
          const auto it = cells_.find(k);
          if (it != cells_.end())
            for (std::uint32_t j : it->second) f(j);
        }
  }

 private:
  std::array<std::int64_t, 3> cell(const Vec3& x) const {
    std::array<std::int64_t, 3> c{};
    const Vec3 w = grid_.wrap(x);
    for (int k = 0; k < 3; ++k) c[k] = static_cast<std::int64_t>(std::floor((w[k] - lo_[k]) / c_));
    return c;
  }
  std::int64_t key(std::array<std::int64_t, 3> c) const {
    for (int k = 0; k < 3; ++k)
      if (periodic_[k]) c[k] = ((c[k] % n_[k]) + n_[k]) % n_[k];
    return ((c[0] + (1 << 20)) << 42) ^ ((c[1] + (1 << 20)) << 21) ^ (c[2] + (1 << 20));
  }
  const NeighborGrid& grid_;
  Vec3 lo_;
  Real c_;
  std::array<bool, 3> periodic_{};
  std::array<std::int64_t, 3> n_{};
  std::unordered_map<std::int64_t, std::vector<std::uint32_t>> cells_;
};

}  // namespace

Real FluidSystem::relax_fluid_near(int g, int iterations, Real band) {
  if (steps_ > 0) throw InputError(concat("fluid can only be relaxed before the first step, at step ", steps_));
  if (g < 0 || g >= group_count())
    throw InputError(concat("relax_fluid_near: marker group must be in [0, ", group_count(), "), got ", g));
  if (iterations < 0) throw InputError(concat("relax_fluid_near: iterations must be >= 0, got ", iterations));
  if (!(band > 0.0 && band <= 10.0))
    throw InputError(concat("relax_fluid_near: band must be in (0, 10] spacings, got ", band));
  if (iterations == 0) return 0.0;
  const Real dx = settings_.dx, h = kernel_.h(), sup = kernel_.support(), V = dx * dx * dx;
  const Real reach = band * dx;
  // The fluid within the band of the group's markers moves; it and everything within a
  // support (and a spacing to spare: the moving fluid shifts less than that) are its neighbours.
  CellHash markers(*grid_, settings_.domain, reach);
  for (std::size_t i = 0; i < ps_.size(); ++i)
    if (ps_.kind[i] != Kind::Fluid && ps_.group[i] == g) markers.add(static_cast<std::uint32_t>(i), ps_.pos[i]);
  std::vector<std::uint32_t> moving;
  for (std::size_t i = 0; i < ps_.size(); ++i) {
    if (ps_.kind[i] != Kind::Fluid) continue;
    bool in = false;
    markers.near(ps_.pos[i], [&](std::uint32_t j) {
      in = in || grid_->separation(ps_.pos[i], ps_.pos[j]).squaredNorm() < reach * reach;
    });
    if (in) moving.push_back(static_cast<std::uint32_t>(i));
  }
  if (moving.empty()) return 0.0;
  const Real around = sup + dx;
  CellHash movers(*grid_, settings_.domain, around);
  for (std::uint32_t i : moving) movers.add(i, ps_.pos[i]);
  std::vector<std::uint32_t> pool;  // the moving fluid's possible neighbours, ascending
  for (std::size_t j = 0; j < ps_.size(); ++j) {
    bool in = false;
    movers.near(ps_.pos[j], [&](std::uint32_t i) {
      in = in || grid_->separation(ps_.pos[i], ps_.pos[j]).squaredNorm() < around * around;
    });
    if (in) pool.push_back(static_cast<std::uint32_t>(j));
  }
  const Real cap = 0.05 * dx, W0 = kernel_.W(0.0);
  // Each moving particle's candidates within a support and a skin, built again once the moving
  // fluid has shifted by half the skin since (two particles close in by at most twice the
  // largest shift): with shifts capped at cap, about every ten iterations instead of a hash of
  // the pool each one. Each particle's candidates in the hash's order, those within the
  // support at the build first: the sums' order is fixed by the list, whatever the threads.
  const Real skin = dx, reach_list = sup + skin;
  std::vector<std::uint32_t> first(moving.size() + 1), cand, beyond;
  std::vector<Real> since(moving.size());  // the shift of each moving particle since the build
  const std::int64_t nm = static_cast<std::int64_t>(moving.size());
  std::vector<Vec3> shift(moving.size());
  Real largest = 0.0, drift = 0.5 * skin;  // drift: the largest shift since the build
  for (int it = 0; it < iterations; ++it) {
    if (drift >= 0.5 * skin) {
      CellHash at(*grid_, settings_.domain, reach_list);
      for (std::uint32_t j : pool) at.add(j, ps_.pos[j]);
      cand.clear();
      for (std::size_t k = 0; k < moving.size(); ++k) {
        first[k] = static_cast<std::uint32_t>(cand.size());
        const std::uint32_t i = moving[k];
        // Those within the support first: the loop's test of the distance then goes the same
        // way for runs of candidates (one taken at random costs more than the kernel).
        beyond.clear();
        at.near(ps_.pos[i], [&](std::uint32_t j) {
          if (j == i) return;
          const Real r2 = grid_->separation(ps_.pos[i], ps_.pos[j]).squaredNorm();
          if (r2 < sup * sup) cand.push_back(j);
          else if (r2 < reach_list * reach_list) beyond.push_back(j);
        });
        cand.insert(cand.end(), beyond.begin(), beyond.end());
      }
      first[moving.size()] = static_cast<std::uint32_t>(cand.size());
      std::fill(since.begin(), since.end(), 0.0);
      drift = 0.0;
    }
    largest = 0.0;
#pragma omp parallel for schedule(static) num_threads(threads_) reduction(max : largest)
    for (std::int64_t k = 0; k < nm; ++k) {
      const std::uint32_t i = moving[k];
      Vec3 grad = Vec3::Zero();
      Real sum = W0;
      for (std::uint32_t c = first[k]; c < first[k + 1]; ++c) {
        const std::uint32_t j = cand[c];
        const Vec3 xij = grid_->separation(ps_.pos[i], ps_.pos[j]);
        const Real r2 = xij.squaredNorm();
        if (r2 >= sup * sup) continue;
        const Real r = std::sqrt(r2);
        grad += kernel_.F(r) * xij;
        sum += kernel_.W(r);
      }
      Vec3 d = Vec3::Zero();
      if (V * sum >= 0.95) {  // not at a free surface
        d = -0.2 * h * h * V * grad;
        const Real n = d.norm();
        if (n > cap) d *= cap / n;
      }
      shift[k] = d;
      largest = std::max(largest, d.norm());
    }
    for (std::size_t k = 0; k < moving.size(); ++k) {
      ps_.pos[moving[k]] = grid_->wrap(ps_.pos[moving[k]] + shift[k]);
      since[k] += shift[k].norm();
      drift = std::max(drift, since[k]);
    }
  }
  initialized_ = false;
  state_checked_ = false;
  list_age_ = -1;
  return largest;
}

void FluidSystem::advance_to(Real t_end) {
  if (!initialized_) initialize();
  while (time_ < t_end - 1e-12 * std::abs(t_end)) {
    // The last two steps share what is left: no sliver of a step at the end.
    const Real left = t_end - time_, dt = next_dt();
    step_limited(left <= dt ? left : left < 2.0 * dt ? 0.5 * left : dt);
  }
}

Real FluidSystem::step_limited(Real dt_max) {
  if (!initialized_) initialize();
  {
    // The state as the user (or the coupling) left it: a NaN put in between steps is named
    // here, before the pair loops spread it to the neighbours. The state the last step ended
    // with was checked there, and its step computed in the same pass: unless it was changed
    // through the API since, neither is done again.
    StageTimer t(times_, kCheck);
    if (!state_checked_) checked_dt_ = check_state(steps_ + 1, scan_state());
    state_checked_ = false;  // this step changes the state from here on
  }
  const Real dt_free = settings_.fixed_dt > 0.0 ? settings_.fixed_dt : checked_dt_;
  if (first_dt_ == 0.0) first_dt_ = dt_free;
  if (!(dt_free >= settings_.min_dt_ratio * first_dt_))
    throw StateError(concat("step ", steps_ + 1, " (t = ", time_, " s): the time step collapsed to ",
                            dt_free, " s, below ", settings_.min_dt_ratio, " of the first step (",
                            first_dt_, " s)"));
  const Real dt = std::min(dt_free, dt_max);
  const Real half = 0.5 * dt;
  const std::int64_t n = static_cast<std::int64_t>(ps_.size());
  // Kick-drift-kick (Stormer-Verlet) with the density as a configuration variable:
  //   v^{n+1/2} = v^n + dt/2 a^n                                  (held in vel)
  //   rho^{n+1} = rho^n + dt (drho/dt)(x^{n+1/2}, v^{n+1/2})      continuity, Eq. (4)
  //   x^{n+1}   = x^n + dt (v^{n+1/2} + XSPH)
  //   a^{n+1}   = a(x^{n+1}, rho^{n+1}), viscous terms at v^{n+1/2} + dt/2 a^n
  //   v^{n+1}   = v^{n+1/2} + dt/2 a^{n+1}
  // Second order, and symplectic for the acoustic (rho, v) coupling, so sound waves neither
  // grow nor decay numerically (Heun or midpoint updates of rho and v together amplify them).
  // The fluid's vel holds v^{n+1/2} from the first kick to the second, and vvis the predicted
  // velocity the evaluation reads (the fluid's only use of vvis), so no half-step array is kept.
  {
    // The first kick, v^{n+1/2} = v^n + dt/2 a^n, with the wall backstop
    // (SolverSettings::wall_backstop) on v^{n+1/2}, is done in the continuity pass's first
    // loop, before its pair loop reads the half-step velocities (its time is counted there).
    // The rates are read once, by the drift below, which then writes the fluid's vvis: until
    // then they stand in the first component of the fluid's vvis, which nothing reads from the
    // evaluation's last pass on (the continuity pass reads the half-step vel), so that no array
    // of its own holds them (8 bytes a particle).
    StageTimer t(times_, kFluid);
    const bool stop = settings_.wall_backstop && !(solids_.empty() && solid_shapes_.empty());
    if (stop) {
      backstop_row_ = (6 * groups_.size() + 7) / 8 * 8;  // whole cache lines per thread
      backstop_terms_.assign(static_cast<std::size_t>(threads_) * backstop_row_, 0);
      backstop_dt_ = dt;
    }
    backstopped_ += compute_continuity(dt, ps_.vvis.data()->data(), 3, half, stop);
    if (partition_) partition_->refresh({{ps_.vvis.data(), sizeof(Vec3)}});
  }
  {
    StageTimer t(times_, kIntegrate);
    const Vec3* xs = xsph_.empty() ? nullptr : xsph_.data();
#pragma omp parallel for schedule(static) num_threads(threads_)
    for (std::int64_t i = 0; i < n; ++i) {
      if (ps_.kind[i] != Kind::Fluid) continue;
      ps_.rho[i] += dt * ps_.vvis[i].x();  // drho/dt, above
      const Vec3 drift = xs ? Vec3(ps_.vel[i] + xs[i]) : ps_.vel[i];
      ps_.pos[i] = grid_->wrap(ps_.pos[i] + dt * drift);
      ps_.vvis[i] = ps_.vel[i] + half * ps_.fluid_acc(i);  // predicted, for the viscous terms
    }
  }
  time_ += dt;
  ++steps_;
  {
    StageTimer t(times_, kCheck);
    remove_outflow();
  }
  {
    StageTimer t(times_, kMotion);
    for (int g = 0; g < group_count(); ++g) {
      BoundaryGroup& grp = groups_[g];
      if (!grp.moving()) continue;
      RigidState& s = grp.state;
      if (grp.is_body()) {
        // The coupling has set the body's state at the end of this step (time_).
      } else if (grp.def.motion) {
        grp.def.motion(time_, s);
      } else {
        s.p_WG += dt * s.v_WG + half * dt * s.a_WG;
        s.v_WG += dt * s.a_WG;
        const Real angle = s.w_WG.norm() * dt;
        if (angle > 0.0)
          s.q_WG = (Eigen::Quaterniond(Eigen::AngleAxisd(angle, s.w_WG.normalized())) * s.q_WG)
                       .normalized();
        s.w_WG += dt * s.alpha_WG;
      }
      update_group_markers(g);
    }
  }
  evaluate();
  if (settings_.shepard_every > 0 && steps_ % settings_.shepard_every == 0) {
    // The filter changes the density and pressure the scan reads: kick, filter, then scan.
    {
      StageTimer t(times_, kIntegrate);
      const std::int64_t n_now = static_cast<std::int64_t>(ps_.size());  // after any removal
#pragma omp parallel for schedule(static) num_threads(threads_)
      for (std::int64_t i = 0; i < n_now; ++i) {
        if (ps_.kind[i] != Kind::Fluid) continue;
        ps_.vel[i] += half * ps_.fluid_acc(i);
      }
      shepard_filter();
    }
    StageTimer t(times_, kCheck);
    checked_dt_ = check_state(steps_, scan_state());
  } else {
    StageTimer t(times_, kCheck);  // the kick's share of the pass is counted here
    checked_dt_ = check_state(steps_, kick_and_scan(half));
  }
  state_checked_ = true;
  last_dt_ = dt;
  return dt;
}

void FluidSystem::evaluate() {
  sort_and_search();
  {
    StageTimer t(times_, kEosBce);
    compute_pressure();
    compute_bce();
    if (partition_) {
      if (!marker_contacts_on())
        partition_->refresh({{ps_.p.data(), sizeof(Real)}, {ps_.rho.data(), sizeof(Real)},
                             {ps_.vvis.data(), sizeof(Vec3)}});
      else
        partition_->refresh({{ps_.p.data(), sizeof(Real)}, {ps_.rho.data(), sizeof(Real)},
                             {ps_.vvis.data(), sizeof(Vec3)}, {wet_.data(), sizeof(Real)}});
    }
    compute_pair_inputs();
  }
  {
    StageTimer t(times_, kFluid);
    compute_fluid_rates();
    if (partition_) {
      if (xsph_.empty())
        partition_->refresh({{ps_.acc.data(), sizeof(Vec3), ps_.row.data()}});
      else
        partition_->refresh({{ps_.acc.data(), sizeof(Vec3), ps_.row.data()}, {xsph_.data(), sizeof(Vec3)}});
    }
  }
  {
    StageTimer t(times_, kMarker);
    compute_marker_forces();
  }
  {
    StageTimer t(times_, kReduce);
    reduce_group_forces();
  }
}

void FluidSystem::sort_and_search() {
  const std::size_t n = ps_.size();
  bool rebuild = list_age_ < 0 || list_age_ + 1 >= settings_.max_list_age ||
                 grid_->staged_count() != n;
  // With a partition every process rebuilds when any one must (its lists and ghosts would
  // otherwise differ from those of one process holding everything).
  if (partition_) rebuild = partition_->any(rebuild);
  if (!rebuild) {
    StageTimer t(times_, kSort);
    // The list holds every pair that has not moved apart by more than the skin since the build
    // (NeighborGrid::Displacements). An Approach 1 marker's projection point moves with its
    // body but not by the marker's own displacement when the body turns: its list holds the
    // fluid near the point, so the points count as particles here.
    NeighborGrid::Displacements d = grid_->displacements(ps_.pos, threads_);
    for (std::size_t k = 0; k < proj_markers_.size(); ++k)
      d.add(grid_->separation(ps_.proj[ps_.row[proj_markers_[k]]], proj_at_build_[k]));
    if (partition_) {
      // Pairs span processes: the box and the bounds are the whole system's (minima and
      // maxima, so exactly one process's figures for the same particles).
      for (int k = 0; k < 3; ++k) {
        d.lo[k] = partition_->min(d.lo[k]);
        d.hi[k] = partition_->max(d.hi[k]);
      }
      d.largest = partition_->max(d.largest);
      d.rounding = partition_->max(d.rounding);
      d.unknown = partition_->any(d.unknown);
    }
    rebuild = !(d.apart() <= skin_ * kernel_.support());
  }
  if (!rebuild) {
    ++list_age_;
    return;
  }
  rebuild_lists(false);
}

void FluidSystem::rebuild_lists(bool step_state) {
  // The markers' forces are the evaluation's, in its marker order: a reorder outside it (a
  // restore, the whole state gathered) leaves none until the next evaluation (marker_force).
  if (step_state) marker_acc_.clear();
  std::vector<std::vector<Real>*> extra;
  if (step_state) {
    extra.push_back(&volume_);
    if (!xsph_.empty()) {
      // Vec3 entries travel as three reals each: split, carried, joined.
      xsph_split_.resize(3);
      for (int k = 0; k < 3; ++k) {
        xsph_split_[k].resize(xsph_.size());
        for (std::size_t i = 0; i < xsph_.size(); ++i) xsph_split_[k][i] = xsph_[i][k];
        extra.push_back(&xsph_split_[k]);
      }
    }
  }
  {
    StageTimer t(times_, kSort);
    if (partition_) redistribute(extra);
    // Valid until the list build below.
    const std::span<const std::uint32_t> order = grid_->sort(ps_.pos, ps_.id, threads_);
    // acc is written before it is read again (but for a rebuild outside the evaluation), and
    // the old list is dead: its entries lend their bytes to the reorder.
    // The reorder's buffer: the old list's entries if they hold a Vec3 a particle, else the
    // pair inputs' p_over_rho2_, which the evaluation writes after the sort (a real a particle,
    // through which the Vec3 fields go a component at a time: the first sort, which has no
    // list, and scenes with short lists). So no sort needs a buffer of its own, which at the
    // first sort set the dam break's peak (24 bytes a particle, with the state).
    std::span<std::byte> lent;
    if (!step_state) {
      lent = dead_list_bytes();
      if (lent.size() < order.size() * sizeof(Vec3)) {
        p_over_rho2_.resize(order.size());
        lent = {reinterpret_cast<std::byte*>(p_over_rho2_.data()), p_over_rho2_.size() * sizeof(Real)};
      }
    }
    ps_.permute(order, threads_, lent, step_state);
    carry_marker_state(order);
    for (std::vector<Real>* a : extra) {
      std::vector<Real> o(order.size());
      for (std::size_t i = 0; i < order.size(); ++i) o[i] = (*a)[order[i]];
      a->swap(o);
    }
    if (step_state && !xsph_.empty()) {
      xsph_.resize(order.size());
      for (std::size_t i = 0; i < order.size(); ++i)
        xsph_[i] = Vec3(xsph_split_[0][i], xsph_split_[1][i], xsph_split_[2][i]);
      xsph_split_.clear();
    }
    if (partition_) partition_->plan(ps_, *grid_, owner_);
  }
  StageTimer t(times_, kNeighbours);
  static_assert(sizeof(Kind) == 1);
  // Until the evaluation writes them, acc or the pair inputs' p_over_rho2_ (whichever is
  // larger: 24 bytes a fluid particle, 8 a particle) lend their storage to the build (the
  // markers' counts, 4 bytes a particle per thread), but for a rebuild outside the evaluation.
  // With fewer bytes than that the build keeps counts of its own.
  std::span<std::uint32_t> lent;
  if (!step_state) {
    p_over_rho2_.resize(ps_.size());
    const std::span<std::uint32_t> a = internal::lend_storage<std::uint32_t>(ps_.acc);
    const std::span<std::uint32_t> p = internal::lend_storage<std::uint32_t>(p_over_rho2_);
    lent = a.size() >= p.size() ? a : p;
  }
  grid_->build_list(ps_.pos, reinterpret_cast<const std::uint8_t*>(ps_.kind.data()), list_,
                    threads_, lent);
  build_contact_list();
  build_projection_list();
  list_age_ = 0;
  ++list_builds_;
}

void FluidSystem::set_partition(Partition* p) {
  if (initialized_)
    throw std::logic_error("FluidSystem::set_partition must be called before initialize()");
  partition_ = p;
  rank_ = p ? p->rank() : 0;
}

void FluidSystem::redistribute(const std::vector<std::vector<Real>*>& extra) {
  // The ghosts must hold every particle that an owned particle's lists reach: the list radius,
  // and for Approach 1 markers also the distance to their projection points.
  Real reach = 0.0;
  for (std::size_t i = 0; i < ps_.size() && ps_.has_projections(); ++i)
    if (ps_.row[i] >= 0) {
      const Vec3& y = ps_.proj[ps_.row[i]];
      if (finite(y)) reach = std::max(reach, grid_->separation(y, ps_.pos[i]).norm());
    }
  reach = partition_->max(reach);
  // The list build's filter may list pairs a little beyond the radius (its rounding): they
  // are listed on every process alike only if the ghosts reach as far.
  const Real halo = (grid_->filter_radius() + reach) * (1.0 + 1e-9);
  std::vector<std::vector<Real>*> carried;
  if (marker_contacts_on()) {
    wet_.resize(ps_.size(), 0.0);
    carried.push_back(&wet_);
  }
  carried.insert(carried.end(), extra.begin(), extra.end());
  partition_->redistribute(ps_, *grid_, halo, carried, owner_, threads_);
  n_fluid_ = 0;
  for (std::size_t i = 0; i < ps_.size(); ++i) n_fluid_ += ps_.kind[i] == Kind::Fluid;
  count_global();
}

void FluidSystem::count_global() {
  std::int64_t f = 0, m = 0;
  for (std::size_t i = 0; i < ps_.size(); ++i)
    if (owned(i)) (ps_.kind[i] == Kind::Fluid ? f : m) += 1;
  n_fluid_global_ = static_cast<std::size_t>(partition_->sum(f));
  n_markers_global_ = static_cast<std::size_t>(partition_->sum(m));
}

void FluidSystem::carry_marker_state(std::span<const std::uint32_t> order) {
  if (!owner_.empty()) {
    std::vector<std::int32_t> o(order.size());
    for (std::size_t i = 0; i < order.size(); ++i) o[i] = owner_[order[i]];
    owner_.swap(o);
  }
  // wet_ is per particle, as ParticleSet's fields are, but kept here: it follows the particles
  // through the same reorder (before, a rebuild left each marker with the wetness of whichever
  // particle had its index before the sort, for the next evaluation's contact pressures).
  if (wet_.empty()) return;
  wet_scratch_.resize(order.size());
  for (std::size_t i = 0; i < order.size(); ++i) wet_scratch_[i] = order[i] < wet_.size() ? wet_[order[i]] : 0.0;
  std::swap(wet_, wet_scratch_);
}

void FluidSystem::build_projection_list() {
  const std::size_t n = ps_.size();
  proj_markers_.clear();
  for (std::size_t i = 0; i < n; ++i)
    if (ps_.kind[i] != Kind::Fluid && groups_[ps_.group[i]].approach() == BceApproach::Projection &&
        std::isfinite(ps_.proj[ps_.row[i]].x()))
      proj_markers_.push_back(static_cast<std::uint32_t>(i));
  const std::size_t m = proj_markers_.size();
  if (m == 0) {
    proj_slot_.clear();
    proj_list_ = NeighborList{};
    proj_at_build_.clear();
    return;
  }
  proj_slot_.assign(n, -1);
  for (std::size_t k = 0; k < m; ++k) proj_slot_[proj_markers_[k]] = static_cast<std::int32_t>(k);
  proj_at_build_.resize(m);
  proj_list_.start.assign(m, 0);
  proj_list_.counts.assign(m, 0);
  std::vector<std::uint32_t>& found = proj_found_;  // each point's fluid, counted
  found.assign(m, 0);
  const std::int64_t mi = static_cast<std::int64_t>(m);
  // Count, then fill each marker's own range: each list is in the grid's fixed cell order.
#pragma omp parallel for schedule(dynamic, 64) num_threads(threads_)
  for (std::int64_t k = 0; k < mi; ++k) {
    const Vec3 xp = ps_.proj[ps_.row[proj_markers_[k]]];
    proj_at_build_[k] = xp;
    std::uint32_t c = 0;
    grid_->for_each_near(xp, ps_.pos, [&](std::uint32_t j, const Vec3&) { c += ps_.kind[j] == Kind::Fluid; });
    found[k] = c;
  }
  std::uint64_t entries = 0;
  for (std::size_t k = 0; k < m; ++k) {
    NeighborList::check_count(found[k], "Approach 1 projection list", proj_markers_[k]);
    proj_list_.start[k] = entries;
    proj_list_.counts[k] = static_cast<NeighborList::Count>(found[k]);
    entries += found[k];
  }
  NeighborList::check_size(entries, "Approach 1 projection list");
  internal::resize_with_headroom(proj_list_.index, entries);
#pragma omp parallel for schedule(dynamic, 64) num_threads(threads_)
  for (std::int64_t k = 0; k < mi; ++k) {
    std::uint64_t at = proj_list_.start[k];
    grid_->for_each_near(proj_at_build_[k], ps_.pos, [&](std::uint32_t j, const Vec3&) {
      if (ps_.kind[j] == Kind::Fluid) proj_list_.index[at++] = j;
    });
  }
}

bool FluidSystem::marker_contacts_on() const {
  bool bodies = false;
  for (const BoundaryGroup& g : groups_) bodies = bodies || g.is_body();
  return settings_.marker_contact && bodies;
}

void FluidSystem::build_contact_list() {
  const std::size_t n = ps_.size();
  if (!marker_contacts_on()) {
    contact_ = NeighborList{};  // no contacts: no ranges either (16 bytes a particle)
    return;
  }
  contact_.start.assign(n, 0);
  contact_.counts.assign(n, 0);
  contact_.index.clear();
  const std::int64_t ni = static_cast<std::int64_t>(n);
  const auto other = [&](std::size_t i, std::uint32_t j) {
    return ps_.kind[j] != Kind::Fluid && ps_.group[j] != ps_.group[i];
  };
  // Body markers scan the cells around them, twice (count, then fill its own range): each
  // list is in the grid's fixed cell order, whatever the thread count.
  std::vector<std::uint32_t>& count = contact_count_;
  count.assign(n, 0);
#pragma omp parallel for schedule(dynamic, 256) num_threads(threads_)
  for (std::int64_t i = 0; i < ni; ++i) {
    if (ps_.kind[i] != Kind::Body) continue;
    std::uint32_t c = 0;
    grid_->for_each_near(ps_.pos[i], ps_.pos, [&](std::uint32_t j, const Vec3&) { c += other(i, j); });
    count[i] = c;
  }
  // Wall markers get their body markers (the transpose); body-body pairs are in both scans.
  std::vector<std::uint64_t>& body_start = contact_body_start_;
  body_start.assign(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i) body_start[i + 1] = body_start[i] + count[i];
  std::vector<std::uint32_t>& body_index = contact_body_index_;
  internal::resize_with_headroom(body_index, body_start[n]);
#pragma omp parallel for schedule(dynamic, 256) num_threads(threads_)
  for (std::int64_t i = 0; i < ni; ++i) {
    if (ps_.kind[i] != Kind::Body) continue;
    std::uint64_t at = body_start[i];
    grid_->for_each_near(ps_.pos[i], ps_.pos, [&](std::uint32_t j, const Vec3&) {
      if (other(i, j)) body_index[at++] = j;
    });
  }
  for (std::size_t i = 0; i < n; ++i)
    if (ps_.kind[i] == Kind::Body)
      for (std::uint64_t k = body_start[i]; k < body_start[i + 1]; ++k)
        if (ps_.kind[body_index[k]] == Kind::Wall) ++count[body_index[k]];
  std::uint64_t entries = 0;
  for (std::size_t i = 0; i < n; ++i) {
    NeighborList::check_count(count[i], "marker contact list", i);
    contact_.start[i] = entries;
    contact_.counts[i] = static_cast<NeighborList::Count>(count[i]);
    entries += count[i];
  }
  NeighborList::check_size(entries, "marker contact list");
  internal::resize_with_headroom(contact_.index, entries);
  std::vector<std::uint32_t>& fill = contact_fill_;
  fill.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (ps_.kind[i] != Kind::Body) continue;
    std::copy(body_index.begin() + body_start[i], body_index.begin() + body_start[i + 1],
              contact_.index.begin() + contact_.start[i]);
    for (std::uint64_t k = body_start[i]; k < body_start[i + 1]; ++k) {
      const std::uint32_t j = body_index[k];
      if (ps_.kind[j] == Kind::Wall) contact_.index[contact_.start[j] + fill[j]++] = static_cast<std::uint32_t>(i);
    }
  }
}

void FluidSystem::compute_pressure() {
  const std::int64_t n = static_cast<std::int64_t>(ps_.size());
#pragma omp parallel for schedule(static) num_threads(threads_)
  for (std::int64_t i = 0; i < n; ++i)
    if (ps_.kind[i] == Kind::Fluid) ps_.p[i] = eos_.pressure(ps_.rho[i]);
}

void FluidSystem::compute_pair_inputs() {
  const std::int64_t n = static_cast<std::int64_t>(ps_.size());
  p_over_rho2_.resize(ps_.size());
  volume_.resize(ps_.size());
#pragma omp parallel for schedule(static) num_threads(threads_)
  for (std::int64_t i = 0; i < n; ++i) {
    p_over_rho2_[i] = ps_.p[i] / (ps_.rho[i] * ps_.rho[i]);
    volume_[i] = ps_.mass[i] / ps_.rho[i];
  }
}

namespace {

// (dW/dr)/r for the kernel KT at q = r/h as num / den, so that a pair loop can fold the
// division into its own (one division per pair instead of two to four); norm_inv_h2 = kernel
// normalisation / h^2. Cubic spline: q < 1: 9q - 12; 1 <= q < 2: -3 (2-q)^2 / q (den = max(q, 1)).
// Wendland C2: -5 (1-q/2)^3 (den = 1).
template <KernelType KT>
inline Real kernel_F_num(Real q, Real norm_inv_h2, Real& den) {
  if constexpr (KT == KernelType::CubicSpline) {
    const Real a = std::max(2.0 - q, 0.0);
    den = std::max(q, 1.0);
    return norm_inv_h2 * (q < 1.0 ? (9.0 * q - 12.0) * den : -3.0 * a * a);
  } else {
    const Real a = std::max(1.0 - 0.5 * q, 0.0);
    den = 1.0;
    return -5.0 * norm_inv_h2 * a * a * a;
  }
}

// The momentum-equation terms of b acting on a, per unit mass of a, TR-2015-09 Eq. (5):
// pressure and laminar viscosity (Morris et al. 1997),
//   a_ab = m_b [visc v_ab - (P_ab + Pi_ab) F x_ab],  visc = 2 mu F r^2 / ((r^2 + eps h^2) rho_bar^2),
// P_ab = p_a/rho_a^2 + p_b/rho_b^2. With alpha_ch = alpha c0 h > 0 it adds Monaghan's artificial
// viscosity (Monaghan 2005, Sec. 4.1): Pi_ab = -alpha c h (v_ab . x_ab) / (rho_bar (r^2 + eps h^2))
// for approaching pairs. Returns visc and (P_ab + Pi_ab) F. The kernel's own division (by q),
// 1 / (r^2 + eps h^2) and 1 / rho_bar come from one division. (The loops are not bound by the
// divider, though: with the square roots and divisions of both pair loops replaced by a bit
// trick and one Newton step, too coarse for physics, the dam break's step took as long, 147 ms;
// they are bound by the neighbours' loads; docs/PERFORMANCE.md.) Written once for the fluid
// loop (vectorised) and the marker loop, so that the force on a marker is exactly minus the
// force it exerts.
struct PairCoef {
  Real visc, cF;
};
template <KernelType KT>
inline PairCoef momentum_pair(Real r2, Real vd, Real rho_bar, Real P, Real inv_h, Real nh2,
                              Real two_mu, Real eps_h2, Real alpha_ch) {
  Real den;
  const Real num = kernel_F_num<KT>(std::sqrt(r2) * inv_h, nh2, den);
  const Real e = (r2 + eps_h2) * rho_bar;
  const Real D = 1.0 / (den * e * rho_bar);  // 1 / (den (r^2 + eps h^2) rho_bar^2)
  const Real F = num * (D * e * rho_bar);
  const Real visc = two_mu * num * r2 * D;
  const Real vr = vd < 0.0 ? vd : 0.0;
  const Real pi_ab = -alpha_ch * vr * (D * den * rho_bar);  // D den rho_bar = 1 / e
  return {visc, (P + pi_ab) * F};
}

}  // namespace

namespace {

// The pair loops run over a particle's neighbours in blocks of kLanes, each lane accumulating
// its own partial sums, which are added in lane order at the end. The compiler vectorises the
// lane loop (gathers on AVX2/AVX-512); the summation order is fixed by the list alone, so the
// result does not depend on alignment, vector width or thread count.
using internal::kLanes;
constexpr int kStagedFields = 9;  // the pair loops' staged neighbour fields, at most

using internal::min_image;
using internal::separation_1d;

// Fluid particle i's neighbours as indices into buf (room for l.count(i) + kUnpackSlack),
// whatever the list's form, then i itself up to a whole block of lanes (entries the pair loops
// gather and then overwrite with zeros), so that the gathers run in whole blocks. Returns the
// neighbours' count.
inline std::size_t fluid_neighbours(const NeighborList& l, const NeighborGrid& g, std::uint32_t i,
                                    NeighborGrid::RunCache& cache, std::uint32_t* __restrict buf) {
  std::size_t nn;
  if (l.packed) {
    nn = g.unpack(l, i, buf, cache);
  } else {
    nn = with_entries(l, [&](const auto* entries, auto decode) {
      const auto* __restrict nb = entries + l.start[i];
      const std::size_t m = l.end(i) - l.start[i];
      for (std::size_t k = 0; k < m; ++k) buf[k] = decode(i, nb[k]);
      return m;
    });
  }
  for (std::size_t k = nn; k % kLanes != 0; ++k) buf[k] = i;
  return nn;
}

}  // namespace

void FluidSystem::stage_for_build() {
  // Every thread's staging sized for the longest list, before the pair loops: which thread
  // meets the longest list depends on the dynamic schedule, so growing inside a loop allocated
  // now and then, by timing (two 5.8 kB allocations in a loaded run of the alloc test).
  if (staged_for_build_ == list_builds_) return;
  std::size_t longest = 0;
  for (std::size_t i = 0; i < list_.start.size(); ++i)
    longest = std::max<std::size_t>(longest, list_.count(i));
  const std::size_t need = (longest + kLanes - 1) / kLanes * kLanes * kStagedFields;
  for (std::vector<Real>& b : staging_)
    if (b.size() < need) b.resize(need + need / 8);
  unpacked_.resize(staging_.size());
  for (std::vector<std::uint32_t>& u : unpacked_)
    if (u.size() < longest + NeighborGrid::kUnpackSlack) u.resize(longest + longest / 8 + NeighborGrid::kUnpackSlack);
  staged_for_build_ = list_builds_;
}

void FluidSystem::compute_fluid_rates() {
  if (kernel_.type() == KernelType::CubicSpline)
    fluid_rates_impl<KernelType::CubicSpline>();
  else
    fluid_rates_impl<KernelType::WendlandC2>();
  if (settings_.xsph > 0.0) compute_xsph();
}

template <KernelType KT>
void FluidSystem::fluid_rates_impl() {
  const std::int64_t n = static_cast<std::int64_t>(ps_.size());
  const Real two_mu = 2.0 * fluid_.mu();
  const Real eps_h2 = settings_.epsilon * kernel_.h() * kernel_.h();
  const Real alpha_ch = settings_.artificial_viscosity * eos_.c0() * kernel_.h();
  const Real support2 = kernel_.support() * kernel_.support();
  const Real inv_h = 1.0 / kernel_.h();
  const Real nh2 = kernel_.norm_inv_h2();
  const Vec3 g = body_force_at(time_);
  const Real gx0 = g.x(), gy0 = g.y(), gz0 = g.z();
  const Real Lx = grid_->period()[0], Ly = grid_->period()[1], Lz = grid_->period()[2];
  const Real Hx = grid_->half_period()[0], Hy = grid_->half_period()[1], Hz = grid_->half_period()[2];
  const Real* pos = ps_.pos.data()->data();    // x, y, z of particle j at 3j, 3j+1, 3j+2
  const Real* vvis = ps_.vvis.data()->data();
  const Real* rho = ps_.rho.data();
  const Real* pr = p_over_rho2_.data();
  const Real* mass = ps_.mass.data();
  const Kind* kind = ps_.kind.data();
  const std::int32_t* row = ps_.row.data();
  const bool tension = settings_.wall_tension;
  const bool periodic = grid_->period().squaredNorm() > 0.0;

  stage_for_build();
#pragma omp parallel num_threads(threads_)
  {
    // Per-thread staging: the neighbours' data gathered into contiguous arrays, padded to a
    // whole block of lanes with entries that contribute exactly zero (mass 0, separation 0).
    const int me = omp_get_thread_num();
    std::vector<Real>& buf = staging_[me];
    std::uint32_t* unpacked = unpacked_[me].data();
    NeighborGrid::RunCache cache;
    enum { DX, DY, DZ, VX, VY, VZ, RHO, PR, M, kFields };
    static_assert(kFields <= kStagedFields);
#pragma omp for schedule(dynamic, 256)
    for (std::int64_t i = 0; i < n; ++i) {
      if (kind[i] != Kind::Fluid || !owned(i)) continue;  // a ghost's owner sends its sums
      const Real xi = pos[3 * i], yi = pos[3 * i + 1], zi = pos[3 * i + 2];
      const Real ui = vvis[3 * i], vi = vvis[3 * i + 1], wi = vvis[3 * i + 2];  // = vel (fluid)
      const Real rhoi = rho[i], pri = pr[i], pri_wall = tension ? pri : std::max(pri, 0.0);
      // Each staged field's stride: the list's entries (a packed list's count bytes included)
      // in whole blocks of lanes, at least its neighbours'.
      const std::size_t room = (list_.count(i) + kLanes - 1) / kLanes * kLanes;
      if (buf.size() < room * kFields) buf.resize(2 * room * kFields);
      Real* __restrict sx = buf.data() + DX * room;
      Real* __restrict sy = buf.data() + DY * room;
      Real* __restrict sz = buf.data() + DZ * room;
      Real* __restrict su = buf.data() + VX * room;
      Real* __restrict sv = buf.data() + VY * room;
      Real* __restrict sw = buf.data() + VZ * room;
      Real* __restrict sr = buf.data() + RHO * room;
      Real* __restrict sp = buf.data() + PR * room;
      Real* __restrict sm = buf.data() + M * room;
      const std::uint32_t ii = static_cast<std::uint32_t>(i);
      // The gather, vectorised (hence row < 0 for "fluid": an int32 gathers, the byte-wide
      // kind does not), in whole blocks of lanes.
      const std::size_t nn = fluid_neighbours(list_, *grid_, ii, cache, unpacked);
      const std::uint32_t* __restrict nb = unpacked;
      const auto gather = [&](auto by_kind, auto wrap) {
        for (std::size_t k0 = 0; k0 < nn; k0 += kLanes) {
#pragma omp simd
          for (int l = 0; l < kLanes; ++l) {
            const std::size_t k = k0 + l;
            const std::uint32_t j = nb[k];
            sx[k] = separation_1d<decltype(wrap)::value>(xi - pos[3 * j], Lx, Hx);
            sy[k] = separation_1d<decltype(wrap)::value>(yi - pos[3 * j + 1], Ly, Hy);
            sz[k] = separation_1d<decltype(wrap)::value>(zi - pos[3 * j + 2], Lz, Hz);
            // Markers enter the viscous term with their no-slip velocity vvis (the wall velocity
            // for Approach 1, Eq. (9) for Approach 2).
            su[k] = ui - vvis[3 * j];
            sv[k] = vi - vvis[3 * j + 1];
            sw[k] = wi - vvis[3 * j + 2];
            sr[k] = rho[j];
            // Against a marker the fluid's own tension is dropped (SolverSettings::wall_tension;
            // see compute_marker_forces).
            if constexpr (decltype(by_kind)::value)
              sp[k] = (row[j] < 0 ? pri : pri_wall) + pr[j];
            else
              sp[k] = pri + pr[j];
            sm[k] = mass[j];
          }
        }
      };
      // A particle in compression (most) presses on markers and fluid alike: no group gathered.
      if (pri_wall == pri)
        periodic ? gather(std::false_type{}, std::true_type{}) : gather(std::false_type{}, std::false_type{});
      else
        periodic ? gather(std::true_type{}, std::true_type{}) : gather(std::true_type{}, std::false_type{});
      const std::size_t padded = (nn + kLanes - 1) / kLanes * kLanes;
      for (std::size_t k = nn; k < padded; ++k) {
        sx[k] = sy[k] = sz[k] = su[k] = sv[k] = sw[k] = sp[k] = sm[k] = 0.0;
        sr[k] = rhoi;
      }
      Real ax[kLanes] = {}, ay[kLanes] = {}, az[kLanes] = {};
      for (std::size_t k0 = 0; k0 < padded; k0 += kLanes) {
#pragma omp simd
        for (int l = 0; l < kLanes; ++l) {
          const std::size_t k = k0 + l;
          const Real dx = sx[k], dy = sy[k], dz = sz[k];
          const Real vx = su[k], vy = sv[k], vz = sw[k];
          const Real r2 = dx * dx + dy * dy + dz * dz;
          const Real in = Real(r2 < support2);  // 0 in the list's skin
          // Momentum, TR-2015-09 Eq. (5), as the marker loop computes it (momentum_pair), so
          // both give bitwise opposite pair forces.
          const PairCoef c = momentum_pair<KT>(r2, vx * dx + vy * dy + vz * dz, 0.5 * (rhoi + sr[k]),
                                               sp[k], inv_h, nh2, two_mu, eps_h2, alpha_ch);
          const Real mj = sm[k];
          // Masked by multiplication: a NaN neighbour spreads, so step() checks the state for
          // NaN before it starts and names the particle that brought it.
          ax[l] += in * (mj * (c.visc * vx - c.cF * dx));
          ay[l] += in * (mj * (c.visc * vy - c.cF * dy));
          az[l] += in * (mj * (c.visc * vz - c.cF * dz));
        }
      }
      Real gx = gx0, gy = gy0, gz = gz0;
      for (int l = 0; l < kLanes; ++l) {
        gx += ax[l];
        gy += ay[l];
        gz += az[l];
      }
      ps_.acc[~row[i]] = Vec3(gx, gy, gz);
    }
  }
}

template <class F>
void FluidSystem::for_each_fluid_list(F&& f) {
  stage_for_build();
#pragma omp parallel num_threads(threads_)
  {
    std::uint32_t* nb = unpacked_[omp_get_thread_num()].data();
    NeighborGrid::RunCache cache;
    const std::int64_t n = static_cast<std::int64_t>(ps_.size());
#pragma omp for schedule(dynamic, 256)
    for (std::int64_t i = 0; i < n; ++i) {
      if (ps_.kind[i] != Kind::Fluid || !owned(i)) continue;
      const std::size_t nn = grid_->neighbours(list_, static_cast<std::uint32_t>(i), true, nb, cache);
      f(static_cast<std::size_t>(i), static_cast<const std::uint32_t*>(nb), nn);
    }
  }
}

void FluidSystem::compute_xsph() {
  // TR-2015-09 Eq. (8), over fluid neighbours.
  const Real support2 = kernel_.support() * kernel_.support();
  const Real zeta = settings_.xsph;
  xsph_.assign(ps_.size(), Vec3::Zero());
  for_each_fluid_list([&](std::size_t i, const std::uint32_t* nb, std::size_t nn) {
    Vec3 xs = Vec3::Zero();
    for (std::size_t k = 0; k < nn; ++k) {
      const std::uint32_t j = nb[k];
      if (ps_.kind[j] != Kind::Fluid) continue;
      const Real r2 = grid_->separation(ps_.pos[i], ps_.pos[j]).squaredNorm();
      if (!(r2 < support2)) continue;
      xs += (ps_.mass[j] / (0.5 * (ps_.rho[i] + ps_.rho[j])) * kernel_.W(std::sqrt(r2))) *
            (ps_.vvis[j] - ps_.vvis[i]);  // the fluid's predicted velocities
    }
    xsph_[i] = zeta * xs;
  });
}

std::size_t FluidSystem::compute_continuity(Real dt, Real* out, std::size_t stride, Real kick, bool backstop) {
  const bool d = settings_.density_diffusion != DensityDiffusion::None;
  if (kernel_.type() == KernelType::CubicSpline)
    return d ? continuity_impl<KernelType::CubicSpline, true>(dt, out, stride, kick, backstop)
             : continuity_impl<KernelType::CubicSpline, false>(dt, out, stride, kick, backstop);
  return d ? continuity_impl<KernelType::WendlandC2, true>(dt, out, stride, kick, backstop)
           : continuity_impl<KernelType::WendlandC2, false>(dt, out, stride, kick, backstop);
}

std::vector<Real> FluidSystem::density_rates() {
  if (!initialized_) throw std::logic_error("FluidSystem::density_rates needs initialize() first");
  std::vector<Real> out(ps_.size(), 0.0);
  compute_continuity(0.0, out.data(), 1);
  if (partition_) partition_->refresh({{out.data(), sizeof(Real)}});
  return out;
}

template <KernelType KT, bool kDiffuse>
std::size_t FluidSystem::continuity_impl(Real dt, Real* out, std::size_t stride, Real kick, bool stop) {
  // TR-2015-09 Eq. (4) at the half step: separations x_ab + dt/2 (v_a - v_b) with the half-step
  // velocities. Markers enter with the wall's own velocity (Adami et al. 2012, Sec. 2.3: the
  // prescribed wall velocity, not Eq. (9), in the continuity equation), so the density responds
  // to the true wall motion: a marker's vel is its wall velocity, the fluid's v^{n+1/2}.
  //
  // Density diffusion (delta-SPH) adds, over fluid neighbours only, so that sum_a V_a D_a = 0:
  //   D_a = 2 delta h c0 sum_b V_b [(rho_a - rho_b) - (rho^H_a - rho^H_b)] F_ab r^2/(r^2 + eta^2)
  // with F_ab = (dW/dr)/r (so F_ab r^2 = x_ab . grad_a W_ab), eta^2 = 0.01 h^2: Brookshaw's
  // Laplacian of rho times delta h c0 (Molteni & Colagrossi 2009). Fourtakas et al. (2019)
  // subtract the hydrostatic difference rho^H_a - rho^H_b = s_ab g . x_ab, s_ab the mean of
  // the two particles' hydrostatic slopes s = drho/dp = 1/c^2 = (rho0/c0^2)(rho0/rho)^(gamma-1)
  // times rho: s = rho / c(rho)^2. Fourtakas et al. (and DualSPHysics) take the slope at rho0,
  // rho0/c0^2; in a column 0.2 m deep at c0 = 20 m/s the local slope is 2.3% smaller at the
  // floor, and the one-sided sum at the floor then leaves 2.7% of Molteni's term there (measured
  // by the unit test). The local slope leaves below 0.1%.
  const std::int64_t n = static_cast<std::int64_t>(ps_.size());
  const Real support2 = kernel_.support() * kernel_.support();
  const Real half = 0.5 * dt;
  const Real inv_h = 1.0 / kernel_.h();
  const Real nh2 = kernel_.norm_inv_h2();
  const Real Lx = grid_->period()[0], Ly = grid_->period()[1], Lz = grid_->period()[2];
  const Real Hx = grid_->half_period()[0], Hy = grid_->half_period()[1], Hz = grid_->half_period()[2];
  const DensityDiffusion dd = settings_.density_diffusion;
  const Real diff = dd == DensityDiffusion::None
                        ? 0.0
                        : 2.0 * settings_.diffusion_delta * kernel_.h() * eos_.c0();
  const Real eta2 = 0.01 * kernel_.h() * kernel_.h();
  const Vec3 gH = dd == DensityDiffusion::Fourtakas ? Vec3(0.5 * body_force_at(time_)) : Vec3::Zero();
  const Real ghx = gH.x(), ghy = gH.y(), ghz = gH.z();
  // The hydrostatic slopes are kept in p_over_rho2_'s array: p / rho^2 is read from the next
  // evaluation's compute_pair_inputs on, which writes it first (one array fewer per particle).
  std::vector<Real>& hydro_slope = p_over_rho2_;
  if constexpr (kDiffuse) hydro_slope.resize(ps_.size());
  std::size_t turned = 0;
  if (kDiffuse || kick > 0.0) {
#pragma omp parallel for schedule(static) reduction(+ : turned) num_threads(threads_)
    for (std::int64_t i = 0; i < n; ++i) {
      const bool fluid = ps_.kind[i] == Kind::Fluid;
      if (fluid && kick > 0.0) {  // the step's first kick (step_limited), then the backstop
        ps_.vel[i] += kick * ps_.fluid_acc(i);
        if (stop) turned += static_cast<std::size_t>(backstop(static_cast<std::size_t>(i)));
      }
      // A marker's slope is -1, which the pair loop reads as "not fluid" (it does not diffuse)
      // instead of gathering its group.
      if constexpr (kDiffuse) hydro_slope[i] = fluid ? eos_.hydrostatic_slope(ps_.rho[i]) : -1.0;
    }
  }
  const Real* slope = hydro_slope.data();
  const bool periodic = grid_->period().squaredNorm() > 0.0;
  const Real* pos = ps_.pos.data()->data();
  const Real* vh = ps_.vel.data()->data();
  const Real* vol = volume_.data();
  const Real* rho = ps_.rho.data();
  const Kind* kind = ps_.kind.data();
  stage_for_build();
#pragma omp parallel num_threads(threads_)
  {
    // The neighbours' data staged as in the momentum loop (fluid_rates_impl): a vectorised
    // gather into contiguous arrays, then the pair terms over whole blocks of lanes.
    const int me = omp_get_thread_num();
    std::vector<Real>& buf = staging_[me];
    std::uint32_t* unpacked = unpacked_[me].data();
    NeighborGrid::RunCache cache;
#pragma omp for schedule(dynamic, 256)
    for (std::int64_t i = 0; i < n; ++i) {
      if (kind[i] != Kind::Fluid || !owned(i)) continue;  // a ghost's owner sends its sums
      const Real xi = pos[3 * i], yi = pos[3 * i + 1], zi = pos[3 * i + 2];
      const Real ui = vh[3 * i], vi = vh[3 * i + 1], wi = vh[3 * i + 2];
      const Real rhoi = rho[i], slopei = kDiffuse ? slope[i] : 0.0;  // slope is null without diffusion
      const std::size_t room = (list_.count(i) + kLanes - 1) / kLanes * kLanes;  // as in the momentum loop
      if (buf.size() < room * kStagedFields) buf.resize(2 * room * kStagedFields);
      Real* __restrict sx = buf.data();
      Real* __restrict sy = sx + room;
      Real* __restrict sz = sy + room;
      Real* __restrict su = sz + room;
      Real* __restrict sv = su + room;
      Real* __restrict sw = sv + room;
      Real* __restrict svol = sw + room;
      Real* __restrict sdr = svol + room;   // rho_a - rho_b
      Real* __restrict ssl = sdr + room;    // s_b (negative for a marker, which does not diffuse)
      static_assert(kStagedFields >= 9);
      const std::uint32_t ii = static_cast<std::uint32_t>(i);
      const std::size_t nn = fluid_neighbours(list_, *grid_, ii, cache, unpacked);
      const std::uint32_t* __restrict nb = unpacked;
      const auto gather = [&](auto wrap) {
        for (std::size_t k0 = 0; k0 < nn; k0 += kLanes) {
#pragma omp simd
          for (int l = 0; l < kLanes; ++l) {
            const std::size_t k = k0 + l;
            const std::uint32_t j = nb[k];
            sx[k] = separation_1d<decltype(wrap)::value>(xi - pos[3 * j], Lx, Hx);
            sy[k] = separation_1d<decltype(wrap)::value>(yi - pos[3 * j + 1], Ly, Hy);
            sz[k] = separation_1d<decltype(wrap)::value>(zi - pos[3 * j + 2], Lz, Hz);
            su[k] = ui - vh[3 * j];
            sv[k] = vi - vh[3 * j + 1];
            sw[k] = wi - vh[3 * j + 2];
            svol[k] = vol[j];
            if constexpr (kDiffuse) {
              sdr[k] = rhoi - rho[j];
              ssl[k] = slope[j];  // one field fewer: the pair loop tells a marker by its sign
            }
          }
        }
      };
      periodic ? gather(std::true_type{}) : gather(std::false_type{});
      const std::size_t padded = (nn + kLanes - 1) / kLanes * kLanes;
      // Padding that contributes exactly zero (separation, velocity and volumes 0).
      for (std::size_t k = nn; k < padded; ++k) {
        sx[k] = sy[k] = sz[k] = su[k] = sv[k] = sw[k] = svol[k] = 0.0;
        sdr[k] = ssl[k] = 0.0;
      }
      Real acc[kLanes] = {};
      Real dif[kLanes] = {};
      for (std::size_t k0 = 0; k0 < padded; k0 += kLanes) {
#pragma omp simd
        for (int l = 0; l < kLanes; ++l) {
          const std::size_t k = k0 + l;
          const Real vx = su[k], vy = sv[k], vz = sw[k];
          const Real dx = sx[k] + half * vx;
          const Real dy = sy[k] + half * vy;
          const Real dz = sz[k] + half * vz;
          const Real r2 = dx * dx + dy * dy + dz * dz;
          const bool in = r2 < support2;
          Real den;
          const Real num = kernel_F_num<KT>(std::sqrt(r2) * inv_h, nh2, den);
          const Real vdot = vx * dx + vy * dy + vz * dz;
          if constexpr (kDiffuse) {
            // One division for the kernel's and the diffusion's: D = 1 / (den (r^2 + eta^2)).
            const Real r2e = r2 + eta2;
            const Real D = 1.0 / (den * r2e);
            const Real F = num * (D * r2e);
            const Real term = svol[k] * F * vdot;
            acc[l] += in ? term : 0.0;
            const Real slopej = ssl[k];
            const Real vf = slopej >= 0.0 ? svol[k] : 0.0;  // V_b of fluid, 0 for a marker
            const Real drho = sdr[k] - (slopei + slopej) * (ghx * dx + ghy * dy + ghz * dz);
            const Real dterm = vf * num * D * drho * r2;  // V_b F drho r^2 / (r^2 + eta^2)
            dif[l] += in ? dterm : 0.0;
          } else {
            const Real term = svol[k] * (num / den) * vdot;
            acc[l] += in ? term : 0.0;
          }
        }
      }
      Real dr = 0.0, dd_sum = 0.0;
      for (int l = 0; l < kLanes; ++l) {
        dr += acc[l];
        dd_sum += dif[l];
      }
      out[i * stride] = rhoi * dr + diff * dd_sum;
    }
  }
  return turned;
}

void FluidSystem::compute_marker_forces() {
  if (kernel_.type() == KernelType::CubicSpline)
    marker_forces_impl<KernelType::CubicSpline>();
  else
    marker_forces_impl<KernelType::WendlandC2>();
}

template <KernelType KT>
void FluidSystem::marker_forces_impl() {
  const std::int64_t n = static_cast<std::int64_t>(ps_.size());
  const Real two_mu = 2.0 * fluid_.mu();
  const Real eps_h2 = settings_.epsilon * kernel_.h() * kernel_.h();
  const Real alpha_ch = settings_.artificial_viscosity * eos_.c0() * kernel_.h();
  const Real support2 = kernel_.support() * kernel_.support();
  const Kernel& K = kernel_;
  const Real inv_h = 1.0 / kernel_.h();
  const Real nh2 = kernel_.norm_inv_h2();
  const NeighborGrid& grid = *grid_;
  const bool tension = settings_.wall_tension;  // false: no fluid tension across the wall
  bool tracked = false;  // the moments are read only for groups whose force is summed
  for (const BoundaryGroup& g : groups_) tracked = tracked || g.track_force();
  pair_moment_.resize(tracked ? ps_.markers() : 0);  // one row per marker (ParticleSet::row)
  marker_acc_.resize(tracked ? ps_.markers() : 0);
  if (!tracked) return;  // no parallel region for nothing (each costs the threads a wake-up)
#pragma omp parallel for schedule(dynamic, 256) num_threads(threads_)
  for (std::int64_t i = 0; i < n; ++i) {
    if (ps_.kind[i] == Kind::Fluid || !owned(i)) continue;  // ghosts' forces are their owners'
    if (!groups_[ps_.group[i]].track_force()) continue;
    const Vec3 xi = ps_.pos[i], vi = ps_.vvis[i];
    const Real rhoi = ps_.rho[i], pri = p_over_rho2_[i];
    // The wall's angular velocity, rad/s. The viscous pair term of Eq. (5) (Morris et al. 1997)
    // sums mu (v_a - v_b) / r_ab, a flux of mu (n . grad) v through the wall, whereas the
    // traction of a Newtonian fluid on a no-slip wall in rigid motion is
    // mu [(grad v) + (grad v)^T] . n = mu (n . grad)(v - v_rigid): the rigid rotation, which has
    // no strain, exerts no stress. The two differ by mu w x n per unit area (zero for a wall in
    // translation), which gives a cylinder rotating in a co-rotating fluid a torque of
    // 2 pi mu w R^2 per unit length, and in circular Couette flow only (R1^2 + R2^2) / (2 R2^2)
    // of the exact torque (a sphere: 2/3 of Stokes' 8 pi mu R^3 w). So the wall's force takes
    // the viscous term with the velocity relative to the wall's rigid motion,
    // v_ab - w x x_ab. The fluid keeps the plain term: in the fluid's own (Morris) stresses the
    // same rigid-rotation flux cancels between neighbours, and its momentum balance
    // mu lap v = div sigma is right as it is. Linear momentum is then exchanged exactly
    // for walls that do not rotate; for a rotating one the difference is
    // mu w x (sum over the pairs), which vanishes for a fully wetted body as the
    // continuum's mu w x (closed integral of n dS) = 0 does.
    const Vec3 w = groups_[ps_.group[i]].state.w_WG;
    const bool spin = w.squaredNorm() > 0.0;
    Vec3 a = Vec3::Zero(), moment = Vec3::Zero();
    for (std::uint64_t k = list_.start[i]; k < list_.end(i); ++k) {
      const std::uint32_t j = list_.at(i, k);  // fluid only
      const Vec3 d = grid.separation(xi, ps_.pos[j]);
      const Real r2 = d.squaredNorm();
      if (!(r2 < support2)) continue;
      Vec3 v_ab = vi - ps_.vvis[j];  // the fluid's predicted velocity
      if (spin) v_ab -= w.cross(d);
      // The fluid's own tension does not act across the wall (SolverSettings::wall_tension):
      // its pressure enters the pair as max(p, 0), as in the fluid loop. The rarefaction of a
      // collapsing column leaves the fluid at the back wall in tension (-600 Pa, its markers
      // -150 Pa by extrapolation); the pair term (p_a + p_w) grad W, the fluid's own share the
      // larger, drew it into the wall, up to 0.7 dx past the surface (docs/VALIDATION.md,
      // "Walls that hold in violent flows"). The fluid's p_a term is a part of
      // p_a sum_b m_b grad W_ab, which a complete support makes zero; in tension its share over
      // the markers only makes fluid and wall cohere. The markers keep Eq. (11).
      const Real P = pri + (tension ? p_over_rho2_[j] : std::max(p_over_rho2_[j], 0.0));
      const Real vd = v_ab.x() * d.x() + v_ab.y() * d.y() + v_ab.z() * d.z();  // as the fluid loop
      const PairCoef c = momentum_pair<KT>(r2, vd, 0.5 * (rhoi + ps_.rho[j]), P, inv_h, nh2,
                                           two_mu, eps_h2, alpha_ch);
      const Real mj = ps_.mass[j];
      const Vec3 a_ab(mj * (c.visc * v_ab.x() - c.cF * d.x()), mj * (c.visc * v_ab.y() - c.cF * d.y()),
                      mj * (c.visc * v_ab.z() - c.cF * d.z()));
      a += a_ab;
      moment += d.cross(a_ab);
    }
    // Other groups' markers in a body marker's support press on it as the fluid they displace
    // would: the pressure term of Eq. (5) alone (friction is Bullet's contact).
    if (!contact_.start.empty() && ps_.kind[i] == Kind::Body)
      for (std::uint64_t k = contact_.start[i]; k < contact_.end(i); ++k) {
        const std::uint32_t j = contact_.index[k];
        const Vec3 d = contact_separation(static_cast<std::uint32_t>(i), j);
        const Real r2 = d.squaredNorm();
        if (!(r2 < support2)) continue;
        a -= (contact_scale_ * ps_.mass[j] * contact_pressures(i, j) * K.F(std::sqrt(r2))) * d;
      }
    marker_acc_[ps_.row[i]] = a;
    pair_moment_[ps_.row[i]] = 0.5 * moment;
  }
}

Vec3 FluidSystem::marker_force(std::size_t i) const {
  if (i >= ps_.size() || ps_.kind[i] == Kind::Fluid)
    throw std::out_of_range(concat("marker_force: particle ", i, " is not a marker (", ps_.size(), " particles)"));
  const std::size_t r = static_cast<std::size_t>(ps_.row[i]);
  if (r >= marker_acc_.size() || !groups_[ps_.group[i]].track_force() || !owned(i)) return Vec3::Zero();
  return ps_.mass[i] * marker_acc_[r];
}

std::span<std::byte> FluidSystem::dead_list_bytes() {
  std::span<std::byte> best;
  const auto consider = [&](auto& a) {
    const std::size_t b = a.size() * sizeof(a[0]);
    if (b > best.size()) best = {reinterpret_cast<std::byte*>(a.data()), b};
  };
  consider(list_.packed_entries);
  consider(list_.offset);
  consider(list_.index);
  return best;
}

Real FluidSystem::contact_pressures(std::size_t i, std::size_t j) const {
  // Markers sit on lattices of fixed spacing whatever their pressure, so a marker's volume is
  // m / rho0, not m / rho: the pair term m_i m_j (p_i / rho_i^2 + p_j / rho_j^2) with the
  // markers' equation-of-state densities gave the contact (rho0 / rho)^2 of p A, 1.9% short
  // under 0.15 m of water at c0 = 10 sqrt(g H) (docs/VALIDATION.md, "Bodies near and on
  // walls"). The fluid's own pairs keep rho: a compressed fluid's particles are closer.
  return (ps_.p[i] + ps_.p[j]) * inv_rho0_sq_;
}

Vec3 FluidSystem::contact_separation(std::uint32_t i, std::uint32_t j) const {
  const Vec3 d = grid_->separation(ps_.pos[i], ps_.pos[j]);
  // Two marker lattices pressed face to face stand one spacing apart, the spacing at which
  // their pressure force carries p A (contact_scale_). When the faces part by less than a
  // spacing, no fluid particle fits between them, so nothing in the particles' sums stands for
  // the film of fluid that carries the pressure there: the force would fall off with the
  // kernel's tail (to 0.8 rho g V at a gap of 0.06 spacing, measured), and a buoyant body would
  // hover just above the floor instead of lifting off. So a gap below 0.9 spacing, measured
  // along the body marker's surface normal between the two markers' surface points (their
  // projections), is closed in the pair's separation; at larger gaps fluid gets in and the
  // plain separation applies.
  const Vec3 &pi = ps_.proj[ps_.row[i]], &pj = ps_.proj[ps_.row[j]];
  if (!std::isfinite(pi.x()) || !std::isfinite(pj.x())) return d;
  const Vec3 out_i = grid_->separation(pi, ps_.pos[i]);  // from each marker to its surface point
  const Vec3 out_j = grid_->separation(pj, ps_.pos[j]);
  const Real li = out_i.norm(), lj = out_j.norm();
  if (!(li > 0.0) || !(lj > 0.0)) return d;
  const Vec3 n = out_i / li;
  // Only flat faces that face each other (a body's bottom on the floor), not a side face and
  // the floor beside it, nor a curved face near its contact point: closing the gaps around a
  // sphere resting on the floor (normals up to 25 degrees apart) put 14% on its rho g V.
  if (!(n.dot(out_j) < -0.99 * lj)) return d;
  const Real gap = n.dot(grid_->separation(pj, pi));
  if (!(gap > 0.0) || !(gap < 0.9 * settings_.dx)) return d;
  return d + gap * n;
}

void FluidSystem::reduce_group_forces() {
  for (BoundaryGroup& g : groups_) {
    g.force.setZero();
    g.torque.setZero();
  }
  // Each owned marker's force and torque terms go to its slot (its place in its group by id),
  // and each group's slots are summed in order: the sum depends neither on the thread count nor
  // on the particles' order, nor (through sum_disjoint) on how processes share them.
  std::vector<std::size_t>& base = reduce_base_;  // kept: a step allocates nothing
  base.assign(groups_.size() + 1, 0);
  for (std::size_t g = 0; g < groups_.size(); ++g)
    base[g + 1] = base[g] + (groups_[g].track_force() ? 6 * groups_[g].markers : 0);
  // The step's backstop impulses (backstop()), per group, after the markers' slots: whole
  // quanta, so the processes' sum of them is exact in any order.
  // A last slot says whether any process found the impulses out of range (the sum tells all).
  const bool stopped = !backstop_terms_.empty();
  const std::size_t terms = 6 * groups_.size(), extra = stopped ? terms + 1 : 0;
  if (base.back() == 0) {
    backstop_terms_.clear();
    backstop_bad_.clear();
    return;
  }
  reduce_terms_.assign(base.back() + extra, 0.0);
  std::string bad;
  if (stopped) {
    bad.swap(backstop_bad_);
    for (std::size_t k = 0; k < terms; ++k) {
      std::int64_t sum = 0;
      for (std::size_t t = 0; t < backstop_terms_.size(); t += backstop_row_) sum += backstop_terms_[t + k];
      // Below 2^52 (2^12 events of 2^40 quanta on this process), the double and the processes'
      // sum hold it exactly.
      if (!(std::abs(sum) < (std::int64_t{1} << 52)) && bad.empty())
        bad = concat("the wall backstop's impulse on '", groups_[k / 6].def.name, "' over the step is out of range (",
                     sum, " quanta)");
      reduce_terms_[base.back() + k] = static_cast<Real>(sum);
    }
    reduce_terms_[base.back() + terms] = bad.empty() ? 0.0 : 1.0;
    backstop_terms_.clear();
  }
  const std::size_t n = ps_.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (ps_.kind[i] == Kind::Fluid || !owned(i)) continue;
    BoundaryGroup& g = groups_[ps_.group[i]];
    if (!g.track_force()) continue;
    Vec3 F = ps_.mass[i] * marker_acc_[ps_.row[i]];
    // A wall marker takes the reaction of the body markers pressing on it (compute_marker_forces).
    if (ps_.kind[i] == Kind::Wall && !contact_.start.empty())
      for (std::uint64_t k = contact_.start[i]; k < contact_.end(i); ++k) {
        const std::uint32_t j = contact_.index[k];
        const Vec3 d = contact_separation(j, static_cast<std::uint32_t>(i));
        const Real r2 = d.squaredNorm();
        if (!(r2 < kernel_.support() * kernel_.support())) continue;
        F += (contact_scale_ * ps_.mass[j] * ps_.mass[i] * contact_pressures(j, i) *
              kernel_.F(std::sqrt(r2))) * d;
      }
    Real* slot = reduce_terms_.data() + base[ps_.group[i]] + 6 * group_slot(ps_.group[i], ps_.id[i]);
    for (int k = 0; k < 3; ++k) slot[k] = F[k];
    // Each pair force acts at the pair's midpoint, (x_a + x_b)/2 = x_a - x_ab/2: the viscous
    // pair force (along v_ab) is not central, and on average over the pairs across a wall the
    // midpoint is on the wall surface, where the traction acts. Taken at the markers, which lie
    // about a spacing inside, the torque on a cylinder of radius R came out ~dx/R too small.
    // (The pressure pair forces are central: their moment x_ab x a_ab is zero.)
    const Vec3 T = grid_->separation(ps_.pos[i], g.state.p_WG).cross(F) - ps_.mass[i] * pair_moment_[ps_.row[i]];
    for (int k = 0; k < 3; ++k) slot[3 + k] = T[k];
  }
  if (partition_) partition_->sum_disjoint(reduce_terms_);
  for (std::size_t g = 0; g < groups_.size(); ++g)
    for (std::size_t k = base[g]; k < base[g + 1]; k += 6) {
      groups_[g].force += Vec3(reduce_terms_[k], reduce_terms_[k + 1], reduce_terms_[k + 2]);
      groups_[g].torque += Vec3(reduce_terms_[k + 3], reduce_terms_[k + 4], reduce_terms_[k + 5]);
    }
  if (stopped) {
    if (reduce_terms_[base.back() + terms] > 0.0)
      throw StateError(concat("step ", steps_, " (t = ", time_, " s): ",
                              bad.empty() ? std::string("another process's wall backstop found its impulses out of range") : bad));
    // The impulse over the step: the force that gives the solid the momentum the fluid lost.
    const std::array<Real, 2> q = backstop_quantum();
    for (std::size_t g = 0; g < groups_.size(); ++g) {
      if (!groups_[g].track_force()) continue;
      const Real* t = reduce_terms_.data() + base.back() + 6 * g;
      groups_[g].force += (q[0] / backstop_dt_) * Vec3(t[0], t[1], t[2]);
      groups_[g].torque += (q[1] / backstop_dt_) * Vec3(t[3], t[4], t[5]);
    }
  }
}

void FluidSystem::index_group_slots() {
  // The markers' slots in their groups (reduce_group_forces), from the scene as built or restored.
  group_id_lo_.assign(groups_.size(), std::numeric_limits<ParticleId>::max());
  group_ids_.assign(groups_.size(), {});
  {
    std::vector<std::int64_t> hi(groups_.size(), -1);
    for (std::size_t i = 0; i < ps_.size(); ++i)
      if (ps_.kind[i] != Kind::Fluid) {
        const int g = ps_.group[i];
        group_id_lo_[g] = std::min(group_id_lo_[g], ps_.id[i]);
        hi[g] = std::max(hi[g], std::int64_t{ps_.id[i]});
      }
    for (std::size_t g = 0; g < groups_.size(); ++g) {
      if (groups_[g].markers == 0 || hi[g] - std::int64_t{group_id_lo_[g]} + 1 == static_cast<std::int64_t>(groups_[g].markers))
        continue;
      for (std::size_t i = 0; i < ps_.size(); ++i)
        if (ps_.kind[i] != Kind::Fluid && ps_.group[i] == static_cast<int>(g)) group_ids_[g].push_back(ps_.id[i]);
      std::sort(group_ids_[g].begin(), group_ids_[g].end());
    }
  }
}

std::size_t FluidSystem::group_slot(int g, ParticleId id) const {
  const std::vector<ParticleId>& ids = group_ids_[g];
  if (ids.empty()) return static_cast<std::size_t>(id - group_id_lo_[g]);
  return static_cast<std::size_t>(std::lower_bound(ids.begin(), ids.end(), id) - ids.begin());
}

void FluidSystem::shepard_filter() {
  // rho_a = sum_b m_b W_ab / sum_b (m_b / rho_b) W_ab, over fluid and markers, self included.
  const std::int64_t n = static_cast<std::int64_t>(ps_.size());
  std::vector<Real>& out = shepard_scratch_;
  out.resize(ps_.size());
  const Real w0 = kernel_.W(0.0);
  const auto filter = [&](const auto& rho_of) {
    for_each_fluid_list([&](std::size_t i, const std::uint32_t* nb, std::size_t nn) {
      Real num = ps_.mass[i] * w0, den = ps_.mass[i] / ps_.rho[i] * w0;
      for (std::size_t k = 0; k < nn; ++k) {
        const std::uint32_t j = nb[k];
        const Real W = kernel_.W(grid_->separation(ps_.pos[i], ps_.pos[j]).norm());
        num += ps_.mass[j] * W;
        den += ps_.mass[j] / rho_of(j) * W;
      }
      out[i] = num / den;
    });
  };
  if (proj_markers_.empty()) {
    filter([&](std::uint32_t j) { return ps_.rho[j]; });
  } else {
    // An Approach 1 marker holds the pressure at its projection point on the surface (and the
    // density of that pressure), not at its own place inside the wall: taken as it is, the
    // filter counts each marker's volume too large and takes the fluid's density down next to
    // the wall (the floor's first layers 2.1% under rho0 g depth, docs/VALIDATION.md). Here a
    // marker's density is that of its pressure carried back to the marker with Eq. (11)'s
    // hydrostatic term, p + rho0 (g - a_w) . (x_m - x_p). The markers' slots of `out` hold it
    // (the filter writes only the fluid's). Scenes without Approach 1 take the plain path, so
    // their results stay bit for bit.
    const Vec3 g = body_force_at(time_);
#pragma omp parallel for schedule(static) num_threads(threads_)
    for (std::int64_t i = 0; i < n; ++i) {
      if (ps_.kind[i] == Kind::Fluid) continue;
      const std::int32_t row = ps_.row[i];
      const Vec3& xp = ps_.proj[row];
      out[i] = proj_slot_[i] >= 0 && std::isfinite(xp.x())
                   ? eos_.density(ps_.p[i] + fluid_.rho0 * (g - ps_.wall_acc(row)).dot(grid_->separation(ps_.pos[i], xp)))
                   : ps_.rho[i];
    }
    filter([&](std::uint32_t j) { return ps_.kind[j] == Kind::Fluid ? ps_.rho[j] : out[j]; });
  }
  if (partition_) partition_->refresh({{out.data(), sizeof(Real)}});
#pragma omp parallel for schedule(static) num_threads(threads_)
  for (std::int64_t i = 0; i < n; ++i) {
    if (ps_.kind[i] != Kind::Fluid) continue;
    ps_.rho[i] = out[i];
    ps_.p[i] = eos_.pressure(out[i]);
    volume_[i] = ps_.mass[i] / out[i];
  }
}

int FluidSystem::outflow_reason(std::size_t i, const Vec3& v) const {
  if (!settings_.domain.contains(ps_.pos[i])) return kOutOfDomain;
  if (!(v.norm() <= settings_.max_speed_ratio * eos_.c0())) return kTooFast;
  const Real r = ps_.rho[i] / fluid_.rho0;
  if (!(r >= settings_.density_min && r <= settings_.density_max)) return kDensityOutOfBand;
  return -1;
}

void FluidSystem::remove_outflow() {
  removed_last_ = 0;
  if (settings_.out_of_domain != OutflowPolicy::Remove) return;
  const std::int64_t n = static_cast<std::int64_t>(ps_.size());
  std::int64_t out = 0, out_owned = 0;
#pragma omp parallel for schedule(static) num_threads(threads_) reduction(+ : out, out_owned)
  for (std::int64_t i = 0; i < n; ++i)
    if (ps_.kind[i] == Kind::Fluid && finite(ps_.pos[i]) && outflow_reason(i, ps_.vvis[i]) >= 0) {
      ++out;
      out_owned += owned(i);
    }
  // With a partition, ghosts leave with their owners (the same state, the same test), and the
  // counts are the owners' summed over the processes.
  const std::int64_t out_all = partition_ ? partition_->sum(out_owned) : out;
  if (out_all == 0) return;
  // Survivors keep their order, so the run stays independent of the thread count. Their list
  // is held in p_over_rho2_'s storage, which no pass reads from the evaluation's last pass
  // until the next step's continuity pass has written it (a removal allocates nothing).
  p_over_rho2_.resize(ps_.size());
  std::uint32_t* const keep = internal::lend_storage<std::uint32_t>(p_over_rho2_).data();
  std::size_t kept = 0;
  std::array<std::int64_t, 3> by_reason{};
  std::size_t first = ps_.size();
  for (std::size_t i = 0; i < ps_.size(); ++i) {
    const int reason = ps_.kind[i] == Kind::Fluid && finite(ps_.pos[i]) ? outflow_reason(i, ps_.vvis[i]) : -1;
    if (reason >= 0) {
      if (owned(i)) ++by_reason[reason];
      if (first == ps_.size()) first = i;
      continue;
    }
    keep[kept++] = static_cast<std::uint32_t>(i);
  }
  for (int r = 0; r < 3; ++r)
    removed_by_reason_[r] += static_cast<std::size_t>(partition_ ? partition_->sum(by_reason[r]) : by_reason[r]);
  // What the error below would name, taken before the reorder; formatted only if it is thrown.
  // (A process with no particle leaving names none.)
  const bool named = first < ps_.size();
  const std::int64_t first_id = named ? std::int64_t{ps_.id[first]} : -1;
  const int first_reason = named ? outflow_reason(first, ps_.vvis[first]) : 0;
  const Vec3 first_pos = named ? ps_.pos[first] : Vec3::Zero();
  const Real first_speed = named ? ps_.vvis[first].norm() : 0.0, first_rho = named ? ps_.rho[first] : 0.0;
  if (out > 0) {
    const std::span<const std::uint32_t> survivors(keep, kept);
    // The evaluation that follows writes acc before reading it, and rebuilds the lists.
    ps_.permute(survivors, threads_, dead_list_bytes(), false);
    carry_marker_state(survivors);
  }
  removed_last_ = static_cast<std::size_t>(out_all);
  removed_total_ += removed_last_;
  n_fluid_ -= static_cast<std::size_t>(out);
  if (partition_) n_fluid_global_ -= removed_last_;
  list_age_ = -1;  // the lists index the old order
  if (static_cast<Real>(removed_total_) >
      settings_.max_lost_fraction * static_cast<Real>(n_fluid_initial_))
    throw StateError(concat("step ", steps_, " (t = ", time_, " s): ", removed_total_,
                            " fluid particles have been removed (", 100.0 * removed_total_ / n_fluid_initial_,
                            "% of ", n_fluid_initial_, "), more than solver.max_lost_fraction = ",
                            settings_.max_lost_fraction,
                            named ? concat("; the last: fluid particle ", first_id, " (", kOutflowReasons[first_reason],
                                           ", at ", fmt(first_pos), ", ", first_speed, " m/s, ", first_rho, " kg/m^3)")
                                  : std::string(" (on other processes)")));
  if (fluid_count() == 0)
    throw StateError(concat("step ", steps_, " (t = ", time_, " s): every fluid particle has left"));
}

template <class Self>
FluidSystem::StateScan FluidSystem::scan_state_of(Self& self, Real half) {
  auto& ps = self.ps_;
  const std::int64_t n = static_cast<std::int64_t>(ps.size());
  // With the Remove policy, particles out of the domain, too fast or outside the density band
  // are taken out after the next drift; here only a broken state stops the run.
  const bool stop = self.settings_.out_of_domain == OutflowPolicy::Stop;
  std::int64_t bad = n;
  Real v2 = 0.0, a2 = 0.0;
#pragma omp parallel for schedule(static) num_threads(self.threads_) reduction(min : bad) \
    reduction(max : v2, a2)
  for (std::int64_t i = 0; i < n; ++i) {
    if constexpr (!std::is_const_v<Self>)
      if (ps.kind[i] == Kind::Fluid) ps.vel[i] += half * ps.fluid_acc(i);
    bool ok = finite(ps.pos[i]) && finite(ps.vel[i]) && std::isfinite(ps.rho[i]) && std::isfinite(ps.p[i]);
    if (ps.kind[i] == Kind::Fluid) {
      const Vec3& a = ps.fluid_acc(i);
      ok = ok && finite(a) && ps.rho[i] > 0.0 && !(stop && self.outflow_reason(i, ps.vel[i]) >= 0);
      v2 = std::max(v2, ps.vel[i].squaredNorm());
      a2 = std::max(a2, a.squaredNorm());
    }
    if (!ok && self.owned(i)) bad = std::min(bad, i);  // a ghost's owner names it
  }
  return StateScan{bad == n ? -1 : bad, v2, a2};
}

FluidSystem::StateScan FluidSystem::scan_state() const { return scan_state_of(*this, 0.0); }
FluidSystem::StateScan FluidSystem::kick_and_scan(Real half) { return scan_state_of(*this, half); }

Real FluidSystem::check_state(std::int64_t step, const StateScan& s) const {
  if (partition_) {
    // Every process learns whether one failed, so none waits for a failed one, and all stop
    // with the message of the lowest-ranked process that failed.
    if (!partition_->any(s.bad >= 0)) return partition_->min(free_dt(s.v2, s.a2));
    std::string mine;
    if (s.bad >= 0) mine = describe_bad(step, static_cast<std::size_t>(s.bad)) + '\0';
    std::vector<std::byte> all(mine.size());
    if (!mine.empty()) std::memcpy(all.data(), mine.data(), mine.size());
    partition_->gather_all(all);
    throw StateError(std::string(reinterpret_cast<const char*>(all.data())));
  }
  if (s.bad < 0) return free_dt(s.v2, s.a2);
  throw StateError(describe_bad(step, static_cast<std::size_t>(s.bad)));
}

std::string FluidSystem::describe_bad(std::int64_t step, std::size_t i) const {
  const Domain& dom = settings_.domain;
  std::string what;
  if (!finite(ps_.pos[i])) what = concat("has a non-finite position ", fmt(ps_.pos[i]));
  else if (!finite(ps_.vel[i])) what = concat("has a non-finite velocity ", fmt(ps_.vel[i]));
  else if (!std::isfinite(ps_.rho[i]) || !std::isfinite(ps_.p[i]) || !(ps_.rho[i] > 0.0))
    what = concat("has a bad density ", ps_.rho[i], " / pressure ", ps_.p[i]);
  else if (ps_.kind[i] == Kind::Fluid && !finite(ps_.fluid_acc(i)))
    what = concat("has a non-finite acceleration ", fmt(ps_.fluid_acc(i)));
  else if (!dom.contains(ps_.pos[i]))
    what = concat("left the domain ", fmt(dom.lo), " - ", fmt(dom.hi), " at ", fmt(ps_.pos[i]));
  else if (!(ps_.vel[i].norm() <= settings_.max_speed_ratio * eos_.c0()))
    what = concat("runs away at ", ps_.vel[i].norm(), " m/s, above ", settings_.max_speed_ratio,
                  " x the speed of sound ", eos_.c0(), " m/s");
  else
    what = concat("has a density ", ps_.rho[i], " kg/m^3 outside the band [",
                  settings_.density_min, ", ", settings_.density_max, "] x rho0");
  return concat("step ", step, " (t = ", time_, " s): ", kind_name(ps_.kind[i]), " ", ps_.id[i], " ", what,
                partition_ ? concat(" (on process ", rank_, " of ", partition_->ranks(), ")") : std::string());
}

Vec3 FluidSystem::fluid_momentum() const {
  Vec3 m = Vec3::Zero();
  for (std::size_t i = 0; i < ps_.size(); ++i)
    if (ps_.kind[i] == Kind::Fluid && owned(i)) m += ps_.mass[i] * ps_.vel[i];
  return m;
}

Real FluidSystem::fluid_mass() const {
  Real m = 0.0;
  for (std::size_t i = 0; i < ps_.size(); ++i)
    if (ps_.kind[i] == Kind::Fluid && owned(i)) m += ps_.mass[i];
  return m;
}

Real FluidSystem::max_fluid_speed() const {
  Real v2 = 0.0;
  for (std::size_t i = 0; i < ps_.size(); ++i)
    if (ps_.kind[i] == Kind::Fluid && owned(i)) v2 = std::max(v2, ps_.vel[i].squaredNorm());
  return std::sqrt(v2);
}

// --- checkpoint and restart ---

void FluidSystem::restored() {
  backstop_terms_.clear();
  backstop_bad_.clear();
  const std::size_t n = ps_.size();
  const auto same = [&](const char* name, std::size_t size, std::size_t want) {
    if (size != want) throw InputError(concat("restored ", name, " must have ", want, " entries, got ", size));
  };
  for (const auto& [name, size] :
       {std::pair{"vel", ps_.vel.size()}, {"rho", ps_.rho.size()}, {"p", ps_.p.size()}, {"mass", ps_.mass.size()},
        {"kind", ps_.kind.size()}, {"group", ps_.group.size()}, {"id", ps_.id.size()},
        {"vvis", ps_.vvis.size()}, {"volume", volume_.size()}})
    same(name, size, n);
  same("integrator/xsph", xsph_.size(), settings_.xsph > 0.0 ? n : 0);
  std::size_t fluid = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (ps_.kind[i] == Kind::Fluid) {
      ++fluid;
    } else if (ps_.group[i] < 0 || ps_.group[i] >= group_count()) {
      throw InputError(concat("restored marker ", i, " must belong to one of the ", group_count(),
                              " groups, got group ", ps_.group[i]));
    }
  }
  if (n_fluid_ != fluid)
    throw InputError(concat("restored integrator/n_fluid must be the number of fluid particles, ", fluid, ", got ",
                            n_fluid_));
  same("fluid/acc", ps_.acc.size(), fluid);
  // The marker fields hold one row per marker, in the markers' particle order; those that
  // this scene does not keep (ParticleSet::keep_marker_fields) are empty, or were kept by an
  // older version and are dropped.
  ps_.row.resize(n);
  ps_.renumber_rows();
  drop_unread_projections();  // as initialize() did in the run that wrote the state
  for (const auto& [name, f] : {std::pair{"acc_wall", &ps_.acc_wall}, {"pos_body", &ps_.pos_body},
                                {"proj_body", &ps_.proj_body}, {"proj", &ps_.proj}}) {
    bool kept = false;
    for (const ParticleSet::Field& k : ps_.marker_fields()) kept = kept || k.array == f;
    if (kept)
      same((std::string("markers/") + name).c_str(), f->size(), n - fluid);
    else
      std::vector<Vec3>().swap(*f);
  }
  // A restored list (neighbours or marker contacts, "neighbors" or "contacts"): n ranges
  // start <= end within the index, whose entries are particle indices.
  const auto check_list = [&](const std::string& name, const NeighborList& l) {
    same((name + "/start").c_str(), l.start.size(), n);
    same((name + "/counts").c_str(), l.counts.size(), n);
    const char* entries = l.compact ? "/offset" : "/index";
    if (l.compact && !l.index.empty())
      throw InputError(concat("restored ", name, " is compact, so ", name, "/index must be empty, got ",
                              l.index.size(), " entries"));
    for (std::size_t i = 0; i < n; ++i) {
      if (l.packed && ps_.kind[i] == Kind::Fluid) {
        if (!(l.start[i] < l.end(i) && l.end(i) <= l.packed_entries.size()))
          throw InputError(concat("restored ", name, " range of fluid particle ", i, " must lie within the ",
                                  l.packed_entries.size(), " entries of ", name, "/packed_entries, got ", l.start[i],
                                  " to ", l.end(i)));
        grid_->check_packed(l, static_cast<std::uint32_t>(i));
        continue;
      }
      if (!(l.start[i] <= l.end(i) && l.end(i) <= l.entries()))
        throw InputError(concat("restored ", name, " range of particle ", i, " must lie within the ",
                                l.entries(), " entries of ", name, entries, ", got ", l.start[i], " to ",
                                l.end(i)));
      for (std::uint64_t k = l.start[i]; k < l.end(i); ++k)
        if (l.at(i, k) >= n)
          throw InputError(concat("restored ", name, entries, " entries must give particles < ", n,
                                  ", got ", l.at(i, k), " for particle ", i));
    }
  };
  if (list_age_ >= 0) {
    const std::size_t m = proj_markers_.size();
    same("projections/at_build", proj_at_build_.size(), m);
    same("projections/start", proj_list_.start.size(), m);
    same("projections/counts", proj_list_.counts.size(), m);
    same("projections/slot", proj_slot_.size(), m == 0 ? 0 : n);
    for (std::size_t k = 0; k < m; ++k) {
      if (proj_markers_[k] >= n || proj_slot_[proj_markers_[k]] != static_cast<std::int32_t>(k))
        throw InputError(concat("restored projections/markers entry ", k, " must be a particle whose slot is ", k,
                                ", got particle ", proj_markers_[k]));
      if (!(proj_list_.start[k] <= proj_list_.end(k) && proj_list_.end(k) <= proj_list_.index.size()))
        throw InputError(concat("restored projections range ", k, " must lie within the ", proj_list_.index.size(),
                                " entries of projections/index, got ", proj_list_.start[k], " to ", proj_list_.end(k)));
      for (std::uint64_t e = proj_list_.start[k]; e < proj_list_.end(k); ++e)
        if (proj_list_.index[e] >= n)
          throw InputError(concat("restored projections/index entries must be < ", n, ", got ", proj_list_.index[e]));
    }
    if (list_.packed) grid_->check_cells(n);
    check_list("neighbors", list_);
    for (int k = 0; k < 3; ++k) same(kStagedNames[k], grid_->staged(k).size(), n);
    if (!contact_.index.empty()) check_list("contacts", contact_);
  }
  index_group_slots();
  initialized_ = true;
  if (partition_ || list_age_ < 0) {
    // Every process holds the whole restored state: the lists are built as the run that wrote
    // it built them when it wrote it (with_whole_state).
    owner_.clear();
    if (partition_) {
      partition_->reset();
      n_fluid_global_ = n_fluid_;
      n_markers_global_ = n - n_fluid_;
    }
    const std::array<int, 3> c = grid_->cells();
    grid_->cell_starts().assign(static_cast<std::size_t>(c[0]) * c[1] * c[2] + 1, 0);
    // The writer counted this build before it wrote: counted once.
    if (list_age_ < 0 && list_builds_ > 0) --list_builds_;
    rebuild_lists(true);
  }
}

void FluidSystem::with_whole_state(const std::function<void()>& write) {
  if (!partition_) {
    write();
    return;
  }
  rebuild_lists(true);
  // Every owned particle as a record, with the arrays the next step reads.
  std::vector<std::vector<Real>*> arrays{&volume_};
  if (marker_contacts_on()) arrays.push_back(&wet_);
  const bool xs = !xsph_.empty();
  std::vector<std::uint32_t> mine, all_local;
  for (std::size_t i = 0; i < ps_.size(); ++i) {
    if (owned(i)) mine.push_back(static_cast<std::uint32_t>(i));
    all_local.push_back(static_cast<std::uint32_t>(i));
  }
  const std::size_t per = ps_.record_bytes() + (arrays.size() + (xs ? 3 : 0)) * sizeof(Real);
  const auto pack = [&](const std::vector<std::uint32_t>& which, std::vector<std::byte>& out) {
    out.clear();
    std::vector<std::byte> rec;
    for (const std::uint32_t i : which) {
      rec.clear();
      ps_.pack({i}, rec);
      out.insert(out.end(), rec.begin(), rec.end());
      for (const std::vector<Real>* a : arrays) {
        const Real v = (*a)[i];
        const auto* b = reinterpret_cast<const std::byte*>(&v);
        out.insert(out.end(), b, b + sizeof(Real));
      }
      if (xs)
        for (int k = 0; k < 3; ++k) {
          const Real v = xsph_[i][k];
          const auto* b = reinterpret_cast<const std::byte*>(&v);
          out.insert(out.end(), b, b + sizeof(Real));
        }
    }
  };
  const auto unpack = [&](const std::vector<std::byte>& in) {
    const std::size_t count = in.size() / per;
    ps_.select({}, threads_);
    for (std::vector<Real>* a : arrays) a->clear();
    xsph_.clear();
    for (std::size_t r = 0; r < count; ++r) {
      const std::byte* p = in.data() + r * per;
      ps_.append(p, 1);
      p += ps_.record_bytes();
      for (std::vector<Real>* a : arrays) {
        Real v;
        std::memcpy(&v, p, sizeof(Real));
        a->push_back(v);
        p += sizeof(Real);
      }
      if (xs) {
        Vec3 v;
        std::memcpy(v.data(), p, 3 * sizeof(Real));
        xsph_.push_back(v);
      }
    }
    n_fluid_ = 0;
    for (std::size_t i = 0; i < ps_.size(); ++i) n_fluid_ += ps_.kind[i] == Kind::Fluid;
  };
  std::vector<std::byte> whole;
  pack(mine, whole);
  partition_->gather_first(whole);
  if (rank_ == 0) {
    // Process 0's own state aside; the whole one in its place, without lists.
    std::vector<std::byte> saved;
    pack(all_local, saved);
    // What the whole state does without: swapped with empty arrays, and back (swap_aside()
    // twice leaves the system as it was).
    std::vector<std::int32_t> owner;
    NeighborList list, contact, proj;
    std::vector<std::uint32_t> proj_markers, cells;
    std::vector<std::int32_t> proj_slot;
    std::vector<Vec3> proj_at;
    std::vector<Real> p_prev, wet_prev, p_over;
    std::array<std::vector<float>, 3> staged;
    const auto swap_aside = [&] {
      owner.swap(owner_);
      std::swap(list, list_);
      std::swap(contact, contact_);
      std::swap(proj, proj_list_);
      proj_markers.swap(proj_markers_);
      proj_slot.swap(proj_slot_);
      proj_at.swap(proj_at_build_);
      cells.swap(grid_->cell_starts());
      for (int k = 0; k < 3; ++k) staged[k].swap(grid_->staged(k));
      p_prev.swap(p_prev_);
      wet_prev.swap(wet_prev_);
      p_over.swap(p_over_rho2_);
    };
    swap_aside();
    const int age = list_age_;
    list_age_ = -1;
    unpack(whole);
    p_over_rho2_.assign(ps_.size(), 0.0);  // recomputed by the next step before it is read
    std::exception_ptr failed;
    try {
      write();
    } catch (...) {
      failed = std::current_exception();
    }
    unpack(saved);
    list_age_ = age;
    swap_aside();
    // A failed write is process 0's alone: the others learn of it below and all throw.
    const bool bad = partition_->any(failed != nullptr);
    if (bad) std::rethrow_exception(failed);
  } else if (partition_->any(false)) {
    throw StateError("the checkpoint could not be written by process 0, which names the cause");
  }
}

}  // namespace sph

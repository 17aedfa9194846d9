#include "sph/particles.hpp"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <type_traits>

namespace sph {

template <class T>
void ParticleSet::register_field(std::vector<Field>& to, const char* name, std::vector<T>& f) {
  std::vector<T>* field = &f;
  // A per-particle Vec3 field trades arrays with the buffer; a marker field (shorter) is copied
  // back, so that it keeps an allocation of its own size and the buffer one of the set's.
  const bool swap = &to == &fields_;
  to.push_back(Field{
      name, [field](std::size_t n) { field->resize(n); },
      [this, field, swap](std::span<const std::uint32_t> order, int threads, std::byte* narrow) {
        (void)swap;  // read by the Vec3 fields only
        const std::int64_t n = static_cast<std::int64_t>(order.size());
        if (narrow) {
          // Through a buffer of 8 bytes an element: a Vec3 field one component at a time (the
          // components are independent, so each is gathered and written back in turn).
          static_assert(sizeof(T) <= sizeof(Real) || std::is_same_v<T, Vec3>);
          if constexpr (std::is_same_v<T, Vec3>) {
            Real* out = reinterpret_cast<Real*>(narrow);
            for (int c = 0; c < 3; ++c) {
              Real* comp = field->data()->data() + c;
#pragma omp parallel for schedule(static) num_threads(threads)
              for (std::int64_t i = 0; i < n; ++i) out[i] = comp[3 * std::size_t{order[i]}];
#pragma omp parallel for schedule(static) num_threads(threads)
              for (std::int64_t i = 0; i < n; ++i) comp[3 * i] = out[i];
            }
            field->resize(order.size());
            return;
          }
        }
        if (!narrow) reorder_.resize(order.size());
        if constexpr (std::is_same_v<T, Vec3>) {
          if (!swap) {
            Vec3* out = reorder_.data();
#pragma omp parallel for schedule(static) num_threads(threads)
            for (std::int64_t i = 0; i < n; ++i) out[i] = (*field)[order[i]];
            std::copy(out, out + n, field->data());
            field->resize(order.size());  // a selection's order may be shorter
            return;
          }
          // Gathered into the buffer, which then becomes the field; the buffer keeps the
          // field's old array for the next field.
#pragma omp parallel for schedule(static) num_threads(threads)
          for (std::int64_t i = 0; i < n; ++i) reorder_[i] = (*field)[order[i]];
          field->swap(reorder_);
        } else {
          // Smaller elements: gathered into the same buffer's bytes and copied back, so that
          // one buffer of the largest element serves every field.
          static_assert(sizeof(T) <= sizeof(Vec3) && std::is_trivially_copyable_v<T>);
          T* out = narrow ? reinterpret_cast<T*>(narrow) : reinterpret_cast<T*>(reorder_.data());
#pragma omp parallel for schedule(static) num_threads(threads)
          for (std::int64_t i = 0; i < n; ++i) out[i] = (*field)[order[i]];
          field->resize(order.size());  // a removal's order is shorter than the field
          if (!order.empty()) std::memcpy(field->data(), out, order.size() * sizeof(T));
        }
      },
      [field] { return field->capacity() * sizeof(T); },
      [field] { field->shrink_to_fit(); }, field, sizeof(T),
      [field] { return reinterpret_cast<std::byte*>(field->data()); }});
}

void ParticleSet::register_all() {
  fields_.clear();
  marker_fields_.clear();
  register_field(fields_, "pos", pos);
  register_field(fields_, "vel", vel);
  register_field(fields_, "rho", rho);
  register_field(fields_, "p", p);
  register_field(fields_, "mass", mass);
  register_field(fields_, "kind", kind);
  register_field(fields_, "group", group);
  register_field(fields_, "id", id);
  register_field(fields_, "vvis", vvis);
  register_field(fields_, "row", row);
  fluid_fields_.clear();
  register_field(fluid_fields_, "acc", acc);
  if (motion_) {
    register_field(marker_fields_, "acc_wall", acc_wall);
    register_field(marker_fields_, "pos_body", pos_body);
    if (projection_) register_field(marker_fields_, "proj_body", proj_body);
  }
  if (projection_) register_field(marker_fields_, "proj", proj);
}

ParticleSet::ParticleSet() { register_all(); }

void ParticleSet::keep_marker_fields(bool motion, bool projection) {
  if (motion == motion_ && projection == projection_) return;
  const std::size_t m = rows_;
  const Real nan = std::numeric_limits<Real>::quiet_NaN();
  const auto keep = [&](std::vector<Vec3>& f, bool on, const auto& neutral) {
    if (!on) {
      std::vector<Vec3>().swap(f);
    } else if (f.size() != m) {
      f.resize(m);
      for (std::size_t i = 0; i < size(); ++i)
        if (row[i] >= 0) f[row[i]] = neutral(i);
    }
  };
  keep(acc_wall, motion, [](std::size_t) { return Vec3::Zero(); });
  keep(pos_body, motion, [&](std::size_t i) { return pos[i]; });
  keep(proj_body, motion && projection, [&](std::size_t) { return Vec3::Constant(nan); });
  keep(proj, projection, [&](std::size_t) { return Vec3::Constant(nan); });
  motion_ = motion;
  projection_ = projection;
  register_all();
}

std::size_t ParticleSet::buffer_bytes() const { return reorder_.capacity() * sizeof(Vec3); }

void ParticleSet::shrink_to_fit() {
  for (const Field& f : fields_) f.shrink();
  for (const Field& f : marker_fields_) f.shrink();
  for (const Field& f : fluid_fields_) f.shrink();
  reorder_.clear();
  reorder_.shrink_to_fit();
  row_order_.clear();
  row_order_.shrink_to_fit();
  if (!marker_fields_.empty()) row_order_.reserve(markers());  // permute() fills it without allocating
}

void ParticleSet::renumber_rows() {
  std::int32_t m = 0, f = 0;
  for (std::size_t i = 0; i < size(); ++i) row[i] = kind[i] == Kind::Fluid ? ~f++ : m++;
  rows_ = static_cast<std::size_t>(m);
  fluid_rows_ = static_cast<std::size_t>(f);
}

std::size_t ParticleSet::add(Kind k, const Vec3& x, const Vec3& v, Real rho0, Real m,
                             std::int32_t grp) {
  const std::size_t i = size();
  // The neighbour lists and the cell sort index particles with 32 bits.
  if (i >= std::numeric_limits<std::uint32_t>::max())
    throw InputError(internal::concat("the particles and markers must be fewer than ", std::numeric_limits<std::uint32_t>::max(),
                            " (32-bit indices), got one more at ", i));
  if (k != Kind::Fluid && (grp < 0 || grp > std::numeric_limits<GroupIndex>::max()))
    throw InputError(internal::concat("a marker's group must be in [0, ", std::numeric_limits<GroupIndex>::max(),
                                      "], got ", grp));
  if (next_id_ > std::numeric_limits<ParticleId>::max())
    throw InputError(internal::concat("particle ids are 32-bit: no id is left for particle ", i, " after ", next_id_,
                                      " particles were added in this run, the most is ",
                                      std::uint64_t{std::numeric_limits<ParticleId>::max()} + 1));
  for (const Field& f : fields_) f.resize(i + 1);
  const std::size_t r = markers();
  if (k != Kind::Fluid) {
    if (r >= static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max()))
      throw InputError(internal::concat("the markers must be fewer than ", std::numeric_limits<std::int32_t>::max(),
                                        " (32-bit rows), got one more at ", r));
    for (const Field& f : marker_fields_) f.resize(r + 1);
    rows_ = r + 1;
  }
  const std::size_t fr = fluid_rows_;
  if (k == Kind::Fluid) {
    if (fr >= static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max()))
      throw InputError(internal::concat("the fluid particles must be fewer than ", std::numeric_limits<std::int32_t>::max(),
                                        " (32-bit rows), got one more at ", fr));
    for (const Field& f : fluid_fields_) f.resize(fr + 1);
    fluid_rows_ = fr + 1;
  }
  const Real nan = std::numeric_limits<Real>::quiet_NaN();
  pos[i] = x;
  vel[i] = v;
  rho[i] = rho0;
  p[i] = 0.0;
  mass[i] = m;
  kind[i] = k;
  group[i] = static_cast<GroupIndex>(k == Kind::Fluid ? -1 : grp);
  id[i] = next_id_++;
  vvis[i] = v;
  if (k == Kind::Fluid) {
    row[i] = ~static_cast<std::int32_t>(fr);
    acc[fr].setZero();
  } else {
    row[i] = static_cast<std::int32_t>(r);
    if (motion_) {
      acc_wall[r].setZero();
      pos_body[r] = x;
      if (projection_) proj_body[r] = Vec3::Constant(nan);
    }
    if (projection_) proj[r] = Vec3::Constant(nan);
  }
  return i;
}

void ParticleSet::permute(std::span<const std::uint32_t> order, int threads, std::span<std::byte> lent,
                          bool carry_fluid) {
  permute_fields(order, threads, lent, carry_fluid, false);
}

void ParticleSet::select(const std::vector<std::uint32_t>& keep, int threads) {
  permute_fields(keep, threads, {}, true, true);
}

std::size_t ParticleSet::record_bytes() const {
  std::size_t b = 0;
  for (const Field& f : fields_) b += f.elem;
  for (const Field& f : marker_fields_) b += f.elem;
  for (const Field& f : fluid_fields_) b += f.elem;
  return b;
}

void ParticleSet::pack(const std::vector<std::uint32_t>& which, std::vector<std::byte>& out) const {
  const std::size_t rb = record_bytes();
  const std::size_t at = out.size();
  out.resize(at + which.size() * rb);
  std::byte* o = out.data() + at;
  // A record holds every field: a particle's entry, or zeros where it has no row.
  const auto put = [&o](const std::vector<Field>& fs, bool has, std::size_t r) {
    for (const Field& f : fs) {
      if (has)
        std::memcpy(o, f.data() + r * f.elem, f.elem);
      else
        std::memset(o, 0, f.elem);
      o += f.elem;
    }
  };
  for (const std::uint32_t i : which) {
    const bool marker = row[i] >= 0;
    const std::size_t r = static_cast<std::size_t>(marker ? row[i] : ~row[i]);
    put(fields_, true, i);
    put(marker_fields_, marker, r);
    put(fluid_fields_, !marker, r);
  }
}

void ParticleSet::append(const std::byte* in, std::size_t count) {
  const std::size_t n0 = size(), m0 = markers(), f0 = fluid_rows();
  // Markers among the records: kind is read from its place in each record.
  std::size_t kind_at = 0;
  for (const Field& f : fields_) {
    if (f.array == &kind) break;
    kind_at += f.elem;
  }
  const std::size_t rb = record_bytes();
  std::size_t new_markers = 0;
  for (std::size_t r = 0; r < count; ++r)
    if (static_cast<Kind>(in[r * rb + kind_at]) != Kind::Fluid) ++new_markers;
  for (const Field& f : fields_) f.resize(n0 + count);
  for (const Field& f : marker_fields_) f.resize(m0 + new_markers);
  for (const Field& f : fluid_fields_) f.resize(f0 + count - new_markers);
  std::size_t m = m0, fl = f0;
  const std::byte* src = in;
  const auto take = [&src](const std::vector<Field>& fs, bool has, std::size_t at) {
    for (const Field& f : fs) {
      if (has) std::memcpy(f.data() + at * f.elem, src, f.elem);
      src += f.elem;
    }
  };
  for (std::size_t r = 0; r < count; ++r) {
    const std::size_t i = n0 + r;
    take(fields_, true, i);
    const bool marker = kind[i] != Kind::Fluid;
    take(marker_fields_, marker, m);
    take(fluid_fields_, !marker, fl);
    row[i] = marker ? static_cast<std::int32_t>(m++) : ~static_cast<std::int32_t>(fl++);
  }
  rows_ = m;
  fluid_rows_ = fl;
}

void ParticleSet::permute_fields(std::span<const std::uint32_t> order, int threads, std::span<std::byte> lent,
                                 bool carry_fluid, bool drop_markers) {
  const std::int64_t n = static_cast<std::int64_t>(order.size());
  // With lent bytes, pos is gathered into them and its own array, now dead, serves as the
  // buffer of the other fields (parked in reorder_); at the end it takes its new values back
  // from the lent bytes. So a reorder needs no buffer of the set's size of its own, and copies
  // one field more than it gathers.
  // With bytes for one real a particle, every field goes through them (ParticleSet::Field).
  const bool aligned = reinterpret_cast<std::uintptr_t>(lent.data()) % alignof(Vec3) == 0;
  Vec3* parked = nullptr;
  std::byte* narrow = nullptr;
  if (aligned && lent.size() < order.size() * sizeof(Vec3) && lent.size() >= order.size() * sizeof(Real) &&
      !order.empty())
    narrow = lent.data();
  if (aligned && lent.size() >= order.size() * sizeof(Vec3) && pos.size() >= order.size() && !order.empty()) {
    parked = reinterpret_cast<Vec3*>(lent.data());
    const Vec3* from = pos.data();
#pragma omp parallel for schedule(static) num_threads(threads)
    for (std::int64_t i = 0; i < n; ++i) parked[i] = from[order[i]];
    pos.swap(reorder_);
  }
  for (const Field& f : fields_)
    if (!(parked && f.array == &pos)) f.permute(order, threads, narrow);
  // row[] moved with the particles: it lists the markers' and the fluid's old rows in their
  // new order. A removal (of fluid) leaves the markers' order as it was; a sort reorders the
  // rows to match. Without marker fields (a scene whose walls stand still, all of Approach 2)
  // only the rows' numbers change, and the old rows need not be kept; nor the fluid's when its
  // fields are dead.
  const bool gather = !marker_fields_.empty();
  const bool gather_fluid = carry_fluid && !fluid_fields_.empty();
  row_order_.clear();
  std::vector<std::uint32_t> fluid_order;  // only while the fluid's fields are carried
  if (gather_fluid) fluid_order.reserve(order.size());
  bool same_markers = true, same_fluid = true;
  std::size_t kept = 0, kept_fluid = 0;
  for (std::size_t i = 0; i < row.size(); ++i)  // (pos, parked, is empty)
    if (row[i] >= 0) {
      same_markers = same_markers && row[i] == static_cast<std::int32_t>(kept);
      ++kept;
      if (gather) row_order_.push_back(static_cast<std::uint32_t>(row[i]));
    } else {
      same_fluid = same_fluid && ~row[i] == static_cast<std::int32_t>(kept_fluid);
      ++kept_fluid;
      if (gather_fluid) fluid_order.push_back(static_cast<std::uint32_t>(~row[i]));
    }
  if (kept != markers() && !drop_markers) {
    if (parked) pos.swap(reorder_);  // the fields are broken in any case; pos has its storage back
    throw std::logic_error(internal::concat("a reorder must keep every marker: ", markers(), " markers, ", kept, " kept"));
  }
  same_markers = same_markers && kept == markers();
  same_fluid = same_fluid && kept_fluid == fluid_rows();
  if (!same_markers)
    for (const Field& f : marker_fields_) f.permute(row_order_, threads, narrow);
  if (!same_fluid)
    for (const Field& f : fluid_fields_) {
      if (gather_fluid)
        f.permute(fluid_order, threads, narrow);
      else
        f.resize(kept_fluid);
    }
  if (parked) {
    pos.swap(reorder_);
    pos.resize(order.size());
    Vec3* to = pos.data();
#pragma omp parallel for schedule(static) num_threads(threads)
    for (std::int64_t i = 0; i < n; ++i) to[i] = parked[i];
  }
  if (!(same_markers && same_fluid)) renumber_rows();
}

}  // namespace sph

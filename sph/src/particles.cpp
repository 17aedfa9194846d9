#include "sph/particles.hpp"

#include <cstring>
#include <limits>
#include <type_traits>

namespace sph {

template <class T>
void ParticleSet::register_field(const char* name, std::vector<T>& f) {
  std::vector<T>* field = &f;
  fields_.push_back(Field{
      name, [field](std::size_t n) { field->resize(n); },
      [this, field](const std::vector<std::uint32_t>& order, int threads) {
        const std::int64_t n = static_cast<std::int64_t>(order.size());
        reorder_.resize(order.size());
        if constexpr (std::is_same_v<T, Vec3>) {
          // Gathered into the buffer, which then becomes the field; the buffer keeps the
          // field's old array for the next field.
#pragma omp parallel for schedule(static) num_threads(threads)
          for (std::int64_t i = 0; i < n; ++i) reorder_[i] = (*field)[order[i]];
          field->swap(reorder_);
        } else {
          // Smaller elements: gathered into the same buffer's bytes and copied back, so that
          // one buffer of the largest element serves every field.
          static_assert(sizeof(T) <= sizeof(Vec3) && std::is_trivially_copyable_v<T>);
          T* out = reinterpret_cast<T*>(reorder_.data());
#pragma omp parallel for schedule(static) num_threads(threads)
          for (std::int64_t i = 0; i < n; ++i) out[i] = (*field)[order[i]];
          field->resize(order.size());  // a removal's order is shorter than the field
          std::memcpy(field->data(), out, order.size() * sizeof(T));
        }
      },
      [field] { return field->capacity() * sizeof(T); },
      [field] { field->shrink_to_fit(); }});
}

void ParticleSet::register_all() {
  fields_.clear();
  register_field("pos", pos);
  register_field("vel", vel);
  register_field("rho", rho);
  register_field("p", p);
  register_field("mass", mass);
  register_field("kind", kind);
  register_field("group", group);
  register_field("id", id);
  register_field("acc", acc);
  register_field("drho", drho);
  register_field("vel_half", vel_half);
  register_field("vvis", vvis);
  register_field("acc_wall", acc_wall);
  register_field("pos_body", pos_body);
  register_field("proj_body", proj_body);
  register_field("proj", proj);
}

ParticleSet::ParticleSet() { register_all(); }

std::size_t ParticleSet::buffer_bytes() const { return reorder_.capacity() * sizeof(Vec3); }

void ParticleSet::shrink_to_fit() {
  for (const Field& f : fields_) f.shrink();
  reorder_.clear();
  reorder_.shrink_to_fit();
}

std::size_t ParticleSet::add(Kind k, const Vec3& x, const Vec3& v, Real rho0, Real m,
                             std::int32_t grp) {
  const std::size_t i = size();
  // The neighbour lists and the cell sort index particles with 32 bits.
  if (i >= std::numeric_limits<std::uint32_t>::max())
    throw InputError(internal::concat("the particles and markers must be fewer than ", std::numeric_limits<std::uint32_t>::max(),
                            " (32-bit indices), got one more at ", i));
  for (const Field& f : fields_) f.resize(i + 1);
  const Real nan = std::numeric_limits<Real>::quiet_NaN();
  pos[i] = x;
  vel[i] = v;
  rho[i] = rho0;
  p[i] = 0.0;
  mass[i] = m;
  kind[i] = k;
  group[i] = k == Kind::Fluid ? -1 : grp;
  id[i] = next_id_++;
  acc[i].setZero();
  drho[i] = 0.0;
  vel_half[i] = v;
  vvis[i] = v;
  acc_wall[i].setZero();
  pos_body[i] = x;
  proj_body[i] = Vec3::Constant(nan);
  proj[i] = Vec3::Constant(nan);
  return i;
}

void ParticleSet::permute(const std::vector<std::uint32_t>& order, int threads) {
  for (const Field& f : fields_) f.permute(order, threads);
}

}  // namespace sph

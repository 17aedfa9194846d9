#include "rigid/rigid_world.hpp"

#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "mesh_body.hpp"

namespace rigid {

namespace {

btVector3 bt(const Vec3& v) { return btVector3(v.x(), v.y(), v.z()); }
Vec3 eig(const btVector3& v) { return Vec3(v.x(), v.y(), v.z()); }

template <class... Args>
std::string concat(const Args&... args) {
  std::ostringstream os;
  os.precision(9);
  (os << ... << args);
  return os.str();
}

void require_positive(const BodyDesc& d, const char* what, double v) {
  if (!(v > 0.0))
    throw InputError(concat("body '", d.name, "' ", what, " must be > 0 (got ", v, ")"));
}

double smallest_dimension(const BodyDesc& d) {
  switch (d.shape) {
    case ShapeKind::Box: return 2.0 * d.half_extents.minCoeff();
    case ShapeKind::Sphere: return 2.0 * d.radius;
    case ShapeKind::Cylinder:
    case ShapeKind::Capsule: return 2.0 * std::min(d.radius, d.half_height > 0 ? d.half_height : d.radius);
    case ShapeKind::ConvexHull:
    case ShapeKind::Mesh: return internal::smallest_extent(*d.mesh);
  }
  return 0.0;
}

}  // namespace

MassProperties mass_properties(const BodyDesc& d) {
  const double pi = std::numbers::pi;
  MassProperties m;
  switch (d.shape) {
    case ShapeKind::Box: {
      require_positive(d, "half_extents.x", d.half_extents.x());
      require_positive(d, "half_extents.y", d.half_extents.y());
      require_positive(d, "half_extents.z", d.half_extents.z());
      const Vec3 e2 = d.half_extents.cwiseProduct(d.half_extents);
      m.volume = 8.0 * d.half_extents.prod();
      m.inertia_per_mass = Vec3(e2.y() + e2.z(), e2.x() + e2.z(), e2.x() + e2.y()) / 3.0;
      break;
    }
    case ShapeKind::Sphere: {
      require_positive(d, "radius", d.radius);
      m.volume = 4.0 / 3.0 * pi * std::pow(d.radius, 3);
      m.inertia_per_mass = Vec3::Constant(0.4 * d.radius * d.radius);
      break;
    }
    case ShapeKind::Cylinder: {
      require_positive(d, "radius", d.radius);
      require_positive(d, "half_height", d.half_height);
      const double r2 = d.radius * d.radius, h2 = d.half_height * d.half_height;
      m.volume = 2.0 * pi * r2 * d.half_height;
      m.inertia_per_mass = Vec3(r2 / 4.0 + h2 / 3.0, r2 / 4.0 + h2 / 3.0, r2 / 2.0);
      break;
    }
    case ShapeKind::Capsule: {
      require_positive(d, "radius", d.radius);
      if (!(d.half_height >= 0.0))
        throw InputError(concat("body '", d.name, "' half_height must be >= 0 (got ", d.half_height, ")"));
      const double r = d.radius, h = d.half_height, r2 = r * r;
      const double vc = 2.0 * pi * r2 * h, vs = 4.0 / 3.0 * pi * r2 * r;
      m.volume = vc + vs;
      // Cylinder plus two hemispheres (parallel-axis terms about the capsule's centre).
      const double ixx = vc * (r2 / 4.0 + h * h / 3.0) + vs * (0.4 * r2 + h * h + 0.75 * h * r);
      const double izz = vc * r2 / 2.0 + vs * 0.4 * r2;
      m.inertia_per_mass = Vec3(ixx, ixx, izz) / m.volume;
      break;
    }
    case ShapeKind::ConvexHull:
    case ShapeKind::Mesh: m = internal::mesh_mass_properties(d); break;
  }
  return m;
}

RigidWorld::RigidWorld(const Vec3& gravity)
    : config_(std::make_unique<btDefaultCollisionConfiguration>()),
      dispatcher_(std::make_unique<btCollisionDispatcher>(config_.get())),
      broadphase_(std::make_unique<btDbvtBroadphase>()),
      solver_(std::make_unique<btSequentialImpulseConstraintSolver>()),
      owned_world_(std::make_unique<btDiscreteDynamicsWorld>(dispatcher_.get(), broadphase_.get(),
                                                             solver_.get(), config_.get())) {
  world_ = owned_world_.get();
  world_->setGravity(bt(gravity));
}

RigidWorld::RigidWorld(btDiscreteDynamicsWorld* world) : world_(world) {
  if (!world) throw InputError("RigidWorld: the world to attach to must not be null");
}

RigidWorld::~RigidWorld() {
  for (Body& b : bodies_) {
    if (!b.owned) continue;
    world_->removeRigidBody(b.body);
    delete b.body->getMotionState();
    delete b.body;
  }
}

BodyId RigidWorld::add_body(const BodyDesc& d) {
  const MassProperties mp = mass_properties(d);
  double mass = 0.0;
  if (d.motion == Motion::Dynamic) {
    if (d.mass != 0.0) {
      require_positive(d, "mass", d.mass);
      mass = d.mass;
    } else {
      require_positive(d, "density", d.density);
      mass = d.density * mp.volume;
    }
  }
  // Bullet's default margin (4 cm) assumes objects of 0.05-10 m; SPH scenes are centimetres.
  const double margin = d.margin > 0.0 ? d.margin : std::min(0.004, 0.01 * smallest_dimension(d));
  std::unique_ptr<btCollisionShape> shape;
  switch (d.shape) {
    case ShapeKind::Box: shape = std::make_unique<btBoxShape>(bt(d.half_extents)); break;
    case ShapeKind::Sphere: shape = std::make_unique<btSphereShape>(d.radius); break;
    case ShapeKind::Cylinder:
      shape = std::make_unique<btCylinderShapeZ>(btVector3(d.radius, d.radius, d.half_height));
      break;
    case ShapeKind::Capsule:
      shape = std::make_unique<btCapsuleShapeZ>(d.radius, 2.0 * d.half_height);
      break;
    case ShapeKind::ConvexHull: shape = internal::make_convex_hull_shape(d, margin); break;
    case ShapeKind::Mesh: shape = internal::make_mesh_shape(d, margin, *world_); break;
  }
  if (d.shape != ShapeKind::Sphere && d.shape != ShapeKind::Capsule) shape->setMargin(margin);

  btTransform start;
  start.setOrigin(bt(d.position));
  const Quat q = d.orientation.normalized();
  start.setRotation(btQuaternion(q.x(), q.y(), q.z(), q.w()));
  const btVector3 inertia = bt(mass * mp.inertia_per_mass);
  btRigidBody::btRigidBodyConstructionInfo info(mass, new btDefaultMotionState(start), shape.get(),
                                                inertia);
  info.m_friction = d.friction;
  info.m_restitution = d.restitution;
  auto* body = new btRigidBody(info);
  if (d.motion == Motion::Kinematic)
    body->setCollisionFlags(body->getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
  if (d.motion != Motion::Static) {
    // Fluid forces do not wake a sleeping body: bodies never sleep.
    body->setActivationState(DISABLE_DEACTIVATION);
    body->setLinearVelocity(bt(d.velocity));
    body->setAngularVelocity(bt(d.angular_velocity));
    body->setLinearFactor(bt(d.linear_factor));
    body->setAngularFactor(bt(d.angular_factor));
  }
  world_->addRigidBody(body);
  shapes_.push_back(std::move(shape));
  bodies_.push_back(Body{d.name, body, true});
  return BodyId{static_cast<int>(bodies_.size()) - 1};
}

BodyId RigidWorld::adopt(btRigidBody* body, const std::string& name) {
  if (!body) throw InputError(concat("adopt: body '", name, "' must not be null"));
  body->setActivationState(DISABLE_DEACTIVATION);
  bodies_.push_back(Body{name, body, false});
  return BodyId{static_cast<int>(bodies_.size()) - 1};
}

const RigidWorld::Body& RigidWorld::get(BodyId b) const {
  if (b.index < 0 || b.index >= body_count())
    throw InputError(concat("body handle ", b.index, " is not a body of this world (",
                            body_count(), " bodies)"));
  return bodies_[b.index];
}

void RigidWorld::apply(BodyId b, const Vec3& force, const Vec3& torque) {
  btRigidBody* body = get(b).body;
  body->applyCentralForce(bt(force));
  body->applyTorque(bt(torque));
}

void RigidWorld::set_kinematic_state(BodyId b, const BodyState& s) {
  btRigidBody* body = get(b).body;
  if (!body->isKinematicObject())
    throw InputError(concat("body '", get(b).name, "' is not kinematic: its motion cannot be prescribed"));
  btTransform T;
  T.setOrigin(bt(s.position));
  const Quat q = s.orientation.normalized();
  T.setRotation(btQuaternion(q.x(), q.y(), q.z(), q.w()));
  body->setCenterOfMassTransform(T);
  if (body->getMotionState()) body->getMotionState()->setWorldTransform(T);
  body->setLinearVelocity(bt(s.velocity));
  body->setAngularVelocity(bt(s.angular_velocity));
}

void RigidWorld::step(double dt) {
  if (!(dt > 0.0)) throw InputError(concat("rigid step dt must be > 0 (got ", dt, ")"));
  // Exactly one internal step of dt: maxSubSteps = 0 makes Bullet step by dt itself.
  world_->stepSimulation(dt, 0);
  time_ += dt;
}

BodyState RigidWorld::state(BodyId b) const {
  const btRigidBody* body = get(b).body;
  const btTransform& T = body->getCenterOfMassTransform();  // not the interpolated motion state
  const btQuaternion q = T.getRotation();
  BodyState s;
  s.position = eig(T.getOrigin());
  s.orientation = Quat(q.w(), q.x(), q.y(), q.z());
  s.velocity = eig(body->getLinearVelocity());
  s.angular_velocity = eig(body->getAngularVelocity());
  return s;
}

double RigidWorld::mass(BodyId b) const {
  const double inv = get(b).body->getInvMass();
  return inv > 0.0 ? 1.0 / inv : 0.0;
}

const std::string& RigidWorld::name(BodyId b) const { return get(b).name; }
btRigidBody* RigidWorld::bullet_body(BodyId b) const { return get(b).body; }

}  // namespace rigid

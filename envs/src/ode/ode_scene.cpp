#include "ode/ode_scene.hpp"

#include <cmath>

#include "ode/ode_runtime.hpp"
#include "sprout/envs/ode_types.hpp"

namespace sprout::envs::ode {

Scene::Scene(SpaceKind kind) {
  ensure_ready();
  world_.reset(dWorldCreate());
  space_.reset(kind == SpaceKind::hash ? dHashSpaceCreate(nullptr) : dSimpleSpaceCreate(nullptr));
  contacts_.reset(dJointGroupCreate(0));
  dWorldSetGravity(world(), 0.0, 0.0, -9.81);
  ground_ = dCreatePlane(space(), 0.0, 0.0, 1.0, 0.0);
}

dBodyID Scene::add_body(const Vec3& position) {
  dBodyID b = dBodyCreate(world());
  bodies_.push_back(b);
  dBodySetPosition(b, position[0], position[1], position[2]);
  return b;
}

dJointID Scene::add_joint(dJointID joint) {
  joints_.push_back(joint);
  return joint;
}

void Scene::abandon() {
  (void)contacts_.release();
  (void)space_.release();
  (void)world_.release();
  ground_ = nullptr;
  joints_.clear();
  geoms_.clear();
  bodies_.clear();
}

void Scene::clear_model() {
  dJointGroupEmpty(contacts());
  for (dJointID j : joints_) dJointDestroy(j);
  for (dGeomID g : geoms_) dGeomDestroy(g);
  for (dBodyID b : bodies_) dBodyDestroy(b);
  joints_.clear();
  geoms_.clear();
  bodies_.clear();
}

dGeomID Scene::add_capsule(dBodyID body, double radius, double length, const Vec3& offset, const dMatrix3& R) {
  dGeomID g = dCreateCapsule(space(), radius, length);
  geoms_.push_back(g);
  dGeomSetBody(g, body);
  dGeomSetOffsetPosition(g, offset[0], offset[1], offset[2]);
  dGeomSetOffsetRotation(g, R);
  return g;
}

dGeomID Scene::add_sphere(dBodyID body, double radius, const Vec3& offset) {
  dGeomID g = dCreateSphere(space(), radius);
  geoms_.push_back(g);
  dGeomSetBody(g, body);
  dGeomSetOffsetPosition(g, offset[0], offset[1], offset[2]);
  return g;
}

std::vector<Shape> Scene::shapes() const {
  std::vector<Shape> out;
  out.reserve(geoms_.size());
  for (dGeomID g : geoms_) {
    Shape s;
    const dBodyID body = dGeomGetBody(g);
    for (std::size_t i = 0; i < bodies_.size(); ++i)
      if (bodies_[i] == body) s.body = static_cast<int>(i);
    const dReal* p = dGeomGetPosition(g);
    const int cls = dGeomGetClass(g);
    if (cls == dCapsuleClass) {
      dReal radius = 0, length = 0;
      dGeomCapsuleGetParams(g, &radius, &length);
      const dReal* R = dGeomGetRotation(g);  // 3x4 row-major: the geom's z axis is column 2
      const Vec3 axis{R[2], R[6], R[10]};
      for (int k = 0; k < 3; ++k) {
        s.a[k] = p[k] - 0.5 * length * axis[k];
        s.b[k] = p[k] + 0.5 * length * axis[k];
      }
      s.radius = radius;
    } else if (cls == dSphereClass) {
      s.kind = Shape::Kind::sphere;
      for (int k = 0; k < 3; ++k) s.a[k] = s.b[k] = p[k];
      s.radius = dGeomSphereGetRadius(g);
    } else {
      continue;  // no other geom class is made here
    }
    out.push_back(s);
  }
  return out;
}

void Scene::step(double dt) {
  if (dWorldStep(world(), dt) == 0) throw OdeError("ODE dWorldStep failed (out of step memory)");
  dJointGroupEmpty(contacts());
}

void rotation_about(dMatrix3 R, const Vec3& axis, double angle) {
  dRFromAxisAndAngle(R, axis[0], axis[1], axis[2], angle);
}

void add_reference_armature(dMass& mass, double k) {
  mass.I[0] += k;
  mass.I[3] += k;
  mass.I[6] += k;
}

std::vector<BodyInfo> body_infos(std::span<const dBodyID> bodies, std::span<const char* const> names) {
  std::vector<BodyInfo> out;
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    dMass m;
    dBodyGetMass(bodies[i], &m);
    out.push_back({names[i], m.mass, {m.I[0], m.I[5], m.I[10]}});
  }
  return out;
}

std::optional<std::string> speed_violation(std::span<const dBodyID> bodies, std::span<const char* const> names,
                                           double max_linear, double max_angular) {
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    const dReal* v = dBodyGetLinearVel(bodies[i]);
    const dReal* w = dBodyGetAngularVel(bodies[i]);
    const double linear = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    const double angular = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
    // Written so that NaN speeds count as violations too.
    if (!(linear <= max_linear))
      return "body " + std::string(names[i]) + " linear speed " + std::to_string(linear) + " m/s exceeds " +
             std::to_string(max_linear);
    if (!(angular <= max_angular))
      return "body " + std::string(names[i]) + " angular speed " + std::to_string(angular) + " rad/s exceeds " +
             std::to_string(max_angular);
  }
  return std::nullopt;
}

std::optional<std::string> non_finite_observation(std::span<const double> obs, std::span<const std::string> names) {
  for (std::size_t i = 0; i < obs.size(); ++i)
    if (!std::isfinite(obs[i]))
      return "observation " + names[i] + " (dim " + std::to_string(i) + ") is " + std::to_string(obs[i]);
  return std::nullopt;
}

}  // namespace sprout::envs::ode

#pragma once
// RAII ownership of one ODE simulation: a world, a collision space, a contact joint group and the ground
// plane z = 0, plus the model built in it (bodies, geoms, joints), which clear_model() removes so that a reset
// rebuilds the model in the same world. Keeping the world keeps ODE's step memory arena: destroying it at
// every reset cost about a fifth of the Humanoid's time (the allocator returning and re-faulting the pages).
// Also the small geometric helpers both ODE envs use. Internal to sprout_envs.
#include <ode/ode.h>

#include <array>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "sprout/envs/env.hpp"
#include "sprout/envs/ode_types.hpp"

namespace sprout::envs::ode {

using Vec3 = std::array<double, 3>;

struct WorldDeleter {
  void operator()(dxWorld* w) const noexcept { dWorldDestroy(w); }
};
struct SpaceDeleter {
  void operator()(dxSpace* s) const noexcept { dSpaceDestroy(s); }
};
struct JointGroupDeleter {
  void operator()(dxJointGroup* g) const noexcept { dJointGroupDestroy(g); }
};

// Which broad phase the space uses (Half-Cheetah: hash, Humanoid: simple).
enum class SpaceKind { hash, simple };

// One world with gravity (0, 0, -9.81), ODE's default ERP/CFM, a space holding the ground plane, and an empty
// contact group. Not copyable; not thread-safe (one thread at a time, like all of ODE).
class Scene {
 public:
  explicit Scene(SpaceKind kind);
  Scene(const Scene&) = delete;
  Scene& operator=(const Scene&) = delete;

  dWorldID world() const { return world_.get(); }
  dSpaceID space() const { return space_.get(); }
  dJointGroupID contacts() const { return contacts_.get(); }
  dGeomID ground() const { return ground_; }

  // A body at `position` with identity orientation.
  dBodyID add_body(const Vec3& position);
  // Records a joint the model made (so that clear_model() destroys it); returns it.
  dJointID add_joint(dJointID joint);
  // A capsule (radius, cylinder length, along geom z) fixed to `body` at `offset` with rotation `R`.
  dGeomID add_capsule(dBodyID body, double radius, double length, const Vec3& offset, const dMatrix3& R);
  // A sphere fixed to `body` at `offset`.
  dGeomID add_sphere(dBodyID body, double radius, const Vec3& offset);
  // Every capsule and sphere made through this Scene, in world coordinates now (not the ground), with the
  // index of its body in the order of add_body.
  std::vector<Shape> shapes() const;
  // One integration step of `dt` seconds with dWorldStep (exact LCP), then empties the contact group.
  // Throws OdeError if ODE reports a failure.
  void step(double dt);
  // Destroys every joint, geom and body made through this Scene (not the ground), leaving an empty world
  // with its settings. A model rebuilt afterwards behaves bit for bit as one built in a fresh Scene.
  void clear_model();
  // Gives up the world, space and contact group without destroying them (a deliberate leak of a few hundred
  // kB), for use after an OdeError: ODE may have been interrupted mid-operation (a space left locked inside
  // dSpaceCollide, a half-done step), and destroying such a world can trip further ODE assertions inside a
  // destructor. The Scene is unusable afterwards.
  void abandon();

 private:
  // Declaration order = reverse destruction order: contacts, then the space (and its geoms), then the world.
  std::unique_ptr<dxWorld, WorldDeleter> world_;
  std::unique_ptr<dxSpace, SpaceDeleter> space_;
  std::unique_ptr<dxJointGroup, JointGroupDeleter> contacts_;
  dGeomID ground_ = nullptr;
  std::vector<dBodyID> bodies_;
  std::vector<dGeomID> geoms_;
  std::vector<dJointID> joints_;
};

// Rotation matrix of `angle` radians about `axis` (normalised by ODE).
void rotation_about(dMatrix3 R, const Vec3& axis, double angle);

// Adds `k` to flat elements 0, 3 and 6 of ODE's 3x4 inertia storage: Ixx, a padding slot and the upper
// off-diagonal I_yz. This is the reference's "armature" (REFERENCE.md 3.5, 19.3); ODE's inverse reads only the
// lower triangle, so the dynamics see diag(Ixx + k, Iyy, Izz) plus an asymmetric term in the gyroscopic product.
void add_reference_armature(dMass& mass, double k);

// The first body of `bodies` whose linear speed exceeds `max_linear` (m/s) or angular speed `max_angular`
// (rad/s), as a reason naming the body and the speed; nullopt if none (allocates only then).
std::optional<std::string> speed_violation(std::span<const dBodyID> bodies, std::span<const char* const> names,
                                           double max_linear, double max_angular);

// Name, mass and diagonal inertia of each body, for inspection and tests.
std::vector<BodyInfo> body_infos(std::span<const dBodyID> bodies, std::span<const char* const> names);

// The first non-finite value of `obs` as a reason naming the dim; nullopt if all are finite.
std::optional<std::string> non_finite_observation(std::span<const double> obs, std::span<const std::string> names);

}  // namespace sprout::envs::ode

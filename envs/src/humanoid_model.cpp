// The Humanoid's bodies, joints and contacts (see humanoid.hpp, humanoid_model.hpp). Section numbers refer to
// /work/shared/spec/REFERENCE.md.
#include "humanoid_model.hpp"

#include <cmath>
#include <numbers>
#include <vector>

namespace sprout::envs {
namespace {

using namespace humanoid_model;
using ode::Vec3;

constexpr double kDensity = 943.0;  // initial mass computation, then rescaled (4.1)
constexpr double kGroundMu = 1.0;   // 4.4
constexpr double kRho = 0.1;
constexpr double kDeg = std::numbers::pi / 180.0;

enum class GeomKind { capsule, sphere };

// A geom fixed to its body: cylinder length (capsules), offset in the body frame, rotation (axis, angle).
struct GeomSpec {
  GeomKind shape;
  double radius;
  double length;
  Vec3 offset;
  Vec3 axis;
  double angle;
};

// A part of a body's mass: a capsule along body axis `direction` (1 = x, 3 = z) or a sphere, at the origin.
struct MassPart {
  GeomKind shape;
  int direction;
  double radius;
  double length;
};

struct BodySpec {
  const char* name;
  Vec3 origin;
  bool tilted;  // initial quaternion (1, 0, -0.002, 0), normalised by ODE (4.1)
  std::vector<GeomSpec> geoms;
  std::vector<MassPart> mass_parts;
  double armature;     // added to raw inertia slots 0, 3, 6 before the rescale (19.3)
  double target_mass;  // the rescale target (4.1)
};

// 4.1. Torso, lwaist and pelvis capsules lie along y but their masses are computed along body x; the
// shins' and lower arms' armature is lost in the reference (applied before their mass is created).
const std::array<BodySpec, kBodies>& body_specs() {
  static const std::array<BodySpec, kBodies> specs = [] {
    const double half_pi = std::numbers::pi / 2.0, quarter_pi = std::numbers::pi / 4.0;
    const double thigh_length = std::hypot(0.01, 0.34);          // fromto (0,0,0)-(0,+-0.01,-0.34)
    const double thigh_angle = std::acos(-0.34 / thigh_length);  // 3.11219 rad
    const double arm_length = std::sqrt(3.0) * 0.16;             // fromto along (+-0.16, +-0.16, +-0.16)
    const Vec3 x{1.0, 0.0, 0.0}, none{0.0, 0.0, 1.0};
    const auto capsule = [](double r, double l, Vec3 off, Vec3 axis, double angle) {
      return GeomSpec{GeomKind::capsule, r, l, off, axis, angle};
    };
    const auto sphere = [&](double r, Vec3 off) { return GeomSpec{GeomKind::sphere, r, 0.0, off, none, 0.0}; };
    const auto xcap = [](double r, double l) { return MassPart{GeomKind::capsule, 1, r, l}; };
    const auto zcap = [](double r, double l) { return MassPart{GeomKind::capsule, 3, r, l}; };
    const auto ball = [](double r) { return MassPart{GeomKind::sphere, 0, r, 0.0}; };
    const double shin_mass = 2.6324944224829134 + 1.7671458676442586;  // shin + foot, rescaled together
    // clang-format off
    return std::array<BodySpec, kBodies>{{
        {"torso", {0.0, 0.0, 1.4}, false,
         {capsule(0.07, 0.14, {0, 0, 0}, x, half_pi), sphere(0.09, {0, 0, 0.19}),
          capsule(0.06, 0.12, {-0.01, 0, -0.12}, x, half_pi)},
         {xcap(0.07, 0.14), ball(0.09), xcap(0.06, 0.12)}, 0.0, 8.3220789393593630},
        {"lwaist", {-0.01, 0.0, 1.14}, true, {capsule(0.06, 0.12, {0, 0, 0}, x, half_pi)}, {xcap(0.06, 0.12)},
         0.02, 2.0357520395261859},
        {"pelvis", {-0.01, 0.0, 0.975}, true, {capsule(0.09, 0.14, {-0.02, 0, 0}, x, half_pi)},
         {xcap(0.09, 0.14)}, 0.02, 5.8527871136377847},
        {"right_thigh", {-0.01, -0.1, 0.935}, false,
         {capsule(0.06, thigh_length, {0, 0.005, -0.17}, {-1, 0, 0}, thigh_angle)}, {zcap(0.06, thigh_length)},
         0.01, 4.5255562577477759},
        {"right_shin", {-0.01, -0.09, 0.532}, false,
         {capsule(0.049, 0.3, {0, 0, -0.15}, none, 0.0), sphere(0.075, {0, 0, -0.35})},
         {zcap(0.049, 0.3), ball(0.075)}, 0.0, shin_mass},
        // The left thigh's offset keeps +0.005 (not mirrored) as in the reference.
        {"left_thigh", {-0.01, 0.1, 0.935}, false,
         {capsule(0.06, thigh_length, {0, 0.005, -0.17}, {1, 0, 0}, thigh_angle)}, {zcap(0.06, thigh_length)},
         0.01, 4.5255562577477759},
        {"left_shin", {-0.01, 0.09, 0.532}, false,
         {capsule(0.049, 0.3, {0, 0, -0.15}, none, 0.0), sphere(0.075, {0, 0, -0.35})},
         {zcap(0.049, 0.3), ball(0.075)}, 0.0, shin_mass},
        {"right_upper_arm", {0.0, -0.17, 1.46}, false,
         {capsule(0.04, arm_length, {0.08, -0.08, -0.08}, {-1, -1, 0}, quarter_pi)}, {zcap(0.04, arm_length)},
         0.0068, 1.5940598415616263},
        {"right_lower_arm", {0.18, -0.35, 1.28}, false,
         {capsule(0.031, arm_length, {0.09, 0.09, 0.09}, {-1, 1, 0}, quarter_pi), sphere(0.04, {0.16, 0.16, 0.18})},
         {zcap(0.031, arm_length), ball(0.04)}, 0.0, 1.1983431305833825},
        {"left_upper_arm", {0.0, 0.17, 1.46}, false,
         {capsule(0.04, arm_length, {0.08, 0.08, -0.08}, {1, -1, 0}, quarter_pi)}, {zcap(0.04, arm_length)},
         0.0068, 1.5940598415616263},
        {"left_lower_arm", {0.18, 0.35, 1.28}, false,
         {capsule(0.031, arm_length, {0.09, -0.09, 0.09}, {1, 1, 0}, quarter_pi), sphere(0.04, {0.16, -0.16, 0.18})},
         {zcap(0.031, arm_length), ball(0.04)}, 0.0, 1.1983431305833825},
    }};
    // clang-format on
  }();
  return specs;
}

Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec3 normalised(const Vec3& a) {
  const double n = std::sqrt(dot(a, a));
  return {a[0] / n, a[1] / n, a[2] / n};
}
// R v and R^T v for ODE's row-major 3x4 rotation storage.
Vec3 rotate(const dReal* R, const Vec3& v) {
  return {R[0] * v[0] + R[1] * v[1] + R[2] * v[2], R[4] * v[0] + R[5] * v[1] + R[6] * v[2],
          R[8] * v[0] + R[9] * v[1] + R[10] * v[2]};
}
Vec3 rotate_back(const dReal* R, const Vec3& v) {
  return {R[0] * v[0] + R[4] * v[1] + R[8] * v[2], R[1] * v[0] + R[5] * v[1] + R[9] * v[2],
          R[2] * v[0] + R[6] * v[1] + R[10] * v[2]};
}

}  // namespace

void Humanoid::Sim::build(const HumanoidConfig& c) {
  scene.clear_model();
  total_mass = 0.0;
  ground_surface = dSurfaceParameters{};
  body_surface = dSurfaceParameters{};
  dMatrix3 R;
  for (int i = 0; i < kBodies; ++i) {
    const BodySpec& s = body_specs()[i];
    body[i] = scene.add_body(s.origin);
    if (s.tilted) {
      const dQuaternion q = {1.0, 0.0, -0.002, 0.0};
      dBodySetQuaternion(body[i], q);
    }
    for (const GeomSpec& g : s.geoms) {
      if (g.shape == GeomKind::sphere) {
        scene.add_sphere(body[i], g.radius, g.offset);
      } else {
        ode::rotation_about(R, g.axis, g.angle);
        scene.add_capsule(body[i], g.radius, g.length, g.offset, R);
      }
    }
    dMass m;
    dMassSetZero(&m);
    for (const MassPart& p : s.mass_parts) {
      dMass part;
      if (p.shape == GeomKind::sphere)
        dMassSetSphere(&part, kDensity, p.radius);
      else
        dMassSetCapsule(&part, kDensity, p.direction, p.radius, p.length);
      dMassAdd(&m, &part);
    }
    if (c.apply_armature && s.armature > 0.0) ode::add_reference_armature(m, s.armature);
    dMassAdjust(&m, s.target_mass);
    dBodySetMass(body[i], &m);
    mass[i] = m.mass;
    total_mass += m.mass;
  }
  for (int k = 0; k < kJoints; ++k) {
    const JointSpec& s = kJointSpecs[k];
    const dBodyID b1 = body[s.body1], b2 = body[s.body2];
    const Vec3 &p = s.anchor, &a = s.axis_a, &b = s.axis_b;
    const auto& lim = s.limits_deg;
    dJointID j = nullptr;
    switch (s.kind) {
      case JointKind::hinge:
        j = scene.add_joint(dJointCreateHinge(scene.world(), nullptr));
        dJointAttach(j, b1, b2);
        dJointSetHingeAnchor(j, p[0], p[1], p[2]);
        dJointSetHingeAxis(j, a[0], a[1], a[2]);
        dJointSetHingeParam(j, dParamLoStop, lim[0][0] * kDeg);
        dJointSetHingeParam(j, dParamHiStop, lim[0][1] * kDeg);
        break;
      case JointKind::universal:
        j = scene.add_joint(dJointCreateUniversal(scene.world(), nullptr));
        dJointAttach(j, b1, b2);
        dJointSetUniversalAnchor(j, p[0], p[1], p[2]);
        dJointSetUniversalAxis1(j, a[0], a[1], a[2]);
        dJointSetUniversalAxis2(j, b[0], b[1], b[2]);
        dJointSetUniversalParam(j, dParamLoStop, lim[0][0] * kDeg);
        dJointSetUniversalParam(j, dParamHiStop, lim[0][1] * kDeg);
        dJointSetUniversalParam(j, dParamLoStop2, lim[1][0] * kDeg);
        dJointSetUniversalParam(j, dParamHiStop2, lim[1][1] * kDeg);
        break;
      case JointKind::hip: {
        dJointID ball = scene.add_joint(dJointCreateBall(scene.world(), nullptr));
        dJointAttach(ball, b1, b2);
        dJointSetBallAnchor(ball, p[0], p[1], p[2]);
        j = scene.add_joint(dJointCreateAMotor(scene.world(), nullptr));
        dJointAttach(j, b1, b2);
        dJointSetAMotorMode(j, dAMotorEuler);
        dJointSetAMotorAxis(j, 0, 1, a[0], a[1], a[2]);
        dJointSetAMotorAxis(j, 2, 2, b[0], b[1], b[2]);
        dJointSetAMotorParam(j, dParamLoStop, lim[0][0] * kDeg);
        dJointSetAMotorParam(j, dParamHiStop, lim[0][1] * kDeg);
        dJointSetAMotorParam(j, dParamLoStop2, lim[1][0] * kDeg);
        dJointSetAMotorParam(j, dParamHiStop2, lim[1][1] * kDeg);
        dJointSetAMotorParam(j, dParamLoStop3, lim[2][0] * kDeg);
        dJointSetAMotorParam(j, dParamHiStop3, lim[2][1] * kDeg);
        const dReal* R1 = dBodyGetRotation(b1);
        const dReal* R2 = dBodyGetRotation(b2);
        const Vec3 axis0 = normalised(a), axis2 = normalised(b);
        hip[k] = {rotate_back(R1, axis0), rotate_back(R2, axis2), rotate_back(R1, axis2), rotate_back(R2, axis0)};
        break;
      }
    }
    joint[k] = j;
  }
  // Ground contacts (4.4): friction approximation per approx_ground, rolling friction, soft CFM, bounce.
  constexpr int kApprox[] = {0, dContactApprox1, dContactApprox1_1, dContactApprox1_N,
                             dContactApprox1_1 | dContactApprox1_2};
  ground_surface.mode = kApprox[c.approx_ground] | dContactRolling;
  ground_surface.mu = kGroundMu;
  ground_surface.rho = kRho;
  body_surface.mode = 0;
  body_surface.mu = 0.0;  // body-body contacts are frictionless
  if (c.soft_cfm >= 0.0) {
    ground_surface.mode |= dContactSoftCFM;
    ground_surface.soft_cfm = c.soft_cfm;
    body_surface.mode |= dContactSoftCFM;
    body_surface.soft_cfm = c.soft_cfm;
  }
  if (c.bounce_ground >= 0.0) {
    ground_surface.mode |= dContactBounce;
    ground_surface.bounce = c.bounce_ground;
    ground_surface.bounce_vel = c.bounce_vel;
  }
  if (c.soft_erp >= 0.0) {
    ground_surface.mode |= dContactSoftERP;
    ground_surface.soft_erp = c.soft_erp;
  }
  if (c.slip1 >= 0.0) {
    ground_surface.mode |= dContactSlip1;
    ground_surface.slip1 = c.slip1;
  }
  if (c.slip2 >= 0.0) {
    ground_surface.mode |= dContactSlip2;
    ground_surface.slip2 = c.slip2;
  }
}

// The collision pass of one sub-step (4.4): every geom against the ground, and geoms of bodies that no joint
// connects (dAreConnected also counts the contact joints made earlier in this pass, 19.6); up to 2 contacts.
void Humanoid::Sim::collide() {
  dSpaceCollide(scene.space(), this, [](void* data, dGeomID a, dGeomID b) {
    auto& sim = *static_cast<Sim*>(data);
    if (sim.inject_ode_error) {
      sim.inject_ode_error = false;
      (void)dJointGetHingeAngle(sim.joint[2]);  // an AMotor: ODE's assertion fires inside dSpaceCollide
    }
    const dGeomID ground = sim.scene.ground();
    const dBodyID b1 = dGeomGetBody(a), b2 = dGeomGetBody(b);
    const bool with_ground = a == ground || b == ground;
    if (!with_ground && dAreConnected(b1, b2)) return;
    dContact contact[2];
    const int n = dCollide(a, b, 2, &contact[0].geom, sizeof(dContact));
    for (int i = 0; i < n; ++i) {
      contact[i].surface = with_ground ? sim.ground_surface : sim.body_surface;
      dJointID j = dJointCreateContact(sim.scene.world(), sim.scene.contacts(), &contact[i]);
      dJointAttach(j, b1, b2);
    }
  });
}

void Humanoid::Sim::add_torques(const std::array<double, kActionDim>& torque) const {
  for (int k = 0; k < kJoints; ++k) {
    const double* t = &torque[kJointSpecs[k].first_dof];
    switch (kJointSpecs[k].kind) {
      case JointKind::hinge:
        dJointAddHingeTorque(joint[k], t[0]);
        break;
      case JointKind::universal:
        dJointAddUniversalTorques(joint[k], t[0], t[1]);
        break;
      case JointKind::hip:
        dJointAddAMotorTorques(joint[k], t[0], t[1], t[2]);
        break;
    }
  }
}

double Humanoid::Sim::com_x() const {
  double weighted = 0.0;
  for (int i = 0; i < kBodies; ++i) weighted += mass[i] * dBodyGetPosition(body[i])[0];
  return weighted / total_mass;
}

std::array<double, 3> Humanoid::Sim::hip_angles_now(int k) const {
  const JointSpec& s = kJointSpecs[k];
  const dReal* R1 = dBodyGetRotation(body[s.body1]);
  const dReal* R2 = dBodyGetRotation(body[s.body2]);
  const Vec3 ax0 = rotate(R1, hip[k].axis0_in_body1);
  const Vec3 ax2 = rotate(R2, hip[k].axis2_in_body2);
  const Vec3 ax1 = normalised(cross(ax2, ax0));
  const Vec3 ref1 = rotate(R1, hip[k].ref_in_body1);
  const Vec3 ref2 = rotate(R2, hip[k].ref_in_body2);
  return {-std::atan2(dot(ax2, cross(ax0, ref1)), dot(ax2, ref1)),
          -std::atan2(dot(ax2, ax0), dot(ax2, cross(ax0, ax1))),
          -std::atan2(dot(ref2, ax1), dot(ref2, cross(ax1, ax2)))};
}

}  // namespace sprout::envs

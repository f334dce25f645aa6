// Humanoid (see humanoid.hpp). Section numbers refer to /work/shared/spec/REFERENCE.md.
#include "sprout/envs/humanoid.hpp"

#include <algorithm>
#include <cmath>

#include "ode/ode_scene.hpp"

namespace sprout::envs {
namespace {

using ode::Vec3;

constexpr double kDt = 0.003;      // physics step (2)
constexpr int kSubSteps = 5;       // control period 0.015 s (2)
constexpr double kDensity = 943.0; // initial mass computation, then rescaled (4.1)
constexpr double kControlCost = 0.05;
constexpr double kGroundMu = 1.0;  // 4.4
constexpr double kRho = 0.1;
constexpr double kMaxLinearSpeed = 100.0;  // DEFAULTS.md "diverged when"
constexpr double kMaxAngularSpeed = 1000.0;
constexpr double kDeg = M_PI / 180.0;

constexpr int kBodies = 11;
constexpr int kJoints = 10;

enum class Shape { capsule, sphere };

// A geom fixed to its body: cylinder length (capsules), offset in the body frame, rotation (axis, angle).
struct GeomSpec {
  Shape shape;
  double radius;
  double length;
  Vec3 offset;
  Vec3 axis;
  double angle;
};

// A part of a body's mass: a capsule along body axis `direction` (1 = x, 3 = z) or a sphere, at the origin.
struct MassPart {
  Shape shape;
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

constexpr std::array<const char*, kBodies> kBodyNames = {
    "torso",     "lwaist",          "pelvis",          "right_thigh",    "right_shin",     "left_thigh",
    "left_shin", "right_upper_arm", "right_lower_arm", "left_upper_arm", "left_lower_arm"};

// 4.1. Torso, lwaist and pelvis capsules lie along y but their masses are computed along body x; the
// shins' and lower arms' armature is lost in the reference (applied before their mass is created).
const std::array<BodySpec, kBodies>& body_specs() {
  static const std::array<BodySpec, kBodies> specs = [] {
    const double half_pi = M_PI / 2.0;
    const double thigh_length = std::hypot(0.01, 0.34);            // fromto (0,0,0)-(0,+-0.01,-0.34)
    const double thigh_angle = std::acos(-0.34 / thigh_length);    // 3.11219 rad
    const double arm_length = std::sqrt(3.0) * 0.16;               // fromto along (+-0.16, +-0.16, +-0.16)
    const Vec3 x{1.0, 0.0, 0.0}, none{0.0, 0.0, 1.0};
    const auto capsule = [](double r, double l, Vec3 off, Vec3 axis, double angle) {
      return GeomSpec{Shape::capsule, r, l, off, axis, angle};
    };
    const auto sphere = [&](double r, Vec3 off) { return GeomSpec{Shape::sphere, r, 0.0, off, none, 0.0}; };
    const auto xcap = [](double r, double l) { return MassPart{Shape::capsule, 1, r, l}; };
    const auto zcap = [](double r, double l) { return MassPart{Shape::capsule, 3, r, l}; };
    const auto ball = [](double r) { return MassPart{Shape::sphere, 0, r, 0.0}; };
    const double shin_mass = 2.6324944224829134 + 1.7671458676442586;  // shin + foot, rescaled together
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
         {capsule(0.04, arm_length, {0.08, -0.08, -0.08}, {-1, -1, 0}, M_PI / 4.0)}, {zcap(0.04, arm_length)},
         0.0068, 1.5940598415616263},
        {"right_lower_arm", {0.18, -0.35, 1.28}, false,
         {capsule(0.031, arm_length, {0.09, 0.09, 0.09}, {-1, 1, 0}, M_PI / 4.0), sphere(0.04, {0.16, 0.16, 0.18})},
         {zcap(0.031, arm_length), ball(0.04)}, 0.0, 1.1983431305833825},
        {"left_upper_arm", {0.0, 0.17, 1.46}, false,
         {capsule(0.04, arm_length, {0.08, 0.08, -0.08}, {1, -1, 0}, M_PI / 4.0)}, {zcap(0.04, arm_length)},
         0.0068, 1.5940598415616263},
        {"left_lower_arm", {0.18, 0.35, 1.28}, false,
         {capsule(0.031, arm_length, {0.09, -0.09, 0.09}, {1, 1, 0}, M_PI / 4.0), sphere(0.04, {0.16, -0.16, 0.18})},
         {zcap(0.031, arm_length), ball(0.04)}, 0.0, 1.1983431305833825},
    }};
  }();
  return specs;
}

enum class JointKind { hinge, universal, hip };

// 4.2. hinge: axis_a; universal: axis1 = axis_a, axis2 = axis_b; hip: a ball joint plus an Euler AMotor with
// axis 0 = axis_a fixed in body1 (the pelvis) and axis 2 = axis_b fixed in body2 (the thigh).
struct JointSpec {
  const char* name;
  JointKind kind;
  int body1, body2;
  Vec3 anchor;
  Vec3 axis_a, axis_b;
  std::array<std::array<double, 2>, 3> limits_deg;  // per degree of freedom, [lo, hi]
  int first_dof;                                      // index of its first coordinate among the 17
};

constexpr std::array<JointSpec, kJoints> kJointSpecs = {{
    {"abdomen", JointKind::universal, 1, 0, {-0.01, 0, 1.205}, {0, 0, 1}, {0, 1, 0}, {{{-45, 45}, {-75, 30}}}, 0},
    {"abdomen_x", JointKind::hinge, 2, 1, {-0.01, 0, 1.075}, {1, 0, 0}, {}, {{{-35, 35}}}, 2},
    {"right_hip", JointKind::hip, 2, 3, {-0.01, -0.1, 0.935}, {0, -1, 0}, {0, 0, -1},
     {{{-110, 20}, {-60, 35}, {-25, 5}}}, 3},
    {"right_knee", JointKind::hinge, 3, 4, {-0.01, -0.09, 0.552}, {0, 1, 0}, {}, {{{-160, -2}}}, 6},
    {"left_hip", JointKind::hip, 2, 5, {-0.01, 0.1, 0.935}, {0, -1, 0}, {0, 0, 1},
     {{{-110, 20}, {-60, 35}, {-25, 5}}}, 7},
    {"left_knee", JointKind::hinge, 5, 6, {-0.01, 0.09, 0.552}, {0, 1, 0}, {}, {{{-150, -2}}}, 10},
    {"right_shoulder", JointKind::universal, 7, 0, {0, -0.17, 1.46}, {2, 1, 1}, {0, -1, 1}, {{{-85, 60}, {-85, 60}}}, 11},
    {"right_elbow", JointKind::hinge, 8, 7, {0.18, -0.35, 1.28}, {0, -1, 1}, {}, {{{-90, 50}}}, 13},
    {"left_shoulder", JointKind::universal, 9, 0, {0, 0.17, 1.46}, {2, -1, 1}, {0, 1, 1}, {{{-60, 85}, {-60, 85}}}, 14},
    {"left_elbow", JointKind::hinge, 10, 9, {0.18, 0.35, 1.28}, {0, -1, -1}, {}, {{{-90, 50}}}, 16},
}};

// Gears (4.3), in coordinate order.
constexpr std::array<double, Humanoid::kActionDim> kGears = {40, 40, 40, 120, 40, 40, 80, 120, 40,
                                                             40, 80, 10, 10,  10,  10, 10, 10};
// Coordinate names (4.5), in coordinate order.
constexpr std::array<const char*, Humanoid::kActionDim> kCoordinateNames = {
    "abdomen_z",       "abdomen_y",       "abdomen_x",   "right_hip_y",    "right_hip_x",    "right_hip_z",
    "right_knee",      "left_hip_y",      "left_hip_x",  "left_hip_z",     "left_knee",      "right_shoulder1",
    "right_shoulder2", "right_elbow",     "left_shoulder1", "left_shoulder2", "left_elbow"};

constexpr int kAngle0 = 5;   // observation index of coordinate 0's angle
constexpr int kRate0 = 28;   // observation index of coordinate 0's rate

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

EnvInfo make_info(double total_mass) {
  EnvInfo info;
  info.name = "humanoid";
  info.obs_dim = Humanoid::kObsDim;
  info.action_dim = Humanoid::kActionDim;
  info.observation_names = {"torso_z", "torso_qw", "torso_qx", "torso_qy", "torso_qz"};
  for (const char* n : kCoordinateNames) info.observation_names.push_back(std::string(n) + "_angle");
  for (const char* n : {"torso_vx", "torso_vy", "torso_vz", "torso_wx", "torso_wy", "torso_wz"})
    info.observation_names.push_back(n);
  for (const char* n : kCoordinateNames) info.observation_names.push_back(std::string(n) + "_rate");
  for (const char* n : kCoordinateNames) info.action_names.push_back(std::string(n) + "_torque");
  info.reward_term_names = {"forward", "control", "alive", "terminal"};
  // REFERENCE.md 7.4 / 4.5 / 4.3: coordinate k has angle 5 + k, rate 28 + k and action k.
  info.limb_groups = {
      {"abdomen", {5, 6, 7, 28, 29, 30}, {0, 1, 2}},
      {"hips", {8, 9, 10, 12, 13, 14, 31, 32, 33, 35, 36, 37}, {3, 4, 5, 7, 8, 9}},
      {"right_hip", {8, 9, 10, 31, 32, 33}, {3, 4, 5}},
      {"left_hip", {12, 13, 14, 35, 36, 37}, {7, 8, 9}},
      {"knees", {11, 15, 34, 38}, {6, 10}},
      {"right_knee", {11, 34}, {6}},
      {"left_knee", {15, 38}, {10}},
      {"shoulders", {16, 17, 19, 20, 39, 40, 42, 43}, {11, 12, 14, 15}},
      {"right_shoulder", {16, 17, 39, 40}, {11, 12}},
      {"left_shoulder", {19, 20, 42, 43}, {14, 15}},
      {"elbows", {18, 21, 41, 44}, {13, 16}},
      {"right_elbow", {18, 41}, {13}},
      {"left_elbow", {21, 44}, {16}},
  };
  info.total_mass = total_mass;
  return info;
}

}  // namespace

bool humanoid_torso_absorbing(double torso_z) { return torso_z < 0.8 || torso_z >= 1.7; }

// ---------------------------------------------------------------------------------------------------------
// The per-episode physics: built from the config at reset, thrown away at the next reset or after an error.

struct Humanoid::Sim {
  // What the Euler angles of one hip are measured against (ODE's AMotor convention, 19.1, 19.2): the two
  // fixed axes in their bodies' frames and, for the first and last angle, a reference vector per body
  // (axis 2 in the pelvis frame and axis 0 in the thigh frame, as they were when the joint was made).
  struct HipFrame {
    Vec3 axis0_in_body1, axis2_in_body2, ref_in_body1, ref_in_body2;
  };

  ode::Scene scene{ode::SpaceKind::simple};
  std::array<dBodyID, kBodies> body{};
  std::array<double, kBodies> mass{};
  double total_mass = 0.0;
  std::array<dJointID, kJoints> joint{};  // the hinge or universal, or the hip's AMotor
  std::array<HipFrame, kJoints> hip{};     // hips only
  dSurfaceParameters ground_surface{}, body_surface{};

  explicit Sim(const HumanoidConfig& c) { build(c); }
  // (Re)builds the model in `scene` in its initial state, removing the previous one.
  void build(const HumanoidConfig& c);
  void collide();
  void add_torques(const std::array<double, kActionDim>& torque) const;
  double com_x() const;
  // The current Euler angles of hip joint k (no lag).
  std::array<double, 3> hip_angles_now(int k) const;
};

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
      if (g.shape == Shape::sphere) {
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
      if (p.shape == Shape::sphere)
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
      case JointKind::hinge: dJointAddHingeTorque(joint[k], t[0]); break;
      case JointKind::universal: dJointAddUniversalTorques(joint[k], t[0], t[1]); break;
      case JointKind::hip: dJointAddAMotorTorques(joint[k], t[0], t[1], t[2]); break;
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

// ---------------------------------------------------------------------------------------------------------

HumanoidConfig HumanoidConfig::from_params(const EnvParams& p) {
  HumanoidConfig c;
  c.max_steps = static_cast<int>(p.at("max_steps"));
  c.control = static_cast<int>(p.at("control"));
  c.reapply_motors = p.at("reapply_motors") != 0.0;
  c.reupdate_state = p.at("reupdate_state") != 0.0;
  c.apply_armature = p.at("apply_armature") != 0.0;
  c.approx_ground = static_cast<int>(p.at("approx_ground"));
  c.soft_cfm = p.at("soft_cfm");
  c.bounce_ground = p.at("bounce_ground");
  c.bounce_vel = p.at("bounce_vel");
  c.soft_erp = p.at("soft_erp");
  c.slip1 = p.at("slip1");
  c.slip2 = p.at("slip2");
  c.reward_alive_bonus = p.at("reward_alive_bonus");
  c.reward_scale_lvc = p.at("reward_scale_lvc");
  c.reward_penalty_dead = p.at("reward_penalty_dead");
  c.hip_angle_lag = p.at("hip_angle_lag") != 0.0;
  if (c.reupdate_state && !(c.control == 1 && c.reapply_motors))
    throw util::InputError("parameter of env humanoid needs control = 1 and reapply_motors",
                           {"", "reupdate_state", "true", "false unless control is 1 and reapply_motors is true"});
  return c;
}

const std::vector<ParamSpec>& Humanoid::param_specs() {
  using K = ParamSpec::Kind;
  static const std::vector<ParamSpec> specs = {
      {"max_steps", K::integer, 1000, 1, 1e6, "episode length in control steps (time limit, truncates)"},
      {"control", K::integer, 0, 0, 1, "0: torque = gear * action; 1: add the reference PD term before clipping"},
      {"reapply_motors", K::boolean, 1, 0, 1, "apply the torques in every sub-step (false: the first only)"},
      {"reupdate_state", K::boolean, 0, 0, 1, "recompute the PD term before every sub-step (control 1 only)"},
      {"apply_armature", K::boolean, 1, 0, 1, "reference armature into raw inertia slots 0, 3, 6"},
      {"approx_ground", K::integer, 1, 0, 4, "ground friction: 0 none, 1 Approx1, 2 Approx1_1, 3 Approx1_N, 4 1_1|1_2"},
      {"soft_cfm", K::real, 0.001, -1, 1, "contact soft CFM (< 0 disables)"},
      {"bounce_ground", K::real, 0.05, -1, 1, "ground contact bounce (< 0 disables)"},
      {"bounce_vel", K::real, 0.3, 0, 100, "ground contact bounce velocity threshold, m/s"},
      {"soft_erp", K::real, -1, -1, 1, "ground contact soft ERP (< 0 disables)"},
      {"slip1", K::real, -1, -1, 1, "ground contact slip in friction direction 1 (< 0 disables)"},
      {"slip2", K::real, -1, -1, 1, "ground contact slip in friction direction 2 (< 0 disables)"},
      {"reward_alive_bonus", K::real, 3, -1000, 1000, "alive term of each non-absorbing step and reset reward"},
      {"reward_scale_lvc", K::real, 5, -1000, 1000, "weight of the velocity term (COM displacement / 0.003 s)"},
      {"reward_penalty_dead", K::real, 0, -1e6, 1e6, "reward of the absorbing step (replaces the others)"},
      {"hip_angle_lag", K::boolean, 1, 0, 1, "reference quirk: hip Euler angles one sub-step old (ODE's getter)"},
  };
  return specs;
}

Humanoid::Humanoid(const EnvParams& params)
    : config_(HumanoidConfig::from_params(params)), sim_(std::make_unique<Sim>(config_)) {
  info_ = make_info(sim_->total_mass);
  observe();
  com_x_ = sim_->com_x();
}

Humanoid::~Humanoid() = default;

std::vector<BodyInfo> Humanoid::bodies() const {
  std::vector<BodyInfo> out;
  for (int i = 0; i < kBodies; ++i) {
    dMass m;
    dBodyGetMass(sim_->body[i], &m);
    out.push_back({kBodyNames[i], m.mass, {m.I[0], m.I[5], m.I[10]}});
  }
  return out;
}

std::span<const double> Humanoid::reset(std::uint64_t) {
  sim_->build(config_);
  t_ = 0;
  observe();
  com_x_ = sim_->com_x();
  return obs_;
}

std::span<const double> Humanoid::lift_for_test(double dz) {
  for (dBodyID b : sim_->body) {
    const dReal* p = dBodyGetPosition(b);
    dBodySetPosition(b, p[0], p[1], p[2] + dz);
  }
  observe();
  return obs_;
}

void Humanoid::kick_for_test(double vx, double wy) {
  dBodySetLinearVel(sim_->body[0], vx, 0.0, 0.0);
  dBodySetAngularVel(sim_->body[0], 0.0, wy, 0.0);
}

// Stage 1: clip the action (4.3).
void Humanoid::clip_action(std::span<const double> action) {
  for (int i = 0; i < kActionDim; ++i) action_[i] = std::clamp(action[i], -1.0, 1.0);
}

// The torques from the clipped action and, with control 1, the PD term of the current observation (4.3).
void Humanoid::compute_torques() {
  for (int i = 0; i < kActionDim; ++i) {
    if (config_.control == 1) {
      const double p = (2.0 / M_PI) * std::atan(-2.0 * obs_[kAngle0 + i] - 0.05 * obs_[kRate0 + i]);
      torque_[i] = kGears[i] * std::clamp(p + action_[i], -1.0, 1.0);
    } else {
      torque_[i] = kGears[i] * action_[i];
    }
  }
}

// Stage 2: the 5 sub-steps (4.3): torques (every sub-step with reapply_motors), collision pass, dWorldStep,
// contacts emptied.
void Humanoid::integrate() {
  Sim& sim = *sim_;
  if (inject_ode_error_) {
    inject_ode_error_ = false;
    (void)dJointGetHingeAngle(sim.joint[2]);  // an AMotor: ODE's assertion fires
  }
  for (int s = 0; s < kSubSteps; ++s) {
    if (s > 0 && config_.reupdate_state) {
      observe();
      compute_torques();
    }
    if (s == 0 || config_.reapply_motors) sim.add_torques(torque_);
    sim.collide();
    sim.scene.step(kDt);
  }
}

// Stage 3: the observation (4.5).
void Humanoid::observe() {
  const Sim& sim = *sim_;
  const dBodyID torso = sim.body[0];
  const dReal* q = dBodyGetQuaternion(torso);
  const dReal* v = dBodyGetLinearVel(torso);
  const dReal* w = dBodyGetAngularVel(torso);
  obs_[0] = dBodyGetPosition(torso)[2];
  for (int i = 0; i < 4; ++i) obs_[1 + i] = q[i];
  for (int i = 0; i < 3; ++i) obs_[22 + i] = v[i];
  for (int i = 0; i < 3; ++i) obs_[25 + i] = w[i];
  for (int k = 0; k < kJoints; ++k) {
    const JointSpec& s = kJointSpecs[k];
    double* angle = &obs_[kAngle0 + s.first_dof];
    double* rate = &obs_[kRate0 + s.first_dof];
    const dJointID j = sim.joint[k];
    switch (s.kind) {
      case JointKind::hinge:
        angle[0] = dJointGetHingeAngle(j);
        rate[0] = dJointGetHingeAngleRate(j);
        break;
      case JointKind::universal:
        angle[0] = dJointGetUniversalAngle1(j);
        angle[1] = dJointGetUniversalAngle2(j);
        rate[0] = dJointGetUniversalAngle1Rate(j);
        rate[1] = dJointGetUniversalAngle2Rate(j);
        break;
      case JointKind::hip: {
        // ODE's getter returns the angles cached when the last dWorldStep began (19.1).
        const std::array<double, 3> now =
            config_.hip_angle_lag ? std::array<double, 3>{} : sim.hip_angles_now(k);
        for (int d = 0; d < 3; ++d) {
          angle[d] = config_.hip_angle_lag ? dJointGetAMotorAngle(j, d) : now[d];
          rate[d] = dJointGetAMotorAngleRate(j, d);
        }
        break;
      }
    }
  }
}

// Stage 4: the named reward terms (4.6); the absorbing step's penalty replaces the others.
void Humanoid::set_reward_terms(double com_before, bool absorbing) {
  if (absorbing) {
    terms_ = {0.0, 0.0, 0.0, config_.reward_penalty_dead};
    return;
  }
  double squares = 0.0;
  for (double a : action_) squares += a * a;
  terms_ = {config_.reward_scale_lvc * ((com_x_ - com_before) / kDt), -kControlCost * squares,
            config_.reward_alive_bonus, 0.0};
}

void Humanoid::end_diverged(std::string reason) {
  terms_.fill(0.0);
  result_.reward = 0.0;
  result_.terminated = false;
  result_.truncated = false;
  result_.diverged = "humanoid step " + std::to_string(t_) + ": " + std::move(reason);
}

const StepResult& Humanoid::step(std::span<const double> action) {
  if (static_cast<int>(action.size()) != kActionDim)
    throw util::InputError("wrong action size for env humanoid",
                           {"", "action", std::to_string(action.size()), std::to_string(kActionDim) + " values"});
  check_action_finite(info_.name, t_, action);
  result_ = StepResult{};
  result_.observation = obs_;
  result_.reward_terms = terms_;
  const double com_before = com_x_;
  try {
    clip_action(action);
    compute_torques();
    integrate();
    observe();
  } catch (const OdeError& e) {
    sim_.reset();  // a fresh world: the old one may be left inconsistent by the error
    sim_ = std::make_unique<Sim>(config_);
    observe();
    com_x_ = sim_->com_x();
    ++t_;
    end_diverged(std::string("ODE error, env rebuilt: ") + e.what());
    return result_;
  }
  ++t_;
  if (auto bad = ode::non_finite_observation(obs_, info_.observation_names)) {
    end_diverged(*bad);
    return result_;
  }
  if (auto bad = ode::speed_violation(sim_->body, kBodyNames, kMaxLinearSpeed, kMaxAngularSpeed)) {
    end_diverged(*bad);
    return result_;
  }
  com_x_ = sim_->com_x();
  const bool absorbing = humanoid_torso_absorbing(obs_[0]);
  set_reward_terms(com_before, absorbing);
  result_.reward = ((terms_[0] + terms_[1]) + terms_[2]) + terms_[3];
  result_.terminated = absorbing;
  result_.truncated = !absorbing && t_ >= config_.max_steps;
  return result_;
}

}  // namespace sprout::envs

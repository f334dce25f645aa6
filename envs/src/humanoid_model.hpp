#pragma once
// The Humanoid's model (REFERENCE.md 4.1, 4.2, 4.4): the joint table the env reads coordinates and torques
// through, and the per-episode ODE state (Humanoid::Sim) built from the body and joint tables. Internal to
// sprout_envs.
#include <array>

#include "ode/ode_scene.hpp"
#include "sprout/envs/humanoid.hpp"

namespace sprout::envs {
namespace humanoid_model {

using ode::Vec3;

inline constexpr int kBodies = 11;
inline constexpr int kJoints = 10;

inline constexpr std::array<const char*, kBodies> kBodyNames = {
    "torso",     "lwaist",          "pelvis",          "right_thigh",    "right_shin",    "left_thigh",
    "left_shin", "right_upper_arm", "right_lower_arm", "left_upper_arm", "left_lower_arm"};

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
  int first_dof;                                    // index of its first coordinate among the 17
};

// clang-format off
inline constexpr std::array<JointSpec, kJoints> kJointSpecs = {{
    {"abdomen", JointKind::universal, 1, 0, {-0.01, 0, 1.205}, {0, 0, 1}, {0, 1, 0}, {{{-45, 45}, {-75, 30}}}, 0},
    {"abdomen_x", JointKind::hinge, 2, 1, {-0.01, 0, 1.075}, {1, 0, 0}, {}, {{{-35, 35}}}, 2},
    {"right_hip", JointKind::hip, 2, 3, {-0.01, -0.1, 0.935}, {0, -1, 0}, {0, 0, -1},
     {{{-110, 20}, {-60, 35}, {-25, 5}}}, 3},
    {"right_knee", JointKind::hinge, 3, 4, {-0.01, -0.09, 0.552}, {0, 1, 0}, {}, {{{-160, -2}}}, 6},
    {"left_hip", JointKind::hip, 2, 5, {-0.01, 0.1, 0.935}, {0, -1, 0}, {0, 0, 1},
     {{{-110, 20}, {-60, 35}, {-25, 5}}}, 7},
    {"left_knee", JointKind::hinge, 5, 6, {-0.01, 0.09, 0.552}, {0, 1, 0}, {}, {{{-150, -2}}}, 10},
    {"right_shoulder", JointKind::universal, 7, 0, {0, -0.17, 1.46}, {2, 1, 1}, {0, -1, 1},
     {{{-85, 60}, {-85, 60}}}, 11},
    {"right_elbow", JointKind::hinge, 8, 7, {0.18, -0.35, 1.28}, {0, -1, 1}, {}, {{{-90, 50}}}, 13},
    {"left_shoulder", JointKind::universal, 9, 0, {0, 0.17, 1.46}, {2, -1, 1}, {0, 1, 1},
     {{{-60, 85}, {-60, 85}}}, 14},
    {"left_elbow", JointKind::hinge, 10, 9, {0.18, 0.35, 1.28}, {0, -1, -1}, {}, {{{-90, 50}}}, 16},
}};
// clang-format on

}  // namespace humanoid_model

// ---------------------------------------------------------------------------------------------------------
// The per-episode physics: built from the config at reset, thrown away at the next reset or after an error.

struct Humanoid::Sim {
  // What the Euler angles of one hip are measured against (ODE's AMotor convention, 19.1, 19.2): the two
  // fixed axes in their bodies' frames and, for the first and last angle, a reference vector per body
  // (axis 2 in the pelvis frame and axis 0 in the thigh frame, as they were when the joint was made).
  struct HipFrame {
    ode::Vec3 axis0_in_body1, axis2_in_body2, ref_in_body1, ref_in_body2;
  };

  ode::Scene scene{ode::SpaceKind::simple};
  std::array<dBodyID, humanoid_model::kBodies> body{};
  std::array<double, humanoid_model::kBodies> mass{};
  double total_mass = 0.0;
  std::array<dJointID, humanoid_model::kJoints> joint{};  // the hinge or universal, or the hip's AMotor
  std::array<HipFrame, humanoid_model::kJoints> hip{};    // hips only
  dSurfaceParameters ground_surface{}, body_surface{};
  bool inject_ode_error = false;  // tests: provoke an ODE assertion in the next collision pass

  explicit Sim(const HumanoidConfig& c) { build(c); }
  // (Re)builds the model in `scene` in its initial state, removing the previous one.
  void build(const HumanoidConfig& c);
  void collide();
  void add_torques(const std::array<double, kActionDim>& torque) const;
  double com_x() const;
  // The current Euler angles of hip joint k (no lag).
  std::array<double, 3> hip_angles_now(int k) const;
};

}  // namespace sprout::envs

#pragma once
// Humanoid: the ODE port of MuJoCo's humanoid.xml that the paper used, built as REFERENCE.md sections 1, 2, 4,
// 5 and 19 describe (19 overrides the earlier sections where they differ).
//
// Model: 11 bodies (torso, lwaist, pelvis, right/left thigh, right/left shin with foot, right/left upper arm,
// right/left lower arm with hand); info().total_mass sums them. Masses at the body origins, computed with density 943
// and rescaled to MuJoCo's masses. Joints: abdomen universal (z, y), abdomen_x hinge, hips as ball + Euler
// AMotor, knee hinges, shoulder universals, elbow hinges. Contacts: geoms against the ground (mu 1, Approx1,
// rolling 0.1, soft CFM, bounce) and geoms of bodies not connected by a joint (frictionless, soft CFM; ODE's
// connection test counts contact joints too, 19.6). Physics step 0.003 s, 5 sub-steps per action (0.015 s).
//
// Observation (45): torso z, torso quaternion (w, x, y, z), the 17 joint coordinates (abdomen z, y, x; right hip
// Euler angles 0, 1, 2; right knee; left hip 0, 1, 2; left knee; right shoulder 1, 2; right elbow; left shoulder
// 1, 2; left elbow), torso linear and angular velocity (world), the 17 coordinate rates (index = angle + 23).
// Hip Euler axes: axis 0 = (0, -1, 0) fixed in the pelvis, axis 2 = (0, 0, -1) right / (0, 0, 1) left fixed in the
// thigh, axis 1 = normalise(axis 2 x axis 0); a positive angle turns the pelvis relative to the thigh (19.2).
// Action (17): the torques of the 17 coordinates in the same order, clipped to [-1, 1], gears (40, 40, 40, 120,
// 40, 40, 80, 120, 40, 40, 80, 10, 10, 10, 10, 10, 10).
// Reward terms: alive = reward_alive_bonus, control = -0.05 sum a^2, forward = reward_scale_lvc * (X_after -
// X_before) / 0.003 with X the mass-weighted mean x of the body origins (the displacement of a 0.015 s step over
// 0.003 s, as in the reference: about 5x the centre-of-mass speed), terminal. Torso z < 0.8 or >= 1.7 after the
// step is absorbing; its reward is reward_penalty_dead, carried by the terminal term alone (the others are 0).
// Reset reward: reward_alive_bonus. Truncated after max_steps steps.
//
// Parameters (reference keys of REFERENCE.md 4.7 that are meaningful here; defaults and bounds: the env
// catalogue, core/protocol/src/catalogue_ode.cpp, the one source of both):
//   max_steps, control (0: tau = gear a; 1: the reference PD term (2/pi) atan(-2 q - 0.05 qdot) added to a before
//   clipping), reapply_motors (the torques act in every sub-step, or only in the first), reupdate_state (with
//   control 1 and reapply_motors, the PD term is recomputed from the state before every sub-step),
//   apply_armature (0.02 lwaist, 0.02 pelvis, 0.01 thighs, 0.0068 upper arms into raw inertia slots 0, 3, 6
//   before the rescale; the shins' and lower arms' are lost as in the reference, 19.3), approx_ground (1: Approx1;
//   2: Approx1_1; 3: Approx1_N; 4: Approx1_1 | Approx1_2; 0: none), soft_cfm (< 0 off, all contacts),
//   bounce_ground (< 0 off) with bounce_vel (the velocity threshold), soft_erp / slip1 / slip2 (< 0 off;
//   REFERENCE.md does not say which contacts they reach when enabled: here the ground contacts),
//   reward_alive_bonus, reward_scale_lvc, reward_penalty_dead, hip_angle_lag.
// Reference quirk: hip_angle_lag (on by default) reports the hip Euler angles as ODE's AMotor getter does, i.e. as
// they were at the start of the 5th sub-step (one sub-step old, exactly 0 after a reset; 19.1); the PD term sees
// the same values. Off computes them from the current body orientations.
// Not provided: additional_sensors (the 122-dim observation), damping modes other than none, control values
// other than 0 and 1 (they leave the humanoid unactuated, 19.8).
//
// Diverged: a non-finite observation, a body faster than 100 m/s or 1000 rad/s, or an ODE error during the
// step (the env then rebuilds itself). Call reset() after a diverged step.
//
// Not thread-safe: use the ODE envs of one process from one thread at a time (Debian's ODE keeps collision data
// global, DESIGN.md "Processes"). Several envs may be alive and stepped in turn; they share no state.
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "sprout/envs/env.hpp"
#include "sprout/envs/ode_types.hpp"

namespace sprout::envs {

// The parsed parameters of one Humanoid (see the header comment for each). No defaults here: from_params of
// resolved params is the only way to make one, so the catalogue's defaults are the only ones.
struct HumanoidConfig {
  int max_steps{};               // time limit in control steps (truncates)
  int control{};                 // 0 plain torques, 1 with the PD term
  bool reapply_motors{};         // torques in every sub-step (false: first only)
  bool reupdate_state{};         // PD term recomputed before every sub-step
  bool apply_armature{};         // the reference armature
  int approx_ground{};           // friction approximation of ground contacts
  double soft_cfm{};             // contact soft CFM, < 0 off
  double bounce_ground{};        // ground bounce coefficient, < 0 off
  double bounce_vel{};           // ground bounce velocity threshold, m/s
  double soft_erp{};             // ground contact soft ERP, < 0 off
  double slip1{};                // ground contact force-dependent slip, direction 1, < 0 off
  double slip2{};                // same, direction 2
  double reward_alive_bonus{};   // alive term of every non-absorbing step, and the reset reward
  double reward_scale_lvc{};     // weight of the velocity term
  double reward_penalty_dead{};  // reward of the absorbing step
  bool hip_angle_lag{};          // hip Euler angles one sub-step old, as ODE's getter returns them
  // Reads resolved params (resolve_env_params). Throws InputError for reupdate_state without control 1 and
  // reapply_motors (the reference requires both).
  static HumanoidConfig from_params(const EnvParams& params);
};

// True when a torso height ends the episode (absorbing): z < 0.8 or z >= 1.7 (REFERENCE.md 4.6, 5 #4).
bool humanoid_torso_absorbing(double torso_z);

class Humanoid final : public Env {
 public:
  static constexpr int kObsDim = 45;
  static constexpr int kActionDim = 17;
  // params must be resolved (resolve_env_params). Throws InputError (see HumanoidConfig) or util::Error if
  // ODE is not usable.
  explicit Humanoid(const EnvParams& params);
  ~Humanoid() override;

  const EnvInfo& info() const override { return info_; }
  std::span<const double> reset(std::uint64_t seed) override;  // seed unused: resets are deterministic
  double reset_reward() const override { return config_.reward_alive_bonus; }
  const StepResult& step(std::span<const double> action) override;
  // The capsules (and spheres) of every body now, in world coordinates (bodies in the order of bodies()).
  std::vector<Shape> shapes() const override;
  double forward_position() const override;

  // Mass properties of the 11 bodies as ODE holds them (torso first).
  std::vector<BodyInfo> bodies() const;
  // For tests only: moves every body up by dz metres (joints stay consistent) and re-observes; returns the
  // observation. Used to reach the upper absorbing height, which no action sequence reaches reliably.
  std::span<const double> lift_for_test(double dz);
  // For tests only: sets the torso's linear velocity along x (m/s) and angular velocity about y (rad/s).
  void kick_for_test(double vx, double wy);
  // For tests of the recovery path only: the next step() provokes a genuine ODE assertion (a joint getter of
  // the wrong joint type) inside ODE's collision pass, which the env must turn into `diverged` and a rebuild.
  void inject_ode_error_for_test();

 private:
  struct Sim;  // the per-episode ODE state
  void clip_action(std::span<const double> action);
  void compute_torques();
  void integrate();
  void observe();
  void set_reward_terms(double com_before, bool absorbing);
  void end_diverged(std::string reason);

  HumanoidConfig config_;
  EnvInfo info_;
  std::unique_ptr<Sim> sim_;
  std::array<double, kObsDim> obs_{};
  std::array<double, 4> terms_{};            // forward, control, alive, terminal
  std::array<double, kActionDim> action_{};  // clipped action of the current step
  std::array<double, kActionDim> torque_{};  // N m
  double com_x_ = 0.0;                       // mass-weighted mean x of the body origins, after the last step
  long t_ = 0;
  StepResult result_;
};

}  // namespace sprout::envs

#pragma once
// Half-Cheetah: the ODE port of MuJoCo's half_cheetah.xml that the paper used, built as REFERENCE.md sections
// 1-3 and 19 describe (19 overrides the earlier sections where they differ).
//
// Model: 7 bodies (torso with its head geom, then bthigh, bshin, bfoot, fthigh, fshin, ffoot), capsules of
// radius 0.046 and density 660.9 (info().total_mass sums them), 6 hinges about world y with stops, gears
// (120, 90, 60, 90, 60, 30). Not constrained to the x-z plane; it stays planar by symmetry. Ground contacts only
// (mu 0.4, Approx1, rolling friction 0.1 about three axes, soft CFM). Physics step 0.01 s, 5 sub-steps per
// action (control period 0.05 s), dWorldStep.
//
// Observation (18): torso x, torso z, torso "pitch" q_y / sqrt(1 - q_z^2) (about sin(theta/2), not theta), the 6
// hinge angles, torso velocity x and z, torso angular velocity about y, the 6 hinge rates.
// Action (6): torques of bthigh, bshin, bfoot, fthigh, fshin, ffoot, clipped to [-1, 1] and scaled by the gears.
// Reward terms: forward = (x_after - x_before) / 0.05, control = -0.1 * sum a^2, alive = 0, terminal. When the
// head has touched the ground (lowest point of the head capsule at or below z = 0 at the start of any of the
// step's 5 sub-steps, REFERENCE.md 19.4) the step is absorbing and its reward is exactly -1000, carried by the
// terminal term alone (the other terms are 0). Reset reward 0. Truncated after max_steps steps.
//
// Reference quirks, reproduced by default and each a parameter (names, defaults and bounds: the env catalogue,
// core/protocol/src/catalogue_ode.cpp, the one source of both):
//   first_substep_double_torque         the torque is added once before the sub-step loop and again in every
//                                       sub-step, so the first sub-step receives 2 tau (REFERENCE.md 3.3 step 5).
//   apply_armature                      0.1 added to raw inertia slots 0, 3, 6 of every body (19.3): changes Ixx
//                                       and the gyroscopic term, not Iyy, so pitch motion is barely affected.
//   pd_controller                       the reference's PD term p = (2/pi) atan(-2 theta - 0.05 theta_dot) added
//                                       to the action before clipping; the code's default is true, this
//                                       project's is false (DEFAULTS.md departure: joints overshoot on ODE 0.16).
//   soft_cfm                            contact soft CFM, < 0 disables; the paper's era used 0.02 (19.10).
//   bounce, bounce_vel                  bounce >= 0 enables bounce; as in the reference the bounce coefficient is
//                                       then bounce_vel (not bounce) and the bounce velocity threshold is 0.
//   damping                             the reference's damping modes; 1-4 do nothing or are unstable (19.9),
//                                       so only 0 is accepted.
// Not provided: the reference's `predev`/`from_predev`/`control` env-side reductions (the developmental layers
// of the agent replace them) and `instance_per_episode` (always 1).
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

// The parsed parameters of one Half-Cheetah (see the header comment for each). No defaults here: from_params of
// resolved params is the only way to make one, so the catalogue's defaults are the only ones.
struct HalfCheetahConfig {
  int max_steps{};                     // time limit in control steps (truncates)
  bool first_substep_double_torque{};  // 2 tau in the first sub-step
  bool apply_armature{};               // 0.1 into raw inertia slots 0, 3, 6
  bool pd_controller{};                // the reference's PD term
  double soft_cfm{};                   // contact soft CFM, < 0 off
  double bounce{};                     // >= 0 enables bounce
  double bounce_vel{};                 // the bounce coefficient used when bounce is enabled
  // Reads resolved params (resolve_env_params); no validation beyond that.
  static HalfCheetahConfig from_params(const EnvParams& params);
};

class HalfCheetah final : public Env {
 public:
  // params must be resolved (resolve_env_params). Throws util::Error if ODE is not usable.
  explicit HalfCheetah(const EnvParams& params);
  ~HalfCheetah() override;

  const EnvInfo& info() const override { return info_; }
  std::span<const double> reset(std::uint64_t seed) override;  // seed unused: resets are deterministic
  double reset_reward() const override { return 0.0; }
  const StepResult& step(std::span<const double> action) override;
  // The capsules (and spheres) of every body now, in world coordinates (bodies in the order of bodies()).
  std::vector<Shape> shapes() const override;
  double forward_position() const override { return obs_[0]; }  // the observation's torso x

  // Mass properties of the 7 bodies as ODE holds them (torso first).
  std::vector<BodyInfo> bodies() const;
  // Height of the head capsule's lowest point now (the head test fires at the next collision pass when it is
  // <= 0, REFERENCE.md 19.4).
  double head_lowest_z() const;
  // For tests only: sets the torso's linear velocity along x (m/s) and angular velocity about y (rad/s).
  void kick_for_test(double vx, double wy);
  // For tests of the recovery path only: the next step() provokes a genuine ODE assertion (a joint getter of
  // the wrong joint type) inside ODE's collision pass, which the env must turn into `diverged` and a rebuild.
  void inject_ode_error_for_test();

 private:
  struct Sim;  // the per-episode ODE state (world, bodies, joints, contact flag)
  void clip_action(std::span<const double> action);
  void integrate();
  void observe();
  void set_reward_terms(double x_before);
  void end_diverged(std::string reason);

  HalfCheetahConfig config_;
  EnvInfo info_;
  std::unique_ptr<Sim> sim_;
  std::array<double, 18> obs_{};
  std::array<double, 4> terms_{};   // forward, control, alive, terminal
  std::array<double, 6> action_{};  // clipped action of the current step
  std::array<double, 6> torque_{};  // N m, constant over the sub-steps
  long t_ = 0;
  StepResult result_;
};

}  // namespace sprout::envs

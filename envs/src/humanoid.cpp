// Humanoid (see humanoid.hpp): parameters, observation, rewards, termination. The model is in
// humanoid_model.cpp. Section numbers refer to /work/shared/spec/REFERENCE.md.
#include "sprout/envs/humanoid.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "humanoid_model.hpp"

namespace sprout::envs {
namespace {

using namespace humanoid_model;

constexpr double kDt = 0.003;  // physics step (2)
constexpr int kSubSteps = 5;   // control period 0.015 s (2)
constexpr double kControlCost = 0.05;
constexpr double kMaxLinearSpeed = 100.0;  // DEFAULTS.md "diverged when"
constexpr double kMaxAngularSpeed = 1000.0;

// Gears (4.3), in coordinate order.
constexpr std::array<double, Humanoid::kActionDim> kGears = {40, 40, 40, 120, 40, 40, 80, 120, 40,
                                                             40, 80, 10, 10,  10, 10, 10, 10};
constexpr int kAngle0 = 5;  // observation index of coordinate 0's angle
constexpr int kRate0 = 28;  // observation index of coordinate 0's rate

// Names, dims and limb groups come from the env catalogue (REFERENCE.md 7.4 / 4.5 / 4.3: coordinate k has angle
// 5 + k, rate 28 + k and action k).
}  // namespace

bool humanoid_torso_absorbing(double torso_z) { return torso_z < 0.8 || torso_z >= 1.7; }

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

Humanoid::Humanoid(const EnvParams& params)
    : config_(HumanoidConfig::from_params(params)), sim_(std::make_unique<Sim>(config_)) {
  info_ = info_from_catalogue("humanoid", {}, {"forward", "control", "alive", "terminal"}, sim_->total_mass);
  observe();
  com_x_ = sim_->com_x();
}

Humanoid::~Humanoid() = default;

std::vector<BodyInfo> Humanoid::bodies() const { return ode::body_infos(sim_->body, kBodyNames); }

std::vector<Shape> Humanoid::shapes() const { return sim_->scene.shapes(); }

double Humanoid::forward_position() const { return dBodyGetPosition(sim_->body[0])[0]; }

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

void Humanoid::inject_ode_error_for_test() { sim_->inject_ode_error = true; }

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
      const double p = (2.0 / std::numbers::pi) * std::atan(-2.0 * obs_[kAngle0 + i] - 0.05 * obs_[kRate0 + i]);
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
        const std::array<double, 3> now = config_.hip_angle_lag ? std::array<double, 3>{} : sim.hip_angles_now(k);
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
  check_action(info_.name, t_, action, kActionDim);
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
    sim_->scene.abandon();  // the old world may be left inconsistent by the error (see Scene::abandon)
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

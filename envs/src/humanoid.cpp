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
// Coordinate names (4.5), in coordinate order.
constexpr std::array<const char*, Humanoid::kActionDim> kCoordinateNames = {
    "abdomen_z",       "abdomen_y",   "abdomen_x",      "right_hip_y",    "right_hip_x", "right_hip_z",
    "right_knee",      "left_hip_y",  "left_hip_x",     "left_hip_z",     "left_knee",   "right_shoulder1",
    "right_shoulder2", "right_elbow", "left_shoulder1", "left_shoulder2", "left_elbow"};

constexpr int kAngle0 = 5;  // observation index of coordinate 0's angle
constexpr int kRate0 = 28;  // observation index of coordinate 0's rate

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

std::vector<BodyInfo> Humanoid::bodies() const { return ode::body_infos(sim_->body, kBodyNames); }

std::vector<Shape> Humanoid::shapes() const { return sim_->scene.shapes(); }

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

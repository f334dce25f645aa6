// Half-Cheetah (see half_cheetah.hpp). Section numbers refer to /work/shared/spec/REFERENCE.md.
#include "sprout/envs/half_cheetah.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "ode/ode_scene.hpp"

namespace sprout::envs {
namespace {

using ode::Vec3;

constexpr double kRadius = 0.046;   // every capsule (3.1)
constexpr double kDensity = 660.9;  // total mass 14 (3.1)
constexpr double kArmature = 0.1;   // 3.5, 19.3
constexpr double kDt = 0.01;        // physics step (2)
constexpr int kSubSteps = 5;        // control period 0.05 s (2)
constexpr double kControlPeriod = 0.05;
constexpr double kControlCost = 0.1;  // 3.7
constexpr double kHeadPenalty = -1000.0;
constexpr double kMu = 0.4;  // 3.4
constexpr double kRho = 0.1;
constexpr double kMaxLinearSpeed = 100.0;  // DEFAULTS.md "diverged when"
constexpr double kMaxAngularSpeed = 1000.0;

constexpr int kBodies = 7;
constexpr int kJoints = 6;

// One body: its initial origin, its capsule (cylinder length, offset from the origin, rotation about +y).
struct BodySpec {
  const char* name;
  Vec3 origin;
  double length;
  Vec3 offset;
  double angle_y;
};

// 3.1, in bone order after the head (the torso's second geom, below).
constexpr std::array<BodySpec, kBodies> kBodySpecs = {{
    {"torso", {0.0, 0.0, 0.7}, 1.0, {0.0, 0.0, 0.0}, 1.5708},
    {"bthigh", {-0.5, 0.0, 0.7}, 0.29, {0.1, 0.0, -0.13}, -3.8},
    {"bshin", {-0.34, 0.0, 0.45}, 0.30, {-0.14, 0.0, -0.07}, -2.03},
    {"bfoot", {-0.62, 0.0, 0.31}, 0.188, {0.03, 0.0, -0.097}, -0.27},
    {"fthigh", {0.5, 0.0, 0.7}, 0.266, {-0.07, 0.0, -0.12}, 0.52},
    {"fshin", {0.36, 0.0, 0.46}, 0.212, {0.065, 0.0, -0.09}, -0.6},
    {"ffoot", {0.49, 0.0, 0.28}, 0.14, {0.045, 0.0, -0.07}, -0.6},
}};
constexpr double kHeadLength = 0.30;
constexpr Vec3 kHeadOffset = {0.6, 0.0, 0.1};
constexpr double kHeadAngleY = 0.87;

constexpr std::array<const char*, kBodies> kBodyNames = {"torso",  "bthigh", "bshin", "bfoot",
                                                         "fthigh", "fshin",  "ffoot"};

// One hinge (3.2): child and parent body indices, stops, gear. Axis (0, 1, 0), anchor at the child's origin.
struct JointSpec {
  const char* name;
  int child;
  int parent;
  double lo, hi;
  double gear;
};
constexpr std::array<JointSpec, kJoints> kJointSpecs = {{
    {"bthigh", 1, 0, -0.52, 1.05, 120.0},
    {"bshin", 2, 1, -0.785, 0.785, 90.0},
    {"bfoot", 3, 2, -0.4, 0.785, 60.0},
    {"fthigh", 4, 0, -1.0, 0.7, 90.0},
    {"fshin", 5, 4, -1.2, 0.87, 60.0},
    {"ffoot", 6, 5, -0.5, 0.5, 30.0},
}};

// Names, dims and limb groups come from the env catalogue (REFERENCE.md 7.4 / 3.6: joint k has angle 3 + k and
// rate 12 + k).
}  // namespace

// ---------------------------------------------------------------------------------------------------------
// The per-episode physics: built from the config at reset, thrown away at the next reset or after an error.

struct HalfCheetah::Sim {
  ode::Scene scene{ode::SpaceKind::hash};
  std::array<dBodyID, kBodies> body{};
  std::array<dJointID, kJoints> joint{};
  dGeomID head = nullptr;
  bool head_touched = false;      // set by the collision pass, kept until reset (3.4)
  bool inject_ode_error = false;  // tests: provoke an ODE assertion in the next collision pass
  dSurfaceParameters surface{};

  explicit Sim(const HalfCheetahConfig& c) { build(c); }
  // (Re)builds the model in `scene` in its initial state, removing the previous one.
  void build(const HalfCheetahConfig& c);
  void collide();
  void add_torques(const std::array<double, 6>& torque) const;
};

void HalfCheetah::Sim::build(const HalfCheetahConfig& c) {
  scene.clear_model();
  head_touched = false;
  surface = dSurfaceParameters{};
  dMatrix3 R;
  for (int i = 0; i < kBodies; ++i) {
    const BodySpec& s = kBodySpecs[i];
    body[i] = scene.add_body(s.origin);
    // Mass: a z-axis capsule centred on the body origin, geom offsets not applied (2, 3.1).
    dMass m;
    dMassSetCapsule(&m, kDensity, 3, kRadius, s.length);
    if (i == 0) {
      ode::rotation_about(R, {0.0, 1.0, 0.0}, kHeadAngleY);
      head = scene.add_capsule(body[0], kRadius, kHeadLength, kHeadOffset, R);
      dMass head_mass;
      dMassSetCapsule(&head_mass, kDensity, 3, kRadius, kHeadLength);
      dMassAdd(&m, &head_mass);
    }
    if (c.apply_armature) ode::add_reference_armature(m, kArmature);
    dBodySetMass(body[i], &m);
    ode::rotation_about(R, {0.0, 1.0, 0.0}, s.angle_y);
    scene.add_capsule(body[i], kRadius, s.length, s.offset, R);
  }
  for (int k = 0; k < kJoints; ++k) {
    const JointSpec& s = kJointSpecs[k];
    const Vec3& anchor = kBodySpecs[s.child].origin;
    joint[k] = scene.add_joint(dJointCreateHinge(scene.world(), nullptr));
    dJointAttach(joint[k], body[s.child], body[s.parent]);
    dJointSetHingeAnchor(joint[k], anchor[0], anchor[1], anchor[2]);
    dJointSetHingeAxis(joint[k], 0.0, 1.0, 0.0);
    dJointSetHingeParam(joint[k], dParamLoStop, s.lo);
    dJointSetHingeParam(joint[k], dParamHiStop, s.hi);
  }
  // Contact surface (3.4, 19.5): Approx1 pyramid, rolling friction rho about 3 axes, mu2 = mu.
  surface.mode = dContactApprox1 | dContactRolling;
  surface.mu = kMu;
  surface.rho = kRho;
  if (c.soft_cfm >= 0.0) {
    surface.mode |= dContactSoftCFM;
    surface.soft_cfm = c.soft_cfm;
  }
  if (c.bounce >= 0.0) {
    surface.mode |= dContactBounce;
    surface.bounce = c.bounce_vel;  // the reference's quirk: bounce_vel overwrites the coefficient
    surface.bounce_vel = 0.0;       // and the threshold is never set
  }
}

// The collision pass of one sub-step: only (cheetah geom, ground) pairs, up to 2 contacts each; a pair with the
// head sets the head flag as soon as the broad phase reports it (its AABB reaches z <= 0, 19.4).
// The space is a hash space as in the reference (2), but only the ground's pairs are asked for
// (dSpaceCollide2): the same pairs in the same order and argument order as dSpaceCollide over the hash space
// (checked bit for bit over 20,000 random-action steps), without the hash table that space builds at every
// call (a sixth of the env's time).
void HalfCheetah::Sim::collide() {
  dSpaceCollide2(scene.ground(), reinterpret_cast<dGeomID>(scene.space()), this, [](void* data, dGeomID a, dGeomID b) {
    auto& sim = *static_cast<Sim*>(data);
    if (sim.inject_ode_error) {
      sim.inject_ode_error = false;
      (void)dJointGetUniversalAngle1(sim.joint[0]);  // a hinge: ODE's assertion fires inside dSpaceCollide2
    }
    if (a == sim.head || b == sim.head) sim.head_touched = true;
    dContact contact[2];
    const int n = dCollide(a, b, 2, &contact[0].geom, sizeof(dContact));
    for (int i = 0; i < n; ++i) {
      contact[i].surface = sim.surface;
      dJointID j = dJointCreateContact(sim.scene.world(), sim.scene.contacts(), &contact[i]);
      dJointAttach(j, dGeomGetBody(a), dGeomGetBody(b));
    }
  });
}

void HalfCheetah::Sim::add_torques(const std::array<double, 6>& torque) const {
  for (int k = 0; k < kJoints; ++k) dJointAddHingeTorque(joint[k], torque[k]);
}

// ---------------------------------------------------------------------------------------------------------

HalfCheetahConfig HalfCheetahConfig::from_params(const EnvParams& p) {
  HalfCheetahConfig c;
  c.max_steps = static_cast<int>(p.at("max_steps"));
  c.first_substep_double_torque = p.at("first_substep_double_torque") != 0.0;
  c.apply_armature = p.at("apply_armature") != 0.0;
  c.pd_controller = p.at("pd_controller") != 0.0;
  c.soft_cfm = p.at("soft_cfm");
  c.bounce = p.at("bounce");
  c.bounce_vel = p.at("bounce_vel");
  return c;
}

HalfCheetah::HalfCheetah(const EnvParams& params)
    : config_(HalfCheetahConfig::from_params(params)), sim_(std::make_unique<Sim>(config_)) {
  double total = 0.0;
  for (const BodyInfo& b : bodies()) total += b.mass;
  info_ = info_from_catalogue("half_cheetah", {}, {"forward", "control", "alive", "terminal"}, total);
  observe();
}

HalfCheetah::~HalfCheetah() = default;

std::vector<BodyInfo> HalfCheetah::bodies() const { return ode::body_infos(sim_->body, kBodyNames); }

std::vector<Shape> HalfCheetah::shapes() const { return sim_->scene.shapes(); }

double HalfCheetah::head_lowest_z() const {
  dReal aabb[6];
  dGeomGetAABB(sim_->head, aabb);  // exact for a capsule along z: centre z - (|R_zz| L / 2 + r)
  return aabb[4];
}

void HalfCheetah::inject_ode_error_for_test() { sim_->inject_ode_error = true; }

void HalfCheetah::kick_for_test(double vx, double wy) {
  dBodySetLinearVel(sim_->body[0], vx, 0.0, 0.0);
  dBodySetAngularVel(sim_->body[0], 0.0, wy, 0.0);
}

std::span<const double> HalfCheetah::reset(std::uint64_t) {
  sim_->build(config_);
  t_ = 0;
  observe();
  return obs_;
}

// Stage 1: clip the action (3.3 step 1) and derive the torques, constant over the sub-steps (steps 3, 4).
void HalfCheetah::clip_action(std::span<const double> action) {
  for (int k = 0; k < kJoints; ++k) action_[k] = std::clamp(action[k], -1.0, 1.0);
  for (int k = 0; k < kJoints; ++k) {
    double p = 0.0;
    if (config_.pd_controller) {
      const double angle = dJointGetHingeAngle(sim_->joint[k]);
      const double rate = dJointGetHingeAngleRate(sim_->joint[k]);
      p = (2.0 / std::numbers::pi) * std::atan(-2.0 * angle - 0.05 * rate);
    }
    torque_[k] = kJointSpecs[k].gear * std::clamp(p + action_[k], -1.0, 1.0);
  }
}

// Stage 2: the 5 sub-steps (3.3 steps 5, 6): collision pass, torques, dWorldStep, contacts emptied.
void HalfCheetah::integrate() {
  Sim& sim = *sim_;
  if (config_.first_substep_double_torque) sim.add_torques(torque_);
  for (int s = 0; s < kSubSteps; ++s) {
    sim.collide();
    sim.add_torques(torque_);
    sim.scene.step(kDt);
  }
}

// Stage 3: the observation (3.6).
void HalfCheetah::observe() {
  const Sim& sim = *sim_;
  const dBodyID torso = sim.body[0];
  const dReal* pos = dBodyGetPosition(torso);
  const dReal* q = dBodyGetQuaternion(torso);  // (w, x, y, z)
  const dReal* v = dBodyGetLinearVel(torso);
  const dReal* w = dBodyGetAngularVel(torso);
  const double norm = std::sqrt(1.0 - q[3] * q[3]);
  obs_[0] = pos[0];
  obs_[1] = pos[2];
  obs_[2] = norm > 1e-7 ? q[2] / norm : q[2];
  for (int k = 0; k < kJoints; ++k) obs_[3 + k] = dJointGetHingeAngle(sim.joint[k]);
  obs_[9] = v[0];
  obs_[10] = v[2];
  obs_[11] = w[1];
  for (int k = 0; k < kJoints; ++k) obs_[12 + k] = dJointGetHingeAngleRate(sim.joint[k]);
}

// Stage 4: the named reward terms (3.7); the absorbing step's -1000 replaces the others.
void HalfCheetah::set_reward_terms(double x_before) {
  if (sim_->head_touched) {
    terms_ = {0.0, 0.0, 0.0, kHeadPenalty};
    return;
  }
  double squares = 0.0;
  for (double a : action_) squares += a * a;
  terms_ = {(obs_[0] - x_before) / kControlPeriod, -kControlCost * squares, 0.0, 0.0};
}

void HalfCheetah::end_diverged(std::string reason) {
  terms_.fill(0.0);
  result_.reward = 0.0;
  result_.terminated = false;
  result_.truncated = false;
  result_.diverged = "half_cheetah step " + std::to_string(t_) + ": " + std::move(reason);
}

const StepResult& HalfCheetah::step(std::span<const double> action) {
  check_action(info_.name, t_, action, kJoints);
  result_ = StepResult{};
  result_.observation = obs_;
  result_.reward_terms = terms_;
  const double x_before = obs_[0];
  try {
    clip_action(action);
    integrate();
    observe();
  } catch (const OdeError& e) {
    sim_->scene.abandon();  // the old world may be left inconsistent by the error (see Scene::abandon)
    sim_ = std::make_unique<Sim>(config_);
    observe();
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
  set_reward_terms(x_before);
  result_.reward = ((terms_[0] + terms_[1]) + terms_[2]) + terms_[3];
  result_.terminated = sim_->head_touched;
  result_.truncated = !result_.terminated && t_ >= config_.max_steps;
  return result_;
}

}  // namespace sprout::envs

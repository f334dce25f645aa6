// Catalogue entries of the ODE envs (half_cheetah, humanoid): data only, and the one source of their parameters,
// names and limb groups: the coordinator reads them here without ODE, and envs/ builds its EnvInfo from them.
#include "catalogue_entries.hpp"

namespace sprout::protocol::detail {
namespace {
using K = CatalogueParam::Kind;

std::vector<std::string> suffixed(const std::vector<std::string>& names, const std::string& suffix) {
  std::vector<std::string> out;
  for (const auto& n : names) out.push_back(n + suffix);
  return out;
}

void append(std::vector<std::string>& to, const std::vector<std::string>& more) {
  to.insert(to.end(), more.begin(), more.end());
}

}  // namespace

CatalogueEntry half_cheetah_entry() {
  const std::vector<std::string> joints = {"bthigh", "bshin", "bfoot", "fthigh", "fshin", "ffoot"};
  CatalogueEntry e;
  e.name = "half_cheetah";
  e.obs_dim = 18;
  e.action_dim = 6;
  e.observation_names = {"torso_x", "torso_z", "torso_pitch_sinhalf"};
  append(e.observation_names, suffixed(joints, "_angle"));
  append(e.observation_names, {"torso_vx", "torso_vz", "torso_wy"});
  append(e.observation_names, suffixed(joints, "_rate"));
  e.action_names = suffixed(joints, "_torque");
  e.limb_groups = {
      {"thighs", {3, 6, 12, 15}, {0, 3}}, {"knees", {4, 7, 13, 16}, {1, 4}}, {"ankles", {5, 8, 14, 17}, {2, 5}},
      {"back_thigh", {3, 12}, {0}},       {"front_thigh", {6, 15}, {3}},     {"back_knee", {4, 13}, {1}},
      {"front_knee", {7, 16}, {4}},       {"back_ankle", {5, 14}, {2}},      {"front_ankle", {8, 17}, {5}},
  };
  e.params = {
      {"max_steps", K::integer, 500, 1, 1e6, "episode length in control steps (time limit, truncates)"},
      {"first_substep_double_torque", K::boolean, 1, 0, 1,
       "reference quirk: the first of the 5 sub-steps receives twice the torque"},
      {"apply_armature", K::boolean, 1, 0, 1, "reference armature: 0.1 added to raw inertia slots 0, 3, 6"},
      {"pd_controller", K::boolean, 0, 0, 1, "add the reference PD term (2/pi) atan(-2 q - 0.05 qdot) to the action"},
      {"soft_cfm", K::real, 0.001, -1, 1, "contact soft CFM (< 0 disables; the paper's era used 0.02)"},
      {"bounce", K::real, -1, -1, 1, ">= 0 enables contact bounce (coefficient bounce_vel, reference quirk)"},
      {"bounce_vel", K::real, 0, 0, 1, "bounce coefficient used when bounce >= 0 (threshold stays 0)"},
      {"damping", K::integer, 0, 0, 0, "reference damping mode; only 0 (none) is usable (REFERENCE.md 19.9)"},
  };
  return e;
}

CatalogueEntry humanoid_entry() {
  const std::vector<std::string> coordinates = {
      "abdomen_z",       "abdomen_y",   "abdomen_x",      "right_hip_y",    "right_hip_x", "right_hip_z",
      "right_knee",      "left_hip_y",  "left_hip_x",     "left_hip_z",     "left_knee",   "right_shoulder1",
      "right_shoulder2", "right_elbow", "left_shoulder1", "left_shoulder2", "left_elbow"};
  CatalogueEntry e;
  e.name = "humanoid";
  e.obs_dim = 45;
  e.action_dim = 17;
  e.observation_names = {"torso_z", "torso_qw", "torso_qx", "torso_qy", "torso_qz"};
  append(e.observation_names, suffixed(coordinates, "_angle"));
  append(e.observation_names, {"torso_vx", "torso_vy", "torso_vz", "torso_wx", "torso_wy", "torso_wz"});
  append(e.observation_names, suffixed(coordinates, "_rate"));
  e.action_names = suffixed(coordinates, "_torque");
  e.limb_groups = {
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
  e.params = {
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
  return e;
}

}  // namespace sprout::protocol::detail

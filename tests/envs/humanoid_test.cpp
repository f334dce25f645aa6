// Humanoid: the model of REFERENCE.md 4 (with 19), its reference values (16), rewards, terminations,
// determinism, the golden trace and the failure paths.
#include "sprout/envs/humanoid.hpp"

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <vector>

#include "env_test_support.hpp"
#include "sprout/util/error.hpp"

using namespace sprout::envs;
using namespace sprout::envs::test;

namespace {

Humanoid make_humanoid(const EnvParams& params = {}) { return Humanoid(resolve_env_params("humanoid", params)); }

const std::vector<double> kZero(17, 0.0);

}  // namespace

TEST_CASE("humanoid: body masses and inertias of REFERENCE.md 4.1", "[envs]") {
  const Humanoid env = make_humanoid();
  struct Expected {
    const char* name;
    double mass, ixx, iyy, izz;
  };
  const Expected expected[] = {
      {"torso", 8.32208, 0.020307, 0.038346, 0.038346},
      {"lwaist", 2.03575, 0.022459, 0.008868, 0.008868},
      {"pelvis", 5.85279, 0.040277, 0.046281, 0.046281},
      {"right_thigh", 4.52556, 0.081483, 0.071384, 0.007836},
      {"right_shin", 4.39964, 0.035588, 0.035588, 0.006971},
      {"left_thigh", 4.52556, 0.081483, 0.071384, 0.007836},
      {"left_shin", 4.39964, 0.035588, 0.035588, 0.006971},
      {"right_upper_arm", 1.59406, 0.022184, 0.015264, 0.001234},
      {"right_lower_arm", 1.19834, 0.008356, 0.008356, 0.000606},
      {"left_upper_arm", 1.59406, 0.022184, 0.015264, 0.001234},
      {"left_lower_arm", 1.19834, 0.008356, 0.008356, 0.000606},
  };
  const auto bodies = env.bodies();
  REQUIRE(bodies.size() == 11);
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    INFO(bodies[i].name);
    CHECK(bodies[i].name == expected[i].name);
    // Printed to 6 significant digits / 6 decimals: half a unit of the last digit.
    CHECK(bodies[i].mass == Approx(expected[i].mass).margin(5e-6));
    CHECK(bodies[i].inertia[0] == Approx(expected[i].ixx).margin(5e-7));
    CHECK(bodies[i].inertia[1] == Approx(expected[i].iyy).margin(5e-7));
    CHECK(bodies[i].inertia[2] == Approx(expected[i].izz).margin(5e-7));
  }
  CHECK(env.info().total_mass == Approx(39.6458).margin(5e-5));
}

TEST_CASE("humanoid: armature off changes only the armatured bodies' Ixx", "[envs]") {
  const auto with = make_humanoid().bodies();
  const auto without = make_humanoid({{"apply_armature", 0}}).bodies();
  CHECK(without[1].inertia[0] < with[1].inertia[0]);   // lwaist 0.02
  CHECK(without[0].inertia[0] == with[0].inertia[0]);  // torso: none
  CHECK(without[4].inertia[0] == with[4].inertia[0]);  // shin: lost in the reference (19.3)
  CHECK(without[1].mass == with[1].mass);              // armature goes into inertia, not mass
}

TEST_CASE("humanoid: reset state and the first zero-action step match REFERENCE.md 16", "[envs]") {
  Humanoid env = make_humanoid();
  const auto first = env.reset(0);
  // Initial observation (1.4, 1, 0, ..., 0) (4.5) and reset reward = alive bonus.
  CHECK(first[0] == 1.4);
  CHECK(first[1] == 1.0);
  for (int i = 2; i < 45; ++i) CHECK(first[i] == 0.0);
  CHECK(env.reset_reward() == 3.0);
  const StepResult& r = env.step(kZero);
  // 1.39867 and -0.0349 are printed to 6 and 4 decimals: half a unit of the last digit.
  CHECK(r.observation[0] == Approx(1.39867).margin(5e-6));
  CHECK(r.observation[11] == Approx(-0.0349).margin(5e-5));  // right knee, pushed to the -2 degree stop
  CHECK(r.observation[15] == Approx(-0.0349).margin(5e-5));  // left knee
  CHECK(r.reward == Approx(3.0).margin(5e-2));
  CHECK_FALSE(r.terminated);
}

TEST_CASE("humanoid: the knee keeps flexing about 2 degrees per step (REFERENCE.md 19.7)", "[envs]") {
  Humanoid env = make_humanoid();
  env.reset(0);
  for (int t = 1; t <= 3; ++t) {
    const StepResult& r = env.step(kZero);
    CHECK(r.observation[11] == Approx(-2.0 * t * std::numbers::pi / 180.0).margin(2e-3));
  }
}

TEST_CASE("humanoid: the absorbing heights are < 0.8 and >= 1.7", "[envs]") {
  CHECK(humanoid_torso_absorbing(0.7999999));
  CHECK_FALSE(humanoid_torso_absorbing(0.8));
  CHECK_FALSE(humanoid_torso_absorbing(1.6999999));
  CHECK(humanoid_torso_absorbing(1.7));
}

TEST_CASE("humanoid: falling below 0.8 is absorbing with reward_penalty_dead replacing the reward", "[envs]") {
  for (double penalty : {0.0, -7.0}) {
    Humanoid env = make_humanoid({{"reward_penalty_dead", penalty}});
    env.reset(0);
    int end = -1;
    for (int t = 0; t < 200; ++t) {
      const StepRecord r = record(env.step(kZero));
      REQUIRE(r.reward == sum_terms(r.terms));
      if (r.terminated) {
        end = t;
        CHECK(r.observation[0] < 0.8);
        CHECK(r.reward == penalty);
        CHECK(r.terms == std::vector<double>{0.0, 0.0, 0.0, penalty});
        CHECK_FALSE(r.truncated);
        break;
      }
      CHECK(r.observation[0] >= 0.8);
      CHECK(r.terms[2] == 3.0);
    }
    CHECK(end > 20);  // the reference falls after about 25-30 steps (15)
    CHECK(end < 40);
  }
}

TEST_CASE("humanoid: a torso at or above 1.7 is absorbing with reward 0", "[envs]") {
  Humanoid env = make_humanoid();
  env.reset(0);
  CHECK(env.lift_for_test(0.31)[0] == Approx(1.71));
  const StepResult& r = env.step(kZero);
  CHECK(r.observation[0] >= 1.7);
  CHECK(r.terminated);
  CHECK(r.reward == 0.0);
}

TEST_CASE("humanoid: reward terms are alive, control and 5x the COM displacement over 0.003 s", "[envs]") {
  Humanoid env = make_humanoid({{"reward_alive_bonus", 2.5}});
  CHECK(env.reset_reward() == 2.5);
  env.reset(0);
  ActionSequence actions(9, 17);
  for (int t = 0; t < 15; ++t) {
    const auto& a = actions.next();
    const StepRecord r = record(env.step(a));
    if (r.terminated) break;
    double squares = 0.0;
    for (double v : a) squares += std::min(1.0, std::abs(v)) * std::min(1.0, std::abs(v));
    CHECK(r.terms[1] == Approx(-0.05 * squares).epsilon(1e-12));
    CHECK(r.terms[2] == 2.5);
    CHECK(r.terms[3] == 0.0);
    REQUIRE(r.reward == sum_terms(r.terms));
  }
  // The forward term is 25 x the COM velocity (5 x the displacement of a 0.015 s step over 0.003 s, 4.6).
  // Kick the torso to 1 m/s while the feet are still in the air: x momentum is conserved, so the COM moves
  // at torso mass / total mass m/s through the step.
  Humanoid pushed = make_humanoid();
  pushed.reset(0);
  pushed.kick_for_test(1.0, 0.0);
  const double com_speed = pushed.bodies()[0].mass / pushed.info().total_mass;
  const StepResult& r = pushed.step(kZero);
  CHECK(r.reward_terms[0] == Approx(25.0 * com_speed).epsilon(1e-9));
}

TEST_CASE("humanoid: the time limit truncates without terminating", "[envs]") {
  Humanoid env = make_humanoid({{"max_steps", 5}});
  env.reset(0);
  for (int t = 1; t <= 5; ++t) {
    const StepResult& r = env.step(kZero);
    CHECK_FALSE(r.terminated);
    CHECK(r.truncated == (t == 5));
  }
}

TEST_CASE("humanoid: hip angles lag one sub-step by default (REFERENCE.md 19.1)", "[envs]") {
  Humanoid lagged = make_humanoid(), current = make_humanoid({{"hip_angle_lag", 0}});
  lagged.reset(0);
  current.reset(0);
  const int hip_angles[] = {8, 9, 10, 12, 13, 14};
  double worst_lag_error = 0.0, worst_difference = 0.0;
  for (int t = 0; t < 20; ++t) {
    const StepRecord a = record(lagged.step(kZero));
    const StepRecord b = record(current.step(kZero));
    for (int i = 0; i < 45; ++i) {
      const bool is_hip_angle = std::find(std::begin(hip_angles), std::end(hip_angles), i) != std::end(hip_angles);
      if (!is_hip_angle) REQUIRE(a.observation[i] == b.observation[i]);  // the physics is the same
    }
    for (int i : hip_angles) {
      // The lagged angle is the current one a sub-step (0.003 s) earlier: angle - 0.003 * rate to first order.
      const double predicted = b.observation[i] - 0.003 * b.observation[i + 23];
      worst_lag_error = std::max(worst_lag_error, std::abs(a.observation[i] - predicted));
      worst_difference = std::max(worst_difference, std::abs(a.observation[i] - b.observation[i]));
    }
  }
  CHECK(worst_difference > 1e-3);
  CHECK(worst_lag_error < 0.1 * worst_difference);
}

TEST_CASE("humanoid: control 1 adds the PD term, reupdate_state needs control 1", "[envs]") {
  Humanoid pd = make_humanoid({{"control", 1}}), plain = make_humanoid();
  pd.reset(0);
  plain.reset(0);
  const auto with_pd = record(pd.step(kZero)), without = record(plain.step(kZero));
  CHECK(with_pd.observation == without.observation);  // at rest the PD term is 0: same first step
  const auto with_pd2 = record(pd.step(kZero)), without2 = record(plain.step(kZero));
  CHECK(with_pd2.observation != without2.observation);
  CHECK_THROWS_AS(make_humanoid({{"reupdate_state", 1}}), sprout::util::InputError);
  CHECK_NOTHROW(make_humanoid({{"reupdate_state", 1}, {"control", 1}}));
}

TEST_CASE("humanoid: same actions give bit-identical results, across resets and fresh envs", "[envs]") {
  Humanoid env = make_humanoid();
  const auto first = run_trace(env, 80, 21);  // several falls and resets
  const auto again = run_trace(env, 80, 21);
  Humanoid fresh = make_humanoid();
  require_identical(first, again);
  require_identical(first, run_trace(fresh, 80, 21));
}

TEST_CASE("humanoid: envs stepped in turn give the same results as each alone", "[envs]") {
  Humanoid a = make_humanoid(), b = make_humanoid({{"hip_angle_lag", 0}, {"soft_cfm", 0.02}});
  const auto alone_a = run_trace(a, 50, 1);
  const auto alone_b = run_trace(b, 50, 2);
  a.reset(0);
  b.reset(0);
  ActionSequence actions_a(1, 17), actions_b(2, 17);
  std::vector<StepRecord> mixed_a, mixed_b;
  for (int t = 0; t < 50; ++t) {
    mixed_a.push_back(record(a.step(actions_a.next())));
    if (mixed_a.back().terminated || mixed_a.back().truncated) a.reset(0);
    mixed_b.push_back(record(b.step(actions_b.next())));
    if (mixed_b.back().terminated || mixed_b.back().truncated) b.reset(0);
  }
  require_identical(alone_a, mixed_a);
  require_identical(alone_b, mixed_b);
}

TEST_CASE("humanoid: golden trace of 25 steps", "[envs]") {
  Humanoid env = make_humanoid();
  check_golden("humanoid",
               "humanoid, default params, 25 steps of ActionSequence(seed 20180411) uniform in [-1.2, 1.2]\n"
               "columns: step terminated truncated reward observation[45]",
               run_trace(env, 25, 20180411));
}

TEST_CASE("humanoid: a NaN action is an InputError naming env, step and dim", "[envs]") {
  Humanoid env = make_humanoid();
  env.reset(0);
  env.step(kZero);
  std::vector<double> bad(17, 0.0);
  bad[16] = std::nan("");
  try {
    env.step(bad);
    FAIL("no exception");
  } catch (const sprout::util::InputError& e) {
    const std::string what = e.what();
    CHECK_THAT(what, Catch::Contains("humanoid"));
    CHECK_THAT(what, Catch::Contains("step 1"));
    CHECK_THAT(what, Catch::Contains("action[16]"));
  }
}

TEST_CASE("humanoid: an ODE error during a step gives diverged and a rebuilt env", "[envs]") {
  Humanoid env = make_humanoid();
  env.reset(0);
  env.inject_ode_error_for_test();
  const StepResult& r = env.step(kZero);
  REQUIRE(r.diverged.has_value());
  CHECK_THAT(*r.diverged, Catch::Contains("ODE"));
  CHECK_THAT(*r.diverged, Catch::Contains("humanoid step 1"));
  Humanoid fresh = make_humanoid();
  require_identical(run_trace(env, 20, 5), run_trace(fresh, 20, 5));
}

TEST_CASE("humanoid: body speeds past the bounds are reported as diverged, naming the body", "[envs]") {
  Humanoid env = make_humanoid();
  env.reset(0);
  env.kick_for_test(1000.0, 0.0);  // the COM then moves at 210 m/s
  const StepResult& r = env.step(kZero);
  REQUIRE(r.diverged.has_value());
  CHECK_THAT(*r.diverged, Catch::Contains("linear speed"));
  CHECK_THAT(*r.diverged, Catch::Contains("body "));
}

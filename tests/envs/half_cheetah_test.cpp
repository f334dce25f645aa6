// Half-Cheetah: the model of REFERENCE.md 3 (with 19), its reference values (16), rewards, terminations,
// determinism, the golden trace and the failure paths.
#include "sprout/envs/half_cheetah.hpp"

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "env_test_support.hpp"
#include "sprout/util/error.hpp"
#include "sprout/util/rng.hpp"

using namespace sprout::envs;
using namespace sprout::envs::test;

namespace {

HalfCheetah make_cheetah(const EnvParams& params = {}) {
  return HalfCheetah(resolve_env_params("half_cheetah", params));
}

// An action sequence that flips the cheetah onto its head: all joints bang-bang, back and front legs in
// opposition, switching every `period` steps (found by search; period 2 hits the ground at step 19).
std::vector<double> bang_bang(int t, int period) {
  const double s = (t / period) % 2 ? 1.0 : -1.0;
  return {s, s, s, -s, -s, -s};
}

}  // namespace

TEST_CASE("half_cheetah: body masses and inertias of REFERENCE.md 3.1", "[envs]") {
  const HalfCheetah env = make_cheetah();
  struct Expected {
    const char* name;
    double mass, ixx, iyy, izz;
  };
  // Table 3.1 (the Ixx column includes the 0.1 armature in raw slot 0, 19.3; the mass column excludes it).
  const Expected expected[] = {
      {"torso", 6.25035, 0.558951, 0.458951, 0.006499},  {"bthigh", 1.54355, 0.116845, 0.016845, 0.001576},
      {"bshin", 1.58748, 0.118268, 0.018268, 0.001623},  {"bfoot", 1.09542, 0.106353, 0.006353, 0.001102},
      {"fthigh", 1.43811, 0.113740, 0.013740, 0.001465}, {"fshin", 1.20086, 0.108222, 0.008222, 0.001213},
      {"ffoot", 0.88454, 0.103529, 0.003529, 0.000879},
  };
  const auto bodies = env.bodies();
  REQUIRE(bodies.size() == 7);
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    INFO(bodies[i].name);
    CHECK(bodies[i].name == expected[i].name);
    // Printed to 6 significant digits: half a unit of the last digit.
    CHECK(bodies[i].mass == Approx(expected[i].mass).margin(5e-6));
    CHECK(bodies[i].inertia[0] == Approx(expected[i].ixx).margin(5e-7));
    CHECK(bodies[i].inertia[1] == Approx(expected[i].iyy).margin(5e-7));
    CHECK(bodies[i].inertia[2] == Approx(expected[i].izz).margin(5e-7));
  }
  CHECK(env.info().total_mass == Approx(14.0003).margin(5e-5));
}

TEST_CASE("half_cheetah: armature off leaves Ixx without the 0.1", "[envs]") {
  const auto bodies = make_cheetah({{"apply_armature", 0}}).bodies();
  CHECK(bodies[0].inertia[0] == Approx(0.458951).margin(5e-7));
  CHECK(bodies[0].inertia[1] == Approx(0.458951).margin(5e-7));
}

TEST_CASE("half_cheetah: zero action for 200 steps matches REFERENCE.md 16", "[envs]") {
  HalfCheetah env = make_cheetah({{"max_steps", 200}});
  const auto first = env.reset(0);
  // Initial observation (0, 0.7, 0, 0 x 15) (3.6).
  CHECK(first[0] == 0.0);
  CHECK(first[1] == 0.7);
  for (int i = 2; i < 18; ++i) CHECK(first[i] == 0.0);
  CHECK(env.reset_reward() == 0.0);
  const std::vector<double> zero(6, 0.0);
  double total = 0.0;
  StepRecord last;
  for (int t = 0; t < 200; ++t) {
    last = record(env.step(zero));
    total += last.reward;
    REQUIRE_FALSE(last.terminated);
    REQUIRE_FALSE(last.diverged);
    REQUIRE(last.truncated == (t == 199));
  }
  // Reference values are printed to 4 decimals (3 significant digits for x): the tolerance is half a unit of
  // the last printed digit. Ours: return 0.488377, x 0.024419, z 0.288468, stops exactly 0.785 and -1.2.
  CHECK(total == Approx(0.4884).margin(5e-5));
  CHECK(last.observation[0] == Approx(0.0244).margin(5e-5));
  CHECK(last.observation[1] == Approx(0.2885).margin(5e-5));
  CHECK(last.observation[5] == Approx(0.785).margin(5e-4));  // bfoot at its upper stop
  CHECK(last.observation[7] == Approx(-1.2).margin(5e-3));   // fshin at its lower stop
}

TEST_CASE("half_cheetah: soft_cfm 0.02 (the paper's era) matches REFERENCE.md 19.10", "[envs]") {
  HalfCheetah env = make_cheetah({{"max_steps", 200}, {"soft_cfm", 0.02}});
  env.reset(0);
  const std::vector<double> zero(6, 0.0);
  double total = 0.0;
  StepRecord last;
  for (int t = 0; t < 200; ++t) total += (last = record(env.step(zero))).reward;
  CHECK(total == Approx(0.4009).margin(5e-5));
  CHECK(last.observation[1] == Approx(0.2731).margin(5e-5));
}

TEST_CASE("half_cheetah: head contact ends the episode with exactly -1000", "[envs]") {
  HalfCheetah env = make_cheetah();
  env.reset(0);
  int terminal_step = -1;
  for (int t = 0; t < 500; ++t) {
    const double head_before = env.head_lowest_z();
    const StepRecord r = record(env.step(bang_bang(t, 2)));
    REQUIRE_FALSE(r.diverged);
    REQUIRE(r.reward == sum_terms(r.terms));
    // 19.4: a head at or below the ground at the end of a step is seen by the next step's first collision
    // pass, so that step must be absorbing.
    if (head_before <= 0.0) REQUIRE(r.terminated);
    if (r.terminated) {
      terminal_step = t;
      CHECK(r.reward == -1000.0);
      CHECK(r.terms == std::vector<double>{0.0, 0.0, 0.0, -1000.0});
      CHECK_FALSE(r.truncated);
      break;
    }
    CHECK(r.terms[3] == 0.0);
  }
  CHECK(terminal_step == 18);
}

TEST_CASE("half_cheetah: when the head test fires (REFERENCE.md 19.4, 15)", "[envs]") {
  // Random Gaussian actions (sigma 0.3), as in the reference's check that most early episodes end on the head.
  int episodes = 0, head_ends = 0, seen_one_step_late = 0, seen_only_in_between = 0;
  for (std::uint64_t seed = 0; seed < 40; ++seed, ++episodes) {
    HalfCheetah env = make_cheetah();
    env.reset(0);
    sprout::util::Rng rng(seed, 0);
    std::vector<double> action(6);
    for (int t = 0; t < 500; ++t) {
      for (double& a : action) a = rng.normal(0.0, 0.3);
      const double before = env.head_lowest_z();
      const StepResult& r = env.step(action);
      if (!r.terminated) continue;
      ++head_ends;
      // A contact that first appears at the end of a step terminates one step later ...
      if (before <= 0.0) ++seen_one_step_late;
      // ... and one seen only by an intermediate sub-step's collision pass terminates although the head is
      // above the ground before and after the step.
      if (before > 0.0 && env.head_lowest_z() > 0.0) ++seen_only_in_between;
      break;
    }
  }
  CHECK(seen_one_step_late > 0);
  CHECK(seen_only_in_between > 0);
  // The reference: 85 of 97 such episodes ended on the head (15); ours 36 of 40.
  CHECK(head_ends > episodes * 6 / 10);
}

TEST_CASE("half_cheetah: reward terms are forward and control, summing to the reward", "[envs]") {
  HalfCheetah env = make_cheetah({{"max_steps", 30}});
  const auto& names = env.info().reward_term_names;
  REQUIRE(names == std::vector<std::string>{"forward", "control", "alive", "terminal"});
  env.reset(0);
  ActionSequence actions(3, 6);
  double x_before = 0.0;
  for (int t = 0; t < 30; ++t) {
    const auto& a = actions.next();
    const StepRecord r = record(env.step(a));
    REQUIRE(r.reward == sum_terms(r.terms));
    if (r.terminated) break;  // the head-contact step: tested above
    double squares = 0.0;
    for (double v : a) squares += std::min(1.0, std::abs(v)) * std::min(1.0, std::abs(v));
    CHECK(r.terms[0] == Approx((r.observation[0] - x_before) / 0.05).epsilon(1e-12));
    CHECK(r.terms[1] == Approx(-0.1 * squares).epsilon(1e-12));
    CHECK(r.terms[2] == 0.0);
    CHECK(r.terms[3] == 0.0);
    x_before = r.observation[0];
  }
}

TEST_CASE("half_cheetah: the time limit truncates without terminating", "[envs]") {
  HalfCheetah env = make_cheetah({{"max_steps", 7}});
  env.reset(0);
  const std::vector<double> zero(6, 0.0);
  for (int t = 1; t <= 7; ++t) {
    const StepResult& r = env.step(zero);
    CHECK_FALSE(r.terminated);
    CHECK(r.truncated == (t == 7));
  }
}

TEST_CASE("half_cheetah: the doubled first sub-step torque is a switchable quirk", "[envs]") {
  HalfCheetah quirk = make_cheetah(), plain = make_cheetah({{"first_substep_double_torque", 0}});
  quirk.reset(0);
  plain.reset(0);
  // A push small enough that the back thigh stays clear of its stop within the step.
  const std::vector<double> push = {0.2, 0, 0, 0, 0, 0};
  const StepRecord q = record(quirk.step(push)), p = record(plain.step(push));
  // Starting from rest, the extra impulse of the first sub-step (one sub-step of tau) makes the back thigh
  // turn further and faster: about 6/5 of the plain rate after 5 sub-steps.
  CHECK(q.observation[12] > 1.1 * p.observation[12]);
  CHECK(q.observation[3] > p.observation[3]);
  CHECK(p.observation[3] > 0.0);  // a positive action drives toward the upper stop (3.2)
}

TEST_CASE("half_cheetah: actions are clipped to -1..1", "[envs]") {
  HalfCheetah a = make_cheetah(), b = make_cheetah();
  a.reset(0);
  b.reset(0);
  const std::vector<double> big = {7, -3, 1.5, -9, 2, -1.01}, unit = {1, -1, 1, -1, 1, -1};
  require_identical({record(a.step(big))}, {record(b.step(unit))});
}

TEST_CASE("half_cheetah: same actions give bit-identical results, across resets and fresh envs", "[envs]") {
  HalfCheetah env = make_cheetah({{"max_steps", 40}});
  const auto first = run_trace(env, 130, 11);  // crosses several resets (time limits and head contacts)
  const auto again = run_trace(env, 130, 11);  // the same env after more resets
  HalfCheetah fresh = make_cheetah({{"max_steps", 40}});
  require_identical(first, again);
  require_identical(first, run_trace(fresh, 130, 11));
}

TEST_CASE("half_cheetah: envs stepped in turn give the same results as each alone", "[envs]") {
  HalfCheetah a = make_cheetah(), b = make_cheetah({{"soft_cfm", 0.02}});
  const auto alone_a = run_trace(a, 60, 1);
  const auto alone_b = run_trace(b, 60, 2);
  a.reset(0);
  b.reset(0);
  ActionSequence actions_a(1, 6), actions_b(2, 6);
  std::vector<StepRecord> mixed_a, mixed_b;
  for (int t = 0; t < 60; ++t) {
    mixed_a.push_back(record(a.step(actions_a.next())));
    if (mixed_a.back().terminated || mixed_a.back().truncated) a.reset(0);
    mixed_b.push_back(record(b.step(actions_b.next())));
    if (mixed_b.back().terminated || mixed_b.back().truncated) b.reset(0);
  }
  require_identical(alone_a, mixed_a);
  require_identical(alone_b, mixed_b);
}

TEST_CASE("half_cheetah: golden trace of 25 steps", "[envs]") {
  HalfCheetah env = make_cheetah();
  check_golden("half_cheetah",
               "half_cheetah, default params, 25 steps of ActionSequence(seed 20180411) uniform in [-1.2, 1.2]\n"
               "columns: step terminated truncated reward observation[18]",
               run_trace(env, 25, 20180411));
}

TEST_CASE("half_cheetah: a NaN action is an InputError naming env, step and dim", "[envs]") {
  HalfCheetah env = make_cheetah();
  env.reset(0);
  const std::vector<double> zero(6, 0.0);
  env.step(zero);
  env.step(zero);
  std::vector<double> bad(6, 0.0);
  bad[4] = std::nan("");
  try {
    env.step(bad);
    FAIL("no exception");
  } catch (const sprout::util::InputError& e) {
    const std::string what = e.what();
    CHECK_THAT(what, Catch::Contains("half_cheetah"));
    CHECK_THAT(what, Catch::Contains("step 2"));
    CHECK_THAT(what, Catch::Contains("action[4]"));
  }
  bad[4] = INFINITY;
  CHECK_THROWS_AS(env.step(bad), sprout::util::InputError);
}

TEST_CASE("half_cheetah: an ODE error during a step gives diverged and a rebuilt env", "[envs]") {
  HalfCheetah env = make_cheetah();
  env.reset(0);
  const std::vector<double> zero(6, 0.0);
  env.step(zero);
  env.inject_ode_error_for_test();
  const StepResult& r = env.step(zero);
  REQUIRE(r.diverged.has_value());
  CHECK_THAT(*r.diverged, Catch::Contains("ODE"));
  CHECK_THAT(*r.diverged, Catch::Contains("half_cheetah step 2"));
  CHECK(r.reward == 0.0);
  // The env works again, exactly as a fresh one.
  HalfCheetah fresh = make_cheetah();
  require_identical(run_trace(env, 20, 5), run_trace(fresh, 20, 5));
}

TEST_CASE("half_cheetah: body speeds past the bounds are reported as diverged, naming the body", "[envs]") {
  HalfCheetah env = make_cheetah();
  env.reset(0);
  env.kick_for_test(500.0, 0.0);
  const StepResult& fast = env.step(std::vector<double>(6, 0.0));
  REQUIRE(fast.diverged.has_value());
  CHECK_THAT(*fast.diverged, Catch::Contains("linear speed"));
  CHECK_THAT(*fast.diverged, Catch::Contains("body "));
  env.reset(0);
  env.kick_for_test(0.0, 5000.0);
  const StepResult& spin = env.step(std::vector<double>(6, 0.0));
  REQUIRE(spin.diverged.has_value());
  CHECK_THAT(*spin.diverged, Catch::Contains("speed"));
}

TEST_CASE("half_cheetah: registry and parameter validation", "[envs]") {
  const auto env = make_env("half_cheetah", {});
  CHECK(env->info().obs_dim == 18);
  CHECK(env->info().action_dim == 6);
  CHECK_THROWS_AS(make_env("half_cheetah", {{"damping", 3}}), sprout::util::InputError);
  CHECK_THROWS_AS(make_env("half_cheetah", {{"soft_cfmm", 0.1}}), sprout::util::InputError);
  CHECK_THROWS_AS(env->step(std::vector<double>(5, 0.0)), sprout::util::InputError);
}

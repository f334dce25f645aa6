// The transfer trigger and the stage counter (REFERENCE.md 7.4 and 8) on crafted score sequences.
#include <catch2/catch.hpp>

#include "sprout/agents/development.hpp"

using sprout::agents::Development;
using sprout::agents::intrinsic_motivation_fires;
using sprout::agents::StagedDims;
using sprout::agents::TriggerConfig;

TEST_CASE("the intrinsic-motivation trigger fires exactly when the formula says", "[agents]") {
  // sm = 2, wi = 3: needs e >= 5, i.e. 6 scores; A = mean(s_e, s_e-1), B = mean(s_e-3, s_e-4).
  CHECK_FALSE(intrinsic_motivation_fires({1, 1, 1, 1, 1}, 2, 3));         // 5 scores: too few
  CHECK(intrinsic_motivation_fires({1, 1, 1, 1, 1, 1}, 2, 3));             // flat: A - B = 0 <= 0
  CHECK_FALSE(intrinsic_motivation_fires({1, 2, 3, 4, 5, 6}, 2, 3));       // rising: A - B = 3 > 0
  CHECK(intrinsic_motivation_fires({6, 5, 4, 3, 2, 1}, 2, 3));             // falling
  // A = mean(9, 1) = 5, B = mean(s2, s1) = mean(4, 6) = 5: equal, fires.
  CHECK(intrinsic_motivation_fires({0, 6, 4, 0, 9, 1}, 2, 3));
  // A = mean(9, 1.0001) > B = 5: does not fire.
  CHECK_FALSE(intrinsic_motivation_fires({0, 6, 4, 0, 9, 1.0001}, 2, 3));
  // Only the last sm and the sm wi earlier count: a huge first score is outside both means.
  CHECK_FALSE(intrinsic_motivation_fires({1000, 0, 0, 1, 1, 2, 2}, 2, 3));
}

TEST_CASE("stage counter and gates follow REFERENCE.md 7.4", "[agents]") {
  // state dims: 0 always, 1 at stage 1, 2 at stage 2; action dims: 0 at stage 0, 1 at stage 2.
  Development dev(StagedDims{{0, 1, 2}, {0, 2}}, TriggerConfig{TriggerConfig::Kind::intrinsic_motivation, 1, 1, {}});
  CHECK(dev.counter() == 0);
  CHECK_FALSE(dev.should_transfer(0));  // the first learning episode enables stage 0: not a transfer
  CHECK(dev.counter() == 1);
  CHECK(dev.state_theta()[0] == 1);
  CHECK(dev.state_theta()[1] == 0);
  CHECK(dev.action_theta()[1] == 0);
  dev.record_score(1);
  CHECK_FALSE(dev.should_transfer(1));  // one score: e = 0 < sm + wi
  dev.record_score(1);
  CHECK_FALSE(dev.should_transfer(2));  // e = 1 < 2
  dev.record_score(1);
  CHECK(dev.should_transfer(3));        // e = 2, flat
  dev.transfer();
  CHECK(dev.counter() == 2);
  CHECK(dev.transfers() == 1);
  CHECK(dev.scores().empty());          // the list restarts after a transfer
  CHECK(dev.state_theta()[1] == 1);
  CHECK(dev.state_theta()[2] == 0);
  CHECK(dev.can_transfer());
  dev.transfer();
  CHECK(dev.state_theta()[2] == 1);
  CHECK(dev.action_theta()[1] == 1);
  CHECK_FALSE(dev.can_transfer());      // nothing left to enable
  for (int i = 0; i < 10; ++i) dev.record_score(0);
  CHECK_FALSE(dev.should_transfer(20));
}

TEST_CASE("the fixed-episode trigger transfers at the listed learning episodes", "[agents]") {
  Development dev(StagedDims{{0, 1, 2}, {1}}, TriggerConfig{TriggerConfig::Kind::fixed_episodes, 10, 20, {3, 5}});
  std::vector<int> fired;
  for (int e = 0; e < 10; ++e)
    if (dev.should_transfer(e)) {
      dev.transfer();
      fired.push_back(e);
    }
  CHECK(fired == std::vector<int>{3, 5});
}

TEST_CASE("a gradual transfer's gates rise from 0 to 1 over ramp_episodes learning episodes", "[agents]") {
  // State dims at stages 0, 1, 2; one action dim at stage 1. K = 4; transfers at episodes 3 and 5.
  Development dev(StagedDims{{0, 1, 2}, {1}}, TriggerConfig{TriggerConfig::Kind::fixed_episodes, 10, 20, {3, 5}}, 4);
  const auto gates = [&](int e) {
    const sprout::nn::Vector s = dev.state_gate(e), a = dev.action_gate(e);
    return std::vector<double>{s[0], s[1], s[2], a[0]};
  };
  for (int e = 0; e < 3; ++e) (void)dev.should_transfer(e);
  CHECK(gates(2) == std::vector<double>{1, 0, 0, 0});
  REQUIRE(dev.should_transfer(3));
  dev.transfer(3);
  CHECK(gates(3) == std::vector<double>{1, 0.25, 0, 0.25});
  CHECK(gates(4) == std::vector<double>{1, 0.5, 0, 0.5});
  REQUIRE(dev.should_transfer(5));
  dev.transfer(5);
  CHECK(gates(5) == std::vector<double>{1, 0.75, 0.25, 0.75});  // each dim on its own ramp
  CHECK(gates(6) == std::vector<double>{1, 1, 0.5, 1});
  CHECK(gates(100) == std::vector<double>{1, 1, 1, 1});
  // Without a ramp the gates are theta.
  Development at_once(StagedDims{{0, 1}, {1}}, TriggerConfig{TriggerConfig::Kind::fixed_episodes, 10, 20, {1}});
  (void)at_once.should_transfer(0);
  REQUIRE(at_once.should_transfer(1));
  at_once.transfer(1);
  CHECK(at_once.state_gate(1) == at_once.state_theta());
  CHECK(at_once.action_gate(1)[0] == 1);
}

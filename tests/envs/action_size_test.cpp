// Every registered env rejects an action of the wrong size with an error naming the env (no out-of-bounds read).
#include <catch2/catch.hpp>

#include <vector>

#include "sprout/envs/env.hpp"
#include "sprout/util/error.hpp"

TEST_CASE("every env rejects an action of the wrong size", "[envs]") {
  for (const auto& name : sprout::envs::env_names()) {
    auto env = sprout::envs::make_env(name, {});
    env->reset(0);
    const std::vector<double> short_action(static_cast<std::size_t>(env->info().action_dim - 1), 0.0);
    INFO(name);
    CHECK_THROWS_AS(env->step(short_action), sprout::util::InputError);
    CHECK_THROWS_WITH(env->step(short_action), Catch::Contains(name));
  }
}

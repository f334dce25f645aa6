// Env::shapes(): the bodies' capsules and spheres in world coordinates, for pictures.
#include <catch2/catch.hpp>

#include <cmath>

#include "sprout/envs/env.hpp"

using namespace sprout::envs;

namespace {
double length(const Shape& s) {
  return std::sqrt(std::pow(s.a[0] - s.b[0], 2) + std::pow(s.a[1] - s.b[1], 2) + std::pow(s.a[2] - s.b[2], 2));
}
}  // namespace

TEST_CASE("half_cheetah shapes: 8 capsules of radius 0.046 above the ground, moving with the bodies", "[envs]") {
  auto env = make_env("half_cheetah", {});
  env->reset(0);
  const auto shapes = env->shapes();
  REQUIRE(shapes.size() == 8);  // 7 bodies, the torso with its head
  int torso = 0;
  for (const auto& s : shapes) {
    CHECK(s.kind == Shape::Kind::capsule);
    CHECK(s.radius == Approx(0.046));
    CHECK(length(s) > 0.05);
    CHECK(std::abs(s.a[1]) < 1e-12);  // in the x-z plane
    CHECK(std::min(s.a[2], s.b[2]) - s.radius > -1e-9);
    CHECK((s.body >= 0 && s.body < 7));
    torso += s.body == 0;
  }
  CHECK(torso == 2);
  const std::vector<double> push(6, 1.0);
  for (int i = 0; i < 5; ++i) env->step(push);
  CHECK(env->shapes()[0].a != shapes[0].a);
  env->reset(0);
  CHECK(env->shapes()[0].a == shapes[0].a);
}

TEST_CASE("humanoid shapes include spheres - envs without bodies have none", "[envs]") {
  auto env = make_env("humanoid", {});
  env->reset(0);
  const auto shapes = env->shapes();
  int spheres = 0;
  for (const auto& s : shapes) {
    spheres += s.kind == Shape::Kind::sphere;
    if (s.kind == Shape::Kind::sphere) CHECK(s.a == s.b);
    CHECK((s.body >= 0 && s.body < 11));
  }
  CHECK(spheres >= 3);
  CHECK(shapes.size() > 11);
  CHECK(make_env("point_mass", {})->shapes().empty());
}

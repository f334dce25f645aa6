#pragma once
// Types shared by the ODE envs (half_cheetah, humanoid) that users of sprout_envs see. No ODE header here:
// ODE is a private dependency of sprout_envs.
#include <array>
#include <string>

#include "sprout/util/error.hpp"

namespace sprout::envs {

// An error reported by ODE itself (its error, debug or assertion handler), turned into an exception with
// ODE's message and the place it came from. Inside Env::step it never escapes: the env rebuilds itself and
// reports StepResult::diverged instead.
class OdeError : public util::Error {
 public:
  using util::Error::Error;
};

// The mass properties ODE holds for one body (what dBodyGetMass returns), for inspection and tests.
struct BodyInfo {
  std::string name;                 // the body's name, e.g. "bthigh"
  double mass = 0.0;                // kg
  std::array<double, 3> inertia{};  // diagonal Ixx, Iyy, Izz of the body-frame tensor about the body origin
};

}  // namespace sprout::envs

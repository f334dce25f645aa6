#pragma once
// The checkpoint archive's classes, for headers that only declare save/load (the contract is in state_archive.hpp).
namespace sprout::util {
class StateReader;
class StateWriter;
}  // namespace sprout::util

#pragma once
// Wall-clock time as Unix seconds: what the store records and the protocol's deadlines are in.
#include <chrono>

namespace sprout::util {

inline double unix_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

}  // namespace sprout::util

#pragma once
// What build produced a result: version, source revision, ISA level, scalar type and build type.
#include <string>

namespace sprout::util {

// e.g. "sprout 0.1.0 rev 1a2b3c4d5e6f isa x86-64-v3 scalar double Release". Results of different build ids
// are never mixed silently.
const std::string& build_id();
// "double" or "float": the scalar type the neural networks were built with.
const char* scalar_name();

}  // namespace sprout::util

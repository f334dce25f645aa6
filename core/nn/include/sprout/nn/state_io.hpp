#pragma once
// Eigen vectors in a state archive (util/state_archive.hpp), with the scalar type of the build.
#include <string_view>

#include "sprout/nn/types.hpp"
#include "sprout/util/state_archive.hpp"

namespace sprout::nn {

inline void save_vector(util::StateWriter& out, std::string_view name, const Vector& v) {
  out.reals<Scalar>(name, {v.data(), static_cast<std::size_t>(v.size())});
}
// Reads into `v` as it is sized now (a network's layout): another size in the file is an error.
inline void load_vector(util::StateReader& in, std::string_view name, Vector& v) {
  in.reals<Scalar>(name, {v.data(), static_cast<std::size_t>(v.size())});
}
// Reads a vector of any size (one that starts empty and is filled later, as EWC's source).
inline void load_resized(util::StateReader& in, std::string_view name, Vector& v) {
  const std::vector<Scalar> values = in.reals<Scalar>(name);
  v = ConstVectorMap(values.data(), static_cast<Eigen::Index>(values.size()));
}

}  // namespace sprout::nn

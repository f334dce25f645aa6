#pragma once
// Eigen vectors as fields of a state archive (util/state_archive.hpp), with the scalar type of the build.
#include <span>
#include <string_view>
#include <vector>

#include "sprout/nn/types.hpp"
#include "sprout/util/state_archive.hpp"

namespace sprout::nn {

// A vector at the size it has now (a network's layout), for a.field(name, sized(v)): another size in the file is
// an error.
inline std::span<Scalar> sized(Vector& v) { return {v.data(), static_cast<std::size_t>(v.size())}; }
inline std::span<const Scalar> sized(const Vector& v) { return {v.data(), static_cast<std::size_t>(v.size())}; }

// A vector of any size (one that starts empty and is filled later, as EWC's source). `V` may be const.
template <class Archive, class V>
void resized_field(Archive& a, std::string_view name, V& v) {
  if constexpr (Archive::loading) {
    std::vector<Scalar> values;
    a.field(name, values);
    v = ConstVectorMap(values.data(), static_cast<Eigen::Index>(values.size()));
  } else {
    a.field(name, sized(v));
  }
}

}  // namespace sprout::nn

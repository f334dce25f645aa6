#include "sprout/util/build_info.hpp"

namespace sprout::util {

const char* scalar_name() {
#ifdef SPROUT_SCALAR_FLOAT
  return "float";
#else
  return "double";
#endif
}

const std::string& build_id() {
  static const std::string id = std::string("sprout ") + SPROUT_VERSION + " rev " + SPROUT_GIT_REV + " isa " +
                                SPROUT_ISA + " scalar " + scalar_name() + " " + SPROUT_BUILD_TYPE;
  return id;
}

}  // namespace sprout::util

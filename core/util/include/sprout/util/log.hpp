#pragma once
// Logging setup: one stderr logger for the whole process.
#include <string_view>

namespace sprout::util {

// Sets the global spdlog logger to stderr with the given level ("trace" ... "off").
// Throws InputError on an unknown level name. Call once at program start.
void setup_logging(std::string_view level = "info");

}  // namespace sprout::util

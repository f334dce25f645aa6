#pragma once
// SHA-256 of a byte string (FIPS 180-4), for job ids from canonical job specs.
#include <string>
#include <string_view>

namespace sprout::util {

// Lower-case hex digest (64 characters) of the bytes of `data`.
std::string sha256_hex(std::string_view data);

}  // namespace sprout::util

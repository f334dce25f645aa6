// SHA-256 through libsodium (already on every machine: ZeroMQ's CURVE links it), the same digests as FIPS 180-4,
// so every job id stays what it was.
#include "sprout/util/sha256.hpp"

#include <sodium.h>

namespace sprout::util {

std::string sha256_hex(std::string_view data) {
  static const bool ready = sodium_init() >= 0;  // idempotent and thread-safe; hashing needs no randomness
  (void)ready;
  unsigned char digest[crypto_hash_sha256_BYTES];
  crypto_hash_sha256(digest, reinterpret_cast<const unsigned char*>(data.data()), data.size());
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out(2 * sizeof digest, '0');
  for (std::size_t i = 0; i < sizeof digest; ++i) {
    out[2 * i] = kHex[digest[i] >> 4];
    out[2 * i + 1] = kHex[digest[i] & 15];
  }
  return out;
}

}  // namespace sprout::util

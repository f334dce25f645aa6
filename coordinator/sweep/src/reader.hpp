#pragma once
// Strict reading of sweep files (internal to sprout_sweep): typed reads that throw util::InputError naming the
// sweep file, the JSON pointer, the value and what was expected; objects that reject keys nobody asked for.
// (sprout_protocol has its own reader for job specs; it is private to that library.)
#include <cstdint>
#include <set>
#include <string>

#include <nlohmann/json.hpp>

namespace sprout::sweep::detail {

using nlohmann::json;

// A position in the sweep file: its name and the RFC 6901 pointer of a value.
struct At {
  const std::string* source;
  std::string path;  // "" is the document root

  At operator/(const std::string& key) const;  // member `key` (escaped: ~ -> ~0, / -> ~1)
  At operator/(std::size_t index) const;       // element `index`
};

// The RFC 6901 escaping of one pointer segment.
std::string escape_pointer_segment(const std::string& key);

// A short text form of a value for messages (compact, cut after 80 characters).
std::string show(const json& value);
// "an object", "a string", ... for messages.
const char* type_name(const json& value);

// Throws util::InputError{message, {source, path, show(value), expected}}.
[[noreturn]] void fail(const At& at, const json& value, const std::string& message, const std::string& expected);

std::string read_string(const json& value, const At& at);
bool read_bool(const json& value, const At& at);
// A JSON integer (or a real with an integral value) in [lo, hi].
std::int64_t read_integer(const json& value, const At& at, std::int64_t lo, std::int64_t hi);
// The value when it is an array; throws otherwise (and, with non_empty, when it is empty).
const json& read_array(const json& value, const At& at, bool non_empty = false);

// A JSON object read key by key; finish() rejects every key that was never looked up.
class ObjectReader {
 public:
  // Throws InputError unless `value` is an object.
  ObjectReader(const json& value, At at, std::string what);
  // The member `key`, or nullptr when absent. Marks the key as known.
  const json* find(const std::string& key);
  At at(const std::string& key) const { return at_ / key; }
  // Throws InputError on the first key (sorted) never looked up, listing the known ones.
  void finish() const;

 private:
  const json& object_;
  At at_;
  std::string what_;
  std::set<std::string> known_;
};

}  // namespace sprout::sweep::detail

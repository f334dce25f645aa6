#pragma once
// Strict JSON reading, shared by sprout_protocol (job specs, results) and sprout_sweep (sweep files): typed, bounded reads that throw util::InputError naming
// the source, the JSON pointer path, the offending value and what was expected; objects that reject every key
// nobody asked for.
#include <cstdint>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace sprout::protocol::detail {

using nlohmann::json;

// A reading position: the source (file or message name) and the JSON pointer of the value there.
struct Where {
  const std::string* source;
  std::string path;  // "" is the document root

  // The position of member `key` (escaped as RFC 6901 requires) or of element `index`.
  Where operator/(const std::string& key) const;
  Where operator/(std::size_t index) const;
};

// A short text form of a JSON value for error messages (compact, cut after 80 characters).
std::string show(const json& value);
// "an object", "a string", "an integer", ... for messages.
const char* type_name(const json& value);

// Throws util::InputError{message, {source, path, show(value), expected}}.
[[noreturn]] void fail(const Where& at, const json& value, const std::string& message, const std::string& expected);

// An interval of reals; open or closed at each end; infinities allowed as ends. NaN never passes.
struct RealRange {
  double lo;
  double hi;
  bool lo_open = false;
  bool hi_open = false;
  std::string describe() const;  // e.g. "a finite number in (0, 1]"
};

// The value as a finite real in `range` (a JSON integer or real). Throws InputError otherwise.
double read_real(const json& value, const Where& at, const RealRange& range);
// The value as an integer in [lo, hi] (a JSON integer, or a real with an integral value such as 1e6).
std::int64_t read_integer(const json& value, const Where& at, std::int64_t lo, std::int64_t hi);
int read_int(const json& value, const Where& at, int lo, int hi);
std::uint64_t read_unsigned(const json& value, const Where& at, std::uint64_t hi);
bool read_bool(const json& value, const Where& at);
std::string read_string(const json& value, const Where& at);
// The value must be an array (and, with non_empty, not empty); returns it.
const json& read_array(const json& value, const Where& at, bool non_empty = false);

// One of a fixed set of names mapped to enum values.
template <class E>
using NameTable = std::vector<std::pair<const char*, E>>;

template <class E>
E read_name(const json& value, const Where& at, const NameTable<E>& names) {
  const std::string text = read_string(value, at);
  std::string all;
  for (const auto& [name, e] : names) {
    if (text == name) return e;
    all += (all.empty() ? "" : ", ") + std::string(name);
  }
  fail(at, value, "unknown name", "one of " + all);
}

template <class E>
const char* name_of(E e, const NameTable<E>& names) {
  for (const auto& [name, value] : names)
    if (value == e) return name;
  return "?";
}

// A JSON object read key by key. Every key looked up becomes known; finish() rejects the others.
class ObjectReader {
 public:
  // Throws InputError unless `value` is an object (or, with null_is_empty, null: read as {}).
  ObjectReader(const json& value, Where at, bool null_is_empty = true);

  // The member `key`, or nullptr when it is absent. Marks the key as known.
  const json* find(const std::string& key);
  // The member `key`; throws InputError when it is absent.
  const json& require(const std::string& key);
  const Where& where() const { return at_; }
  Where at(const std::string& key) const { return at_ / key; }

  // Optional typed members: when present, `out` is overwritten with the checked value; else left alone.
  void real(const std::string& key, double& out, const RealRange& range);
  void integer(const std::string& key, int& out, int lo, int hi);
  void boolean(const std::string& key, bool& out);
  template <class E>
  void name(const std::string& key, E& out, const NameTable<E>& names) {
    if (const json* v = find(key)) out = read_name(*v, at(key), names);
  }

  // Throws InputError on the first key (in sorted order) that was never looked up; `what` names the object in
  // the message ("ddpg params").
  void finish(const std::string& what = "") const;

 private:
  static const json& empty_object();
  const json& object_;
  Where at_;
  std::set<std::string> known_;
};

}  // namespace sprout::protocol::detail

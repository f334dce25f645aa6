#include "sprout/protocol/json_read.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "sprout/util/error.hpp"

namespace sprout::protocol::detail {
namespace {

// Bounds in messages: integral values as integers ("1", not "1.0"), others as the JSON writer prints them.
std::string format_number(double x) {
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  if (std::floor(x) == x && std::fabs(x) < 1e15) return std::to_string(static_cast<long long>(x));
  return json(x).dump();
}

// Appends the compact text of `value` to `out` until `out` is longer than `limit`: a bad value can be megabytes,
// or nested thousands of levels deep (every level adds a character, so this stops long before the stack would).
void append_bounded(const json& value, std::string& out, std::size_t limit) {
  if (out.size() > limit) return;
  if (value.is_object() || value.is_array()) {
    const bool object = value.is_object();
    out += object ? '{' : '[';
    bool first = true;
    for (auto it = value.begin(); it != value.end() && out.size() <= limit; ++it) {
      if (!first) out += ',';
      first = false;
      if (object) {
        append_bounded(json(std::string(util::utf8_prefix(it.key(), limit))), out, limit);
        out += ':';
      }
      append_bounded(*it, out, limit);
    }
    out += object ? '}' : ']';
  } else if (value.is_string()) {
    out += json(std::string(util::utf8_prefix(value.get_ref<const std::string&>(), limit + 1))).dump();
  } else {
    out += value.dump();
  }
}

}  // namespace

const char* type_name(const json& v) {
  switch (v.type()) {
    case json::value_t::null: return "null";
    case json::value_t::object: return "an object";
    case json::value_t::array: return "an array";
    case json::value_t::string: return "a string";
    case json::value_t::boolean: return "a boolean";
    case json::value_t::number_integer:
    case json::value_t::number_unsigned: return "an integer";
    case json::value_t::number_float: return "a real number";
    default: return "an unsupported value";
  }
}

Where Where::operator/(const std::string& key) const {
  std::string escaped;
  for (char c : key) {
    if (c == '~')
      escaped += "~0";
    else if (c == '/')
      escaped += "~1";
    else
      escaped += c;
  }
  return {source, path + "/" + escaped};
}

Where Where::operator/(std::size_t index) const { return {source, path + "/" + std::to_string(index)}; }

std::string show(const json& value) {
  std::string text;
  if (value.is_number_float() && !std::isfinite(value.get<double>()))
    text = std::isnan(value.get<double>()) ? "NaN" : format_number(value.get<double>());
  else
    append_bounded(value, text, 80);
  return util::shorten(text, 80);
}

void fail(const Where& at, const json& value, const std::string& message, const std::string& expected) {
  throw util::InputError(message, {*at.source, at.path, show(value), expected});
}

std::string RealRange::describe() const {
  const bool lo_inf = std::isinf(lo), hi_inf = std::isinf(hi);
  if (lo_inf && hi_inf) return "a finite number";
  if (hi_inf) return std::string("a finite number ") + (lo_open ? "> " : ">= ") + format_number(lo);
  if (lo_inf) return std::string("a finite number ") + (hi_open ? "< " : "<= ") + format_number(hi);
  return std::string("a number in ") + (lo_open ? "(" : "[") + format_number(lo) + ", " + format_number(hi) +
         (hi_open ? ")" : "]");
}

double read_real(const json& value, const Where& at, const RealRange& range) {
  if (!value.is_number()) fail(at, value, std::string("wrong type: ") + type_name(value), range.describe());
  const double x = value.get<double>();
  const bool above_lo = range.lo_open ? x > range.lo : x >= range.lo;
  const bool below_hi = range.hi_open ? x < range.hi : x <= range.hi;
  if (!std::isfinite(x) || !above_lo || !below_hi) fail(at, value, "value out of range", range.describe());
  return x;
}

std::int64_t read_integer(const json& value, const Where& at, std::int64_t lo, std::int64_t hi) {
  const std::string expected = "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  if (value.is_number_unsigned()) {
    const auto u = value.get<std::uint64_t>();
    if (hi < 0 || u > static_cast<std::uint64_t>(hi) || static_cast<std::int64_t>(u) < lo)
      fail(at, value, "value out of range", expected);
    return static_cast<std::int64_t>(u);
  }
  std::int64_t n = 0;
  if (value.is_number_integer()) {
    n = value.get<std::int64_t>();
  } else if (value.is_number_float()) {
    const double x = value.get<double>();
    // Reals with an integral value (1e6) are accepted; 2.5 and NaN are not.
    if (!std::isfinite(x) || std::floor(x) != x || std::fabs(x) > 9.0e15)
      fail(at, value, "not an integer", expected);
    n = static_cast<std::int64_t>(x);
  } else {
    fail(at, value, std::string("wrong type: ") + type_name(value), expected);
  }
  if (n < lo || n > hi) fail(at, value, "value out of range", expected);
  return n;
}

int read_int(const json& value, const Where& at, int lo, int hi) {
  return static_cast<int>(read_integer(value, at, lo, hi));
}

std::uint64_t read_unsigned(const json& value, const Where& at, std::uint64_t hi) {
  if (value.is_number_unsigned()) {
    const auto u = value.get<std::uint64_t>();
    if (u > hi) fail(at, value, "value out of range", "an integer in [0, " + std::to_string(hi) + "]");
    return u;
  }
  const auto limit = static_cast<std::int64_t>(std::min<std::uint64_t>(hi, std::numeric_limits<std::int64_t>::max()));
  return static_cast<std::uint64_t>(read_integer(value, at, 0, limit));
}

bool read_bool(const json& value, const Where& at) {
  if (!value.is_boolean()) fail(at, value, std::string("wrong type: ") + type_name(value), "true or false");
  return value.get<bool>();
}

std::string read_string(const json& value, const Where& at) {
  if (!value.is_string()) fail(at, value, std::string("wrong type: ") + type_name(value), "a string");
  return value.get<std::string>();
}

const json& read_array(const json& value, const Where& at, bool non_empty) {
  if (!value.is_array()) fail(at, value, std::string("wrong type: ") + type_name(value), "an array");
  if (non_empty && value.empty()) fail(at, value, "empty list", "a non-empty array");
  return value;
}

const json& ObjectReader::empty_object() {
  static const json empty = json::object();
  return empty;
}

ObjectReader::ObjectReader(const json& value, Where at, bool null_is_empty)
    : object_(null_is_empty && value.is_null() ? empty_object() : value), at_(std::move(at)) {
  if (!object_.is_object()) fail(at_, value, std::string("wrong type: ") + type_name(value), "an object");
}

const json* ObjectReader::find(const std::string& key) {
  known_.insert(key);
  const auto it = object_.find(key);
  return it == object_.end() ? nullptr : &*it;
}

const json& ObjectReader::require(const std::string& key) {
  const json* v = find(key);
  if (!v) throw util::InputError("missing key", {*at_.source, (at_ / key).path, "", "a value for \"" + key + "\""});
  return *v;
}

void ObjectReader::real(const std::string& key, double& out, const RealRange& range) {
  if (const json* v = find(key)) out = read_real(*v, at(key), range);
}

void ObjectReader::integer(const std::string& key, int& out, int lo, int hi) {
  if (const json* v = find(key)) out = read_int(*v, at(key), lo, hi);
}

void ObjectReader::boolean(const std::string& key, bool& out) {
  if (const json* v = find(key)) out = read_bool(*v, at(key));
}

void ObjectReader::finish(const std::string& what) const {
  for (const auto& [key, value] : object_.items()) {
    if (known_.count(key)) continue;
    std::string all;
    for (const auto& k : known_) all += (all.empty() ? "" : ", ") + k;
    throw util::InputError("unknown key \"" + util::shorten(key) + "\"" + (what.empty() ? "" : " in " + what), {*at_.source, (at_ / key).path, show(json(key)),
                                                           all.empty() ? "no keys here" : "one of " + all});
  }
}

}  // namespace sprout::protocol::detail

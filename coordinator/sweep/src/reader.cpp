#include "reader.hpp"

#include <cmath>

#include "sprout/util/error.hpp"

namespace sprout::sweep::detail {

std::string escape_pointer_segment(const std::string& key) {
  std::string escaped;
  for (char c : key) {
    if (c == '~')
      escaped += "~0";
    else if (c == '/')
      escaped += "~1";
    else
      escaped += c;
  }
  return escaped;
}

At At::operator/(const std::string& key) const { return {source, path + "/" + escape_pointer_segment(key)}; }
At At::operator/(std::size_t index) const { return {source, path + "/" + std::to_string(index)}; }

std::string show(const json& value) {
  std::string text = value.dump();
  if (text.size() > 80) text = text.substr(0, 77) + "...";
  return text;
}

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

void fail(const At& at, const json& value, const std::string& message, const std::string& expected) {
  throw util::InputError(message, {*at.source, at.path, show(value), expected});
}

std::string read_string(const json& value, const At& at) {
  if (!value.is_string()) fail(at, value, std::string("wrong type: ") + type_name(value), "a string");
  return value.get<std::string>();
}

bool read_bool(const json& value, const At& at) {
  if (!value.is_boolean()) fail(at, value, std::string("wrong type: ") + type_name(value), "true or false");
  return value.get<bool>();
}

std::int64_t read_integer(const json& value, const At& at, std::int64_t lo, std::int64_t hi) {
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
    if (!std::isfinite(x) || std::floor(x) != x || std::fabs(x) > 9.0e15) fail(at, value, "not an integer", expected);
    n = static_cast<std::int64_t>(x);
  } else {
    fail(at, value, std::string("wrong type: ") + type_name(value), expected);
  }
  if (n < lo || n > hi) fail(at, value, "value out of range", expected);
  return n;
}

const json& read_array(const json& value, const At& at, bool non_empty) {
  if (!value.is_array()) fail(at, value, std::string("wrong type: ") + type_name(value), "an array");
  if (non_empty && value.empty()) fail(at, value, "empty list", "a non-empty array");
  return value;
}

ObjectReader::ObjectReader(const json& value, At at, std::string what)
    : object_(value), at_(std::move(at)), what_(std::move(what)) {
  if (!object_.is_object()) fail(at_, value, std::string("wrong type: ") + type_name(value), "an object (" + what_ + ")");
}

const json* ObjectReader::find(const std::string& key) {
  known_.insert(key);
  const auto it = object_.find(key);
  return it == object_.end() ? nullptr : &*it;
}

void ObjectReader::finish() const {
  for (const auto& [key, value] : object_.items()) {
    if (known_.count(key)) continue;
    std::string all;
    for (const auto& k : known_) all += (all.empty() ? "" : ", ") + k;
    throw util::InputError("unknown key \"" + key + "\" in " + what_,
                           {*at_.source, (at_ / key).path, show(json(key)), "one of " + all});
  }
}

}  // namespace sprout::sweep::detail

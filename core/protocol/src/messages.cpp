#include "sprout/protocol/messages.hpp"

#include "sprout/protocol/json_read.hpp"
#include "sprout/protocol/json_text.hpp"
#include "sprout/util/error.hpp"

namespace sprout::protocol {
namespace {
[[noreturn]] void bad_field(const Message& m, const char* name, const char* expected) {
  const auto it = m.body.find(name);
  throw util::InputError("bad field in " + m.type + " message",
                         {"message", std::string("/") + name, it == m.body.end() ? "nothing" : detail::show(*it), expected});
}
const nlohmann::json& field(const Message& m, const char* name, bool (nlohmann::json::*is)() const noexcept,
                            const char* expected) {
  const auto it = m.body.find(name);
  if (it == m.body.end() || !((*it).*is)()) bad_field(m, name, expected);
  return *it;
}
}  // namespace

const std::string& Message::string_field(const char* name) const {
  return field(*this, name, &nlohmann::json::is_string, "a string").get_ref<const std::string&>();
}
std::int64_t Message::int_field(const char* name) const {
  return field(*this, name, &nlohmann::json::is_number_integer, "an integer").get<std::int64_t>();
}
double Message::number_field(const char* name) const {
  return field(*this, name, &nlohmann::json::is_number, "a number").get<double>();
}
bool Message::bool_field(const char* name) const {
  return field(*this, name, &nlohmann::json::is_boolean, "true or false").get<bool>();
}
const nlohmann::json& Message::array_field(const char* name) const {
  return field(*this, name, &nlohmann::json::is_array, "an array");
}
const nlohmann::json& Message::object_field(const char* name) const {
  return field(*this, name, &nlohmann::json::is_object, "an object");
}
std::vector<std::string> Message::string_array_field(const char* name) const {
  std::vector<std::string> out;
  for (const auto& v : array_field(name)) {
    if (!v.is_string()) bad_field(*this, name, "an array of strings");
    out.push_back(v.get<std::string>());
  }
  return out;
}

nlohmann::json make_message(std::string_view type, nlohmann::json fields) {
  fields["v"] = kProtocolVersion;
  fields["type"] = std::string(type);
  return fields;
}

// Invalid UTF-8 (a quoted value cut short in an error message) becomes U+FFFD instead of throwing.
std::string encode(const nlohmann::json& message) {
  return message.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

Message decode(std::string_view frame) {
  if (frame.size() > kMaxMessageBytes)
    throw util::InputError("message too large", {"message", "", std::to_string(frame.size()) + " bytes", "at most 64 MiB"});
  nlohmann::json j = parse_json(frame, {"message", "one JSON object"});
  if (!j.is_object()) throw util::InputError("message is not a JSON object", {"message", "", j.type_name(), "an object"});
  const auto v = j.find("v");
  if (v == j.end() || !v->is_number_integer() || v->get<std::int64_t>() != kProtocolVersion)
    throw util::InputError("wrong protocol version", {"message", "/v", v == j.end() ? "nothing" : detail::show(*v),
                                                       std::to_string(kProtocolVersion)});
  const auto t = j.find("type");
  if (t == j.end() || !t->is_string()) throw util::InputError("message without a type", {"message", "/type", "", "a string"});
  Message m;
  m.type = t->get<std::string>();
  m.body = std::move(j);
  return m;
}

}  // namespace sprout::protocol

#include "sprout/protocol/json_text.hpp"

#include <algorithm>
#include <set>
#include <vector>

#include "sprout/protocol/json_read.hpp"
#include "sprout/util/error.hpp"

namespace sprout::protocol {
namespace {

using nlohmann::json;

// "line L, column C" of a byte offset (both from 1).
std::string line_and_column(std::string_view text, std::size_t offset) {
  offset = std::min(offset, text.size());
  std::size_t line = 1, column = 1;
  for (std::size_t i = 0; i < offset; ++i) {
    if (text[i] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
  return "line " + std::to_string(line) + ", column " + std::to_string(column);
}

// nlohmann's message without its "[json.exception.parse_error.101] parse error at line 1, column 2: " prefix.
std::string description(const nlohmann::detail::exception& e) {
  std::string text = e.what();
  if (const auto bracket = text.find("] "); bracket != std::string::npos) text.erase(0, bracket + 2);
  if (text.rfind("parse error", 0) == 0)
    if (const auto colon = text.find(": "); colon != std::string::npos) text.erase(0, colon + 2);
  return util::shorten(text);
}

// nlohmann's DOM builder, checking on the way in what it does not: the depth and keys used twice. It knows where
// it is (the JSON pointer of the current value) so that a duplicate key is named with its path.
class BoundedDom {
 public:
  BoundedDom(json& root, std::string_view text, const JsonInput& input) : dom_(root), text_(text), input_(input) {}

  bool null() { return element() && dom_.null(); }
  bool boolean(bool b) { return element() && dom_.boolean(b); }
  bool number_integer(json::number_integer_t n) { return element() && dom_.number_integer(n); }
  bool number_unsigned(json::number_unsigned_t n) { return element() && dom_.number_unsigned(n); }
  bool number_float(json::number_float_t x, const json::string_t& s) { return element() && dom_.number_float(x, s); }
  bool string(json::string_t& s) { return element() && dom_.string(s); }
  bool binary(json::binary_t& b) { return element() && dom_.binary(b); }
  bool start_object(std::size_t n) { return open(false) && dom_.start_object(n); }
  bool start_array(std::size_t n) { return open(true) && dom_.start_array(n); }
  bool end_object() { return close() && dom_.end_object(); }
  bool end_array() { return close() && dom_.end_array(); }

  bool key(json::string_t& k) {
    Scope& s = scopes_.back();
    if (!s.keys.insert(k).second)
      throw util::InputError("duplicate key \"" + util::shorten(k) + "\"",
                             {input_.source, (where() / k).path, "", "each key at most once in an object"});
    s.key = k;
    return dom_.key(k);
  }

  bool parse_error(std::size_t position, const std::string& token, const nlohmann::detail::exception& e) {
    const std::string at = line_and_column(text_, position - std::min(position, token.size()));  // the token's start
    if (e.id == 406)  // a number past the range of a double, such as 1e999
      throw util::InputError("number out of range at " + at,
                             {input_.source, "", token, "a number a double can hold (magnitude below 1.8e308)"});
    throw util::InputError("not valid JSON at " + at + ": " + description(e), {input_.source, "", "", input_.expected});
  }

 private:
  struct Scope {
    bool array = false;
    std::size_t elements = 0;   // in an array: elements seen so far
    std::string key;            // in an object: the current key
    std::set<std::string> keys;  // in an object: the keys seen so far
  };

  // Counts a value in the array it belongs to.
  bool element() {
    if (!scopes_.empty() && scopes_.back().array) ++scopes_.back().elements;
    return true;
  }
  bool open(bool array) {
    element();
    if (scopes_.size() >= static_cast<std::size_t>(kMaxJsonDepth))
      throw util::InputError("nested deeper than " + std::to_string(kMaxJsonDepth) + " levels",
                             {input_.source, "", "", "at most " + std::to_string(kMaxJsonDepth) +
                                                         " arrays and objects inside one another"});
    scopes_.push_back({array});
    return true;
  }
  bool close() {
    scopes_.pop_back();
    return true;
  }
  // The JSON pointer of the innermost open array or object.
  detail::Where where() const {
    detail::Where w{&input_.source, ""};
    for (std::size_t i = 0; i + 1 < scopes_.size(); ++i)
      w = scopes_[i].array ? w / (scopes_[i].elements - 1) : w / scopes_[i].key;
    return w;
  }

  nlohmann::detail::json_sax_dom_parser<json> dom_;
  std::string_view text_;
  const JsonInput& input_;
  std::vector<Scope> scopes_;
};

}  // namespace

json parse_json(std::string_view text, const JsonInput& input) {
  json root;
  BoundedDom dom(root, text, input);
  json::sax_parse(text, &dom, json::input_format_t::json, /*strict=*/true, input.comments);
  return root;
}

}  // namespace sprout::protocol

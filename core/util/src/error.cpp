#include "sprout/util/error.hpp"

namespace sprout::util {

std::string_view utf8_prefix(std::string_view text, std::size_t limit) {
  if (text.size() <= limit) return text;
  while (limit > 0 && (static_cast<unsigned char>(text[limit]) & 0xC0) == 0x80) --limit;  // a continuation byte
  return text.substr(0, limit);
}

std::string shorten(std::string_view text, std::size_t limit) {
  if (text.size() <= limit) return std::string(text);
  return std::string(utf8_prefix(text, limit > 3 ? limit - 3 : 0)) + "...";
}

std::string format_error(const std::string& message, const ErrorContext& c) {
  std::string out;
  if (!c.file.empty()) out += c.file + ": ";
  if (!c.path.empty()) out += shorten(c.path) + ": ";
  out += message;
  if (!c.value.empty() || !c.expected.empty()) {
    out += " (";
    if (!c.value.empty()) out += "got " + shorten(c.value);
    if (!c.value.empty() && !c.expected.empty()) out += ", ";
    if (!c.expected.empty()) out += "expected " + c.expected;
    out += ")";
  }
  return out;
}

Error::Error(const std::string& message, ErrorContext context)
    : std::runtime_error(format_error(message, context)), message_(message), context_(std::move(context)) {}

}  // namespace sprout::util

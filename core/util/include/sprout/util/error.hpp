#pragma once
// Errors with context: every error that reaches a user names where it happened (file, JSON path),
// the offending value and what was expected.
#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>

namespace sprout::util {

// Where an error happened and why. Any field may be empty.
struct ErrorContext {
  std::string file;      // the file (or message source) being read
  std::string path;      // JSON path inside it, e.g. "/algorithm/params/tau"
  std::string value;     // the offending value, as text
  std::string expected;  // what was expected instead
};

// The project's error type: a message plus its context. what() gives one readable line.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message, ErrorContext context = {});
  const ErrorContext& context() const noexcept { return context_; }
  const std::string& message() const noexcept { return message_; }

 private:
  std::string message_;
  ErrorContext context_;
};

// An invalid input (config, job spec, sweep file, message field): rejected at the edge.
class InputError : public Error {
 public:
  using Error::Error;
};

// Error messages quote input, and input can be any size: what they quote is cut to this many characters.
inline constexpr std::size_t kMaxQuoted = 200;
// `text` cut to at most `limit` bytes, the cut marked with "..." and never inside a UTF-8 character.
std::string shorten(std::string_view text, std::size_t limit = kMaxQuoted);
// The longest prefix of `text` of at most `limit` bytes that does not end inside a UTF-8 character: a JSON string
// cut inside one cannot be written as JSON.
std::string_view utf8_prefix(std::string_view text, std::size_t limit);

// Formats "file: path: message (got VALUE, expected EXPECTED)" from the parts that are present; the path and the
// value shortened.
std::string format_error(const std::string& message, const ErrorContext& context);

}  // namespace sprout::util

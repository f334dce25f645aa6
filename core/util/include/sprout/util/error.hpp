#pragma once
// Errors with context: every error that reaches a user names where it happened (file, JSON path),
// the offending value and what was expected.
#include <stdexcept>
#include <string>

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

// Formats "file: path: message (got VALUE, expected EXPECTED)" from the parts that are present.
std::string format_error(const std::string& message, const ErrorContext& context);

}  // namespace sprout::util

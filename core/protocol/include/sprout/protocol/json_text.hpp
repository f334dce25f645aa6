#pragma once
// JSON text from outside the process (sweep files, job specs, results, wire messages, a runner's output lines),
// parsed with the bounds every reader needs: at most kMaxJsonDepth levels of nesting (anything recursive that
// walks a deeper value, such as dump(), could exhaust the stack), each key at most once per object, and numbers a
// double can hold. Every violation is a util::InputError naming the source and where in it.
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace sprout::protocol {

// Far deeper than any document Sprout reads (a sweep file is about 8 levels) and far shallower than the stack.
inline constexpr int kMaxJsonDepth = 100;

struct JsonInput {
  std::string source;                        // the file or message name, first in every error
  std::string expected = "a JSON document";  // what the text should be, for the errors
  bool comments = false;                     // allow // and /* */ comments (sweep files)
};

// Parses `text`. Throws util::InputError: "not valid JSON at line L, column C: ..." (a number out of range such
// as 1e999 included), "nested deeper than 100 levels", or "duplicate key" at the key's JSON pointer.
nlohmann::json parse_json(std::string_view text, const JsonInput& input);

}  // namespace sprout::protocol

// Error messages with context (error.hpp).
#include <catch2/catch.hpp>

#include "sprout/util/error.hpp"

using sprout::util::ErrorContext;
using sprout::util::format_error;

TEST_CASE("format_error joins the parts that are present", "[util]") {
  CHECK(format_error("value out of range", {"sweeps/a.json", "/algorithm/params/tau", "2", "a number in (0, 1]"}) ==
        "sweeps/a.json: /algorithm/params/tau: value out of range (got 2, expected a number in (0, 1])");
  CHECK(format_error("boom", {}) == "boom");
  CHECK(format_error("boom", {"f.json", "", "", ""}) == "f.json: boom");
  CHECK(format_error("boom", {"", "/x", "", ""}) == "/x: boom");
  CHECK(format_error("boom", {"", "", "3", ""}) == "boom (got 3)");
  CHECK(format_error("boom", {"", "", "", "an integer"}) == "boom (expected an integer)");
}

TEST_CASE("InputError keeps its message and context", "[util]") {
  const sprout::util::InputError e("missing key", ErrorContext{"job.json", "/seed", "", "a value"});
  CHECK(std::string(e.what()) == "job.json: /seed: missing key (expected a value)");
  CHECK(e.message() == "missing key");
  CHECK(e.context().path == "/seed");
  const sprout::util::Error& base = e;  // an InputError is an Error
  CHECK(base.context().file == "job.json");
}

TEST_CASE("errors quote at most 200 characters of a value or a path", "[util]") {
  const std::string huge(1 << 20, 'x');
  const std::string text = format_error("bad value", {"f.json", "/" + huge, huge, "something small"});
  CHECK(text.size() < 500);
  CHECK(text.find("...") != std::string::npos);
  CHECK(text.find("expected something small") != std::string::npos);
  CHECK(sprout::util::shorten("short") == "short");
  CHECK(sprout::util::shorten(huge).size() == sprout::util::kMaxQuoted);
}

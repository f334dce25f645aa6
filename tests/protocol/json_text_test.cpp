// Reading JSON text from outside: depth, duplicate keys and numbers out of range are input errors that name the
// source and where, for every reader (parse_json, job specs, wire messages), and an error never quotes a bad value
// whole.
#include <catch2/catch.hpp>

#include <functional>

#include "sprout/protocol/json_read.hpp"
#include "sprout/protocol/json_text.hpp"
#include "sprout/protocol/messages.hpp"
#include "sprout/util/error.hpp"

using nlohmann::json;
using namespace sprout::protocol;
using sprout::util::InputError;

namespace {
std::string nested(int depth) { return std::string(depth, '[') + std::string(depth, ']'); }

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}
}  // namespace

TEST_CASE("parse_json takes 100 levels of nesting and refuses 101 and 100000 with the limit", "[protocol][input]") {
  CHECK(parse_json(nested(kMaxJsonDepth), {"f.json"}).is_array());
  for (const int depth : {kMaxJsonDepth + 1, 100000}) {
    const std::string e = error_of([&] { parse_json(nested(depth), {"f.json"}); });
    CHECK_THAT(e, Catch::StartsWith("f.json: nested deeper than 100 levels"));
  }
}

TEST_CASE("parse_json names a key given twice with its JSON pointer", "[protocol][input]") {
  CHECK(error_of([] { parse_json(R"({"a": [1, {"b": 2, "b": 3}]})", {"f.json"}); }) ==
        "f.json: /a/1/b: duplicate key \"b\" (expected each key at most once in an object)");
  CHECK(error_of([] { parse_json(R"({"a/b": {"x": 1}, "c": 0, "c": 1})", {"f.json"}); }).find("f.json: /c: duplicate") == 0);
  CHECK(parse_json(R"({"a": {"k": 1}, "b": {"k": 2}})", {"f.json"})["b"]["k"] == 2);  // the same key in two objects
}

TEST_CASE("parse_json: 1e999 and syntax errors give the line and column", "[protocol][input]") {
  CHECK(error_of([] { parse_json("{\n \"x\": 1e999}", {"f.json"}); }) ==
        "f.json: number out of range at line 2, column 7 (got 1e999, expected a number a double can hold "
        "(magnitude below 1.8e308))");
  CHECK_THAT(error_of([] { parse_json("{\"x\": tru}", {"f.json", "a JSON object"}); }),
             Catch::StartsWith("f.json: not valid JSON at line 1, column ") && Catch::EndsWith("(expected a JSON object)"));
  CHECK(parse_json("// c\n{\"x\": 1 /* c */}", {"f.json", "", true})["x"] == 1);
  CHECK_THROWS_AS(parse_json("// c\n{}", {"f.json"}), InputError);
}

TEST_CASE("wire messages: deep, duplicated or overflowing JSON is an InputError naming the message", "[protocol][input]") {
  const std::string head = R"({"v": 1, "type": "READY", "info": )";
  CHECK_THAT(error_of([&] { decode(head + nested(100000) + "}"); }), Catch::Contains("message: nested deeper than 100"));
  CHECK_THAT(error_of([&] { decode(R"({"v": 1, "type": "BYE", "type": "READY"})"); }),
             Catch::Contains("message: /type: duplicate key"));
  CHECK_THAT(error_of([&] { decode(head + "1e999}"); }), Catch::Contains("message: number out of range"));
}

TEST_CASE("errors quote a bad value in at most 80 characters, however big or deep it is", "[protocol][input]") {
  json deep = json::array();
  for (int i = 0; i < 100000; ++i) {  // built in memory: no parse bound
    json outer = json::array();
    outer.push_back(std::move(deep));
    deep = std::move(outer);
  }
  CHECK(detail::show(deep).size() <= 80);
  CHECK(detail::show(json(std::string(8 << 20, 'x'))).size() <= 80);
  CHECK(detail::show(json{{"a", 1}}) == R"({"a":1})");
  const Message m = decode(R"({"v": 1, "type": "HEARTBEAT", "worker_id": )" + nested(99) + "}");
  CHECK(error_of([&] { (void)m.string_field("worker_id"); }).size() < 300);
}

// The canonical text of JSON values: nlohmann's dump with shortest round-trip reals (canonical_dump).
#include <catch2/catch.hpp>

#include <cstdlib>
#include <cstring>

#include "sprout/protocol/job_json.hpp"
#include "sprout/util/rng.hpp"

using nlohmann::json;
using sprout::protocol::canonical_dump;

namespace {
std::size_t digit_count(const std::string& text) {
  std::string digits;
  for (char c : text.substr(0, text.find('e')))
    if (c >= '0' && c <= '9') digits += c;
  const auto first = digits.find_first_not_of('0');
  if (first == std::string::npos) return 1;
  digits = digits.substr(first);
  return digits.find_last_not_of('0') + 1;
}
}  // namespace

TEST_CASE("canonical reals: the layout of nlohmann's dump", "[protocol]") {
  const std::pair<double, const char*> cases[] = {
      {1.0, "1.0"},        {0.0, "0.0"},          {-0.0, "-0.0"},         {0.001, "0.001"},
      {1e-4, "0.0001"},    {1e-5, "1e-05"},       {2.5e-7, "2.5e-07"},    {0.995, "0.995"},
      {-1.0, "-1.0"},      {123.456, "123.456"},  {1e14, "100000000000000.0"}, {1e15, "1e+15"},
      {1.5e300, "1.5e+300"}, {5e-324, "5e-324"},  {0.1 + 0.2, "0.30000000000000004"}, {1e6, "1000000.0"},
      {9.10288538e-13, "9.10288538e-13"},  // nlohmann's Grisu2 prints 9.102885380000001e-13
      {7.93588979961e17, "7.93588979961e+17"},
  };
  for (const auto& [x, text] : cases) CHECK(canonical_dump(json(x)) == text);
  CHECK(json(9.10288538e-13).dump() == "9.102885380000001e-13");  // why canonical_dump exists
}

TEST_CASE("canonical reals round-trip and equal nlohmann's dump unless shorter", "[protocol]") {
  sprout::util::Rng rng(11);
  int differ = 0;
  for (int i = 0; i < 200000; ++i) {
    std::uint64_t bits = rng.next_u64();
    double x;
    std::memcpy(&x, &bits, sizeof x);
    if (!std::isfinite(x)) continue;
    if (i % 2) x = std::ldexp(rng.uniform(), static_cast<int>(rng.below(60)) - 30);  // typical magnitudes too
    const std::string ours = canonical_dump(json(x)), theirs = json(x).dump();
    REQUIRE(std::strtod(ours.c_str(), nullptr) == x);
    REQUIRE(json::parse(ours).get<double>() == x);
    if (ours != theirs) {  // Grisu2 gave more digits, or as many but farther from x
      ++differ;
      REQUIRE(std::strtod(theirs.c_str(), nullptr) == x);
      REQUIRE(digit_count(ours) <= digit_count(theirs));
    }
  }
  CHECK(differ < 2000);  // about 0.1-1% of doubles
}

TEST_CASE("canonical text of structures is nlohmann's compact dump", "[protocol]") {
  const json j = json::parse(R"({"b": [1, -2, true, null, "x\"y\n"], "a": {"z": 18446744073709551615, "c": 0.5}})");
  CHECK(canonical_dump(j) == j.dump());
  CHECK(canonical_dump(j) == R"({"a":{"c":0.5,"z":18446744073709551615},"b":[1,-2,true,null,"x\"y\n"]})");
  CHECK_THROWS(canonical_dump(json(std::nan(""))));
}

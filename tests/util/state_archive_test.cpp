// util/state_archive: typed named fields round-trip bit for bit, a reader checks each field's type and name, and a
// state file that is truncated, corrupt, of another format or not a state file is rejected naming the file.
#include <unistd.h>

#include <catch2/catch.hpp>

#include <bit>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include "sprout/util/error.hpp"
#include "sprout/util/files.hpp"
#include "sprout/util/state_archive.hpp"
#include "../temp_dir.hpp"

namespace fs = std::filesystem;
using namespace sprout;

namespace {
using Dir = sprout::testing::TempDir;

util::StateWriter sample() {
  util::StateWriter w;
  w.u64("count", 0xfedcba9876543210ULL);
  w.begin("outer");
  w.i64("negative", -42);
  w.f64("nan", std::numeric_limits<double>::quiet_NaN());
  w.f64("minus_zero", -0.0);
  w.begin("inner");
  w.flag("yes", true);
  w.str("text", std::string("a\0b", 3));
  w.reals<double>("doubles", std::vector<double>{1.0 / 3.0, -std::numeric_limits<double>::infinity(), 5e-324});
  w.reals<float>("floats", std::vector<float>{0.1f, -2.5f});
  w.end();
  w.end();
  return w;
}

std::string bytes_of(const std::string& path) { return util::read_text_file(path, "the file"); }
void write_bytes(const std::string& path, const std::string& bytes) { std::ofstream(path, std::ios::binary) << bytes; }
}  // namespace

TEST_CASE("a state file round-trips every field type bit for bit", "[util]") {
  Dir d;
  util::write_state_file(d.file("s.state"), sample());
  util::StateReader r = util::read_state_file(d.file("s.state"));
  CHECK(r.u64("count") == 0xfedcba9876543210ULL);
  r.begin("outer");
  CHECK(r.i64("negative") == -42);
  CHECK(std::isnan(r.f64("nan")));
  CHECK(std::bit_cast<std::uint64_t>(r.f64("minus_zero")) == std::bit_cast<std::uint64_t>(-0.0));
  r.begin("inner");
  CHECK(r.flag("yes"));
  CHECK(r.str("text") == std::string("a\0b", 3));
  const auto doubles = r.reals<double>("doubles");
  REQUIRE(doubles.size() == 3);
  CHECK(doubles[0] == 1.0 / 3.0);
  CHECK(doubles[1] == -std::numeric_limits<double>::infinity());
  CHECK(doubles[2] == 5e-324);
  std::vector<float> floats(2);
  r.reals<float>("floats", floats);
  CHECK(floats == std::vector<float>{0.1f, -2.5f});
  r.end();
  r.end();
  r.finish();
}

TEST_CASE("the state file checksum is CRC-32C", "[util]") {
  CHECK(util::crc32c("123456789") == 0xE3069283u);
  CHECK(util::crc32c("") == 0u);
  const std::string long_text(1000, 'x');
  CHECK(util::crc32c(long_text) != util::crc32c(long_text.substr(1)));
}

TEST_CASE("a state reader names the field path where the file differs from what is read", "[util]") {
  util::StateReader r(std::string(sample().payload()), "x.state");
  r.u64("count");
  r.begin("outer");
  CHECK_THROWS_WITH(r.u64("negative"), Catch::Contains("x.state") && Catch::Contains("/outer/") &&
                                           Catch::Contains("i64 'negative'") && Catch::Contains("u64 'negative'"));
  util::StateReader sized(std::string(sample().payload()), "x.state");
  sized.u64("count");
  sized.begin("outer");
  sized.i64("negative");
  sized.f64("nan");
  sized.f64("minus_zero");
  sized.begin("inner");
  sized.flag("yes");
  sized.str("text");
  std::vector<double> two(2);
  CHECK_THROWS_WITH(sized.reals<double>("doubles", two), Catch::Contains("3 values") && Catch::Contains("another size"));
  util::StateReader early(std::string(sample().payload()), "x.state");
  early.u64("count");
  CHECK_THROWS_WITH(early.finish(), Catch::Contains("unread bytes"));
}

TEST_CASE("a truncated, corrupt, foreign or newer state file is rejected naming the file", "[util]") {
  Dir d;
  const std::string path = d.file("s.state");
  util::write_state_file(path, sample());
  const std::string good = bytes_of(path);
  const auto rejected = [&](const std::string& bytes, const std::string& why) {
    write_bytes(path, bytes);
    INFO(why);
    CHECK_THROWS_AS(util::read_state_file(path), util::InputError);
    CHECK_THROWS_WITH(util::read_state_file(path), Catch::Contains(path) && Catch::Contains(why));
  };
  rejected(good.substr(0, good.size() - 1), "truncated");
  rejected(good.substr(0, good.size() / 2), "truncated");
  rejected(good.substr(0, 10), "not a Sprout state file");
  rejected("", "not a Sprout state file");
  rejected(good + "x", "trailing bytes");
  std::string flipped = good;
  flipped[40] = static_cast<char>(flipped[40] ^ 1);
  rejected(flipped, "corrupt");
  std::string foreign = good;
  foreign[0] = 'X';
  rejected(foreign, "not a Sprout state file");
  std::string newer = good;
  newer[8] = static_cast<char>(util::kStateFormatVersion + 1);
  rejected(newer, "format version");
  CHECK_THROWS_WITH(util::read_state_file(d.file("missing.state")), Catch::Contains("missing.state"));
}

// ctest sees each Catch test case through catch_discover_tests, which passes the name as a test spec: a ';'
// splits it into a CMake list and '[' ']' read as tags, so such a test would silently not run as named.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <regex>
#include <string>

TEST_CASE("no test case name holds a semicolon or a bracket", "[build]") {
  const std::regex test_case(R"(TEST_CASE\(\s*"([^"]*)\")");
  int names = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(std::string(SPROUT_SOURCE_DIR) + "/tests")) {
    if (entry.path().extension() != ".cpp") continue;
    std::ifstream in(entry.path());
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    for (std::sregex_iterator it(text.begin(), text.end(), test_case), end; it != end; ++it) {
      const std::string name = (*it)[1];
      ++names;
      INFO(entry.path().string() << ": " << name);
      CHECK(name.find_first_of(";[]") == std::string::npos);
    }
  }
  CHECK(names > 100);
}

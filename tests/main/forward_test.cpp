// `sprout env ...` forwards to sprout-worker (sprout links no ODE).
#include <catch2/catch.hpp>

#include <cstdio>
#include <string>

#include <nlohmann/json.hpp>

TEST_CASE("sprout env info forwards to sprout-worker", "[cli]") {
  const std::string command = std::string(SPROUT_CLI_EXE) + " env info half_cheetah --json";
  FILE* pipe = ::popen(command.c_str(), "r");
  REQUIRE(pipe != nullptr);
  std::string out;
  char buffer[4096];
  while (std::size_t n = std::fread(buffer, 1, sizeof buffer, pipe)) out.append(buffer, n);
  CHECK(::pclose(pipe) == 0);
  const auto info = nlohmann::json::parse(out);
  CHECK(info["obs_dim"] == 18);
  CHECK(info["action_dim"] == 6);
}

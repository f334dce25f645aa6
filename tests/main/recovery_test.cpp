// The recovery story of docs/operations.md, for real: a coordinator lost with its disk is replaced, on another
// port, by one started from the last `sprout db snapshot` (taken while serving), and the sweep completes; the
// lost database's surviving copy and the new one are merged with each job once.
#include <catch2/catch.hpp>

#include "fixtures/cli_fixture.hpp"

using namespace sprout::cluster_test;

namespace {
constexpr const char* kResults = "SELECT COUNT(*) FROM results";
}

TEST_CASE("a coordinator lost with its disk: a new one from the last snapshot on another port completes the sweep",
          "[cluster][recovery]") {
  Cluster first, second;
  first.submit(dummy_sweep("lost", 16, 100));  // 16 jobs of 0.5 s
  first.start_coordinator();
  first.start_worker("node-a", 2);
  REQUIRE(eventually([&] { return first.count(kResults) >= 4; }, 30s));
  // The periodic snapshot, taken while the coordinator serves.
  REQUIRE(cli(first, {"db", "snapshot", "--db", first.db(), second.db(), "--force"}).code == 0);
  const std::int64_t in_snapshot = second.count(kResults);
  CHECK(in_snapshot >= 4);
  // The node dies with the coordinator and its disk; a new coordinator starts elsewhere from the snapshot.
  first.coordinator().kill(SIGKILL);
  std::this_thread::sleep_for(500ms);
  second.start_coordinator();
  REQUIRE(!second.endpoint().empty());
  CHECK(second.endpoint() != first.endpoint());
  second.start_worker("node-b", 2);
  REQUIRE(eventually([&] { return second.finished("lost"); }, 60s));
  CHECK(second.count(kResults) == 16);
  CHECK(second.count("SELECT COUNT(*) FROM jobs WHERE state = 'done'") == 16);
  CHECK(second.count("SELECT COUNT(*) FROM curves") == 16 * 5);

  // The old disk came back after all: merging it into the new database adds nothing twice.
  const Output merge = cli(second, {"db", "merge", "--db", second.db(), first.db(), "--json"});
  INFO(merge.err);
  REQUIRE(merge.code == 0);
  CHECK(second.count(kResults) == 16);
  CHECK(second.count("SELECT COUNT(*) FROM curves") == 16 * 5);
  // And the other way round: the old database gets what it missed, each job once.
  REQUIRE(cli(first, {"db", "merge", "--db", first.db(), second.db()}).code == 0);
  CHECK(first.count(kResults) == 16);
  CHECK(first.count("SELECT COUNT(*) FROM jobs") == 16);
  CHECK(first.count("SELECT COUNT(*) FROM curves") == 16 * 5);
}

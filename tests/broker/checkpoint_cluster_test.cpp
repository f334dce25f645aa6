// Checkpoints across real processes (PROTOCOL.md 3.7): `sprout serve`, `sprout-worker connect --checkpoint-dir`
// over TCP on loopback, a real SQLite file. A job whose worker is killed or stopped continues elsewhere from its
// last checkpoint, and its curves equal those of an uninterrupted run.
#include <catch2/catch.hpp>

#include "fixtures/cluster_fixture.hpp"
#include "sprout/protocol/result_json.hpp"

using namespace sprout::cluster_test;

namespace {

constexpr int kEpisodes = 40;

// One dummy job of kEpisodes learning episodes of about 100 ms each.
nlohmann::json slow_job(const std::string& name) { return dummy_sweep(name, 1, 100, kEpisodes); }

std::vector<std::string> checkpoint_options(const std::string& dir) {
  return {"--checkpoint-dir", dir, "--checkpoint-every", "5"};
}

// The stored learning returns of the sweep's one job, in episode order.
std::vector<double> stored_returns(const Cluster& c) {
  auto store = sprout::store::Store::open_read_only(c.db());
  auto q = store.database().query(
      "SELECT train_return FROM curves WHERE train_return IS NOT NULL ORDER BY episode, test_index");
  std::vector<double> out;
  while (q->step()) out.push_back(q->column_double(0));
  return out;
}

std::string stored_text(const Cluster& c, const std::string& sql) {
  auto store = sprout::store::Store::open_read_only(c.db());
  auto q = store.database().query(sql);
  return q->step() ? q->column_text(0) : "";
}

// The learning returns of the same job run from start to end with `sprout-worker run`.
std::vector<double> uninterrupted_returns(const Cluster& c) {
  const std::string job = c.file("job.json"), out = c.file("uninterrupted.json");
  std::ofstream(job) << stored_text(c, "SELECT spec FROM jobs");
  Process run({SPROUT_WORKER_EXE, "run", job, "--out", out, "--quiet"}, c.file("uninterrupted.log"));
  REQUIRE(run.wait_exit(60s) == 0);
  const auto result = sprout::protocol::parse_job_result(nlohmann::json::parse(slurp(out)), out);
  CHECK(result.resumed_from.empty());
  std::vector<double> returns;
  for (const auto& e : result.learning) returns.push_back(e.return_);
  return returns;
}

std::int64_t checkpoint_episode(const Cluster& c) { return c.count("SELECT COALESCE(MAX(episode), 0) FROM checkpoints"); }

}  // namespace

TEST_CASE("kill -9 of a worker with checkpoints: the job continues elsewhere from its checkpoint, as if uninterrupted",
          "[cluster]") {
  Cluster c;
  const std::string dir = c.file("checkpoints");
  c.submit(slow_job("resumed"));
  c.start_coordinator();
  Process& doomed = c.start_worker("doomed", 1, checkpoint_options(dir));
  REQUIRE(eventually([&] { return checkpoint_episode(c) >= 10; }, 20s));
  doomed.kill(SIGKILL);
  const std::int64_t saved = checkpoint_episode(c);
  CHECK(fs::exists(fs::path(dir) / (stored_text(c, "SELECT id FROM jobs") + ".state")));
  c.start_worker("rescuer", 1, checkpoint_options(dir));
  REQUIRE(eventually([&] { return c.finished("resumed"); }, 30s));
  CHECK(c.count("SELECT COUNT(*) FROM results") == 1);
  // It continued from the checkpoint the coordinator had last heard of (or a later one the killed worker wrote
  // after its last heartbeat), not from episode 0.
  const auto resumed = nlohmann::json::parse(stored_text(c, "SELECT resumed_from FROM results"));
  REQUIRE(resumed.size() == 1);
  CHECK(resumed[0].get<std::int64_t>() >= saved);
  CHECK(resumed[0].get<std::int64_t>() < kEpisodes);
  CHECK(stored_returns(c) == uninterrupted_returns(c));
  // A user sees where it continued: `sprout query seeds` lists it.
  Process query({SPROUT_CLI_EXE, "query", "--db", c.db(), "--json", "seeds", "--sweep", "resumed"}, c.file("query.log"));
  REQUIRE(query.wait_exit(30s) == 0);
  CHECK_THAT(query.log(), Catch::Contains("\"resumed_from\":\"" + resumed.dump() + "\""));
  // Finished: the coordinator forgot the checkpoint and the worker removed its file.
  CHECK(c.count("SELECT COUNT(*) FROM checkpoints") == 0);
  CHECK(eventually([&] { return fs::is_empty(dir); }, 5s));
}

TEST_CASE("SIGTERM of a worker with checkpoints: the job is handed back and continues from its checkpoint, uncharged",
          "[cluster]") {
  Cluster c;
  const std::string dir = c.file("checkpoints");
  c.submit(slow_job("handed-back"));
  c.start_coordinator();
  Process& leaving = c.start_worker("leaving", 1, checkpoint_options(dir));
  REQUIRE(eventually([&] { return checkpoint_episode(c) >= 5; }, 20s));
  leaving.kill(SIGTERM);
  CHECK(leaving.wait_exit(5s) >= 0);
  c.start_worker("next", 1, checkpoint_options(dir));
  REQUIRE(eventually([&] { return c.finished("handed-back"); }, 30s));
  CHECK(c.count("SELECT attempts FROM jobs") == 0);
  const auto resumed = nlohmann::json::parse(stored_text(c, "SELECT resumed_from FROM results"));
  REQUIRE(resumed.size() == 1);
  CHECK(resumed[0].get<std::int64_t>() >= 5);
  CHECK(stored_returns(c) == uninterrupted_returns(c));
}

TEST_CASE("a worker without the checkpoint's file starts the job from episode 0 and the result is the same",
          "[cluster]") {
  Cluster c;
  c.submit(slow_job("elsewhere"));
  c.start_coordinator();
  Process& doomed = c.start_worker("doomed", 1, checkpoint_options(c.file("node-a")));
  REQUIRE(eventually([&] { return checkpoint_episode(c) >= 5; }, 20s));
  doomed.kill(SIGKILL);
  fs::remove_all(c.file("node-a"));  // another node's disk: out of reach
  c.start_worker("rescuer", 1, checkpoint_options(c.file("node-b")));
  REQUIRE(eventually([&] { return c.finished("elsewhere"); }, 40s));
  CHECK(stored_text(c, "SELECT COALESCE(resumed_from, 'none') FROM results") == "none");
  CHECK(stored_returns(c) == uninterrupted_returns(c));
}

// A successive-halving search's decisions from a real store (search::advance_search): the best configuration's
// seeds go on to the next rung with its budget and their checkpoints; deciding again changes nothing (a restarted
// coordinator makes the same decisions); the last rung keeps no state.
#include <catch2/catch.hpp>

#include <chrono>

#include "sprout/broker/broker.hpp"
#include "sprout/search/search.hpp"
#include "sprout/ingest/sweep_store.hpp"
#include "sprout/protocol/job_json.hpp"
#include "sprout/sweep/sweep.hpp"
#include "fixtures/store_fixture.hpp"

using namespace sprout;

namespace {

// Three configurations (the dummy agent's sleep_ms 1, 2, 3) x 2 seeds, rungs of 2, 4 and 8 episodes.
const char* kSearch = R"({"name": "search", "base": {"env": {"name": "dummy"}, "algorithm": {"name": "dummy"},
  "budget": {"learning_episodes": 8, "test_episodes": 1}}, "seeds": 2,
  "grid": [{"name": "race", "axes": {"algorithm.params.sleep_ms": [1, 2, 3]},
            "halving": {"rungs": [2, 4, 8], "keep": 0.34}}]})";

struct Job {
  std::string id;
  int sleep_ms, episodes, rung;
  bool keep_state;
};

std::vector<Job> jobs(store::Store& s) {
  auto q = s.database().query("SELECT id, spec, rung, keep_state FROM jobs ORDER BY key");
  std::vector<Job> out;
  while (q->step()) {
    const auto spec = nlohmann::json::parse(q->column_text(1));
    out.push_back({q->column_text(0), spec["algorithm"]["params"]["sleep_ms"].get<int>(),
                   spec["budget"]["learning_episodes"].get<int>(), static_cast<int>(q->column_int(2)),
                   q->column_int(3) != 0});
  }
  return out;
}

// Records a result for every job of `rung` without one; the configuration with sleep_ms 2 learns best.
void finish_rung(store::Store& s, int rung) {
  for (const auto& j : jobs(s))
    if (j.rung == rung)
      (void)s.record_result(testing::make_result(j.id, j.episodes, 1, j.sleep_ms == 2 ? 100.0 : 0.0), 1.0);
}

}  // namespace

TEST_CASE("a halving search admits its best configuration's seeds to the next rung, once, with their checkpoints",
          "[search]") {
  testing::TempDir dir;
  auto store = store::Store::open(dir.file("search.db"));
  const auto file = sweep::parse_sweep(nlohmann::json::parse(kSearch), "search.json");
  (void)ingest::store_sweep(store, file, kSearch, 1.0);
  const auto first = jobs(store);
  REQUIRE(first.size() == 6);
  for (const auto& j : first) {
    CHECK(j.episodes == 2);  // the first rung's budget, not the base's
    CHECK(j.rung == 0);
    CHECK(j.keep_state);
  }
  CHECK(search::advance_search(store, "search", 2.0) == 0);  // nothing completed yet

  finish_rung(store, 0);
  const auto best = std::find_if(first.begin(), first.end(), [](const Job& j) { return j.sleep_ms == 2; });
  store.record_checkpoint(best->id, {2, "/ck/" + best->id + ".state", 10, "w1"}, 3.0);
  CHECK(search::advance_search(store, "search", 4.0) == 2);  // floor(3 x 0.34) = 1 configuration, 2 seeds
  CHECK(search::advance_search(store, "search", 5.0) == 0);  // decided already
  auto now = jobs(store);
  REQUIRE(now.size() == 8);
  for (std::size_t i = 6; i < 8; ++i) {
    CHECK(now[i].sleep_ms == 2);
    CHECK(now[i].episodes == 4);
    CHECK(now[i].rung == 1);
    CHECK(now[i].keep_state);  // a rung follows
  }
  // The seed whose rung-0 job reported a final checkpoint continues from it.
  const auto continued = std::find_if(now.begin() + 6, now.end(), [&](const Job& j) {
    return store.checkpoint_of(j.id).has_value();
  });
  REQUIRE(continued != now.end());
  CHECK(store.checkpoint_of(continued->id)->path == "/ck/" + best->id + ".state");

  finish_rung(store, 1);
  // Rung 1 is closed (its one configuration completed it): the best goes on to the full budget, keeping no state.
  CHECK(search::advance_search(store, "search", 6.0) == 2);
  CHECK(search::advance_search(store, "search", 7.0) == 0);
  now = jobs(store);
  REQUIRE(now.size() == 10);
  for (std::size_t i = 8; i < 10; ++i) {
    CHECK(now[i].episodes == 8);
    CHECK(now[i].rung == 2);
    CHECK_FALSE(now[i].keep_state);
  }
}

TEST_CASE("a halving block with bad rungs, keep or score is refused naming the field", "[search]") {
  const auto with = [](const std::string& halving) {
    return nlohmann::json::parse(R"({"name": "s", "base": {"env": {"name": "dummy"}, "algorithm": {"name": "dummy"}},
      "grid": [{"name": "b", "halving": )" + halving + "}]}");
  };
  CHECK_THROWS_WITH(sweep::parse_sweep(with(R"({"rungs": [100]})"), "s.json"), Catch::Contains("/grid/0/halving/rungs"));
  CHECK_THROWS_WITH(sweep::parse_sweep(with(R"({"rungs": [100, 100]})"), "s.json"),
                    Catch::Contains("/grid/0/halving/rungs/1"));
  CHECK_THROWS_WITH(sweep::parse_sweep(with(R"({"rungs": [10, 20], "keep": 1.5})"), "s.json"),
                    Catch::Contains("/grid/0/halving/keep"));
  CHECK_THROWS_WITH(sweep::parse_sweep(with(R"({"rungs": [10, 20], "score": "best"})"), "s.json"),
                    Catch::Contains("/grid/0/halving/score"));
  CHECK_THROWS_WITH(sweep::parse_sweep(with(R"({"rungs": [10, 20], "eta": 3})"), "s.json"), Catch::Contains("eta"));
  CHECK_THROWS_WITH(sweep::parse_sweep(with(R"({"rungs": [10, 20], "metric": "median"})"), "s.json"),
                    Catch::Contains("/grid/0/halving/metric") && Catch::Contains("best, test, train"));
  CHECK(sweep::parse_sweep(with(R"({"rungs": [10, 20], "metric": "test"})"), "s.json").grid[0].halving->metric ==
        sweep::Metric::test);
  CHECK_THROWS_WITH(sweep::parse_sweep(with(R"({"rungs": [10, 20], "admit_ties": 1})"), "s.json"),
                    Catch::Contains("/grid/0/halving/admit_ties"));
  CHECK(sweep::parse_sweep(with(R"({"rungs": [10, 20], "admit_ties": true})"), "s.json").grid[0].halving->admit_ties);
}

TEST_CASE("a coordinator started on a search with undecided results decides at once", "[search]") {
  // The results of the first rung were stored, and the coordinator died before deciding: the next one decides.
  testing::TempDir dir;
  auto store = store::Store::open(dir.file("search.db"));
  const auto file = sweep::parse_sweep(nlohmann::json::parse(kSearch), "search.json");
  (void)ingest::store_sweep(store, file, kSearch, 1.0);
  finish_rung(store, 0);
  REQUIRE(jobs(store).size() == 6);
  broker::BrokerOptions options;
  options.endpoint = "tcp://127.0.0.1:*";
  options.heartbeat_ms = 100;
  broker::Broker coordinator(store, options);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (jobs(store).size() == 6 && std::chrono::steady_clock::now() < deadline)
    coordinator.step(std::chrono::milliseconds(50));
  const auto now = jobs(store);
  REQUIRE(now.size() == 8);
  CHECK(now[6].sleep_ms == 2);
  CHECK(now[7].sleep_ms == 2);
  CHECK(now[6].rung == 1);
}

TEST_CASE("with the coordinator's cache, standings equal a fresh reading, also after a retried job's new result",
          "[search]") {
  testing::TempDir dir;
  auto store = store::Store::open(dir.file("search.db"));
  (void)ingest::store_sweep(store, sweep::parse_sweep(nlohmann::json::parse(kSearch), "search.json"), kSearch, 1.0);
  // Rung 0 done; one seed of sleep_ms 3 diverged at its last episode.
  std::string diverged;
  for (const auto& j : jobs(store)) {
    auto r = testing::make_result(j.id, j.episodes, 1, j.sleep_ms == 2 ? 100.0 : 0.0);
    if (j.sleep_ms == 3 && diverged.empty()) {
      diverged = j.id;
      r.status = protocol::JobStatus::diverged;
      r.diverged_episode = j.episodes - 1;
      r.diverged_reason = "test";
    }
    (void)store.record_result(r, 1.0);
  }
  const auto scores = [&](search::SearchCache* cache) {
    std::map<std::string, std::pair<std::vector<double>, search::StandingState>> out;
    for (const auto& s : search::search_standings(store, "search", cache)) out[s.label] = {s.scores, s.state};
    return out;
  };
  search::SearchCache cache;
  const auto first = scores(&cache);
  CHECK(first == scores(nullptr));
  CHECK(cache.curves.size() == 6);
  CHECK(scores(&cache) == first);  // from the cache alone

  // The diverged job is retried and comes back best of all: the cache reads its new result.
  REQUIRE(store.retry_sweep("search", /*include_diverged=*/true, 2.0) == 1);
  auto again = testing::make_result(diverged, 2, 1, 1000.0);
  (void)store.record_result(again, 3.0);
  const auto after = scores(&cache);
  CHECK(after == scores(nullptr));
  CHECK(after != first);
  CHECK(search::advance_search(store, "search", 4.0, &cache) == 2);  // the retried configuration is the best now
  for (const auto& j : jobs(store))
    if (j.rung == 1) CHECK(j.sleep_ms == 3);
}

TEST_CASE("seeds per rung: a promoted configuration's new seeds start at episode 0 and its rung closes with them",
          "[search]") {
  // Seeds 7..10; the first rung runs 7 and 8, the later ones all four.
  const char* text = R"({"name": "grow", "base": {"env": {"name": "dummy"}, "algorithm": {"name": "dummy"},
    "budget": {"test_episodes": 1}}, "seeds": [7, 8, 9, 10],
    "grid": [{"name": "race", "axes": {"algorithm.params.sleep_ms": [1, 2, 3]},
              "halving": {"rungs": [2, 4, 8], "keep": 0.34, "seeds": [2, 4, 4]}}]})";
  testing::TempDir dir;
  auto store = store::Store::open(dir.file("grow.db"));
  (void)ingest::store_sweep(store, sweep::parse_sweep(nlohmann::json::parse(text), "grow.json"), text, 1.0);
  const auto seed_of = [&](const std::string& id) {
    auto q = store.database().query("SELECT spec FROM jobs WHERE id = ?1");
    q->bind(1, id);
    REQUIRE(q->step());
    return nlohmann::json::parse(q->column_text(0)).value("seed", 0);
  };
  const auto first = jobs(store);
  REQUIRE(first.size() == 6);  // 3 configurations x the first 2 seeds
  for (const auto& j : first) CHECK((seed_of(j.id) == 7 || seed_of(j.id) == 8));

  finish_rung(store, 0);
  for (const auto& j : first)
    if (j.sleep_ms == 2) store.record_checkpoint(j.id, {2, "/ck/" + j.id + ".state", 10, "w1"}, 3.0);
  CHECK(search::advance_search(store, "grow", 4.0) == 4);  // its 2 seeds continue, 2 more start
  CHECK(search::advance_search(store, "grow", 4.5) == 0);
  auto now = jobs(store);
  REQUIRE(now.size() == 10);
  std::vector<std::uint64_t> continued, fresh;
  for (std::size_t i = 6; i < now.size(); ++i) {
    CHECK(now[i].sleep_ms == 2);
    CHECK(now[i].episodes == 4);
    CHECK(now[i].rung == 1);
    CHECK(now[i].keep_state);
    (store.checkpoint_of(now[i].id) ? continued : fresh).push_back(seed_of(now[i].id));
  }
  std::sort(continued.begin(), continued.end());
  std::sort(fresh.begin(), fresh.end());
  CHECK(continued == std::vector<std::uint64_t>{7, 8});  // from their rung-0 checkpoints
  CHECK(fresh == std::vector<std::uint64_t>{9, 10});     // new seeds: no checkpoint, episode 0

  // The rung is complete only once all four seeds finished it: the two continued ones are not enough.
  for (const auto& j : now)
    if (j.rung == 1 && (seed_of(j.id) == 7 || seed_of(j.id) == 8))
      (void)store.record_result(testing::make_result(j.id, j.episodes, 1, 100.0), 5.0);
  CHECK(search::advance_search(store, "grow", 6.0) == 0);
  finish_rung(store, 1);
  CHECK(search::advance_search(store, "grow", 7.0) == 4);  // the full budget, on the same four seeds
  now = jobs(store);
  REQUIRE(now.size() == 14);
  for (std::size_t i = 10; i < now.size(); ++i) {
    CHECK(now[i].episodes == 8);
    CHECK_FALSE(now[i].keep_state);
  }
  const auto standings = search::search_standings(store, "grow");
  const auto top = std::find_if(standings.begin(), standings.end(), [](const auto& s) { return s.rung == 2; });
  REQUIRE(top != standings.end());
  CHECK(top->scores.size() == 2);
}

TEST_CASE("seed counts per rung that do not fit the rungs or the block's seeds are refused naming the field",
          "[search]") {
  const auto with = [](const std::string& seeds, const std::string& halving_seeds) {
    return nlohmann::json::parse(R"({"name": "s", "base": {"env": {"name": "dummy"}, "algorithm": {"name": "dummy"}},)" +
                                 seeds + R"("grid": [{"name": "b", "halving": {"rungs": [10, 20, 40], "seeds": )" +
                                 halving_seeds + "}}]}");
  };
  CHECK_THROWS_WITH(sweep::parse_sweep(with(R"("seeds": 4,)", "[2, 4]"), "s.json"),
                    Catch::Contains("/grid/0/halving/seeds") && Catch::Contains("3 counts"));
  CHECK_THROWS_WITH(sweep::parse_sweep(with(R"("seeds": 4,)", "[2, 1, 4]"), "s.json"),
                    Catch::Contains("/grid/0/halving/seeds/1"));
  CHECK_THROWS_WITH(sweep::parse_sweep(with(R"("seeds": 4,)", "[2, 4, 6]"), "s.json"),
                    Catch::Contains("/grid/0/halving/seeds/2") && Catch::Contains("4 seeds of /seeds"));
  CHECK_THROWS_WITH(sweep::parse_sweep(with("", "[1, 1, 2]"), "s.json"),
                    Catch::Contains("/grid/0/halving/seeds") && Catch::Contains("seed list"));
  const auto ok = sweep::parse_sweep(with(R"("seeds": {"from": 1000, "to": 1005},)", "[2, 3, 6]"), "s.json");
  CHECK(ok.grid[0].seeds->seeds == std::vector<std::uint64_t>{1000, 1001});  // the first rung's
  CHECK(ok.grid[0].halving->seed_pool.size() == 6);
  CHECK(sweep::expand(ok).jobs.size() == 2);
}

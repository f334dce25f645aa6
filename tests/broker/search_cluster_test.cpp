// A successive-halving search over real processes: `sprout serve`, two `sprout-worker connect --checkpoint-dir`
// over TCP on loopback, a real SQLite file. The promoted configurations' seeds continue from their first rung's
// final checkpoints, and their curves equal those of runs launched with the full budget.
#include <catch2/catch.hpp>

#include "fixtures/cluster_fixture.hpp"
#include "sprout/protocol/result_json.hpp"

using namespace sprout::cluster_test;

namespace {

// Six configurations (the dummy agent's sleep_ms, from `sleep_ms` up) x 2 seeds; rungs of 3 and 6 episodes, a
// third kept.
nlohmann::json search_sweep(int sleep_ms = 20) {
  nlohmann::json s = dummy_sweep("race", 2, 0, 6);
  nlohmann::json sleeps = nlohmann::json::array();
  for (int i = 0; i < 6; ++i) sleeps.push_back(sleep_ms + i);
  s["grid"] = nlohmann::json::array({{{"name", "race"},
                                      {"axes", {{"algorithm.params.sleep_ms", sleeps}}},
                                      {"halving", {{"rungs", {3, 6}}, {"keep", 0.34}}}}});
  return s;
}


// The first `columns` columns of each row of a query.
std::vector<std::vector<std::string>> rows(const Cluster& c, const std::string& sql, int columns) {
  auto store = sprout::store::Store::open_read_only(c.db());
  auto q = store.database().query(sql);
  std::vector<std::vector<std::string>> out;
  while (q->step()) {
    std::vector<std::string> row;
    for (int i = 0; i < columns; ++i) row.push_back(q->column_text(i));
    out.push_back(row);
  }
  return out;
}

// The configurations with jobs at rung 1, in order.
std::vector<std::string> promoted_configurations(const Cluster& c) {
  std::vector<std::string> out;
  for (const auto& row : rows(c, "SELECT DISTINCT configuration FROM jobs WHERE rung = 1 ORDER BY configuration", 1))
    out.push_back(row[0]);
  return out;
}

// Submits `sweep`, starts the coordinator and two workers, and waits until at least `promoted_jobs` jobs of rung 1
// were added and every job finished, and a little more: a decision still due would add jobs then.
void run_search(Cluster& c, const nlohmann::json& sweep, const std::string& checkpoints, int promoted_jobs) {
  c.submit(sweep);
  c.start_coordinator();
  for (const char* id : {"w1", "w2"}) c.start_worker(id, 1, {"--checkpoint-dir", checkpoints});
  REQUIRE(eventually([&] {
    return c.count("SELECT COUNT(*) FROM jobs WHERE rung = 1") >= promoted_jobs &&
           c.count("SELECT COUNT(*) FROM jobs WHERE state NOT IN ('done', 'diverged')") == 0;
  }, 60s));
  std::this_thread::sleep_for(1500ms);
}

}  // namespace

TEST_CASE("a halving search promotes whole configurations, whose seeds continue from their first rung", "[cluster]") {
  Cluster c;
  const std::string dir = c.file("checkpoints");
  // Rung 0 (12 jobs), then the promoted configurations' seeds at rung 1, all finished.
  run_search(c, search_sweep(), dir, 4);
  CHECK(c.count("SELECT COUNT(*) FROM jobs WHERE rung = 0") == 12);
  const auto promoted = c.count("SELECT COUNT(DISTINCT configuration) FROM jobs WHERE rung = 1");
  CHECK(promoted >= 2);  // a third of 6, asynchronously: possibly one more promoted before all had finished
  CHECK(promoted <= 3);
  CHECK(c.count("SELECT COUNT(*) FROM jobs WHERE rung = 1") == 2 * promoted);  // every seed of each
  CHECK(c.count("SELECT COUNT(*) FROM results") == c.count("SELECT COUNT(*) FROM jobs"));
  // Each rung-1 job continued from its seed's rung-0 state, and equals a run launched with 6 episodes.
  const auto finals = rows(c, "SELECT j.id, j.spec, r.resumed_from FROM jobs j JOIN results r ON r.job = j.key "
                              "WHERE j.rung = 1", 3);
  for (const auto& f : finals) {
    INFO("job " << f[0]);
    CHECK(f[2] == "[3]");
    const std::string job = c.file(f[0] + ".json"), out = c.file(f[0] + ".result.json");
    std::ofstream(job) << f[1];
    Process run({SPROUT_WORKER_EXE, "run", job, "--out", out, "--quiet"}, c.file("run.log"));
    REQUIRE(run.wait_exit(60s) == 0);
    const auto fresh = sprout::protocol::parse_job_result(nlohmann::json::parse(slurp(out)), out);
    const auto stored = rows(c, "SELECT train_return FROM curves cv JOIN jobs j ON j.key = cv.job WHERE j.id = '" +
                                    f[0] + "' AND train_return IS NOT NULL ORDER BY episode", 1);
    REQUIRE(stored.size() == fresh.learning.size());
    for (std::size_t e = 0; e < stored.size(); ++e) CHECK(std::stod(stored[e][0]) == Approx(fresh.learning[e].return_).epsilon(1e-12));
  }
  // `sprout query search` tells the user which configurations finished and which stopped at the first rung.
  Process query({SPROUT_CLI_EXE, "query", "--db", c.db(), "--json", "search", "--sweep", "race"}, c.file("search.log"));
  REQUIRE(query.wait_exit(30s) == 0);
  const std::string text = query.log();
  const auto standings = nlohmann::json::parse(text.substr(text.find('[')));
  REQUIRE(standings.size() == 6);
  int finished = 0, stopped = 0;
  for (const auto& s : standings) {
    finished += s["state"] == "finished" && s["rung"] == 1 && s["episodes"] == 6;
    stopped += s["state"] == "stopped" && s["rung"] == 0 && s["episodes"] == 3;
  }
  CHECK(finished == promoted);
  CHECK(stopped == 6 - promoted);
  // `sprout figure` draws each search configuration once, its longest curve, marked with where it stands.
  Process figure({SPROUT_CLI_EXE, "figure", "--db", c.db(), "--sweep", "race", "--out", c.file("fig"), "--no-png"},
                 c.file("figure.log"));
  REQUIRE(figure.wait_exit(30s) == 0);
  int drawn = 0, marked_finished = 0, marked_stopped = 0;
  for (const auto& entry : fs::directory_iterator(c.file("fig"))) {
    if (entry.path().extension() != ".json") continue;
    const auto doc = nlohmann::json::parse(slurp(entry.path().string()));
    for (const auto& series : doc["series"]) {
      const std::string legend = series["legend"];
      ++drawn;
      marked_finished += legend.find("[finished, 6 episodes]") != std::string::npos;
      marked_stopped += legend.find("[stopped at rung 0, 3 episodes]") != std::string::npos;
    }
  }
  CHECK(drawn == 6);
  CHECK(marked_finished == promoted);
  CHECK(marked_stopped == 6 - promoted);
  // `sprout status` counts a search's jobs per rung.
  Process status({SPROUT_CLI_EXE, "status", "--db", c.db(), "--json"}, c.file("status.log"));
  REQUIRE(status.wait_exit(30s) == 0);
  const std::string st = status.log();
  const auto reply = nlohmann::json::parse(st.substr(st.find('{')));
  REQUIRE(reply["sweeps"][0].contains("rungs"));
  CHECK(reply["sweeps"][0]["rungs"][0] == nlohmann::json({{"rung", 0}, {"jobs", 12}, {"finished", 12}}));
  CHECK(reply["sweeps"][0]["rungs"][1]["jobs"] == 2 * promoted);
  // The promoted configurations' first-rung checkpoints were removed once they were continued; the stopped
  // configurations' stay (a larger budget can still continue them).
  std::size_t files = 0;
  for (const auto& entry : fs::directory_iterator(dir)) files += entry.path().extension() == ".state";
  CHECK(files == static_cast<std::size_t>(2 * (6 - promoted)));
  // The search is over: prune-checkpoints removes what the stopped configurations kept.
  Process prune({SPROUT_CLI_EXE, "db", "--db", c.db(), "prune-checkpoints"}, c.file("prune.log"));
  REQUIRE(prune.wait_exit(30s) == 0);
  CHECK_THAT(prune.log(), Catch::Contains("removed " + std::to_string(2 * (6 - promoted)) + " checkpoint file(s)"));
  CHECK(fs::is_empty(dir));
  CHECK(c.count("SELECT COUNT(*) FROM checkpoints") == 0);
}


TEST_CASE("seeds per rung: the promoted configurations' new seeds run from episode 0 beside the continued ones",
          "[cluster]") {
  Cluster c;
  nlohmann::json sweep = search_sweep();
  sweep["seeds"] = 3;
  sweep["grid"][0]["halving"]["seeds"] = {1, 3};  // one seed at the first rung, all three at the last
  run_search(c, sweep, c.file("checkpoints"), 6);
  CHECK(c.count("SELECT COUNT(*) FROM jobs WHERE rung = 0") == 6);
  const auto promoted = c.count("SELECT COUNT(DISTINCT configuration) FROM jobs WHERE rung = 1");
  CHECK(promoted >= 2);
  CHECK(c.count("SELECT COUNT(*) FROM jobs WHERE rung = 1") == 3 * promoted);
  CHECK(c.count("SELECT COUNT(*) FROM results") == c.count("SELECT COUNT(*) FROM jobs"));  // one result each
  // Per promoted configuration: its first seed continued from episode 3, the two new ones started at 0.
  CHECK(c.count("SELECT COUNT(*) FROM jobs j JOIN results r ON r.job = j.key WHERE j.rung = 1 "
                "AND r.resumed_from = '[3]'") == promoted);
  CHECK(c.count("SELECT COUNT(*) FROM jobs j JOIN results r ON r.job = j.key WHERE j.rung = 1 "
                "AND r.resumed_from IS NULL") == 2 * promoted);
  CHECK(c.count("SELECT COUNT(DISTINCT json_extract(spec, '$.seed')) FROM jobs WHERE rung = 1") == 3);
  Process query({SPROUT_CLI_EXE, "query", "--db", c.db(), "--json", "search", "--sweep", "race"}, c.file("search.log"));
  REQUIRE(query.wait_exit(30s) == 0);
  const std::string text = query.log();
  int finished = 0;
  for (const auto& st : nlohmann::json::parse(text.substr(text.find('['))))
    finished += st["state"] == "finished" && st["seeds"] == 3;
  CHECK(finished == promoted);
}

TEST_CASE("kill -9 of the coordinator mid-search: restarted, it keeps its decisions and nothing runs twice", "[cluster]") {
  Cluster c;
  const std::string dir = c.file("checkpoints");
  c.submit(search_sweep(150));  // rung-0 jobs of about 0.5 s: the kill lands between decisions
  c.start_coordinator();
  const std::string port = c.endpoint().substr(c.endpoint().rfind(':') + 1);
  for (const char* id : {"w1", "w2"}) c.start_worker(id, 1, {"--checkpoint-dir", dir});
  // The first promotion is stored while rung 0 still has jobs to run.
  REQUIRE(eventually([&] { return c.count("SELECT COUNT(*) FROM jobs WHERE rung = 1") > 0; }, 60s));
  c.stop_coordinator_hard();
  const auto before = promoted_configurations(c);
  const auto rung0_left = c.count("SELECT COUNT(*) FROM jobs WHERE rung = 0 AND state NOT IN ('done', 'diverged')");
  INFO("rung-0 jobs not finished at the kill: " << rung0_left);
  std::this_thread::sleep_for(2s);
  c.start_coordinator({}, port);
  // Finished, and still so 3 s later: the decision due at the last result comes up to a pacing interval (1 s, more
  // under load) after it, and may add the last admissions of the closed rung 0.
  const auto done = [&] {
    return c.finished("race") && c.count("SELECT COUNT(*) FROM jobs WHERE rung = 0 AND state = 'done'") == 12;
  };
  REQUIRE(eventually([&] {
    if (!done()) return false;
    std::this_thread::sleep_for(3s);
    return done();
  }, 90s));
  // A decision taken before the kill stands; the promoted configurations run all their seeds, once.
  const auto after = promoted_configurations(c);
  for (const auto& config : before) CHECK(std::find(after.begin(), after.end(), config) != after.end());
  CHECK(after.size() >= 2);
  CHECK(after.size() <= 3);
  CHECK(c.count("SELECT COUNT(*) FROM jobs WHERE rung = 1") == static_cast<std::int64_t>(2 * after.size()));
  CHECK(c.count("SELECT COUNT(*) FROM results") == c.count("SELECT COUNT(*) FROM jobs"));
  CHECK(c.count("SELECT COUNT(*) FROM results r JOIN jobs j ON j.key = r.job WHERE j.rung = 1 AND "
                "r.resumed_from = '[3]'") == static_cast<std::int64_t>(2 * after.size()));
  // The decisions depend only on what is stored: a third coordinator on the finished search adds nothing.
  c.stop_coordinator_hard();
  const auto jobs = c.count("SELECT COUNT(*) FROM jobs");
  c.start_coordinator({}, port);
  std::this_thread::sleep_for(2s);
  CHECK(c.count("SELECT COUNT(*) FROM jobs") == jobs);
  CHECK(promoted_configurations(c) == after);
}

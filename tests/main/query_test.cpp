// `sprout query` and `sprout db` on a real database: `sprout run sweeps/dummy-50.json` (real coordinator and
// worker processes) builds it once, then the commands run as processes and their output is parsed.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <map>
#include <set>

#include "fixtures/cli_fixture.hpp"
#include "sprout/report/claims.hpp"
#include "sprout/store/database.hpp"
#include "sprout/store/schema.hpp"

using namespace sprout::cluster_test;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

// The database of sweeps/dummy-50.json (60 jobs: 4 configurations x 15 seeds), built once for all the tests.
struct DummyDb {
  Cluster dir;
  std::string db = dir.file("x.db");
  int run_code = -1;
  DummyDb() {
    run_code = cli(dir, {"run", std::string(SPROUT_SOURCE_DIR) + "/sweeps/dummy-50.json", "--db", db, "--workers", "2"})
                   .code;
  }
};
DummyDb& dummy() {
  static DummyDb d;
  REQUIRE(d.run_code == 0);
  return d;
}

}  // namespace

TEST_CASE("query progress, configs and seeds give the counts of the dummy-50 sweep", "[query]") {
  auto& d = dummy();
  const json progress = cli_json(d.dir, {"query", "--db", d.db, "progress", "--json"});
  REQUIRE(progress.size() == 1);
  CHECK(progress[0]["sweep"] == "dummy-50");
  CHECK(progress[0]["total"] == 60);
  CHECK(progress[0]["done"] == 60);
  CHECK(progress[0]["pending"] == 0);
  CHECK(progress[0]["failed"] == 0);
  CHECK(progress[0]["running"] == 0);        // status's word, not the store's "leased"
  CHECK(progress[0]["state"] == "finished");  // active, and nothing left to run
  // The sweep may also be named, and the options may come first.
  CHECK(cli_json(d.dir, {"query", "--json", "--db", d.db, "progress", "dummy-50"}).size() == 1);

  const json configs = cli_json(d.dir, {"query", "--db", d.db, "configs", "--sweep", "dummy-50", "--json"});
  REQUIRE(configs.size() == 4);
  std::set<std::string> labels, ids;
  for (const auto& c : configs) {
    CHECK(c["block"] == "dummy");
    CHECK(c["seeds"] == 15);
    CHECK(c["done"] == 15);
    CHECK(c["diverged"] == 0);
    CHECK(c["results"] == 15);
    CHECK(c["builds"] == 1);
    CHECK(c["min_final_test_return"].get<double>() <= c["mean_final_test_return"].get<double>());
    CHECK(c["mean_final_test_return"].get<double>() <= c["max_final_test_return"].get<double>());
    CHECK(c["min_best_test_return"].get<double>() <= c["max_best_test_return"].get<double>());
    CHECK(c["mean_best_test_return"].get<double>() >= c["mean_final_test_return"].get<double>() - 1e-9);
    labels.insert(c["label"].get<std::string>());
    ids.insert(c["configuration"].get<std::string>());
  }
  CHECK(labels.size() == 4);
  CHECK(ids.size() == 4);

  const json seeds = cli_json(d.dir, {"query", "--db", d.db, "seeds", "--sweep", "dummy-50", "--json"});
  CHECK(seeds.size() == 60);
  const std::string config = configs[0]["configuration"];
  const json one = cli_json(d.dir, {"query", "--db", d.db, "seeds", "--sweep", "dummy-50", "--configuration",
                                    config.substr(0, 10), "--json"});
  REQUIRE(one.size() == 15);
  for (int i = 0; i < 15; ++i) {
    CHECK(one[i]["seed"] == i);
    CHECK(one[i]["configuration"] == config);
    CHECK(one[i]["status"] == "completed");
  }

  // One job's curve: one row per learning episode (5 or 10), one test each.
  const json curve = cli_json(d.dir, {"query", "--db", d.db, "curve", "--job", one[0]["job_id"], "--json"});
  REQUIRE((curve.size() == 5 || curve.size() == 10));
  for (std::size_t e = 0; e < curve.size(); ++e) {
    CHECK(curve[e]["episode"] == e);
    CHECK(curve[e]["tests"] == 1);
    CHECK(curve[e]["train_return"].is_number());
  }
  CHECK(curve.back()["test_return"].get<double>() == Approx(one[0]["final_test_return"].get<double>()));
}

TEST_CASE("query --csv gives a header and one record per row - the text table is aligned", "[query]") {
  auto& d = dummy();
  const Output csv = cli(d.dir, {"query", "--db", d.db, "configs", "--sweep", "dummy-50", "--csv"});
  REQUIRE(csv.code == 0);
  const auto records = parse_csv(csv.out);
  REQUIRE(records.size() == 5);
  CHECK(records[0][0] == "block");
  CHECK(records[0].back() == "configuration");
  for (const auto& r : records) CHECK(r.size() == records[0].size());

  const Output seeds = cli(d.dir, {"query", "--csv", "--db", d.db, "seeds", "--sweep", "dummy-50"});
  REQUIRE(seeds.code == 0);
  CHECK(parse_csv(seeds.out).size() == 61);

  const Output text = cli(d.dir, {"query", "--db", d.db, "configs", "--sweep", "dummy-50", "--columns", "all"});
  REQUIRE(text.code == 0);
  std::vector<std::string> lines;
  std::istringstream in(text.out);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  REQUIRE(lines.size() == 6);  // header, rule, 4 rows
  CHECK(lines[0].rfind("block", 0) == 0);
  CHECK(lines[1].find_first_not_of("- ") == std::string::npos);
  // Aligned: the last column (the configuration id, 32 hex digits) starts at the same place on every row.
  const auto at = lines[0].find("configuration");
  for (std::size_t i = 2; i < lines.size(); ++i) CHECK(lines[i].size() == at + 32);

  // --csv and --json exclude each other; a bad command line is bad input.
  CHECK(cli(d.dir, {"query", "--db", d.db, "progress", "--csv", "--json"}).code == 2);
  CHECK(cli(d.dir, {"query", "progress"}).code == 2);  // no --db
}

TEST_CASE("query sql answers a read and refuses a write with exit 2", "[query]") {
  auto& d = dummy();
  const json n = cli_json(d.dir, {"query", "--db", d.db, "sql", "SELECT COUNT(*) AS n, 'a,b' AS s FROM jobs", "--json"});
  REQUIRE(n.size() == 1);
  CHECK(n[0]["n"] == 60);
  CHECK(n[0]["s"] == "a,b");
  const Output quoted = cli(d.dir, {"query", "--db", d.db, "--csv", "sql", "SELECT 'say \"hi\", ok' AS q, NULL AS z"});
  CHECK(quoted.out == "q,z\n\"say \"\"hi\"\", ok\",\n");

  for (const char* write : {"DELETE FROM jobs", "UPDATE jobs SET state = 'pending'", "DROP VIEW failures",
                            "CREATE TABLE t (x)", "SELECT 1; DELETE FROM jobs"}) {
    const Output o = cli(d.dir, {"query", "--db", d.db, "sql", write});
    INFO(write << ": " << o.err);
    CHECK(o.code == 2);
    CHECK(o.err.find(d.db) != std::string::npos);
  }
  CHECK(cli(d.dir, {"query", "--db", d.db, "sql", "DELETE FROM jobs"}).err.find("read-only") != std::string::npos);
  CHECK(cli_json(d.dir, {"query", "--db", d.db, "sql", "SELECT COUNT(*) AS n FROM jobs", "--json"})[0]["n"] == 60);

  const Output bad = cli(d.dir, {"query", "--db", d.db, "sql", "SELEC * FROM jobs"});
  CHECK(bad.code == 2);
  CHECK(bad.err.find("bad SQL") != std::string::npos);
  CHECK(cli(d.dir, {"query", "--db", d.db, "sql", "SELECT * FROM no_such_table"}).code == 2);
}

TEST_CASE("query sql streams a result longer than the text table's alignment window, in every format", "[query]") {
  auto& d = dummy();
  const std::string sql =
      "WITH RECURSIVE n(i) AS (SELECT 1 UNION ALL SELECT i + 1 FROM n WHERE i < 2500) "
      "SELECT i, printf('%05d', i) AS padded FROM n";
  const Output csv = cli(d.dir, {"query", "--db", d.db, "--csv", "sql", sql});
  REQUIRE(csv.code == 0);
  const auto records = parse_csv(csv.out);
  REQUIRE(records.size() == 2501);
  CHECK(records.back() == std::vector<std::string>{"2500", "02500"});
  const json rows = cli_json(d.dir, {"query", "--db", d.db, "--json", "sql", sql});
  REQUIRE(rows.size() == 2500);
  CHECK(rows[2499]["padded"] == "02500");
  const Output text = cli(d.dir, {"query", "--db", d.db, "sql", sql});
  REQUIRE(text.code == 0);
  std::vector<std::string> lines;
  std::istringstream in(text.out);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  REQUIRE(lines.size() == 2502);  // header, rule, 2500 rows
  // Every row is aligned as the first ones: "   1  00001" ... "2500  02500".
  for (std::size_t i = 2; i < lines.size(); ++i) CHECK(lines[i].size() == lines[2].size());
  CHECK(lines.back() == "2500  02500");
}

TEST_CASE("query rejects a missing database, an unknown sweep, job or configuration with exit 2", "[query]") {
  auto& d = dummy();
  const Output missing = cli(d.dir, {"query", "--db", d.dir.file("nope.db"), "progress"});
  CHECK(missing.code == 2);
  CHECK(missing.err.find("nope.db") != std::string::npos);
  CHECK_FALSE(fs::exists(d.dir.file("nope.db")));  // not created

  const Output sweep = cli(d.dir, {"query", "--db", d.db, "configs", "--sweep", "no-such-sweep"});
  CHECK(sweep.code == 2);
  CHECK(sweep.err.find("no-such-sweep") != std::string::npos);
  CHECK(sweep.err.find("--sweep") != std::string::npos);
  CHECK(cli(d.dir, {"query", "--db", d.db, "progress", "no-such-sweep"}).code == 2);
  CHECK(cli(d.dir, {"query", "--db", d.db, "failures", "--sweep", "no-such-sweep"}).code == 2);
  CHECK(cli(d.dir, {"query", "--db", d.db, "curve", "--job", "ffffffffzz"}).code == 2);
  CHECK(cli(d.dir, {"query", "--db", d.db, "seeds", "--sweep", "dummy-50", "--configuration", "zz"}).code == 2);
  // --columns picks columns of any table, in its order; an unknown one is named with the choices.
  const Output picked = cli(d.dir, {"query", "--db", d.db, "--json", "configs", "--columns", "label,seeds"});
  CHECK(picked.code == 0);
  for (const auto& row : json::parse(picked.out)) CHECK(row.size() == 2);
  const Output unknown = cli(d.dir, {"query", "--db", d.db, "configs", "--columns", "label,nope"});
  CHECK(unknown.code == 2);
  CHECK(unknown.err.find("\"nope\"") != std::string::npos);
  CHECK(unknown.err.find("median_final_policy") != std::string::npos);
  // configs without --sweep takes the database's only sweep.
  const Output only = cli(d.dir, {"query", "--db", d.db, "--json", "configs"});
  CHECK(only.code == 0);
  CHECK(json::parse(only.out).size() == 4);
  // A sweep that is no search is said to be none, not shown as an empty table.
  const Output not_search = cli(d.dir, {"query", "--db", d.db, "search", "--sweep", "dummy-50"});
  CHECK(not_search.code == 2);
  CHECK(not_search.err.find("not a search") != std::string::npos);
  // Every query of one sweep takes the database's only sweep when --sweep is left out.
  for (const std::string what : {"seeds", "best", "shocks", "configs"})
    CHECK(cli(d.dir, {"query", "--db", d.db, "--json", what}).out ==
          cli(d.dir, {"query", "--db", d.db, "--json", what, "--sweep", "dummy-50"}).out);
  CHECK(cli(d.dir, {"query", "--db", d.db, "search"}).err.find("not a search") != std::string::npos);
  // With two sweeps it names them instead of guessing.
  const std::string two = d.dir.file("two.db");
  REQUIRE(cli(d.dir, {"db", "--db", d.db, "snapshot", two}).code == 0);
  json other = json::parse(std::ifstream(std::string(SPROUT_SOURCE_DIR) + "/sweeps/dummy-50.json"), nullptr, true, true);
  other["name"] = "dummy-other";
  std::ofstream(d.dir.file("other.json")) << other.dump();
  REQUIRE(cli(d.dir, {"submit", d.dir.file("other.json"), "--db", two}).code == 0);
  const Output ambiguous = cli(d.dir, {"query", "--db", two, "seeds"});
  CHECK(ambiguous.code == 2);
  CHECK(ambiguous.err.find("--sweep") != std::string::npos);
  CHECK(ambiguous.err.find("dummy-other") != std::string::npos);

  std::ofstream(d.dir.file("junk.db")) << "not a database at all, just text that is long enough to be a header....";
  const Output junk = cli(d.dir, {"query", "--db", d.dir.file("junk.db"), "progress"});
  CHECK(junk.code == 2);
  CHECK(junk.err.find("junk.db") != std::string::npos);
}

TEST_CASE("query failures lists a failing job's error class and message", "[query]") {
  Cluster c;
  nlohmann::json sweep = dummy_sweep("failing", 2, 0, 3);
  sweep["grid"] = nlohmann::json::array({{{"name", "ok"}},
                                         {{"name", "throws"}, {"set", {{"algorithm.params.fail_at", 1}}}}});
  const std::string file = c.file("failing.json");
  std::ofstream(file) << sweep.dump(2);
  const std::string db = c.file("f.db");
  CHECK(cli(c, {"run", file, "--db", db, "--workers", "2"}).code == 1);  // run exits 1 when jobs failed

  const json f = cli_json(c, {"query", "--db", db, "failures", "--sweep", "failing", "--json"});
  REQUIRE(f.size() == 2);
  for (const auto& row : f) {
    CHECK(row["block"] == "throws");
    CHECK(row["state"] == "failed");
    CHECK_FALSE(row["error_class"].get<std::string>().empty());
    CHECK(row["message"].get<std::string>().find("fail_at") != std::string::npos);
  }
  const json all = cli_json(c, {"query", "--db", db, "failures", "--json"});
  REQUIRE(all.size() == 2);
  CHECK(all[0]["sweeps"] == "failing");
  const json p = cli_json(c, {"query", "--db", db, "progress", "--json"});
  CHECK(p[0]["failed"] == 2);
  CHECK(p[0]["done"] == 2);
  const json configs = cli_json(c, {"query", "--db", db, "configs", "--sweep", "failing", "--json"});
  REQUIRE(configs.size() == 2);
  CHECK(configs[1]["block"] == "throws");
  CHECK(configs[1]["failed"] == 2);
  CHECK(configs[1]["results"] == 0);
  CHECK(configs[1]["mean_final_test_return"].is_null());
  // The text table shows failures too.
  const Output text = cli(c, {"query", "--db", db, "failures"});
  CHECK(text.code == 0);
  CHECK(text.out.find("fail_at") != std::string::npos);
}

TEST_CASE("query warns when a configuration mixes builds - --strict makes it an error", "[query]") {
  auto& d = dummy();
  const std::string copy = d.dir.file("mixed.db");
  REQUIRE(cli(d.dir, {"db", "snapshot", "--db", d.db, copy, "--force"}).code == 0);
  std::string config;
  {
    auto store = sprout::store::Store::open(copy);
    store.database().exec("UPDATE results SET build_id = 'another-build' WHERE job = (SELECT MIN(job) FROM results)");
    auto q = store.database().query("SELECT j.configuration FROM jobs j JOIN results r ON r.job = j.key "
                                    "WHERE r.build_id = 'another-build'");
    REQUIRE(q->step());
    config = q->column_text(0);
  }
  const Output warned = cli(d.dir, {"query", "--db", copy, "configs", "--sweep", "dummy-50", "--json"});
  CHECK(warned.code == 0);
  CHECK(warned.err.find(config) != std::string::npos);
  CHECK(warned.err.find("warning") != std::string::npos);
  CHECK(json::parse(warned.out).size() == 4);
  const Output strict = cli(d.dir, {"query", "--db", copy, "--strict", "configs", "--sweep", "dummy-50"});
  CHECK(strict.code == 1);
  CHECK(strict.out.empty());
  CHECK(strict.err.find("--strict") != std::string::npos);
  // query sql streams, and still refuses before printing anything.
  const Output sql = cli(d.dir, {"query", "--db", copy, "--strict", "sql", "SELECT configuration, seed FROM jobs"});
  CHECK(sql.code == 1);
  CHECK(sql.out.empty());
  const Output sql_warned = cli(d.dir, {"query", "--db", copy, "--csv", "sql", "SELECT configuration FROM jobs"});
  CHECK(sql_warned.code == 0);
  CHECK(sql_warned.err.find(config) != std::string::npos);
  CHECK(parse_csv(sql_warned.out).size() == 61);
  // A configuration that is not printed does not warn.
  std::string other;
  for (const auto& c : cli_json(d.dir, {"query", "--db", copy, "configs", "--sweep", "dummy-50", "--json"}))
    if (c["configuration"] != config) other = c["configuration"];
  const Output clean = cli(d.dir, {"query", "--db", copy, "--strict", "seeds", "--sweep", "dummy-50",
                                   "--configuration", other, "--json"});
  CHECK(clean.code == 0);
  CHECK(clean.err.empty());
  CHECK(json::parse(clean.out).size() == 15);
}

TEST_CASE("db snapshot refuses to overwrite - merge into an empty database gives each job once", "[query]") {
  auto& d = dummy();
  const std::string snap = d.dir.file("snap.db");
  fs::remove(snap);
  const Output first = cli(d.dir, {"db", "snapshot", "--db", d.db, snap});
  INFO(first.err);
  REQUIRE(first.code == 0);
  const Output again = cli(d.dir, {"db", "snapshot", "--db", d.db, snap});
  CHECK(again.code == 2);
  CHECK(again.err.find("--force") != std::string::npos);
  CHECK(cli(d.dir, {"db", "--db", d.db, "snapshot", snap, "--force"}).code == 0);
  CHECK(cli(d.dir, {"db", "snapshot", "--db", d.db, d.db, "--force"}).code == 2);  // onto itself
  CHECK(cli(d.dir, {"db", "snapshot", "--db", d.dir.file("nope.db"), d.dir.file("out.db")}).code == 2);

  const json source = cli_json(d.dir, {"db", "info", "--db", d.db, "--json"});
  CHECK(source["schema_version"] == sprout::store::schema_version());
  CHECK(source["application_id"] == "0x53505254");
  CHECK(source["sweeps"] == 1);
  CHECK(source["jobs"] == 60);
  CHECK(source["results"] == 60);
  CHECK(source["curve_rows"] == 15 * 2 * (5 + 10));
  CHECK(source["file_bytes"].get<std::int64_t>() > 0);
  const json copy = cli_json(d.dir, {"db", "info", "--db", snap, "--json"});
  for (const char* k : {"sweeps", "jobs", "results", "curve_rows"}) CHECK(copy[k] == source[k]);
  const Output text = cli(d.dir, {"db", "info", "--db", snap});
  CHECK(text.out.find("schema_version") != std::string::npos);

  const std::string merged = d.dir.file("merged.db");
  fs::remove(merged);
  const json m1 = cli_json(d.dir, {"db", "merge", "--db", merged, snap, "--json"});
  CHECK(m1["sweeps"] == 1);
  CHECK(m1["jobs"] == 60);
  CHECK(m1["memberships"] == 60);
  CHECK(m1["results"] == 60);
  CHECK(m1["curve_rows"] == source["curve_rows"]);
  const json m2 = cli_json(d.dir, {"db", "merge", "--db", merged, snap, "--json"});
  CHECK(m2["sweeps"] == 0);
  CHECK(m2["jobs"] == 0);
  CHECK(m2["memberships"] == 0);
  CHECK(m2["results"] == 0);
  CHECK(m2["curve_rows"] == 0);
  CHECK(m2["kept_ours"] == 60);
  const json after = cli_json(d.dir, {"db", "info", "--db", merged, "--json"});
  for (const char* k : {"sweeps", "jobs", "results", "curve_rows"}) CHECK(after[k] == source[k]);
  CHECK(cli_json(d.dir, {"query", "--db", merged, "sql", "SELECT COUNT(DISTINCT id) AS n FROM jobs", "--json"})[0]["n"] == 60);

  const Output text_merge = cli(d.dir, {"db", "merge", "--db", merged, snap});
  CHECK(text_merge.code == 0);
  CHECK(text_merge.out.find("kept ours") != std::string::npos);
  CHECK(cli(d.dir, {"db", "merge", "--db", merged, d.dir.file("nope.db")}).code == 2);
  CHECK(cli(d.dir, {"db", "merge", "--db", merged, merged}).code == 2);
}

TEST_CASE("db snapshot and query work while a coordinator writes", "[query]") {
  Cluster c;
  const std::string file = c.file("busy.json");
  std::ofstream(file) << dummy_sweep("busy", 16, 60, 5).dump(2);  // about 2.4 s on 2 workers
  const std::string db = c.db();  // c.count() reads it
  Process run({SPROUT_CLI_EXE, "run", file, "--db", db, "--workers", "2"}, c.file("run.log"));
  REQUIRE(eventually([&] { return fs::exists(db) && c.count("SELECT COUNT(*) FROM results") >= 1; }, 20s));
  int snapshots = 0;
  for (int i = 0; i < 3; ++i) {
    const std::string out = c.file("busy-" + std::to_string(i) + ".db");
    const Output s = cli(c, {"db", "snapshot", "--db", db, out});
    INFO(s.err);
    CHECK(s.code == 0);
    const json info = cli_json(c, {"db", "info", "--db", out, "--json"});
    CHECK(info["jobs"] == 16);
    if (i == 0) CHECK(info["results"] < 16);  // taken while the sweep was still running
    CHECK(cli_json(c, {"query", "--db", db, "progress", "--json"})[0]["total"] == 16);
    snapshots += s.code == 0;
  }
  CHECK(snapshots == 3);
  CHECK(run.wait_exit(60s) == 0);
  CHECK(cli_json(c, {"query", "--db", db, "progress", "--json"})[0]["done"] == 16);
}

TEST_CASE("query compare: medians and exact rank-sum p-values against the baseline on paired seeds, on both metrics",
          "[query][claims]") {
  Cluster dir;
  const std::string sweep_file = dir.file("compare.json"), db = dir.file("compare.db");
  // Two dummy arms of a known true quality, 8 seeds; the better one's seeds 0-5 only (paired: 6 seeds).
  std::ofstream(sweep_file) << (R"({"name": "cmp", "base": {"env": {"name": "dummy"}, "algorithm": {"name": "dummy"},
    "budget": {"learning_episodes": 10, "test_episodes": 1}},
    "grid": [{"name": "base", "seeds": 8, "set": {"algorithm.params.quality": 0.0, "algorithm.params.seed_sd": 0.05, "algorithm.params.tau": 2.0}},
             {"name": "better", "seeds": 6,
              "set": {"algorithm.params.quality": 1.0, "algorithm.params.seed_sd": 0.05, "algorithm.params.tau": 2.0}}]})");

  REQUIRE(cli(dir, {"run", sweep_file, "--db", db, "--workers", "2"}).code == 0);
  const json seeds = cli_json(dir, {"query", "--db", db, "seeds", "--sweep", "cmp", "--json"});
  std::map<std::string, std::map<int, json>> by_block;  // block -> seed -> row
  for (const auto& s : seeds) by_block[s["block"]][s["seed"].get<int>()] = s;
  REQUIRE(by_block["better"].size() == 6);
  auto column = [&](const std::string& block, const char* key) {
    std::vector<double> v;
    for (int seed = 0; seed < 6; ++seed) v.push_back(by_block[block][seed][key].get<double>());
    return v;
  };
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return sprout::report::quantile7(v, 0.5);
  };
  for (const std::string metric : {"best", "final-policy"}) {
    INFO(metric);
    const json rows = cli_json(dir, {"query", "--db", db, "compare", "--sweep", "cmp", "--baseline", "base",
                                     "--metric", metric, "--json"});
    REQUIRE(rows.size() == 2);
    const json& arm = rows[0]["block"] == "better" ? rows[0] : rows[1];
    const json& base = rows[0]["block"] == "better" ? rows[1] : rows[0];
    // best: the best discounted test return; final-policy over 10 episodes: the last one's (a window of 1).
    const char* key = metric == "best" ? "best_test_discounted_return" : "final_test_discounted_return";
    const std::string m = metric == "best" ? "best" : "final_policy";
    CHECK(arm["seeds"] == 6);
    CHECK(arm[m + "_end_median"].get<double>() == Approx(median(column("better", key))));
    CHECK(arm["baseline_end_median"].get<double>() == Approx(median(column("base", key))));
    const double p = sprout::report::rank_sum_p(column("better", key), column("base", key));
    CHECK(arm["p_end"].get<double>() == Approx(p));
    CHECK(arm["p_end"].get<double>() < 0.05);  // quality 1 against 0 is seen on 6 seeds
    CHECK(arm["holm_end"].get<double>() == Approx(p));  // one test in the table (no transfer: no before-T1)
    CHECK(base["p_end"].is_null());
    CHECK(base["seeds"] == 8);
  }
  // query best ranks by the same final policy when asked, and names its rule; the dummy env has no gait rule.
  const json best = cli_json(dir, {"query", "--db", db, "best", "--sweep", "cmp", "--by", "final-policy",
                                   "--group-by", "", "--json"});
  REQUIRE(best.size() == 2);
  CHECK(best[0]["block"] == "better");
  CHECK(best[0]["final_policy_median"].get<double>() ==
        Approx(median(column("better", "final_test_discounted_return"))));
  CHECK(best[0]["gaits_end"].is_null());
  CHECK(cli(dir, {"query", "--db", db, "best", "--sweep", "cmp", "--by", "final-policy"}).err.find(
            "ranked by the median over runs of the final policy") != std::string::npos);
  const auto bad = cli(dir, {"query", "--db", db, "compare", "--sweep", "cmp", "--baseline", "nothing"});
  CHECK(bad.code == 2);
  CHECK(bad.err.find("--baseline") != std::string::npos);
}

TEST_CASE("db info shows an older database's schema version, and db merge of it merges a migrated copy", "[query]") {
  auto& d = dummy();
  const std::string old = d.dir.file("schema7.db");
  fs::remove(old);
  {
    sprout::store::Database db(old, 0x6, 1000);  // SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE
    sprout::store::migrate(db, 7);
  }
  const json info = cli_json(d.dir, {"db", "info", "--db", old, "--json"});
  CHECK(info["schema_version"] == 7);
  CHECK(info["current_schema_version"] == sprout::store::schema_version());
  CHECK(info["needs_migration"] == true);

  const std::string into = d.dir.file("merged-from-old.db");
  fs::remove(into);
  CHECK(cli(d.dir, {"db", "merge", "--db", into, d.db}).code == 0);
  const Output merged = cli(d.dir, {"db", "merge", "--db", into, old});
  INFO(merged.err);
  CHECK(merged.code == 0);
  CHECK(merged.err.find("migrated") != std::string::npos);
  CHECK(sprout::store::file_schema_version(old) == 7);  // FROM itself is only read
  for (const auto& entry : fs::directory_iterator(fs::path(into).parent_path()))  // the copy is gone
    CHECK(entry.path().filename().string().find(".migrated-") == std::string::npos);
}

namespace {
// The text lines of `out`, and the widest one's width in code points.
std::size_t widest_line(const std::string& out) {
  std::size_t widest = 0;
  std::istringstream in(out);
  for (std::string line; std::getline(in, line);) {
    std::size_t n = 0;
    for (unsigned char ch : line) n += (ch & 0xC0) != 0x80;
    widest = std::max(widest, n);
  }
  return widest;
}
// A committed database of docs/results (NAME.db.xz), unpacked once into the fixture's folder.
std::string committed_db(const DummyDb& d, const std::string& name) {
  const std::string db = d.dir.file(name + ".db");
  if (!fs::exists(db))
    REQUIRE(std::system(("xz -dc " + std::string(SPROUT_SOURCE_DIR) + "/docs/results/" + name + ".db.xz > " + db)
                            .c_str()) == 0);
  return db;
}
std::vector<std::string> header_of(const std::string& out) {
  std::istringstream in(out);
  std::string line;
  std::getline(in, line);
  std::istringstream words(line);
  std::vector<std::string> names;
  for (std::string w; words >> w;) names.push_back(w);
  return names;
}
}  // namespace

TEST_CASE("query text tables fit 120 characters by default - columns all gives every column", "[query]") {
  auto& d = dummy();
  // A committed database with long labels (axes of four algorithm parameters), blocks, a search and transfers.
  const std::string shock = committed_db(d, "shock");
  const std::string stagewise = committed_db(d, "stagewise-hc");  // a stage-wise search's
  const std::string job =
      cli_json(d.dir, {"query", "--db", d.db, "--json", "seeds", "--sweep", "dummy-50"})[0]["job_id"];
  const std::vector<std::vector<std::string>> tables = {
      {d.db, "progress"}, {d.db, "configs"}, {d.db, "seeds", "--sweep", "dummy-50"}, {d.db, "failures"},
      {d.db, "curve", "--job", job}, {d.db, "best", "--sweep", "dummy-50"},
      {shock, "progress"}, {shock, "configs", "--sweep", "repro2-search-nodl-hc"},
      {shock, "seeds", "--sweep", "repro2-search-nodl-hc"}, {shock, "best", "--sweep", "repro2-search-plans-hc"},
      {stagewise, "search", "--sweep",
       "repro2-search-plans-hc-split-stagewise"}, {shock, "shocks", "--sweep", "shock-hc-nfac"},
      {shock, "failures", "--sweep", "shock-hc-nfac"}};
  for (const auto& t : tables) {
    std::vector<std::string> args = {"query", "--db"};
    args.insert(args.end(), t.begin(), t.end());
    INFO(t[1] << " on " << t[0]);
    const Output text = cli(d.dir, args);
    REQUIRE(text.code == 0);
    CHECK(widest_line(text.out) <= 120);
    args.insert(args.end(), {"--columns", "all"});
    const Output all = cli(d.dir, args);
    REQUIRE(all.code == 0);
    args.resize(args.size() - 2);
    args.push_back("--csv");
    const Output csv = cli(d.dir, args);  // CSV and JSON always give every column
    REQUIRE(csv.code == 0);
    const auto records = parse_csv(csv.out);
    REQUIRE_FALSE(records.empty());
    CHECK(header_of(all.out) == records[0]);
    // The columns left out are named on stderr, never in the table.
    const auto shown = header_of(text.out);
    if (shown.size() < records[0].size()) {
      CHECK_THAT(text.err, Catch::Contains("not shown: ") && Catch::Contains("--columns all"));
      for (const auto& name : records[0])
        if (std::find(shown.begin(), shown.end(), name) == shown.end()) CHECK_THAT(text.err, Catch::Contains(name));
    }
  }
  // A long label shows its axes' last names, cut with an ellipsis to fit; CSV keeps it whole.
  const Output configs = cli(d.dir, {"query", "--db", shock, "configs", "--sweep", "repro2-search-nodl-hc"});
  CHECK_THAT(configs.out, Catch::Contains("alpha_actor=") && !Catch::Contains("algorithm.params.alpha_actor="));
  CHECK_THAT(cli(d.dir, {"query", "--db", shock, "--csv", "configs", "--sweep", "repro2-search-nodl-hc"}).out,
             Catch::Contains("algorithm.params.alpha_actor=0.0001 algorithm.params.alpha_critic=0.001"));
}

TEST_CASE("query search reports each configuration on both metrics at the last rung it completed - as query best does",
          "[query]") {
  auto& d = dummy();
  // A committed search of both algorithms on Humanoid (halving on the final policy), with the gait columns.
  const std::string db = committed_db(d, "repro3-search-nodl-humanoid");
  const auto standings = cli_json(d.dir, {"query", "--db", db, "--json", "search"});
  const auto best = cli_json(d.dir, {"query", "--db", db, "--json", "best", "--by", "final-policy", "--group-by", "",
                                     "--top", "1000"});
  std::map<std::pair<std::string, std::string>, nlohmann::json> best_of;  // (block, label) at its highest rung
  for (const auto& row : best) best_of[{row["block"], row["label"]}] = row;
  int finished = 0, stopped = 0;
  for (const auto& s : standings) {
    INFO(s.dump());
    const std::string state = s["state"];
    if (state != "finished" && state != "stopped") continue;
    // It completed its highest rung: the very numbers `query best` gives there, on the paper's score and the final
    // policy (a stopped one at the rung it stopped, not a longer one it never ran).
    ++(state == "finished" ? finished : stopped);
    const auto& b = best_of.at({s["block"], s["label"]});
    CHECK(b["rung"] == s["rung"]);
    // The same function on the same runs: equal to the last bit.
    CHECK(s["best_so_far"] == b["final_median"]);
    CHECK(s["final_policy"] == b["final_policy_median"]);
    CHECK(s["final_policy_undiscounted"] == b["final_policy_undiscounted_median"]);
    CHECK(s["gaits_end"] == b["gaits_end"]);
    CHECK(s["gaits_end"] == 0);  // Humanoid has a gait rule (a count, not null), and no run walks
  }
  CHECK(finished == 13);  // 6 NFAC and 7 DDPG finalists (docs/results.md)
  CHECK(stopped > 0);
}

TEST_CASE("query search by final-policy puts the finalist of the best final policy first - the panels' pick",
          "[query]") {
  auto& d = dummy();
  const std::string db = committed_db(d, "repro3-search-nodl-humanoid");
  const auto ranked = cli_json(d.dir, {"query", "--db", db, "--json", "search"});
  const auto ordered = cli_json(d.dir, {"query", "--db", db, "--json", "search", "--by", "final-policy"});
  REQUIRE(ordered.size() == ranked.size());
  // The finalists first (they completed the last rung), best final policy first; the rank column stays the search's.
  std::size_t finalists = 0;
  while (finalists < ordered.size() && ordered[finalists]["state"] == "finished") ++finalists;
  REQUIRE(finalists == 13);
  for (std::size_t i = 1; i < finalists; ++i) CHECK(ordered[i - 1]["final_policy"] >= ordered[i]["final_policy"]);
  for (std::size_t i = finalists; i < ordered.size(); ++i) CHECK(ordered[i]["state"] != "finished");
  // docs/results.md: NFAC's winner leads on both rankings (425.7); DDPG's pick by the final policy (385.3) is the
  // search's rank 4, behind the search's own DDPG first (rank 2).
  CHECK(ordered[0]["rank"] == 1);
  CHECK(ordered[0]["final_policy"].get<double>() == Approx(425.7).margin(0.05));
  std::vector<std::int64_t> ddpg_ranks;
  for (std::size_t i = 0; i < finalists; ++i)
    if (ordered[i]["block"] == "ddpg") ddpg_ranks.push_back(ordered[i]["rank"]);
  REQUIRE(!ddpg_ranks.empty());
  CHECK(ddpg_ranks.front() == 4);
  CHECK(!std::is_sorted(ddpg_ranks.begin(), ddpg_ranks.end()));  // the two orders differ
}

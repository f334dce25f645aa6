// `sprout figure` and `sprout query best` as a user runs them: a small sweep on the dummy env (DDPG without DL,
// with DL + initialization and DL + EWC at a fixed transfer episode, and a dummy agent that diverges) run with
// `sprout run`, then the figure files, the rankings and the emitted sweep file are read back.
#include <catch2/catch.hpp>

#include <set>

#include "fixtures/cli_fixture.hpp"

using namespace sprout::cluster_test;
using nlohmann::json;

namespace {

const json kSweep = json::parse(R"({
  "name": "fig-test",
  "base": {"env": {"name": "dummy", "params": {"steps": 10}}, "budget": {"learning_episodes": 12, "test_episodes": 2}},
  "seeds": 3,
  "grid": [
    {"name": "no-dl", "set": {"algorithm.name": "ddpg"}},
    {"name": "dl", "set": {"algorithm.name": "ddpg", "development.trigger": {"kind": "fixed_episodes", "episodes": [4]}},
     "axes": {"transfer.method": ["initialization", "ewc"]}, "plans": {"explicit": [[[], ["all"]]]}},
    {"name": "diverging", "set": {"algorithm": {"name": "dummy", "params": {"diverge_at": 6}}}, "seeds": [0]}
  ]
})");

struct FigureDb {
  Cluster dir;
  std::string db = dir.file("fig.db");
  int run_code = -1;
  FigureDb() {
    const std::string sweep = dir.file("fig-test.json");
    std::ofstream(sweep) << kSweep.dump(1);
    run_code = cli(dir, {"run", sweep, "--db", db, "--workers", "2"}).code;
  }
};
FigureDb& figure_db() {
  static FigureDb d;
  REQUIRE(d.run_code == 0);
  return d;
}

json series_by_method(const json& figure, const std::string& method) {
  for (const auto& s : figure["series"])
    if (s["method"] == method) return s;
  FAIL("no series of method " << method);
  return {};
}

}  // namespace

TEST_CASE("sprout figure writes CSV, JSON and a well-labelled SVG per figure of a sweep", "[report][cli]") {
  auto& d = figure_db();
  const std::string out = d.dir.file("figures");
  const Output o = cli(d.dir, {"figure", "--db", d.db, "--sweep", "fig-test", "--out", out, "--no-png"});
  INFO(o.err);
  REQUIRE(o.code == 0);
  for (const char* name : {"dummy-ddpg", "dummy-dummy"})
    for (const char* ext : {".csv", ".json", ".svg"}) CHECK(fs::exists(fs::path(out) / (std::string(name) + ext)));
  CHECK_FALSE(fs::exists(fs::path(out) / "dummy-ddpg.png"));

  const json fig = json::parse(slurp(out + "/dummy-ddpg.json"));
  REQUIRE(fig["series"].size() == 3);
  CHECK(fig["title"] == "dummy, DDPG");
  const json none = series_by_method(fig, "none"), ewc = series_by_method(fig, "ewc");
  CHECK(none["legend"] == "no DL (n = 3)");
  CHECK(ewc["legend"] == "DL + EWC (n = 3)");
  CHECK(none["runs"]["used"] == 3);
  CHECK(none["median"].size() == 12);
  CHECK(none["transfers"].empty());
  REQUIRE(ewc["transfers"].size() == 1);
  CHECK(ewc["transfers"][0]["mean"] == 4.0);
  CHECK(ewc["transfers"][0]["reached"] == 3);
  // The best curve never decreases.
  for (std::size_t e = 1; e < 12; ++e) CHECK(ewc["median"][e].get<double>() >= ewc["median"][e - 1].get<double>());

  const auto csv = parse_csv(slurp(out + "/dummy-ddpg.csv"));
  REQUIRE(csv.size() == 1 + 3 * 12);
  CHECK(csv[0].size() == 13);
  CHECK(csv[0][7] == "median");

  const json diverging = json::parse(slurp(out + "/dummy-dummy.json"))["series"][0];
  CHECK(diverging["runs"]["diverged"] == 1);
  CHECK(diverging["legend"] == "no DL (n = 1, 1 diverged)");
  CHECK(diverging["diverged"][0]["seed"] == 0);
  CHECK(diverging["n"][11] == 1);  // kept to the end with its running maximum

  const std::string svg = slurp(out + "/dummy-ddpg.svg");
  CHECK(svg.rfind("<?xml", 0) == 0);
  CHECK(svg.find("</svg>") != std::string::npos);
  for (const auto& s : fig["series"])
    CHECK(svg.find("class=\"median\" data-configuration=\"" + s["configuration"].get<std::string>() + "\"") !=
          std::string::npos);

  // The plain test return (--metric test), undiscounted: another y label, and the values of the curve table.
  const Output t = cli(d.dir, {"figure", "--db", d.db, "--sweep", "fig-test", "--out", out + "-test", "--no-png",
                               "--metric", "test", "--undiscounted", "--group-by", "transfer.method"});
  REQUIRE(t.code == 0);
  CHECK(fs::exists(out + "-test/ewc.json"));
  CHECK(json::parse(slurp(out + "-test/ewc.json"))["y_label"] == "undiscounted test return");

  // A single run's plain test curve is its mean over the 2 test episodes of each episode, as `query curve` has it.
  REQUIRE(cli(d.dir, {"figure", "--db", d.db, "--sweep", "fig-test", "--out", out + "-plain", "--no-png",
                      "--metric", "test"}).code == 0);
  const json single = json::parse(slurp(out + "-plain/dummy-dummy.json"))["series"][0];
  const json curve = cli_json(d.dir, {"query", "--db", d.db, "--json", "curve", "--job",
                                      diverging["diverged"][0]["job"].get<std::string>()});
  REQUIRE(curve.size() >= 2);
  CHECK(curve[0]["tests"] == 2);
  for (std::size_t e = 0; e < curve.size(); ++e) {
    INFO("episode " << e);
    if (curve[e]["test_discounted_return"].is_null()) CHECK(single["median"][e].is_null());
    else CHECK(single["median"][e].get<double>() == Approx(curve[e]["test_discounted_return"].get<double>()));
  }
  CHECK(single["n"][11] == 0);  // the plain curve of the diverged run ends where it diverged
}

TEST_CASE("sprout query best ranks per group and --emit-spec writes a sweep file of the winners", "[report][cli]") {
  auto& d = figure_db();
  const std::string spec = d.dir.file("winners.json");
  const json best = cli_json(d.dir, {"query", "--db", d.db, "--json", "best", "--sweep", "fig-test", "--top", "2",
                                     "--emit-spec", spec});
  REQUIRE(best.size() == 3);  // dummy-ddpg: 2 of its 3; dummy-dummy: its 1
  std::vector<json> ddpg;
  for (const auto& r : best)
    if (r["group"] == "dummy-ddpg") ddpg.push_back(r);
  REQUIRE(ddpg.size() == 2);
  CHECK(ddpg[0]["rank"] == 1);
  CHECK(ddpg[1]["rank"] == 2);
  CHECK(ddpg[0]["final_median"].get<double>() >= ddpg[1]["final_median"].get<double>());

  // The emitted file expands to exactly the winners' configurations.
  const json expanded = cli_json(d.dir, {"sweep", "expand", spec, "--json"});
  std::set<std::string> emitted, winners;
  for (const auto& j : expanded["jobs"]) emitted.insert(j["configuration"].get<std::string>());
  for (const auto& r : best) winners.insert(r["configuration"].get<std::string>());
  CHECK(emitted == winners);

  // Ranked by the maximum of the median instead.
  const json by_max = cli_json(d.dir, {"query", "--db", d.db, "--json", "best", "--sweep", "fig-test", "--by", "max",
                                       "--group-by", "env.name"});
  REQUIRE(by_max.size() == 4);
  for (std::size_t i = 1; i < by_max.size(); ++i)
    CHECK(by_max[i - 1]["max_median"].get<double>() >= by_max[i]["max_median"].get<double>());
}

TEST_CASE("sprout figure and query best reject bad input naming what is wrong", "[report][cli]") {
  auto& d = figure_db();
  const std::string out = d.dir.file("bad");
  const Output unknown = cli(d.dir, {"figure", "--db", d.db, "--sweep", "nope", "--out", out});
  CHECK(unknown.code == 2);
  CHECK(unknown.err.find("unknown sweep") != std::string::npos);
  CHECK(unknown.err.find(d.db) != std::string::npos);
  CHECK_FALSE(fs::exists(out));
  const Output both = cli(d.dir, {"figure", "--db", d.db, "--sweep", "fig-test", "--paper", "--out", out});
  CHECK(both.code == 2);
  const Output paper = cli(d.dir, {"figure", "--db", d.db, "--paper", "--out", out});
  CHECK(paper.code == 2);  // no Half-Cheetah or Humanoid runs here
  CHECK(paper.err.find("no panel") != std::string::npos);
  const Output missing = cli(d.dir, {"figure", "--db", d.dir.file("missing.db"), "--sweep", "x", "--out", out});
  CHECK(missing.code == 2);
  CHECK(missing.err.find("missing.db") != std::string::npos);
  const Output metric = cli(d.dir, {"query", "--db", d.db, "best", "--sweep", "fig-test", "--metric", "speed"});
  CHECK(metric.code == 2);
}

TEST_CASE("sprout query shocks summarises each transfer as the figure JSON does", "[report][cli]") {
  auto& d = figure_db();
  const json rows = cli_json(d.dir, {"query", "--db", d.db, "--json", "shocks", "--sweep", "fig-test"});
  REQUIRE(rows.size() == 2);  // the two DL configurations, one transfer each
  const std::string out = d.dir.file("shock-figures");
  REQUIRE(cli(d.dir, {"figure", "--db", d.db, "--sweep", "fig-test", "--out", out, "--no-png"}).code == 0);
  const json fig = json::parse(slurp(out + "/dummy-ddpg.json"));
  for (const auto& row : rows) {
    CHECK(row["transfer"] == 1);
    CHECK(row["reached"] == 3);
    const json shock = series_by_method(fig, row["method"])["shocks"].at(0);
    CHECK(shock["reached"] == 3);
    CHECK(shock["median_drop"].get<double>() == Approx(row["median_drop"].get<double>()));
    CHECK(shock["gaits_kept"] == row["gaits_kept"]);
  }
  // The per-run numbers are the transfer_shocks view: one row per DL run.
  const json view = cli_json(d.dir, {"query", "--db", d.db, "--json", "sql", "SELECT * FROM transfer_shocks"});
  CHECK(view.size() == 6);
  const Output bad = cli(d.dir, {"query", "--db", d.db, "shocks", "--sweep", "no-such-sweep"});
  CHECK(bad.code == 2);
  CHECK(bad.err.find("no-such-sweep") != std::string::npos);
}

TEST_CASE("sprout figure --blocks draws only the named grid blocks", "[report][cli]") {
  auto& d = figure_db();
  const std::string out = d.dir.file("block-figures");
  const Output o = cli(d.dir, {"figure", "--db", d.db, "--sweep", "fig-test", "--blocks", "no-dl,diverging", "--out",
                               out, "--no-png"});
  INFO(o.err);
  REQUIRE(o.code == 0);
  const json fig = json::parse(slurp(out + "/dummy-ddpg.json"));
  REQUIRE(fig["series"].size() == 1);
  CHECK(fig["series"][0]["block"] == "no-dl");
  CHECK(fs::exists(fs::path(out) / "dummy-dummy.json"));
  const Output bad = cli(d.dir, {"figure", "--db", d.db, "--sweep", "fig-test", "--blocks", "nope", "--out",
                                 d.dir.file("bad-figures"), "--no-png"});
  CHECK(bad.code == 2);
  CHECK(bad.err.find("nope") != std::string::npos);
  CHECK_FALSE(fs::exists(d.dir.file("bad-figures")));
}

TEST_CASE("sprout figure --configs draws exactly the named configurations in that order", "[report][cli]") {
  auto& d = figure_db();
  const json all = json::parse(slurp([&] {
    const std::string out = d.dir.file("all-figures");
    REQUIRE(cli(d.dir, {"figure", "--db", d.db, "--sweep", "fig-test", "--out", out, "--no-png"}).code == 0);
    return out + "/dummy-ddpg.json";
  }()));
  REQUIRE(all["series"].size() == 3);
  // The last two, in reverse order, one by a prefix: the figure holds those two in that order.
  const std::string first = all["series"][2]["configuration"], second = all["series"][1]["configuration"];
  const std::string out = d.dir.file("picked-figures");
  const Output o = cli(d.dir, {"figure", "--db", d.db, "--sweep", "fig-test", "--configs",
                               first + "," + second.substr(0, 8), "--out", out, "--no-png"});
  INFO(o.err);
  REQUIRE(o.code == 0);
  const json fig = json::parse(slurp(out + "/dummy-ddpg.json"));
  REQUIRE(fig["series"].size() == 2);
  CHECK(fig["series"][0]["configuration"] == first);
  CHECK(fig["series"][1]["configuration"] == second);
  CHECK_FALSE(fs::exists(fs::path(out) / "dummy-dummy.json"));
  const Output bad = cli(d.dir, {"figure", "--db", d.db, "--sweep", "fig-test", "--configs", "ffffffffff", "--out",
                                 d.dir.file("bad-picked"), "--no-png"});
  CHECK(bad.code == 2);
  CHECK(bad.err.find("--configs") != std::string::npos);
  CHECK(bad.err.find("ffffffffff") != std::string::npos);
}

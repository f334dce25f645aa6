// `sprout figure --paper` on a database of Half-Cheetah runs written through the store (fabricated curves, real
// specs): per panel the configuration of each method with the best final median of the best curve, --plan
// pinning, search seeds left out, and the warning below 60 complete runs.
#include <catch2/catch.hpp>

#include "fixtures/cli_fixture.hpp"
#include "sprout/protocol/job_json.hpp"
#include "sprout/ingest/sweep_store.hpp"
#include "sprout/sweep/sweep.hpp"

using namespace sprout;
using namespace sprout::cluster_test;
using nlohmann::json;

namespace {

// A Half-Cheetah DDPG job: no DL, or DL with `method` and `plan`.
protocol::JobSpec hc_spec(const std::string& method, const json& plan, int seed) {
  json j = {{"env", {{"name", "half_cheetah"}}}, {"algorithm", {{"name", "ddpg"}}},
            {"transfer", {{"method", method}}}, {"seed", seed},
            {"budget", {{"learning_episodes", 6}, {"test_episodes", 1}}}};
  if (method != "none") j["development"] = {{"plan", plan}};
  return protocol::parse_job_spec(j, "test");
}

// Stores one run per seed whose test return at episode e is `slope` * e (and a transfer at episode 2 for DL).
void add_runs(store::Store& s, const std::string& block, const std::string& method, const json& plan, double slope,
              const std::vector<int>& seeds, const std::string& build = "test build") {
  std::vector<store::NewJob> jobs;
  for (int seed : seeds) {
    jobs.push_back(ingest::to_new_job(sweep::expanded_job(hc_spec(method, plan, seed), {block, block})));
  }
  (void)s.add_sweep("paper-" + block, "", 0, "", jobs, 0.0);
  for (const auto& j : jobs) {
    protocol::JobResult r;
    r.job_id = j.id;
    r.build_id = build;
    for (int e = 0; e < 6; ++e) {
      r.learning.push_back({e, 500, 0.0, 0.0, method == "none" || e < 2 ? 0 : 1});
      r.tests.push_back({e, 0, 500, slope * e, slope * e + static_cast<double>(j.seed % 3)});
    }
    if (method != "none") r.transfers.push_back({2, 1});
    r.wall_time_s = 1;
    REQUIRE(s.record_result(r, 1.0) == store::RecordOutcome::recorded);
  }
}

struct PaperDb {
  Cluster dir;
  std::string db = dir.file("paper.db");
  PaperDb() {
    store::Store s = store::Store::open(db);
    const json ankles_first = json::parse(R"([[], ["ankles"], ["knees"]])");
    const json knees_first = json::parse(R"([[], ["knees"], ["ankles"]])");
    add_runs(s, "nodl", "none", nullptr, 1.0, {0, 1, 2});
    add_runs(s, "ewc-ankles", "ewc", ankles_first, 3.0, {0, 1, 2});
    add_runs(s, "ewc-knees", "ewc", knees_first, 2.0, {0, 1, 2});
    add_runs(s, "init-knees", "initialization", knees_first, 1.5, {0, 1, 2});
    // A search seed far better than everything: must not count for the panels.
    add_runs(s, "search", "ewc", knees_first, 100.0, {1000});
  }
};

}  // namespace

TEST_CASE("figure --paper picks per panel the best plan of each method and --plan pins it", "[report][cli]") {
  PaperDb d;
  const std::string out = d.dir.file("paper");
  const Output o = cli(d.dir, {"figure", "--db", d.db, "--paper", "--out", out, "--no-png"});
  INFO(o.out << o.err);
  REQUIRE(o.code == 0);
  CHECK(o.out.find("fig5-half_cheetah-ddpg: DL + EWC: configuration") != std::string::npos);
  CHECK(o.out.find("plan [][ankles][knees]") != std::string::npos);
  CHECK(o.out.find("fig5-humanoid-ddpg: no DL: no run with a panel seed") != std::string::npos);
  CHECK(o.err.find("has 3 complete run(s); the paper has 60") != std::string::npos);

  const json fig5 = json::parse(slurp(out + "/fig5-half_cheetah-ddpg.json"));
  REQUIRE(fig5["series"].size() == 2);
  CHECK(fig5["series"][0]["method"] == "none");
  CHECK(fig5["series"][1]["method"] == "ewc");
  CHECK(fig5["series"][1]["plan"] == "[][ankles][knees]");  // slope 3 beats slope 2 (and the search seed)
  CHECK(fig5["series"][1]["runs"]["used"] == 3);
  CHECK(fig5["series"][1]["transfers"][0]["mean"] == 2.0);
  const json fig6 = json::parse(slurp(out + "/fig6-half_cheetah-ddpg.json"));
  CHECK(fig6["series"][1]["method"] == "initialization");
  CHECK_FALSE(fs::exists(out + "/fig5-humanoid-ddpg.json"));
  CHECK(fs::exists(out + "/fig5-half_cheetah-ddpg.svg"));

  // Pinning the plan of Half-Cheetah.
  const Output pinned = cli(d.dir, {"figure", "--db", d.db, "--paper", "--out", out + "-pinned", "--no-png",
                                    "--plan", "half_cheetah=[][knees][ankles]"});
  REQUIRE(pinned.code == 0);
  const json knees = json::parse(slurp(out + "-pinned/fig5-half_cheetah-ddpg.json"))["series"][1];
  CHECK(knees["plan"] == "[][knees][ankles]");
  CHECK(knees["seeds"] == json::array({0, 1, 2}));  // the search seed 1000 of the same configuration is left out

  // A plan no configuration has: exit 2, listing the plans there are.
  const Output bad = cli(d.dir, {"figure", "--db", d.db, "--paper", "--out", out + "-bad", "--plan",
                                 "half_cheetah=[][thighs]"});
  CHECK(bad.code == 2);
  CHECK(bad.err.find("[][ankles][knees]") != std::string::npos);
  const Output malformed = cli(d.dir, {"figure", "--db", d.db, "--paper", "--out", out + "-bad", "--plan", "oops"});
  CHECK(malformed.code == 2);
}

TEST_CASE("a figure whose series mixes builds warns, and with --strict writes nothing and fails", "[report][cli]") {
  Cluster dir;
  const std::string db = dir.file("mixed.db");
  {
    store::Store s = store::Store::open(db);
    add_runs(s, "mixed", "none", nullptr, 1.0, {0, 1}, "build A");
    add_runs(s, "mixed", "none", nullptr, 1.0, {2}, "build B");  // the same configuration, another build
  }
  const std::string out = dir.file("out");
  const Output warned = cli(dir, {"figure", "--db", db, "--sweep", "paper-mixed", "--out", out, "--no-png"});
  CHECK(warned.code == 0);
  CHECK(warned.err.find("mixes results of 2 builds") != std::string::npos);
  CHECK(json::parse(slurp(out + "/half_cheetah-ddpg.json"))["series"][0]["builds"].size() == 2);
  const Output strict =
      cli(dir, {"figure", "--db", db, "--sweep", "paper-mixed", "--out", out + "-strict", "--no-png", "--strict"});
  CHECK(strict.code == 1);
  CHECK_FALSE(fs::exists(out + "-strict"));
}

// The runs browser's API (API.md): a sweep's configurations with their axis values as separate fields, one
// configuration with its runs and their jobs, and each sweep's own throughput and ETA; on the dashboard fixture's
// database (written through the store, without a sweep file: its axes are the spec keys that differ).
#include <catch2/catch.hpp>

#include "dashboard/dashboard_fixture.hpp"
#include "sprout/dashboard/api.hpp"
#include "sprout/util/clock.hpp"

using namespace sprout;
using nlohmann::json;

namespace {

struct Made {
  testing::TempDir dir;
  std::string db = dir.file("d.db");
  dashboard_test::Made made;
  Made() {
    auto store = store::Store::open(db);
    made = dashboard_test::make_sweep(store);
  }
};

}  // namespace

TEST_CASE("dashboard API: configurations give each axis value as a field and list the varied axes", "[dashboard]") {
  Made m;
  dashboard::Api api(m.db, nullptr);
  const json configs = json::parse(api.answer("configurations", {{"sweep", "figs"}}));
  CHECK(configs["axes"] == json::array({"env.params.steps"}));  // 10, 40 and 7 steps; nothing else differs
  std::map<std::string, int> steps;
  for (const auto& c : configs["configurations"]) steps[c["id"]] = c["axes"]["env.params.steps"];
  CHECK(steps[m.made.configurations[0]] == 10);
  CHECK(steps[m.made.configurations[1]] == 40);
  CHECK(configs["configurations"][0]["rank"].is_null());  // no search
}

TEST_CASE("dashboard API: a configuration lists its runs with their jobs, and bad ids are named", "[dashboard]") {
  Made m;
  dashboard::Api api(m.db, nullptr);
  const std::string id = m.made.configurations[1];
  const json c = json::parse(api.answer("configuration", {{"sweep", "figs"}, {"id", id.substr(0, 8)}}));
  CHECK(c["id"] == id);
  CHECK(c["axes"]["env.params.steps"] == 40);
  CHECK(c["search"].is_null());
  REQUIRE(c["rungs"].size() == 1);
  const json& runs = c["rungs"][0]["runs"];
  REQUIRE(runs.size() == 3);
  std::set<std::string> jobs;
  for (const auto& r : runs) {
    jobs.insert(r["job_id"]);
    CHECK(r["state"] == "completed");
    CHECK(r["final_policy"].is_number());
  }
  CHECK(jobs == std::set<std::string>(m.made.jobs.begin() + 3, m.made.jobs.end()));  // the seeds of 40 steps
  try {
    (void)api.answer("configuration", {{"sweep", "figs"}, {"id", "xyz"}});
    FAIL("a bad id was answered");
  } catch (const dashboard::ApiError& e) {
    CHECK(e.status() == 400);
    CHECK(std::string(e.what()).find("parameter id") != std::string::npos);
  }
  try {
    (void)api.answer("configuration", {{"sweep", "figs"}, {"id", "ffffffffff"}});
    FAIL("an unknown configuration was answered");
  } catch (const dashboard::ApiError& e) {
    CHECK(e.status() == 404);
  }
  try {
    (void)api.answer("configuration", {{"sweep", "figs"}});
    FAIL("a missing id was answered");
  } catch (const dashboard::ApiError& e) {
    CHECK(std::string(e.what()).find("id") != std::string::npos);
  }
}

TEST_CASE("dashboard API: each sweep has its own throughput and ETA, from its results of the last hour", "[dashboard]") {
  Made m;
  {
    // A second sweep whose one result arrives now (a rate needs two), beside the fixture's results of 1970.
    auto store = store::Store::open(m.db);
    const double now = util::unix_now();
    std::vector<store::NewJob> jobs;
    for (std::uint64_t seed = 0; seed < 4; ++seed)
      jobs.push_back(ingest::to_new_job(sweep::expanded_job(dashboard_test::dummy_spec(5, seed, 20), {"b", ""})));
    (void)store.add_sweep("recent", "", 0, "", jobs, now - 100);
    (void)store.record_result(testing::make_result(jobs[0].id, 20, 1, 0.0), now - 60);
    (void)store.record_result(testing::make_result(jobs[1].id, 20, 1, 0.0), now - 30);
  }
  dashboard::Api api(m.db, nullptr);
  const json sweeps = json::parse(api.answer("sweeps", {}));
  std::map<std::string, json> by_name;
  for (const auto& s : sweeps["sweeps"]) by_name[s["name"]] = s;
  // figs: finished long ago, no rate; recent: 1 result over the 60 s or more since its first, 2 left.
  CHECK(by_name["figs"]["throughput_per_h"] == 0.0);
  CHECK(by_name["figs"]["eta_s"] == -1.0);
  const double rate = by_name["recent"]["throughput_per_h"];
  CHECK(rate > 0);
  CHECK(rate <= 3600.0 / 60);
  CHECK(by_name["recent"]["eta_s"].get<double>() == Approx(2 / rate * 3600).epsilon(0.01));
}

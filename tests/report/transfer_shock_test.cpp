// The shock of a transfer (issue 10): the returns just before and after it, computed from a result
// (protocol::transfer_shocks, written into the result JSON), by the store's transfer_shocks view, and summarised
// per configuration (report::summarize_shocks).
#include <catch2/catch.hpp>

#include "sprout/ingest/sweep_store.hpp"
#include "sprout/protocol/job_json.hpp"
#include "sprout/protocol/result_json.hpp"
#include "sprout/report/aggregate.hpp"
#include "sprout/report/load.hpp"
#include "sprout/sweep/sweep.hpp"
#include "fixtures/store_fixture.hpp"

using namespace sprout;

namespace {

// 40 episodes with two test episodes each; transfers at episodes 10 (stage 1) and 30 (stage 2). The train return
// of episode e is e, its test returns are 10e and 10e + 2 (mean 10e + 1), except that the test after episode 10
// collapses to -50 and 400 + e comes back from episode 12 on.
protocol::JobResult shaped_result(const std::string& job_id) {
  protocol::JobResult r;
  r.job_id = job_id;
  r.build_id = "test build";
  for (int e = 0; e < 40; ++e) {
    r.learning.push_back({e, 50, double(e), double(e) / 2, e >= 30 ? 2 : e >= 10 ? 1 : 0});
    const double test = e == 10 || e == 11 ? -50.0 : e >= 12 ? 400.0 + e : 10.0 * e;
    r.tests.push_back({e, 0, 50, test - 1, 0.0});
    r.tests.push_back({e, 1, 50, test + 1, 0.0});
  }
  r.transfers = {{10, 1}, {30, 2}};
  r.final_actor = {{0.5}, {}, {1.0}, {1.0}, 39};
  r.best_actor = r.final_actor;
  return r;
}

}  // namespace

TEST_CASE("transfer shocks: the returns before and after each transfer and within the window", "[store]") {
  const auto shocks = protocol::transfer_shocks(shaped_result("j"));
  REQUIRE(shocks.size() == 2);
  const protocol::TransferShock& first = shocks[0];
  CHECK(first.stage == 1);
  CHECK(first.episode == 10);
  CHECK(first.train_before == 9.0);
  CHECK(first.test_before == 90.0);  // the mean of the two test episodes
  CHECK(first.train_after == 10.0);
  CHECK(first.test_after == -50.0);
  CHECK(first.test_min_window == -50.0);
  CHECK(first.test_max_window == 429.0);  // episodes 10 .. 29
  CHECK(shocks[1].test_max_window == 439.0);  // the window stops at the curve's end (episode 39)
  // The result JSON carries them; reading it back ignores them (they are derived from the curves).
  const nlohmann::json j = protocol::to_json(shaped_result("j"));
  CHECK(j["transfers"][0]["shock"]["test_before"] == 90.0);
  CHECK(j["transfers"][1]["shock"]["train_after"] == 30.0);
  CHECK(protocol::parse_job_result(j, "r.json").transfers == shaped_result("j").transfers);
}

TEST_CASE("the store's transfer_shocks view gives the numbers of the result, and a configuration summary", "[store]") {
  store::Store s = store::Store::open(":memory:");
  std::vector<store::NewJob> jobs;
  for (std::uint64_t seed = 0; seed < 3; ++seed) {
    protocol::JobSpec spec = protocol::parse_job_spec(nlohmann::json::parse(
        R"({"algorithm": {"name": "dummy"}, "transfer": {"method": "initialization"},
            "development": {"plan": [["dim0"], ["dim1"], ["dim2"]]}, "budget": {"learning_episodes": 40}})"), "spec");
    spec.seed = seed;
    jobs.push_back(ingest::to_new_job(sweep::expanded_job(spec, {"grid", "c"})));
  }
  (void)s.add_sweep("x", "", 0, "", jobs, 0.0);
  std::vector<protocol::JobResult> results;
  for (int k = 0; k < 3; ++k) {
    auto lease = s.lease_next("w1", "L", 0.0, 10.0);
    REQUIRE(lease);
    results.push_back(shaped_result(lease->job_id));
    if (k == 2)  // this seed had no gait: its test return before the first transfer is 90 + 100
      for (auto& t : results.back().tests)
        if (t.episode == 9) t.return_ += 100;
    REQUIRE(s.record_result(results.back(), 1.0) == store::RecordOutcome::recorded);
  }
  for (const auto& r : results) {
    const auto expected = protocol::transfer_shocks(r);
    store::Query q = s.database().query(
        "SELECT stage, episode, train_before, test_before, train_after, test_after, test_max_window, "
        "test_min_window FROM transfer_shocks WHERE job_id = ?1 ORDER BY stage");
    q->bind(1, r.job_id);
    for (const auto& e : expected) {
      REQUIRE(q->step());
      CHECK(q->column_int(0) == e.stage);
      CHECK(q->column_int(1) == e.episode);
      CHECK(q->column_double(2) == *e.train_before);
      CHECK(q->column_double(3) == *e.test_before);
      CHECK(q->column_double(4) == *e.train_after);
      CHECK(q->column_double(5) == *e.test_after);
      CHECK(q->column_double(6) == *e.test_max_window);
      CHECK(q->column_double(7) == *e.test_min_window);
    }
    CHECK_FALSE(q->step());
  }
  // The report reads them through the view and summarises them: a gait is a test return of at least 150 here.
  const auto configs = report::load_configurations(s, {});
  REQUIRE(configs.size() == 1);
  const auto summary = report::summarize_shocks(configs[0].runs, 150.0);
  REQUIRE(summary.size() == 2);
  CHECK(summary[0].reached == 3);
  CHECK(summary[0].median_before == 90.0);
  CHECK(summary[0].median_after == -50.0);
  CHECK(summary[0].median_drop == 140.0);
  CHECK(summary[0].gaits_before == 1);  // only the seed at 190
  CHECK(summary[0].gaits_kept == 1);    // 429 within the window is more than half of 190
  // Transfer 2: 429 before, 430 after; every run had a gait and kept it.
  CHECK(summary[1].median_drop == -1.0);
  CHECK(summary[1].gaits_before == 3);
  CHECK(summary[1].gaits_kept == 3);
  CHECK(report::summarize_shocks(configs[0].runs, 1000.0)[0].gaits_before == 0);
}

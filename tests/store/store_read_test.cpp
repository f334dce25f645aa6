// The store's read API (store_read*.hpp) on a real database file: a sweep of three jobs (one done, one failed, one
// pending) written through the Store API, and the typed answers about it, about unknown sweeps and jobs.
#include <catch2/catch.hpp>

#include <cstdint>

#include "fixtures/store_fixture.hpp"
#include "sprout/store/store_read.hpp"
#include "sprout/store/store_read_curves.hpp"
#include "sprout/store/store_read_jobs.hpp"
#include "sprout/store/store_read_tables.hpp"

using namespace sprout;
using sprout::testing::make_job;
using sprout::testing::make_result;
using sprout::testing::TempDir;

namespace {

// cfgA-s0 done (4 episodes, 2 tests each, a transfer at episode 2), cfgA-s1 failed, cfgB-s0 pending; one worker.
store::Store small_store(const TempDir& dir) {
  auto s = store::Store::open(dir.file("read.db"));
  s.add_sweep("alpha", "the sweep", 3, "name: alpha", {make_job("cfgA", 0), make_job("cfgA", 1), make_job("cfgB", 0)},
              1000.0);
  REQUIRE(s.record_result(make_result("cfgA-s0", 4, 2), 1001.0) == store::RecordOutcome::recorded);
  const auto lease = s.lease_next("w1", "L1", 1002.0, 60.0);
  REQUIRE(lease);
  REQUIRE(lease->job_id == "cfgA-s1");
  REQUIRE(s.record_failure({lease->job_id, "w1", "L1"}, "crash", "boom", 1, 1003.0) ==
          store::FailureOutcome::failed);
  s.upsert_worker("w1", "{\"host\":\"h\"}", 2, 1004.0);
  return s;
}

}  // namespace

TEST_CASE("store_read: sweeps, counts and builds", "[store]") {
  TempDir dir;
  auto s = small_store(dir);
  CHECK(store::has_sweep(s, "alpha"));
  CHECK_FALSE(store::has_sweep(s, "nope"));
  CHECK_FALSE(store::sweep_info(s, "nope"));
  const auto info = store::sweep_info(s, "alpha");
  REQUIRE(info);
  CHECK(info->description == "the sweep");
  CHECK(info->priority == 3);
  CHECK(info->state == "active");
  CHECK(info->created == 1000.0);
  const store::RowCounts rows = store::row_counts(s);
  CHECK(rows.sweeps == 1);
  CHECK(rows.jobs == 3);
  CHECK(rows.results == 1);
  CHECK(rows.curve_rows > 0);
  CHECK(rows.workers == 1);
  CHECK(store::mixed_builds(s).empty());
  const auto outcomes = store::run_outcomes(s, "alpha");
  REQUIRE(outcomes.size() == 1);
  CHECK(outcomes[0].label == "cfgA");
  CHECK(outcomes[0].seed == 0);
  CHECK_FALSE(outcomes[0].diverged);
  CHECK_FALSE(outcomes[0].fell);  // every test episode of the fixture's result has 50 steps
  CHECK(store::run_outcomes(s, "nope").empty());
}

TEST_CASE("store_read: one job, and an unknown one", "[store]") {
  TempDir dir;
  auto s = small_store(dir);
  CHECK(store::job_ids_with_prefix(s, "cfgB") == std::vector<std::string>{"cfgB-s0"});
  CHECK(store::job_ids_with_prefix(s, "cfg").size() == 2);  // ambiguous: two are enough to tell
  CHECK(store::job_ids_with_prefix(s, "zzz").empty());

  CHECK_FALSE(store::job_detail(s, "nope"));
  CHECK_FALSE(store::result_of(s, "nope"));
  CHECK(store::memberships_of(s, "nope").empty());
  CHECK(store::curve_of(s, "nope").empty());
  CHECK(store::transfer_episodes(s, "nope").empty());

  const auto done = store::job_detail(s, "cfgA-s0");
  REQUIRE(done);
  CHECK(done->configuration == "cfgA");
  CHECK(done->seed == 0);
  CHECK(done->state == "done");
  CHECK(done->spec == make_job("cfgA", 0).spec);
  CHECK_FALSE(done->lease_owner);
  const auto failed = store::job_detail(s, "cfgA-s1");
  REQUIRE(failed);
  CHECK(failed->state == "failed");
  CHECK(failed->last_error_class == "crash");
  CHECK(failed->last_error == "boom");

  const auto places = store::memberships_of(s, "cfgA-s0");
  REQUIRE(places.size() == 1);
  CHECK(places[0].sweep == "alpha");
  CHECK(places[0].block == "grid");
  CHECK(places[0].label == "cfgA");

  const auto result = store::result_of(s, "cfgA-s0");
  REQUIRE(result);
  CHECK(result->build_id == "sprout test build");
  CHECK(result->status == "completed");
  CHECK_FALSE(result->diverged_episode);
  CHECK(result->wall_time_s == 1.5);
  CHECK_FALSE(result->resumed_from);
  CHECK_FALSE(store::result_of(s, "cfgB-s0"));

  const auto curve = store::curve_of(s, "cfgA-s0");
  REQUIRE(curve.size() == 4);
  CHECK(curve[2].episode == 2);
  CHECK(curve[2].tests == 2);
  REQUIRE(curve[2].test_return);
  CHECK(*curve[2].test_return == Approx(2.0));  // make_result: test return base + e
  CHECK(store::transfer_episodes(s, "cfgA-s0") == std::vector<std::int64_t>{2});

  const auto workers = store::workers_by_last_seen(s, 10);
  REQUIRE(workers.size() == 1);
  CHECK(workers[0].id == "w1");
  CHECK(workers[0].slots == 2);
  CHECK(workers[0].last_seen == 1004.0);
}

TEST_CASE("store_read: the per-sweep tables", "[store]") {
  TempDir dir;
  auto s = small_store(dir);
  CHECK(store::sweep_progress_rows(s, std::string("nope")).empty());
  const auto progress = store::sweep_progress_rows(s, std::nullopt);
  REQUIRE(progress.size() == 1);
  CHECK(progress[0].sweep == "alpha");
  CHECK(progress[0].total == 3);
  CHECK(progress[0].jobs == store::Progress{1, 0, 1, 1, 0, 0});
  CHECK(progress[0].created_utc == "1970-01-01 00:16:40");

  const auto configs = store::configuration_summaries(s, "alpha");
  REQUIRE(configs.size() == 2);
  CHECK(configs[0].configuration == "cfgA");
  CHECK(configs[0].seeds == 2);
  CHECK(configs[0].done == 1);
  CHECK(configs[0].failed == 1);
  CHECK(configs[0].results == 1);
  CHECK(configs[0].mean_final);
  CHECK(configs[1].configuration == "cfgB");
  CHECK(configs[1].remaining == 1);
  CHECK_FALSE(configs[1].mean_final);  // no result yet
  CHECK(store::configuration_summaries(s, "nope").empty());
  CHECK(store::sweep_configurations_with_prefix(s, "alpha", "cfgB") == std::vector<std::string>{"cfgB"});
  CHECK(store::sweep_configurations_with_prefix(s, "alpha", "cfg").size() == 2);

  const auto seeds = store::seed_returns(s, "alpha", std::nullopt);
  REQUIRE(seeds.size() == 1);
  CHECK(seeds[0].job_id == "cfgA-s0");
  CHECK(seeds[0].status == "completed");
  CHECK(seeds[0].final_episode == 3);
  CHECK(seeds[0].transfers == 1);
  CHECK(store::seed_returns(s, "alpha", std::string("cfgB")).empty());

  const auto failures = store::sweep_failures(s, "alpha");
  REQUIRE(failures.size() == 1);
  CHECK(failures[0].job_id == "cfgA-s1");
  CHECK(failures[0].error_class == "crash");
  CHECK(failures[0].message == "boom");
  CHECK_FALSE(failures[0].diverged_episode);
  CHECK(store::recent_failures(s, "alpha", 50).size() == 1);
  CHECK(store::recent_failures(s, "nope", 50).empty());
  const auto all = store::all_failures(s);
  REQUIRE(all.size() == 1);
  CHECK(all[0].sweeps == "alpha");
}

TEST_CASE("store_read: the report's rows, streamed", "[store]") {
  TempDir dir;
  auto s = small_store(dir);
  std::vector<store::SelectedJob> jobs;
  store::for_each_selected_job(s, {{"alpha"}, 0, INT64_MAX}, [&](const store::SelectedJob& j) {
    CHECK_FALSE(j.spec.empty());
    jobs.push_back(j);
    jobs.back().spec = {};  // valid only during the callback
  });
  REQUIRE(jobs.size() == 3);
  int with_result = 0;
  std::int64_t done_key = 0;
  for (const auto& j : jobs)
    if (j.received) {
      ++with_result;
      done_key = j.key;
      CHECK(j.build_id == "sprout test build");
    }
  CHECK(with_result == 1);
  int unknown = 0;
  store::for_each_selected_job(s, {{"nope"}, 0, INT64_MAX}, [&](const store::SelectedJob&) { ++unknown; });
  CHECK(unknown == 0);

  int rows = 0;
  store::for_each_curve_row(s, done_key, store::CurveReturns::undiscounted, true, [&](const store::CurveRow& r) {
    ++rows;
    CHECK(r.test == r.test_undiscounted);
  });
  CHECK(rows == 8);  // 4 episodes x 2 test episodes

  std::vector<store::TransferShockRow> shocks;
  store::for_each_transfer_shock(s, {{}, 0, INT64_MAX}, [&](const store::TransferShockRow& t) { shocks.push_back(t); });
  REQUIRE(shocks.size() == 1);
  CHECK(shocks[0].job_key == done_key);
  CHECK(shocks[0].stage == 1);
  CHECK(shocks[0].episode == 2);
}

TEST_CASE("forget_checkpoints drops the rows, and a pending job keeps its sweep's checkpoints", "[store]") {
  TempDir dir;
  auto s = small_store(dir);
  s.record_checkpoint("cfgA-s0", {4, dir.file("ckpt"), 10, "w1"}, 1005.0);
  CHECK(store::prunable_checkpoints(s).empty());  // cfgB-s0 of the same sweep may still run
  s.forget_checkpoints({"cfgA-s0"});
  CHECK_FALSE(s.checkpoint_of("cfgA-s0"));
}

TEST_CASE("store_read: a run whose final test episode ends before its longest one fell at its end", "[store]") {
  TempDir dir;
  auto s = store::Store::open(dir.file("fell.db"));
  s.add_sweep("falls", "", 0, "{}", {make_job("c", 0), make_job("c", 1)}, 1000.0);
  auto fallen = make_result("c-s0", 4, 1, -10.0);
  fallen.tests.back().steps = 7;  // the head touched the ground at step 7 of 50
  REQUIRE(s.record_result(fallen, 1001.0) == store::RecordOutcome::recorded);
  REQUIRE(s.record_result(make_result("c-s1", 4, 1), 1002.0) == store::RecordOutcome::recorded);
  const auto runs = store::run_outcomes(s, "falls");
  REQUIRE(runs.size() == 2);
  CHECK(runs[0].seed == 0);
  CHECK(runs[0].fell);
  CHECK_FALSE(runs[1].fell);
  CHECK(runs[1].final_test_return == 3.0);  // make_result: base + the last episode
}

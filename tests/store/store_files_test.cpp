// The store's files: readers beside a writer (WAL), snapshot, merge, and the views of schema/README.md.
#include <catch2/catch.hpp>

#include <cmath>

#include "fixtures/store_fixture.hpp"

using namespace sprout;
using sprout::testing::count;
using sprout::testing::make_job;
using sprout::testing::make_jobs;
using sprout::testing::make_result;
using sprout::testing::TempDir;
using store::JobState;
using store::Store;

TEST_CASE("a read-only reader sees committed data while the writer holds a write transaction", "[store]") {
  TempDir dir;
  const std::string path = dir.file("live.db");
  Store writer = Store::open(path);
  (void)writer.add_sweep("x", "", 0, "", make_jobs("c", 3), 0.0);
  Store reader = Store::open_read_only(path);
  CHECK(reader.read_only());
  CHECK(reader.progress("x")->pending == 3);
  {
    store::Transaction open_write(writer.database());
    writer.database().exec("UPDATE jobs SET state = 'leased' WHERE id = 'c-s0'");
    // Not committed: the reader sees the last commit and is not blocked ("database is locked" would throw).
    CHECK(reader.progress("x")->pending == 3);
    CHECK(count(reader, "SELECT COUNT(*) FROM jobs") == 3);
    open_write.commit();
  }
  CHECK(reader.progress("x")->pending == 2);
  // Writes through a read-only store are refused before reaching SQLite.
  CHECK_THROWS_AS(reader.add_sweep("y", "", 0, "", {}, 0.0), store::StoreError);
  CHECK_THROWS_AS(reader.lease_next("w", "L", 0.0, 1.0), store::StoreError);
  CHECK_THROWS_AS(reader.database().exec("DELETE FROM jobs"), store::StoreError);  // and SQLite refuses too
}

TEST_CASE("a transaction that is not committed rolls back", "[store]") {
  Store s = Store::open(":memory:");
  (void)s.add_sweep("x", "", 0, "", make_jobs("c", 1), 0.0);
  {
    store::Transaction tx(s.database());
    s.database().exec("DELETE FROM sweep_jobs");
  }
  CHECK(count(s, "SELECT COUNT(*) FROM sweep_jobs") == 1);
}

TEST_CASE("snapshot writes a consistent copy that opens as a store", "[store]") {
  TempDir dir;
  Store s = Store::open(dir.file("main.db"));
  (void)s.add_sweep("x", "", 0, "", make_jobs("c", 2), 0.0);
  REQUIRE(s.record_result(make_result("c-s0", 10), 1.0) == store::RecordOutcome::recorded);
  s.snapshot(dir.file("snap.db"));
  Store copy = Store::open_read_only(dir.file("snap.db"));
  CHECK(copy.progress("x") == store::Progress{1, 0, 1, 0, 0, 0});
  CHECK(count(copy, "SELECT COUNT(*) FROM curves") == 10);
  CHECK_THROWS_AS(s.snapshot(dir.file("main.db")), store::StoreError);
  // A read-only store snapshots too.
  copy.snapshot(dir.file("snap2.db"));
  Store copy2 = Store::open_read_only(dir.file("snap2.db"));
  CHECK(count(copy2, "SELECT COUNT(*) FROM results") == 1);
}

TEST_CASE("merge copies what this database lacks, each job and result once", "[store]") {
  TempDir dir;
  // Cluster A ran seeds 0-1 of the baseline; cluster B seeds 1-2 of it and an EWC configuration.
  Store a = Store::open(dir.file("a.db"));
  (void)a.add_sweep("fig5", "", 1, "", make_jobs("base", 2), 0.0);
  REQUIRE(a.record_result(make_result("base-s0", 10, 1, 0.0), 1.0) == store::RecordOutcome::recorded);
  REQUIRE(a.record_result(make_result("base-s1", 10, 1, 0.0), 1.0) == store::RecordOutcome::recorded);
  {
    Store b = Store::open(dir.file("b.db"));
    (void)b.add_sweep("fig5", "", 1, "", make_jobs("base", 2, 1), 0.0);  // base-s1, base-s2
    (void)b.add_sweep("fig6", "", 0, "", make_jobs("ewc", 1), 0.0);
    REQUIRE(b.record_result(make_result("base-s1", 10, 1, 100.0), 2.0) == store::RecordOutcome::recorded);
    REQUIRE(b.record_result(make_result("base-s2", 12, 1, 0.0), 2.0) == store::RecordOutcome::recorded);
    REQUIRE(b.lease_next("wb", "L", 3.0, 10.0));  // ewc-s0 leased in B
  }
  const auto report = a.merge(dir.file("b.db"), 10.0);
  CHECK(report.sweeps == 1);        // fig6
  CHECK(report.jobs == 2);          // base-s2, ewc-s0
  CHECK(report.memberships == 2);   // fig5/base-s2, fig6/ewc-s0 (fig5/base-s1 already here)
  CHECK(report.results == 1);       // base-s2
  CHECK(report.curve_rows == 12);
  CHECK(report.kept_ours == 1);     // base-s1
  CHECK(count(a, "SELECT COUNT(*) FROM jobs") == 4);
  CHECK(count(a, "SELECT COUNT(*) FROM results") == 3);
  CHECK(count(a, "SELECT COUNT(*) FROM curves") == 32);
  CHECK(count(a, "SELECT COUNT(*) FROM actors") == 6);
  CHECK(count(a, "SELECT COUNT(*) FROM transfers") == 3);
  // Ours kept for base-s1 (base 0, not B's 100).
  CHECK(count(a, "SELECT COUNT(*) FROM seed_returns WHERE job_id = 'base-s1' AND final_test_return = 9") == 1);
  CHECK(a.job("base-s2")->state == JobState::done);
  CHECK(a.job("ewc-s0")->state == JobState::pending);  // B's lease is not ours
  CHECK_FALSE(a.job("ewc-s0")->lease_owner);
  CHECK(a.progress("fig5") == store::Progress{0, 0, 3, 0, 0, 0});
  CHECK(a.progress("fig6") == store::Progress{1, 0, 0, 0, 0, 0});
  // Merging again adds nothing.
  const auto again = a.merge(dir.file("b.db"), 11.0);
  CHECK(again.jobs + again.sweeps + again.memberships + again.results + again.curve_rows == 0);
  CHECK(again.kept_ours == 2);
  CHECK(count(a, "SELECT COUNT(*) FROM pragma_database_list WHERE name = 'other'") == 0);  // detached
  CHECK_THROWS_AS(a.merge(dir.file("missing.db"), 12.0), store::StoreError);
}

TEST_CASE("the views answer the common questions", "[store]") {
  Store s = Store::open(":memory:");
  (void)s.add_sweep("fig5", "", 2, "", make_jobs("base", 3), 0.0);
  (void)s.add_sweep("fig6", "", 1, "", make_jobs("ewc", 2), 0.0);
  // Test return of episode e is base + e (mean over 2 tests); the best is the last episode unless a dip.
  REQUIRE(s.record_result(make_result("base-s0", 10, 2, 0.0), 1.0) == store::RecordOutcome::recorded);
  auto dip = make_result("base-s1", 10, 2, 5.0);
  for (auto& t : dip.tests)
    if (t.episode == 9) t.return_ = -1.0;  // final 9th episode dips below the best (episode 8: 13)
  REQUIRE(s.record_result(dip, 1.0) == store::RecordOutcome::recorded);
  auto other_build = make_result("ewc-s0", 4, 1, 0.0);
  other_build.build_id = "another build";
  REQUIRE(s.record_result(other_build, 1.0) == store::RecordOutcome::recorded);
  REQUIRE(s.record_result(make_result("ewc-s1", 4, 1, 0.0), 1.0) == store::RecordOutcome::recorded);
  REQUIRE(s.lease_next("w1", "L", 2.0, 30.0));  // base-s2
  s.upsert_worker("w1", "{}", 1, 2.0);

  SECTION("sweep_progress") {
    store::Query q = s.database().query(
        "SELECT sweep, total, pending, leased, done FROM sweep_progress ORDER BY sweep");
    REQUIRE(q->step());
    CHECK(q->column_text(0) == "fig5");
    CHECK(q->column_int(1) == 3);
    CHECK(q->column_int(2) == 0);
    CHECK(q->column_int(3) == 1);
    CHECK(q->column_int(4) == 2);
    REQUIRE(q->step());
    CHECK(q->column_int(4) == 2);
  }
  SECTION("seed_returns: final and best test return per configuration and seed") {
    store::Query q = s.database().query(
        "SELECT seed, final_episode, final_test_return, best_test_return, best_episode, episodes, transfers "
        "FROM seed_returns WHERE configuration = 'base' ORDER BY seed");
    REQUIRE(q->step());
    CHECK(q->column_int(0) == 0);
    CHECK(q->column_int(1) == 9);
    CHECK(q->column_double(2) == 9.0);
    CHECK(q->column_double(3) == 9.0);
    CHECK(q->column_int(5) == 10);
    CHECK(q->column_int(6) == 1);
    REQUIRE(q->step());
    CHECK(q->column_int(0) == 1);
    CHECK(q->column_double(2) == -1.0);
    CHECK(q->column_double(3) == 13.0);
    CHECK(q->column_int(4) == 8);
    CHECK_FALSE(q->step());  // seed 2 has no result yet
  }
  SECTION("configuration_returns, sweep_configurations and mixed_builds") {
    store::Query q = s.database().query(
        "SELECT seeds, mean_final_test_return, mean_best_test_return, builds FROM configuration_returns "
        "WHERE configuration = 'base'");
    REQUIRE(q->step());
    CHECK(q->column_int(0) == 2);
    CHECK(q->column_double(1) == 4.0);
    CHECK(q->column_double(2) == 11.0);
    CHECK(q->column_int(3) == 1);
    CHECK(count(s, "SELECT COUNT(*) FROM mixed_builds WHERE configuration = 'ewc' AND builds = 2") == 1);
    CHECK(count(s, "SELECT COUNT(*) FROM mixed_builds") == 1);
    CHECK(count(s, "SELECT remaining FROM sweep_configurations WHERE sweep = 'fig5' AND configuration = 'base'")
          == 1);
  }
  SECTION("curve_points, episode_tests, job_status and active_leases") {
    CHECK(count(s, "SELECT COUNT(*) FROM curve_points WHERE configuration = 'base' AND seed = 1") == 20);
    CHECK(count(s, "SELECT COUNT(*) FROM episode_tests e JOIN jobs j ON j.key = e.job "
                   "WHERE j.id = 'base-s0' AND tests = 2") == 10);
    CHECK(count(s, "SELECT COUNT(*) FROM job_status WHERE sweeps = 'fig5' AND state = 'leased'") == 1);
    CHECK(count(s, "SELECT COUNT(*) FROM active_leases WHERE worker = 'w1' AND worker_last_seen = 2") == 1);
  }
}

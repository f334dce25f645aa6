// The durable store: schema stamping and migrations, sweeps, the queue, results. Real SQLite files in a temp
// directory (in-memory where WAL is irrelevant).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <sstream>

#include "sprout/store/schema.hpp"
#include "fixtures/store_fixture.hpp"

using namespace sprout;
using sprout::testing::count;
using sprout::testing::make_job;
using sprout::testing::make_jobs;
using sprout::testing::make_result;
using sprout::testing::TempDir;
using store::JobState;
using store::Store;

namespace {

std::int64_t pragma(Store& s, const std::string& name) { return s.database().pragma_int("PRAGMA " + name); }

// Runs `sql` on a raw connection to `path` (outside the Store).
void raw_exec(const std::string& path, const std::string& sql) {
  store::Database db(path, 0x6 /* SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE */, 1000);
  db.exec(sql);
}

}  // namespace

TEST_CASE("a new store is stamped with the application id and the current version, in WAL mode", "[store]") {
  TempDir dir;
  Store s = Store::open(dir.file("a.db"));
  CHECK(pragma(s, "application_id") == store::kApplicationId);
  CHECK(pragma(s, "user_version") == store::schema_version());
  CHECK(pragma(s, "foreign_keys") == 1);
  CHECK(pragma(s, "synchronous") == 1);  // NORMAL
  store::Query q = s.database().query("PRAGMA journal_mode");
  REQUIRE(q->step());
  CHECK(q->column_text(0) == "wal");
}

TEST_CASE("the embedded schema is schema/*.sql", "[store]") {
  REQUIRE(store::migrations().size() >= 2);
  int version = 1;
  for (const auto& m : store::migrations()) {
    CHECK(m.version == version++);
    std::ifstream in(std::string(SPROUT_SOURCE_DIR) + "/schema/" + m.name);
    REQUIRE(in);
    std::stringstream text;
    text << in.rdbuf();
    CHECK(text.str() == m.sql);
  }
  CHECK(store::schema_version() == static_cast<int>(store::migrations().size()));
}

TEST_CASE("opening a file of another application or a newer version fails naming expected and actual", "[store]") {
  TempDir dir;
  SECTION("another application_id") {
    raw_exec(dir.file("other.db"), "PRAGMA application_id = 1234; CREATE TABLE t (x);");
    try {
      (void)Store::open(dir.file("other.db"));
      FAIL("no error");
    } catch (const store::SchemaError& e) {
      CHECK(e.context().value == "0x000004d2");
      CHECK(e.context().expected.find("0x53505254") != std::string::npos);
      CHECK(std::string(e.what()).find("not a Sprout database") != std::string::npos);
    }
  }
  SECTION("a database of another program without application_id") {
    raw_exec(dir.file("plain.db"), "CREATE TABLE t (x);");
    CHECK_THROWS_AS(Store::open(dir.file("plain.db")), store::SchemaError);
    CHECK_THROWS_AS(Store::open_read_only(dir.file("plain.db")), store::SchemaError);
  }
  SECTION("a newer version") {
    { (void)Store::open(dir.file("new.db")); }
    raw_exec(dir.file("new.db"), "PRAGMA user_version = " + std::to_string(store::schema_version() + 1));
    for (bool read_only : {false, true}) {
      try {
        (void)(read_only ? Store::open_read_only(dir.file("new.db")) : Store::open(dir.file("new.db")));
        FAIL("no error");
      } catch (const store::SchemaError& e) {
        CHECK(e.context().value == std::to_string(store::schema_version() + 1));
        CHECK(e.context().expected == (read_only ? std::to_string(store::schema_version())
                                                 : "a version <= " + std::to_string(store::schema_version())));
        CHECK(e.context().file == dir.file("new.db"));
      }
    }
  }
  SECTION("a missing file, read-only") {
    CHECK_THROWS_AS(Store::open_read_only(dir.file("missing.db")), store::StoreError);
  }
}

TEST_CASE("a version-1 file is migrated forward on open and keeps its data", "[store]") {
  TempDir dir;
  const std::string path = dir.file("v1.db");
  {
    store::Database db(path, 0x6, 1000);
    store::migrate(db, 1);
    CHECK(db.pragma_int("PRAGMA user_version") == 1);
    db.exec("INSERT INTO sweeps (name, created) VALUES ('old', 0);"
            "INSERT INTO jobs (id, configuration, spec, env, algorithm, method, seed, created, updated) "
            "VALUES ('j1', 'c', '{}', 'point_mass', 'ddpg', 'none', 0, 0, 0);"
            "INSERT INTO sweep_jobs (sweep, job) VALUES (1, 1);");
  }
  // A reader cannot migrate: it asks for a read-write open first.
  try {
    (void)Store::open_read_only(path);
    FAIL("no error");
  } catch (const store::SchemaError& e) {
    CHECK(e.context().value == "1");
    CHECK(e.context().expected == std::to_string(store::schema_version()));
  }
  Store s = Store::open(path);
  CHECK(pragma(s, "user_version") == store::schema_version());
  CHECK(s.progress("old") == store::Progress{1, 0, 0, 0, 0, 0});  // the view of 002 sees the old rows
  (void)Store::open_read_only(path);
}

TEST_CASE("add_sweep is idempotent, adds only new seeds, and stores a shared job once", "[store]") {
  Store s = Store::open(":memory:");
  auto jobs = make_jobs("base", 3);
  auto r1 = s.add_sweep("fig5", "figure 5", 1, "{source}", jobs, 10.0);
  CHECK(r1.new_sweep);
  CHECK(r1.new_jobs == 3);
  CHECK(r1.new_memberships == 3);

  auto r2 = s.add_sweep("fig5", "figure 5", 1, "{source}", jobs, 11.0);
  CHECK_FALSE(r2.new_sweep);
  CHECK(r2.new_jobs == 0);
  CHECK(r2.new_memberships == 0);

  auto more = make_jobs("base", 5);  // seeds 0..4: 3 and 4 are new
  auto r3 = s.add_sweep("fig5", "figure 5", 1, "{source}", more, 12.0);
  CHECK(r3.new_jobs == 2);
  CHECK(r3.new_memberships == 2);

  auto shared = make_jobs("base", 2);
  auto ewc = make_jobs("ewc", 2);
  shared.insert(shared.end(), ewc.begin(), ewc.end());
  auto r4 = s.add_sweep("fig6", "figure 6", 0, "{other}", shared, 13.0);
  CHECK(r4.new_jobs == 2);
  CHECK(r4.new_memberships == 4);
  CHECK(count(s, "SELECT COUNT(*) FROM jobs") == 7);
  CHECK(count(s, "SELECT COUNT(*) FROM sweep_jobs") == 9);
  CHECK(count(s, "SELECT COUNT(*) FROM sweep_jobs m JOIN jobs j ON j.key = m.job WHERE j.id = 'base-s0'") == 2);
  CHECK(s.progress("fig5")->total() == 5);
  CHECK(s.progress("fig6")->total() == 4);
  CHECK_FALSE(s.progress("nope"));

  auto clash = make_job("base", 0);
  clash.spec = "{different}";
  CHECK_THROWS_AS(s.add_sweep("fig7", "", 0, "", {clash}, 14.0), store::StoreError);
  CHECK_FALSE(s.progress("fig7"));  // rolled back
}

TEST_CASE("lease_next follows sweep priority, then creation order", "[store]") {
  Store s = Store::open(":memory:");
  (void)s.add_sweep("low", "", 0, "", make_jobs("low", 2), 1.0);
  (void)s.add_sweep("high", "", 5, "", make_jobs("high", 2), 2.0);
  // A job of the low sweep also in a higher one runs at the higher priority.
  (void)s.add_sweep("mid", "", 3, "", {make_job("low", 1)}, 3.0);
  std::vector<std::string> order;
  while (auto lease = s.lease_next("w1", "L", 100.0, 60.0)) {
    CHECK(lease->expiry == 160.0);
    CHECK(lease->attempts == 0);
    CHECK_FALSE(lease->spec.empty());
    order.push_back(lease->job_id);
  }
  CHECK(order == std::vector<std::string>{"high-s0", "high-s1", "low-s1", "low-s0"});
  // Re-prioritising a sweep reorders its pending jobs; cancelling a sweep drops its priority from shared jobs.
  (void)s.add_sweep("later", "", 0, "", make_jobs("later", 2), 4.0);
  CHECK(s.set_sweep_priority("later", 1));
  CHECK_FALSE(s.set_sweep_priority("nope", 1));
  (void)s.add_sweep("top", "", 9, "", {make_job("later", 0)}, 5.0);
  CHECK(s.job("later-s0")->priority == 9);
  REQUIRE(s.cancel_sweep("top", 6.0));
  CHECK(s.job("later-s0")->priority == 1);
  CHECK(s.job("later-s0")->state == JobState::pending);
  auto row = s.job("high-s0");
  REQUIRE(row);
  CHECK(row->state == JobState::leased);
  CHECK(row->lease_owner == "w1");
  CHECK(row->lease_expiry == 160.0);
  CHECK(s.progress("high")->leased == 2);
}

TEST_CASE("expired leases are re-queued with an attempt charged, then fail at the maximum", "[store]") {
  Store s = Store::open(":memory:");
  (void)s.add_sweep("x", "", 0, "", {make_job("c", 0)}, 0.0);
  const int max_attempts = 2;

  auto l1 = s.lease_next("w1", "L1", 0.0, 10.0);
  REQUIRE(l1);
  CHECK(l1->lease_id == "L1");
  CHECK(s.renew_lease({"c-s0", "w1", "L1"}, 20.0));
  CHECK_FALSE(s.renew_lease({"c-s0", "w2", "L1"}, 30.0));   // not w2's
  CHECK_FALSE(s.renew_lease({"c-s0", "w1", "L0"}, 30.0));   // not that lease
  CHECK(s.expire_leases(15.0, max_attempts).requeued.empty());  // renewed to 20

  auto e1 = s.expire_leases(25.0, max_attempts);
  CHECK(e1.requeued == std::vector<std::string>{"c-s0"});
  CHECK(e1.failed.empty());
  CHECK(s.job("c-s0")->state == JobState::pending);
  CHECK(s.job("c-s0")->attempts == 1);
  CHECK(s.job("c-s0")->lease_owner == "w1");  // the last lease, for a reclaim
  CHECK_FALSE(s.job("c-s0")->lease_expiry);
  CHECK_FALSE(s.renew_lease({"c-s0", "w1", "L1"}, 40.0));  // no longer a lease

  auto l2 = s.lease_next("w2", "L2", 30.0, 10.0);
  REQUIRE(l2);
  CHECK(l2->attempts == 1);
  auto e2 = s.expire_leases(50.0, max_attempts);
  CHECK(e2.failed == std::vector<std::string>{"c-s0"});
  auto row = s.job("c-s0");
  CHECK(row->state == JobState::failed);
  CHECK(row->attempts == 2);
  CHECK(row->last_error_class == "lease_expired");
  CHECK(row->last_error->find("w2") != std::string::npos);
  CHECK_FALSE(s.lease_next("w3", "L", 60.0, 10.0));
}

TEST_CASE("hand back re-queues without an attempt - grace and reclaim keep a restarted coordinator's leases",
          "[store]") {
  Store s = Store::open(":memory:");
  (void)s.add_sweep("x", "", 0, "", make_jobs("c", 4), 0.0);
  auto a = s.lease_next("w1", "La", 0.0, 10.0);
  auto b = s.lease_next("w1", "Lb", 0.0, 10.0);
  auto c = s.lease_next("w2", "Lc", 0.0, 10.0);
  auto d = s.lease_next("w1", "Ld", 0.0, 10.0);
  REQUIRE((a && b && c && d));
  CHECK_FALSE(s.hand_back(a->job_id, "w2", 1.0));  // not w2's
  CHECK(s.hand_back(a->job_id, "w1", 1.0));
  CHECK(s.job(a->job_id)->state == JobState::pending);
  CHECK(s.job(a->job_id)->attempts == 0);
  CHECK_FALSE(s.hand_back(a->job_id, "w1", 1.0));  // already back
  CHECK(s.leases_of("w1").size() == 2);

  // The coordinator was down past the expiry: grace first, so that nothing expires (or counts) yet.
  CHECK(s.grace_all_leases(100.0 + 30.0) == 3);
  CHECK(s.expire_leases(100.0, 3).requeued.empty());
  CHECK(s.job(b->job_id)->lease_expiry == 130.0);
  // w1 re-registers holding b: it keeps it under its lease id only. The handed-back a is nobody's lease now.
  CHECK_FALSE(s.reclaim_lease({b->job_id, "w1", "La"}, 160.0));
  CHECK_FALSE(s.reclaim_lease({b->job_id, "w2", "Lb"}, 160.0));
  CHECK(s.reclaim_lease({b->job_id, "w1", "Lb"}, 160.0));
  CHECK_FALSE(s.reclaim_lease({a->job_id, "w1", "La"}, 160.0));
  CHECK(s.job(a->job_id)->state == JobState::pending);
  // d expires (charged) while w1 is away; back with it before anyone else took it, w1 keeps it.
  auto expired = s.expire_leases(140.0, 3).requeued;
  std::sort(expired.begin(), expired.end());
  CHECK(expired == std::vector<std::string>{c->job_id, d->job_id});
  CHECK(s.reclaim_lease({d->job_id, "w1", "Ld"}, 170.0));
  CHECK(s.job(d->job_id)->state == JobState::leased);
  CHECK(s.job(d->job_id)->attempts == 1);
  // c expired too, and another worker took it: w2's old lease is gone for good.
  REQUIRE(s.lease_next("w3", "La2", 141.0, 10.0)->job_id == a->job_id);
  REQUIRE(s.lease_next("w3", "Lc2", 141.0, 10.0)->job_id == c->job_id);
  CHECK_FALSE(s.reclaim_lease({c->job_id, "w2", "Lc"}, 170.0));
  CHECK(s.hand_back_all("w1", 141.0) == 2);
  CHECK(s.job(b->job_id)->attempts == 0);
}

TEST_CASE("a result is stored exactly once with its curves, transfers and actors", "[store]") {
  Store s = Store::open(":memory:");
  (void)s.add_sweep("x", "", 0, "", make_jobs("c", 2), 0.0);
  auto lease = s.lease_next("w1", "L", 0.0, 10.0);
  REQUIRE(lease);
  const auto r = make_result(lease->job_id, 20, 2);
  // The lease expired and moved on: the first complete result still counts, whatever lease it carries.
  (void)s.expire_leases(50.0, 5);
  CHECK(s.record_result(r, 60.0) == store::RecordOutcome::recorded);
  CHECK(s.record_result(make_result(lease->job_id, 5), 61.0) == store::RecordOutcome::duplicate);
  CHECK(s.record_result(r, 62.0) == store::RecordOutcome::duplicate);
  CHECK(s.record_result(make_result("no-such-job", 3), 63.0) == store::RecordOutcome::unknown_job);

  CHECK(s.job(lease->job_id)->state == JobState::done);
  CHECK(count(s, "SELECT COUNT(*) FROM results") == 1);
  CHECK(count(s, "SELECT COUNT(*) FROM curves") == 40);  // 20 episodes x 2 tests
  CHECK(count(s, "SELECT COUNT(*) FROM curves WHERE train_return IS NOT NULL") == 20);
  CHECK(count(s, "SELECT COUNT(*) FROM curves WHERE test_index = 1 AND train_return IS NULL") == 20);
  CHECK(count(s, "SELECT COUNT(*) FROM transfers WHERE episode = 10 AND stage = 1") == 1);
  CHECK(count(s, "SELECT COUNT(*) FROM actors") == 2);
  CHECK(count(s, "SELECT COUNT(*) FROM results WHERE build_id = 'sprout test build' AND wall_time_s = 1.5") == 1);
  // Actor blobs are little-endian doubles.
  store::Query q = s.database().query("SELECT parameters, bn_running, episode FROM actors WHERE which = 'final'");
  REQUIRE(q->step());
  const auto blob = q->column_blob(0);
  REQUIRE(blob.size() == 3 * sizeof(double));
  double x[3];
  std::memcpy(x, blob.data(), sizeof x);
  CHECK(x[0] == 0.5);
  CHECK(x[1] == -0.25);
  CHECK(q->column_blob(1).size() == 3 * sizeof(double));
  CHECK(q->column_int(2) == 19);
  // The job stays done: no failure or lease can touch it.
  CHECK(s.record_failure({lease->job_id, "w1", "L"}, "crash", "late", 3, 70.0) == store::FailureOutcome::ignored);
  CHECK(s.job(lease->job_id)->state == JobState::done);
}

TEST_CASE("a diverged result and a curve without tests are stored as such", "[store]") {
  Store s = Store::open(":memory:");
  (void)s.add_sweep("x", "", 0, "", make_jobs("c", 1), 0.0);
  auto r = make_result("c-s0", 7, 0);
  r.status = protocol::JobStatus::diverged;
  r.diverged_episode = 6;
  r.diverged_reason = "non-finite critic loss";
  CHECK(s.record_result(r, 1.0) == store::RecordOutcome::recorded);
  CHECK(s.job("c-s0")->state == JobState::diverged);
  CHECK(count(s, "SELECT COUNT(*) FROM curves WHERE test_return IS NULL AND test_index = 0") == 7);
  CHECK(count(s, "SELECT COUNT(*) FROM results WHERE diverged_episode = 6 AND "
                 "diverged_reason = 'non-finite critic loss'") == 1);
  CHECK(count(s, "SELECT COUNT(*) FROM failures WHERE error_class = 'diverged' AND diverged_episode = 6") == 1);
}

TEST_CASE("curve rows do not depend on the order of the result's rows - a bad result stores nothing", "[store]") {
  Store s = Store::open(":memory:");
  (void)s.add_sweep("x", "", 0, "", make_jobs("c", 2), 0.0);
  auto r = make_result("c-s0", 6, 2);
  std::reverse(r.learning.begin(), r.learning.end());
  std::reverse(r.tests.begin(), r.tests.end());
  r.tests.push_back({-1, 0, 50, 7.0, 7.0});  // a test before the first learning episode: no train columns
  CHECK(s.record_result(r, 1.0) == store::RecordOutcome::recorded);
  CHECK(count(s, "SELECT COUNT(*) FROM curves") == 13);
  CHECK(count(s, "SELECT COUNT(*) FROM curves WHERE episode = -1 AND train_return IS NULL") == 1);
  CHECK(count(s, "SELECT COUNT(*) FROM curves WHERE test_index = 0 AND episode >= 0 AND train_return = episode / "
                 "2.0 AND test_return = episode") == 6);
  // Two test rows with the same (episode, index) violate the key: the whole result is rolled back.
  auto bad = make_result("c-s1", 4, 1);
  bad.tests.push_back(bad.tests.front());
  CHECK_THROWS_AS(s.record_result(bad, 2.0), store::StoreError);
  CHECK(s.job("c-s1")->state == JobState::pending);
  CHECK(count(s, "SELECT COUNT(*) FROM results") == 1);
  CHECK(count(s, "SELECT COUNT(*) FROM curves") == 13);
  CHECK(count(s, "SELECT COUNT(*) FROM actors") == 2);
  bad.tests.pop_back();
  CHECK(s.record_result(bad, 3.0) == store::RecordOutcome::recorded);
}

TEST_CASE("failures retry up to the maximum, then fail with the last error", "[store]") {
  Store s = Store::open(":memory:");
  (void)s.add_sweep("x", "", 0, "", make_jobs("c", 1), 0.0);
  REQUIRE(s.lease_next("w", "L1", 0.0, 10.0));
  CHECK(s.record_failure({"c-s0", "w", "L1"}, "runtime", "first", 2, 1.0) == store::FailureOutcome::requeued);
  CHECK(s.job("c-s0")->state == JobState::pending);
  CHECK(s.record_failure({"c-s0", "w", "L1"}, "runtime", "late", 2, 1.5) == store::FailureOutcome::ignored);
  REQUIRE(s.lease_next("w", "L2", 2.0, 10.0));
  CHECK(s.record_failure({"c-s0", "w", "L1"}, "runtime", "stale", 2, 2.5) == store::FailureOutcome::ignored);
  CHECK(s.record_failure({"c-s0", "v", "L2"}, "runtime", "forged", 2, 2.5) == store::FailureOutcome::ignored);
  CHECK(s.job("c-s0")->attempts == 1);
  CHECK(s.record_failure({"c-s0", "w", "L2"}, "crash", "second", 2, 3.0) == store::FailureOutcome::failed);
  auto row = s.job("c-s0");
  CHECK(row->state == JobState::failed);
  CHECK(row->attempts == 2);
  CHECK(row->last_error_class == "crash");
  CHECK(row->last_error == "second");
  CHECK(s.record_failure({"c-s0", "w", "L2"}, "x", "y", 2, 4.0) == store::FailureOutcome::ignored);
  CHECK(s.record_failure({"nope", "w", "L2"}, "x", "y", 2, 4.0) == store::FailureOutcome::unknown_job);
  CHECK(s.progress("x")->failed == 1);
}

TEST_CASE("cancel spares jobs of other active sweeps - retry re-queues failed, cancelled and diverged jobs",
          "[store]") {
  Store s = Store::open(":memory:");
  (void)s.add_sweep("a", "", 0, "", make_jobs("c", 4), 0.0);  // c-s0..c-s3
  (void)s.add_sweep("b", "", 0, "", {make_job("c", 0)}, 0.0);  // shares c-s0
  auto l = s.lease_next("w", "L", 1.0, 10.0);  // c-s0
  auto l2 = s.lease_next("w", "L", 1.0, 10.0);  // c-s1
  REQUIRE((l && l2));
  REQUIRE(l2->job_id == "c-s1");
  auto r = make_result("c-s2", 3);
  r.status = protocol::JobStatus::diverged;
  r.diverged_episode = 2;
  r.diverged_reason = "blow-up";
  REQUIRE(s.record_result(r, 2.0) == store::RecordOutcome::recorded);

  auto cancelled = s.cancel_sweep("a", 3.0);
  REQUIRE(cancelled);
  CHECK(*cancelled == std::vector<std::string>{"c-s1", "c-s3"});  // c-s0 is still wanted by b
  CHECK(s.job("c-s0")->state == JobState::leased);
  CHECK(s.job("c-s1")->state == JobState::cancelled);
  CHECK_FALSE(s.job("c-s1")->lease_owner);
  CHECK_FALSE(s.hand_back("c-s1", "w", 4.0));
  CHECK(s.progress("a") == store::Progress{0, 1, 0, 0, 1, 2});
  CHECK_FALSE(s.cancel_sweep("nope", 3.0));
  // A result for a cancelled job that arrives anyway is kept.
  CHECK(s.record_result(make_result("c-s1", 3), 4.0) == store::RecordOutcome::recorded);

  CHECK(s.retry_sweep("a", false, 5.0) == 1);  // c-s3
  CHECK(s.job("c-s3")->state == JobState::pending);
  CHECK(s.job("c-s2")->state == JobState::diverged);
  CHECK(s.retry_sweep("a", true, 6.0) == 1);  // c-s2, its result deleted
  CHECK(s.job("c-s2")->state == JobState::pending);
  CHECK(count(s, "SELECT COUNT(*) FROM results r JOIN jobs j ON j.key = r.job WHERE j.id = 'c-s2'") == 0);
  CHECK(count(s, "SELECT COUNT(*) FROM curves c JOIN jobs j ON j.key = c.job WHERE j.id = 'c-s2'") == 0);
  CHECK_FALSE(s.retry_sweep("nope", true, 6.0));
  CHECK(s.progress("a") == store::Progress{2, 1, 1, 0, 0, 0});
}

TEST_CASE("retry of failed jobs resets attempts and errors - re-adding a cancelled sweep resumes it", "[store]") {
  Store s = Store::open(":memory:");
  (void)s.add_sweep("a", "", 0, "", make_jobs("c", 2), 0.0);
  REQUIRE(s.lease_next("w", "L", 0.0, 1.0));
  CHECK(s.expire_leases(5.0, 1).failed.size() == 1);
  CHECK(s.retry_sweep("a", false, 6.0) == 1);
  auto row = s.job("c-s0");
  CHECK(row->state == JobState::pending);
  CHECK(row->attempts == 0);
  CHECK_FALSE(row->last_error);

  REQUIRE(s.cancel_sweep("a", 7.0)->size() == 2);
  CHECK_FALSE(s.lease_next("w", "L", 8.0, 1.0));
  auto again = s.add_sweep("a", "", 0, "", make_jobs("c", 2), 9.0);
  CHECK(again.requeued == 2);
  CHECK(s.lease_next("w", "L", 10.0, 1.0));
}

TEST_CASE("workers are registered, heartbeat and change state", "[store]") {
  Store s = Store::open(":memory:");
  s.upsert_worker("w1", R"({"host":"n1"})", 4, 10.0);
  CHECK(s.heartbeat_worker("w1", 20.0));
  CHECK_FALSE(s.heartbeat_worker("w2", 20.0));
  s.upsert_worker("w1", R"({"host":"n1","slurm":"42"})", 8, 30.0);
  CHECK(count(s, "SELECT COUNT(*) FROM workers WHERE first_seen = 10 AND last_seen = 30 AND slots = 8 "
                 "AND info LIKE '%slurm%'") == 1);
  CHECK(s.set_worker_state("w1", "draining"));
  CHECK(count(s, "SELECT COUNT(*) FROM workers WHERE state = 'draining'") == 1);
}

TEST_CASE("store operations inside an outer transaction are savepoints: one commit, rollbacks stay local", "[store]") {
  TempDir dir;
  Store s = Store::open(dir.file("nested.db"));
  (void)s.add_sweep("nested", "", 0, "", make_jobs("cfg", 3), 0.0);
  {
    store::Transaction outer(s.database());
    REQUIRE(s.lease_next("w1", "L", 1.0, 30.0));  // a nested transaction, committed as a savepoint
    // A nested transaction that is not committed rolls back only its own changes.
    {
      store::Transaction inner(s.database());
      s.database().query("UPDATE jobs SET state = 'cancelled' WHERE state = 'pending'")->run();
    }
    REQUIRE(s.database().in_transaction());
    CHECK(count(s, "SELECT COUNT(*) FROM jobs WHERE state = 'pending'") == 2);
    outer.commit();
  }
  CHECK_FALSE(s.database().in_transaction());
  Store again = Store::open(dir.file("nested.db"));
  CHECK(count(again, "SELECT COUNT(*) FROM jobs WHERE state = 'leased'") == 1);
  CHECK(count(again, "SELECT COUNT(*) FROM jobs WHERE state = 'pending'") == 2);
  // An outer transaction that is not committed undoes its savepoints too.
  {
    store::Transaction outer(s.database());
    REQUIRE(s.lease_next("w2", "L", 2.0, 30.0));
  }
  CHECK(count(s, "SELECT COUNT(*) FROM jobs WHERE state = 'leased'") == 1);
}

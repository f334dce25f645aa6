// Store: recording a job's result (results, curves, transfers, actors) in one transaction.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>

#include <nlohmann/json.hpp>

#include "sprout/store/store.hpp"
#include "store_internal.hpp"

namespace sprout::store {
namespace {

using protocol::JobResult;
using protocol::LearningEpisode;
using protocol::TestEpisode;
using detail::bind_doubles;

// Indexes of `v` in the order given by `less` (the identity when already sorted, the usual case).
template <class T, class Less>
std::vector<std::size_t> sorted_order(const std::vector<T>& v, Less less) {
  std::vector<std::size_t> order(v.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  if (!std::is_sorted(v.begin(), v.end(), less))
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return less(v[a], v[b]); });
  return order;
}

// Writes the curve rows of one result: one row per (learning episode, test index), the train columns on the
// first row of each episode only. Returns the rows written.
std::int64_t insert_curves(Database& db, std::int64_t job_key, const JobResult& r) {
  const auto learning = sorted_order(r.learning, [](const LearningEpisode& a, const LearningEpisode& b) {
    return a.episode < b.episode;
  });
  const auto tests = sorted_order(r.tests, [](const TestEpisode& a, const TestEpisode& b) {
    return a.episode != b.episode ? a.episode < b.episode : a.index < b.index;
  });
  Query q = db.query(
      "INSERT INTO curves (job, episode, test_index, steps, train_return, train_discounted_return, stage, "
      "test_steps, test_return, test_discounted_return, test_distance) "
      "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11)");
  Statement& s = *q;
  s.bind(1, job_key);
  std::int64_t rows = 0;
  auto write = [&](int episode, const LearningEpisode* l, const TestEpisode* t) {
    s.bind(2, episode);
    s.bind(3, t ? t->index : 0);
    if (l) {
      s.bind(4, l->steps);
      s.bind(5, l->return_);
      s.bind(6, l->discounted_return);
      s.bind(7, l->stage);
    } else {
      for (int c = 4; c <= 7; ++c) s.bind(c, std::nullopt);
    }
    if (t) {
      s.bind(8, t->steps);
      s.bind(9, t->return_);
      s.bind(10, t->discounted_return);
      if (std::isfinite(t->distance))
        s.bind(11, t->distance);
      else
        s.bind(11, std::nullopt);  // not measured (a result of a build before distances)
    } else {
      for (int c = 8; c <= 11; ++c) s.bind(c, std::nullopt);
    }
    s.run();
    s.rewind();  // keeps the bindings: only the changed columns are bound again
    ++rows;
  };
  std::size_t i = 0, k = 0;
  while (i < learning.size() || k < tests.size()) {
    const LearningEpisode* l = i < learning.size() ? &r.learning[learning[i]] : nullptr;
    const TestEpisode* t = k < tests.size() ? &r.tests[tests[k]] : nullptr;
    const int episode = !t || (l && l->episode <= t->episode) ? l->episode : t->episode;
    if (l && l->episode != episode) l = nullptr;
    if (l) ++i;
    bool any_test = false;
    while (k < tests.size() && r.tests[tests[k]].episode == episode) {
      write(episode, any_test ? nullptr : l, &r.tests[tests[k]]);
      any_test = true;
      ++k;
    }
    if (!any_test) write(episode, l, nullptr);
  }
  return rows;
}

void insert_actor(Database& db, std::int64_t job_key, const char* which, const protocol::ActorSnapshot& a) {
  Query q = db.query(
      "INSERT INTO actors (job, which, episode, parameters, bn_running, state_mask, action_mask) "
      "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)");
  q->bind(1, job_key);
  q->bind(2, which);
  q->bind(3, a.episode);
  bind_doubles(*q, 4, a.parameters);
  bind_doubles(*q, 5, a.bn_running);
  bind_doubles(*q, 6, a.state_mask);
  bind_doubles(*q, 7, a.action_mask);
  q->run();
}

}  // namespace

RecordOutcome Store::record_result(const JobResult& r, UnixSeconds now) {
  require_writable("record a result");
  Transaction tx(*db_);
  std::int64_t key = 0;
  {
    Query q = db_->query("SELECT key, EXISTS (SELECT 1 FROM results WHERE job = jobs.key) FROM jobs WHERE id = ?1");
    q->bind(1, r.job_id);
    if (!q->step()) return RecordOutcome::unknown_job;
    if (q->column_int(1) != 0) return RecordOutcome::duplicate;
    key = q->column_int(0);
  }
  const bool diverged = r.status == protocol::JobStatus::diverged;
  {
    Query q = db_->query(
        "INSERT INTO results (job, build_id, status, diverged_episode, diverged_reason, wall_time_s, received, "
        "resumed_from) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)");
    q->bind(1, key);
    q->bind(2, r.build_id);
    q->bind(3, diverged ? "diverged" : "completed");
    if (diverged) {
      q->bind(4, r.diverged_episode.value_or(-1));
      q->bind(5, r.diverged_reason);
    }
    q->bind(6, r.wall_time_s);
    q->bind(7, now);
    if (!r.resumed_from.empty()) q->bind(8, nlohmann::json(r.resumed_from).dump());
    q->run();
  }
  {
    Query q = db_->query("DELETE FROM checkpoints WHERE job = ?1");  // a finished job is never resumed
    q->bind(1, key);
    q->run();
  }
  insert_curves(*db_, key, r);
  for (const auto& t : r.transfers) {
    Query q = db_->query("INSERT INTO transfers (job, stage, episode) VALUES (?1, ?2, ?3)");
    q->bind(1, key);
    q->bind(2, t.stage);
    q->bind(3, t.episode);
    q->run();
  }
  insert_actor(*db_, key, "final", r.final_actor);
  insert_actor(*db_, key, "best", r.best_actor);
  {
    Query q = db_->query(
        "UPDATE jobs SET state = ?2, lease_owner = NULL, lease_expiry = NULL, lease_id = NULL, updated = ?3 WHERE key = ?1");
    q->bind(1, key);
    q->bind(2, diverged ? "diverged" : "done");
    q->bind(3, now);
    q->run();
  }
  tx.commit();
  return RecordOutcome::recorded;
}

}  // namespace sprout::store

#include "sprout/store/store_read.hpp"

#include "store_internal.hpp"

namespace sprout::store {

namespace {
std::string text_or_empty(Store& store, const char* sql, const std::string& key) {
  auto q = store.database().query(sql);
  q->bind(1, key);
  return q->step() ? q->column_text(0) : "";
}
}  // namespace

std::string sweep_source(Store& store, const std::string& sweep) {
  return text_or_empty(store, "SELECT source FROM sweeps WHERE name = ?1", sweep);
}

std::string job_spec_text(Store& store, const std::string& job_id) {
  return text_or_empty(store, "SELECT spec FROM jobs WHERE id = ?1", job_id);
}

std::vector<std::string> sweep_names(Store& store) {
  auto q = store.database().query("SELECT name FROM sweeps ORDER BY priority DESC, name");
  return detail::first_column_texts(q);
}

std::vector<RungCount> rung_counts(Store& store, const std::string& sweep) {
  auto q = store.database().query(
      "SELECT j.rung, COUNT(*), SUM(j.state IN ('done', 'diverged')) FROM sweep_jobs m JOIN sweeps s ON s.id = "
      "m.sweep JOIN jobs j ON j.key = m.job WHERE s.name = ?1 AND (j.keep_state = 1 OR j.rung > 0) "
      "GROUP BY j.rung ORDER BY j.rung");
  q->bind(1, sweep);
  std::vector<RungCount> out;
  while (q->step()) out.push_back({static_cast<int>(q->column_int(0)), q->column_int(1), q->column_int(2)});
  return out;
}

RecentResults results_since(Store& store, UnixSeconds since) {
  auto q = store.database().query(
      "SELECT COUNT(*), COALESCE(MIN(received), 0), COALESCE(MAX(received), 0) FROM results WHERE received > ?1");
  q->bind(1, since);
  q->step();
  return {q->column_int(0), q->column_double(1), q->column_double(2)};
}

RecentResults sweep_results_since(Store& store, const std::string& sweep, UnixSeconds since) {
  auto q = store.database().query(
      "SELECT COUNT(*), COALESCE(MIN(r.received), 0), COALESCE(MAX(r.received), 0) FROM sweep_jobs m JOIN sweeps s "
      "ON s.id = m.sweep JOIN results r ON r.job = m.job WHERE s.name = ?1 AND r.received > ?2");
  q->bind(1, sweep);
  q->bind(2, since);
  q->step();
  return {q->column_int(0), q->column_double(1), q->column_double(2)};
}

std::vector<std::string> active_search_sweeps(Store& store) {
  auto q = store.database().query(
      "SELECT DISTINCT s.name FROM sweeps s JOIN sweep_jobs m ON m.sweep = s.id JOIN jobs j ON j.key = m.job "
      "WHERE j.keep_state = 1 AND s.state = 'active'");
  return detail::first_column_texts(q);
}

std::vector<std::string> search_sweeps_of(Store& store, const std::string& job_id) {
  auto q = store.database().query(
      "SELECT s.name FROM jobs j JOIN sweep_jobs m ON m.job = j.key JOIN sweeps s ON s.id = m.sweep "
      "WHERE j.id = ?1 AND j.keep_state = 1");
  q->bind(1, job_id);
  return detail::first_column_texts(q);
}

std::optional<SweepInfo> sweep_info(Store& store, const std::string& sweep) {
  auto q = store.database().query("SELECT description, priority, state, created FROM sweeps WHERE name = ?1");
  q->bind(1, sweep);
  if (!q->step()) return std::nullopt;
  return SweepInfo{q->column_text(0), q->column_int(1), q->column_text(2), q->column_double(3)};
}

bool has_sweep(Store& store, const std::string& sweep) {
  auto q = store.database().query("SELECT 1 FROM sweeps WHERE name = ?1");
  q->bind(1, sweep);
  return q->step();
}

RowCounts row_counts(Store& store) {
  auto q = store.database().query(
      "SELECT (SELECT COUNT(*) FROM sweeps), (SELECT COUNT(*) FROM jobs), (SELECT COUNT(*) FROM results), "
      "(SELECT COUNT(*) FROM curves), (SELECT COUNT(*) FROM workers)");
  q->step();
  return {q->column_int(0), q->column_int(1), q->column_int(2), q->column_int(3), q->column_int(4)};
}

std::vector<MixedBuild> mixed_builds(Store& store) {
  auto q = store.database().query("SELECT configuration, builds, build_ids FROM mixed_builds ORDER BY configuration");
  std::vector<MixedBuild> out;
  while (q->step()) out.push_back({q->column_text(0), q->column_int(1), q->column_text(2)});
  return out;
}

std::vector<PrunableCheckpoint> prunable_checkpoints(Store& store) {
  auto q = store.database().query(
      "SELECT j.id, c.path, c.bytes FROM checkpoints c JOIN jobs j ON j.key = c.job "
      "WHERE j.state IN ('done', 'diverged') AND NOT EXISTS (SELECT 1 FROM sweep_jobs m JOIN sweep_jobs o ON "
      "o.sweep = m.sweep JOIN jobs k ON k.key = o.job WHERE m.job = j.key AND k.state IN ('pending', 'leased'))");
  std::vector<PrunableCheckpoint> out;
  while (q->step()) out.push_back({q->column_text(0), q->column_text(1), q->column_int(2)});
  return out;
}

std::vector<RunOutcome> run_outcomes(Store& store, const std::string& sweep) {
  auto q = store.database().query(
      "SELECT j.configuration, m.block, m.label, j.seed, r.status = 'diverged', sr.best_test_return,"
      "       sr.final_test_return, sr.transfers, sr.wall_time_s,"
      "       (SELECT MIN(c.test_steps) FROM curves c WHERE c.job = j.key AND c.episode = sr.final_episode) <"
      "       (SELECT MAX(c.test_steps) FROM curves c WHERE c.job = j.key)"
      " FROM sweep_jobs m JOIN sweeps s ON s.id = m.sweep JOIN jobs j ON j.key = m.job"
      " JOIN results r ON r.job = j.key JOIN seed_returns sr ON sr.job_id = j.id"
      " WHERE s.name = ?1 ORDER BY m.block, m.label, j.configuration, j.seed");
  q->bind(1, sweep);
  std::vector<RunOutcome> out;
  while (q->step()) {
    RunOutcome o{q->column_text(0), q->column_text(1), q->column_text(2)};
    o.seed = static_cast<std::uint64_t>(q->column_int(3));
    o.diverged = q->column_int(4) != 0;
    o.best_test_return = q->column_double(5);
    o.final_test_return = q->column_double(6);
    o.transfers = q->column_int(7);
    o.wall_time_s = q->column_double(8);
    o.fell = q->column_int(9) != 0;
    out.push_back(std::move(o));
  }
  return out;
}

}  // namespace sprout::store

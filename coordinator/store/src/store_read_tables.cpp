#include "sprout/store/store_read_tables.hpp"

#include "store_internal.hpp"

namespace sprout::store {

using detail::optional_double;
using detail::optional_int;

namespace {

// The sweep's (?1) jobs with their block and label, as a CTE.
constexpr std::string_view kMembers =
    "WITH members AS (SELECT j.key, j.id, j.configuration, j.seed, j.state, m.block, m.label FROM sweeps s "
    "JOIN sweep_jobs m ON m.sweep = s.id JOIN jobs j ON j.key = m.job WHERE s.name = ?1) ";

// The failure columns from `seed` on, at `c`: seed, state, attempts, error_class, diverged_episode, message,
// job_id, configuration.
void read_failure(const Statement& q, int c, Failure& f) {
  f.seed = q.column_int(c);
  f.state = q.column_text(c + 1);
  f.attempts = q.column_int(c + 2);
  f.error_class = q.column_optional_text(c + 3);
  f.diverged_episode = optional_int(q, c + 4);
  f.message = q.column_optional_text(c + 5);
  f.job_id = q.column_text(c + 6);
  f.configuration = q.column_text(c + 7);
}

std::vector<Failure> failures_with_place(Query& q) {
  std::vector<Failure> out;
  while (q->step()) {
    Failure& f = out.emplace_back();
    f.block = q->column_text(0);
    f.label = q->column_text(1);
    read_failure(*q, 2, f);
  }
  return out;
}

}  // namespace

std::vector<SweepProgressRow> sweep_progress_rows(Store& store, const std::optional<std::string>& sweep) {
  auto q = store.database().query(
      "SELECT sweep, sweep_state, priority, total, pending, leased, done, failed, diverged, cancelled, "
      "strftime('%Y-%m-%d %H:%M:%S', created, 'unixepoch') AS created_utc FROM sweep_progress "
      "WHERE ?1 IS NULL OR sweep = ?1 ORDER BY created_utc, sweep");
  q->bind(1, sweep);
  std::vector<SweepProgressRow> out;
  while (q->step())
    out.push_back({q->column_text(0), q->column_text(1), q->column_int(2), q->column_int(3),
                   Progress{q->column_int(4), q->column_int(5), q->column_int(6), q->column_int(7), q->column_int(8),
                            q->column_int(9)},
                   q->column_text(10)});
  return out;
}

std::vector<ConfigurationSummary> configuration_summaries(Store& store, const std::string& sweep) {
  auto q = store.database().query(std::string(kMembers) +
      ", returns AS (SELECT sr.configuration, COUNT(*) AS results, "
      "AVG(sr.final_test_return) AS mean_final, MIN(sr.final_test_return) AS min_final, "
      "MAX(sr.final_test_return) AS max_final, AVG(sr.best_test_return) AS mean_best, "
      "MIN(sr.best_test_return) AS min_best, MAX(sr.best_test_return) AS max_best, "
      "COUNT(DISTINCT sr.build_id) AS builds "
      "FROM seed_returns sr WHERE sr.job_id IN (SELECT id FROM members) GROUP BY sr.configuration) "
      "SELECT MIN(m.block) AS block, MIN(m.label) AS label, COUNT(*), SUM(m.state = 'done'), "
      "SUM(m.state = 'diverged'), SUM(m.state IN ('pending', 'leased')), SUM(m.state = 'failed'), "
      "SUM(m.state = 'cancelled'), COALESCE(MAX(r.results), 0), MAX(r.mean_final), MAX(r.min_final), "
      "MAX(r.max_final), MAX(r.mean_best), MAX(r.min_best), MAX(r.max_best), COALESCE(MAX(r.builds), 0), "
      "m.configuration FROM members m LEFT JOIN returns r ON r.configuration = m.configuration "
      "GROUP BY m.configuration ORDER BY block, label, m.configuration");
  q->bind(1, sweep);
  std::vector<ConfigurationSummary> out;
  while (q->step())
    out.push_back({q->column_text(0), q->column_text(1), q->column_int(2), q->column_int(3), q->column_int(4),
                   q->column_int(5), q->column_int(6), q->column_int(7), q->column_int(8), optional_double(*q, 9),
                   optional_double(*q, 10), optional_double(*q, 11), optional_double(*q, 12),
                   optional_double(*q, 13), optional_double(*q, 14), q->column_int(15), q->column_text(16)});
  return out;
}

std::vector<std::string> sweep_configurations_with_prefix(Store& store, const std::string& sweep,
                                                          const std::string& prefix) {
  auto q = store.database().query(std::string(kMembers) +
      "SELECT DISTINCT configuration FROM members WHERE substr(configuration, 1, length(?2)) = ?2 LIMIT 2");
  q->bind(1, sweep);
  q->bind(2, prefix);
  return detail::first_column_texts(q);
}

std::vector<SeedReturn> seed_returns(Store& store, const std::string& sweep,
                                     const std::optional<std::string>& configuration) {
  auto q = store.database().query(std::string(kMembers) +
      "SELECT m.block, m.label, sr.seed, sr.status, sr.final_episode, sr.final_test_return, sr.best_test_return, "
      "sr.best_episode, sr.final_test_discounted_return, sr.best_test_discounted_return, sr.episodes, "
      "sr.transfers, sr.wall_time_s, "
      "(SELECT r.resumed_from FROM results r JOIN jobs j ON j.key = r.job WHERE j.id = sr.job_id), "
      "sr.build_id, sr.job_id, sr.configuration "
      "FROM members m JOIN seed_returns sr ON sr.job_id = m.id "
      "WHERE ?2 IS NULL OR m.configuration = ?2 ORDER BY m.block, m.label, m.configuration, sr.seed");
  q->bind(1, sweep);
  q->bind(2, configuration);
  std::vector<SeedReturn> out;
  while (q->step())
    out.push_back({q->column_text(0), q->column_text(1), q->column_int(2), q->column_text(3), optional_int(*q, 4),
                   optional_double(*q, 5), optional_double(*q, 6), optional_int(*q, 7), optional_double(*q, 8),
                   optional_double(*q, 9), q->column_int(10), q->column_int(11), q->column_double(12),
                   q->column_optional_text(13), q->column_text(14), q->column_text(15), q->column_text(16)});
  return out;
}

std::vector<Failure> sweep_failures(Store& store, const std::string& sweep) {
  auto q = store.database().query(std::string(kMembers) +
      "SELECT m.block, m.label, f.seed, f.state, f.attempts, f.error_class, f.diverged_episode, f.message, "
      "f.job_id, f.configuration FROM members m JOIN failures f ON f.job_id = m.id "
      "ORDER BY m.block, m.label, f.configuration, f.seed");
  q->bind(1, sweep);
  return failures_with_place(q);
}

std::vector<Failure> recent_failures(Store& store, const std::string& sweep, int limit) {
  auto q = store.database().query(std::string(kMembers) +
      "SELECT m.block, m.label, f.seed, f.state, f.attempts, f.error_class, f.diverged_episode, f.message, "
      "f.job_id, f.configuration FROM members m JOIN failures f ON f.job_id = m.id JOIN jobs j ON j.key = m.key "
      "ORDER BY j.updated DESC, j.key DESC LIMIT ?2");
  q->bind(1, sweep);
  q->bind(2, limit);
  return failures_with_place(q);
}

std::vector<Failure> all_failures(Store& store) {
  auto q = store.database().query(
      "SELECT (SELECT group_concat(s.name, ',') FROM jobs j JOIN sweep_jobs m ON m.job = j.key "
      "JOIN sweeps s ON s.id = m.sweep WHERE j.id = f.job_id), f.seed, f.state, f.attempts, "
      "f.error_class, f.diverged_episode, f.message, f.job_id, f.configuration FROM failures f "
      "ORDER BY f.configuration, f.seed");
  std::vector<Failure> out;
  while (q->step()) {
    Failure& f = out.emplace_back();
    f.sweeps = q->column_optional_text(0);
    read_failure(*q, 1, f);
  }
  return out;
}

}  // namespace sprout::store

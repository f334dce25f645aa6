#include "sprout/store/store_read_jobs.hpp"

#include "store_internal.hpp"

namespace sprout::store {

using detail::optional_double;
using detail::optional_int;

// Hex ids sort below "g", so the range [prefix, prefix + "g") is exactly the ids with that prefix (an index scan).
std::vector<std::string> job_ids_with_prefix(Store& store, const std::string& prefix, int limit) {
  auto q = store.database().query("SELECT id FROM jobs WHERE id >= ?1 AND id < ?1 || 'g' ORDER BY id LIMIT ?2");
  q->bind(1, prefix);
  q->bind(2, limit);
  return detail::first_column_texts(q);
}

std::optional<JobDetail> job_detail(Store& store, const std::string& job_id) {
  auto q = store.database().query(
      "SELECT id, configuration, seed, state, attempts, priority, spec, last_error_class, last_error, "
      "lease_owner, lease_expiry FROM jobs WHERE id = ?1");
  q->bind(1, job_id);
  if (!q->step()) return std::nullopt;
  return JobDetail{q->column_text(0),           q->column_text(1),           q->column_int(2),
                   q->column_text(3),           q->column_int(4),            q->column_int(5),
                   q->column_text(6),           q->column_optional_text(7),  q->column_optional_text(8),
                   q->column_optional_text(9),  optional_double(*q, 10)};
}

std::vector<Membership> memberships_of(Store& store, const std::string& job_id) {
  auto q = store.database().query(
      "SELECT s.name, m.block, m.label FROM sweep_jobs m JOIN sweeps s ON s.id = m.sweep "
      "WHERE m.job = (SELECT key FROM jobs WHERE id = ?1) ORDER BY s.id");
  q->bind(1, job_id);
  std::vector<Membership> out;
  while (q->step()) out.push_back({q->column_text(0), q->column_text(1), q->column_text(2)});
  return out;
}

std::optional<ResultRow> result_of(Store& store, const std::string& job_id) {
  auto q = store.database().query(
      "SELECT build_id, status, diverged_episode, diverged_reason, wall_time_s, resumed_from "
      "FROM results WHERE job = (SELECT key FROM jobs WHERE id = ?1)");
  q->bind(1, job_id);
  if (!q->step()) return std::nullopt;
  return ResultRow{q->column_text(0), q->column_text(1), optional_int(*q, 2), q->column_optional_text(3),
                   q->column_double(4), q->column_optional_text(5)};
}

std::vector<CurveEpisode> curve_of(Store& store, const std::string& job_id) {
  auto q = store.database().query(
      "SELECT c.episode, MAX(c.stage), MAX(c.steps), MAX(c.train_return), MAX(c.train_discounted_return), "
      "AVG(c.test_return), AVG(c.test_discounted_return), AVG(c.test_steps), AVG(c.test_distance), "
      "COUNT(c.test_return) FROM curves c WHERE c.job = (SELECT key FROM jobs WHERE id = ?1) "
      "GROUP BY c.episode ORDER BY c.episode");
  q->bind(1, job_id);
  std::vector<CurveEpisode> out;
  while (q->step())
    out.push_back({q->column_int(0), optional_int(*q, 1), optional_int(*q, 2), optional_double(*q, 3),
                   optional_double(*q, 4), optional_double(*q, 5), optional_double(*q, 6), optional_double(*q, 7),
                   optional_double(*q, 8), q->column_int(9)});
  return out;
}

std::vector<std::int64_t> transfer_episodes(Store& store, const std::string& job_id) {
  auto q = store.database().query(
      "SELECT episode FROM transfers WHERE job = (SELECT key FROM jobs WHERE id = ?1) ORDER BY stage");
  q->bind(1, job_id);
  std::vector<std::int64_t> out;
  while (q->step()) out.push_back(q->column_int(0));
  return out;
}

std::vector<WorkerRow> workers_by_last_seen(Store& store, int limit) {
  auto q = store.database().query("SELECT id, info, slots, state, last_seen FROM workers ORDER BY last_seen DESC LIMIT ?1");
  q->bind(1, limit);
  std::vector<WorkerRow> out;
  while (q->step())
    out.push_back({q->column_text(0), q->column_text(1), q->column_int(2), q->column_text(3), q->column_double(4)});
  return out;
}

}  // namespace sprout::store

#include "sprout/store/store_read.hpp"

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
  std::vector<std::string> names;
  auto q = store.database().query("SELECT name FROM sweeps ORDER BY priority DESC, name");
  while (q->step()) names.push_back(q->column_text(0));
  return names;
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

std::vector<std::string> search_sweeps_of(Store& store, const std::string& job_id) {
  auto q = store.database().query(
      "SELECT s.name FROM jobs j JOIN sweep_jobs m ON m.job = j.key JOIN sweeps s ON s.id = m.sweep "
      "WHERE j.id = ?1 AND j.keep_state = 1");
  q->bind(1, job_id);
  std::vector<std::string> out;
  while (q->step()) out.push_back(q->column_text(0));
  return out;
}

}  // namespace sprout::store

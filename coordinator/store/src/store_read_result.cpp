#include "sprout/store/store_read_result.hpp"

#include <cmath>
#include <cstring>
#include <limits>

#include <nlohmann/json.hpp>

#include "sprout/protocol/job_json.hpp"
#include "store_internal.hpp"

namespace sprout::store {
namespace {

int as_int(std::int64_t v) { return static_cast<int>(v); }

}  // namespace

std::optional<StoredResult> stored_result(Store& store, const std::string& job_id) {
  Database& db = store.database();
  StoredResult out;
  protocol::JobResult& r = out.result;
  std::int64_t key = 0;
  {
    auto q = db.query(
        "SELECT j.key, j.id, j.spec, r.build_id, r.status, r.diverged_episode, r.diverged_reason, r.wall_time_s, "
        "r.resumed_from FROM jobs j JOIN results r ON r.job = j.key WHERE j.id = ?1");
    q->bind(1, job_id);
    if (!q->step()) return std::nullopt;
    key = q->column_int(0);
    r.job_id = q->column_text(1);
    r.spec = protocol::parse_job_spec(nlohmann::json::parse(q->column_text(2)), "the stored spec of job " + r.job_id);
    r.build_id = q->column_text(3);
    r.status = q->column_text(4) == "diverged" ? protocol::JobStatus::diverged : protocol::JobStatus::completed;
    if (const auto e = detail::optional_int(*q, 5)) r.diverged_episode = as_int(*e);
    r.diverged_reason = q->column_optional_text(6).value_or("");
    r.wall_time_s = q->column_double(7);
    if (const auto resumed = q->column_optional_text(8))
      for (const auto& e : nlohmann::json::parse(*resumed)) r.resumed_from.push_back(e.get<int>());
  }
  {
    // The train columns are on an episode's first row only (NULL on the others); a test's on every row that has one.
    auto q = db.query(
        "SELECT episode, test_index, steps, train_return, train_discounted_return, stage, test_steps, test_return, "
        "test_discounted_return, test_distance FROM curves WHERE job = ?1 ORDER BY episode, test_index");
    q->bind(1, key);
    while (q->step()) {
      const int episode = as_int(q->column_int(0));
      if (!q->is_null(3))
        r.learning.push_back({episode, as_int(q->column_int(2)), q->column_double(3), q->column_double(4),
                              as_int(q->column_int(5))});
      if (!q->is_null(7))
        r.tests.push_back({episode, as_int(q->column_int(1)), as_int(q->column_int(6)), q->column_double(7),
                           q->column_double(8),
                           q->is_null(9) ? std::numeric_limits<double>::quiet_NaN() : q->column_double(9)});
    }
  }
  {
    auto q = db.query("SELECT stage, episode FROM transfers WHERE job = ?1 ORDER BY stage");
    q->bind(1, key);
    while (q->step()) r.transfers.push_back({as_int(q->column_int(1)), as_int(q->column_int(0))});
  }
  {
    auto q = db.query(
        "SELECT which, episode, parameters, bn_running, state_mask, action_mask FROM actors WHERE job = ?1");
    q->bind(1, key);
    while (q->step()) {
      const bool best = q->column_text(0) == "best";
      protocol::ActorSnapshot& a = best ? r.best_actor : r.final_actor;
      a = {detail::column_doubles(*q, 2), detail::column_doubles(*q, 3), detail::column_doubles(*q, 4),
           detail::column_doubles(*q, 5), as_int(q->column_int(1))};
      (best ? out.has_best : out.has_final) = true;
    }
  }
  return out;
}

}  // namespace sprout::store

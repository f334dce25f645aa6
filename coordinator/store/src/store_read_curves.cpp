#include "sprout/store/store_read_curves.hpp"

#include <sqlite3.h>

#include <nlohmann/json.hpp>

#include "store_internal.hpp"

namespace sprout::store {

using detail::optional_double;
using detail::optional_int;

namespace {

// ?1: the selection's sweep names as a JSON array (NULL: every job), ?2 .. ?3: its seed range.
void bind_selection(Statement& s, const JobSelection& sel) {
  s.bind(1, sel.sweeps.empty() ? std::nullopt : std::optional<std::string>(nlohmann::json(sel.sweeps).dump()));
  s.bind(2, sel.min_seed);
  s.bind(3, sel.max_seed);
}

std::string_view text_view(const Statement& q, int column) {
  const auto* p = reinterpret_cast<const char*>(sqlite3_column_text(q.handle(), column));
  return p ? std::string_view(p, static_cast<std::size_t>(sqlite3_column_bytes(q.handle(), column))) : "";
}

// The curve columns per choice (CurveReturns, gaits): episode, train, test, then steps, distance, undiscounted.
constexpr const char* kCurveSql[2][2] = {
    {"SELECT episode, train_discounted_return, test_discounted_return FROM curves WHERE job = ?1",
     "SELECT episode, train_discounted_return, test_discounted_return, test_steps, test_distance, test_return "
     "FROM curves WHERE job = ?1"},
    {"SELECT episode, train_return, test_return FROM curves WHERE job = ?1",
     "SELECT episode, train_return, test_return, test_steps, test_distance, test_return FROM curves WHERE job = ?1"}};

constexpr const char* kShockColumns =
    "SELECT t.job, t.stage, t.episode, t.train_before, t.test_before, t.train_after, t.test_after, "
    "t.test_max_window, t.test_min_window ";
constexpr const char* kSweepTransfers =
    "FROM jobs j JOIN transfer_shocks t ON t.job = j.key WHERE j.seed BETWEEN ?2 AND ?3 AND j.key IN "
    "(SELECT m.job FROM sweep_jobs m JOIN sweeps s ON s.id = m.sweep JOIN json_each(?1) n ON s.name = n.value)";
constexpr const char* kAllTransfers =
    "FROM jobs j JOIN transfer_shocks t ON t.job = j.key WHERE j.seed BETWEEN ?2 AND ?3 AND ?1 IS NULL";

}  // namespace

void for_each_selected_job(Store& store, const JobSelection& selection,
                           const std::function<void(const SelectedJob&)>& row) {
  auto q = store.database().query(
      "SELECT j.key, j.id, j.configuration, j.spec, j.seed, j.state, m.block, m.label, r.build_id, "
      "r.diverged_episode, r.received FROM jobs j "
      "JOIN (SELECT job, MIN(block) AS block, MIN(label) AS label FROM sweep_jobs "
      "      WHERE ?1 IS NULL OR sweep IN (SELECT s.id FROM sweeps s JOIN json_each(?1) n ON s.name = n.value) "
      "      GROUP BY job) m ON m.job = j.key "
      "LEFT JOIN results r ON r.job = j.key WHERE j.seed BETWEEN ?2 AND ?3");
  bind_selection(*q, selection);
  SelectedJob job;
  while (q->step()) {
    job.key = q->column_int(0);
    job.id = q->column_text(1);
    job.configuration = q->column_text(2);
    job.spec = text_view(*q, 3);
    job.seed = q->column_int(4);
    job.state = q->column_text(5);
    job.block = q->column_text(6);
    job.label = q->column_text(7);
    job.build_id = q->column_text(8);
    job.diverged_episode = optional_int(*q, 9);
    job.received = optional_double(*q, 10);
    row(job);
  }
}

void for_each_curve_row(Store& store, std::int64_t job_key, CurveReturns returns, bool gaits,
                        const std::function<void(const CurveRow&)>& row) {
  auto q = store.database().query(kCurveSql[returns == CurveReturns::undiscounted][gaits]);
  q->bind(1, job_key);
  CurveRow r;
  while (q->step()) {
    r.episode = q->column_int(0);
    r.train = optional_double(*q, 1);
    r.test = optional_double(*q, 2);
    if (gaits) {
      r.test_steps = optional_double(*q, 3);
      r.test_distance = optional_double(*q, 4);
      r.test_undiscounted = optional_double(*q, 5);
    }
    row(r);
  }
}

void for_each_transfer_shock(Store& store, const JobSelection& selection,
                             const std::function<void(const TransferShockRow&)>& row) {
  auto q = store.database().query(std::string(kShockColumns) +
                                  (selection.sweeps.empty() ? kAllTransfers : kSweepTransfers));
  bind_selection(*q, selection);
  while (q->step())
    row({q->column_int(0), q->column_int(1), q->column_int(2), optional_double(*q, 3), optional_double(*q, 4),
         optional_double(*q, 5), optional_double(*q, 6), optional_double(*q, 7), optional_double(*q, 8)});
}

}  // namespace sprout::store

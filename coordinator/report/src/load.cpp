#include "sprout/report/load.hpp"

#include <cmath>
#include <limits>
#include <algorithm>
#include <exception>
#include <map>
#include <thread>
#include <tuple>
#include <unordered_map>

#include "sprout/protocol/job_json.hpp"
#include "sprout/sweep/plan_generator.hpp"
#include "sprout/util/error.hpp"

namespace sprout::report {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

RunState state_of(const std::string& job_state) {
  if (job_state == "done") return RunState::completed;
  if (job_state == "diverged") return RunState::diverged;
  if (job_state == "leased") return RunState::running;
  if (job_state == "failed") return RunState::failed;
  if (job_state == "cancelled") return RunState::cancelled;
  return RunState::pending;
}

// The job rows of the selection: ?1 a JSON array of sweep names (NULL: every job), ?2 .. ?3 the seed range.
constexpr const char* kJobsSql =
    "SELECT j.key, j.id, j.configuration, j.spec, j.seed, j.state, m.block, m.label, r.build_id, "
    "r.diverged_episode, r.received FROM jobs j "
    "JOIN (SELECT job, MIN(block) AS block, MIN(label) AS label FROM sweep_jobs "
    "      WHERE ?1 IS NULL OR sweep IN (SELECT s.id FROM sweeps s JOIN json_each(?1) n ON s.name = n.value) "
    "      GROUP BY job) m ON m.job = j.key "
    "LEFT JOIN results r ON r.job = j.key WHERE j.seed BETWEEN ?2 AND ?3";

// The transfers with their shocks (schema/003_transfer_shocks.sql) of the selection's jobs.
constexpr const char* kShockColumns =
    "SELECT t.job, t.stage, t.episode, t.train_before, t.test_before, t.train_after, t.test_after, "
    "t.test_max_window, t.test_min_window ";
constexpr const char* kSweepTransfersSql =
    "FROM jobs j JOIN transfer_shocks t ON t.job = j.key WHERE j.seed BETWEEN ?2 AND ?3 AND j.key IN "
    "(SELECT m.job FROM sweep_jobs m JOIN sweeps s ON s.id = m.sweep JOIN json_each(?1) n ON s.name = n.value)";
constexpr const char* kAllTransfersSql =
    "FROM jobs j JOIN transfer_shocks t ON t.job = j.key WHERE j.seed BETWEEN ?2 AND ?3 AND ?1 IS NULL";

void bind_selection(store::Statement& s, const Selection& sel) {
  s.bind(1, sel.sweeps.empty() ? std::nullopt : std::optional<std::string>(nlohmann::json(sel.sweeps).dump()));
  s.bind(2, sel.min_seed);
  s.bind(3, sel.max_seed);
}

void describe(Configuration& c, const std::string& spec_text, const std::string& source) {
  const protocol::JobSpec spec = protocol::parse_job_spec(nlohmann::json::parse(spec_text), source);
  c.spec = protocol::to_json(spec);
  c.spec.erase("seed");
  c.env = c.spec["env"]["name"].get<std::string>();
  c.algorithm = c.spec["algorithm"]["name"].get<std::string>();
  c.method = c.spec["transfer"]["method"].get<std::string>();
  c.plan = c.method == "none" ? "" : sweep::plan_label(spec.development.plan);
  c.episodes = static_cast<std::size_t>(spec.budget.learning_episodes);
}

// The description of a configuration (what describe() fills), from `from` to `to`.
void copy_description(const Configuration& from, Configuration& to) {
  to.spec = from.spec;
  to.env = from.env;
  to.algorithm = from.algorithm;
  to.method = from.method;
  to.plan = from.plan;
  to.episodes = from.episodes;
}

// Running sums of the test episodes of one learning episode: return, and with gaits steps, distance and the
// undiscounted return.
struct TestSum {
  double sum[4] = {0, 0, 0, 0};
  int count[4] = {0, 0, 0, 0};
};

// The curve rows of one run, in primary-key order (episode, test index): episode, train, test, and with gaits
// the test episode's steps, distance and undiscounted return.
std::string curve_sql(const Selection& sel) {
  std::string sql = sel.returns == Returns::discounted ? "SELECT episode, train_discounted_return, test_discounted_return"
                                                       : "SELECT episode, train_return, test_return";
  if (sel.gaits) sql += ", test_steps, test_distance, test_return";
  return sql + " FROM curves WHERE job = ?1";
}

// Fills one run's train and test series (test: the mean over the test episodes of each learning episode), and
// with gaits its test_steps, test_distance and test_undiscounted.
void read_curve(store::Database& db, const std::string& sql, bool gaits, std::int64_t key, Run& run,
                std::vector<TestSum>& sums) {
  sums.assign(run.test.size(), TestSum{});
  store::Query q = db.query(sql);
  q->bind(1, key);
  const int columns = gaits ? 4 : 1;
  while (q->step()) {
    const std::int64_t e = q->column_int(0);
    if (e < 0 || static_cast<std::size_t>(e) >= run.train.size()) continue;
    if (!q->is_null(1)) run.train[static_cast<std::size_t>(e)] = q->column_double(1);
    TestSum& sum = sums[static_cast<std::size_t>(e)];
    for (int c = 0; c < columns; ++c)
      if (!q->is_null(2 + c)) sum.sum[c] += q->column_double(2 + c), ++sum.count[c];
  }
  std::vector<double>* out[4] = {&run.test, &run.test_steps, &run.test_distance, &run.test_undiscounted};
  for (int c = 0; c < columns; ++c) {
    out[c]->assign(sums.size(), kNaN);
    for (std::size_t e = 0; e < sums.size(); ++e)
      if (sums[e].count[c] > 0) (*out[c])[e] = sums[e].sum[c] / sums[e].count[c];
  }
}

// Reads the runs' curves with one primary-key SELECT per run. The row scan is SQLite's cost (about 150 ns a
// row), so large selections are split over up to kReaders read-only connections in parallel; each result is
// immutable once its job is done, so every connection sees the same rows for the runs it was given.
constexpr std::size_t kReaders = 4;
constexpr std::size_t kRunsPerReader = 16;
void read_curves(store::Database& db, const Selection& sel, const std::vector<std::pair<std::int64_t, Run*>>& runs) {
  const std::string sql = curve_sql(sel);
  const std::size_t cores = std::max(1u, std::thread::hardware_concurrency());
  const std::size_t readers = db.path() == ":memory:" ? 1 : std::min({kReaders, cores, runs.size() / kRunsPerReader + 1});
  auto read_share = [&](store::Database& conn, std::size_t share) {
    std::vector<TestSum> sums;
    for (std::size_t i = share; i < runs.size(); i += readers) read_curve(conn, sql, sel.gaits, runs[i].first, *runs[i].second, sums);
  };
  if (readers == 1) return read_share(db, 0);
  std::vector<std::exception_ptr> errors(readers);
  std::vector<std::thread> threads;
  for (std::size_t r = 0; r < readers; ++r)
    threads.emplace_back([&, r] {
      try {
        store::Store reader = store::Store::open_read_only(db.path());
        read_share(reader.database(), r);
      } catch (...) {
        errors[r] = std::current_exception();
      }
    });
  for (auto& t : threads) t.join();
  for (const auto& e : errors)
    if (e) std::rethrow_exception(e);
}

std::optional<double> optional_column(store::Statement& q, int column) {
  if (q.is_null(column)) return std::nullopt;
  return q.column_double(column);
}

void read_transfers(store::Database& db, const Selection& sel, const std::vector<std::pair<std::int64_t, Run*>>& list) {
  const std::unordered_map<std::int64_t, Run*> runs(list.begin(), list.end());
  std::unordered_map<Run*, std::map<std::int64_t, protocol::TransferShock>> stages;  // run -> stage -> shock
  store::Query q = db.query(std::string(kShockColumns) + (sel.sweeps.empty() ? kAllTransfersSql : kSweepTransfersSql));
  bind_selection(*q, sel);
  while (q->step()) {
    const auto it = runs.find(q->column_int(0));
    if (it == runs.end() || q->column_int(1) < 1) continue;
    protocol::TransferShock& s = stages[it->second][q->column_int(1)];
    s.stage = static_cast<int>(q->column_int(1));
    s.episode = static_cast<int>(q->column_int(2));
    s.train_before = optional_column(*q, 3);
    s.test_before = optional_column(*q, 4);
    s.train_after = optional_column(*q, 5);
    s.test_after = optional_column(*q, 6);
    s.test_max_window = optional_column(*q, 7);
    s.test_min_window = optional_column(*q, 8);
  }
  for (auto& [run, by_stage] : stages)
    for (const auto& [stage, shock] : by_stage) {
      run->transfers.push_back(shock.episode);
      run->shocks.push_back(shock);
    }
}

}  // namespace

std::vector<Configuration> load_configurations(store::Store& store, const Selection& sel, CurveCache* cache) {
  store::Database& db = store.database();
  for (const std::string& sweep : sel.sweeps) {
    store::Query q = db.query("SELECT 1 FROM sweeps WHERE name = ?1");
    q->bind(1, sweep);
    if (!q->step())
      throw util::InputError("unknown sweep (--sweep)", {db.path(), "", "\"" + sweep + "\"",
                                                         "a sweep of the database: see `sprout query progress`"});
  }
  std::map<std::string, Configuration> configs;
  std::unordered_map<std::string, std::int64_t> key_of;  // job id -> jobs.key
  {
    store::Query q = db.query(kJobsSql);
    bind_selection(*q, sel);
    while (q->step()) {
      Run run;
      run.job_id = q->column_text(1);
      run.seed = q->column_int(4);
      run.state = state_of(q->column_text(5));
      run.build_id = q->column_text(8);
      if (!q->is_null(9)) run.diverged_episode = q->column_int(9);
      Configuration& c = configs[q->column_text(2)];
      if (c.id.empty()) {
        c.id = q->column_text(2);
        c.block = q->column_text(6);
        c.label = q->column_text(7);
        const Configuration* known = nullptr;
        if (cache)
          if (const auto it = cache->descriptions_.find(c.id); it != cache->descriptions_.end()) known = &it->second;
        if (known) {
          copy_description(*known, c);
        } else {
          describe(c, q->column_text(3), db.path() + ": job " + run.job_id);
          if (cache) copy_description(c, cache->descriptions_[c.id]);
        }
      }
      key_of[run.job_id] = q->column_int(0);
      if (!q->is_null(10)) run.received = q->column_double(10);
      c.runs.push_back(std::move(run));
    }
  }
  if (cache && (cache->returns_ != sel.returns || cache->gaits_ != sel.gaits)) {
    cache->runs_.clear();
    cache->returns_ = sel.returns;
    cache->gaits_ = sel.gaits;
  }
  // From here on the runs stay where they are, so pointers to them are stable.
  std::vector<std::pair<std::int64_t, Run*>> by_key;  // the runs with a result to read
  for (auto& [id, c] : configs) {
    std::sort(c.runs.begin(), c.runs.end(), [](const Run& a, const Run& b) { return a.seed < b.seed; });
    for (Run& run : c.runs) {
      if (run.state != RunState::completed && run.state != RunState::diverged) continue;
      if (cache) {
        const auto hit = cache->runs_.find(run.job_id);
        if (hit != cache->runs_.end() && hit->second.received == run.received) {
          run = hit->second;  // the same job, state and result: its curves
          continue;
        }
      }
      run.train.assign(c.episodes, kNaN);
      run.test.assign(c.episodes, kNaN);
      by_key.emplace_back(key_of.at(run.job_id), &run);
    }
  }
  if (!by_key.empty()) {
    read_curves(db, sel, by_key);
    read_transfers(db, sel, by_key);
  }
  if (cache)
    for (const auto& [key, run] : by_key) cache->runs_[run->job_id] = *run;
  std::vector<Configuration> out;
  for (auto& [id, c] : configs) out.push_back(std::move(c));
  std::sort(out.begin(), out.end(), [](const Configuration& a, const Configuration& b) {
    return std::tie(a.block, a.label, a.id) < std::tie(b.block, b.label, b.id);
  });
  return out;
}

nlohmann::json spec_value(const Configuration& c, const std::string& dotted_key) {
  const nlohmann::json* node = &c.spec;
  std::size_t start = 0;
  while (start <= dotted_key.size()) {
    const std::size_t dot = dotted_key.find('.', start);
    const std::string segment = dotted_key.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (!node->is_object() || !node->contains(segment)) return nullptr;
    node = &(*node)[segment];
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  return *node;
}

std::string spec_text(const Configuration& c, const std::string& dotted_key) {
  if (dotted_key == "development.plan") return c.plan;
  const nlohmann::json v = spec_value(c, dotted_key);
  return v.is_string() ? v.get<std::string>() : v.dump();
}

}  // namespace sprout::report

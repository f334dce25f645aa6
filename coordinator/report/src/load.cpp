#include "sprout/report/load.hpp"

#include <cmath>
#include <limits>
#include <algorithm>
#include <exception>
#include <map>
#include <string_view>
#include <thread>
#include <tuple>
#include <unordered_map>

#include "sprout/protocol/job_json.hpp"
#include "sprout/store/store_read.hpp"
#include "sprout/store/store_read_curves.hpp"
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

store::JobSelection job_selection(const Selection& sel) { return {sel.sweeps, sel.min_seed, sel.max_seed}; }

void describe(Configuration& c, std::string_view spec_text, const std::string& source) {
  const protocol::JobSpec spec =
      protocol::parse_job_spec(nlohmann::json::parse(spec_text.begin(), spec_text.end()), source);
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

// Fills one run's train and test series (test: the mean over the test episodes of each learning episode), and
// with gaits its test_steps, test_distance and test_undiscounted.
void read_curve(store::Store& store, const Selection& sel, std::int64_t key, Run& run, std::vector<TestSum>& sums) {
  sums.assign(run.test.size(), TestSum{});
  const auto returns = sel.returns == Returns::discounted ? store::CurveReturns::discounted
                                                          : store::CurveReturns::undiscounted;
  store::for_each_curve_row(store, key, returns, sel.gaits, [&](const store::CurveRow& row) {
    if (row.episode < 0 || static_cast<std::size_t>(row.episode) >= run.train.size()) return;
    if (row.train) run.train[static_cast<std::size_t>(row.episode)] = *row.train;
    TestSum& sum = sums[static_cast<std::size_t>(row.episode)];
    const std::optional<double>* tests[4] = {&row.test, &row.test_steps, &row.test_distance, &row.test_undiscounted};
    for (int c = 0; c < (sel.gaits ? 4 : 1); ++c)
      if (*tests[c]) sum.sum[c] += **tests[c], ++sum.count[c];
  });
  const int columns = sel.gaits ? 4 : 1;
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
void read_curves(store::Store& store, const Selection& sel, const std::vector<std::pair<std::int64_t, Run*>>& runs) {
  const store::Database& db = store.database();
  const std::size_t cores = std::max(1u, std::thread::hardware_concurrency());
  const std::size_t readers = db.path() == ":memory:" ? 1 : std::min({kReaders, cores, runs.size() / kRunsPerReader + 1});
  auto read_share = [&](store::Store& conn, std::size_t share) {
    std::vector<TestSum> sums;
    for (std::size_t i = share; i < runs.size(); i += readers) read_curve(conn, sel, runs[i].first, *runs[i].second, sums);
  };
  if (readers == 1) return read_share(store, 0);
  std::vector<std::exception_ptr> errors(readers);
  std::vector<std::thread> threads;
  for (std::size_t r = 0; r < readers; ++r)
    threads.emplace_back([&, r] {
      try {
        store::Store reader = store::Store::open_read_only(db.path());
        read_share(reader, r);
      } catch (...) {
        errors[r] = std::current_exception();
      }
    });
  for (auto& t : threads) t.join();
  for (const auto& e : errors)
    if (e) std::rethrow_exception(e);
}

void read_transfers(store::Store& store, const Selection& sel, const std::vector<std::pair<std::int64_t, Run*>>& list) {
  const std::unordered_map<std::int64_t, Run*> runs(list.begin(), list.end());
  std::unordered_map<Run*, std::map<std::int64_t, protocol::TransferShock>> stages;  // run -> stage -> shock
  store::for_each_transfer_shock(store, job_selection(sel), [&](const store::TransferShockRow& t) {
    const auto it = runs.find(t.job_key);
    if (it == runs.end() || t.stage < 1) return;
    protocol::TransferShock& s = stages[it->second][t.stage];
    s.stage = static_cast<int>(t.stage);
    s.episode = static_cast<int>(t.episode);
    s.train_before = t.train_before;
    s.test_before = t.test_before;
    s.train_after = t.train_after;
    s.test_after = t.test_after;
    s.test_max_window = t.test_max_window;
    s.test_min_window = t.test_min_window;
  });
  for (auto& [run, by_stage] : stages)
    for (const auto& [stage, shock] : by_stage) {
      run->transfers.push_back(shock.episode);
      run->shocks.push_back(shock);
    }
}

}  // namespace

std::vector<Configuration> load_configurations(store::Store& store, const Selection& sel, CurveCache* cache) {
  const std::string& path = store.database().path();
  for (const std::string& sweep : sel.sweeps)
    if (!store::has_sweep(store, sweep))
      throw util::InputError("unknown sweep (--sweep)", {path, "", "\"" + sweep + "\"",
                                                         "a sweep of the database: see `sprout query progress`"});
  std::map<std::string, Configuration> configs;
  std::unordered_map<std::string, std::int64_t> key_of;  // job id -> the job's row key
  store::for_each_selected_job(store, job_selection(sel), [&](const store::SelectedJob& job) {
    Run run;
    run.job_id = job.id;
    run.seed = job.seed;
    run.state = state_of(job.state);
    run.build_id = job.build_id;
    if (job.diverged_episode) run.diverged_episode = *job.diverged_episode;
    Configuration& c = configs[job.configuration];
    if (c.id.empty()) {
      c.id = job.configuration;
      c.block = job.block;
      c.label = job.label;
      const Configuration* known = nullptr;
      if (cache)
        if (const auto it = cache->descriptions_.find(c.id); it != cache->descriptions_.end()) known = &it->second;
      if (known) {
        copy_description(*known, c);
      } else {
        describe(c, job.spec, path + ": job " + run.job_id);
        if (cache) copy_description(c, cache->descriptions_[c.id]);
      }
    }
    key_of[run.job_id] = job.key;
    if (job.received) run.received = *job.received;
    c.runs.push_back(std::move(run));
  });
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
    read_curves(store, sel, by_key);
    read_transfers(store, sel, by_key);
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

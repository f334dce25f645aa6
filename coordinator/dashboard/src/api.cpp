#include "sprout/dashboard/api.hpp"

#include "api_detail.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <regex>

#include "sprout/search/search.hpp"
#include "sprout/report/figure.hpp"
#include "sprout/report/load.hpp"
#include "sprout/status/status.hpp"
#include "sprout/store/store_read.hpp"
#include "sprout/store/store_read_jobs.hpp"
#include "sprout/store/store_read_tables.hpp"
#include "sprout/util/clock.hpp"
#include "sprout/util/error.hpp"

namespace sprout::dashboard {
namespace {

using json = nlohmann::json;
using namespace detail;
using Clock = std::chrono::steady_clock;

constexpr int kFailuresShown = 50;
// A sweep's aggregation is reused while younger than this many times what it took, at least kMinAge: a sweep
// whose curves take 2 s to load is re-aggregated at most every 10 s however fast its results come.
constexpr double kAgeFactor = 5;
constexpr auto kMinAge = std::chrono::seconds(2);

// FNV-1a of the answer's text, in the 53 bits a JavaScript number holds exactly.
std::int64_t version_of(const std::string& text) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char ch : text) h = (h ^ ch) * 1099511628211ull;
  return static_cast<std::int64_t>(h & ((1ull << 53) - 1));
}

std::string info_text(const json& info, const char* key) {
  if (!info.is_object()) return "";
  const auto it = info.find(key);
  return it != info.end() && it->is_string() ? it->get<std::string>() : "";
}

// "JOB" or "ARRAYJOB_TASK" from a worker's info (its Slurm environment), "" outside Slurm.
std::string slurm_id(const json& info) {
  const std::string task = info_text(info, "SLURM_ARRAY_TASK_ID");
  if (!task.empty()) return info_text(info, "SLURM_ARRAY_JOB_ID") + "_" + task;
  return info_text(info, "SLURM_JOB_ID");
}

}  // namespace

Api::Api(std::string db_path, std::shared_ptr<const status::LiveBoard> board)
    : db_path_(std::move(db_path)), board_(std::move(board)), gaits_(make_gaits()) {
  (void)connect();  // a missing or foreign file fails here, not at the first request
}

Api::~Api() = default;

Api::Connection Api::connect() {
  {
    std::lock_guard lock(pool_mutex_);
    if (!pool_.empty()) {
      auto store = std::move(pool_.back());
      pool_.pop_back();
      return Connection(*this, std::move(store));
    }
  }
  return Connection(*this, std::make_unique<store::Store>(store::Store::open_read_only(db_path_)));
}

std::int64_t Api::aggregations() const {
  std::lock_guard lock(cache_mutex_);
  return aggregations_;
}

std::string Api::answer(const std::string& endpoint, const Params& params) {
  json out;
  if (endpoint == "status") out = status();
  else if (endpoint == "sweeps") out = sweeps();
  else if (endpoint == "workers") out = workers();
  else if (endpoint == "configurations") out = configurations(params);
  else if (endpoint == "configuration") out = configuration(params);
  else if (endpoint == "figure") out = figure(params);
  else if (endpoint == "job") out = job(params);
  else if (endpoint == "search") out = search(params);
  else throw ApiError(404, "no endpoint /api/" + endpoint);
  // Written once: the version is the hash of this text, put in front of the other keys.
  const std::string text = out.dump();
  const std::string version = std::to_string(version_of(text));
  if (const auto since = params.find("since"); since != params.end() && since->second == version)
    return "{\"version\":" + version + ",\"unchanged\":true}";
  return "{\"version\":" + version + (text.size() > 2 ? "," : "") + text.substr(1);
}

std::shared_ptr<const status::LiveSnapshot> Api::live(store::Store& store) const {
  if (board_) return board_->read();
  return std::make_shared<const status::LiveSnapshot>(status::stored_snapshot(store, util::unix_now()));
}

json Api::status() {
  auto store = connect();
  return status::status_body(status::sweeps_status(*store), *live(*store), util::unix_now());
}

json Api::sweeps() {
  auto store = connect();
  // The status without its workers: throughput and ETA are all this page needs of them.
  const auto snapshot = live(*store);
  const status::LiveSnapshot counts{json::array(), snapshot->completed, snapshot->started_unix, {}};
  json body = status::status_body(status::sweeps_status(*store), counts, util::unix_now());
  json out = {{"live", board_ != nullptr}, {"throughput_per_h", body["throughput_per_h"]}, {"eta_s", body["eta_s"]},
              {"sweeps", json::array()}};
  for (json s : body["sweeps"]) {
    const std::string name = s["name"];
    if (const auto info = store::sweep_info(*store, name)) {
      s["description"] = info->description;
      s["priority"] = info->priority;
      s["state"] = status::shown_sweep_state(info->state, s["total"].get<std::int64_t>(),
                                             s["pending"].get<std::int64_t>() + s["running"].get<std::int64_t>());
      s["created"] = info->created;
    }
    s["failures"] = json::array();
    for (const store::Failure& f : store::recent_failures(*store, name, kFailuresShown))
      s["failures"].push_back({{"job_id", f.job_id}, {"configuration", f.configuration}, {"block", f.block},
                               {"label", f.label}, {"seed", f.seed}, {"state", f.state}, {"attempts", f.attempts},
                               {"error_class", f.error_class.value_or("")},
                               {"diverged_episode", f.diverged_episode ? json(*f.diverged_episode) : json()},
                               {"message", f.message.value_or("")}});
    s["failures_total"] = s["failed"].get<std::int64_t>() + s["diverged"].get<std::int64_t>();
    // Its own rate, from its results stored in the last hour (a coordinator counts only all sweeps' together).
    const double now = util::unix_now();
    const status::Rate rate = status::rate_of(status::stored_snapshot(*store, now, name),
                                              s["pending"].get<std::int64_t>() + s["running"].get<std::int64_t>(), now);
    s["throughput_per_h"] = rate.per_hour;
    s["eta_s"] = rate.eta_s;
    out["sweeps"].push_back(std::move(s));
  }
  return out;
}

json Api::workers() {
  json out = {{"live", board_ != nullptr}, {"workers", json::array()}};
  auto entry = [](const std::string& id, const json& info, std::int64_t slots) {
    return json{{"worker_id", id}, {"host", info_text(info, "host")},
                {"pid", info.is_object() && info.contains("pid") ? info["pid"] : json()},
                {"slurm", slurm_id(info)}, {"node", info_text(info, "SLURMD_NODENAME")},
                {"container", info_text(info, "container")}, {"slots", slots}, {"running", json::array()}};
  };
  if (board_) {
    const double now = util::unix_now();
    const auto snapshot = board_->read();
    for (const json& w : snapshot->workers) {
      json e = entry(w["worker_id"], w["info"], w["slots"].get<std::int64_t>());
      e["draining"] = w.value("draining", false);
      e["last_seen_s"] = std::max(0.0, now - w["last_seen_unix"].get<double>());
      // Its leases, with what its last heartbeat said of each (nothing yet for a job leased since).
      const json& progress = w["progress"];
      for (const auto& id : w["job_ids"]) {
        const auto p = progress.find(id.get<std::string>());
        const auto field = [&](const char* key) { return p != progress.end() ? p->value(key, json()) : json(); };
        e["running"].push_back({{"job_id", id}, {"episode", field("episode")}, {"total", field("total")},
                                {"stage", field("stage")}});
      }
      out["workers"].push_back(std::move(e));
    }
    return out;
  }
  auto store = connect();
  const double now = util::unix_now();
  for (const store::WorkerRow& w : store::workers_by_last_seen(*store, 1000)) {
    json e = entry(w.id, json::parse(w.info, nullptr, /*allow_exceptions=*/false), w.slots);
    e["state"] = w.state;
    e["draining"] = w.state == "draining";
    e["last_seen_s"] = std::max(0.0, now - w.last_seen);
    out["workers"].push_back(std::move(e));
  }
  return out;
}

std::shared_ptr<const Api::Cached> Api::aggregated(store::Store& store, const std::string& sweep) {
  std::lock_guard lock(cache_mutex_);
  const auto progress = store.progress(sweep);
  if (!progress) throw ApiError(404, "no sweep named \"" + sweep + "\" in the database");
  auto& slot = cache_[sweep];
  if (slot) {
    const auto age = Clock::now() - slot->at;
    if (slot->progress == *progress || age < std::max<Clock::duration>(kMinAge, std::chrono::duration_cast<Clock::duration>(
                                                                                   std::chrono::duration<double>(kAgeFactor * slot->seconds))))
      return slot;
  }
  const auto start = Clock::now();
  auto fresh = std::make_shared<Cached>();
  fresh->progress = *progress;
  report::Selection selection;
  selection.sweeps = {sweep};
  for (auto& c : report::load_configurations(store, selection)) {
    fresh->episode.push_back(report::make_series(c, report::Metric::test));
    fresh->paper.push_back(report::make_series(std::move(c), report::Metric::best));
  }
  fresh->at = Clock::now();
  fresh->seconds = std::chrono::duration<double>(fresh->at - start).count();
  ++aggregations_;
  slot = fresh;
  return slot;
}

std::vector<search::SearchStanding> Api::standings(store::Store& store, const std::string& sweep) {
  std::lock_guard lock(search_mutex_);
  return search::search_standings(store, sweep, &search_cache_);
}

json Api::job(const Params& params) {
  auto store = connect();
  const std::string& given = required(params, "id");
  if (!is_id_prefix(given, 6)) throw ApiError(400, "parameter id: \"" + given + "\" is not 6 to 32 hex digits");
  const std::vector<std::string> ids = store::job_ids_with_prefix(*store, given);
  if (ids.empty()) throw ApiError(404, "no job " + given + " in the database");
  if (ids.size() > 1) throw ApiError(400, "parameter id: " + given + " names more than one job");
  const store::JobDetail j = store::job_detail(*store, ids[0]).value();
  json out = {{"job_id", j.id}, {"configuration", j.configuration}, {"seed", j.seed},
              {"state", j.state}, {"attempts", j.attempts}, {"priority", j.priority},
              {"spec", json::parse(j.spec, nullptr, false)}, {"failure", json()}, {"result", json()},
              {"lease", json()}, {"sweeps", json::array()}, {"block", ""}, {"label", ""}, {"live", json()}};
  if (j.state == "failed" || (j.last_error_class && j.state != "done"))
    out["failure"] = {{"error_class", j.last_error_class.value_or("")}, {"message", j.last_error.value_or("")},
                      {"diverged_episode", json()}};
  if (j.state == "leased") {
    const std::string owner = j.lease_owner.value_or("");
    out["lease"] = {{"worker_id", owner}, {"expires_in_s", j.lease_expiry.value_or(0) - util::unix_now()},
                    {"episode", json()}, {"total", json()}};
    if (board_)
      for (const json& w : board_->read()->workers)
        if (w["worker_id"] == owner && w["progress"].contains(ids[0])) {
          out["lease"]["episode"] = w["progress"][ids[0]].value("episode", json());
          out["lease"]["total"] = w["progress"][ids[0]].value("total", json());
        }
    // Its curve so far, from its heartbeats (the stored one comes with its result).
    if (board_) {
      const auto snapshot = board_->read();
      if (const auto c = snapshot->curves.find(ids[0]); c != snapshot->curves.end()) {
        json episode = json::array(), train = json::array(), test = json::array(), stage = json::array();
        for (const status::LivePoint& p : c->second->points()) {
          episode.push_back(p.episode);
          train.push_back(score(p.train));
          test.push_back(score(p.test));
          stage.push_back(p.stage);
        }
        out["live"] = {{"episode", episode}, {"train", train}, {"test", test}, {"stage", stage}};
      }
    }
  }
  for (const store::Membership& m : store::memberships_of(*store, j.id)) {
    if (out["sweeps"].empty()) {
      out["block"] = m.block;
      out["label"] = m.label;
    }
    out["sweeps"].push_back(m.sweep);
  }
  if (const auto r = store::result_of(*store, j.id)) {
    out["result"] = {{"build_id", r->build_id}, {"status", r->status}, {"wall_s", r->wall_time_s},
                     {"resumed_from", r->resumed_from ? json::parse(*r->resumed_from, nullptr, false) : json()}};
    if (r->status == "diverged")
      out["failure"] = {{"error_class", "diverged"}, {"message", r->diverged_reason.value_or("")},
                        {"diverged_episode", r->diverged_episode.value_or(0)}};
  }
  json train = json::array(), test = json::array(), stage = json::array();
  for (const store::CurveEpisode& e : store::curve_of(*store, j.id)) {
    train.push_back(e.train_discounted_return ? json(rounded(*e.train_discounted_return)) : json());
    test.push_back(e.test_discounted_return ? json(rounded(*e.test_discounted_return)) : json());
    stage.push_back(e.stage ? json(*e.stage) : json());
  }
  out["curve"] = {{"train", train}, {"test", test}, {"stage", stage}};
  out["transfers"] = store::transfer_episodes(*store, j.id);
  return out;
}

json Api::search(const Params& params) {
  auto store = connect();
  const std::string& sweep = sweep_param(*store, params);
  const auto plans = plans_of(*store, sweep);
  if (plans.empty()) throw ApiError(404, "sweep " + sweep + " is not a search (no halving block)");
  json blocks = json::array();
  for (const auto& [block, h] : plans)
    blocks.push_back({{"block", block}, {"rungs", h.rungs}, {"keep", h.keep}, {"score", sweep::score_name(h.score)}, {"metric", sweep::metric_name(h.metric)},
                      {"seeds", h.seeds.empty() ? json() : json(h.seeds)}});
  json out = {{"sweep", sweep}, {"rungs", plans[0].second.rungs}, {"keep", plans[0].second.keep},
              {"score", sweep::score_name(plans[0].second.score)}, {"blocks", blocks}, {"configurations", json::array()}};
  // Ranked as `sprout query search` ranks them (one source: search::rank_standings).
  auto ranked = standings(*store, sweep);
  const std::vector<search::Rank> ranks = search::rank_standings(ranked);
  for (std::size_t i = 0; i < ranked.size(); ++i) {
    const search::SearchStanding& s = ranked[i];
    out["configurations"].push_back({{"rank", ranks[i].rank},
                                     {"tied_with", ranks[i].tied_with ? json(ranks[i].tied_with) : json()},
                                     {"at_rung", s.at_rung()}, {"rung_ids", s.rung_ids},
                                     {"block", s.block}, {"configuration", s.configuration}, {"label", s.label},
                                     {"rung", s.rung}, {"episodes", s.episodes}, {"seeds", s.seeds}, {"scores", numbers(s.scores)},
                                     {"state", search::standing_state_name(s.state)}, {"race", s.race < 0 ? json() : json(s.race)},
                                     {"fixed", s.race < 0 ? json() : json(s.fixed)}});
  }
  return out;
}

}  // namespace sprout::dashboard

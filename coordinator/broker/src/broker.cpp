#include "sprout/broker/broker.hpp"

#include <spdlog/spdlog.h>
#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <cstdio>
#include <cstdlib>
#include <random>

#include "sprout/protocol/job_json.hpp"
#include "sprout/protocol/json_text.hpp"
#include "sprout/protocol/result_json.hpp"
#include "sprout/store/store_read.hpp"
#include "sprout/util/clock.hpp"
#include "sprout/util/error.hpp"

namespace sprout::broker {
namespace {
namespace msg = protocol::msg;
using Clock = std::chrono::steady_clock;

// PROTOCOL.md 3.2: a worker's reconnect delay doubles up to 10 s, times a jitter factor of up to 1.5.
constexpr double kLongestReconnectBackoffS = 15.0;
// An ERROR reply, a log line and a stored error message quote at most this much of what a peer sent.
constexpr std::size_t kMaxQuotedBytes = 512;
constexpr std::size_t kMaxStoredErrorBytes = 4096;
// workers.last_seen is written this often (liveness itself is kept in memory).
constexpr auto kLastSeenStoreInterval = std::chrono::seconds(10);

// At most `limit` bytes of `text`, cut before a UTF-8 continuation byte, and its length when cut.
std::string bounded(std::string_view text, std::size_t limit = kMaxQuotedBytes) {
  if (text.size() <= limit) return std::string(text);
  std::size_t cut = limit;
  while (cut > 0 && (static_cast<unsigned char>(text[cut]) & 0xC0) == 0x80) --cut;
  return std::string(text.substr(0, cut)) + "... (" + std::to_string(text.size()) + " bytes)";
}

bool is_error_class(const std::string& c) { return c == "input" || c == "runtime" || c == "crash" || c == "signal"; }

std::string random_lease_prefix() {
  std::random_device rd;
  const std::uint64_t r = (static_cast<std::uint64_t>(rd()) << 32) ^ rd();
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(r));
  return hex;
}
}  // namespace

int heartbeat_ms_for(const BrokerOptions& o, std::size_t workers) {
  if (o.max_heartbeats_per_s <= 0) return o.heartbeat_ms;
  const double needed_ms = 1000.0 * static_cast<double>(workers) / o.max_heartbeats_per_s;
  const int longest = std::max(o.heartbeat_ms, static_cast<int>(o.lease_s * 1000 / 3));
  const double steps = std::ceil(std::min(needed_ms, static_cast<double>(longest)) / 100);
  return std::clamp(static_cast<int>(steps) * 100, o.heartbeat_ms, longest);
}

double restart_grace_s(const BrokerOptions& o, std::size_t workers) {
  return o.liveness * heartbeat_ms_for(o, workers) / 1000.0 + kLongestReconnectBackoffS;
}

namespace {
// Every worker connection is a file descriptor of this process, so a soft open-file limit of 1,024 (a common
// default) would stop the coordinator near 1,000 workers: raise it to the hard limit. ZeroMQ's own cap on the
// context's sockets goes to its maximum as well (it must be set before the first socket).
void raise_connection_limits(zmq::context_t& context) {
  rlimit r{};
  if (::getrlimit(RLIMIT_NOFILE, &r) == 0 && r.rlim_cur != RLIM_INFINITY && r.rlim_cur < r.rlim_max) {
    const rlim_t before = r.rlim_cur;
    r.rlim_cur = r.rlim_max;
    if (::setrlimit(RLIMIT_NOFILE, &r) != 0)
      spdlog::warn("could not raise the open-file limit from {}: the number of workers may be capped", before);
  }
  context.set(zmq::ctxopt::max_sockets, context.get(zmq::ctxopt::socket_limit));
}

channel::Router bind_router(zmq::context_t& context, const BrokerOptions& o) {
  if (!o.insecure && !o.curve && !channel::is_local_endpoint(o.endpoint))
    throw util::InputError("refusing a non-loopback bind without encryption",
                           {"", "--bind", o.endpoint,
                            "a loopback or ipc endpoint, CURVE (--curve-secret and --authorized-keys), or --insecure"});
  raise_connection_limits(context);
  return channel::Router(context, o.endpoint, o.curve ? &*o.curve : nullptr);
}

std::unique_ptr<channel::ZapHandler> start_zap(zmq::context_t& context, const BrokerOptions& o) {
  if (!o.curve) return nullptr;
  spdlog::info("CURVE on: {} authorised key(s)", o.curve->authorized.size());
  return std::make_unique<channel::ZapHandler>(context, o.curve->authorized);
}
}  // namespace

Broker::Broker(store::Store& store, BrokerOptions options)
    : store_(store),
      options_(std::move(options)),
      zap_(start_zap(context_, options_)),
      router_(bind_router(context_, options_)),
      lease_prefix_(random_lease_prefix()) {
  // The workers of the previous process heartbeat at the interval of their number (those it had not yet seen
  // lost or gone).
  const double grace = restart_grace_s(options_, static_cast<std::size_t>(store_.count_active_workers()));
  const auto extended = store_.grace_all_leases(util::unix_now() + grace);
  if (extended > 0) spdlog::info("restart: {} running lease(s) extended by {:.1f} s for their workers", extended, grace);
  started_ = last_periodic_ = last_seen_stored_ = last_renewals_ = last_search_ = last_publish_ = Clock::now();
  started_unix_ = util::unix_now();
  // A search may have results its previous process did not decide on: decide now.
  for (std::string& sweep : store::active_search_sweeps(store_)) searches_due_.insert(std::move(sweep));
  if (store_.database().path() != ":memory:") status_reader_ = std::make_unique<status::StatusReader>(store_.database().path());
  spdlog::info("serving on {}", router_.endpoint());
}

void Broker::run(const std::atomic<bool>& stop) {
  while (!stop) step(std::chrono::milliseconds(100));
}

namespace {
// A burst of waiting messages is handled as one store transaction (one commit instead of one or two per
// message), at most this many messages or this long, so that the first reply of a burst is not held back long.
constexpr int kMaxBatchMessages = 64;
// A search decides from its sweep's stored results (reading only those new since): at most this often.
constexpr auto kSearchInterval = std::chrono::seconds(1);
constexpr auto kMaxBatchTime = std::chrono::milliseconds(5);
// A burst of nothing but heartbeats waits this long for more messages before it commits: a thousand workers
// then cost a few dozen commits a second, not a thousand. Any other message ends the wait at once.
constexpr auto kHeartbeatBatchTime = std::chrono::milliseconds(20);

std::optional<channel::Incoming> receive(channel::Router& router, std::chrono::milliseconds timeout) {
  try {
    return router.receive(timeout);
  } catch (const zmq::error_t& e) {
    if (e.num() != EINTR) throw;
    return std::nullopt;
  }
}
}  // namespace

void Broker::step(std::chrono::milliseconds timeout) {
  auto in = receive(router_, timeout);
  const bool periodic_due = Clock::now() - last_periodic_ >= std::chrono::milliseconds(options_.heartbeat_ms / 2);
  if (!in && !periodic_due && submissions_.empty() && pending_status_.empty()) return;
  try {
    // Every state change of this step is one transaction; the replies (ACK, LEASE, WELCOME, ...) go out only
    // after it commits, so nothing is acknowledged before it is durable.
    store::Transaction batch(store_.database());
    const auto start = Clock::now();
    urgent_ = false;
    for (int handled = 1; in; ++handled) {
      handle(*in);
      if (handled >= kMaxBatchMessages) break;
      const auto left = start + (urgent_ ? kMaxBatchTime : kHeartbeatBatchTime) - Clock::now();
      if (left <= Clock::duration::zero()) break;
      in = receive(router_, urgent_ ? std::chrono::milliseconds(0)
                                    : std::chrono::ceil<std::chrono::milliseconds>(left));
    }
    if (!submissions_.empty()) advance_submission();
    if (!pending_status_.empty()) answer_status();
    if (periodic_due) periodic();
    if (dispatch_due_) dispatch();
    batch.commit();
  } catch (...) {
    outbox_.clear();  // not durable: say nothing
    throw;
  }
  flush();
}

void Broker::send(const std::string& peer, nlohmann::json message) {
  outbox_.emplace_back(peer, std::move(message));
}

void Broker::flush() {
  for (const auto& [peer, message] : outbox_) router_.send(peer, message);
  outbox_.clear();
}

void Broker::touch(const std::string& peer) {
  const auto at = worker_at_peer_.find(peer);
  if (at == worker_at_peer_.end()) return;
  Worker& w = workers_.at(at->second);
  w.last_seen = Clock::now();
  w.last_seen_unix = util::unix_now();
  w.last_seen_stored = false;
}

void Broker::handle(const channel::Incoming& in) {
  touch(in.peer);
  if (in.multipart) {
    urgent_ = true;
    return reply_error(in.peer, "a message is one frame");
  }
  protocol::Message m;
  try {
    m = protocol::decode(in.frame);
  } catch (const std::exception& e) {
    if (log_rejection()) spdlog::warn("malformed message: {}", bounded(e.what()));
    urgent_ = true;
    return reply_error(in.peer, e.what());
  }
  if (m.type != msg::kHeartbeat) urgent_ = true;
  try {
    if (m.type == msg::kReady) on_ready(in.peer, m);
    else if (m.type == msg::kHeartbeat) on_heartbeat(in.peer, m);
    else if (m.type == msg::kResult) on_result(in.peer, m);
    else if (m.type == msg::kFailed) on_failed(in.peer, m);
    else if (m.type == msg::kHandback) on_handback(in.peer, m);
    else if (m.type == msg::kBye) on_bye(in.peer, m);
    else on_client(in.peer, m);
  } catch (const std::exception& e) {
    // A bad message (InputError, or a JSON type error from a field deep inside it); store failures propagate.
    if (!dynamic_cast<const util::InputError*>(&e) && !dynamic_cast<const nlohmann::json::exception*>(&e)) throw;
    if (log_rejection()) spdlog::warn("rejected {} message: {}", bounded(m.type, 64), bounded(e.what()));
    reply_error(in.peer, e.what(), m.body);
  }
}

Broker::Worker* Broker::sender(const std::string& peer, const protocol::Message& m) {
  const auto it = workers_.find(m.string_field("worker_id"));
  return it == workers_.end() || it->second.peer != peer ? nullptr : &it->second;
}

void Broker::reply_error(const std::string& peer, const std::string& message, const nlohmann::json& about) {
  nlohmann::json e = {{"message", bounded(message)}};
  for (const char* id : {"job_id", "request_id"}) {  // a client matches its reply by request_id
    const auto it = about.find(id);
    if (it != about.end() && it->is_string()) e[id] = bounded(it->get_ref<const std::string&>(), 64);
  }
  send(peer, protocol::make_message(msg::kError, e));
}

void Broker::ack(const std::string& peer, const std::string& job_id, const char* outcome, const std::string& reason) {
  nlohmann::json body = {{"job_id", bounded(job_id, 64)}, {"outcome", outcome}};
  if (!reason.empty()) body["reason"] = reason;  // why a RESULT was rejected
  send(peer, protocol::make_message(msg::kAck, body));
}

namespace {
// A READY, checked whole before anything changes: a rejected READY registers nothing and gets no lease.
struct Ready {
  std::string worker_id;
  int slots = 1;
  std::vector<store::LeaseKey> held;
  std::set<std::string> unacked;
  nlohmann::json info = nlohmann::json::object();
};

constexpr std::size_t kMaxUnacked = 65536;

[[noreturn]] void bad_ready(const char* path, const std::string& value, const std::string& expected) {
  throw util::InputError("bad READY", {"message", path, bounded(value, 80), expected});
}

Ready parse_ready(const protocol::Message& m, int max_slots) {
  Ready r;
  r.worker_id = m.string_field("worker_id");
  const std::string& build = m.string_field("build_id");  // required (PROTOCOL.md 3.3), whatever it says
  if (build.size() > protocol::kMaxBuildIdChars) bad_ready("/build_id", build, "at most 256 characters");
  if (r.worker_id.empty() || r.worker_id.size() > 256) bad_ready("/worker_id", r.worker_id, "1 to 256 characters");
  const std::int64_t slots = m.int_field("slots");
  if (slots < 1 || slots > max_slots)
    bad_ready("/slots", std::to_string(slots), "1 to " + std::to_string(max_slots));
  r.slots = static_cast<int>(slots);
  const auto& held = m.array_field("held");
  if (held.size() > static_cast<std::size_t>(max_slots))
    bad_ready("/held", std::to_string(held.size()) + " entries", "at most " + std::to_string(max_slots));
  for (const auto& h : held) {
    if (!h.is_object() || !h.contains("job_id") || !h["job_id"].is_string() || !h.contains("lease_id") ||
        !h["lease_id"].is_string())
      bad_ready("/held", h.is_object() ? "an object without string job_id and lease_id" : h.type_name(),
                "objects {job_id, lease_id} of strings");
    r.held.push_back({h["job_id"].get<std::string>(), r.worker_id, h["lease_id"].get<std::string>()});
  }
  if (m.body.contains("unacked")) {
    if (m.array_field("unacked").size() > kMaxUnacked)
      bad_ready("/unacked", std::to_string(m.array_field("unacked").size()) + " entries",
                "at most " + std::to_string(kMaxUnacked));
    const auto ids = m.string_array_field("unacked");
    r.unacked.insert(ids.begin(), ids.end());
  }
  if (m.body.contains("info")) {
    r.info = m.object_field("info");
    const std::size_t bytes = r.info.dump().size();  // it travels in every STATUS reply: bounded (PROTOCOL.md 3.1)
    if (bytes > protocol::kMaxWorkerInfoBytes)
      bad_ready("/info", std::to_string(bytes) + " bytes of JSON", "at most " + std::to_string(protocol::kMaxWorkerInfoBytes));
  }
  return r;
}
}  // namespace

Broker::Worker& Broker::register_worker(const std::string& peer, const std::string& worker_id, int slots,
                                        nlohmann::json info) {
  const auto old = workers_.find(worker_id);
  if (old != workers_.end()) unregister(old);  // a reconnect or a restart under the same id: READY says what it holds
  Worker& w = workers_[worker_id];
  w.peer = peer;
  w.slots = slots;
  w.heartbeat_ms = heartbeat_ms_for(options_, workers_.size());
  w.info = std::move(info);
  w.last_seen = Clock::now();
  w.last_seen_unix = util::unix_now();
  worker_at_peer_[peer] = worker_id;
  return w;
}

void Broker::unregister(std::map<std::string, Worker>::iterator it) {
  for (const auto& id : it->second.jobs) {
    const auto held = leases_.find(id);
    if (held == leases_.end()) continue;
    (void)store_renewal(id, held->second);  // its leases run on to their last renewal: the worker may come back
    leases_.erase(held);
  }
  const auto at = worker_at_peer_.find(it->second.peer);
  if (at != worker_at_peer_.end() && at->second == it->first) worker_at_peer_.erase(at);
  workers_.erase(it);
}

// The worker's leases that its READY neither holds nor has an unacknowledged RESULT or FAILED for (a worker
// restarted under the same id, or a LEASE lost with a connection) go back to the queue at once, uncharged.
void Broker::hand_back_unclaimed(const std::string& worker_id, const std::set<std::string>& kept,
                                 const std::set<std::string>& unacked) {
  for (const auto& lease : store_.leases_of(worker_id)) {
    if (kept.count(lease.job_id) || unacked.count(lease.job_id)) continue;
    if (store_.hand_back(lease.job_id, worker_id, util::unix_now())) {
      spdlog::info("job {}: its worker {} re-registered without it: handed back", lease.job_id, worker_id);
      forget_job(lease.job_id);
    }
  }
}

void Broker::on_ready(const std::string& peer, const protocol::Message& m) {
  const Ready r = parse_ready(m, options_.max_slots);
  if (!workers_.count(r.worker_id) && workers_.size() >= options_.max_workers)
    throw util::InputError("bad READY: the coordinator has its maximum of " + std::to_string(options_.max_workers) +
                               " workers registered",
                           {"message", "/worker_id", bounded(r.worker_id, 80), "a registered worker's id, or fewer workers"});
  Worker& w = register_worker(peer, r.worker_id, r.slots, r.info);
  const double now = util::unix_now();
  nlohmann::json keep = nlohmann::json::array(), drop = nlohmann::json::array();
  std::set<std::string> kept;
  for (const auto& held : r.held) {
    if (store_.reclaim_lease(held, now + options_.lease_s)) {
      keep.push_back(held.job_id);
      kept.insert(held.job_id);
      w.jobs.insert(held.job_id);
      hold(held.job_id, r.worker_id, held.lease_id, now + options_.lease_s);
    } else {
      drop.push_back(held.job_id);
    }
  }
  hand_back_unclaimed(r.worker_id, kept, r.unacked);
  store_.upsert_worker(r.worker_id, w.info.dump(), r.slots, now);
  dispatch_due_ = true;
  spdlog::info("worker {} ready: {} slot(s), kept {} job(s), dropped {}", r.worker_id, r.slots, keep.size(), drop.size());
  send(peer, protocol::make_message(msg::kWelcome, {{"heartbeat_ms", w.heartbeat_ms},
                                                    {"liveness", options_.liveness},
                                                    {"lease_s", options_.lease_s},
                                                    {"grace_s", restart_grace_s(options_, workers_.size())},
                                                    {"max_attempts", options_.max_attempts},
                                                    {"keep", keep},
                                                    {"drop", drop}}));
}

namespace {

constexpr std::size_t kMaxCheckpointPath = 4096;

// A HEARTBEAT's {"episode", "path", "bytes"} of a job's checkpoint (PROTOCOL.md 3.7).
store::Checkpoint checked_checkpoint(const nlohmann::json& c, const std::string& worker_id) {
  const auto bad = [&](const char* field, const std::string& expected) {
    throw util::InputError("bad HEARTBEAT checkpoint",
                           {"message", std::string("/jobs/checkpoint/") + field, bounded(c.dump(), 128), expected});
  };
  if (!c.is_object()) bad("", "an object");
  const auto integer = [&](const char* key, std::int64_t lo) {
    const auto v = c.find(key);
    if (v == c.end() || !v->is_number_integer() || v->get<std::int64_t>() < lo) bad(key, "an integer >= " + std::to_string(lo));
    return v->get<std::int64_t>();
  };
  store::Checkpoint out;
  out.episode = integer("episode", 1);
  out.bytes = integer("bytes", 0);
  const auto path = c.find("path");
  if (path == c.end() || !path->is_string() || path->get_ref<const std::string&>().empty() ||
      path->get_ref<const std::string&>().size() > kMaxCheckpointPath)
    bad("path", "a string of 1 to " + std::to_string(kMaxCheckpointPath) + " bytes");
  out.path = path->get<std::string>();
  out.worker_id = worker_id;
  return out;
}

}  // namespace

namespace {
// A HEARTBEAT's job entry as PROTOCOL.md 3.3 gives it: job_id and lease_id strings; the progress fields, absent
// before the job's first episode, typed when present: episode, total and stage integers, train_return and
// test_return numbers or null.
void check_heartbeat_entry(const nlohmann::json& job) {
  const auto bad = [&](const std::string& field, const std::string& expected) {
    const auto it = job.is_object() ? job.find(field) : job.end();
    throw util::InputError("bad HEARTBEAT", {"message", "/jobs/" + field,
                                             it == job.end() ? "nothing" : it->dump().substr(0, 64), expected});
  };
  if (!job.is_object()) throw util::InputError("bad HEARTBEAT", {"message", "/jobs", job.type_name(), "objects"});
  for (const char* f : {"job_id", "lease_id"})
    if (!job.contains(f) || !job[f].is_string()) bad(f, "a string");
  for (const char* f : {"episode", "total", "stage"})
    if (job.contains(f) && !job[f].is_number_integer()) bad(f, "an integer");
  for (const char* f : {"train_return", "test_return"})
    if (job.contains(f) && !(job[f].is_number() || job[f].is_null())) bad(f, "a number or null");
}

// A heartbeat entry's progress as a point of its job's live curve (nothing before the job's first episode).
void add_live_point(std::shared_ptr<status::LiveCurve>& curve, const nlohmann::json& job) {
  const auto episode = job.find("episode");
  if (episode == job.end()) return;
  const auto number = [&](const char* key) {
    const auto it = job.find(key);
    return it != job.end() && it->is_number() ? it->get<float>() : std::numeric_limits<float>::quiet_NaN();
  };
  const auto stage = job.find("stage");
  const std::int64_t stage_value = stage != job.end() ? stage->get<std::int64_t>() : 0;
  const auto int32 = [](std::int64_t v) {
    return static_cast<std::int32_t>(std::clamp<std::int64_t>(v, 0, std::numeric_limits<std::int32_t>::max()));
  };
  const status::LivePoint point{int32(episode->get<std::int64_t>()), number("train_return"), number("test_return"),
                                int32(stage_value)};
  if (!curve) curve = std::make_shared<status::LiveCurve>();
  else if (curve.use_count() > 1) curve = std::make_shared<status::LiveCurve>(*curve);  // the board's
  curve->add(point);
}
}  // namespace

void Broker::on_heartbeat(const std::string& peer, const protocol::Message& m) {
  Worker* w = sender(peer, m);
  if (!w) return reply_error(peer, "unknown worker: send READY first");
  std::vector<store::LeaseKey> listed;
  std::vector<std::optional<store::Checkpoint>> checkpoints;  // checked with the rest, before anything changes
  if (m.array_field("jobs").size() > static_cast<std::size_t>(w->slots))
    throw util::InputError("bad HEARTBEAT", {"message", "/jobs", std::to_string(m.array_field("jobs").size()) + " jobs",
                                             "at most its " + std::to_string(w->slots) + " slot(s)"});
  for (const auto& job : m.array_field("jobs")) {  // check them all before renewing any
    check_heartbeat_entry(job);
    listed.push_back({job["job_id"].get<std::string>(), m.string_field("worker_id"), job["lease_id"].get<std::string>()});
    checkpoints.push_back(job.contains("checkpoint")
                              ? std::optional(checked_checkpoint(job["checkpoint"], m.string_field("worker_id")))
                              : std::nullopt);
  }
  const double expiry = util::unix_now() + options_.lease_s;
  std::vector<std::string> lost;
  for (std::size_t i = 0; i < listed.size(); ++i) {
    const auto& lease = listed[i];
    const auto held = leases_.find(lease.job_id);
    if (held != leases_.end() && held->second.worker_id == lease.worker_id && held->second.lease_id == lease.lease_id) {
      held->second.expiry = expiry;
      w->progress[lease.job_id] = m.body["jobs"][i];
      if (options_.board) add_live_point(held->second.curve, m.body["jobs"][i]);
      if (const auto& checkpoint = checkpoints[i]; checkpoint && checkpoint->episode != held->second.checkpoint_episode) {
        store_.record_checkpoint(lease.job_id, *checkpoint, util::unix_now());
        held->second.checkpoint_episode = checkpoint->episode;
      }
    } else {
      lost.push_back(lease.job_id);  // done elsewhere, cancelled, re-leased or another lease id: stop it
    }
  }
  if (!lost.empty()) send(peer, protocol::make_message(msg::kCancel, {{"job_ids", lost}}));
  // A superseded lease (its job's result came from another) ends when its holder's heartbeat no longer lists it.
  std::vector<std::string> stopped;
  for (const auto& job_id : w->jobs)
    if (const auto held = leases_.find(job_id); held != leases_.end() && held->second.superseded &&
        std::none_of(listed.begin(), listed.end(), [&](const store::LeaseKey& l) { return l.job_id == job_id; }))
      stopped.push_back(job_id);
  for (const auto& job_id : stopped) forget_job(job_id);
  if (const auto interval = new_heartbeat_ms(*w)) {
    w->heartbeat_ms = *interval;
    return send(peer, protocol::make_message(msg::kHeartbeat, {{"heartbeat_ms", *interval}}));
  }
  send(peer, protocol::make_message(msg::kHeartbeat));
}

std::optional<int> Broker::new_heartbeat_ms(const Worker& w) const {
  const int target = heartbeat_ms_for(options_, workers_.size());
  if (target == w.heartbeat_ms) return std::nullopt;
  const bool far = std::abs(target - w.heartbeat_ms) * 5 > w.heartbeat_ms;
  if (!far && target != options_.heartbeat_ms) return std::nullopt;
  return target;
}

bool Broker::holder_sent(const std::string& peer, const protocol::Message& m, const std::string& job_id) {
  const auto it = leases_.find(job_id);
  const auto lease = m.body.find("lease_id");
  return it != leases_.end() && sender(peer, m) && it->second.worker_id == m.string_field("worker_id") &&
         lease != m.body.end() && lease->is_string() && lease->get_ref<const std::string&>() == it->second.lease_id;
}

void Broker::supersede(const std::string& job_id) {
  const auto it = leases_.find(job_id);
  if (it == leases_.end() || it->second.superseded) return;
  it->second.superseded = true;
  const auto w = workers_.find(it->second.worker_id);
  if (w != workers_.end()) send(w->second.peer, protocol::make_message(msg::kCancel, {{"job_ids", {job_id}}}));
}

void Broker::forget_job(const std::string& job_id) {
  dispatch_due_ = true;  // a slot may be free, or the job pending again
  const auto it = leases_.find(job_id);
  if (it == leases_.end()) return;
  const auto w = workers_.find(it->second.worker_id);
  if (w != workers_.end()) {
    w->second.jobs.erase(job_id);
    w->second.progress.erase(job_id);
  }
  leases_.erase(it);
}

namespace {
// The result of a RESULT message, checked against its job: it names the job, and carries the spec that hashes
// to that job id (so a valid result of another job cannot be stored under this one). Throws util::InputError.
protocol::JobResult checked_result(const protocol::Message& m, const std::string& job_id) {
  protocol::JobResult result = protocol::parse_job_result(m.object_field("result"), "RESULT of " + bounded(job_id, 64));
  if (result.job_id != job_id)
    throw util::InputError("result for another job", {"message", "/result/job_id", bounded(result.job_id, 64), job_id});
  if (!result.spec)
    throw util::InputError("a result without its spec", {"message", "/result/spec", "nothing", "the job's spec"});
  const std::string spec_id = protocol::job_id(*result.spec);
  if (spec_id != job_id)
    throw util::InputError("the result's spec is another job's", {"message", "/result/spec", spec_id, job_id});
  protocol::check_result_against_spec(result, *result.spec);
  return result;
}
}  // namespace

void Broker::on_result(const std::string& peer, const protocol::Message& m) {
  const std::string job_id = m.string_field("job_id");
  (void)m.string_field("worker_id"), (void)m.string_field("lease_id");  // required (PROTOCOL.md 3.3): ERROR without
  const char* outcome = "rejected";
  std::string reason;
  try {
    switch (store_.record_result(checked_result(m, job_id), util::unix_now())) {
      case store::RecordOutcome::recorded:
        outcome = "recorded";
        ++completed_since_start_;
        if (holder_sent(peer, m, job_id)) forget_job(job_id);
        else supersede(job_id);
        after_search_result(m, job_id);
        break;
      case store::RecordOutcome::duplicate:
        outcome = "duplicate";
        if (holder_sent(peer, m, job_id)) forget_job(job_id);  // the holder of a superseded lease is done with it
        spdlog::info("job {}: a late result from {}, not stored: the first result stands", job_id,
                     bounded(m.string_field("worker_id"), 64));
        break;
      case store::RecordOutcome::unknown_job: break;
    }
  } catch (const std::exception& e) {
    // A result the checks let through but a constraint refuses is the peer's data too: an answer, not an exit
    // (record_result's savepoint has rolled back). Other store failures propagate.
    if (!dynamic_cast<const util::InputError*>(&e) && !dynamic_cast<const nlohmann::json::exception*>(&e) &&
        !dynamic_cast<const store::ConstraintError*>(&e))
      throw;
    if (log_rejection()) spdlog::warn("rejected result of job {}: {}", bounded(job_id, 64), bounded(e.what()));
    reason = bounded(e.what());
  }
  ack(peer, job_id, outcome, reason);
}

// A search's job below its last rung: its final checkpoint (the RESULT's `checkpoint`) is what the next rung's
// jobs continue from, and its result may promote its configuration (PROTOCOL.md 3.7, 3.8).
void Broker::after_search_result(const protocol::Message& m, const std::string& job_id) {
  const std::vector<std::string> sweeps = store::search_sweeps_of(store_, job_id);
  searches_due_.insert(sweeps.begin(), sweeps.end());
  if (!sweeps.empty() && m.body.contains("checkpoint"))
    store_.record_checkpoint(job_id, checked_checkpoint(m.body["checkpoint"], m.string_field("worker_id")),
                             util::unix_now());
}

void Broker::advance_searches() {
  last_search_ = Clock::now();
  for (const auto& sweep : searches_due_) {
    try {
      const std::size_t added = search::advance_search(store_, sweep, util::unix_now(), &search_cache_);
      if (added > 0) {
        spdlog::info("sweep {}: {} job(s) of the next rungs", sweep, added);
        dispatch_due_ = true;
      }
    } catch (const util::InputError& e) {
      spdlog::error("sweep {}: its search cannot go on: {}", sweep, e.what());
    }
  }
  searches_due_.clear();
  // The next decisions wait at least 5 times what these took, so that deciding never takes more than a sixth of
  // the broker's time, whatever the searches' size (bench_decision: about 0.2 s at the paper's).
  search_interval_ = std::max<Clock::duration>(kSearchInterval, 5 * (Clock::now() - last_search_));
}

void Broker::on_failed(const std::string& peer, const protocol::Message& m) {
  const std::string& job_id = m.string_field("job_id");
  const store::LeaseKey lease{job_id, m.string_field("worker_id"), m.string_field("lease_id")};
  const std::string& error_class = m.string_field("error_class");
  if (!is_error_class(error_class))
    throw util::InputError("bad FAILED", {"message", "/error_class", bounded(error_class, 64),
                                          "input, runtime, crash or signal"});
  const std::string message = bounded(m.string_field("message"), kMaxStoredErrorBytes);
  if (!sender(peer, m)) return ack(peer, job_id, "ignored");
  switch (store_.record_failure(lease, error_class, message, options_.max_attempts, util::unix_now())) {
    case store::FailureOutcome::requeued:
    case store::FailureOutcome::failed:
      spdlog::warn("job {} failed on {}: {}", job_id, lease.worker_id, bounded(message));
      forget_job(job_id);
      return ack(peer, job_id, "recorded");
    case store::FailureOutcome::ignored:
      if (const auto held = leases_.find(job_id);
          held != leases_.end() && held->second.superseded && holder_sent(peer, m, job_id))
        forget_job(job_id);  // the holder of a superseded lease stopped it
      return ack(peer, job_id, "ignored");
    case store::FailureOutcome::unknown_job: return ack(peer, job_id, "rejected");
  }
}

void Broker::on_handback(const std::string& peer, const protocol::Message& m) {
  if (m.array_field("job_ids").size() > static_cast<std::size_t>(options_.max_slots))
    throw util::InputError("bad HANDBACK", {"message", "/job_ids", std::to_string(m.array_field("job_ids").size()) + " ids",
                                            "at most " + std::to_string(options_.max_slots)});
  const auto ids = m.string_array_field("job_ids");
  Worker* w = sender(peer, m);
  bool handed_back = false;
  for (const auto& id : ids) {
    if (w && store_.hand_back(id, m.string_field("worker_id"), util::unix_now())) {
      forget_job(id);
      handed_back = true;
    } else {
      ack(peer, id, "ignored");  // not its job: it stays with its holder, and nothing else changes
    }
  }
  if (handed_back) w->accepting = false;
}

void Broker::on_bye(const std::string& peer, const protocol::Message& m) {
  if (!sender(peer, m)) return reply_error(peer, "unknown worker: send READY first");
  const std::string worker_id = m.string_field("worker_id");
  store_.hand_back_all(worker_id, util::unix_now());
  const auto it = workers_.find(worker_id);
  for (const auto& id : std::set<std::string>(it->second.jobs)) forget_job(id);
  (void)store_.set_worker_state(worker_id, "gone");
  unregister(workers_.find(worker_id));
  spdlog::info("worker {} left", worker_id);
}

void Broker::store_last_seen() {
  last_seen_stored_ = Clock::now();
  for (auto& [id, w] : workers_) {
    if (w.last_seen_stored) continue;
    (void)store_.heartbeat_worker(id, w.last_seen_unix);
    w.last_seen_stored = true;
  }
}

void Broker::hold(const std::string& job_id, const std::string& worker_id, const std::string& lease_id,
                  double expiry) {
  leases_[job_id] = {worker_id, lease_id, expiry, expiry};
}

bool Broker::store_renewal(const std::string& job_id, Held& held) {
  if (held.expiry <= held.stored_expiry) return true;
  if (!store_.renew_lease({job_id, held.worker_id, held.lease_id}, held.expiry)) return false;
  held.stored_expiry = held.expiry;
  return true;
}

void Broker::store_renewals(double before) {
  std::vector<std::string> gone;
  for (auto& [job_id, held] : leases_)
    if (!held.superseded && held.stored_expiry < before && !store_renewal(job_id, held)) gone.push_back(job_id);
  for (const auto& job_id : gone) {
    // The store no longer has this lease (another process cancelled or retried its sweep with --db): stop it.
    const auto w = workers_.find(leases_.at(job_id).worker_id);
    if (w != workers_.end()) send(w->second.peer, protocol::make_message(msg::kCancel, {{"job_ids", {job_id}}}));
    forget_job(job_id);
  }
}

bool Broker::log_rejection() {
  const auto now = Clock::now();
  if (now - rejection_second_ >= std::chrono::seconds(1)) {
    log_suppressed();
    rejection_second_ = now;
    rejections_logged_ = 0;
  }
  if (rejections_logged_ < kRejectionLogsPerSecond) {
    ++rejections_logged_;
    return true;
  }
  ++rejections_suppressed_;
  return false;
}

void Broker::log_suppressed() {
  if (rejections_suppressed_ == 0) return;
  spdlog::warn("{} more rejected message(s) not logged", rejections_suppressed_);
  rejections_suppressed_ = 0;
}

std::string Broker::new_lease_id() { return lease_prefix_ + "-" + std::to_string(++next_lease_); }

void Broker::periodic() {
  last_periodic_ = Clock::now();
  // The renewal pass writes every lease with under half a lease left in the store, once every quarter lease: a
  // lease its worker still renews never lapses there, and the pass walks the leases a few times a lease, not
  // twice a second.
  const auto renewal_interval = std::chrono::duration<double>(options_.lease_s / 4);
  if (last_periodic_ - last_renewals_ >= renewal_interval) {
    last_renewals_ = last_periodic_;
    store_renewals(util::unix_now() + options_.lease_s / 2);
  }
  const auto expired = store_.expire_leases(util::unix_now(), options_.max_attempts);
  for (const auto& id : expired.requeued) {
    spdlog::warn("lease of job {} expired: re-queued", id);
    forget_job(id);
  }
  for (const auto& id : expired.failed) {
    spdlog::warn("lease of job {} expired for the last time: failed", id);
    forget_job(id);
  }
  // A superseded lease whose holder stopped renewing it (the store has no lease to expire: the job is done).
  std::vector<std::string> lapsed;
  for (const auto& [job_id, held] : leases_)
    if (held.superseded && held.expiry < util::unix_now()) lapsed.push_back(job_id);
  for (const auto& id : lapsed) forget_job(id);
  if (!searches_due_.empty() && last_periodic_ - last_search_ >= search_interval_) advance_searches();
  if (last_periodic_ - last_seen_stored_ >= kLastSeenStoreInterval) store_last_seen();
  if (last_periodic_ - rejection_second_ >= std::chrono::seconds(1)) log_suppressed();
  if (options_.board && last_periodic_ - last_publish_ >= std::chrono::seconds(1)) {
    last_publish_ = last_periodic_;
    options_.board->publish(live_snapshot(/*curves=*/true));
  }
  for (auto it = workers_.begin(); it != workers_.end();) {
    const auto next = std::next(it);
    Worker& w = it->second;
    const auto silence = std::chrono::milliseconds(static_cast<std::int64_t>(w.heartbeat_ms) * options_.liveness);
    if (Clock::now() - w.last_seen > silence) {
      // Its leases run on until they expire: the worker may come back and keep them.
      spdlog::warn("worker {} lost (silent for {} ms)", it->first, silence.count());
      (void)store_.heartbeat_worker(it->first, w.last_seen_unix);
      (void)store_.set_worker_state(it->first, "lost");
      unregister(it);
    } else if (w.accepting && static_cast<int>(w.jobs.size()) < w.slots) {
      dispatch_due_ = true;  // a free slot, and expired leases may have made jobs pending: a pass catches anything
    }
    it = next;
  }
}

void Broker::dispatch() {
  dispatch_due_ = false;
  for (auto& [worker_id, w] : workers_) {
    while (w.accepting && static_cast<int>(w.jobs.size()) < w.slots) {
      const auto lease = store_.lease_next(worker_id, new_lease_id(), util::unix_now(), options_.lease_s);
      if (!lease) return;  // nothing pending for anyone
      w.jobs.insert(lease->job_id);
      hold(lease->job_id, worker_id, lease->lease_id, lease->expiry);
      nlohmann::json m = protocol::make_message(msg::kLease, {{"job_id", lease->job_id},
                                                              {"lease_id", lease->lease_id},
                                                              {"expires_in_s", options_.lease_s},
                                                              {"spec", nlohmann::json::parse(lease->spec)}});
      if (const auto& c = lease->checkpoint)
        m["checkpoint"] = {{"episode", c->episode}, {"path", c->path}, {"bytes", c->bytes}, {"worker_id", c->worker_id}};
      if (lease->keep_state) m["checkpoint_at_end"] = true;
      send(w.peer, m);
    }
  }
}

void Broker::on_client(const std::string& peer, const protocol::Message& m) {
  const bool client_type = m.type == msg::kSubmit || m.type == msg::kStatus || m.type == msg::kCancelSweep ||
                           m.type == msg::kRetrySweep || m.type == msg::kDrainWorker;
  if (!client_type)
    throw util::InputError("unknown message type " + bounded(m.type, 64),
                           {"message", "/type", bounded(m.type, 64), "a type of PROTOCOL.md section 3"});
  const std::string request_id = m.string_field("request_id");
  dispatch_due_ = true;  // a submit or a retry may have made jobs pending
  nlohmann::json reply;
  if (m.type == msg::kSubmit) {
    return start_submission(peer, m);
  } else if (m.type == msg::kStatus) {
    if (status_reader_) return queue_status(peer, m);
    reply = status_reply(m);
  } else if (m.type == msg::kCancelSweep) {
    const auto cancelled = store_.cancel_sweep(m.string_field("sweep"), util::unix_now());
    if (!cancelled) throw util::InputError("unknown sweep", {"message", "/sweep", m.string_field("sweep"), "a submitted sweep"});
    for (const auto& id : *cancelled) {
      const auto held = leases_.find(id);
      if (held != leases_.end() && workers_.count(held->second.worker_id))
        send(workers_[held->second.worker_id].peer, protocol::make_message(msg::kCancel, {{"job_ids", {id}}}));
      forget_job(id);
    }
    reply = protocol::make_message(msg::kDone, {{"changed", cancelled->size()}});
  } else if (m.type == msg::kRetrySweep) {
    const auto diverged = m.body.find("diverged");
    if (diverged != m.body.end() && !diverged->is_boolean())
      throw util::InputError("bad RETRY_SWEEP", {"message", "/diverged", diverged->dump().substr(0, 64), "true or false"});
    const auto changed = store_.retry_sweep(m.string_field("sweep"), diverged != m.body.end() && diverged->get<bool>(),
                                            util::unix_now());
    if (!changed) throw util::InputError("unknown sweep", {"message", "/sweep", m.string_field("sweep"), "a submitted sweep"});
    reply = protocol::make_message(msg::kDone, {{"changed", *changed}});
  } else if (m.type == msg::kDrainWorker) {
    const auto it = workers_.find(m.string_field("worker_id"));
    if (it != workers_.end()) {
      it->second.accepting = false;
      send(it->second.peer, protocol::make_message(msg::kDrain));
    }
    reply = protocol::make_message(msg::kDone, {{"changed", it == workers_.end() ? 0 : 1}});
  }
  reply["request_id"] = request_id;
  send(peer, reply);
}

namespace {
// Jobs a step stores of a big SUBMIT: a few tens of milliseconds of inserts, then the broker answers again.
constexpr std::size_t kSubmitChunkJobs = 2000;
}  // namespace

void Broker::start_submission(const std::string& peer, const protocol::Message& m) {
  Submission s;
  s.peer = peer;
  s.request_id = m.string_field("request_id");
  const std::string source = bounded(m.body.contains("source") ? m.string_field("source") : "<submitted sweep>", 256);
  if (m.body.contains("text")) {  // the sweep file as written, comments included: kept in sweeps.source
    s.text = m.string_field("text");
  } else {
    s.text = m.object_field("sweep").dump();
  }
  if (s.text.size() > protocol::kMaxSweepTextBytes)
    throw util::InputError("a sweep file too large", {"SUBMIT", m.body.contains("text") ? "/text" : "/sweep",
                                                      std::to_string(s.text.size()) + " bytes",
                                                      "at most " + std::to_string(protocol::kMaxSweepTextBytes)});
  // Parsed and checked on the stream's thread (PROTOCOL.md 3.5): the broker goes on answering heartbeats. The
  // stored sweeps' spec versions travel with it, as the thread has no store.
  s.stream = std::make_unique<ingest::SweepStream>(
      [text = s.text, source, versions = store_.sweep_spec_versions()] {
        sweep::SweepFile file =
            sweep::parse_sweep(protocol::parse_json(text, {source, "a JSON object (comments allowed)", true}), source);
        const auto stored = versions.find(file.name);
        sweep::settle_spec_version(file, stored == versions.end() ? std::nullopt : std::optional(stored->second));
        return file;
      },
      kSubmitChunkJobs);
  submissions_.push_back(std::move(s));
}

void Broker::advance_submission() {
  Submission& s = submissions_.front();
  const ingest::SweepStream::State state = s.stream->state();
  if (state == ingest::SweepStream::State::checking) return;
  if (state == ingest::SweepStream::State::invalid) {
    spdlog::warn("rejected SUBMIT: {}", bounded(s.stream->error()));
    reply_error(s.peer, s.stream->error(), {{"request_id", s.request_id}});
    submissions_.pop_front();
    return;
  }
  if (!s.opened) {
    s.file = s.stream->file();
    s.report = store_.open_sweep(s.file.name, s.file.description, s.file.priority, s.text, util::unix_now(),
                                 *s.file.spec_version);
    s.opened = true;
  }
  if (auto chunk = s.stream->next_chunk()) {
    store_.add_sweep_jobs(s.file.name, chunk->data(), chunk->size(), util::unix_now(), s.report);
    s.stored += chunk->size();
    dispatch_due_ = true;
  }
  if (s.stream->state() != ingest::SweepStream::State::finished) return;
  store_.finish_sweep(s.file.name, util::unix_now(), s.report);
  spdlog::info("sweep {} submitted: {} jobs, {} new", s.file.name, s.stored, s.report.new_jobs);
  nlohmann::json reply = protocol::make_message(msg::kSubmitted, {{"sweep", s.file.name}, {"jobs", s.stored},
                                                                  {"new_jobs", s.report.new_jobs},
                                                                  {"new_memberships", s.report.new_memberships}});
  reply["request_id"] = s.request_id;
  send(s.peer, reply);
  submissions_.pop_front();
}

status::LiveSnapshot Broker::live_snapshot(bool curves) const {
  status::LiveSnapshot live{nlohmann::json::array(), completed_since_start_, started_unix_, {}};
  if (curves)
    for (const auto& [job_id, held] : leases_)
      if (held.curve) live.curves.emplace(job_id, held.curve);
  const auto now = Clock::now();
  const double now_unix = util::unix_now();
  for (const auto& [id, w] : workers_) {
    const double age = std::chrono::duration<double>(now - w.last_seen).count();
    live.workers.push_back({{"worker_id", id}, {"info", w.info}, {"slots", w.slots}, {"jobs", w.jobs.size()},
                            {"job_ids", w.jobs}, {"progress", w.progress}, {"last_seen_unix", now_unix - age},
                            {"draining", !w.accepting}});
  }
  return live;
}

void Broker::queue_status(const std::string& peer, const protocol::Message& m) {
  const std::string sweep = m.body.value("sweep", std::string());
  if (sweep.size() > 256) throw util::InputError("bad STATUS", {"message", "/sweep", bounded(sweep, 64), "a sweep name"});
  for (const auto& p : pending_status_)
    if (p.peer == peer)
      throw util::InputError("a STATUS of this client is still being answered",
                             {"message", "/type", "STATUS", "one STATUS at a time per client (PROTOCOL.md 3.5)"});
  if (pending_status_.size() >= kMaxPendingStatus)
    throw util::InputError("too many STATUS requests waiting", {"message", "/type", "STATUS", "fewer clients at once"});
  pending_status_.push_back({peer, m.string_field("request_id"), sweep, status_reader_->request()});
}

void Broker::answer_status() {
  const auto [generation, sweeps] = status_reader_->latest();
  if (generation < pending_status_.front().generation) return;  // they wait in arrival order, as their generations
  const status::LiveSnapshot live = live_snapshot();
  const double now = util::unix_now();
  while (!pending_status_.empty() && pending_status_.front().generation <= generation) {
    const PendingStatus p = std::move(pending_status_.front());
    pending_status_.pop_front();
    nlohmann::json chosen = nlohmann::json::array();
    for (const auto& s : *sweeps)
      if (p.sweep.empty() || s["name"] == p.sweep) chosen.push_back(s);
    nlohmann::json reply = protocol::make_message(msg::kStatusReply, status::status_body(std::move(chosen), live, now));
    reply["request_id"] = p.request_id;
    send(p.peer, std::move(reply));
  }
}

nlohmann::json Broker::status_reply(const protocol::Message& m) {
  nlohmann::json body = status::status_body(status::sweeps_status(store_, m.body.value("sweep", std::string())), live_snapshot(),
                                    util::unix_now());
  return protocol::make_message(msg::kStatusReply, std::move(body));
}

}  // namespace sprout::broker

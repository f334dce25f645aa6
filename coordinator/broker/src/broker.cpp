#include "sprout/broker/broker.hpp"

#include <spdlog/spdlog.h>
#include <sys/resource.h>

#include "sprout/protocol/job_json.hpp"
#include "sprout/protocol/result_json.hpp"
#include "sprout/util/error.hpp"

namespace sprout::broker {
namespace {
namespace msg = protocol::msg;
using Clock = std::chrono::steady_clock;
}  // namespace

double unix_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

store::NewJob to_new_job(const protocol::JobSpec& spec, const std::string& block, const std::string& label) {
  return {protocol::job_id(spec), sweep::configuration_id(spec), protocol::canonical_text(spec), spec.env.name,
          protocol::algorithm_name(spec.algorithm.name), protocol::transfer_method_name(spec.transfer.method),
          spec.seed, block, label};
}

std::vector<store::NewJob> to_new_jobs(const sweep::Expansion& expansion) {
  std::vector<store::NewJob> jobs;
  for (const auto& j : expansion.jobs) {
    const auto& first = j.labels.front();
    jobs.push_back({j.id, j.configuration_id, j.canonical_text, j.spec.env.name,
                    protocol::algorithm_name(j.spec.algorithm.name), protocol::transfer_method_name(j.spec.transfer.method),
                    j.spec.seed, first.block, first.assignment});
  }
  return jobs;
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
      router_(bind_router(context_, options_)) {
  const double grace = options_.liveness * options_.heartbeat_ms / 1000.0;
  const auto extended = store_.grace_all_leases(unix_now() + grace);
  if (extended > 0) spdlog::info("restart: {} running lease(s) extended by {:.1f} s for their workers", extended, grace);
  started_ = last_periodic_ = Clock::now();
  spdlog::info("serving on {}", router_.endpoint());
}

void Broker::run(const std::atomic<bool>& stop) {
  while (!stop) step(std::chrono::milliseconds(100));
}

namespace {
// A burst of waiting messages is handled as one store transaction (one commit instead of one or two per
// message), at most this many messages or this long, so that the first reply of a burst is not held back long.
constexpr int kMaxBatchMessages = 64;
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
  if (!in && !periodic_due) return;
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

void Broker::handle(const channel::Incoming& in) {
  if (in.multipart) {
    urgent_ = true;
    return reply_error(in.peer, "a message is one frame");
  }
  protocol::Message m;
  try {
    m = protocol::decode(in.frame);
  } catch (const std::exception& e) {
    spdlog::warn("malformed message: {}", e.what());
    urgent_ = true;
    return reply_error(in.peer, e.what());
  }
  if (m.type != msg::kHeartbeat) urgent_ = true;
  try {
    if (m.type == msg::kReady) on_ready(in.peer, m);
    else if (m.type == msg::kHeartbeat) on_heartbeat(in.peer, m);
    else if (m.type == msg::kResult) on_result(in.peer, m);
    else if (m.type == msg::kFailed) on_failed(in.peer, m);
    else if (m.type == msg::kHandback) on_handback(m);
    else if (m.type == msg::kBye) on_bye(m);
    else on_client(in.peer, m);
  } catch (const std::exception& e) {
    // A bad message (InputError, or a JSON type error from a field deep inside it); store failures propagate.
    if (!dynamic_cast<const util::InputError*>(&e) && !dynamic_cast<const nlohmann::json::exception*>(&e)) throw;
    spdlog::warn("rejected {} message: {}", m.type, e.what());
    const auto id = m.body.find("job_id");
    reply_error(in.peer, e.what(), id != m.body.end() && id->is_string() ? id->get<std::string>() : "");
  }
}

Broker::Worker* Broker::worker_of(const protocol::Message& m) {
  const auto it = workers_.find(m.string_field("worker_id"));
  return it == workers_.end() ? nullptr : &it->second;
}

void Broker::reply_error(const std::string& peer, const std::string& message, const std::string& job_id) {
  nlohmann::json e = {{"message", message}};
  if (!job_id.empty()) e["job_id"] = job_id;
  send(peer, protocol::make_message(msg::kError, e));
}

void Broker::on_ready(const std::string& peer, const protocol::Message& m) {
  const std::string worker_id = m.string_field("worker_id");
  const int slots = static_cast<int>(m.int_field("slots"));
  if (slots < 1) throw util::InputError("bad READY", {"message", "/slots", std::to_string(slots), "at least 1"});
  Worker& w = workers_[worker_id];
  w.peer = peer;
  w.slots = slots;
  w.info = m.body.value("info", nlohmann::json::object());
  w.last_seen = Clock::now();
  w.accepting = true;
  w.jobs.clear();
  const double now = unix_now();
  nlohmann::json keep = nlohmann::json::array(), drop = nlohmann::json::array();
  for (const auto& held : m.array_field("held"))  // validate before changing anything
    if (!held.is_object() || !held.contains("job_id") || !held["job_id"].is_string())
      throw util::InputError("bad READY", {"message", "/held", held.dump().substr(0, 80), "objects with a string job_id"});
  for (const auto& held : m.array_field("held")) {
    const std::string job = held["job_id"].get<std::string>();
    if (store_.reclaim_lease(job, worker_id, now + options_.lease_s)) {
      keep.push_back(job);
      w.jobs.insert(job);
      job_owner_[job] = worker_id;
    } else {
      drop.push_back(job);
    }
  }
  store_.upsert_worker(worker_id, w.info.dump(), slots, now);
  dispatch_due_ = true;
  spdlog::info("worker {} ready: {} slot(s), kept {} job(s), dropped {}", worker_id, slots, keep.size(), drop.size());
  send(peer, protocol::make_message(msg::kWelcome, {{"heartbeat_ms", options_.heartbeat_ms},
                                                            {"liveness", options_.liveness},
                                                            {"lease_s", options_.lease_s},
                                                            {"keep", keep},
                                                            {"drop", drop}}));
}

void Broker::on_heartbeat(const std::string& peer, const protocol::Message& m) {
  Worker* w = worker_of(m);
  if (!w) return reply_error(peer, "unknown worker: send READY first");
  w->peer = peer;
  w->last_seen = Clock::now();
  const double expiry = unix_now() + options_.lease_s;
  std::vector<std::string> lost;
  for (const auto& job : m.array_field("jobs")) {
    const std::string id = job.value("job_id", "");
    if (store_.renew_lease(id, m.string_field("worker_id"), expiry)) {
      w->progress[id] = job;
    } else {
      lost.push_back(id);  // done elsewhere, cancelled or re-leased: stop it
      w->jobs.erase(id);
      dispatch_due_ = true;
    }
  }
  (void)store_.heartbeat_worker(m.string_field("worker_id"), unix_now());
  if (!lost.empty()) send(peer, protocol::make_message(msg::kCancel, {{"job_ids", lost}}));
  send(peer, protocol::make_message(msg::kHeartbeat));
}

void Broker::forget_job(const std::string& job_id) {
  dispatch_due_ = true;  // a slot may be free, or the job pending again
  const auto it = job_owner_.find(job_id);
  if (it == job_owner_.end()) return;
  const auto w = workers_.find(it->second);
  if (w != workers_.end()) {
    w->second.jobs.erase(job_id);
    w->second.progress.erase(job_id);
  }
  job_owner_.erase(it);
}

void Broker::on_result(const std::string& peer, const protocol::Message& m) {
  const std::string job_id = m.string_field("job_id");
  if (Worker* w = worker_of(m)) w->last_seen = Clock::now();
  std::string outcome = "rejected";
  try {
    const protocol::JobResult result = protocol::parse_job_result(m.object_field("result"), "RESULT of " + job_id);
    if (result.job_id != job_id)
      throw util::InputError("result for another job", {"message", "/result/job_id", result.job_id, job_id});
    switch (store_.record_result(result, unix_now())) {
      case store::RecordOutcome::recorded: outcome = "recorded"; ++completed_since_start_; break;
      case store::RecordOutcome::duplicate: outcome = "duplicate"; break;
      case store::RecordOutcome::unknown_job: outcome = "rejected"; break;
    }
  } catch (const util::InputError& e) {
    spdlog::warn("rejected result of job {}: {}", job_id, e.what());
  }
  forget_job(job_id);
  send(peer, protocol::make_message(msg::kAck, {{"job_id", job_id}, {"outcome", outcome}}));
}

void Broker::on_failed(const std::string& peer, const protocol::Message& m) {
  const std::string job_id = m.string_field("job_id");
  const auto outcome = store_.record_failure(job_id, m.string_field("error_class"), m.string_field("message"),
                                             options_.max_attempts, unix_now());
  spdlog::warn("job {} failed on {}: {}", job_id, m.string_field("worker_id"), m.string_field("message"));
  forget_job(job_id);
  send(peer, protocol::make_message(
                         msg::kAck, {{"job_id", job_id},
                                     {"outcome", outcome == store::FailureOutcome::unknown_job ? "rejected" : "recorded"}}));
}

void Broker::on_handback(const protocol::Message& m) {
  const std::string worker_id = m.string_field("worker_id");
  for (const auto& id : m.string_array_field("job_ids")) {
    (void)store_.hand_back(id, worker_id, unix_now());
    forget_job(id);
  }
  if (Worker* w = worker_of(m)) w->accepting = false;
}

void Broker::on_bye(const protocol::Message& m) {
  const std::string worker_id = m.string_field("worker_id");
  store_.hand_back_all(worker_id, unix_now());
  if (Worker* w = worker_of(m))
    for (const auto& id : std::set<std::string>(w->jobs)) forget_job(id);
  (void)store_.set_worker_state(worker_id, "gone");
  workers_.erase(worker_id);
  spdlog::info("worker {} left", worker_id);
}

void Broker::periodic() {
  last_periodic_ = Clock::now();
  const auto expired = store_.expire_leases(unix_now(), options_.max_attempts);
  for (const auto& id : expired.requeued) {
    spdlog::warn("lease of job {} expired: re-queued", id);
    forget_job(id);
  }
  for (const auto& id : expired.failed) {
    spdlog::warn("lease of job {} expired for the last time: failed", id);
    forget_job(id);
  }
  const auto silence = std::chrono::milliseconds(options_.heartbeat_ms * options_.liveness);
  for (auto it = workers_.begin(); it != workers_.end();) {
    if (Clock::now() - it->second.last_seen > silence) {
      // Its leases run on until they expire: the worker may come back and keep them.
      spdlog::warn("worker {} lost (silent for {} ms)", it->first, silence.count());
      (void)store_.set_worker_state(it->first, "lost");
      for (const auto& id : it->second.jobs) job_owner_.erase(id);
      it = workers_.erase(it);
    } else {
      ++it;
    }
  }
  dispatch_due_ = true;  // expired leases are pending again; a periodic pass also catches anything else
}

void Broker::dispatch() {
  dispatch_due_ = false;
  for (auto& [worker_id, w] : workers_) {
    while (w.accepting && static_cast<int>(w.jobs.size()) < w.slots) {
      const auto lease = store_.lease_next(worker_id, unix_now(), options_.lease_s);
      if (!lease) return;  // nothing pending for anyone
      w.jobs.insert(lease->job_id);
      job_owner_[lease->job_id] = worker_id;
      send(w.peer, protocol::make_message(msg::kLease, {{"job_id", lease->job_id},
                                                                {"lease_id", std::to_string(++next_lease_)},
                                                                {"expires_in_s", options_.lease_s},
                                                                {"spec", nlohmann::json::parse(lease->spec)}}));
    }
  }
}

void Broker::on_client(const std::string& peer, const protocol::Message& m) {
  const std::string request_id = m.string_field("request_id");
  dispatch_due_ = true;  // a submit or a retry may have made jobs pending
  nlohmann::json reply;
  if (m.type == msg::kSubmit) {
    const auto file = sweep::parse_sweep(m.object_field("sweep"), m.body.value("source", "<submitted sweep>"));
    const auto expansion = sweep::expand(file);
    const auto report = store_.add_sweep(file.name, file.description, file.priority, m.object_field("sweep").dump(),
                                         to_new_jobs(expansion), unix_now());
    reply = protocol::make_message(msg::kSubmitted, {{"sweep", file.name}, {"jobs", expansion.jobs.size()},
                                                     {"new_jobs", report.new_jobs},
                                                     {"new_memberships", report.new_memberships}});
  } else if (m.type == msg::kStatus) {
    reply = status_reply(m);
  } else if (m.type == msg::kCancelSweep) {
    const auto cancelled = store_.cancel_sweep(m.string_field("sweep"), unix_now());
    if (!cancelled) throw util::InputError("unknown sweep", {"message", "/sweep", m.string_field("sweep"), "a submitted sweep"});
    for (const auto& id : *cancelled) {
      const auto owner = job_owner_.find(id);
      if (owner != job_owner_.end() && workers_.count(owner->second))
        send(workers_[owner->second].peer, protocol::make_message(msg::kCancel, {{"job_ids", {id}}}));
      forget_job(id);
    }
    reply = protocol::make_message(msg::kDone, {{"changed", cancelled->size()}});
  } else if (m.type == msg::kRetrySweep) {
    const auto changed = store_.retry_sweep(m.string_field("sweep"), m.body.value("diverged", false), unix_now());
    if (!changed) throw util::InputError("unknown sweep", {"message", "/sweep", m.string_field("sweep"), "a submitted sweep"});
    reply = protocol::make_message(msg::kDone, {{"changed", *changed}});
  } else if (m.type == msg::kDrainWorker) {
    const auto it = workers_.find(m.string_field("worker_id"));
    if (it != workers_.end()) {
      it->second.accepting = false;
      send(it->second.peer, protocol::make_message(msg::kDrain));
    }
    reply = protocol::make_message(msg::kDone, {{"changed", it == workers_.end() ? 0 : 1}});
  } else {
    throw util::InputError("unknown message type", {"message", "/type", m.type, "a type of PROTOCOL.md section 3"});
  }
  reply["request_id"] = request_id;
  send(peer, reply);
}

nlohmann::json sweeps_status(store::Store& store, const std::string& only) {
  std::vector<std::string> names;
  if (!only.empty()) {
    names.push_back(only);
  } else {
    auto stmt = store.database().query("SELECT name FROM sweeps ORDER BY priority DESC, name");
    while (stmt->step()) names.push_back(stmt->column_text(0));
  }
  nlohmann::json sweeps = nlohmann::json::array();
  for (const auto& name : names) {
    const auto p = store.progress(name);
    if (!p) continue;
    sweeps.push_back({{"name", name}, {"total", p->total()}, {"pending", p->pending}, {"running", p->leased},
                      {"done", p->done}, {"failed", p->failed}, {"diverged", p->diverged}, {"cancelled", p->cancelled}});
  }
  return sweeps;
}

nlohmann::json Broker::status_reply(const protocol::Message& m) {
  const nlohmann::json sweeps = sweeps_status(store_, m.body.value("sweep", std::string()));
  std::int64_t remaining = 0;
  for (const auto& s : sweeps) remaining += s["pending"].get<std::int64_t>() + s["running"].get<std::int64_t>();
  nlohmann::json workers = nlohmann::json::array();
  for (const auto& [id, w] : workers_) {
    const double last = std::chrono::duration<double>(Clock::now() - w.last_seen).count();
    workers.push_back({{"worker_id", id}, {"info", w.info}, {"slots", w.slots}, {"jobs", w.jobs.size()},
                       {"progress", w.progress}, {"last_seen_s", last}});
  }
  const double hours = std::chrono::duration<double>(Clock::now() - started_).count() / 3600.0;
  const double per_hour = hours > 0 ? completed_since_start_ / hours : 0.0;
  return protocol::make_message(msg::kStatusReply, {{"sweeps", sweeps}, {"workers", workers},
                                                    {"throughput_per_h", per_hour},
                                                    {"eta_s", per_hour > 0 ? remaining / per_hour * 3600.0 : -1.0}});
}

}  // namespace sprout::broker

#include "sprout/client/client.hpp"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <cstdlib>
#include <random>
#include <string_view>
#include <thread>
#include <vector>

#include <spdlog/spdlog.h>
#include <zmq.hpp>

#include "sprout/channel/channel.hpp"
#include "sprout/util/build_info.hpp"
#include "sprout/util/error.hpp"
#include "sprout/client/job_process.hpp"
#include "sprout/runner/runner.hpp"

namespace sprout::worker {
namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;
namespace msg = protocol::msg;

// The start of the coordinator's ERROR for a message from a worker it has no READY from (PROTOCOL.md 3.6).
constexpr std::string_view kUnknownWorker = "unknown worker";

std::atomic<int> g_stop_signals{0};
std::atomic<bool> g_drain{false};

void on_stop(int) {
  if (g_stop_signals.fetch_add(1) >= 1) _exit(130);  // second signal: stop at once
}
void on_drain(int) { g_drain = true; }

// JOB_ID.state: 32 lower-case hex digits and ".state".
bool is_checkpoint_name(const std::string& name) {
  if (name.size() != 32 + 6 || !name.ends_with(".state")) return false;
  return std::all_of(name.begin(), name.begin() + 32, [](char c) { return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'); });
}

// Capped, jittered exponential backoff: 250 ms doubling to 10 s, times a factor in [0.5, 1.5].
class Backoff {
 public:
  milliseconds next() {
    const double base = std::min(10000.0, 250.0 * static_cast<double>(1u << std::min(attempt_++, 6u)));
    std::uniform_real_distribution<double> jitter(0.5, 1.5);  // timing only: no determinism needed
    return milliseconds(static_cast<long>(base * jitter(rng_)));
  }
  void reset() { attempt_ = 0; }

 private:
  unsigned attempt_ = 0;
  std::mt19937 rng_{std::random_device{}()};
};

class Client {
 public:
  explicit Client(const ClientOptions& o) : options_(o) {
    worker_id_ = o.worker_id.empty() ? default_id() : o.worker_id;
  }

  int run() {
    connect();
    auto last_activity = Clock::now();
    for (;;) {
      if (g_stop_signals > 0) return shut_down();
      if (g_drain && !draining_) {
        draining_ = true;
        spdlog::info("draining: finishing {} job(s), taking no new ones", jobs_.size());
      }
      poll_once();
      reap();
      const auto now = Clock::now();
      if (now - last_heartbeat_ >= heartbeat_) send_heartbeat();
      if (connection_lost()) {
        reconnect();
      } else if (now - last_heard_ > heartbeat_ * liveness_) {
        spdlog::warn("no word from the coordinator at {} for {} ms", options_.endpoint, (heartbeat_ * liveness_).count());
        reconnect();
      }
      if (!jobs_.empty() || !unacked_.empty()) last_activity = now;
      if (draining_ && jobs_.empty() && unacked_.empty()) return say_bye();
      if (options_.exit_when_idle && jobs_.empty() && unacked_.empty() && now - last_activity > options_.idle_exit)
        return say_bye();
    }
  }

 private:
  static std::string default_id() {
    char host[256] = {0};
    ::gethostname(host, sizeof host - 1);
    return std::string(host) + ":" + std::to_string(::getpid()) + ":" + std::to_string(std::random_device{}() % 100000);
  }

  void connect() {
    dealer_ = std::make_unique<channel::Dealer>(context_, options_.endpoint,
                                                options_.curve ? &*options_.curve : nullptr, /*watch_connection=*/true);
    register_jobs();
    last_heard_ = last_heartbeat_ = Clock::now();
  }

  // READY with the jobs still running and the results not yet acknowledged.
  void register_jobs() {
    nlohmann::json held = nlohmann::json::array(), unacked = nlohmann::json::array();
    for (const auto& [id, job] : jobs_) held.push_back({{"job_id", id}, {"lease_id", job->lease_id()}});
    for (const auto& [id, m] : unacked_) unacked.push_back(id);
    send(protocol::make_message(msg::kReady, {{"worker_id", worker_id_}, {"build_id", util::build_id()},
                                              {"slots", options_.slots}, {"held", held}, {"unacked", unacked},
                                              {"info", options_.info}}));
    last_ready_ = Clock::now();
  }

  // A disconnect, or a handshake the coordinator refused (libzmq then gives that connection up for good), as the
  // socket monitor reports them. Logged with the likely cause.
  bool connection_lost() {
    while (const auto event = dealer_->next_event()) {
      if (*event == channel::ConnectionEvent::connected) continue;
      if (*event == channel::ConnectionEvent::disconnected && dealer_->ever_connected())
        spdlog::warn("lost the connection to the coordinator at {}", options_.endpoint);
      else
        spdlog::warn("cannot connect to the coordinator at {}: {}", options_.endpoint,
                     channel::refusal_cause(*event, options_.curve.has_value()));
      return true;
    }
    return false;
  }

  // PROTOCOL.md 3.2: a new socket after a capped, jittered backoff, and READY again.
  void reconnect() {
    const auto wait = backoff_.next();
    spdlog::warn("reconnecting to {} in {} ms", options_.endpoint, wait.count());
    dealer_.reset();
    const auto until = Clock::now() + wait;
    while (Clock::now() < until && g_stop_signals == 0) {
      std::this_thread::sleep_for(milliseconds(50));
      reap();  // jobs keep running and finishing while we are away
    }
    connect();
  }

  void send(const nlohmann::json& m) {
    if (dealer_) dealer_->send(m);
  }

  void poll_once() {
    std::vector<zmq::pollitem_t> items{{dealer_->socket().handle(), 0, ZMQ_POLLIN, 0}};
    for (const auto& [id, job] : jobs_) items.push_back({nullptr, job->fd(), ZMQ_POLLIN, 0});
    try {
      zmq::poll(items.data(), items.size(), milliseconds(100));
    } catch (const zmq::error_t& e) {
      if (e.num() != EINTR) throw;
      return;
    }
    for (;;) {
      std::optional<protocol::Message> m;
      try {
        m = dealer_->receive(milliseconds(0));
      } catch (const std::exception& e) {
        spdlog::warn("ignoring a malformed message from the coordinator: {}", e.what());
        continue;
      }
      if (!m) break;
      last_heard_ = Clock::now();
      try {
        handle(*m);
      } catch (const std::exception& e) {
        spdlog::warn("ignoring a bad {} message: {}", m->type, e.what());
      }
    }
    for (auto& [id, job] : jobs_) job->read_available();
  }

  void handle(const protocol::Message& m) {
    if (m.type == msg::kWelcome) {
      heartbeat_ = heartbeat_interval(m);
      liveness_ = static_cast<int>(m.int_field("liveness"));
      for (const auto& id : m.string_array_field("drop")) cancel(id);
      backoff_.reset();
      for (const auto& [id, message] : unacked_) send(message);  // results the coordinator has not acknowledged
    } else if (m.type == msg::kLease) {
      const std::string job_id = m.string_field("job_id"), lease_id = m.string_field("lease_id");
      if (const auto running = jobs_.find(job_id); running != jobs_.end()) {
        // Its earlier lease expired while it ran (a lost connection, a restart past the grace): the run is still
        // this job's, so it goes on under the new lease rather than starting again somewhere.
        spdlog::info("job {} leased again while running: continuing under lease {}", job_id, lease_id);
        running->second->renew_lease(lease_id);
        return;
      }
      if (draining_ || static_cast<int>(jobs_.size()) >= options_.slots) {
        send(protocol::make_message(msg::kHandback, {{"worker_id", worker_id_}, {"job_ids", {job_id}}}));
        return;
      }
      CheckpointOptions checkpoints = options_.checkpoints;
      checkpoints.resume_from = checkpoint_files(m);
      checkpoints.at_end = !checkpoints.dir.empty() && m.body.value("checkpoint_at_end", false) == true;
      spdlog::info("job {} leased", job_id);
      jobs_[job_id] = std::make_unique<JobProcess>(job_id, lease_id, m.object_field("spec"), checkpoints);
      // What to remove once its result is acknowledged: the checkpoints it may continue from, but the final state
      // a search's next rung will continue from.
      std::vector<std::string>& removable = job_checkpoints_[job_id] = checkpoints.resume_from;
      if (checkpoints.at_end) std::erase(removable, runner::checkpoint_path(checkpoints.dir, job_id));
    } else if (m.type == msg::kAck) {
      const std::string outcome = m.string_field("outcome");
      if (outcome == "rejected")
        spdlog::error("job {}: the coordinator rejected its result: {}", m.string_field("job_id"),
                      m.body.value("reason", "no reason given"));
      acknowledged(m.string_field("job_id"), outcome);
    } else if (m.type == msg::kCancel) {
      for (const auto& id : m.string_array_field("job_ids")) cancel(id);
    } else if (m.type == msg::kDrain) {
      g_drain = true;
    } else if (m.type == msg::kError) {
      const std::string text = m.body.value("message", "");
      spdlog::warn("coordinator error: {}", text);
      // The coordinator restarted and does not know this worker: register again, once per heartbeat at most
      // (the heartbeats already on their way get the same answer).
      if (text.rfind(kUnknownWorker, 0) == 0 && Clock::now() - last_ready_ >= heartbeat_) {
        spdlog::info("registering again with {}", options_.endpoint);
        register_jobs();
      }
    } else if (m.type == msg::kHeartbeat) {
      // A growing cluster heartbeats less often (PROTOCOL.md 3.2).
      if (m.body.contains("heartbeat_ms")) heartbeat_ = heartbeat_interval(m);
    } else {
      spdlog::warn("ignoring an unknown message type {}", m.type);
    }
  }

  // A forged or broken interval must not make the worker spin or go silent.
  static milliseconds heartbeat_interval(const protocol::Message& m) {
    const std::int64_t ms = m.int_field("heartbeat_ms");
    if (ms < 10 || ms > 600000)
      throw util::InputError("bad heartbeat_ms", {"message", "/heartbeat_ms", std::to_string(ms), "10 to 600000 ms"});
    return milliseconds(ms);
  }

  // Where a leased job's earlier runs may have left its state: the checkpoint its LEASE names (only a file named
  // like a checkpoint, 32 hex digits and .state, so a forged path cannot make the worker read anything else; it may
  // be another job's of the same run, a search's earlier rung) and this worker's own.
  std::vector<std::string> checkpoint_files(const protocol::Message& lease) const {
    std::vector<std::string> files;
    if (options_.checkpoints.dir.empty()) return files;
    const std::string job_id = lease.string_field("job_id");
    const auto named = lease.body.find("checkpoint");
    if (named != lease.body.end() && named->is_object() && named->contains("path") && (*named)["path"].is_string()) {
      const std::string path = (*named)["path"].get<std::string>();
      if (is_checkpoint_name(std::filesystem::path(path).filename().string())) files.push_back(path);
    }
    const std::string own = runner::checkpoint_path(options_.checkpoints.dir, job_id);
    if (files.empty() || files.front() != own) files.push_back(own);
    return files;
  }

  // The coordinator has the job's RESULT (or FAILED): it may be forgotten, and a finished job's checkpoints too.
  void acknowledged(const std::string& job_id, const std::string& outcome) {
    const auto sent = unacked_.find(job_id);
    const bool finished = sent != unacked_.end() && sent->second.value("type", "") == msg::kResult &&
                          (outcome == "recorded" || outcome == "duplicate");
    // A duplicate: another run of the job was stored first (this worker was cut off past its lease), which stands.
    if (outcome == "duplicate") spdlog::info("job {}: the coordinator already had its result; the first one stands", job_id);
    if (sent != unacked_.end()) unacked_.erase(sent);
    const auto files = job_checkpoints_.find(job_id);
    if (files == job_checkpoints_.end() || jobs_.count(job_id)) return;
    if (finished && !options_.keep_checkpoints)
      for (const auto& path : files->second) {
        std::error_code ignored;
        if (std::filesystem::remove(path, ignored)) spdlog::info("job {}: removed its checkpoint {}", job_id, path);
      }
    job_checkpoints_.erase(files);
  }

  void cancel(const std::string& job_id) {
    const auto it = jobs_.find(job_id);
    if (it == jobs_.end()) return;
    it->second->kill();
    jobs_.erase(it);
    job_checkpoints_.erase(job_id);  // its checkpoint stays: a retried or re-submitted job continues from it
    spdlog::info("job {} cancelled", job_id);
  }

  void reap() {
    for (auto it = jobs_.begin(); it != jobs_.end();) {
      if (!it->second->finished()) {
        ++it;
        continue;
      }
      const nlohmann::json outcome = it->second->outcome();
      const std::string& id = it->first;
      nlohmann::json m;
      if (outcome.contains("result")) {
        m = protocol::make_message(msg::kResult, {{"worker_id", worker_id_}, {"job_id", id},
                                                  {"lease_id", it->second->lease_id()}, {"result", outcome["result"]}});
        if (!it->second->checkpoint().is_null()) m["checkpoint"] = it->second->checkpoint();  // its last state
        spdlog::info("job {} finished", id);
      } else {
        m = protocol::make_message(msg::kFailed, {{"worker_id", worker_id_}, {"job_id", id},
                                                  {"lease_id", it->second->lease_id()},
                                                  {"error_class", outcome["error"]["class"]},
                                                  {"message", outcome["error"]["message"]}});
        spdlog::warn("job {} failed: {}", id, outcome["error"]["message"].get<std::string>());
      }
      unacked_[id] = m;
      send(m);
      it = jobs_.erase(it);
    }
  }

  void send_heartbeat() {
    nlohmann::json jobs = nlohmann::json::array();
    for (const auto& [id, job] : jobs_) {
      nlohmann::json j = job->progress();
      j["job_id"] = id;
      j["lease_id"] = job->lease_id();
      if (!job->checkpoint().is_null()) j["checkpoint"] = job->checkpoint();
      jobs.push_back(j);
    }
    send(protocol::make_message(msg::kHeartbeat, {{"worker_id", worker_id_}, {"jobs", jobs}}));
    last_heartbeat_ = Clock::now();
  }

  int shut_down() {
    std::vector<std::string> ids;
    for (auto& [id, job] : jobs_) {
      job->kill();
      ids.push_back(id);
    }
    jobs_.clear();
    if (!ids.empty()) send(protocol::make_message(msg::kHandback, {{"worker_id", worker_id_}, {"job_ids", ids}}));
    spdlog::info("stopping: handed back {} job(s)", ids.size());
    return say_bye(143);
  }

  int say_bye(int code = 0) {
    send(protocol::make_message(msg::kBye, {{"worker_id", worker_id_}}));
    // Give ZeroMQ a moment to flush the last messages (linger is 0 on the socket).
    dealer_->socket().set(zmq::sockopt::linger, 1000);
    dealer_.reset();
    return code;
  }

  ClientOptions options_;
  std::string worker_id_;
  zmq::context_t context_{1};
  std::unique_ptr<channel::Dealer> dealer_;
  std::map<std::string, std::unique_ptr<JobProcess>> jobs_;
  std::map<std::string, nlohmann::json> unacked_;
  std::map<std::string, std::vector<std::string>> job_checkpoints_;  // the checkpoint files of each leased job
  milliseconds heartbeat_{1000};
  int liveness_ = 5;
  Clock::time_point last_heard_, last_heartbeat_, last_ready_;
  Backoff backoff_;
  bool draining_ = false;
};

}  // namespace

void install_signal_handlers() {
  struct sigaction stop {};
  stop.sa_handler = on_stop;
  sigaction(SIGTERM, &stop, nullptr);
  sigaction(SIGINT, &stop, nullptr);
  struct sigaction drain {};
  drain.sa_handler = on_drain;
  sigaction(SIGUSR1, &drain, nullptr);
  ::signal(SIGPIPE, SIG_IGN);
}

int run_client(const ClientOptions& options) { return Client(options).run(); }

nlohmann::json default_worker_info() {
  char host[256] = {0};
  ::gethostname(host, sizeof host - 1);
  nlohmann::json info = {{"host", host}, {"pid", ::getpid()}};
  for (const char* var : {"SLURM_JOB_ID", "SLURM_ARRAY_JOB_ID", "SLURM_ARRAY_TASK_ID", "SLURMD_NODENAME"})
    if (const char* v = std::getenv(var)) info[var] = v;
  return info;
}

}  // namespace sprout::worker

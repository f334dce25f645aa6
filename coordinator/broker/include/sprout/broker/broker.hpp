#pragma once
// The coordinator's broker: a ROUTER socket in front of the SQLite store, speaking PROTOCOL.md section 3.
// Leases pending jobs to READY workers by sweep priority, renews leases on heartbeats, re-queues expired
// leases, records the first complete result of each job and acknowledges duplicates, answers clients.
// Single-threaded: one poll loop. Each step handles the burst of waiting messages (and the periodic work) in one
// store transaction and sends the replies after it commits: every state change is durable before it is
// acknowledged, at one commit per burst instead of one per store operation.
#include <atomic>
#include <chrono>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>
#include <zmq.hpp>

#include "sprout/channel/channel.hpp"
#include "sprout/store/store.hpp"
#include "sprout/sweep/sweep.hpp"

namespace sprout::broker {

struct BrokerOptions {
  std::string endpoint = "tcp://127.0.0.1:5555";
  int heartbeat_ms = 1000;
  int liveness = 5;
  double lease_s = 30.0;
  int max_attempts = 3;
  bool insecure = false;  // allow a non-loopback bind without CURVE
  std::optional<channel::ServerCurve> curve;  // CURVE with a ZAP handler admitting only the authorised keys
};

// The store row of one job spec (canonical), with its block and label.
store::NewJob to_new_job(const protocol::JobSpec& spec, const std::string& block, const std::string& label);
// The store rows of an expanded sweep.
std::vector<store::NewJob> to_new_jobs(const sweep::Expansion& expansion);

// Per sweep (all, or only `only`): {name, total, pending, running, done, failed, diverged, cancelled}.
nlohmann::json sweeps_status(store::Store& store, const std::string& only = "");

// Wall-clock now as Unix seconds.
double unix_now();

class Broker {
 public:
  // Binds the ROUTER; extends every running lease by one liveness window (restart grace). Throws
  // util::InputError for a non-loopback endpoint without `insecure`.
  Broker(store::Store& store, BrokerOptions options);

  const std::string& endpoint() const { return router_.endpoint(); }
  // Serves until `stop` becomes true.
  void run(const std::atomic<bool>& stop);
  // One poll step of at most `timeout`, then the periodic work when due.
  void step(std::chrono::milliseconds timeout);

 private:
  struct Worker {
    std::string peer;
    int slots = 1;
    std::set<std::string> jobs;
    nlohmann::json info;
    nlohmann::json progress = nlohmann::json::object();  // job id -> last progress
    std::chrono::steady_clock::time_point last_seen;
    bool accepting = true;  // false after HANDBACK or DRAIN until the next READY
  };

  void handle(const channel::Incoming& in);
  void on_ready(const std::string& peer, const protocol::Message& m);
  void on_heartbeat(const std::string& peer, const protocol::Message& m);
  void on_result(const std::string& peer, const protocol::Message& m);
  void on_failed(const std::string& peer, const protocol::Message& m);
  void on_handback(const protocol::Message& m);
  void on_bye(const protocol::Message& m);
  void on_client(const std::string& peer, const protocol::Message& m);
  nlohmann::json status_reply(const protocol::Message& m);
  void periodic();
  void dispatch();
  // Replies wait in the outbox until the step's transaction commits.
  void send(const std::string& peer, nlohmann::json message);
  void flush();
  void forget_job(const std::string& job_id);
  void reply_error(const std::string& peer, const std::string& message, const std::string& job_id = "");
  Worker* worker_of(const protocol::Message& m);

  store::Store& store_;
  BrokerOptions options_;
  zmq::context_t context_{1};
  std::unique_ptr<channel::ZapHandler> zap_;  // before router_: it must serve before the socket accepts anyone
  channel::Router router_;
  std::map<std::string, Worker> workers_;             // by worker_id
  std::map<std::string, std::string> job_owner_;      // job id -> worker_id (leases this process granted)
  std::chrono::steady_clock::time_point last_periodic_;
  std::uint64_t next_lease_ = 0;
  std::int64_t completed_since_start_ = 0;
  std::chrono::steady_clock::time_point started_;
  std::vector<std::pair<std::string, nlohmann::json>> outbox_;  // (peer, message), sent after the commit
  bool dispatch_due_ = true;
  bool urgent_ = false;  // the current batch holds a message other than HEARTBEAT: commit without waiting  // something may let a lease go out: a free slot, a pending job, a new worker
};

}  // namespace sprout::broker

#pragma once
// The coordinator's broker: a ROUTER socket in front of the SQLite store, speaking PROTOCOL.md section 3.
// Leases pending jobs to READY workers by sweep priority, renews leases on heartbeats, re-queues expired
// leases, records the first complete result of each job and acknowledges duplicates, answers clients.
// Single-threaded: one poll loop. Each step handles the burst of waiting messages (and the periodic work) in one
// store transaction and sends the replies after it commits: every state change is durable before it is
// acknowledged, at one commit per burst instead of one per store operation.
// Ownership: a FAILED, HANDBACK, HEARTBEAT or BYE changes something only when it comes from the connection the
// worker registered on (its last READY) and names the worker's current lease; a RESULT is recorded from anyone
// when its spec hashes to its job id (first complete result wins).
#include <atomic>
#include <chrono>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>
#include <zmq.hpp>

#include "sprout/channel/channel.hpp"
#include "sprout/ingest/sweep_store.hpp"
#include "sprout/search/search.hpp"
#include "sprout/status/status.hpp"
#include "sprout/status/status_reader.hpp"
#include "sprout/store/store.hpp"
#include "sprout/sweep/sweep.hpp"

namespace sprout::broker {

struct BrokerOptions {
  std::string endpoint = "tcp://127.0.0.1:5555";
  int heartbeat_ms = 1000;
  // The heartbeat interval grows with the number of workers so that they send at most this many heartbeats a
  // second in all (0: every worker heartbeats at heartbeat_ms). A heartbeat costs the kernel's TCP work both
  // ways whatever the coordinator does with it: ten thousand workers at 1 s would take a third of a core.
  int max_heartbeats_per_s = 1000;
  int liveness = 5;
  double lease_s = 30.0;
  int max_attempts = 3;
  int max_slots = 1024;  // a READY asking for more is rejected: one peer cannot take the whole queue
  // A READY under a new worker id beyond this many registered workers is rejected: a peer sending READYs under
  // made-up ids cannot grow the coordinator's memory without bound.
  std::size_t max_workers = 100000;
  bool insecure = false;  // allow a non-loopback bind without CURVE
  std::optional<channel::ServerCurve> curve;  // CURVE with a ZAP handler admitting only the authorised keys
  std::shared_ptr<status::LiveBoard> board;  // published to about once a second when set (the dashboard)
};

// The heartbeat interval for `workers` registered workers (PROTOCOL.md 3.2): heartbeat_ms, or longer so that they
// send at most max_heartbeats_per_s in all, in steps of 100 ms, up to a third of a lease (every lease still gets
// three renewals).
int heartbeat_ms_for(const BrokerOptions& options, std::size_t workers);

// The longest a worker may take to re-register after a restart (PROTOCOL.md 3.2): its liveness window to notice
// (at the interval of `workers` workers), then its longest reconnect backoff (10 s times a jitter of up to 1.5).
double restart_grace_s(const BrokerOptions& options, std::size_t workers);

// How many warnings about peers' bad messages are logged a second: a peer that sends nothing but bad frames must not
// fill the disk. The rest are counted, and the count is logged once a second.
inline constexpr int kRejectionLogsPerSecond = 10;

class Broker {
 public:
  // Binds the ROUTER; extends every running lease by restart_grace_s (restart grace). Throws
  // util::InputError for a non-loopback endpoint without `insecure`.
  Broker(store::Store& store, BrokerOptions options);

  const std::string& endpoint() const { return router_.endpoint(); }
  // Serves until `stop` becomes true.
  void run(const std::atomic<bool>& stop);
  // One poll step of at most `timeout`, then the periodic work when due.
  void step(std::chrono::milliseconds timeout);

 private:
  struct Worker {
    std::string peer;  // the connection of its last READY: its other messages must come from there
    int slots = 1;
    int heartbeat_ms = 1000;  // the interval it was last told (WELCOME, or a HEARTBEAT reply)
    std::set<std::string> jobs;
    nlohmann::json info;
    nlohmann::json progress = nlohmann::json::object();  // job id -> last progress
    std::chrono::steady_clock::time_point last_seen;
    double last_seen_unix = 0;  // what workers.last_seen gets at the next flush
    bool last_seen_stored = true;
    bool accepting = true;  // false after HANDBACK or DRAIN until the next READY
  };

  // A lease this process granted or kept. Heartbeats renew it here; its expiry is written to the store only by the
  // renewal pass, when the stored one has under half a lease left (and when its worker is lost), so a lease costs
  // a write every half lease or so instead of one per heartbeat.
  struct Held {
    std::string worker_id, lease_id;
    double expiry = 0, stored_expiry = 0;
    std::int64_t checkpoint_episode = -1;  // of the last checkpoint stored for it: a repeated report writes nothing
    // Its job's result came from another (a former holder past its lease): the holder was told to stop (CANCEL),
    // and keeps its slot until its own message (a HEARTBEAT without the job, its RESULT or FAILED) or the lapse.
    bool superseded = false;
    // What its holder's heartbeats said of its progress (bounded: status::LiveCurve), published for the dashboard;
    // copied before a change while the board still shares it. Gone with the lease.
    std::shared_ptr<status::LiveCurve> curve;
  };

  // A SUBMIT in progress: checked, then expanded a chunk at a time on a thread of its own (SweepStream) and stored a
  // chunk per step, between the other messages (heartbeats are answered meanwhile); SUBMITTED goes out once every
  // job is stored.
  struct Submission {
    std::string peer, request_id;
    sweep::SweepFile file;
    std::string text;  // the sweep document, for sweeps.source
    std::unique_ptr<ingest::SweepStream> stream;
    std::size_t stored = 0;
    bool opened = false;
    store::AddSweepReport report;
  };

  void handle(const channel::Incoming& in);
  void start_submission(const std::string& peer, const protocol::Message& m);
  void advance_submission();
  void on_ready(const std::string& peer, const protocol::Message& m);
  void on_heartbeat(const std::string& peer, const protocol::Message& m);
  void after_search_result(const protocol::Message& m, const std::string& job_id);
  void advance_searches();
  void on_result(const std::string& peer, const protocol::Message& m);
  void on_failed(const std::string& peer, const protocol::Message& m);
  void on_handback(const std::string& peer, const protocol::Message& m);
  void on_bye(const std::string& peer, const protocol::Message& m);
  void on_client(const std::string& peer, const protocol::Message& m);
  nlohmann::json status_reply(const protocol::Message& m);  // computed here (a :memory: store: no reader)
  // STATUS waits for a count of the StatusReader made after it arrived; one per client at a time.
  void queue_status(const std::string& peer, const protocol::Message& m);
  void answer_status();
  // The workers and throughput; with `curves`, every leased job's live curve too (the board's, not STATUS's).
  status::LiveSnapshot live_snapshot(bool curves = false) const;
  void periodic();
  void dispatch();
  // Replies wait in the outbox until the step's transaction commits.
  void send(const std::string& peer, nlohmann::json message);
  void flush();
  void forget_job(const std::string& job_id);
  // Whether `m` comes from the current holder of the job's lease, under that lease id.
  bool holder_sent(const std::string& peer, const protocol::Message& m, const std::string& job_id);
  // Another's RESULT was stored for a leased job: its holder is told to stop, its slot stays its own (Held).
  void supersede(const std::string& job_id);
  // ERROR with the job id and request id of the message it answers (`about`), when it has them.
  void reply_error(const std::string& peer, const std::string& message, const nlohmann::json& about = {});
  void ack(const std::string& peer, const std::string& job_id, const char* outcome, const std::string& reason = "");
  // Any frame from a registered worker's connection is a sign of life, even one that is then rejected.
  void touch(const std::string& peer);
  // The worker the message names, when it comes from that worker's connection; nullptr otherwise.
  Worker* sender(const std::string& peer, const protocol::Message& m);
  Worker& register_worker(const std::string& peer, const std::string& worker_id, int slots, nlohmann::json info);
  void unregister(std::map<std::string, Worker>::iterator it);
  void hand_back_unclaimed(const std::string& worker_id, const std::set<std::string>& kept,
                           const std::set<std::string>& unacked);
  void store_last_seen();
  void store_renewals(double before);
  bool store_renewal(const std::string& job_id, Held& held);  // false: the store no longer has that lease
  // The interval for the current number of workers, when `w` should be told it: it differs by more than a fifth
  // (or is back at the base), so a growing cluster re-tells each worker a few times, not at every arrival.
  std::optional<int> new_heartbeat_ms(const Worker& w) const;
  void hold(const std::string& job_id, const std::string& worker_id, const std::string& lease_id, double expiry);
  std::string new_lease_id();
  // Whether a warning about a rejected message may be logged now (kRejectionLogsPerSecond); counts it when not.
  bool log_rejection();
  void log_suppressed();

  store::Store& store_;
  BrokerOptions options_;
  zmq::context_t context_{1};
  std::unique_ptr<channel::ZapHandler> zap_;  // before router_: it must serve before the socket accepts anyone
  channel::Router router_;
  std::map<std::string, Worker> workers_;                       // by worker_id
  std::unordered_map<std::string, std::string> worker_at_peer_;  // connection -> worker_id
  // The leases this process granted or kept, by job id (Held, above).
  std::map<std::string, Held> leases_;
  std::chrono::steady_clock::time_point last_periodic_, last_seen_stored_, last_renewals_, last_search_, last_publish_;
  std::set<std::string> searches_due_;  // sweeps with a search whose results changed since its last decisions
  std::chrono::steady_clock::duration search_interval_ = std::chrono::seconds(1);  // between decisions
  search::SearchCache search_cache_;    // what the searches' decisions read so far: each reads only new results
  std::string lease_prefix_;  // random per process: lease ids never repeat across restarts
  std::uint64_t next_lease_ = 0;
  std::int64_t completed_since_start_ = 0;
  std::chrono::steady_clock::time_point started_;
  double started_unix_ = 0;
  std::deque<Submission> submissions_;  // in arrival order; the first one advances
  struct PendingStatus {
    std::string peer, request_id, sweep;
    std::uint64_t generation = 0;  // the StatusReader count that answers it
  };
  static constexpr std::size_t kMaxPendingStatus = 10000;
  std::deque<PendingStatus> pending_status_;
  std::unique_ptr<status::StatusReader> status_reader_;
  std::vector<std::pair<std::string, nlohmann::json>> outbox_;  // (peer, message), sent after the commit
  bool dispatch_due_ = true;  // something may let a lease go out: a free slot, a pending job, a new worker
  bool urgent_ = false;  // the current batch holds a message other than HEARTBEAT: commit without waiting
  std::chrono::steady_clock::time_point rejection_second_;
  int rejections_logged_ = 0;
  std::int64_t rejections_suppressed_ = 0;
};

}  // namespace sprout::broker

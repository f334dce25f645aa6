#pragma once
// The broker in-process against misbehaving peers: a real Broker over a real SQLite file in a temp dir, bound on
// loopback TCP, stepped by the test's own thread while raw ZeroMQ DEALERs send it what a worker, a stale worker
// or a forger would. No thread and no child process: everything ends with the test.
#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <zmq.hpp>

#include "sprout/broker/broker.hpp"
#include "sprout/channel/channel.hpp"
#include "sprout/ingest/sweep_store.hpp"
#include "sprout/protocol/job_json.hpp"
#include "sprout/protocol/messages.hpp"
#include "sprout/protocol/result_json.hpp"
#include "sprout/runner/runner.hpp"
#include "sprout/sweep/sweep.hpp"
#include "sprout/util/clock.hpp"
#include "fixtures/store_fixture.hpp"

namespace sprout::broker_test {

using namespace std::chrono_literals;
namespace msg = protocol::msg;

// A sweep of `jobs` dummy jobs (seeds 0..jobs-1) of `episodes` learning episodes.
inline sweep::Expansion dummy_jobs(int jobs, int episodes = 1) {
  const nlohmann::json doc = {{"name", "b"},
                              {"base", {{"env", {{"name", "dummy"}}},
                                        {"algorithm", {{"name", "dummy"}}},
                                        {"budget", {{"learning_episodes", episodes}, {"test_episodes", 1}}}}},
                              {"seeds", jobs},
                              {"grid", nlohmann::json::array({{{"name", "all"}}})}};
  return sweep::expand(sweep::parse_sweep(doc, "broker_test"));
}

// A complete result of the job `spec`, carrying that spec: the real run's (the dummy jobs take microseconds), so
// that it passes the coordinator's checks against the spec (PROTOCOL.md 2.1).
inline protocol::JobResult run_result(const protocol::JobSpec& spec) {
  protocol::JobResult r = runner::run_job(spec);
  r.spec = spec;
  return r;
}
inline nlohmann::json result_of(const protocol::JobSpec& spec) { return protocol::to_json(run_result(spec)); }

class Rig;

// One DEALER connection, as a worker or a forger.
class Peer {
 public:
  Peer(zmq::context_t& context, const std::string& endpoint) : dealer_(context, endpoint) {}
  void send(const nlohmann::json& message) { dealer_.send(message); }
  void send_raw(const std::string& frame) { (void)dealer_.socket().send(zmq::buffer(frame), zmq::send_flags::none); }
  std::optional<protocol::Message> receive() { return dealer_.receive(0ms); }
  zmq::socket_t& socket() { return dealer_.socket(); }

 private:
  channel::Dealer dealer_;
};

class Rig {
 public:
  explicit Rig(int jobs, broker::BrokerOptions options = {}, int episodes = 1)
      : store_(store::Store::open(dir_.file("rig.db"))) {
    const auto expansion = dummy_jobs(jobs, episodes);
    for (const auto& j : expansion.jobs) specs_.push_back(j.spec);
    (void)store_.add_sweep("b", "", 0, "{}", ingest::to_new_jobs(expansion), util::unix_now());
    options.endpoint = "tcp://127.0.0.1:*";
    broker_ = std::make_unique<broker::Broker>(store_, options);
  }

  store::Store& store() { return store_; }
  std::string path() const { return dir_.file("rig.db"); }
  broker::Broker& broker() { return *broker_; }
  const protocol::JobSpec& spec(std::size_t i) const { return specs_.at(i); }
  std::string job(std::size_t i) const { return protocol::job_id(specs_.at(i)); }
  std::unique_ptr<Peer> peer() { return std::make_unique<Peer>(context_, broker_->endpoint()); }
  // Replaces the broker by a new one on the same file (a coordinator restart).
  void restart(broker::BrokerOptions options = {}) {
    broker_.reset();
    options.endpoint = "tcp://127.0.0.1:*";
    broker_ = std::make_unique<broker::Broker>(store_, options);
  }

  // Steps the broker until `peer` receives a message of `type` (skipping others), or `timeout`.
  std::optional<protocol::Message> await(Peer& peer, std::string_view type, std::chrono::milliseconds timeout = 3s) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      broker_->step(5ms);
      while (auto m = peer.receive())
        if (m->type == type) return m;
    }
    return std::nullopt;
  }
  // Steps the broker for `duration` and returns everything `peer` received.
  std::vector<protocol::Message> pump(Peer& peer, std::chrono::milliseconds duration = 300ms) {
    std::vector<protocol::Message> out;
    const auto deadline = std::chrono::steady_clock::now() + duration;
    while (std::chrono::steady_clock::now() < deadline) {
      broker_->step(5ms);
      while (auto m = peer.receive()) out.push_back(*m);
    }
    return out;
  }

  store::JobRow row(std::size_t i) const { return *store_.job(job(i)); }
  std::int64_t count(const std::string& sql) { return testing::count(store_, sql); }

 private:
  testing::TempDir dir_;
  store::Store store_;
  std::vector<protocol::JobSpec> specs_;
  zmq::context_t context_{1};
  std::unique_ptr<broker::Broker> broker_;
};

inline nlohmann::json ready(const std::string& worker_id, int slots = 1,
                            nlohmann::json held = nlohmann::json::array()) {
  return protocol::make_message(msg::kReady, {{"worker_id", worker_id}, {"build_id", "test"}, {"slots", slots},
                                              {"held", std::move(held)}, {"unacked", nlohmann::json::array()},
                                              {"info", {{"host", "test"}}}});
}
inline nlohmann::json failed(const std::string& worker_id, const std::string& job_id, const std::string& lease_id,
                             const std::string& error_class = "runtime") {
  return protocol::make_message(msg::kFailed, {{"worker_id", worker_id}, {"job_id", job_id}, {"lease_id", lease_id},
                                               {"error_class", error_class}, {"message", "boom"}});
}
inline nlohmann::json heartbeat(const std::string& worker_id, const std::string& job_id, const std::string& lease_id) {
  return protocol::make_message(msg::kHeartbeat,
                                {{"worker_id", worker_id},
                                 {"jobs", nlohmann::json::array({{{"job_id", job_id}, {"lease_id", lease_id}}})}});
}
inline nlohmann::json handback(const std::string& worker_id, const std::string& job_id) {
  return protocol::make_message(msg::kHandback, {{"worker_id", worker_id}, {"job_ids", {job_id}}});
}
inline nlohmann::json result(const std::string& worker_id, const std::string& job_id, nlohmann::json body,
                             const std::string& lease_id = "any") {
  return protocol::make_message(msg::kResult, {{"worker_id", worker_id}, {"job_id", job_id}, {"lease_id", lease_id},
                                               {"result", std::move(body)}});
}

}  // namespace sprout::broker_test

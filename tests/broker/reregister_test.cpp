// A worker against a coordinator that comes and goes, and against hostile peers: real `sprout serve` processes
// killed with SIGKILL and restarted on the same port and database, a real `sprout-worker connect`, and raw DEALER
// sockets on the loopback.
#include <catch2/catch.hpp>

#include <functional>

#include <zmq.hpp>

#include "fixtures/cli_fixture.hpp"
#include "sprout/protocol/job_json.hpp"
#include "sprout/protocol/messages.hpp"
#include "sprout/sweep/sweep.hpp"

using namespace sprout::cluster_test;

namespace {
const char* kResults = "SELECT COUNT(*) FROM results";
const char* kDistinctResults = "SELECT COUNT(DISTINCT job) FROM results";

std::string port_of(const std::string& endpoint) { return endpoint.substr(endpoint.rfind(':') + 1); }

// The one reply to `frame` from the coordinator at `endpoint`, or "" after 5 s.
std::string ask_raw(const std::string& endpoint, const std::string& frame) {
  zmq::context_t context(1);
  zmq::socket_t peer(context, zmq::socket_type::dealer);
  peer.set(zmq::sockopt::linger, 0);
  peer.set(zmq::sockopt::rcvtimeo, 5000);
  peer.connect(endpoint);
  peer.send(zmq::buffer(frame), zmq::send_flags::none);
  zmq::message_t reply;
  return peer.recv(reply, zmq::recv_flags::none) ? reply.to_string() : "";
}
}  // namespace

TEST_CASE("a crash loop: the coordinator killed 7 times, down 0.1 s to 10 s: the workers register again and the "
          "sweep completes, every job stored once",
          "[cluster][restart]") {
  Cluster c;
  c.submit(dummy_sweep("outages", 48, 100));  // 48 jobs of 0.5 s on 3 slots: about 8 s of work
  c.start_coordinator({}, "*", 30);           // leases outlive every outage
  REQUIRE_FALSE(c.endpoint().empty());
  const std::string port = port_of(c.endpoint());
  c.start_worker("steady", 2);
  c.start_worker("single", 1);
  std::int64_t stored = 0;
  for (const auto downtime : {100ms, 300ms, 1000ms, 2000ms, 4000ms, 6000ms, 10000ms}) {
    stored += 3;
    REQUIRE(eventually([&] { return c.count(kResults) >= stored; }, 60s));  // work goes on after each restart
    c.stop_coordinator_hard();
    std::this_thread::sleep_for(downtime);
    c.start_coordinator({}, port, 30);
    REQUIRE(c.endpoint() == "tcp://127.0.0.1:" + port);
  }
  REQUIRE(eventually([&] { return c.finished("outages"); }, 90s));
  CHECK(c.count(kResults) == 48);
  CHECK(c.count(kDistinctResults) == 48);
  CHECK(c.count("SELECT COUNT(*) FROM jobs WHERE state = 'done'") == 48);
  CHECK(c.count("SELECT COUNT(*) FROM jobs WHERE state = 'failed'") == 0);
  CHECK(c.count("SELECT COUNT(*) FROM jobs WHERE attempts > 0") == 0);  // no outage was charged to a job
  CHECK(slurp(c.file("worker-steady.log")).find("lost the connection") != std::string::npos);
}

namespace {
namespace protocol = sprout::protocol;

// A hand-written coordinator for one real `sprout-worker connect`: a ROUTER on the loopback that answers each
// message with what `answer` returns (null: nothing), until `done` or 20 s.
class FakeCoordinator {
 public:
  FakeCoordinator() : router_(context_, zmq::socket_type::router) {
    router_.set(zmq::sockopt::linger, 0);
    router_.bind("tcp://127.0.0.1:*");
  }
  std::string endpoint() { return router_.get(zmq::sockopt::last_endpoint); }
  void serve(const std::function<nlohmann::json(const protocol::Message&)>& answer, const std::function<bool()>& done) {
    const auto deadline = std::chrono::steady_clock::now() + 20s;
    while (!done() && std::chrono::steady_clock::now() < deadline) {
      zmq::pollitem_t item{router_.handle(), 0, ZMQ_POLLIN, 0};
      if (zmq::poll(&item, 1, 100ms) == 0) continue;
      zmq::message_t peer, frame;
      (void)router_.recv(peer, zmq::recv_flags::none);
      (void)router_.recv(frame, zmq::recv_flags::none);
      const nlohmann::json reply = answer(protocol::decode(frame.to_string_view()));
      if (reply.is_null()) continue;
      router_.send(peer, zmq::send_flags::sndmore);
      router_.send(zmq::buffer(protocol::encode(reply)), zmq::send_flags::none);
    }
  }

 private:
  zmq::context_t context_{1};
  zmq::socket_t router_;
};

// A real `sprout-worker connect` to `fake`, logging to the cluster folder's worker-ID.log.
Process connect_worker(Cluster& c, FakeCoordinator& fake, const std::string& id) {
  return Process({SPROUT_WORKER_EXE, "--log-level", "info", "connect", fake.endpoint(), "--id", id},
                 c.file("worker-" + id + ".log"));
}

nlohmann::json welcome(int heartbeat_ms, int liveness) {
  return protocol::make_message(protocol::msg::kWelcome, {{"heartbeat_ms", heartbeat_ms}, {"liveness", liveness},
                                                          {"lease_s", 30}, {"keep", nlohmann::json::array()},
                                                          {"drop", nlohmann::json::array()}});
}
}  // namespace

TEST_CASE("a worker answered ERROR unknown worker sends READY again on the same connection", "[cluster][restart]") {
  Cluster c;
  // A coordinator that forgot the worker right after welcoming it: every heartbeat gets the restart's answer.
  FakeCoordinator fake;
  Process worker = connect_worker(c, fake, "forgotten");
  int readies = 0;
  fake.serve(
      [&](const protocol::Message& m) -> nlohmann::json {
        if (m.type == protocol::msg::kReady && ++readies == 1) return welcome(200, 5);
        if (m.type == protocol::msg::kHeartbeat)
          return protocol::make_message(protocol::msg::kError, {{"message", "unknown worker: send READY first"}});
        return nullptr;
      },
      [&] { return readies >= 2; });
  CHECK(readies == 2);
  CHECK_THAT(worker.log(), Catch::Contains("registering again"));
}

TEST_CASE("a worker heartbeats at the interval a HEARTBEAT answer gives, and ignores a forged one",
          "[cluster][heartbeat]") {
  Cluster c;
  FakeCoordinator fake;
  Process worker = connect_worker(c, fake, "told");
  // WELCOME at 100 ms; the third heartbeat's answer says 700 ms, every later answer forges 0 ms.
  std::vector<std::chrono::steady_clock::time_point> beats;
  fake.serve(
      [&](const protocol::Message& m) -> nlohmann::json {
        if (m.type == protocol::msg::kReady) return welcome(100, 50);
        if (m.type != protocol::msg::kHeartbeat) return nullptr;
        beats.push_back(std::chrono::steady_clock::now());
        if (beats.size() == 3) return protocol::make_message(protocol::msg::kHeartbeat, {{"heartbeat_ms", 700}});
        if (beats.size() > 3) return protocol::make_message(protocol::msg::kHeartbeat, {{"heartbeat_ms", 0}});
        return protocol::make_message(protocol::msg::kHeartbeat);
      },
      [&] { return beats.size() >= 7; });
  REQUIRE(beats.size() == 7);
  CHECK(beats[2] - beats[1] < 400ms);  // told 100 ms
  for (std::size_t i = 4; i < beats.size(); ++i) CHECK(beats[i] - beats[i - 1] > 500ms);  // told 700 ms, then 0 ignored
  CHECK_THAT(worker.log(), Catch::Contains("heartbeat_ms"));
}

TEST_CASE("a worker leased a job it is already running goes on under the new lease, without a HANDBACK",
          "[cluster][lease]") {
  Cluster c;
  FakeCoordinator fake;
  Process worker = connect_worker(c, fake, "again");
  const auto expansion = sprout::sweep::expand(sprout::sweep::parse_sweep(dummy_sweep("again", 1, 150, 8), "again"));
  const auto& job = expansion.jobs.at(0);
  const auto lease = [&](const std::string& lease_id) {
    return protocol::make_message(protocol::msg::kLease, {{"job_id", job.id}, {"lease_id", lease_id}, {"expires_in_s", 30},
                                                          {"spec", protocol::to_json(job.spec)}});
  };
  bool leased_again = false, handed_back = false, heartbeat_under_new = false;
  std::string result_lease;
  fake.serve(
      [&](const protocol::Message& m) -> nlohmann::json {
        if (m.type == protocol::msg::kReady) return welcome(100, 50);
        if (m.type == protocol::msg::kHandback) handed_back = true;
        if (m.type == protocol::msg::kResult) result_lease = m.string_field("lease_id");
        if (m.type != protocol::msg::kHeartbeat) return nullptr;
        const auto& jobs = m.array_field("jobs");
        if (jobs.empty() && !leased_again) return lease("first");
        if (!jobs.empty() && jobs[0].value("lease_id", "") == "first" && !leased_again) {
          leased_again = true;
          return lease("second");
        }
        if (!jobs.empty() && jobs[0].value("lease_id", "") == "second") heartbeat_under_new = true;
        return protocol::make_message(protocol::msg::kHeartbeat);
      },
      [&] { return !result_lease.empty(); });
  CHECK(leased_again);
  CHECK(heartbeat_under_new);
  CHECK_FALSE(handed_back);
  CHECK(result_lease == "second");
  CHECK_THAT(worker.log(), Catch::Contains("leased again while running"));
}

TEST_CASE("a READY nested 100000 levels deep gets an ERROR naming the limit and the coordinator stays up",
          "[cluster][input]") {
  Cluster c;
  c.submit(dummy_sweep("deep", 4, 0));
  c.start_coordinator();
  REQUIRE_FALSE(c.endpoint().empty());
  const std::string deep = std::string(100000, '[') + std::string(100000, ']');
  const std::string ready = R"({"v":1,"type":"READY","worker_id":"deep","build_id":"b","slots":1,"held":[],)"
                            R"("unacked":[],"info":{"x":)" + deep + "}}";
  const std::string reply = ask_raw(c.endpoint(), ready);
  CHECK_THAT(reply, Catch::Contains("ERROR") && Catch::Contains("nested deeper than 100 levels"));
  CHECK(reply.size() < 1000);
  const std::string twice = R"({"v":1,"type":"STATUS","request_id":"a","request_id":"b"})";
  CHECK_THAT(ask_raw(c.endpoint(), twice), Catch::Contains("duplicate key \\\"request_id\\\""));
  c.start_worker("w");
  REQUIRE(eventually([&] { return c.finished("deep"); }, 30s));
  CHECK(c.count(kResults) == 4);
  CHECK(c.coordinator().wait_exit(0ms) == -1);  // still running
}

TEST_CASE("tcp://localhost:PORT works for serve, workers and clients", "[cluster]") {
  Cluster c;
  c.submit(dummy_sweep("local", 3, 0));
  // A port the OS picks, then the same one by name.
  c.start_coordinator();
  const std::string port = port_of(c.endpoint());
  c.stop_coordinator_hard();
  Process serve({SPROUT_CLI_EXE, "serve", "--db", c.db(), "--bind", "tcp://localhost:" + port, "--heartbeat-ms", "200"},
                c.file("serve-localhost.log"));
  REQUIRE(eventually([&] { return serve.log().find("serving") != std::string::npos; }, 10s));
  INFO(serve.log());
  const std::string endpoint = "tcp://localhost:" + port;
  Process worker({SPROUT_WORKER_EXE, "connect", endpoint, "--id", "local"}, c.file("worker-local.log"));
  REQUIRE(eventually([&] { return c.finished("local"); }, 30s));
  CHECK(c.count(kResults) == 3);
  const Output status = cli(c, {"status", "-c", endpoint});
  CHECK(status.code == 0);
  CHECK_THAT(status.out, Catch::Contains("local"));
}

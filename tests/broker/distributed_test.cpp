// The sweep system with real processes: `sprout serve`, `sprout-worker connect` over TCP on loopback, a real
// SQLite file. Dummy env and agent keep the jobs fast; failures are injected with real signals.
#include <catch2/catch.hpp>

#include <zmq.hpp>

#include "fixtures/cluster_fixture.hpp"
#include "sprout/protocol/messages.hpp"

using namespace sprout::cluster_test;

namespace {
const char* kResults = "SELECT COUNT(*) FROM results";
const char* kDistinctResults = "SELECT COUNT(DISTINCT job) FROM results";
// Curve rows beyond one per (job, episode, test): a duplicate would show here.
const char* kCurveRows = "SELECT COUNT(*) FROM curves";
}  // namespace

TEST_CASE("a sweep of 60 jobs over a coordinator and 3 workers completes, each result stored once", "[cluster]") {
  Cluster c;
  c.submit(dummy_sweep("sixty", 60, 0));
  c.start_coordinator();
  REQUIRE_FALSE(c.endpoint().empty());
  for (const char* id : {"w1", "w2", "w3"}) c.start_worker(id);
  REQUIRE(eventually([&] { return c.finished("sixty"); }, 60s));
  CHECK(c.count(kResults) == 60);
  CHECK(c.count(kDistinctResults) == 60);
  CHECK(c.count(kCurveRows) == 60 * 5);
  CHECK(c.count("SELECT COUNT(*) FROM jobs WHERE state = 'done'") == 60);
  // Every worker took part.
  CHECK(c.count("SELECT COUNT(*) FROM workers") == 3);
}

TEST_CASE("kill -9 of a worker mid-job: the job is re-leased after its lease expires and completes once", "[cluster]") {
  Cluster c;
  c.submit(dummy_sweep("killed", 1, 400));  // one job of about 2 s
  c.start_coordinator();
  Process& doomed = c.start_worker("doomed");
  REQUIRE(eventually([&] { return c.count("SELECT COUNT(*) FROM jobs WHERE state = 'leased'") == 1; }, 10s));
  doomed.kill(SIGKILL);
  c.start_worker("rescuer");
  REQUIRE(eventually([&] { return c.finished("killed"); }, 30s));
  CHECK(c.count(kResults) == 1);
  CHECK(c.count("SELECT attempts FROM jobs") == 1);  // the expiry is charged
  CHECK(c.count("SELECT COUNT(*) FROM jobs WHERE state = 'done'") == 1);
}

TEST_CASE("SIGTERM of a worker hands its job back at once, with no attempt charged", "[cluster]") {
  Cluster c;
  c.submit(dummy_sweep("termed", 1, 400));
  c.start_coordinator();
  Process& leaving = c.start_worker("leaving");
  REQUIRE(eventually([&] { return c.count("SELECT COUNT(*) FROM jobs WHERE state = 'leased'") == 1; }, 10s));
  const auto t0 = std::chrono::steady_clock::now();
  leaving.kill(SIGTERM);
  CHECK(leaving.wait_exit(5s) >= 0);  // exits within 5 s
  CHECK(std::chrono::steady_clock::now() - t0 < 5s);
  // Back in the queue long before its 3 s lease could expire.
  CHECK(eventually([&] { return c.count("SELECT COUNT(*) FROM jobs WHERE state = 'pending'") == 1; }, 2s));
  c.start_worker("other");
  REQUIRE(eventually([&] { return c.finished("termed"); }, 30s));
  CHECK(c.count(kResults) == 1);
  CHECK(c.count("SELECT attempts FROM jobs") == 0);
}

// The children of a process (Linux /proc).
std::vector<pid_t> children_of(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/task/" + std::to_string(pid) + "/children");
  std::vector<pid_t> out;
  for (pid_t child; in >> child;) out.push_back(child);
  return out;
}

TEST_CASE("SIGTERM to the runner before its worker (scancel signals the whole job) still hands the job back",
          "[cluster]") {
  Cluster c;
  c.submit(dummy_sweep("scancelled", 1, 400));
  c.start_coordinator();
  Process& leaving = c.start_worker("leaving");
  REQUIRE(eventually([&] { return c.count("SELECT COUNT(*) FROM jobs WHERE state = 'leased'") == 1; }, 10s));
  std::vector<pid_t> runners;
  REQUIRE(eventually([&] { return !(runners = children_of(leaving.pid())).empty(); }, 5s));
  for (pid_t r : runners) ::kill(r, SIGTERM);  // the order that used to charge an attempt
  std::this_thread::sleep_for(200ms);
  leaving.kill(SIGTERM);
  CHECK(leaving.wait_exit(5s) >= 0);
  c.start_worker("other");
  REQUIRE(eventually([&] { return c.finished("scancelled"); }, 30s));
  CHECK(c.count(kResults) == 1);
  CHECK(c.count("SELECT attempts FROM jobs") == 0);
  CHECK(c.count("SELECT COUNT(*) FROM jobs WHERE state = 'done'") == 1);
}

TEST_CASE("kill -9 of the coordinator and a restart 10 s later: workers keep their jobs, nothing lost or doubled", "[cluster]") {
  Cluster c;
  c.submit(dummy_sweep("restart", 4, 2500));  // 4 jobs of 12.5 s on 2 workers: the first two outlive the outage
  c.start_coordinator({}, "*", 30);
  const std::string port = c.endpoint().substr(c.endpoint().rfind(':') + 1);
  c.start_worker("a");
  c.start_worker("b");
  REQUIRE(eventually([&] { return c.count("SELECT COUNT(*) FROM jobs WHERE state = 'leased'") == 2; }, 10s));
  c.stop_coordinator_hard();
  std::this_thread::sleep_for(10s);
  c.start_coordinator({}, port, 30);
  REQUIRE(eventually([&] { return c.finished("restart"); }, 90s));
  CHECK(c.count(kResults) == 4);
  CHECK(c.count(kCurveRows) == 4 * 5);
  CHECK(c.count("SELECT SUM(attempts) FROM jobs") == 0);
  // No job ran twice: the workers kept theirs through the outage (4 leases in all across both workers).
  std::size_t leases = 0;
  for (const char* id : {"a", "b"}) {
    const std::string log = slurp(c.file(std::string("worker-") + id + ".log"));
    for (std::size_t at = log.find(" leased"); at != std::string::npos; at = log.find(" leased", at + 1)) ++leases;
  }
  CHECK(leases == 4);
}

TEST_CASE("malformed messages leave the coordinator up and the sweep completes", "[cluster]") {
  Cluster c;
  c.submit(dummy_sweep("robust", 10, 0));
  c.start_coordinator();
  {
    zmq::context_t context(1);
    zmq::socket_t bad(context, zmq::socket_type::dealer);
    bad.set(zmq::sockopt::linger, 0);
    bad.connect(c.endpoint());
    const std::vector<std::string> garbage = {
        std::string("\x00\xff\x13garbage", 10),
        "[1,2,3]",
        R"({"v":99,"type":"READY"})",
        R"({"v":1,"type":"READY"})",                                   // missing fields
        R"({"v":1,"type":"READY","worker_id":"x","build_id":"b","slots":1,"held":[7],"unacked":[],"info":{}})",
        R"({"v":1,"type":"READY","worker_id":"x","build_id":"b","slots":1,"held":[{"job_id":3}],"unacked":[],"info":{}})",
        R"({"v":1,"type":"RESULT","worker_id":"x","job_id":5,"lease_id":"1","result":{}})",
        R"({"v":1,"type":"RESULT","worker_id":"x","job_id":"nope","lease_id":"1","result":{}})",
        R"({"v":1,"type":"RESULT","worker_id":"x","job_id":"nope"})",
        R"({"v":1,"type":"NO_SUCH_TYPE","request_id":"r"})",
        R"({"v":1,"type":"HEARTBEAT","worker_id":"ghost","jobs":[]})",
    };
    for (const auto& g : garbage) bad.send(zmq::buffer(g), zmq::send_flags::none);
    bad.send(zmq::buffer(std::string("two")), zmq::send_flags::sndmore);  // multipart
    bad.send(zmq::buffer(std::string("frames")), zmq::send_flags::none);
    bad.send(zmq::buffer(std::string(65u << 20, 'x')), zmq::send_flags::none);  // over the 64 MiB limit
    std::this_thread::sleep_for(500ms);
  }
  c.start_worker("w");
  REQUIRE(eventually([&] { return c.finished("robust"); }, 30s));
  CHECK(c.count(kResults) == 10);
  CHECK(c.coordinator().wait_exit(0ms) == -1);  // still running
}

TEST_CASE("a job that throws or diverges is recorded with its reason and the sweep carries on", "[cluster]") {
  Cluster c;
  nlohmann::json sweep = dummy_sweep("mixed", 2, 0);
  sweep["grid"] = nlohmann::json::array({{{"name", "ok"}},
                                         {{"name", "throws"}, {"set", {{"algorithm.params.fail_at", 1}}}},
                                         {{"name", "diverges"}, {"set", {{"algorithm.params.diverge_at", 2}}}}});
  c.submit(sweep);
  c.start_coordinator({"--max-attempts", "2"});
  c.start_worker("w", 2);
  REQUIRE(eventually([&] { return c.finished("mixed"); }, 60s));
  CHECK(c.count("SELECT COUNT(*) FROM jobs WHERE state = 'done'") == 2);
  CHECK(c.count("SELECT COUNT(*) FROM jobs WHERE state = 'failed' AND last_error LIKE '%fail_at%'") == 2);
  CHECK(c.count("SELECT COUNT(*) FROM jobs WHERE state = 'diverged'") == 2);
  CHECK(c.count("SELECT COUNT(*) FROM results WHERE diverged_reason LIKE '%diverge_at%'") == 2);
}

TEST_CASE("a bad sweep file is rejected with its path and nothing is queued", "[cluster]") {
  Cluster c;
  nlohmann::json sweep = dummy_sweep("bad", 3, 0);
  sweep["base"]["algorithm"]["params"]["sleep_ms"] = -5;
  c.submit(sweep);
  Process probe({SPROUT_CLI_EXE, "submit", c.file("bad.json"), "--db", c.db()}, c.file("probe.log"));
  CHECK(probe.wait_exit(30s) == 2);
  CHECK(probe.log().find("bad.json") != std::string::npos);
  CHECK(probe.log().find("sleep_ms") != std::string::npos);
  CHECK((!fs::exists(c.db()) || c.count("SELECT COUNT(*) FROM jobs") == 0));
}

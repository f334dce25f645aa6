// The user's commands through a running coordinator: status, submit, cancel, drain.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <catch2/catch.hpp>

#include "fixtures/cluster_fixture.hpp"
#include "sprout/channel/channel.hpp"
#include "sprout/protocol/messages.hpp"

using namespace sprout::cluster_test;

namespace {
// Runs `sprout ARGS...` to completion; returns its exit code, output in *out.
int sprout_cli(Cluster& c, const std::vector<std::string>& args, std::string* out) {
  std::vector<std::string> all = {SPROUT_CLI_EXE};
  all.insert(all.end(), args.begin(), args.end());
  const std::string log = c.file("cli-" + std::to_string(std::rand()) + ".log");
  Process p(all, log);
  const int code = p.wait_exit(30s);
  *out = p.log();
  return code;
}

// A loopback port nothing listens on (bound to 0, then closed).
int free_tcp_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  REQUIRE(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0);
  socklen_t len = sizeof a;
  REQUIRE(::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) == 0);
  ::close(fd);
  return ntohs(a.sin_port);
}
}  // namespace

TEST_CASE("status, submit and cancel through the coordinator, and drain stops a worker after its job", "[cluster]") {
  Cluster c;
  c.submit(dummy_sweep("first", 1, 0));  // creates the database
  c.start_coordinator();
  std::string out;
  // Submit a second sweep through the coordinator: one slow job.
  const std::string slow = c.file("slow.json");
  std::ofstream(slow) << "// the file's text, comments included, is kept\n" << dummy_sweep("slow", 3, 300).dump();
  REQUIRE(sprout_cli(c, {"submit", slow, "-c", c.endpoint()}, &out) == 0);
  CHECK(out.find("3 new") != std::string::npos);
  CHECK(c.count("SELECT COUNT(*) FROM sweeps WHERE name = 'slow' AND source LIKE '// the file''s text, comments%'") == 1);
  Process& worker = c.start_worker("drained");
  REQUIRE(eventually([&] { return c.count("SELECT COUNT(*) FROM jobs WHERE state = 'leased'") == 1; }, 10s));
  REQUIRE(sprout_cli(c, {"status", "-c", c.endpoint(), "--json"}, &out) == 0);
  const auto status = nlohmann::json::parse(out.substr(out.find('{')));
  REQUIRE(status["workers"].size() == 1);
  CHECK(status["workers"][0]["worker_id"] == "drained");
  CHECK(status["workers"][0]["info"].contains("host"));
  int total = 0;
  for (const auto& s : status["sweeps"]) total += s["total"].get<int>();
  CHECK(total == 4);
  // Drain: the worker finishes the job it has, takes no new one, and exits.
  REQUIRE(sprout_cli(c, {"drain", "drained", "-c", c.endpoint()}, &out) == 0);
  CHECK(worker.wait_exit(20s) == 0);
  CHECK(c.count("SELECT COUNT(*) FROM results") >= 1);
  CHECK(c.count("SELECT COUNT(*) FROM jobs WHERE state = 'leased'") == 0);
  CHECK(c.count("SELECT COUNT(*) FROM jobs WHERE state = 'pending'") >= 1);  // left for others
  // Cancel what is left of "slow".
  REQUIRE(sprout_cli(c, {"cancel", "slow", "-c", c.endpoint()}, &out) == 0);
  CHECK(c.count("SELECT COUNT(*) FROM jobs WHERE state = 'pending'") <= 1);  // the job of "first" may remain
  CHECK(c.count("SELECT COUNT(*) FROM jobs WHERE state = 'cancelled'") >= 1);
}

TEST_CASE("status shows a worker whatever its free-form info holds - a bad submit is answered at once", "[cluster]") {
  Cluster c;
  c.start_coordinator();
  REQUIRE_FALSE(c.endpoint().empty());
  zmq::context_t context(1);
  sprout::channel::Dealer odd(context, c.endpoint());
  odd.send(sprout::protocol::make_message(
      sprout::protocol::msg::kReady,
      {{"worker_id", "odd"}, {"build_id", "b"}, {"slots", 1}, {"held", nlohmann::json::array()},
       {"info", {{"SLURM_JOB_ID", 5}, {"SLURM_ARRAY_TASK_ID", {1, 2}}, {"host", nullptr}}}}));
  REQUIRE(eventually([&] { return c.count("SELECT COUNT(*) FROM workers WHERE id = 'odd'") == 1; }, 10s));
  std::string out;
  CHECK(sprout_cli(c, {"status", "-c", c.endpoint()}, &out) == 0);
  CHECK(out.find("odd") != std::string::npos);

  // An invalid sweep through the coordinator: its ERROR names the request, so the client fails with the cause
  // instead of waiting for an answer that never matches.
  nlohmann::json sweep = dummy_sweep("bad", 2, 0);
  sweep["base"]["algorithm"]["params"]["sleep_ms"] = -5;
  std::ofstream(c.file("bad.json")) << sweep.dump();
  CHECK(sprout_cli(c, {"submit", c.file("bad.json"), "-c", c.endpoint()}, &out) == 2);
  CHECK(out.find("sleep_ms") != std::string::npos);
}

TEST_CASE("a client command without a coordinator fails within its --timeout, naming the address tried", "[cluster]") {
  Cluster c;
  const std::string endpoint = "tcp://127.0.0.1:" + std::to_string(free_tcp_port());
  std::string out;
  const auto start = std::chrono::steady_clock::now();
  CHECK(sprout_cli(c, {"status", "-c", endpoint, "--timeout", "1"}, &out) == 1);
  CHECK(std::chrono::steady_clock::now() - start < 10s);
  CHECK(out.find(endpoint) != std::string::npos);
  CHECK(out.find("--timeout") != std::string::npos);
  CHECK(sprout_cli(c, {"drain", "someone", "-c", endpoint, "--timeout", "1"}, &out) == 1);
  CHECK(out.find("no coordinator accepted the connection") != std::string::npos);
}

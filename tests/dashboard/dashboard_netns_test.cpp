// `sprout dashboard --http` on a non-loopback address, for real: inside a network namespace the test creates (its own
// loopback up, and 10.203.0.1 on it), so no traffic leaves the machine. Off loopback the dashboard makes its token
// file (mode 0600) and prints the URL with the token; nothing answers without it; `--insecure` serves without one.
// Needs root (unshare, setns); skipped otherwise.
#include <fcntl.h>
#include <sched.h>
#include <sys/stat.h>
#include <unistd.h>

#include <fstream>
#include <regex>
#include <thread>

#include <catch2/catch.hpp>
#include <httplib.h>

#include "fixtures/cluster_fixture.hpp"
#include "dashboard/dashboard_fixture.hpp"

using namespace sprout;
using namespace sprout::cluster_test;

namespace {

constexpr const char* kAddress = "10.203.0.1";

// `sprout dashboard` in a fresh network namespace with kAddress on its loopback.
std::unique_ptr<Process> dashboard_in_netns(Cluster& c, const std::vector<std::string>& extra, const std::string& log) {
  std::string command = "ip link set lo up && ip addr add " + std::string(kAddress) + "/32 dev lo && exec " +
                        SPROUT_CLI_EXE + " dashboard --db " + c.db() + " --http " + kAddress + ":0";
  for (const auto& e : extra) command += " " + e;
  return std::make_unique<Process>(std::vector<std::string>{"/usr/bin/unshare", "--net", "--", "/bin/sh", "-c", command},
                                   log);
}

// Runs `request` on a thread that joined the network namespace of process `pid`.
template <class F>
auto in_netns_of(pid_t pid, F request) {
  decltype(request()) out{};
  std::thread t([&] {
    const int fd = ::open(("/proc/" + std::to_string(pid) + "/ns/net").c_str(), O_RDONLY);
    if (fd >= 0 && ::setns(fd, CLONE_NEWNET) == 0) out = request();
    if (fd >= 0) ::close(fd);
  });
  t.join();
  return out;
}

int status_of(pid_t pid, int port, const std::string& path, const httplib::Headers& headers = {}) {
  return in_netns_of(pid, [&] {
    httplib::Client client(kAddress, port);
    auto res = client.Get(path.c_str(), headers);
    return res ? res->status : -1;
  });
}

}  // namespace

TEST_CASE("off loopback the dashboard makes its token, prints the URL with it, and answers only with it", "[dashboard][netns]") {
  if (::geteuid() != 0 || ::access("/usr/bin/unshare", X_OK) != 0) {
    WARN("skipped: needs root and unshare (util-linux) for a network namespace");
    return;
  }
  Cluster c;
  {
    auto store = store::Store::open(c.db());
    (void)dashboard_test::make_sweep(store);
  }
  auto dash = dashboard_in_netns(c, {}, c.file("dashboard.log"));
  std::smatch m;
  std::string log;
  const std::regex printed("dashboard at http://10\\.203\\.0\\.1:([0-9]+)/\\?token=([0-9a-f]{64})");
  REQUIRE(eventually([&] { log = dash->log(); return std::regex_search(log, m, printed); }, 10s));
  const int port = std::stoi(m[1]);
  const std::string token = m[2];
  // The token file beside the database, readable by its owner only, holding the printed token.
  const std::string file = c.db() + ".http-token";
  struct stat st {};
  REQUIRE(::stat(file.c_str(), &st) == 0);
  CHECK((st.st_mode & 0777) == 0600);
  std::string stored;
  std::ifstream(file) >> stored;
  CHECK(stored == token);
  CHECK(log.find(file) != std::string::npos);

  const pid_t pid = dash->pid();
  CHECK(status_of(pid, port, "/api/status") == 401);
  CHECK(status_of(pid, port, "/") == 401);
  CHECK(status_of(pid, port, "/api/status", {{"Authorization", "Bearer " + token}}) == 200);
  CHECK(status_of(pid, port, "/?token=" + token) == 303);
  CHECK(status_of(pid, port, "/api/sweeps", {{"Cookie", "sprout_token=" + token}}) == 200);
  dash->kill(SIGTERM);
  CHECK(dash->wait_exit(10s) == 0);

  // Restarted, it serves the same token from its file.
  auto again = dashboard_in_netns(c, {}, c.file("dashboard-2.log"));
  REQUIRE(eventually([&] { log = again->log(); return std::regex_search(log, m, printed); }, 10s));
  CHECK(m[2] == token);
  again->kill(SIGTERM);
  CHECK(again->wait_exit(10s) == 0);

  // --insecure: no token asked.
  auto open = dashboard_in_netns(c, {"--insecure"}, c.file("dashboard-3.log"));
  const std::regex bare("dashboard at http://10\\.203\\.0\\.1:([0-9]+)/\n");
  REQUIRE(eventually([&] { log = open->log(); return std::regex_search(log, m, bare); }, 10s));
  CHECK(status_of(open->pid(), std::stoi(m[1]), "/api/status") == 200);
  open->kill(SIGTERM);
  CHECK(open->wait_exit(10s) == 0);
}

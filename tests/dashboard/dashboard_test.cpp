// The dashboard's HTTP API and its guards, served in-process over real loopback HTTP from a real SQLite file:
// the answers against the store, the cache, read-only methods, the Host check, the access token, and peers that
// send what a browser would not.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <thread>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>

#include <catch2/catch.hpp>
#include <httplib.h>

#include "fixtures/cluster_fixture.hpp"
#include "dashboard/dashboard_fixture.hpp"
#include "sprout/dashboard/api.hpp"
#include "sprout/dashboard/server.hpp"
#include "sprout/util/error.hpp"

using namespace sprout;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

struct Served {
  testing::TempDir dir;
  std::string db = dir.file("d.db");
  dashboard_test::Made made;
  std::shared_ptr<dashboard::Api> api;
  std::unique_ptr<dashboard::Server> server;

  explicit Served(dashboard::ServerOptions options = {}) {
    {
      auto store = store::Store::open(db);
      made = dashboard_test::make_sweep(store);
    }
    api = std::make_shared<dashboard::Api>(db, nullptr);
    if (options.address == dashboard::ServerOptions{}.address) options.address = "127.0.0.1:0";
    server = std::make_unique<dashboard::Server>(api, options);
  }
  httplib::Client client() const { return httplib::Client("127.0.0.1", server->port()); }
  json get(const std::string& path, int expected = 200) const {
    auto c = client();
    auto res = c.Get(path.c_str());
    REQUIRE(res);
    INFO(path << ": " << res->body);
    CHECK(res->status == expected);
    return json::parse(res->body);
  }
};

}  // namespace

TEST_CASE("dashboard API: configurations, figure and job pages answer what the store holds", "[dashboard]") {
  Served s;
  const json configs = s.get("/api/configurations?sweep=figs");
  REQUIRE(configs["configurations"].size() == 3);
  const json& first = configs["configurations"][0];
  CHECK(first["seeds"] == 3);
  CHECK(first["done"] == 3);
  // Discounted test return e / 3 over 20 episodes, its running max: the mean of the last two.
  CHECK(first["final"] == Approx((18 + 19) / 6.0).epsilon(1e-4));
  CHECK(configs["configurations"][2]["failed"] == 1);
  CHECK(configs["configurations"][2]["final"].is_null());  // no run done: no score

  const json figure = s.get("/api/figure?sweep=figs&view=paper&configs=" + s.made.configurations[1].substr(0, 8));
  REQUIRE(figure["series"].size() == 1);
  const json& series = figure["series"][0];
  CHECK(series["id"] == s.made.configurations[1]);
  CHECK(series["median"].size() == 20);
  CHECK(series["median"][19] == Approx(100 + 19 / 3.0).epsilon(1e-4));  // base 100 + episode / 3
  CHECK(series["q1"][19] == Approx(100 + 19 / 3.0).epsilon(1e-4));
  CHECK(series["transfers"][0]["median"] == 10);
  CHECK(figure["episodes"] == 20);

  const json job = s.get("/api/job?id=" + s.made.failed_job.substr(0, 10));
  CHECK(job["job_id"] == s.made.failed_job);
  CHECK(job["state"] == "failed");
  CHECK(job["failure"]["message"] == "dummy agent: fail_at reached");
  CHECK(job["sweeps"] == json::array({"figs"}));
  CHECK(job["spec"]["env"]["name"] == "dummy");
  const json done = s.get("/api/job?id=" + s.made.jobs[0]);
  CHECK(done["curve"]["test"].size() == 20);
  CHECK(done["transfers"] == json::array({10}));

  const json sweeps = s.get("/api/sweeps");
  REQUIRE(sweeps["sweeps"].size() == 1);
  CHECK(sweeps["sweeps"][0]["failures"][0]["message"] == "dummy agent: fail_at reached");
  CHECK(sweeps["sweeps"][0]["failures_total"] == 1);
  CHECK(sweeps["live"] == false);
}

TEST_CASE("dashboard API: an aggregation is reused until the sweep's jobs change", "[dashboard]") {
  Served s;
  (void)s.get("/api/figure?sweep=figs");
  (void)s.get("/api/figure?sweep=figs&view=episode");
  (void)s.get("/api/configurations?sweep=figs");
  CHECK(s.api->aggregations() == 1);
  const auto v1 = s.get("/api/figure?sweep=figs")["version"];
  CHECK(s.get("/api/figure?sweep=figs")["version"] == v1);  // unchanged data, same version
  // A page that has this version gets only that back.
  const json unchanged = s.get("/api/figure?sweep=figs&since=" + std::to_string(v1.get<std::int64_t>()));
  CHECK(unchanged == json{{"version", v1}, {"unchanged", true}});
  CHECK(s.get("/api/figure?sweep=figs&since=1")["series"].size() == 3);
}

TEST_CASE("dashboard API: bad parameters are 400 or 404 naming the parameter, and nothing reaches SQL", "[dashboard]") {
  Served s;
  CHECK(s.get("/api/figure?sweep=nope", 404)["error"].get<std::string>().find("nope") != std::string::npos);
  CHECK(s.get("/api/figure?sweep=figs%27%20OR%201%3D1%20--", 404).contains("error"));
  CHECK(s.get("/api/figure", 400)["error"] == "missing parameter sweep");
  CHECK(s.get("/api/figure?sweep=figs&view=svg", 400)["error"].get<std::string>().find("view") != std::string::npos);
  CHECK(s.get("/api/figure?sweep=figs&configs=zz", 400)["error"].get<std::string>().find("configs") != std::string::npos);
  std::string many;
  for (int i = 0; i < 101; ++i) many += "ab,";
  CHECK(s.get("/api/figure?sweep=figs&configs=" + many, 400).contains("error"));
  CHECK(s.get("/api/job?id=abc", 400)["error"].get<std::string>().find("id") != std::string::npos);
  CHECK(s.get("/api/job?id=abcdef0123", 404).contains("error"));
  CHECK(s.get("/api/job?id=%3Cscript%3E", 400).contains("error"));
  CHECK(s.get("/api/search?sweep=figs", 404)["error"].get<std::string>().find("not a search") != std::string::npos);
  CHECK(s.get("/api/nothing", 404).contains("error"));
  CHECK(s.get("/api/status")["sweeps"][0]["total"] == 7);  // still serving
}

TEST_CASE("dashboard: nothing writes through HTTP, and requests a browser would not send are refused", "[dashboard]") {
  Served s;
  auto c = s.client();
  const auto refused = [](const httplib::Result& res) {
    REQUIRE(res);
    CHECK(res->status == 405);
    CHECK(res->get_header_value("Allow") == "GET, HEAD");
  };
  refused(c.Post("/api/status", "{}", "application/json"));
  refused(c.Put("/api/sweeps", "x", "text/plain"));
  refused(c.Delete(("/api/job?id=" + s.made.failed_job).c_str()));
  refused(c.Patch("/", "x", "text/plain"));
  // Another site's page asking through a rebound name.
  auto rebound = c.Get("/api/status", {{"Host", "attacker.example:80"}});
  REQUIRE(rebound);
  CHECK(rebound->status == 403);
  // Names that only start like a loopback address are other names (issue 23); loopback names and addresses, with
  // or without a port, are answered.
  for (const char* host : {"127.0.0.1.evil.com", "127.0.0.1.evil.com:8080", "127.evil.com", "localhost.evil.com",
                           "127.0.0.1evil", "[::1].evil.com", "127.0.0.256"}) {
    INFO(host);
    auto other = c.Get("/api/status", {{"Host", host}});
    REQUIRE(other);
    CHECK(other->status == 403);
  }
  for (const char* host : {"127.0.0.1", "127.0.0.1:8080", "127.1.2.3:9", "localhost", "localhost:80", "[::1]:8080"}) {
    INFO(host);
    auto local = c.Get("/api/status", {{"Host", host}});
    REQUIRE(local);
    CHECK(local->status == 200);
  }
  // A huge request line, a huge header, and a body on a GET.
  auto long_uri = c.Get(("/api/figure?sweep=" + std::string(20000, 'a')).c_str());
  REQUIRE(long_uri);
  CHECK(long_uri->status == 414);
  auto huge_header = c.Get("/api/status", {{"X-Big", std::string(100000, 'b')}});
  CHECK((!huge_header || huge_header->status >= 400));
  // The store is unchanged and the server still answers.
  CHECK(s.get("/api/status")["sweeps"][0]["failed"] == 1);
  auto page = s.client().Get("/");
  REQUIRE(page);
  CHECK(page->status == 200);
  CHECK(page->get_header_value("Content-Security-Policy").find("script-src 'self'") != std::string::npos);
  CHECK(page->get_header_value("X-Content-Type-Options") == "nosniff");
}

TEST_CASE("dashboard: every script and stylesheet the page loads is served from the binary, typed, with its headers", "[dashboard]") {
  Served s;
  auto c = s.client();
  auto page = c.Get("/");
  REQUIRE(page);
  REQUIRE(page->status == 200);
  // The page's own files (lib/ is Debian's dygraphs, read from disk): a file missing from the embedding is a 404 here.
  const std::regex asset(R"re((?:src|href)="([a-z_./]+\.(js|css))")re");
  int scripts = 0;
  for (std::sregex_iterator it(page->body.begin(), page->body.end(), asset), end; it != end; ++it) {
    const std::string path = "/" + (*it)[1].str();
    if (path.starts_with("/lib/")) continue;
    INFO(path);
    auto res = c.Get(path.c_str());
    REQUIRE(res);
    CHECK(res->status == 200);
    CHECK(res->get_header_value("Content-Type") ==
          ((*it)[2] == "js" ? "text/javascript; charset=utf-8" : "text/css; charset=utf-8"));
    CHECK(res->get_header_value("Cache-Control") == "no-cache");
    CHECK(res->get_header_value("Content-Security-Policy") == page->get_header_value("Content-Security-Policy"));
    CHECK(res->get_header_value("X-Content-Type-Options") == "nosniff");
    CHECK(!res->body.empty());
    if ((*it)[2] == "js") ++scripts;
  }
  CHECK(scripts >= 2);  // the shared module and at least one page
  CHECK(c.Get("/js/nothing.js")->status == 404);
}

TEST_CASE("dashboard: with a token nothing answers without it, and the token of the URL becomes an HttpOnly cookie", "[dashboard]") {
  testing::TempDir keys;
  dashboard::ServerOptions options;
  options.token_file = keys.file("token");
  Served s(options);
  struct stat st {};
  REQUIRE(::stat(options.token_file.c_str(), &st) == 0);
  CHECK((st.st_mode & 0777) == 0600);
  std::string token;
  std::ifstream(options.token_file) >> token;
  CHECK(token.size() == 64);
  CHECK(s.server->url().find("?token=" + token) != std::string::npos);

  auto c = s.client();
  CHECK(c.Get("/api/status")->status == 401);
  CHECK(c.Get("/")->status == 401);
  CHECK(c.Get("/api/status", {{"Authorization", "Bearer wrong"}})->status == 401);
  CHECK(c.Get("/api/status", {{"Authorization", "Bearer " + token}})->status == 200);
  auto opened = c.Get(("/?token=" + token).c_str());
  REQUIRE(opened);
  CHECK(opened->status == 303);
  CHECK(opened->get_header_value("Location") == "/");
  const std::string cookie = opened->get_header_value("Set-Cookie");
  CHECK(cookie.find("HttpOnly") != std::string::npos);
  CHECK(cookie.find("SameSite=Strict") != std::string::npos);
  CHECK(c.Get("/api/sweeps", {{"Cookie", "sprout_token=" + token}})->status == 200);
  CHECK(c.Get("/api/sweeps", {{"Cookie", "sprout_token=" + token.substr(1) + "x"}})->status == 401);
  // A token needs no Host check: a rebound name still lacks the token.
  CHECK(c.Get("/api/status", {{"Host", "attacker.example"}})->status == 401);

  // The same file serves the same token again.
  CHECK(dashboard::load_or_create_token(options.token_file) == token);
}

TEST_CASE("dashboard: a token file others can read, or no token off loopback, is refused before serving", "[dashboard]") {
  testing::TempDir dir;
  const std::string file = dir.file("open-token");
  std::ofstream(file) << "0123456789abcdef0123456789abcdef\n";
  ::chmod(file.c_str(), 0644);
  try {
    (void)dashboard::load_or_create_token(file);
    FAIL("a world-readable token file was accepted");
  } catch (const util::InputError& e) {
    CHECK(std::string(e.what()).find(file) != std::string::npos);
    CHECK(std::string(e.what()).find("0600") != std::string::npos);
  }
  auto store = store::Store::open(dir.file("d.db"));
  auto api = std::make_shared<dashboard::Api>(dir.file("d.db"), nullptr);
  dashboard::ServerOptions options;
  options.address = "192.0.2.1:0";  // TEST-NET: never an address of this machine, never contacted
  try {
    dashboard::Server server(api, options);
    FAIL("a non-loopback dashboard without a token was served");
  } catch (const util::InputError& e) {
    CHECK(std::string(e.what()).find("--http") != std::string::npos);
    CHECK(std::string(e.what()).find("token") != std::string::npos);
  }
  for (const std::string bad : {"8080", "host:", "host:99999", "host:80x"}) {
    options.address = bad;
    CHECK_THROWS_AS(dashboard::Server(api, options), util::InputError);
  }
}

TEST_CASE("dashboard: a second dashboard on a port in use is refused rather than served beside the first", "[dashboard]") {
  Served first;
  dashboard::ServerOptions options;
  options.address = "127.0.0.1:" + std::to_string(first.server->port());
  try {
    dashboard::Server second(first.api, options);
    FAIL("a second dashboard bound a port in use (SO_REUSEPORT), so the kernel would split the connections");
  } catch (const util::InputError& e) {
    CHECK(std::string(e.what()).find("in use") != std::string::npos);
    CHECK(std::string(e.what()).find(options.address) != std::string::npos);
  }
  CHECK(first.get("/api/sweeps")["sweeps"].size() == 1);
}

TEST_CASE("dashboard API: a halving search's rungs, standings and configurations", "[dashboard]") {
  cluster_test::Cluster c;
  json sweep = cluster_test::dummy_sweep("race", 2, 0, 8);
  sweep["grid"] = json::array({{{"name", "race"},
                                {"axes", {{"algorithm.params.sleep_ms", {1, 2, 3}}}},
                                {"halving", {{"rungs", {2, 4, 8}}, {"keep", 0.34}, {"seeds", {1, 2, 2}}}}}});
  std::ofstream(c.file("race.json")) << sweep.dump();
  cluster_test::Process run({SPROUT_CLI_EXE, "run", c.file("race.json"), "--db", c.db(), "--workers", "2",
                             "--checkpoint-dir", c.file("checkpoints")}, c.file("run.log"));
  REQUIRE(run.wait_exit(std::chrono::seconds(60)) == 0);
  dashboard::Api api(c.db(), nullptr);
  const json search = json::parse(api.answer("search", {{"sweep", "race"}}));
  CHECK(search["rungs"] == json::array({2, 4, 8}));
  CHECK(search["blocks"][0]["seeds"] == json::array({1, 2, 2}));
  REQUIRE(search["configurations"].size() == 3);
  int finished = 0, stopped = 0;
  for (const auto& s : search["configurations"]) {
    finished += s["state"] == "finished" && s["seeds"] == 2;  // its second seed joined at rung 1
    stopped += s["state"] == "stopped" && s["seeds"] == 1;
    CHECK(s["race"].is_null());  // not a stage-wise search
  }
  CHECK(finished == 1);  // the best goes through every rung
  CHECK(stopped == 2);
  const json configs = json::parse(api.answer("configurations", {{"sweep", "race"}}));
  CHECK(configs["search"] == true);
  // One row per configuration: the winner's rungs 1 and 2 are in its row, which scores at its highest rung.
  REQUIRE(configs["configurations"].size() == 3);
  for (const auto& row : configs["configurations"]) {
    CHECK(row["rung_ids"][0] == row["id"]);
    CHECK(row["at_rung"] == row["rung_ids"].back());
    if (row["search_state"] == "finished") CHECK(row["episodes"] == 8);
  }
  // Ranked as `sprout query search` ranks (search::rank_standings), ties and all.
  cluster_test::Process query({SPROUT_CLI_EXE, "query", "--db", c.db(), "--json", "search", "--sweep", "race"}, c.file("query.log"));
  REQUIRE(query.wait_exit(std::chrono::seconds(30)) == 0);
  const std::string query_text = query.log();
  const json ranked = json::parse(query_text.substr(query_text.find('[')));
  REQUIRE(ranked.size() == 3);
  for (std::size_t i = 0; i < 3; ++i) {
    CHECK(search["configurations"][i]["configuration"] == ranked[i]["configuration"]);
    CHECK(search["configurations"][i]["rank"] == ranked[i]["rank"]);
    CHECK(search["configurations"][i]["tied_with"] == ranked[i]["tied_with"]);
  }
  CHECK(!search["configurations"][2]["tied_with"].is_null());  // the two stopped ones tie exactly
  const json status = json::parse(api.answer("status", {}));
  CHECK(status["sweeps"][0]["rungs"].size() == 3);
  // `sprout query best` ranks each configuration once, at the highest rung it ran to.
  cluster_test::Process best({SPROUT_CLI_EXE, "query", "--db", c.db(), "--json", "best", "--sweep", "race", "--top", "9"},
                             c.file("best.log"));
  REQUIRE(best.wait_exit(std::chrono::seconds(30)) == 0);
  const std::string text = best.log();
  std::map<std::int64_t, int> per_rung;
  for (const auto& row : json::parse(text.substr(text.find('[')))) per_rung[row["rung"].get<std::int64_t>()]++;
  CHECK(per_rung == std::map<std::int64_t, int>{{0, 2}, {2, 1}});
}

TEST_CASE("dashboard: clients that trickle their headers (slowloris) do not stop it answering others", "[dashboard]") {
  Served s;
  // 8 connections, twice cpp-httplib's old thread count, each sending a header line every 300 ms and never the end.
  std::vector<int> slow;
  for (int i = 0; i < 8; ++i) {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    REQUIRE(fd >= 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(s.server->port()));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    REQUIRE(::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0);
    const std::string start = "GET /api/status HTTP/1.1\r\nHost: 127.0.0.1\r\n";
    REQUIRE(::send(fd, start.data(), start.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(start.size()));
    slow.push_back(fd);
  }
  std::atomic<bool> done{false};
  std::thread trickle([&] {
    for (int k = 0; k < 20 && !done; ++k) {
      for (int fd : slow) (void)::send(fd, "X-A: b\r\n", 8, MSG_NOSIGNAL);
      std::this_thread::sleep_for(std::chrono::milliseconds(300));
    }
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // every slow connection is being read
  auto c = s.client();
  c.set_read_timeout(3, 0);
  c.set_connection_timeout(3, 0);
  for (int i = 0; i < 5; ++i) {
    auto res = c.Get("/api/status");
    REQUIRE(res);
    CHECK(res->status == 200);
  }
  done = true;
  trickle.join();
  for (int fd : slow) ::close(fd);
}

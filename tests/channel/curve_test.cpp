// CURVE between real processes: `sprout keygen` key files, a coordinator that admits only the public keys in
// its --authorized-keys directory (ZAP), workers and clients with and without admitted keys, and the rule that
// a non-loopback bind needs CURVE or --insecure.
#include <sys/stat.h>

#include <catch2/catch.hpp>

#include "fixtures/cli_fixture.hpp"
#include "sprout/channel/curve.hpp"
#include "sprout/util/error.hpp"

using namespace sprout;
using namespace sprout::cluster_test;

namespace {

// Key pairs in dir/keys: the coordinator, an admitted worker and client, an outsider; the admitted public keys
// in dir/authorized.
struct Keys {
  std::string dir;
  explicit Keys(const Cluster& c) : dir(c.file("keys")) {
    fs::create_directories(dir);
    fs::create_directories(c.file("authorized"));
    for (const char* name : {"coordinator", "worker", "client", "outsider"}) {
      const Output o = cli(c, {"keygen", "--out", dir + "/" + name});
      REQUIRE(o.code == 0);
    }
    for (const char* name : {"worker", "client"})
      fs::copy_file(dir + "/" + name + ".pub", c.file("authorized") + "/" + name + ".pub");
  }
  std::vector<std::string> as(const std::string& name) const {
    return {"--curve-server-key", dir + "/coordinator.pub", "--curve-secret", dir + "/" + name + ".key"};
  }
};

}  // namespace

TEST_CASE("sprout keygen writes a private secret key and a public key, and bad key files are named", "[curve]") {
  Cluster c;
  const Output o = cli(c, {"keygen", "--out", c.file("a")});
  REQUIRE(o.code == 0);
  struct stat st {};
  REQUIRE(::stat(c.file("a.key").c_str(), &st) == 0);
  CHECK((st.st_mode & 0777) == 0600);
  const std::string secret = channel::read_key_file(c.file("a.key"));
  CHECK(channel::public_key_of(secret) == channel::read_key_file(c.file("a.pub")));
  CHECK(o.out.find(channel::read_key_file(c.file("a.pub"))) != std::string::npos);
  CHECK(cli(c, {"keygen", "--out", c.file("a")}).code == 2);  // no silent overwrite
  CHECK(cli(c, {"keygen", "--out", c.file("a"), "--force"}).code == 0);

  std::ofstream(c.file("bad.pub")) << "# a comment\nnot-a-key\n";
  try {
    (void)channel::read_key_file(c.file("bad.pub"));
    FAIL("a bad key was accepted");
  } catch (const util::InputError& e) {
    CHECK(std::string(e.what()).find("bad.pub") != std::string::npos);
  }
  fs::create_directories(c.file("empty"));
  CHECK_THROWS_AS(channel::read_authorized_keys(c.file("empty")), util::InputError);
  // A secret key renamed .pub in the authorized directory is refused, naming it (issue 23).
  fs::create_directories(c.file("authorized"));
  fs::copy_file(c.file("a.pub"), c.file("authorized/a.pub"));
  CHECK(channel::read_authorized_keys(c.file("authorized")).size() == 1);
  fs::copy_file(c.file("a.key"), c.file("authorized/leaked.pub"));
  try {
    (void)channel::read_authorized_keys(c.file("authorized"));
    FAIL("a secret key was admitted");
  } catch (const util::InputError& e) {
    CHECK(std::string(e.what()).find("leaked.pub: a secret key file among the authorized keys") != std::string::npos);
  }
  CHECK_THROWS_AS(channel::read_key_file(c.file("missing.key")), util::InputError);
}

TEST_CASE("with CURVE only admitted workers and clients get through", "[curve][cluster]") {
  Cluster c;
  Keys keys(c);
  c.start_coordinator({"--curve-secret", keys.dir + "/coordinator.key", "--authorized-keys", c.file("authorized")});
  REQUIRE(!c.endpoint().empty());
  // An admitted client submits; an outsider and a client without CURVE are refused at once.
  const std::string sweep = c.file("curve.json");
  std::ofstream(sweep) << dummy_sweep("curve", 6, 0).dump();
  std::vector<std::string> submit = {"submit", sweep, "-c", c.endpoint()};
  auto with = [](std::vector<std::string> a, const std::vector<std::string>& more) {
    a.insert(a.end(), more.begin(), more.end());
    return a;
  };
  const Output outsider = cli(c, with(submit, keys.as("outsider")));
  CHECK(outsider.code == 1);
  CHECK(outsider.err.find("refused") != std::string::npos);
  const Output plain = cli(c, submit);
  CHECK(plain.code == 1);
  CHECK(plain.err.find("CURVE") != std::string::npos);
  CHECK(c.count("SELECT COUNT(*) FROM jobs") == 0);
  const Output admitted = cli(c, with(submit, keys.as("client")));
  INFO(admitted.err);
  REQUIRE(admitted.code == 0);

  // Workers with an outsider's key or without CURVE are never registered and never run a job.
  c.start_worker("outsider", 1, keys.as("outsider"));
  c.start_worker("plain", 1);
  std::this_thread::sleep_for(3s);
  CHECK(c.count("SELECT COUNT(*) FROM workers") == 0);
  CHECK(c.count("SELECT COUNT(*) FROM jobs WHERE state = 'done'") == 0);
  CHECK(c.coordinator().log().find("denied") != std::string::npos);
  // The admitted worker runs the sweep.
  c.start_worker("admitted", 2, keys.as("worker"));
  REQUIRE(eventually([&] { return c.finished("curve"); }, 30s));
  CHECK(c.count("SELECT COUNT(*) FROM jobs WHERE state = 'done'") == 6);
  CHECK(c.count("SELECT COUNT(*) FROM workers") == 1);
  CHECK(c.count("SELECT COUNT(*) FROM workers WHERE id = 'admitted'") == 1);
  const Output status = cli(c, with({"status", "-c", c.endpoint()}, keys.as("client")));
  CHECK(status.code == 0);
}

TEST_CASE("a non-loopback bind needs CURVE or --insecure", "[curve][cluster]") {
  Cluster c;
  Keys keys(c);
  const Output refused = cli(c, {"serve", "--db", c.db(), "--bind", "tcp://0.0.0.0:0"});
  CHECK(refused.code == 2);
  CHECK(refused.err.find("--insecure") != std::string::npos);
  const Output half = cli(c, {"serve", "--db", c.db(), "--curve-secret", keys.dir + "/coordinator.key"});
  CHECK(half.code == 2);  // --curve-secret needs --authorized-keys
  Process curve({SPROUT_CLI_EXE, "serve", "--db", c.db(), "--bind", "tcp://0.0.0.0:*", "--curve-secret",
                 keys.dir + "/coordinator.key", "--authorized-keys", c.file("authorized")},
                c.file("curve-serve.log"));
  CHECK(eventually([&] { return curve.log().find("serving") != std::string::npos; }, 10s));
  curve.kill(SIGTERM);
  CHECK(curve.wait_exit(10s) == 0);
}

TEST_CASE("refused workers log the refused handshake, keep retrying, and SIGTERM ends them", "[curve][cluster]") {
  Cluster c;
  Keys keys(c);
  c.start_coordinator({"--curve-secret", keys.dir + "/coordinator.key", "--authorized-keys", c.file("authorized")});
  REQUIRE(!c.endpoint().empty());
  Process& outsider = c.start_worker("outsider", 1, keys.as("outsider"));
  Process& plain = c.start_worker("plain", 1);
  auto refusals = [&](const std::string& id) {
    const std::string log = slurp(c.file("worker-" + id + ".log"));
    std::size_t n = 0;
    for (auto at = log.find("cannot connect"); at != std::string::npos; at = log.find("cannot connect", at + 1)) ++n;
    return n;
  };
  CHECK(eventually([&] { return refusals("outsider") >= 2 && refusals("plain") >= 2; }, 20s));  // retried
  CHECK_THAT(slurp(c.file("worker-outsider.log")), Catch::Contains("refused this CURVE key"));
  CHECK_THAT(slurp(c.file("worker-plain.log")), Catch::Contains("may require CURVE"));
  for (Process* p : {&outsider, &plain}) {
    p->kill(SIGTERM);
    CHECK(p->wait_exit(5s) >= 0);
  }
}

TEST_CASE("a client with the wrong --curve-server-key fails at once with the cause", "[curve][cluster]") {
  Cluster c;
  Keys keys(c);
  c.start_coordinator({"--curve-secret", keys.dir + "/coordinator.key", "--authorized-keys", c.file("authorized")});
  REQUIRE(!c.endpoint().empty());
  // The admitted client's key, but the outsider's public key taken for the coordinator's.
  const Output o = cli(c, {"status", "-c", c.endpoint(), "--curve-server-key", keys.dir + "/outsider.pub",
                           "--curve-secret", keys.dir + "/client.key"});
  INFO(o.err);
  CHECK(o.code == 1);
  CHECK_THAT(o.err, Catch::Contains("--curve-server-key"));
  CHECK_THAT(o.err, !Catch::Contains("no answer"));
}

TEST_CASE("a public key given as --curve-secret is refused, a secret key others can read gets a warning", "[curve]") {
  Cluster c;
  Keys keys(c);
  for (const std::string& command : {"status", "serve"}) {
    std::vector<std::string> args = {command, "--curve-secret", keys.dir + "/worker.pub"};
    if (command == "status") args.insert(args.end(), {"-c", "tcp://127.0.0.1:1", "--curve-server-key", keys.dir + "/coordinator.pub"});
    else args.insert(args.end(), {"--db", c.file("missing/sweep.db"), "--authorized-keys", c.file("authorized")});
    const Output o = cli(c, args);
    INFO(command << ": " << o.err);
    CHECK(o.code == 2);
    CHECK_THAT(o.err, Catch::Contains("worker.pub: a public key file given as a secret key"));
  }
  // A secret key others can read is still used, with a warning (the database in a missing directory ends the
  // command right after the keys are read).
  REQUIRE(::chmod((keys.dir + "/coordinator.key").c_str(), 0644) == 0);
  const Output readable = cli(c, {"serve", "--db", c.file("missing/sweep.db"), "--curve-secret",
                                  keys.dir + "/coordinator.key", "--authorized-keys", c.file("authorized")});
  CHECK(readable.code != 0);
  CHECK_THAT(readable.err, Catch::Contains("coordinator.key: the secret key file is readable by other users"));
}

// The broker against stale and forged messages (issue 11): only the current lease holder, on its own
// connection and under its lease id, changes a lease; a rejected READY registers nothing; a result is stored once
// and only under the job its spec hashes to.
#include <catch2/catch.hpp>

#include <functional>
#include <limits>
#include <tuple>

#include <spdlog/sinks/ringbuffer_sink.h>
#include <spdlog/spdlog.h>

#include "broker/broker_fixture.hpp"
#include "sprout/util/clock.hpp"

using namespace sprout;
using namespace sprout::broker_test;

namespace {
// Registers `id` on `peer` and returns its first LEASE.
protocol::Message lease_to(Rig& rig, Peer& peer, const std::string& id, int slots = 1) {
  peer.send(ready(id, slots));
  auto lease = rig.await(peer, msg::kLease);
  REQUIRE(lease);
  return *lease;
}

std::optional<protocol::Message> first_of(const std::vector<protocol::Message>& ms, std::string_view type) {
  for (const auto& m : ms)
    if (m.type == type) return m;
  return std::nullopt;
}

bool received(const std::vector<protocol::Message>& ms, std::string_view type) {
  for (const auto& m : ms)
    if (m.type == type) return true;
  return false;
}

std::string outcome_of(Rig& rig, Peer& peer) {
  const auto ack = rig.await(peer, msg::kAck);
  return ack ? ack->string_field("outcome") : "no ACK";
}
}  // namespace

TEST_CASE("a rejected READY registers nothing and is leased nothing", "[broker]") {
  Rig rig(3);
  auto peer = rig.peer();
  const std::vector<nlohmann::json> bad = {
      [] { auto r = ready("no-held"); r.erase("held"); return r; }(),
      [] { auto r = ready("bad-info"); r["info"] = "a string"; return r; }(),
      [] { auto r = ready("bad-info-2"); r["info"] = nlohmann::json::array({1, 2}); return r; }(),
      ready("greedy", 1000000),
      ready("zero", 0),
      [] { auto r = ready("bad-held"); r["held"] = {{{"job_id", "x"}}}; return r; }(),  // no lease_id
      [] { auto r = ready("bad-unacked"); r["unacked"] = {5}; return r; }(),
  };
  for (const auto& r : bad) {
    peer->send(r);
    const auto reply = rig.await(*peer, msg::kError);
    REQUIRE(reply);
    CHECK(reply->string_field("message").find("READY") != std::string::npos);
  }
  const auto after = rig.pump(*peer, 500ms);
  CHECK_FALSE(received(after, msg::kLease));
  CHECK_FALSE(received(after, msg::kWelcome));
  CHECK(rig.count("SELECT COUNT(*) FROM workers") == 0);
  CHECK(rig.count("SELECT COUNT(*) FROM jobs WHERE state = 'pending'") == 3);
}

TEST_CASE("WELCOME carries every timing constant, and the restart grace covers the longest reconnect backoff",
          "[broker]") {
  Rig rig(1);
  auto peer = rig.peer();
  peer->send(ready("w"));
  const auto welcome = rig.await(*peer, msg::kWelcome);
  REQUIRE(welcome);
  const broker::BrokerOptions defaults;
  CHECK(welcome->int_field("heartbeat_ms") == defaults.heartbeat_ms);
  CHECK(welcome->int_field("liveness") == defaults.liveness);
  CHECK(welcome->number_field("lease_s") == defaults.lease_s);
  CHECK(welcome->int_field("max_attempts") == defaults.max_attempts);
  // PROTOCOL.md 3.2: a worker notices the silence after its liveness window, then waits up to 10 s x 1.5.
  CHECK(welcome->number_field("grace_s") >= defaults.liveness * defaults.heartbeat_ms / 1000.0 + 15.0);
  CHECK(welcome->number_field("grace_s") == broker::restart_grace_s(defaults, 1));
}

TEST_CASE("a growing cluster is told to heartbeat less often, and is not declared lost at its new interval",
          "[broker]") {
  broker::BrokerOptions o;
  o.heartbeat_ms = 100;
  o.max_heartbeats_per_s = 10;  // 2 workers: 200 ms; 3: 300 ms
  o.lease_s = 30;
  CHECK(broker::heartbeat_ms_for(o, 1) == 100);
  CHECK(broker::heartbeat_ms_for(o, 3) == 300);
  CHECK(broker::heartbeat_ms_for(o, 1000000) == 10000);  // a third of a lease at most
  o.max_heartbeats_per_s = 0;
  CHECK(broker::heartbeat_ms_for(o, 1000000) == 100);  // fixed
  o.max_heartbeats_per_s = 10;

  Rig rig(3, o);
  const std::vector<std::string> ids = {"w0", "w1", "w2"};
  std::vector<std::unique_ptr<Peer>> peers;
  std::vector<protocol::Message> welcomes, leases;
  for (const auto& id : ids) {
    peers.push_back(rig.peer());
    peers.back()->send(ready(id));
    std::vector<protocol::Message> got;  // quickly: the first worker is lost after 500 ms of silence
    for (int step = 0; step < 100 && !(first_of(got, msg::kWelcome) && first_of(got, msg::kLease)); ++step)
      for (auto& m : rig.pump(*peers.back(), 5ms)) got.push_back(m);
    REQUIRE(first_of(got, msg::kWelcome));
    REQUIRE(first_of(got, msg::kLease));
    welcomes.push_back(*first_of(got, msg::kWelcome));
    leases.push_back(*first_of(got, msg::kLease));
  }
  CHECK(welcomes[0].int_field("heartbeat_ms") == 100);
  CHECK(welcomes[2].int_field("heartbeat_ms") == 300);
  CHECK(welcomes[2].number_field("grace_s") == broker::restart_grace_s(o, 3));
  const auto beat = [&](std::size_t i) {
    peers[i]->send(heartbeat(ids[i], leases[i].string_field("job_id"), leases[i].string_field("lease_id")));
    return rig.await(*peers[i], msg::kHeartbeat);
  };
  // The first worker learns the new interval from the answer to its heartbeat; the next answer says nothing more.
  const auto reply = beat(0);
  REQUIRE(reply);
  CHECK(reply->int_field("heartbeat_ms") == 300);
  const auto again = beat(0);
  REQUIRE(again);
  CHECK_FALSE(again->body.contains("heartbeat_ms"));
  for (std::size_t i = 1; i < ids.size(); ++i) REQUIRE(beat(i));
  // 1 s of silence: lost at the base interval (5 x 100 ms), not at 300 ms (5 x 300 ms); past that, lost.
  rig.pump(*peers[0], 1000ms);
  CHECK(rig.count("SELECT COUNT(*) FROM workers WHERE state = 'lost'") == 0);
  rig.pump(*peers[0], 1000ms);
  CHECK(rig.count("SELECT COUNT(*) FROM workers WHERE state = 'lost'") == 3);
}

TEST_CASE("a restarted coordinator's grace covers the interval of the workers it had", "[broker]") {
  broker::BrokerOptions o;
  o.heartbeat_ms = 100;
  o.max_heartbeats_per_s = 10;
  o.lease_s = 2;  // the grace, not the lease, sets the expiry after the restart
  Rig rig(3, o);
  std::vector<std::unique_ptr<Peer>> peers;
  for (const char* id : {"a", "b", "c"}) {
    peers.push_back(rig.peer());
    peers.back()->send(ready(id));
    REQUIRE(rig.await(*peers.back(), msg::kLease));
  }
  rig.restart(o);
  // The three workers heartbeat every 300 ms: every lease is extended by liveness x 0.3 s + 15 s.
  const double grace = broker::restart_grace_s(o, 3);
  CHECK(grace == Approx(5 * 0.3 + 15.0));
  CHECK(grace > broker::restart_grace_s(o, 1));
  for (std::size_t i = 0; i < 3; ++i) CHECK(*rig.row(i).lease_expiry >= util::unix_now() + grace - 0.5);
}

TEST_CASE("a FAILED from anyone but the lease holder under its lease id charges no attempt", "[broker]") {
  Rig rig(2);
  auto holder = rig.peer(), other = rig.peer(), forger = rig.peer();
  const auto lease = lease_to(rig, *holder, "holder");
  const std::string job = lease.string_field("job_id"), lease_id = lease.string_field("lease_id");
  other->send(ready("other"));
  REQUIRE(rig.await(*other, msg::kLease));  // the second job

  forger->send(failed("holder", job, lease_id));  // the holder's ids, another connection
  CHECK(outcome_of(rig, *forger) == "ignored");
  other->send(failed("other", job, lease_id));  // a registered worker, not the holder
  CHECK(outcome_of(rig, *other) == "ignored");
  holder->send(failed("holder", job, lease_id + "0"));  // the holder, another lease id
  CHECK(outcome_of(rig, *holder) == "ignored");
  CHECK(rig.store().job(job)->attempts == 0);
  CHECK(rig.store().job(job)->state == store::JobState::leased);
  CHECK(rig.store().job(job)->lease_owner == "holder");

  // An error class outside the documented set is a malformed FAILED: nothing changes.
  holder->send(failed("holder", job, lease_id, "bogus"));
  CHECK(rig.await(*holder, msg::kError));
  CHECK(rig.store().job(job)->attempts == 0);

  holder->send(failed("holder", job, lease_id));
  CHECK(outcome_of(rig, *holder) == "recorded");
  CHECK(rig.store().job(job)->attempts == 1);
  // Late, again: the job is pending or leased anew, under another lease.
  holder->send(failed("holder", job, lease_id));
  CHECK(outcome_of(rig, *holder) == "ignored");
  CHECK(rig.store().job(job)->attempts == 1);
}

TEST_CASE("a HANDBACK or a bad RESULT for another worker's job leaves it with its holder, slots intact", "[broker]") {
  Rig rig(3);
  auto holder = rig.peer(), forger = rig.peer();
  const auto lease = lease_to(rig, *holder, "holder");
  const std::string job = lease.string_field("job_id");
  forger->send(ready("forger"));
  REQUIRE(rig.await(*forger, msg::kLease));

  forger->send(handback("forger", job));
  CHECK(outcome_of(rig, *forger) == "ignored");
  forger->send(handback("holder", job));  // the holder's id from another connection
  CHECK(outcome_of(rig, *forger) == "ignored");
  forger->send(result("forger", job, nlohmann::json::object()));
  CHECK(outcome_of(rig, *forger) == "rejected");
  CHECK(rig.store().job(job)->state == store::JobState::leased);
  CHECK(rig.store().job(job)->lease_owner == "holder");
  // The holder's one slot is still taken: it is leased nothing more.
  CHECK_FALSE(received(rig.pump(*holder, 500ms), msg::kLease));
  CHECK(rig.count("SELECT COUNT(*) FROM jobs WHERE state = 'leased' AND lease_owner = 'holder'") == 1);
}

TEST_CASE("a heartbeat renews only its own lease under its lease id", "[broker]") {
  broker::BrokerOptions short_leases;
  short_leases.lease_s = 1.0;
  short_leases.heartbeat_ms = 100;
  short_leases.liveness = 50;
  Rig rig(1, short_leases);
  auto holder = rig.peer(), forger = rig.peer();
  const auto first = lease_to(rig, *holder, "holder");
  const std::string job = first.string_field("job_id");
  // Heartbeats under a made-up lease id, and the right ones from another connection, for 1.5 leases: the
  // lease is not renewed, it expires (one attempt), and the job is leased again.
  std::vector<protocol::Message> to_holder, to_forger;
  for (int beat = 0; beat < 15; ++beat) {
    holder->send(heartbeat("holder", job, "made-up"));
    forger->send(heartbeat("holder", job, first.string_field("lease_id")));
    for (auto& m : rig.pump(*holder, 100ms)) to_holder.push_back(m);
    while (auto m = forger->receive()) to_forger.push_back(*m);
  }
  CHECK(received(to_holder, msg::kCancel));
  REQUIRE(received(to_forger, msg::kError));
  CHECK_FALSE(received(to_forger, msg::kHeartbeat));
  CHECK(rig.store().job(job)->attempts == 1);
  std::optional<protocol::Message> second;
  for (const auto& m : to_holder)
    if (m.type == msg::kLease) second = m;
  REQUIRE(second);
  // Its own heartbeats under the new lease id keep it for as long.
  for (int beat = 0; beat < 15; ++beat) {
    holder->send(heartbeat("holder", job, second->string_field("lease_id")));
    (void)rig.pump(*holder, 100ms);
  }
  CHECK(rig.store().job(job)->attempts == 1);
  CHECK(rig.store().job(job)->state == store::JobState::leased);
}

TEST_CASE("a READY keeps only the jobs really leased to that worker under that lease id", "[broker]") {
  Rig rig(2);
  auto holder = rig.peer(), claimer = rig.peer();
  const auto lease = lease_to(rig, *holder, "holder");
  const std::string job = lease.string_field("job_id");
  const std::string pending = rig.job(0) == job ? rig.job(1) : rig.job(0);
  claimer->send(ready("claimer", 2,
                      {{{"job_id", job}, {"lease_id", lease.string_field("lease_id")}},
                       {{"job_id", pending}, {"lease_id", "made-up"}}}));
  const auto welcome = rig.await(*claimer, msg::kWelcome);
  REQUIRE(welcome);
  CHECK(welcome->array_field("keep").empty());
  CHECK(welcome->string_array_field("drop") == std::vector<std::string>{job, pending});
  CHECK(rig.store().job(job)->lease_owner == "holder");
  CHECK(rig.store().job(job)->attempts == 0);
}

TEST_CASE("a worker restarted under the same id gets its old leases handed back at once, uncharged", "[broker]") {
  Rig rig(1);
  auto before = rig.peer();
  const auto lease = lease_to(rig, *before, "same-id");
  const std::string job = lease.string_field("job_id");
  auto after = rig.peer();  // the new process: nothing held
  after->send(ready("same-id"));
  const auto again = rig.await(*after, msg::kLease);
  REQUIRE(again);
  CHECK(again->string_field("job_id") == job);
  CHECK(again->string_field("lease_id") != lease.string_field("lease_id"));
  CHECK(rig.store().job(job)->attempts == 0);
}

TEST_CASE("lease ids are never reused by a restarted coordinator", "[broker]") {
  Rig rig(1);
  std::string first;
  {
    auto peer = rig.peer();
    first = lease_to(rig, *peer, "w").string_field("lease_id");
  }
  rig.restart();
  auto peer = rig.peer();
  const auto second = lease_to(rig, *peer, "w");  // re-registered holding nothing: handed back and re-leased
  CHECK(second.string_field("lease_id") != first);
  // The old lease id is dead: a FAILED under it changes nothing.
  peer->send(failed("w", second.string_field("job_id"), first));
  CHECK(outcome_of(rig, *peer) == "ignored");
  CHECK(rig.count("SELECT SUM(attempts) FROM jobs") == 0);
}

TEST_CASE("a result is stored only when its spec hashes to its job id, and only once", "[broker]") {
  Rig rig(2);
  auto holder = rig.peer(), forger = rig.peer();
  const auto lease = lease_to(rig, *holder, "holder");
  const std::string job = lease.string_field("job_id");
  const std::size_t i = rig.job(0) == job ? 0 : 1, other = 1 - i;

  nlohmann::json wrong = result_of(rig.spec(other));  // another job's valid result, relabelled
  wrong["job_id"] = job;
  forger->send(result("forger", job, wrong));
  CHECK(outcome_of(rig, *forger) == "rejected");
  nlohmann::json no_spec = result_of(rig.spec(i));
  no_spec.erase("spec");
  forger->send(result("forger", job, no_spec));
  CHECK(outcome_of(rig, *forger) == "rejected");
  CHECK(rig.count("SELECT COUNT(*) FROM results") == 0);
  CHECK(rig.store().job(job)->state == store::JobState::leased);

  // First complete result wins, whoever sends it; the second is a duplicate.
  forger->send(result("forger", job, result_of(rig.spec(i))));
  CHECK(outcome_of(rig, *forger) == "recorded");
  holder->send(result("holder", job, result_of(rig.spec(i))));
  CHECK(outcome_of(rig, *holder) == "duplicate");
  CHECK(rig.count("SELECT COUNT(*) FROM results") == 1);
  CHECK(rig.store().job(job)->state == store::JobState::done);
}

TEST_CASE("lifecycle: a late RESULT completes a failed or cancelled job, a FAILED for a finished one is ignored",
          "[broker]") {
  broker::BrokerOptions one_attempt;
  one_attempt.max_attempts = 1;
  Rig rig(2, one_attempt);
  auto w = rig.peer();
  const auto lease = lease_to(rig, *w, "w", 2);
  const std::string job = lease.string_field("job_id");
  w->send(failed("w", job, lease.string_field("lease_id")));
  CHECK(outcome_of(rig, *w) == "recorded");
  REQUIRE(rig.store().job(job)->state == store::JobState::failed);
  const std::size_t i = rig.job(0) == job ? 0 : 1;
  w->send(result("w", job, result_of(rig.spec(i))));  // e.g. another worker that ran it after all
  CHECK(outcome_of(rig, *w) == "recorded");
  CHECK(rig.store().job(job)->state == store::JobState::done);
  w->send(failed("w", job, lease.string_field("lease_id")));
  CHECK(outcome_of(rig, *w) == "ignored");
  CHECK(rig.store().job(job)->state == store::JobState::done);

  const std::string second = rig.job(1 - i);
  REQUIRE(rig.store().cancel_sweep("b", util::unix_now()));
  REQUIRE(rig.store().job(second)->state == store::JobState::cancelled);
  w->send(failed("w", second, "any"));
  CHECK(outcome_of(rig, *w) == "ignored");
  CHECK(rig.store().job(second)->state == store::JobState::cancelled);
  w->send(result("w", second, result_of(rig.spec(1 - i))));
  CHECK(outcome_of(rig, *w) == "recorded");
  CHECK(rig.store().job(second)->state == store::JobState::done);
  CHECK(rig.count("SELECT COUNT(*) FROM results") == 2);
}

TEST_CASE("an ERROR quotes a bounded part of a bad message", "[broker]") {
  Rig rig(1);
  auto peer = rig.peer();
  const std::string huge(4 << 20, 'x');
  std::string accents;  // two bytes each: a cut in the middle of one would be invalid UTF-8
  for (int i = 0; i < 1000; ++i) accents += "\u00e9";
  for (const nlohmann::json& m : {nlohmann::json{{"v", huge}, {"type", "READY"}},
                                  protocol::make_message(msg::kReady, {{"worker_id", "w"}, {"slots", accents}}),
                                  protocol::make_message(accents),
                                  protocol::make_message(huge),
                                  protocol::make_message(msg::kReady, {{"worker_id", huge}, {"slots", 1}, {"held", {}}}),
                                  protocol::make_message(msg::kFailed, {{"worker_id", "w"}, {"job_id", "j"},
                                                                        {"lease_id", "l"}, {"error_class", huge},
                                                                        {"message", "m"}})}) {
    peer->send(m);
    const auto error = rig.await(*peer, msg::kError);
    REQUIRE(error);
    CHECK(error->body.dump().size() < 2048);
  }
}

TEST_CASE("any frame from a registered worker counts as a sign of life, even a rejected one", "[broker]") {
  broker::BrokerOptions fast;
  fast.heartbeat_ms = 50;
  fast.liveness = 2;
  Rig rig(1, fast);
  auto w = rig.peer(), client = rig.peer();
  lease_to(rig, *w, "w");
  // For 10 liveness windows the worker sends only what gets rejected.
  const auto until = std::chrono::steady_clock::now() + 1s;
  while (std::chrono::steady_clock::now() < until) {
    w->send_raw("not json");
    (void)rig.pump(*w, 30ms);
  }
  client->send(protocol::make_message(msg::kStatus, {{"request_id", "r"}}));
  const auto status = rig.await(*client, msg::kStatusReply);
  REQUIRE(status);
  REQUIRE(status->body["workers"].size() == 1);
  CHECK(status->body["workers"][0]["worker_id"] == "w");
}

TEST_CASE("a big SUBMIT is stored in chunks while heartbeats are answered - a bad one queues nothing", "[broker]") {
  Rig rig(1);
  auto w = rig.peer(), client = rig.peer();
  const auto lease = lease_to(rig, *w, "w");
  nlohmann::json big = {{"name", "big"},
                        {"base", {{"env", {{"name", "dummy"}}}, {"algorithm", {{"name", "dummy"}}}}},
                        {"seeds", 20000},
                        {"grid", nlohmann::json::array({{{"name", "all"}}})}};
  client->send(protocol::make_message(msg::kSubmit, {{"request_id", "s1"}, {"sweep", big}, {"source", "big.json"}}));
  w->send(heartbeat("w", lease.string_field("job_id"), lease.string_field("lease_id")));
  // The heartbeat's answer does not wait for the 20,000 jobs.
  REQUIRE(rig.await(*w, msg::kHeartbeat));
  CHECK(rig.count("SELECT COUNT(*) FROM sweep_jobs m JOIN sweeps s ON s.id = m.sweep WHERE s.name = 'big'") < 20000);
  const auto submitted = rig.await(*client, msg::kSubmitted, 120s);
  REQUIRE(submitted);
  CHECK(submitted->string_field("request_id") == "s1");
  CHECK(submitted->int_field("jobs") == 20000);
  CHECK(submitted->int_field("new_jobs") == 20000);
  CHECK(rig.store().progress("big")->total() == 20000);
  // Submitting it again adds nothing.
  client->send(protocol::make_message(msg::kSubmit, {{"request_id", "s2"}, {"sweep", big}}));
  const auto again = rig.await(*client, msg::kSubmitted, 120s);
  REQUIRE(again);
  CHECK(again->int_field("new_jobs") == 0);
  CHECK(again->int_field("new_memberships") == 0);

  big["name"] = "bad";
  big["base"]["algorithm"]["params"] = {{"sleep_ms", -5}};
  client->send(protocol::make_message(msg::kSubmit, {{"request_id", "s3"}, {"sweep", big}}));
  const auto error = rig.await(*client, msg::kError, 120s);
  REQUIRE(error);
  CHECK(error->string_field("request_id") == "s3");
  CHECK(error->string_field("message").find("sleep_ms") != std::string::npos);
  CHECK_FALSE(rig.store().progress("bad"));

  // A text that is no JSON is refused from the stream's thread; one over the bound at once, naming it (issue 23).
  client->send(protocol::make_message(msg::kSubmit, {{"request_id", "s4"}, {"text", "{ not json"}}));
  const auto unparsable = rig.await(*client, msg::kError, 10s);
  REQUIRE(unparsable);
  CHECK(unparsable->string_field("request_id") == "s4");
  const std::string huge = "{\"name\": \"huge\", \"description\": \"" + std::string(protocol::kMaxSweepTextBytes, 'x') + "\"}";
  client->send(protocol::make_message(msg::kSubmit, {{"request_id", "s5"}, {"text", huge}}));
  const auto too_large = rig.await(*client, msg::kError, 10s);
  REQUIRE(too_large);
  CHECK(too_large->string_field("request_id") == "s5");
  CHECK(too_large->string_field("message").find("/text") != std::string::npos);
  CHECK(too_large->string_field("message").find(std::to_string(protocol::kMaxSweepTextBytes)) != std::string::npos);
  CHECK_FALSE(rig.store().progress("huge"));
}

TEST_CASE("a flood of bad frames logs a few warnings a second and counts the rest", "[broker]") {
  auto ring = std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(1000);
  const auto before = spdlog::default_logger();
  spdlog::set_default_logger(std::make_shared<spdlog::logger>("flood", ring));
  int malformed = 0, counted = 0;
  const auto tally = [&] {
    malformed = counted = 0;
    for (const auto& line : ring->last_formatted()) {
      if (line.find("malformed message") != std::string::npos) ++malformed;
      const auto at = line.find(" more rejected message(s) not logged");
      if (at != std::string::npos) counted += std::stoi(line.substr(line.rfind(' ', at - 1) + 1));
    }
    return malformed + counted;
  };
  const auto start = std::chrono::steady_clock::now();
  {
    Rig rig(1);
    auto flooder = rig.peer();
    for (int i = 0; i < 100; ++i) flooder->send_raw("not json " + std::to_string(i));
    // Every frame answered, and the count of the last window logged (a second later, or more on a loaded machine).
    for (int k = 0; k < 20 && tally() < 100; ++k) rig.pump(*flooder, 250ms);
  }
  spdlog::set_default_logger(before);
  const auto windows = std::chrono::duration_cast<std::chrono::seconds>(std::chrono::steady_clock::now() - start).count() + 1;
  // A few lines a window (one window, or more on a loaded machine), and every other frame counted.
  CHECK(malformed >= broker::kRejectionLogsPerSecond);
  CHECK(malformed <= windows * broker::kRejectionLogsPerSecond);
  CHECK(malformed < 100 / 2);
  CHECK(tally() == 100);
}

TEST_CASE("READYs under made-up ids stop registering at max_workers, and a known worker still re-registers", "[broker]") {
  broker::BrokerOptions o;
  o.max_workers = 2;
  Rig rig(5, o);
  auto a = rig.peer(), b = rig.peer(), c = rig.peer();
  a->send(ready("a"));
  REQUIRE(rig.await(*a, msg::kWelcome));
  b->send(ready("b"));
  REQUIRE(rig.await(*b, msg::kWelcome));
  c->send(ready("c"));
  const auto refused = rig.await(*c, msg::kError);
  REQUIRE(refused);
  CHECK_THAT(refused->string_field("message"), Catch::Contains("maximum of 2 workers"));
  CHECK(rig.count("SELECT COUNT(*) FROM workers") == 2);
  a->send(ready("a"));  // a restart under the same id is not a new worker
  CHECK(rig.await(*a, msg::kWelcome));
}

// PROTOCOL.md 3.7: the lease holder's reported checkpoint is kept, offered with the job's next lease and forgotten
// with its result; anyone else's, or a malformed one, changes nothing.
TEST_CASE("a job leased again comes with its holder's last checkpoint, and a forged or malformed one is not kept",
          "[broker]") {
  Rig rig(1);
  auto holder = rig.peer(), forger = rig.peer();
  const auto lease = lease_to(rig, *holder, "holder");
  const std::string job = lease.string_field("job_id"), lease_id = lease.string_field("lease_id");
  CHECK_FALSE(lease.body.contains("checkpoint"));
  const auto with_checkpoint = [&](const std::string& worker, const std::string& id, nlohmann::json checkpoint) {
    nlohmann::json m = heartbeat(worker, job, id);
    m["jobs"][0]["checkpoint"] = std::move(checkpoint);
    return m;
  };
  const nlohmann::json good = {{"episode", 20}, {"path", "/ck/" + job + ".state"}, {"bytes", 1234}};
  holder->send(with_checkpoint("holder", lease_id, good));
  REQUIRE(rig.await(*holder, msg::kHeartbeat));
  REQUIRE(rig.store().checkpoint_of(job).has_value());
  CHECK(rig.store().checkpoint_of(job)->episode == 20);

  // Malformed: the whole heartbeat is rejected and the checkpoint stays.
  for (const nlohmann::json& bad : {nlohmann::json{{"episode", 0}, {"path", "/x.state"}, {"bytes", 1}},
                                    nlohmann::json{{"episode", 30}, {"path", ""}, {"bytes", 1}},
                                    nlohmann::json{{"episode", 30}, {"path", std::string(5000, 'a')}, {"bytes", 1}},
                                    nlohmann::json{{"episode", 30}, {"path", "/x.state"}, {"bytes", -1}},
                                    nlohmann::json{{"episode", "30"}, {"path", "/x.state"}, {"bytes", 1}},
                                    nlohmann::json::array({1, 2})}) {
    INFO(bad.dump().substr(0, 100));
    holder->send(with_checkpoint("holder", lease_id, bad));
    CHECK(rig.await(*holder, msg::kError));
  }
  // Forged: the holder's ids from another connection, or another lease id.
  forger->send(with_checkpoint("holder", lease_id, {{"episode", 35}, {"path", "/evil/" + job + ".state"}, {"bytes", 1}}));
  rig.pump(*forger);
  holder->send(with_checkpoint("holder", lease_id + "0", {{"episode", 36}, {"path", "/evil.state"}, {"bytes", 1}}));
  rig.pump(*holder);
  CHECK(rig.store().checkpoint_of(job)->path == "/ck/" + job + ".state");
  CHECK(rig.store().checkpoint_of(job)->episode == 20);

  holder->send(handback("holder", job));
  rig.pump(*holder);
  auto next = rig.peer();
  const auto again = lease_to(rig, *next, "next");
  REQUIRE(again.body.contains("checkpoint"));
  CHECK(again.body["checkpoint"]["episode"] == 20);
  CHECK(again.body["checkpoint"]["path"] == "/ck/" + job + ".state");
  CHECK(again.body["checkpoint"]["worker_id"] == "holder");
  next->send(result("next", job, result_of(rig.spec(0))));
  CHECK(outcome_of(rig, *next) == "recorded");
  CHECK_FALSE(rig.store().checkpoint_of(job).has_value());
}

// --- issue 23: results that cannot lie ------------------------------------------------------------------------

namespace {
// The ACK of a RESULT: its outcome and reason.
std::pair<std::string, std::string> answer_of(Rig& rig, Peer& peer) {
  const auto ack = rig.await(peer, msg::kAck);
  if (!ack) return {"no ACK", ""};
  return {ack->string_field("outcome"), ack->body.value("reason", "")};
}
}  // namespace

TEST_CASE("a RESULT inconsistent with its job's spec is rejected naming the field, and its lease stays: nothing is "
          "charged or stored", "[broker][results]") {
  Rig rig(1, {}, 5);  // 5 learning episodes, 1 test each
  auto holder = rig.peer();
  const auto lease = lease_to(rig, *holder, "holder");
  const std::string job = lease.string_field("job_id"), lease_id = lease.string_field("lease_id");
  const protocol::JobResult good = run_result(rig.spec(0));
  REQUIRE(good.learning.size() == 5);
  using Mutation = std::function<void(protocol::JobResult&)>;
  const std::vector<std::tuple<std::string, std::string, Mutation>> cases = {
      {"no curve rows", "/result/learning/episode", [](auto& r) { r.learning.clear(); r.tests.clear(); }},
      {"one curve row", "/result/learning/episode", [](auto& r) { r.learning.resize(1); r.tests.resize(1); }},
      {"50 curve rows", "/result/learning/episode",
       [](auto& r) { while (r.learning.size() < 50) r.learning.push_back(r.learning.back()); }},
      {"a repeated (episode, test index) pair", "/result/tests/index/3",
       [](auto& r) { r.tests[3] = r.tests[2]; }},
      {"episodes from 1", "/result/learning/episode/0",
       [](auto& r) { for (auto& l : r.learning) ++l.episode; for (auto& t : r.tests) ++t.episode; }},
      {"a gap", "/result/learning/episode/2", [](auto& r) { r.learning[2].episode = 3; }},
      {"a missing test row", "/result/tests/episode", [](auto& r) { r.tests.erase(r.tests.begin() + 1); }},
      {"a non-finite return of a completed run", "/result/learning/return/2",
       [](auto& r) { r.learning[2].return_ = std::numeric_limits<double>::quiet_NaN(); }},
      {"a divergence at episode 1000 of a 5-episode job", "/result/divergence/episode",
       [](auto& r) { r.status = protocol::JobStatus::diverged; r.diverged_episode = 1000; r.diverged_reason = "x"; }},
      {"an actor of 1 parameter", "/result/final_actor/parameters", [](auto& r) { r.final_actor.parameters = {0.5}; }},
      {"a 1 MB build id", "/result/build_id", [](auto& r) { r.build_id = std::string(1 << 20, 'b'); }},
      {"a long divergence reason", "/result/divergence/reason",
       [](auto& r) {
         r.status = protocol::JobStatus::diverged;
         r.diverged_episode = 4;
         r.diverged_reason = std::string(protocol::kMaxDivergedReasonChars + 1, 'r');
       }},
      {"a transfer without a plan", "/result/transfers/0", [](auto& r) { r.transfers.push_back({2, 1}); }},
  };
  for (const auto& [what, field, mutate] : cases) {
    INFO(what);
    protocol::JobResult bad = good;
    mutate(bad);
    holder->send(result("holder", job, protocol::to_json(bad), lease_id));
    const auto [outcome, reason] = answer_of(rig, *holder);
    CHECK(outcome == "rejected");
    CHECK(reason.find(field) != std::string::npos);
    CHECK(reason.size() < 2000);  // bounded, even for the 1 MB build id
  }
  CHECK(rig.count("SELECT COUNT(*) FROM results") == 0);
  CHECK(rig.count("SELECT COUNT(*) FROM curves") == 0);
  CHECK(rig.store().job(job)->state == store::JobState::leased);
  CHECK(rig.store().job(job)->lease_owner == "holder");
  CHECK(rig.count("SELECT SUM(attempts) FROM jobs") == 0);
  // A divergence within the budget is a valid result, and so is the untouched one.
  holder->send(result("holder", job, protocol::to_json(good), lease_id));
  CHECK(answer_of(rig, *holder).first == "recorded");
  CHECK(rig.count("SELECT COUNT(*) FROM curves") == 5);
}

TEST_CASE("a result that a store constraint refuses is an answer, not an exit", "[broker][results]") {
  Rig rig(1);
  protocol::JobResult r = run_result(rig.spec(0));
  r.tests.push_back(r.tests.back());  // the same (episode, test index) twice: the UNIQUE key of curves
  CHECK_THROWS_AS(rig.store().record_result(r, util::unix_now()), store::ConstraintError);
  CHECK(rig.count("SELECT COUNT(*) FROM results") == 0);  // the savepoint rolled back
  auto w = rig.peer();
  const auto lease = lease_to(rig, *w, "w");
  w->send(result("w", rig.job(0), protocol::to_json(r), lease.string_field("lease_id")));
  CHECK(answer_of(rig, *w).first == "rejected");
  w->send(result("w", rig.job(0), result_of(rig.spec(0)), lease.string_field("lease_id")));  // still serving
  CHECK(answer_of(rig, *w).first == "recorded");
}

namespace {
// A job leased to "former", handed back (as when its lease expired) and leased again to "current"; the former
// holder's RESULT then stored. `i` is the job's index in the rig, the other job still pending.
struct Superseded {
  std::unique_ptr<Peer> former, current;
  protocol::Message first, second;
  std::string job;
  std::size_t i = 0;
};
Superseded supersede(Rig& rig) {
  Superseded s{rig.peer(), rig.peer(), {}, {}, "", 0};
  s.first = lease_to(rig, *s.former, "former");
  s.job = s.first.string_field("job_id");
  s.former->send(handback("former", s.job));
  rig.pump(*s.former);
  s.second = lease_to(rig, *s.current, "current");
  REQUIRE(s.second.string_field("job_id") == s.job);
  s.i = rig.job(0) == s.job ? 0 : 1;
  s.former->send(result("former", s.job, result_of(rig.spec(s.i)), s.first.string_field("lease_id")));
  CHECK(outcome_of(rig, *s.former) == "recorded");
  return s;
}
}  // namespace

TEST_CASE("a late RESULT from a former holder is stored but leaves the current holder's lease and slot to it",
          "[broker][results]") {
  Rig rig(2);
  auto [former, current, first, second, job, i] = supersede(rig);
  // The current holder is told to stop; its one slot is still its own: no second lease while it runs the job.
  const auto told = rig.pump(*current, 500ms);
  const auto cancel = first_of(told, msg::kCancel);
  REQUIRE(cancel);
  CHECK(cancel->body["job_ids"] == nlohmann::json::array({job}));
  CHECK_FALSE(received(told, msg::kLease));
  // Its own heartbeat without the job frees the slot: it gets the other job, and is not draining.
  current->send(protocol::make_message(msg::kHeartbeat, {{"worker_id", "current"}, {"jobs", nlohmann::json::array()}}));
  const auto next = rig.await(*current, msg::kLease);
  REQUIRE(next);
  CHECK(next->string_field("job_id") == rig.job(1 - i));
  CHECK(rig.count("SELECT COUNT(*) FROM results") == 1);
}

TEST_CASE("the holder of a superseded lease that finishes anyway frees its slot with its own duplicate RESULT",
          "[broker][results]") {
  Rig rig(2);
  auto [former, current, first, second, job, i] = supersede(rig);
  current->send(result("current", job, result_of(rig.spec(i)), second.string_field("lease_id")));
  CHECK(outcome_of(rig, *current) == "duplicate");
  const auto next = rig.await(*current, msg::kLease);
  REQUIRE(next);
  CHECK(next->string_field("job_id") == rig.job(1 - i));
}

TEST_CASE("a HANDBACK of jobs the sender does not hold changes nothing: it is still leased work", "[broker][results]") {
  Rig rig(2);
  auto holder = rig.peer(), other = rig.peer();
  const auto lease = lease_to(rig, *holder, "holder");
  const std::string job = lease.string_field("job_id");
  const auto own = lease_to(rig, *other, "other", 2);  // the second job; one slot left free
  other->send(handback("other", job));
  CHECK(outcome_of(rig, *other) == "ignored");
  // The holder hands its job back: the other worker, still accepting, gets it in its free slot.
  holder->send(handback("holder", job));
  const auto again = rig.await(*other, msg::kLease);
  REQUIRE(again);
  CHECK(again->string_field("job_id") == job);
  CHECK(own.string_field("job_id") != job);
}

TEST_CASE("STATUS is counted off the broker's thread, fresh, one at a time per client, and a READY's info is bounded",
          "[broker][results]") {
  Rig rig(3);
  auto w = rig.peer(), client = rig.peer();
  const auto lease = lease_to(rig, *w, "w");
  client->send(protocol::make_message(msg::kStatus, {{"request_id", "r1"}}));
  client->send(protocol::make_message(msg::kStatus, {{"request_id", "r2"}}));  // while r1 waits
  const auto answers = rig.pump(*client, 1500ms);
  const auto reply = first_of(answers, msg::kStatusReply);
  REQUIRE(reply);
  CHECK(reply->string_field("request_id") == "r1");
  // The count was made after the STATUS arrived: the lease granted before it shows.
  REQUIRE(reply->body["sweeps"].size() == 1);
  CHECK(reply->body["sweeps"][0]["running"] == 1);
  CHECK(reply->body["sweeps"][0]["pending"] == 2);
  const auto refused = first_of(answers, msg::kError);
  REQUIRE(refused);
  CHECK(refused->string_field("request_id") == "r2");
  CHECK(refused->string_field("message").find("one STATUS at a time") != std::string::npos);
  // After its answer the client may ask again; the heartbeats were answered meanwhile.
  w->send(heartbeat("w", lease.string_field("job_id"), lease.string_field("lease_id")));
  CHECK(rig.await(*w, msg::kHeartbeat));
  client->send(protocol::make_message(msg::kStatus, {{"request_id", "r3"}, {"sweep", "b"}}));
  const auto again = rig.await(*client, msg::kStatusReply);
  REQUIRE(again);
  CHECK(again->string_field("request_id") == "r3");

  nlohmann::json big = ready("big");
  big["info"] = {{"host", std::string(protocol::kMaxWorkerInfoBytes, 'h')}};
  auto fake = rig.peer();
  fake->send(big);
  const auto error = rig.await(*fake, msg::kError);
  REQUIRE(error);
  CHECK(error->string_field("message").find("/info") != std::string::npos);
  CHECK_FALSE(rig.store().job(rig.job(1))->lease_owner == std::optional<std::string>("big"));
}

TEST_CASE("messages missing what PROTOCOL.md requires are ERRORs naming the field, and a BYE must follow a READY",
          "[broker][results]") {
  Rig rig(1);
  auto w = rig.peer();
  const auto lease = lease_to(rig, *w, "w");
  const std::string job = lease.string_field("job_id"), lease_id = lease.string_field("lease_id");
  const auto error_of = [&](Peer& p, nlohmann::json m) {
    p.send(m);
    const auto e = rig.await(p, msg::kError);
    return e ? e->string_field("message") : std::string("no ERROR");
  };
  nlohmann::json no_build = ready("other");
  no_build.erase("build_id");
  auto other = rig.peer();
  CHECK(error_of(*other, no_build).find("build_id") != std::string::npos);
  nlohmann::json no_lease = result("w", job, result_of(rig.spec(0)));
  no_lease.erase("lease_id");
  CHECK(error_of(*w, no_lease).find("lease_id") != std::string::npos);
  nlohmann::json bad_entry = heartbeat("w", job, lease_id);
  bad_entry["jobs"][0]["episode"] = "three";
  CHECK(error_of(*w, bad_entry).find("/jobs/episode") != std::string::npos);
  nlohmann::json no_lease_entry = heartbeat("w", job, lease_id);
  no_lease_entry["jobs"][0].erase("lease_id");
  CHECK(error_of(*w, no_lease_entry).find("/jobs/lease_id") != std::string::npos);
  CHECK(rig.count("SELECT COUNT(*) FROM results") == 0);
  CHECK(error_of(*other, protocol::make_message(msg::kBye, {{"worker_id", "stranger"}})).find("send READY first") !=
        std::string::npos);
  auto client = rig.peer();
  const std::string retry = error_of(
      *client, protocol::make_message(msg::kRetrySweep, {{"request_id", "r"}, {"sweep", "b"}, {"diverged", "yes"}}));
  CHECK(retry.find("/diverged") != std::string::npos);
  // The well-formed ones still work.
  w->send(heartbeat("w", job, lease_id));
  CHECK(rig.await(*w, msg::kHeartbeat));
}

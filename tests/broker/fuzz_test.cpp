// A bounded fuzz run against a real `sprout serve` while a real worker runs a small dummy sweep (issue 11): random
// bytes, mutated and truncated messages, wrong field types, huge and deeply nested JSON, multipart frames, and
// forged worker and lease ids (the real worker's, read from the database) from other connections, some from a
// peer that never reads its replies; and (issue 23) RESULTs of the real jobs inconsistent with their specs
// (repeated and out-of-order curve rows, wrong counts, divergences past the budget), STATUS floods and READYs
// with too much info. The coordinator must stay up, answer STATUS throughout, keep its memory
// bounded, and the sweep must complete with every job stored once and no attempt charged.
//
// What is left out on purpose: a valid READY (any peer may register and be leased jobs; an unread lease then
// expires and is charged, as it should be), and valid client commands that change the sweep (CANCEL_SWEEP,
// RETRY_SWEEP, DRAIN_WORKER of the real worker), which are legitimate requests, not forgeries.
#include <catch2/catch.hpp>

#include <random>

#include <zmq.hpp>

#include "fixtures/cli_fixture.hpp"
#include "sprout/channel/channel.hpp"
#include "sprout/protocol/job_json.hpp"
#include "sprout/protocol/messages.hpp"
#include "sprout/protocol/result_json.hpp"
#include "fixtures/store_fixture.hpp"

using namespace sprout::cluster_test;
namespace msg = sprout::protocol::msg;
using json = nlohmann::json;

namespace {

constexpr auto kFuzzTime = 30s;
constexpr std::int64_t kMaxRssKb = 200 * 1024;  // the issue saw 469 MB from forty 8 MiB frames

std::int64_t rss_kb(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(in, line);)
    if (line.rfind("VmRSS:", 0) == 0) return std::stoll(line.substr(6));
  return -1;
}

// The real worker's leases, as (job id, lease id), read from the database; `specs` gets their spec texts.
std::vector<std::pair<std::string, std::string>> real_leases(const Cluster& c, std::map<std::string, std::string>& specs) {
  auto store = sprout::store::Store::open_read_only(c.db());
  auto q = store.database().query(
      "SELECT id, lease_id, spec FROM jobs WHERE state = 'leased' AND lease_id IS NOT NULL");
  std::vector<std::pair<std::string, std::string>> out;
  while (q->step()) {
    out.emplace_back(q->column_text(0), q->column_text(1));
    specs[q->column_text(0)] = q->column_text(2);
  }
  return out;
}

// Invalid UTF-8 in a generated string is sent as U+FFFD here; raw bytes reach the coordinator through
// random_bytes and byte mutations.
std::string text(const json& j) { return j.dump(-1, ' ', false, json::error_handler_t::replace); }

class Fuzzer {
 public:
  explicit Fuzzer(std::uint32_t seed) : rng_(seed) {}

  std::size_t below(std::size_t n) { return std::uniform_int_distribution<std::size_t>(0, n - 1)(rng_); }
  bool chance(double p) { return std::uniform_real_distribution<double>(0, 1)(rng_) < p; }

  std::string random_bytes(std::size_t max) {
    std::string s(below(max + 1), '\0');
    for (auto& ch : s) ch = static_cast<char>(below(256));
    return s;
  }

  json random_value(int depth = 0) {
    switch (below(depth > 2 ? 5 : 7)) {
      case 0: return nullptr;
      case 1: return chance(0.5);
      case 2: return static_cast<std::int64_t>(rng_()) - (1ll << 31);
      case 3: return std::uniform_real_distribution<double>(-1e300, 1e300)(rng_);
      case 4: return random_bytes(16);
      case 5: {
        json a = json::array();
        for (std::size_t i = below(4); i-- > 0;) a.push_back(random_value(depth + 1));
        return a;
      }
      default: {
        json o = json::object();
        for (std::size_t i = below(4); i-- > 0;) o["k" + std::to_string(below(10))] = random_value(depth + 1);
        return o;
      }
    }
  }

  // A RESULT of a leased job with its real spec, and so its id, that is inconsistent with that spec (issue 23):
  // curve rows repeated, out of order, too many or too few, a divergence past the budget, a stage the job has no
  // plan for, an actor of another size, or a build id past its bound. Each is checked to be one the coordinator
  // must refuse, so that none may be stored.
  json inconsistent_result(const std::string& job_id, const std::string& spec_text) {
    sprout::protocol::JobResult r = sprout::testing::make_result(job_id, 5);
    r.spec = sprout::protocol::parse_job_spec(json::parse(spec_text), "fuzz");
    switch (below(6)) {
      case 0: r.tests.push_back(r.tests[below(r.tests.size())]); break;      // a repeated (episode, index)
      case 1: std::swap(r.learning[0], r.learning[1 + below(4)]); break;     // out of order
      case 2: r.learning.resize(below(5)); break;                            // too few rows
      case 3: r.status = sprout::protocol::JobStatus::diverged, r.diverged_episode = 1000; break;
      case 4: r.build_id = std::string(300 + below(1 << 16), 'b'); break;
      default: break;  // as made: a transfer and stage 1 in a job without a plan, an actor of 3 parameters
    }
    try {
      sprout::protocol::check_result_against_spec(r, *r.spec);
      FAIL("the fuzzer made a valid result");
    } catch (const sprout::util::InputError&) {
    }
    return sprout::protocol::to_json(r);
  }

  // A message of a worker or client type, with the real worker's ids when `leases` offers some.
  json message(const std::vector<std::pair<std::string, std::string>>& leases,
               const std::map<std::string, std::string>& specs) {
    const auto lease = leases.empty() ? std::pair<std::string, std::string>{"job", "lease"} : leases[below(leases.size())];
    const std::string worker = chance(0.7) ? "real" : "ghost-" + std::to_string(below(5));
    const std::string lease_id = chance(0.6) ? lease.second : lease.second + std::to_string(below(10));
    switch (below(11)) {
      case 9:
        if (const auto spec = specs.find(lease.first); spec != specs.end())
          return sprout::protocol::make_message(msg::kResult, {{"worker_id", worker}, {"job_id", lease.first},
                                                               {"lease_id", lease_id},
                                                               {"result", inconsistent_result(lease.first, spec->second)}});
        [[fallthrough]];
      case 10: {  // a READY with more info than the bound: registers nothing
        json r = sprout::protocol::make_message(msg::kReady, {{"worker_id", worker}, {"build_id", "f"}, {"slots", 1},
                                                              {"held", json::array()},
                                                              {"info", {{"host", std::string(5000, 'i')}}}});
        return r;
      }
      case 0: return sprout::protocol::make_message(msg::kFailed, {{"worker_id", worker}, {"job_id", lease.first},
                                                                   {"lease_id", lease_id}, {"error_class", "runtime"},
                                                                   {"message", "forged"}});
      case 1: return sprout::protocol::make_message(msg::kHandback, {{"worker_id", worker}, {"job_ids", {lease.first}}});
      case 2: return sprout::protocol::make_message(
          msg::kHeartbeat, {{"worker_id", worker}, {"jobs", {{{"job_id", lease.first}, {"lease_id", lease_id}}}}});
      case 3: return sprout::protocol::make_message(msg::kResult, {{"worker_id", worker}, {"job_id", lease.first},
                                                                   {"lease_id", lease_id}, {"result", random_value()}});
      case 4: return sprout::protocol::make_message(msg::kBye, {{"worker_id", worker}});
      case 5: return sprout::protocol::make_message(msg::kStatus, {{"request_id", "f"}});
      case 6: return sprout::protocol::make_message(msg::kSubmit, {{"request_id", "f"}, {"sweep", random_value()}});
      case 7: return sprout::protocol::make_message(msg::kCancelSweep, {{"request_id", "f"}, {"sweep", "not-a-sweep"}});
      default: {  // a READY whose slots are wrong (and mutations never touch them): it must register nothing
        json r = sprout::protocol::make_message(msg::kReady, {{"worker_id", worker}, {"build_id", "f"},
                                                              {"slots", chance(0.5) ? json("wrong") : json(-1)},
                                                              {"held", json::array()}, {"info", json::object()}});
        const char* broken[] = {"held", "info", "worker_id"};
        if (chance(0.5)) r[broken[below(3)]] = chance(0.5) ? json("wrong") : json(-1);
        return r;
      }
    }
  }

  // Changes a few bytes, cuts the text short, or swaps a field's value for one of another type.
  std::string mutate(json m) {
    if (chance(0.3) && m.is_object() && !m.empty()) {
      auto it = m.begin();
      std::advance(it, static_cast<std::ptrdiff_t>(below(m.size())));
      // Mutations never turn one type into another, nor a READY into a valid one (its slots, or its info past
      // the bound, stay as made).
      if (it.key() != "type" && it.key() != "slots" && it.key() != "info") *it = random_value();
      return text(m);
    }
    std::string out = text(m);
    if (chance(0.4)) return out.substr(0, below(out.size()));
    const auto protected_at = [&](std::size_t at) {
      for (const char* key : {"\"type\"", "\"slots\""}) {
        const std::size_t k = out.find(key);
        if (k != std::string::npos && at >= k && at < k + 20) return true;
      }
      return false;
    };
    for (std::size_t n = 1 + below(3); n-- > 0 && !out.empty();) {
      const std::size_t at = below(out.size());
      if (!protected_at(at)) out[at] = static_cast<char>(below(256));
    }
    return out;
  }

  static std::string deep(std::size_t levels) { return "{\"v\":1,\"type\":\"READY\",\"info\":" + std::string(levels, '[') + std::string(levels, ']') + "}"; }

 private:
  std::mt19937 rng_;
};

}  // namespace

TEST_CASE("fuzz: the coordinator survives random, mutated, huge, deep and forged messages during a real sweep",
          "[cluster][fuzz]") {
  Cluster c;
  c.submit(dummy_sweep("fuzzed", 40, 60));  // 40 jobs of 5 episodes x 60 ms
  c.start_coordinator();
  REQUIRE_FALSE(c.endpoint().empty());
  const pid_t coordinator = c.coordinator().pid();
  const std::int64_t rss_start = rss_kb(coordinator);
  c.start_worker("real", 2);

  zmq::context_t context(1);
  std::vector<std::unique_ptr<zmq::socket_t>> peers;
  for (int i = 0; i < 4; ++i) {
    peers.push_back(std::make_unique<zmq::socket_t>(context, zmq::socket_type::dealer));
    peers.back()->set(zmq::sockopt::linger, 0);
    peers.back()->connect(c.endpoint());
  }
  zmq::socket_t& deaf = *peers.back();  // never reads its replies
  const std::uint32_t seed = 20261217;
  Fuzzer f(seed);
  std::map<std::string, int> sent;
  std::int64_t rss_max = rss_start, statuses = 0, status_failures = 0;
  std::vector<std::pair<std::string, std::string>> leases;
  std::map<std::string, std::string> specs;
  const auto send = [&](zmq::socket_t& s, const std::string& frame, const char* kind) {
    (void)s.send(zmq::buffer(frame), zmq::send_flags::dontwait);
    ++sent[kind];
  };
  const auto start = std::chrono::steady_clock::now();
  auto next_check = start;
  while (std::chrono::steady_clock::now() - start < kFuzzTime) {
    for (int burst = 0; burst < 20; ++burst) {
      zmq::socket_t& s = *peers[f.below(peers.size())];
      switch (f.below(10)) {
        case 0: send(s, f.random_bytes(2048), "random bytes"); break;
        case 1: case 2: case 3: send(s, f.mutate(f.message(leases, specs)), "mutated or truncated"); break;
        case 4: case 5: send(s, text(f.message(leases, specs)), "forged or wrong-type, well-formed"); break;
        case 6:
          if (f.chance(0.2)) {  // a STATUS flood from one peer: one is answered at a time, the rest refused
            for (int k = 0; k < 50; ++k) send(s, text(sprout::protocol::make_message(msg::kStatus, {{"request_id", "f"}})), "STATUS flood");
          } else {
            send(s, text(f.message(leases, specs)), "forged or wrong-type, well-formed");
          }
          break;
        case 7: {
          (void)s.send(zmq::buffer(std::string("two")), zmq::send_flags::sndmore | zmq::send_flags::dontwait);
          send(s, "frames", "multipart");
          break;
        }
        case 8: send(s, Fuzzer::deep(f.chance(0.5) ? 100000 : 65), "deeply nested"); break;
        default: {
          if (sent["8 MiB"] < 40 && f.chance(0.05)) {  // a huge value, from the peer that does not read
            json r = sprout::protocol::make_message(msg::kReady, {{"worker_id", std::string(8u << 20, 'x')}});
            send(deaf, text(r), "8 MiB");
          } else {
            send(s, text(json{{"v", 1}, {"type", f.random_bytes(12)}, {"request_id", "f"}}), "unknown type");
          }
        }
      }
    }
    // Drain the replies of the peers that read.
    for (std::size_t i = 0; i + 1 < peers.size(); ++i) {
      zmq::message_t part;
      while (peers[i]->recv(part, zmq::recv_flags::dontwait)) {
      }
    }
    if (std::chrono::steady_clock::now() >= next_check) {
      next_check += 1s;
      leases = real_leases(c, specs);
      rss_max = std::max(rss_max, rss_kb(coordinator));
      const auto reply = sprout::channel::request(context, c.endpoint(), sprout::protocol::make_message(msg::kStatus), 10s);
      ++statuses;
      if (!reply || reply->type != msg::kStatusReply) ++status_failures;
    }
    std::this_thread::sleep_for(10ms);
  }
  send(*peers[0], std::string(65u << 20, 'x'), "over 64 MiB");

  std::int64_t total = 0;
  for (const auto& [kind, n] : sent) {
    UNSCOPED_INFO(kind << ": " << n);
    total += n;
  }
  UNSCOPED_INFO("seed " << seed << ", " << total << " messages; RSS " << rss_start << " kB at start, " << rss_max
                        << " kB at most; " << statuses << " STATUS asked, " << status_failures << " unanswered");
  CHECK(c.coordinator().wait_exit(0ms) == -1);  // still running
  CHECK(status_failures == 0);
  CHECK(rss_max < kMaxRssKb);
  REQUIRE(eventually([&] { return c.finished("fuzzed"); }, 60s));
  CHECK(c.count("SELECT COUNT(*) FROM results") == 40);
  CHECK(c.count("SELECT COUNT(DISTINCT job) FROM results") == 40);
  CHECK(c.count("SELECT COUNT(*) FROM curves") == 40 * 5);
  CHECK(c.count("SELECT COUNT(*) FROM jobs WHERE state = 'done'") == 40);
  {
    auto store = sprout::store::Store::open_read_only(c.db());
    auto q = store.database().query("SELECT id, attempts, last_error_class, last_error FROM jobs WHERE attempts > 0");
    while (q->step())
      UNSCOPED_INFO("charged: " << q->column_text(0) << " x" << q->column_int(1) << " " << q->column_text(2) << ": "
                                << q->column_text(3));
  }
  CHECK(c.count("SELECT SUM(attempts) FROM jobs") == 0);  // no forged FAILED, HANDBACK or heartbeat charged one
  const Output status = cli(c, {"status", "-c", c.endpoint(), "--json"});
  CHECK(status.code == 0);
  WARN("fuzz: " << total << " messages in " << std::chrono::duration_cast<std::chrono::seconds>(kFuzzTime).count()
                << " s, coordinator RSS " << rss_start << " -> max " << rss_max << " kB, " << statuses
                << " STATUS answered");
}

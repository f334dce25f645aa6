// bench_coordinator: the coordinator (Broker over a real SQLite WAL file in the temp directory) under simulated
// workers speaking PROTOCOL.md section 3 over TCP on the loopback. The Broker runs in its own forked process;
// simulated workers are DEALER sockets in this process or in forked children.
//   jobs_per_s          no-op dummy jobs, each LEASE answered at once with a RESULT (1 learning episode), by
//                       `sim_workers` workers of 1 slot: jobs / (last ACK - first LEASE)
//   dispatch_p50_ms     per job, a worker's RESULT for its previous job (or its READY) to its next LEASE
//   dispatch_p99_ms
//   workers_held        of `hold_workers` DEALER connections (spread over forked children, 1,000 sockets each),
//                       each sending READY, then HEARTBEAT at the interval the coordinator gives (1 s, longer
//                       for many workers: BrokerOptions::max_heartbeats_per_s, SPROUT_BENCH_HEARTBEATS_PER_S,
//                       0 for a fixed 1 s) listing the job it was leased: the workers the coordinator still
//                       lists as live (STATUS) after the measurement window (at least 10 s and 3 intervals);
//                       hold_heartbeat_ms is the longest interval they were given
//   heartbeat_cpu_pct   the coordinator process's CPU (utime + stime of every thread, /proc/PID/stat) over that
//                       window, in percent of one core
//   requeue_s           lease 5 s, heartbeat 1 s: a worker holding the only job stops heartbeating; from its last
//                       heartbeat to the job's LEASE to another waiting worker
//   restart_s           100,000 jobs (1,000 of them leased) in the file: Store::open + Broker construction (with
//                       grace_all_leases) until a READY gets its WELCOME
//   submit_s            a SUBMIT of `submit_jobs` dummy jobs over the wire, until SUBMITTED, while a worker
//                       heartbeats every 50 ms: heartbeat_gap_max_ms is the longest wait for a heartbeat's answer,
//                       submit_peak_rss_mb the coordinator's peak resident set
//   dashboard_*         the same with the web dashboard in the coordinator process (issue 13):
//                       heartbeat_cpu_pct with one Chromium page open on the workers page of the `hold_workers`
//                       workers (refreshed every 2 s), and jobs_per_s and dispatch latency while two HTTP clients
//                       request the dashboard's pages back to back (dashboard_requests of them), the figure and
//                       configurations re-aggregating as results arrive
//   status_flood_*      issue 23: `status_jobs` jobs in the file, 20 workers heartbeating every 500 ms under 10 s
//                       leases while 20 clients send STATUS back to back for 20 s: the heartbeat answers' p99 and
//                       max latency, and the attempts charged (an expired lease)
//   amplification_peak_rss_mb  20 workers with the largest info READY admits and a client sending 100 STATUS it
//                       never reads: the coordinator's peak resident set
//   live_*              `live_jobs` running jobs (20 workers of 500 slots) each in 300 HEARTBEATs of growing
//                       episode: the coordinator's resident set growth over them and its CPU per heartbeat entry,
//                       with a LiveBoard (the dashboard's: every lease keeps its live curve, at most 257 points)
//                       and without one (live_no_board_*: none kept)
// Prints one JSON object. Usage: bench_coordinator [jobs (20000)] [hold_workers (1000)] [sim_workers (4)]
//                                                  [submit_jobs (200000)] [status_jobs (1000000)] [live_jobs (10000)]
#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zmq.hpp>

// Eigen (through the runner) before httplib: <resolv.h> defines _res, a name in Eigen's headers.
#include "sprout/runner/runner.hpp"

#include <httplib.h>

#include "dashboard/browser_fixture.hpp"
#include "sprout/broker/broker.hpp"
#include "sprout/dashboard/api.hpp"
#include "sprout/dashboard/server.hpp"
#include "sprout/channel/channel.hpp"
#include "sprout/protocol/job_json.hpp"
#include "sprout/protocol/messages.hpp"
#include "sprout/protocol/result_json.hpp"
#include "sprout/status/status.hpp"
#include "sprout/store/store.hpp"
#include "sprout/sweep/sweep.hpp"
#include "sprout/util/build_info.hpp"
#include "sprout/util/clock.hpp"
#include "sprout/util/log.hpp"

using namespace sprout;
using Clock = std::chrono::steady_clock;  // CLOCK_MONOTONIC: comparable across the forked processes
namespace msg = protocol::msg;

namespace {

constexpr int kSocketsPerChild = 1000;  // few children: the simulation must not starve the coordinator
constexpr int kRestartJobs = 100000;
constexpr int kRestartLeased = 1000;
constexpr double kHoldWindowS = 10.0;

std::atomic<bool> g_stop{false};
extern "C" void on_term(int) { g_stop = true; }

double seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

[[noreturn]] void die(const std::string& what) {
  std::fprintf(stderr, "bench_coordinator: %s\n", what.c_str());
  std::exit(1);
}

// fork() whose child dies with this process, even when it is killed (a timeout would otherwise leave the
// children spinning).
pid_t fork_tied() {
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) die("fork");
  if (pid == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) _exit(1);  // the parent died before prctl
  }
  return pid;
}

void raise_fd_limit() {
  rlimit r{};
  if (::getrlimit(RLIMIT_NOFILE, &r) == 0 && r.rlim_cur < r.rlim_max) {
    r.rlim_cur = r.rlim_max;
    (void)::setrlimit(RLIMIT_NOFILE, &r);
  }
}

// `n` distinct no-op jobs: the dummy agent on the dummy env, 1 learning episode, seeds first..first+n-1.
std::vector<store::NewJob> dummy_jobs(int n, std::uint64_t first) {
  const protocol::JobSpec base = protocol::parse_job_spec(
      {{"env", {{"name", "dummy"}}},
       {"algorithm", {{"name", "dummy"}}},
       {"budget", {{"learning_episodes", 1}, {"test_episodes", 1}}}},
      "bench_coordinator");
  const std::string configuration = sweep::configuration_id(base);
  std::vector<store::NewJob> jobs;
  jobs.reserve(n);
  for (int i = 0; i < n; ++i) {
    protocol::JobSpec s = base;
    s.seed = first + static_cast<std::uint64_t>(i);
    jobs.push_back({protocol::job_id(s), configuration, protocol::canonical_text(s), s.env.name,
                    protocol::algorithm_name(s.algorithm.name), protocol::transfer_method_name(s.transfer.method),
                    s.seed, "grid", "all"});
  }
  return jobs;
}

void make_db(const std::string& path, int jobs, int leased = 0) {
  store::Store s = store::Store::open(path);
  (void)s.add_sweep("bench", "", 0, "{}", dummy_jobs(jobs, 0), util::unix_now());
  for (int i = 0; i < leased; ++i)
    if (!s.lease_next("gone-worker-" + std::to_string(i % 50), "L", util::unix_now(), 60.0)) die("lease_next");
}

// A valid RESULT body of a dummy job (1 learning episode, 1 test): a real run's, so that it passes the
// coordinator's checks against the spec (PROTOCOL.md 2.1); the job id and spec are set per job.
nlohmann::json result_template() {
  const protocol::JobSpec spec = protocol::parse_job_spec(
      {{"env", {{"name", "dummy"}}},
       {"algorithm", {{"name", "dummy"}}},
       {"budget", {{"learning_episodes", 1}, {"test_episodes", 1}}}},
      "bench_coordinator");
  return protocol::to_json(runner::run_job(spec));
}

nlohmann::json ready(const std::string& worker_id, int slots = 1) {
  return protocol::make_message(msg::kReady, {{"worker_id", worker_id}, {"build_id", util::build_id()},
                                              {"slots", slots}, {"held", nlohmann::json::array()},
                                              {"unacked", nlohmann::json::array()},
                                              {"info", {{"host", "bench"}, {"pid", ::getpid()}}}});
}

nlohmann::json heartbeat(const std::string& worker_id, const std::string& job_id, const std::string& lease_id) {
  nlohmann::json jobs = nlohmann::json::array();
  if (!job_id.empty())
    jobs.push_back({{"job_id", job_id}, {"lease_id", lease_id}, {"episode", 0}, {"total", 1}, {"stage", 0},
                    {"train_return", 0.0}, {"test_return", 0.0}});
  return protocol::make_message(msg::kHeartbeat, {{"worker_id", worker_id}, {"jobs", jobs}});
}

// --- the coordinator in its own process ----------------------------------------------------------------------

struct BrokerProcess {
  pid_t pid = -1;
  std::string endpoint;

  std::string http_url;  // the dashboard's, when it has one

  BrokerProcess(const std::string& db, broker::BrokerOptions options, bool dashboard = false) {
    int fds[2];
    if (::pipe(fds) != 0) die("pipe");
    pid = fork_tied();
    if (pid == 0) {
      ::close(fds[0]);
      std::signal(SIGTERM, on_term);
      int rc = 0;
      try {
        store::Store store = store::Store::open(db);
        if (dashboard) options.board = std::make_shared<status::LiveBoard>();
        broker::Broker b(store, options);
        std::unique_ptr<dashboard::Server> http;
        if (dashboard) {
          dashboard::ServerOptions http_options;
          http_options.address = "127.0.0.1:0";
          http = std::make_unique<dashboard::Server>(std::make_shared<dashboard::Api>(db, options.board), http_options);
        }
        const std::string line = b.endpoint() + " " + (http ? http->url() : "-") + "\n";
        if (::write(fds[1], line.data(), line.size()) != static_cast<ssize_t>(line.size())) rc = 2;
        ::close(fds[1]);
        b.run(g_stop);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_coordinator: broker: %s\n", e.what());
        rc = 1;
      }
      std::_Exit(rc);
    }
    ::close(fds[1]);
    char buf[512];
    const ssize_t n = ::read(fds[0], buf, sizeof buf);
    ::close(fds[0]);
    if (n <= 1) die("the broker did not start");
    const std::string line(buf, static_cast<std::size_t>(n - 1));
    endpoint = line.substr(0, line.find(' '));
    http_url = line.substr(line.find(' ') + 1);
    if (http_url == "-") http_url.clear();
    std::fprintf(stderr, "bench_coordinator: broker pid %d on %s%s%s\n", static_cast<int>(pid), endpoint.c_str(),
                 http_url.empty() ? "" : ", dashboard at ", http_url.c_str());
  }
  ~BrokerProcess() {
    ::kill(pid, SIGTERM);
    int status = 0;
    ::waitpid(pid, &status, 0);
  }
  BrokerProcess(const BrokerProcess&) = delete;
  BrokerProcess& operator=(const BrokerProcess&) = delete;

  // utime + stime of every thread of the process, in seconds.
  double cpu_s() const {
    std::ifstream f("/proc/" + std::to_string(pid) + "/stat");
    std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    std::istringstream rest(text.substr(text.rfind(')') + 2));  // fields from 3 (state) on
    std::string field;
    unsigned long long utime = 0, stime = 0;
    for (int i = 3; i <= 15 && rest >> field; ++i) {
      if (i == 14) utime = std::stoull(field);
      if (i == 15) stime = std::stoull(field);
    }
    return static_cast<double>(utime + stime) / static_cast<double>(::sysconf(_SC_CLK_TCK));
  }
  // The process's peak resident set (VmHWM), in MiB.
  double peak_rss_mb() const { return status_mb("VmHWM:"); }
  // Its resident set now (VmRSS), in MiB.
  double rss_mb() const { return status_mb("VmRSS:"); }
  double status_mb(const std::string& key) const {
    std::ifstream status("/proc/" + std::to_string(pid) + "/status");
    for (std::string line; std::getline(status, line);)
      if (line.rfind(key, 0) == 0) return std::stod(line.substr(key.size())) / 1024.0;
    return -1;
  }
};

// --- jobs_per_s, dispatch latency ----------------------------------------------------------------------------

struct Throughput {
  double jobs_per_s = 0, p50_ms = 0, p99_ms = 0, max_ms = 0;
  std::int64_t recorded = 0, done_in_db = 0, dashboard_requests = 0;
};

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))];
}

// Clients that request the dashboard's pages back to back until `stop`: the busiest a dashboard gets.
struct DashboardLoad {
  std::atomic<bool> stop{false};
  std::atomic<std::int64_t> requests{0};
  std::vector<std::thread> threads;
  DashboardLoad(const std::string& url, int clients) {
    const std::string host_port = url.substr(7, url.find('/', 7) - 7);
    const int port = std::stoi(host_port.substr(host_port.rfind(':') + 1));
    for (int c = 0; c < clients; ++c)
      threads.emplace_back([this, port] {
        httplib::Client client("127.0.0.1", port);
        client.set_read_timeout(60);
        for (int i = 0; !stop; ++i) {
          static const char* pages[] = {"/api/figure?sweep=bench", "/api/configurations?sweep=bench",
                                        "/api/sweeps", "/api/workers", "/api/status"};
          if (client.Get(pages[i % 5])) ++requests;
        }
      });
  }
  ~DashboardLoad() {
    stop = true;
    for (auto& t : threads) t.join();
  }
};

Throughput throughput(const std::string& db, int jobs, int workers, bool busy_dashboard = false) {
  make_db(db, jobs);
  broker::BrokerOptions options;
  options.endpoint = "tcp://127.0.0.1:*";
  Throughput out;
  std::vector<double> latencies;
  latencies.reserve(jobs + workers);
  {
    BrokerProcess coordinator(db, options, busy_dashboard);
    std::unique_ptr<DashboardLoad> load;
    if (busy_dashboard) load = std::make_unique<DashboardLoad>(coordinator.http_url, 2);
    zmq::context_t context(1);
    struct Sim {
      std::unique_ptr<channel::Dealer> dealer;
      std::string id;
      Clock::time_point last_send;
    };
    std::vector<Sim> sims;
    for (int w = 0; w < workers; ++w)
      sims.push_back({std::make_unique<channel::Dealer>(context, coordinator.endpoint), "tp-" + std::to_string(w), {}});
    const nlohmann::json templ = result_template();
    std::vector<zmq::pollitem_t> items;
    for (auto& s : sims) items.push_back({s.dealer->socket().handle(), 0, ZMQ_POLLIN, 0});
    for (auto& s : sims) {
      s.last_send = Clock::now();
      s.dealer->send(ready(s.id));
    }
    Clock::time_point first_lease{}, last_ack{};
    std::int64_t acks = 0, leases = 0;
    const auto deadline = Clock::now() + std::chrono::seconds(300);
    while (acks < jobs) {
      if (Clock::now() > deadline) die("throughput: timed out");
      zmq::poll(items.data(), items.size(), std::chrono::milliseconds(100));
      for (std::size_t w = 0; w < sims.size(); ++w) {
        if (!(items[w].revents & ZMQ_POLLIN)) continue;
        Sim& s = sims[w];
        while (auto m = s.dealer->receive(std::chrono::milliseconds(0))) {
          if (m->type == msg::kLease) {
            const auto now = Clock::now();
            if (leases++ == 0) first_lease = now;
            latencies.push_back(std::chrono::duration<double, std::milli>(now - s.last_send).count());
            const std::string& job = m->string_field("job_id");
            nlohmann::json r = templ;
            r["job_id"] = job;
            r["spec"] = m->body.at("spec");  // a RESULT carries the spec its job id hashes
            const nlohmann::json result = protocol::make_message(
                msg::kResult, {{"worker_id", s.id}, {"job_id", job}, {"lease_id", m->string_field("lease_id")},
                               {"result", std::move(r)}});
            s.last_send = Clock::now();
            s.dealer->send(result);
          } else if (m->type == msg::kAck) {
            ++acks;
            last_ack = Clock::now();
            if (m->string_field("outcome") == "recorded") ++out.recorded;
          } else if (m->type == msg::kError) {
            die("throughput: ERROR " + m->body.dump());
          }
        }
      }
    }
    out.jobs_per_s = static_cast<double>(acks) / seconds(last_ack - first_lease);
    if (load) out.dashboard_requests = load->requests;
  }
  out.p50_ms = percentile(latencies, 0.50);
  out.p99_ms = percentile(latencies, 0.99);
  out.max_ms = percentile(latencies, 1.0);
  store::Store s = store::Store::open(db);
  store::Query q = s.database().query("SELECT COUNT(*) FROM jobs WHERE state = 'done'");
  out.done_in_db = q->step() ? q->column_int(0) : -1;
  return out;
}

// --- holding many workers ------------------------------------------------------------------------------------

// A child owning `count` DEALER sockets in one context: READY, then a HEARTBEAT per socket at the interval the
// coordinator gives (WELCOME, then HEARTBEAT replies; 1 s at first, phases spread over it), listing the job it was
// leased. Writes its counts as JSON to `out_fd` on SIGTERM.
[[noreturn]] void hold_child(const std::string& endpoint, int child, int children, int count, int out_fd) {
  std::signal(SIGTERM, on_term);
  nlohmann::json stats;
  {
    zmq::context_t context(1);
    context.set(zmq::ctxopt::max_sockets, count + 64);
    struct Sim {
      std::unique_ptr<channel::Dealer> dealer;
      std::string id, job, lease;
      Clock::time_point next_beat;
      std::chrono::milliseconds interval{1000};
      bool welcomed = false;
    };
    std::vector<Sim> sims(count);
    std::vector<zmq::pollitem_t> items;
    const auto t0 = Clock::now();
    std::int64_t welcomes = 0, leases = 0, replies = 0, errors = 0, other = 0, sent = 0;
    std::int64_t last_interval_ms = 0;
    for (int i = 0; i < count; ++i) {
      Sim& s = sims[i];
      s.dealer = std::make_unique<channel::Dealer>(context, endpoint);
      s.id = "hold-" + std::to_string(child) + "-" + std::to_string(i);
      const double phase = (static_cast<double>(i) + static_cast<double>(child) / children) / count;  // [0, 1)
      s.next_beat = t0 + std::chrono::milliseconds(1000) +
                    std::chrono::microseconds(static_cast<std::int64_t>(phase * 1e6));
      s.dealer->send(ready(s.id));
      items.push_back({s.dealer->socket().handle(), 0, ZMQ_POLLIN, 0});
    }
    const auto told = [&](Sim& s, const protocol::Message& m) {
      if (!m.body.contains("heartbeat_ms")) return;
      s.interval = std::chrono::milliseconds(m.int_field("heartbeat_ms"));
      last_interval_ms = s.interval.count();
    };
    while (!g_stop) {
      try {
        zmq::poll(items.data(), items.size(), std::chrono::milliseconds(20));
      } catch (const zmq::error_t& e) {
        if (e.num() != EINTR) throw;
      }
      for (int i = 0; i < count; ++i) {
        Sim& s = sims[i];
        if (!(items[i].revents & ZMQ_POLLIN)) continue;
        while (auto m = s.dealer->receive(std::chrono::milliseconds(0))) {
          if (m->type == msg::kWelcome) {
            ++welcomes;
            s.welcomed = true;
            told(s, *m);
          } else if (m->type == msg::kLease) {
            ++leases;
            s.job = m->string_field("job_id");
            s.lease = m->string_field("lease_id");
          } else if (m->type == msg::kHeartbeat) {
            ++replies;
            told(s, *m);
          } else if (m->type == msg::kError) {
            ++errors;
          } else {
            ++other;
          }
        }
      }
      const auto now = Clock::now();
      for (Sim& s : sims) {
        if (s.next_beat > now) continue;
        if (s.welcomed) {
          s.dealer->send(heartbeat(s.id, s.job, s.lease));
          ++sent;
        }
        s.next_beat += s.interval;
        if (s.next_beat < now) s.next_beat = now + s.interval;
      }
    }
    stats = {{"welcomes", welcomes}, {"leases", leases}, {"heartbeat_replies", replies}, {"errors", errors},
             {"other", other}, {"heartbeats_sent", sent}, {"heartbeat_ms", last_interval_ms}};
    sims.clear();
  }
  const std::string line = stats.dump() + "\n";
  (void)!::write(out_fd, line.data(), line.size());
  ::close(out_fd);
  std::_Exit(0);
}

struct Hold {
  int workers_held = 0, welcomed = 0;
  double cpu_pct = 0, window_s = 0, ready_s = 0;
  std::int64_t heartbeat_replies = 0, errors = 0, heartbeat_ms = 0;
};

int live_workers(const std::string& endpoint, double max_silence_s) {
  zmq::context_t context(1);
  const auto reply = channel::request(context, endpoint, protocol::make_message(msg::kStatus),
                                      std::chrono::milliseconds(10000));
  if (!reply) return -1;
  int live = 0;
  for (const auto& w : reply->body.at("workers"))
    if (w.value("last_seen_s", 1e9) <= max_silence_s) ++live;
  return live;
}

Hold hold(const std::string& db, int workers, bool dashboard = false) {
  // More pending jobs than workers: every worker holds one lease that its heartbeats renew.
  make_db(db, workers * 2);
  broker::BrokerOptions options;
  options.endpoint = "tcp://127.0.0.1:*";
  if (const char* rate = std::getenv("SPROUT_BENCH_HEARTBEATS_PER_S")) options.max_heartbeats_per_s = std::atoi(rate);
  const double interval_s = broker::heartbeat_ms_for(options, static_cast<std::size_t>(workers)) / 1000.0;
  Hold out;
  BrokerProcess coordinator(db, options, dashboard);
  const int children = (workers + kSocketsPerChild - 1) / kSocketsPerChild;
  std::vector<pid_t> pids;
  std::vector<int> pipes;
  const auto t0 = Clock::now();
  for (int c = 0; c < children; ++c) {
    const int count = std::min(kSocketsPerChild, workers - c * kSocketsPerChild);
    int fds[2];
    if (::pipe(fds) != 0) die("pipe");
    const pid_t pid = fork_tied();
    if (pid == 0) {
      ::close(fds[0]);
      hold_child(coordinator.endpoint, c, children, count, fds[1]);
    }
    ::close(fds[1]);
    pids.push_back(pid);
    pipes.push_back(fds[0]);
  }
  // Wait until the coordinator lists every worker.
  for (;;) {
    const int live = live_workers(coordinator.endpoint, std::max(5.0, 2 * interval_s));
    if (live >= workers) break;
    if (Clock::now() - t0 > std::chrono::seconds(120)) die("hold: only " + std::to_string(live) + " workers registered");
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
  }
  out.ready_s = seconds(Clock::now() - t0);
  std::unique_ptr<browser_test::Browser> page;
  if (dashboard && !std::getenv("SPROUT_BENCH_NO_PAGE")) {
    if (!browser_test::browser_available()) die("hold: the dashboard part needs chromium and chromium-driver");
    page = std::make_unique<browser_test::Browser>();
    page->go(coordinator.http_url + "#/workers");
    if (!page->wait_for("document.querySelectorAll('#workers tr[data-worker]').length >= " + std::to_string(workers),
                        std::chrono::seconds(60)))
      die("hold: the workers page did not show every worker");
  }
  // Every worker heartbeating with its job, at the interval of them all.
  std::this_thread::sleep_for(std::chrono::duration<double>(interval_s + 0.5));
  const double cpu0 = coordinator.cpu_s();
  const auto w0 = Clock::now();
  std::this_thread::sleep_for(std::chrono::duration<double>(std::max(kHoldWindowS, 3 * interval_s)));
  const double cpu1 = coordinator.cpu_s();
  out.window_s = seconds(Clock::now() - w0);
  out.cpu_pct = 100.0 * (cpu1 - cpu0) / out.window_s;
  // Live: heard from within two heartbeat intervals.
  out.workers_held = live_workers(coordinator.endpoint, 2 * interval_s);
  for (const pid_t pid : pids) ::kill(pid, SIGTERM);
  for (std::size_t c = 0; c < pids.size(); ++c) {
    std::string text;
    char buf[4096];
    for (ssize_t n; (n = ::read(pipes[c], buf, sizeof buf)) > 0;) text.append(buf, static_cast<std::size_t>(n));
    ::close(pipes[c]);
    int status = 0;
    ::waitpid(pids[c], &status, 0);
    if (text.empty()) die("hold: a child reported nothing");
    const auto stats = nlohmann::json::parse(text);
    out.welcomed += stats.at("welcomes").get<int>();
    out.heartbeat_replies += stats.at("heartbeat_replies").get<std::int64_t>();
    out.errors += stats.at("errors").get<std::int64_t>();
    out.heartbeat_ms = std::max(out.heartbeat_ms, stats.at("heartbeat_ms").get<std::int64_t>());
  }
  return out;
}

// --- requeue after a worker's death --------------------------------------------------------------------------

std::optional<protocol::Message> wait_for(channel::Dealer& d, std::string_view type, std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (Clock::now() < deadline) {
    auto m = d.receive(std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()));
    if (m && m->type == type) return m;
  }
  return std::nullopt;
}

double requeue(const std::string& db) {
  make_db(db, 1);
  broker::BrokerOptions options;
  options.endpoint = "tcp://127.0.0.1:*";
  options.lease_s = 5.0;
  options.heartbeat_ms = 1000;
  BrokerProcess coordinator(db, options);
  zmq::context_t context(1);
  channel::Dealer a(context, coordinator.endpoint), b(context, coordinator.endpoint);
  a.send(ready("dying"));
  const auto lease = wait_for(a, msg::kLease, std::chrono::milliseconds(5000));
  if (!lease) die("requeue: no first lease");
  const std::string job = lease->string_field("job_id");
  b.send(ready("waiting"));
  if (!wait_for(b, msg::kWelcome, std::chrono::milliseconds(5000))) die("requeue: no WELCOME");
  // Two heartbeats of the dying worker, one second apart; then it is silent (and holds the lease).
  Clock::time_point death{}, next_b = Clock::now();
  for (int beat = 0; beat < 2; ++beat) {
    if (beat > 0) std::this_thread::sleep_for(std::chrono::milliseconds(1000));
    death = Clock::now();
    a.send(heartbeat("dying", job, lease->string_field("lease_id")));
  }
  const auto deadline = death + std::chrono::seconds(30);
  while (Clock::now() < deadline) {
    if (Clock::now() >= next_b) {
      b.send(heartbeat("waiting", "", ""));
      next_b += std::chrono::milliseconds(1000);
    }
    const auto m = b.receive(std::chrono::milliseconds(10));
    if (m && m->type == msg::kLease) {
      if (m->string_field("job_id") != job) die("requeue: another job leased");
      return seconds(Clock::now() - death);
    }
  }
  die("requeue: the job was never leased again");
}

// --- restart -------------------------------------------------------------------------------------------------

double restart(const std::string& db) {
  make_db(db, kRestartJobs, kRestartLeased);
  broker::BrokerOptions options;
  options.endpoint = "tcp://127.0.0.1:*";
  const auto t0 = Clock::now();
  store::Store store = store::Store::open(db);
  broker::Broker b(store, options);
  zmq::context_t context(1);
  channel::Dealer d(context, b.endpoint());
  d.send(ready("restart"));
  const auto deadline = t0 + std::chrono::seconds(60);
  while (Clock::now() < deadline) {
    b.step(std::chrono::milliseconds(1));
    const auto m = d.receive(std::chrono::milliseconds(0));
    if (m && m->type == msg::kWelcome) return seconds(Clock::now() - t0);
  }
  die("restart: no WELCOME");
}

// --- a big SUBMIT while a worker heartbeats ----------------------------------------------------------------------

struct Submit {
  double submit_s = 0, heartbeat_gap_max_ms = 0, peak_rss_mb = 0;
  std::int64_t heartbeats = 0;
};

Submit submit(const std::string& db, int jobs) {
  make_db(db, 1);
  broker::BrokerOptions options;
  options.endpoint = "tcp://127.0.0.1:*";
  BrokerProcess coordinator(db, options);
  zmq::context_t context(1);
  channel::Dealer worker(context, coordinator.endpoint), client(context, coordinator.endpoint);
  worker.send(ready("beating"));
  if (!wait_for(worker, msg::kWelcome, std::chrono::milliseconds(5000))) die("submit: no WELCOME");
  const nlohmann::json sweep = {{"name", "big"},
                                {"base", {{"env", {{"name", "dummy"}}}, {"algorithm", {{"name", "dummy"}}}}},
                                {"seeds", jobs},
                                {"grid", nlohmann::json::array({{{"name", "all"}}})}};
  Submit out;
  const auto t0 = Clock::now();
  client.send(protocol::make_message(msg::kSubmit, {{"request_id", "big"}, {"sweep", sweep}}));
  Clock::time_point sent = Clock::now();
  worker.send(heartbeat("beating", "", ""));
  const auto deadline = t0 + std::chrono::seconds(600);
  while (Clock::now() < deadline) {
    if (const auto m = worker.receive(std::chrono::milliseconds(5)); m && m->type == msg::kHeartbeat) {
      out.heartbeat_gap_max_ms =
          std::max(out.heartbeat_gap_max_ms, std::chrono::duration<double, std::milli>(Clock::now() - sent).count());
      ++out.heartbeats;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      sent = Clock::now();
      worker.send(heartbeat("beating", "", ""));
    }
    if (const auto m = client.receive(std::chrono::milliseconds(0))) {
      if (m->type != msg::kSubmitted) die("submit: " + m->body.dump());
      out.submit_s = seconds(Clock::now() - t0);
      out.peak_rss_mb = coordinator.peak_rss_mb();
      return out;
    }
  }
  die("submit: no SUBMITTED");
}

// --- STATUS floods and memory amplification (issue 23) ------------------------------------------------------

struct StatusFlood {
  double heartbeat_p99_ms = 0, heartbeat_max_ms = 0;
  std::int64_t heartbeats = 0, status_replies = 0, attempts_charged = 0;
};

// `status_jobs` jobs in the file, `kFloodWorkers` workers holding a lease of 10 s each and heartbeating every
// 500 ms, and `kFloodClients` clients sending STATUS back to back (the next as soon as a reply or ERROR comes) for
// kFloodSeconds: the heartbeat answers' latency, and the attempts charged (an expired lease) at the end.
constexpr int kFloodWorkers = 20, kFloodClients = 20, kFloodSeconds = 20;
StatusFlood status_flood(const std::string& db, int status_jobs) {
  make_db(db, status_jobs);
  broker::BrokerOptions options;
  options.endpoint = "tcp://127.0.0.1:*";
  options.lease_s = 10;
  options.max_heartbeats_per_s = 0;
  StatusFlood out;
  {
    BrokerProcess coordinator(db, options);
    zmq::context_t context(1);
    struct Beat {
      std::unique_ptr<channel::Dealer> dealer;
      std::string id, job, lease;
      Clock::time_point sent{};
      bool waiting = false;
    };
    std::vector<Beat> workers;
    for (int w = 0; w < kFloodWorkers; ++w) {
      Beat b{std::make_unique<channel::Dealer>(context, coordinator.endpoint), "flood-" + std::to_string(w)};
      b.dealer->send(ready(b.id));
      const auto lease = wait_for(*b.dealer, msg::kLease, std::chrono::milliseconds(30000));
      if (!lease) die("status_flood: no LEASE");
      b.job = lease->string_field("job_id");
      b.lease = lease->string_field("lease_id");
      workers.push_back(std::move(b));
    }
    std::vector<std::unique_ptr<channel::Dealer>> clients;
    for (int c = 0; c < kFloodClients; ++c) {
      clients.push_back(std::make_unique<channel::Dealer>(context, coordinator.endpoint));
      clients.back()->send(protocol::make_message(msg::kStatus, {{"request_id", "c" + std::to_string(c)}}));
    }
    std::vector<double> latencies;
    const auto end = Clock::now() + std::chrono::seconds(kFloodSeconds);
    auto next_beat = Clock::now();
    while (Clock::now() < end) {
      if (Clock::now() >= next_beat) {
        for (auto& b : workers)
          if (!b.waiting) {
            b.dealer->send(heartbeat(b.id, b.job, b.lease));
            b.sent = Clock::now();
            b.waiting = true;
          }
        next_beat += std::chrono::milliseconds(500);
      }
      for (auto& b : workers)
        while (auto m = b.dealer->receive(std::chrono::milliseconds(0)))
          if (m->type == msg::kHeartbeat && b.waiting) {
            latencies.push_back(std::chrono::duration<double, std::milli>(Clock::now() - b.sent).count());
            b.waiting = false;
          }
      for (std::size_t c = 0; c < clients.size(); ++c)
        while (auto m = clients[c]->receive(std::chrono::milliseconds(0))) {
          if (m->type == msg::kStatusReply) ++out.status_replies;
          clients[c]->send(protocol::make_message(msg::kStatus, {{"request_id", "c" + std::to_string(c)}}));
        }
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    for (const auto& b : workers)  // a heartbeat never answered counts from its send to now
      if (b.waiting) latencies.push_back(std::chrono::duration<double, std::milli>(Clock::now() - b.sent).count());
    out.heartbeats = static_cast<std::int64_t>(latencies.size());
    out.heartbeat_p99_ms = percentile(latencies, 0.99);
    out.heartbeat_max_ms = latencies.empty() ? 0 : *std::max_element(latencies.begin(), latencies.end());
  }
  store::Store s = store::Store::open_read_only(db);
  store::Query q = s.database().query("SELECT COALESCE(SUM(attempts), 0) FROM jobs");
  if (q->step()) out.attempts_charged = q->column_int(0);
  return out;
}

// 20 fake workers with the largest `info` READY admits, and one client that sends 100 STATUS and never reads:
// the coordinator's peak resident set.
double amplification_rss_mb(const std::string& db) {
  make_db(db, 100);
  broker::BrokerOptions options;
  options.endpoint = "tcp://127.0.0.1:*";
  BrokerProcess coordinator(db, options);
  zmq::context_t context(1);
  std::vector<std::unique_ptr<channel::Dealer>> fakes;
  for (int w = 0; w < 20; ++w) {
    fakes.push_back(std::make_unique<channel::Dealer>(context, coordinator.endpoint));
    nlohmann::json r = ready("fat-" + std::to_string(w));
    r["info"] = {{"host", std::string(protocol::kMaxWorkerInfoBytes - 32, 'i')}};
    fakes.back()->send(r);
    if (!wait_for(*fakes.back(), msg::kWelcome, std::chrono::milliseconds(10000))) die("amplification: no WELCOME");
  }
  channel::Dealer greedy(context, coordinator.endpoint);
  for (int i = 0; i < 100; ++i)
    greedy.send(protocol::make_message(msg::kStatus, {{"request_id", "g" + std::to_string(i)}}));
  std::this_thread::sleep_for(std::chrono::seconds(5));
  return coordinator.peak_rss_mb();
}

// `live_jobs` running jobs (workers of 500 slots), each listed in `live_rounds` HEARTBEATs whose episode grows:
// the coordinator's resident set growth and CPU per heartbeat entry, with the LiveBoard (a dashboard: the live
// curves are kept, at most 257 points a job) and without (none kept).
struct LiveCurves {
  std::int64_t entries = 0;
  double rss_growth_mb = 0, cpu_us_per_entry = 0;
};

LiveCurves live_curves(const std::string& db, int jobs, int rounds, bool board) {
  make_db(db, jobs);
  broker::BrokerOptions options;
  options.endpoint = "tcp://127.0.0.1:*";
  
  BrokerProcess coordinator(db, options, board);
  zmq::context_t context(1);
  struct W {
    std::unique_ptr<channel::Dealer> dealer;
    std::string id;
    std::vector<std::pair<std::string, std::string>> leases;  // (job id, lease id)
  };
  constexpr int kSlots = 500;  // a ROUTER drops what exceeds a peer's 1,000-message queue: leases come in bursts
  std::vector<W> workers((jobs + kSlots - 1) / kSlots);
  for (std::size_t i = 0; i < workers.size(); ++i) {
    workers[i].dealer = std::make_unique<channel::Dealer>(context, coordinator.endpoint);
    workers[i].id = "live-" + std::to_string(i);
    workers[i].dealer->send(ready(workers[i].id, kSlots));
  }
  const auto deadline = Clock::now() + std::chrono::seconds(120);
  for (W& w : workers) {
    const std::size_t first = static_cast<std::size_t>(&w - workers.data()) * kSlots;
    const std::size_t want = std::min<std::size_t>(kSlots, static_cast<std::size_t>(jobs) - first);
    while (w.leases.size() < want) {
      if (Clock::now() > deadline) die("live: not every job was leased");
      if (auto m = w.dealer->receive(std::chrono::milliseconds(100)); m && m->type == msg::kLease)
        w.leases.emplace_back(m->string_field("job_id"), m->string_field("lease_id"));
    }
  }
  const double rss0 = coordinator.rss_mb(), cpu0 = coordinator.cpu_s();
  LiveCurves out;
  for (int round = 1; round <= rounds; ++round) {
    for (W& w : workers) {
      nlohmann::json entries = nlohmann::json::array();
      for (const auto& [job, lease] : w.leases)
        entries.push_back({{"job_id", job}, {"lease_id", lease}, {"episode", round}, {"total", rounds}, {"stage", 0},
                           {"train_return", 0.5 * round}, {"test_return", -0.25 * round}});
      w.dealer->send(protocol::make_message(msg::kHeartbeat, {{"worker_id", w.id}, {"jobs", std::move(entries)}}));
      out.entries += static_cast<std::int64_t>(w.leases.size());
    }
    for (W& w : workers)  // one round at a time: every heartbeat answered
      if (!wait_for(*w.dealer, msg::kHeartbeat, std::chrono::milliseconds(30000)))
        die("live: a heartbeat went unanswered");
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));  // a publish of the board with every curve
  out.rss_growth_mb = coordinator.rss_mb() - rss0;
  const double entries = static_cast<double>(std::max<std::int64_t>(1, out.entries));
  out.cpu_us_per_entry = 1e6 * (coordinator.cpu_s() - cpu0) / entries;
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  const int jobs = argc > 1 ? std::atoi(argv[1]) : 20000;
  const int hold_workers = argc > 2 ? std::atoi(argv[2]) : 1000;
  const int sim_workers = argc > 3 ? std::atoi(argv[3]) : 4;
  const int submit_jobs = argc > 4 ? std::atoi(argv[4]) : 200000;
  if (jobs < 1 || hold_workers < 1 || sim_workers < 1) die("usage: bench_coordinator [jobs] [hold_workers] [sim_workers]");
  raise_fd_limit();
  util::setup_logging("warn");  // stderr: stdout holds the one JSON object
  const auto dir = std::filesystem::temp_directory_path() / ("sprout_bench_coordinator_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);

  // SPROUT_BENCH_ONLY=throughput|hold|dashboard|requeue|restart|submit|status|amplification|live runs one part
  // (for profiling; the others print 0).
  const char* only_env = std::getenv("SPROUT_BENCH_ONLY");
  const std::string only = only_env ? only_env : "";
  const auto part = [&](const char* name) { return only.empty() || only == name; };
  const Throughput tp = part("throughput") ? throughput((dir / "throughput.db").string(), jobs, sim_workers) : Throughput{};
  const Hold h = part("hold") ? hold((dir / "hold.db").string(), hold_workers) : Hold{};
  const bool with_dashboard = part("dashboard") && browser_test::browser_available();
  const Throughput tp_dash =
      with_dashboard ? throughput((dir / "throughput-dashboard.db").string(), jobs, sim_workers, true) : Throughput{};
  const Hold h_dash = with_dashboard ? hold((dir / "hold-dashboard.db").string(), hold_workers, true) : Hold{};
  const double requeue_s = part("requeue") ? requeue((dir / "requeue.db").string()) : 0.0;
  const double restart_s = part("restart") ? restart((dir / "restart.db").string()) : 0.0;
  const Submit sub = part("submit") ? submit((dir / "submit.db").string(), submit_jobs) : Submit{};
  const int status_jobs = argc > 5 ? std::atoi(argv[5]) : 1000000;
  const StatusFlood flood = part("status") ? status_flood((dir / "status.db").string(), status_jobs) : StatusFlood{};
  const double amplified_mb = part("amplification") ? amplification_rss_mb((dir / "amplification.db").string()) : 0.0;
  const int live_jobs = argc > 6 ? std::atoi(argv[6]) : 10000, live_rounds = 300;
  const auto live_part = [&](const char* db, bool board) {
    return part("live") ? live_curves((dir / db).string(), live_jobs, live_rounds, board) : LiveCurves{};
  };
  const LiveCurves live = live_part("live.db", true), unlive = live_part("unlive.db", false);
  std::filesystem::remove_all(dir);

  nlohmann::json out = {{"bench", "coordinator"},
                        {"build_id", util::build_id()},
                        {"jobs", jobs},
                        {"sim_workers", sim_workers},
                        {"jobs_per_s", tp.jobs_per_s},
                        {"dispatch_p50_ms", tp.p50_ms},
                        {"dispatch_p99_ms", tp.p99_ms},
                        {"dispatch_max_ms", tp.max_ms},
                        {"jobs_recorded", tp.recorded},
                        {"jobs_done_in_db", tp.done_in_db},
                        {"hold_workers", hold_workers},
                        {"hold_heartbeat_ms", h.heartbeat_ms},
                        {"workers_held", h.workers_held},
                        {"workers_welcomed", h.welcomed},
                        {"hold_register_s", h.ready_s},
                        {"heartbeat_window_s", h.window_s},
                        {"heartbeat_cpu_pct", h.cpu_pct},
                        {"heartbeat_replies", h.heartbeat_replies},
                        {"hold_errors", h.errors},
                        {"dashboard_jobs_per_s", tp_dash.jobs_per_s},
                        {"dashboard_dispatch_p50_ms", tp_dash.p50_ms},
                        {"dashboard_dispatch_p99_ms", tp_dash.p99_ms},
                        {"dashboard_requests", tp_dash.dashboard_requests},
                        {"dashboard_heartbeat_cpu_pct", h_dash.cpu_pct},
                        {"dashboard_workers_held", h_dash.workers_held},
                        {"requeue_lease_s", 5.0},
                        {"requeue_s", requeue_s},
                        {"restart_jobs", kRestartJobs},
                        {"restart_leased", kRestartLeased},
                        {"restart_s", restart_s},
                        {"submit_jobs", submit_jobs},
                        {"submit_s", sub.submit_s},
                        {"submit_peak_rss_mb", sub.peak_rss_mb},
                        {"submit_heartbeats_answered", sub.heartbeats},
                        {"heartbeat_gap_max_ms", sub.heartbeat_gap_max_ms},
                        {"status_jobs", status_jobs},
                        {"status_flood_clients", kFloodClients},
                        {"status_flood_heartbeat_p99_ms", flood.heartbeat_p99_ms},
                        {"status_flood_heartbeat_max_ms", flood.heartbeat_max_ms},
                        {"status_flood_heartbeats", flood.heartbeats},
                        {"status_flood_replies", flood.status_replies},
                        {"status_flood_attempts_charged", flood.attempts_charged},
                        {"amplification_peak_rss_mb", amplified_mb},
                        {"live_jobs", live_jobs},
                        {"live_heartbeat_entries", live.entries},
                        {"live_curves_rss_growth_mb", live.rss_growth_mb},
                        {"live_curves_cpu_us_per_entry", live.cpu_us_per_entry},
                        {"live_no_board_rss_growth_mb", unlive.rss_growth_mb},
                        {"live_no_board_cpu_us_per_entry", unlive.cpu_us_per_entry}};
  std::printf("%s\n", out.dump().c_str());
  return 0;
}

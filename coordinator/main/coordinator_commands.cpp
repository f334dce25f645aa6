// `sprout serve`, `submit`, `status`, `cancel`, `retry`, `drain`, `keygen`: the coordinator, its clients and their keys.
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <iostream>
#include <thread>

#include <spdlog/spdlog.h>

#include "commands.hpp"
#include "dashboard_options.hpp"
#include "query_common.hpp"
#include "status_view.hpp"
#include "sprout/broker/broker.hpp"
#include "sprout/ingest/sweep_store.hpp"
#include "sprout/channel/channel.hpp"
#include "sprout/status/status.hpp"
#include "sprout/util/clock.hpp"
#include "sprout/util/error.hpp"
#include "sprout/util/files.hpp"
#include "sprout/util/log.hpp"

namespace sprout::cli {
namespace {

std::atomic<bool> g_stop{false};
void on_stop(int) { g_stop = true; }

struct Target {
  std::string db;           // --db FILE: straight to the database
  std::string coordinator;  // --coordinator ENDPOINT
  std::string curve_server_key, curve_secret;  // CURVE: the coordinator's public key, this client's secret key
  double timeout_s = 5;  // to connect; the answer may take kAnswerTimeout more
  void add(CLI::App* cmd) {
    cmd->add_option("--db", db, "work on this database directly (no coordinator)");
    add_remote(cmd);
  }
  // The options of a command that only talks to a coordinator.
  void add_remote(CLI::App* cmd) {
    cmd->add_option("--coordinator,-c", coordinator, "the coordinator's endpoint (default tcp://127.0.0.1:5555)");
    add_curve(cmd);
    cmd->add_option("--timeout", timeout_s,
                    "seconds to wait for the coordinator to accept the connection (default 5; more on a slow link)")
        ->check(CLI::Range(0.1, 3600.0));
  }
  void add_curve(CLI::App* cmd) {
    auto* server = cmd->add_option("--curve-server-key", curve_server_key,
                                   "CURVE: the coordinator's public key file (with --curve-secret)");
    auto* secret = cmd->add_option("--curve-secret", curve_secret,
                                   "CURVE: this client's secret key file, from `sprout keygen`");
    server->needs(secret);
    secret->needs(server);
  }
  std::string endpoint() const { return coordinator.empty() ? "tcp://127.0.0.1:5555" : coordinator; }
  std::optional<channel::ClientCurve> curve() const {
    if (curve_secret.empty()) return std::nullopt;
    return channel::load_client_curve(curve_server_key, curve_secret);
  }
};

// Sends one client request to a running coordinator; throws when it does not answer or answers ERROR.
protocol::Message ask(const Target& target, const nlohmann::json& request) {
  zmq::context_t context(1);
  const auto curve = target.curve();
  const auto connect = std::chrono::milliseconds(static_cast<std::int64_t>(target.timeout_s * 1000));
  const auto answer = std::max<std::chrono::milliseconds>(connect, std::chrono::seconds(30));
  auto reply = channel::request(context, target.endpoint(), request, answer, curve ? &*curve : nullptr, connect);
  if (!reply)
    throw util::Error("no answer from the coordinator within " + std::to_string(answer.count() / 1000) + " s",
                      {target.endpoint(), "", "", "a running `sprout serve`"});
  if (reply->type == protocol::msg::kError) throw util::InputError(reply->body.value("message", "rejected"));
  return *reply;
}

// serve: the coordinator, with the dashboard when --http is given.
struct ServeOptions {
  std::string db;
  std::string bind = "tcp://127.0.0.1:5555";
  broker::BrokerOptions broker;
  std::string curve_secret, authorized_keys;  // CURVE: the coordinator's secret key file, the clients' *.pub dir
  HttpOptions http;
};

int run_serve(ServeOptions& o) {
  util::setup_logging("info");
  install_stop_handlers();
  if (!o.curve_secret.empty()) o.broker.curve = channel::load_server_curve(o.curve_secret, o.authorized_keys);
  auto store = store::Store::open(o.db);
  o.broker.endpoint = o.bind;
  if (!o.http.address.empty()) o.broker.board = std::make_shared<status::LiveBoard>();
  broker::Broker b(store, o.broker);
  std::printf("sprout: serving %s on %s\n", o.db.c_str(), b.endpoint().c_str());
  std::fflush(stdout);
  const auto dashboard = start_dashboard(o.db, o.broker.board, o.http, o.broker.insecure);
  b.run(g_stop);
  return kExitOk;
}

void register_serve(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand("serve", "run the coordinator: a ROUTER socket in front of the database");
  auto o = std::make_shared<ServeOptions>();
  cmd->add_option("--db", o->db, "the SQLite database (created when missing; on local disk, not NFS)")->required();
  cmd->add_option("--bind", o->bind, "endpoint to bind (loopback unless --insecure)");
  cmd->add_flag("--insecure", o->broker.insecure, "allow a non-loopback bind without encryption");
  auto* secret = cmd->add_option("--curve-secret", o->curve_secret,
                                 "CURVE: the coordinator's secret key file, from `sprout keygen`");
  auto* keys = cmd->add_option("--authorized-keys", o->authorized_keys,
                               "CURVE: a directory of the *.pub files of the workers and clients let in");
  secret->needs(keys);
  keys->needs(secret);
  cmd->add_option("--lease-s", o->broker.lease_s, "lease length in seconds")->check(CLI::Range(1.0, 86400.0));
  cmd->add_option("--heartbeat-ms", o->broker.heartbeat_ms, "worker heartbeat interval (the shortest)")
      ->check(CLI::Range(50, 60000));
  cmd->add_option("--max-heartbeats", o->broker.max_heartbeats_per_s,
                  "heartbeats a second from all workers together: the interval grows past this (0: fixed)")
      ->check(CLI::Range(0, 1000000));
  cmd->add_option("--liveness", o->broker.liveness, "heartbeats missed before a worker is lost")->check(CLI::Range(2, 100));
  cmd->add_option("--max-attempts", o->broker.max_attempts, "lease expiries or failures before a job fails")
      ->check(CLI::Range(1, 100));
  add_http_options(cmd, o->http);
  cmd->callback([&action, o] { action = [o] { return run_serve(*o); }; });
}

// submit: straight into the database with --db, else through the coordinator.
struct SubmitOptions {
  std::string file;
  Target target;
};

int run_submit(const SubmitOptions& o) {
  const nlohmann::json sweep = sweep::read_sweep_document(o.file);
  if (!o.target.db.empty()) {
    const auto parsed = sweep::parse_sweep(sweep, o.file);
    auto store = store::Store::open(o.target.db);
    const auto stored = ingest::store_sweep(store, parsed, util::read_text_file(o.file, "the sweep file"),
                                            util::unix_now());
    std::printf("sweep %s: %zu jobs, %lld new, %lld new memberships\n", parsed.name.c_str(), stored.jobs,
                static_cast<long long>(stored.report.new_jobs), static_cast<long long>(stored.report.new_memberships));
    return kExitOk;
  }
  const auto reply = ask(o.target, protocol::make_message(protocol::msg::kSubmit,
                                                          {{"text", util::read_text_file(o.file, "the sweep file")},
                                                           {"source", o.file}}));
  std::printf("sweep %s: %lld jobs, %lld new, %lld new memberships\n", reply.string_field("sweep").c_str(),
              static_cast<long long>(reply.int_field("jobs")), static_cast<long long>(reply.int_field("new_jobs")),
              static_cast<long long>(reply.int_field("new_memberships")));
  return kExitOk;
}

void register_submit(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand("submit", "validate, expand and queue a sweep file");
  auto o = std::make_shared<SubmitOptions>();
  cmd->add_option("FILE", o->file, "the sweep file")->required();
  o->target.add(cmd);
  cmd->callback([&action, o] { action = [o] { return run_submit(*o); }; });
}

// status: the sweeps' progress and the workers, once or redrawn (--watch).
struct StatusOptions {
  std::string sweep;  // empty: every sweep
  Target target;
  bool json = false, watch = false;
};

int run_status(const StatusOptions& o) {
  install_stop_handlers();
  do {
    nlohmann::json status;
    if (!o.target.db.empty()) {
      auto store = open_for_query(o.target.db);  // a bad file is bad input, as for `query`
      status = status::status_body(status::sweeps_status(store, o.sweep),
                                   status::stored_snapshot(store, util::unix_now()), util::unix_now());
    } else {
      nlohmann::json req = protocol::make_message(protocol::msg::kStatus);
      if (!o.sweep.empty()) req["sweep"] = o.sweep;
      status = ask(o.target, req).body;
    }
    if (o.json) {
      std::printf("%s\n", nlohmann::json{{"sweeps", status["sweeps"]}, {"workers", status["workers"]},
                                         {"throughput_per_h", status.value("throughput_per_h", 0.0)},
                                         {"eta_s", status.value("eta_s", -1.0)}}.dump().c_str());
    } else {
      if (o.watch) std::printf("\033[2J\033[H");
      print_status(status);
    }
    std::fflush(stdout);
    for (int i = 0; o.watch && i < 20 && !g_stop; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  } while (o.watch && !g_stop);
  return kExitOk;
}

void register_status(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand("status", "progress per sweep, workers, throughput and ETA");
  auto o = std::make_shared<StatusOptions>();
  cmd->add_option("SWEEP", o->sweep, "only this sweep");
  o->target.add(cmd);
  cmd->add_flag("--json", o->json, "one JSON object");
  cmd->add_flag("--watch", o->watch, "redraw every 2 s until interrupted");
  cmd->callback([&action, o] { action = [o] { return run_status(*o); }; });
}

// cancel: a sweep's pending and running jobs.
struct CancelOptions {
  std::string sweep;
  Target target;
};

int run_cancel(const CancelOptions& o) {
  if (!o.target.db.empty()) {
    auto store = store::Store::open(o.target.db);
    const auto r = store.cancel_sweep(o.sweep, util::unix_now());
    if (!r) throw util::InputError("unknown sweep", {o.target.db, "SWEEP", o.sweep, "a submitted sweep"});
    std::printf("cancelled %zu job(s)\n", r->size());
    return kExitOk;
  }
  const auto reply = ask(o.target, protocol::make_message(protocol::msg::kCancelSweep, {{"sweep", o.sweep}}));
  std::printf("cancelled %lld job(s)\n", static_cast<long long>(reply.int_field("changed")));
  return kExitOk;
}

void register_cancel(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand("cancel", "cancel a sweep's pending and running jobs (shared jobs stay)");
  auto o = std::make_shared<CancelOptions>();
  cmd->add_option("SWEEP", o->sweep, "the sweep")->required();
  o->target.add(cmd);
  cmd->callback([&action, o] { action = [o] { return run_cancel(*o); }; });
}

// retry: a sweep's failed jobs, and with --diverged its diverged ones, back in the queue.
struct RetryOptions {
  std::string sweep;
  Target target;
  bool diverged = false;
};

int run_retry(const RetryOptions& o) {
  if (!o.target.db.empty()) {
    auto store = store::Store::open(o.target.db);
    const auto r = store.retry_sweep(o.sweep, o.diverged, util::unix_now());
    if (!r) throw util::InputError("unknown sweep", {o.target.db, "SWEEP", o.sweep, "a submitted sweep"});
    std::printf("re-queued %lld job(s)\n", static_cast<long long>(*r));
    return kExitOk;
  }
  const auto reply = ask(o.target,
                         protocol::make_message(protocol::msg::kRetrySweep, {{"sweep", o.sweep}, {"diverged", o.diverged}}));
  std::printf("re-queued %lld job(s)\n", static_cast<long long>(reply.int_field("changed")));
  return kExitOk;
}

void register_retry(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand("retry", "put a sweep's failed (and with --diverged, diverged) jobs back in the queue");
  auto o = std::make_shared<RetryOptions>();
  cmd->add_option("SWEEP", o->sweep, "the sweep")->required();
  cmd->add_flag("--diverged", o->diverged, "also re-run diverged jobs (their results are deleted)");
  o->target.add(cmd);
  cmd->callback([&action, o] { action = [o] { return run_retry(*o); }; });
}

// drain: through the coordinator only (it holds the workers' connections); exit 1 for an unknown worker.
struct DrainOptions {
  std::string worker;
  Target target;
};

int run_drain(const DrainOptions& o) {
  const auto reply = ask(o.target, protocol::make_message(protocol::msg::kDrainWorker, {{"worker_id", o.worker}}));
  std::printf("%s\n", reply.int_field("changed") ? "draining" : "no such worker");
  return reply.int_field("changed") ? kExitOk : kExitFailure;
}

void register_drain(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand("drain", "ask a worker to finish its jobs, take no new ones and exit");
  auto o = std::make_shared<DrainOptions>();
  cmd->add_option("WORKER", o->worker, "the worker id (see `sprout status`)")->required();
  o->target.add_remote(cmd);
  cmd->callback([&action, o] { action = [o] { return run_drain(*o); }; });
}

// keygen: a CURVE key pair for the coordinator, a worker or a client.
struct KeygenOptions {
  std::string prefix;  // PREFIX.key and PREFIX.pub
  bool force = false;
};

int run_keygen(const KeygenOptions& o) {
  const auto keys = channel::generate_key_pair();
  channel::write_key_files(o.prefix, keys, o.force);
  std::printf("%s.key (secret) and %s.pub (public %s)\n", o.prefix.c_str(), o.prefix.c_str(), keys.public_key.c_str());
  return kExitOk;
}

void register_keygen(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand("keygen", "write a CURVE key pair: PREFIX.key (secret, mode 0600) and PREFIX.pub");
  auto o = std::make_shared<KeygenOptions>();
  cmd->add_option("--out", o->prefix, "the files' path without extension, e.g. keys/coordinator")->required();
  cmd->add_flag("--force", o->force, "replace existing files");
  cmd->callback([&action, o] { action = [o] { return run_keygen(*o); }; });
}

}  // namespace

void install_stop_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_stop;
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGINT, &sa, nullptr);
}
const std::atomic<bool>& stop_flag() { return g_stop; }

void register_coordinator_commands(CLI::App& app, Action& action) {
  register_serve(app, action);
  register_submit(app, action);
  register_status(app, action);
  register_cancel(app, action);
  register_retry(app, action);
  register_drain(app, action);
  register_keygen(app, action);
}

}  // namespace sprout::cli

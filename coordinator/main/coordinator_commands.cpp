// `sprout serve`, `submit`, `status`, `cancel`, `retry`, `drain`: the coordinator and its clients.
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

}  // namespace

void install_stop_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_stop;
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGINT, &sa, nullptr);
}
const std::atomic<bool>& stop_flag() { return g_stop; }

void register_coordinator_commands(CLI::App& app, Action& action) {
  // serve
  {
    auto* cmd = app.add_subcommand("serve", "run the coordinator: a ROUTER socket in front of the database");
    auto db = std::make_shared<std::string>(), bind = std::make_shared<std::string>("tcp://127.0.0.1:5555");
    auto o = std::make_shared<broker::BrokerOptions>();
    cmd->add_option("--db", *db, "the SQLite database (created when missing; on local disk, not NFS)")->required();
    cmd->add_option("--bind", *bind, "endpoint to bind (loopback unless --insecure)");
    cmd->add_flag("--insecure", o->insecure, "allow a non-loopback bind without encryption");
    auto curve_secret = std::make_shared<std::string>(), authorized = std::make_shared<std::string>();
    auto* secret = cmd->add_option("--curve-secret", *curve_secret,
                                   "CURVE: the coordinator's secret key file, from `sprout keygen`");
    auto* keys = cmd->add_option("--authorized-keys", *authorized,
                                 "CURVE: a directory of the *.pub files of the workers and clients let in");
    secret->needs(keys);
    keys->needs(secret);
    cmd->add_option("--lease-s", o->lease_s, "lease length in seconds")->check(CLI::Range(1.0, 86400.0));
    cmd->add_option("--heartbeat-ms", o->heartbeat_ms, "worker heartbeat interval (the shortest)")->check(CLI::Range(50, 60000));
    cmd->add_option("--max-heartbeats", o->max_heartbeats_per_s,
                    "heartbeats a second from all workers together: the interval grows past this (0: fixed)")
        ->check(CLI::Range(0, 1000000));
    cmd->add_option("--liveness", o->liveness, "heartbeats missed before a worker is lost")->check(CLI::Range(2, 100));
    cmd->add_option("--max-attempts", o->max_attempts, "lease expiries or failures before a job fails")->check(CLI::Range(1, 100));
    auto http = std::make_shared<HttpOptions>();
    add_http_options(cmd, *http);
    cmd->callback([&action, db, bind, o, curve_secret, authorized, http] {
      action = [db, bind, o, curve_secret, authorized, http] {
        util::setup_logging("info");
        install_stop_handlers();
        if (!curve_secret->empty()) o->curve = channel::load_server_curve(*curve_secret, *authorized);
        auto store = store::Store::open(*db);
        o->endpoint = *bind;
        if (!http->address.empty()) o->board = std::make_shared<status::LiveBoard>();
        broker::Broker b(store, *o);
        std::printf("sprout: serving %s on %s\n", db->c_str(), b.endpoint().c_str());
        std::fflush(stdout);
        const auto dashboard = start_dashboard(*db, o->board, *http, o->insecure);
        b.run(g_stop);
        return kExitOk;
      };
    });
  }
  // submit
  {
    auto* cmd = app.add_subcommand("submit", "validate, expand and queue a sweep file");
    auto file = std::make_shared<std::string>();
    auto target = std::make_shared<Target>();
    cmd->add_option("FILE", *file, "the sweep file")->required();
    target->add(cmd);
    cmd->callback([&action, file, target] {
      action = [file, target] {
        const nlohmann::json sweep = sweep::read_sweep_document(*file);
        if (!target->db.empty()) {
          const auto parsed = sweep::parse_sweep(sweep, *file);
          auto store = store::Store::open(target->db);
          const auto stored = ingest::store_sweep(store, parsed, util::read_text_file(*file, "the sweep file"),
                                                  util::unix_now());
          std::printf("sweep %s: %zu jobs, %lld new, %lld new memberships\n", parsed.name.c_str(), stored.jobs,
                      static_cast<long long>(stored.report.new_jobs),
                      static_cast<long long>(stored.report.new_memberships));
          return kExitOk;
        }
        const auto reply = ask(*target, protocol::make_message(protocol::msg::kSubmit,
                                                               {{"text", util::read_text_file(*file, "the sweep file")},
                                                                {"source", *file}}));
        std::printf("sweep %s: %lld jobs, %lld new, %lld new memberships\n", reply.string_field("sweep").c_str(),
                    static_cast<long long>(reply.int_field("jobs")), static_cast<long long>(reply.int_field("new_jobs")),
                    static_cast<long long>(reply.int_field("new_memberships")));
        return kExitOk;
      };
    });
  }
  // status
  {
    auto* cmd = app.add_subcommand("status", "progress per sweep, workers, throughput and ETA");
    auto sweep_name = std::make_shared<std::string>();
    auto target = std::make_shared<Target>();
    auto json = std::make_shared<bool>(false), watch = std::make_shared<bool>(false);
    cmd->add_option("SWEEP", *sweep_name, "only this sweep");
    target->add(cmd);
    cmd->add_flag("--json", *json, "one JSON object");
    cmd->add_flag("--watch", *watch, "redraw every 2 s until interrupted");
    cmd->callback([&action, sweep_name, target, json, watch] {
      action = [sweep_name, target, json, watch] {
        install_stop_handlers();
        do {
          nlohmann::json status;
          if (!target->db.empty()) {
            auto store = open_for_query(target->db);  // a bad file is bad input, as for `query`
            status = status::status_body(status::sweeps_status(store, *sweep_name),
                                         status::stored_snapshot(store, util::unix_now()), util::unix_now());
          } else {
            nlohmann::json req = protocol::make_message(protocol::msg::kStatus);
            if (!sweep_name->empty()) req["sweep"] = *sweep_name;
            status = ask(*target, req).body;
          }
          if (*json) {
            std::printf("%s\n", nlohmann::json{{"sweeps", status["sweeps"]}, {"workers", status["workers"]},
                                               {"throughput_per_h", status.value("throughput_per_h", 0.0)},
                                               {"eta_s", status.value("eta_s", -1.0)}}.dump().c_str());
          } else {
            if (*watch) std::printf("\033[2J\033[H");
            print_status(status);
          }
          std::fflush(stdout);
          for (int i = 0; *watch && i < 20 && !g_stop; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
        } while (*watch && !g_stop);
        return kExitOk;
      };
    });
  }
  // cancel, retry, drain
  {
    auto* cmd = app.add_subcommand("cancel", "cancel a sweep's pending and running jobs (shared jobs stay)");
    auto name = std::make_shared<std::string>();
    auto target = std::make_shared<Target>();
    cmd->add_option("SWEEP", *name, "the sweep")->required();
    target->add(cmd);
    cmd->callback([&action, name, target] {
      action = [name, target] {
        if (!target->db.empty()) {
          auto store = store::Store::open(target->db);
          const auto r = store.cancel_sweep(*name, util::unix_now());
          if (!r) throw util::InputError("unknown sweep", {target->db, "SWEEP", *name, "a submitted sweep"});
          std::printf("cancelled %zu job(s)\n", r->size());
          return kExitOk;
        }
        const auto reply = ask(*target, protocol::make_message(protocol::msg::kCancelSweep, {{"sweep", *name}}));
        std::printf("cancelled %lld job(s)\n", static_cast<long long>(reply.int_field("changed")));
        return kExitOk;
      };
    });
  }
  {
    auto* cmd = app.add_subcommand("retry", "put a sweep's failed (and with --diverged, diverged) jobs back in the queue");
    auto name = std::make_shared<std::string>();
    auto target = std::make_shared<Target>();
    auto diverged = std::make_shared<bool>(false);
    cmd->add_option("SWEEP", *name, "the sweep")->required();
    cmd->add_flag("--diverged", *diverged, "also re-run diverged jobs (their results are deleted)");
    target->add(cmd);
    cmd->callback([&action, name, target, diverged] {
      action = [name, target, diverged] {
        if (!target->db.empty()) {
          auto store = store::Store::open(target->db);
          const auto r = store.retry_sweep(*name, *diverged, util::unix_now());
          if (!r) throw util::InputError("unknown sweep", {target->db, "SWEEP", *name, "a submitted sweep"});
          std::printf("re-queued %lld job(s)\n", static_cast<long long>(*r));
          return kExitOk;
        }
        const auto reply = ask(*target,
                               protocol::make_message(protocol::msg::kRetrySweep, {{"sweep", *name}, {"diverged", *diverged}}));
        std::printf("re-queued %lld job(s)\n", static_cast<long long>(reply.int_field("changed")));
        return kExitOk;
      };
    });
  }
  {
    auto* cmd = app.add_subcommand("drain", "ask a worker to finish its jobs, take no new ones and exit");
    auto id = std::make_shared<std::string>();
    auto target = std::make_shared<Target>();
    cmd->add_option("WORKER", *id, "the worker id (see `sprout status`)")->required();
    target->add_remote(cmd);
    cmd->callback([&action, id, target] {
      action = [id, target] {
        const auto reply = ask(*target, protocol::make_message(protocol::msg::kDrainWorker, {{"worker_id", *id}}));
        std::printf("%s\n", reply.int_field("changed") ? "draining" : "no such worker");
        return reply.int_field("changed") ? kExitOk : kExitFailure;
      };
    });
  }
  // keygen
  {
    auto* cmd = app.add_subcommand("keygen", "write a CURVE key pair: PREFIX.key (secret, mode 0600) and PREFIX.pub");
    auto prefix = std::make_shared<std::string>();
    auto force = std::make_shared<bool>(false);
    cmd->add_option("--out", *prefix, "the files' path without extension, e.g. keys/coordinator")->required();
    cmd->add_flag("--force", *force, "replace existing files");
    cmd->callback([&action, prefix, force] {
      action = [prefix, force] {
        const auto keys = channel::generate_key_pair();
        channel::write_key_files(*prefix, keys, *force);
        std::printf("%s.key (secret) and %s.pub (public %s)\n", prefix->c_str(), prefix->c_str(),
                    keys.public_key.c_str());
        return kExitOk;
      };
    });
  }
}

}  // namespace sprout::cli

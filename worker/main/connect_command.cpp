// `sprout-worker connect ENDPOINT [--slots N] [--curve-server-key F --curve-secret F]`: the stateless worker of
// PROTOCOL.md section 3.
#include <thread>

#include "commands.hpp"
#include "sprout/client/client.hpp"

namespace sprout::worker {

void add_connect_command(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand("connect", "serve a coordinator: run leased jobs, one runner process per slot");
  auto options = std::make_shared<ClientOptions>();
  options->slots = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  cmd->add_option("ENDPOINT", options->endpoint, "the coordinator, e.g. tcp://127.0.0.1:5555")->required();
  cmd->add_option("--slots", options->slots, "jobs at once (default: the number of cores)")->check(CLI::Range(1, 4096));
  cmd->add_option("--id", options->worker_id, "worker id (default: host:pid:random)");
  cmd->add_flag("--exit-when-idle", options->exit_when_idle, "exit when no job has been offered for 3 s");
  auto server_key = std::make_shared<std::string>(), secret = std::make_shared<std::string>();
  auto* server = cmd->add_option("--curve-server-key", *server_key,
                                 "CURVE: the coordinator's public key file (with --curve-secret)");
  auto* own = cmd->add_option("--curve-secret", *secret, "CURVE: this worker's secret key file, from `sprout keygen`");
  server->needs(own);
  own->needs(server);
  cmd->callback([&action, options, server_key, secret] {
    action = [options, server_key, secret] {
      if (!secret->empty()) options->curve = channel::load_client_curve(*server_key, *secret);
      install_signal_handlers();
      options->info = default_worker_info();
      return run_client(*options);
    };
  });
}

}  // namespace sprout::worker

// `sprout-worker connect ENDPOINT [--slots N] [--curve-server-key F --curve-secret F] [--checkpoint-dir DIR]`: the
// stateless worker of PROTOCOL.md section 3.
#include <filesystem>
#include <thread>

#include "sprout/util/error.hpp"

#include "commands.hpp"
#include "sprout/client/client.hpp"

namespace sprout::worker {

namespace {

void prepare_checkpoint_dir(const CheckpointOptions& c) {
  if (c.every == 0 && c.every_s == 0.0)
    throw util::InputError("--checkpoint-dir needs an interval", {"", "--checkpoint-every", "0", "--checkpoint-every or --checkpoint-every-s above 0"});
  std::error_code error;
  std::filesystem::create_directories(c.dir, error);
  if (error || !std::filesystem::is_directory(c.dir))
    throw util::InputError("cannot use the checkpoint directory", {c.dir, "", error.message(), "a directory it can create or write"});
}

}  // namespace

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
  auto& checkpoints = options->checkpoints;
  checkpoints.every_s = 300.0;
  auto* dir = cmd->add_option("--checkpoint-dir", checkpoints.dir,
                              "save each job's whole state in DIR/JOB_ID.state, and continue a job handed back or "
                              "lost elsewhere from its checkpoint (a shared directory on a cluster)");
  cmd->add_option("--checkpoint-every", checkpoints.every, "learning episodes between checkpoints (default: by time only)")
      ->check(CLI::NonNegativeNumber)
      ->needs(dir);
  cmd->add_option("--checkpoint-every-s", checkpoints.every_s,
                  "seconds between checkpoints, at the next episode's end (default 300; 0: by episodes only)")
      ->check(CLI::NonNegativeNumber)
      ->needs(dir);
  cmd->add_flag("--keep-checkpoints", options->keep_checkpoints, "keep a finished job's checkpoint")->needs(dir);
  cmd->callback([&action, options, server_key, secret] {
    action = [options, server_key, secret] {
      if (!secret->empty()) options->curve = channel::load_client_curve(*server_key, *secret);
      if (!options->checkpoints.dir.empty()) prepare_checkpoint_dir(options->checkpoints);
      install_signal_handlers();
      options->info = default_worker_info();
      return run_client(*options);
    };
  });
}

}  // namespace sprout::worker

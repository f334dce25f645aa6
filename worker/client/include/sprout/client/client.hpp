#pragma once
// The stateless worker of PROTOCOL.md section 3: registers with READY, runs leased jobs one per runner
// process and slot, heartbeats with progress, keeps each finished job's RESULT (or FAILED) until the
// coordinator acknowledges it and sends it again after reconnecting, reconnects with capped, jittered backoff.
// SIGTERM/SIGINT: hand every job back and exit within 5 s (a second signal exits at once); SIGUSR1 or DRAIN:
// finish the current jobs, take no new ones, exit.
#include <chrono>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "sprout/channel/curve.hpp"
#include "sprout/client/job_process.hpp"

namespace sprout::worker {

struct ClientOptions {
  std::string endpoint;                     // the coordinator's ROUTER, e.g. tcp://127.0.0.1:5555
  int slots = 1;                            // jobs at once
  std::string worker_id;                    // empty: host:pid:random
  nlohmann::json info = nlohmann::json::object();  // free-form worker_info (host, Slurm ids, ...)
  bool exit_when_idle = false;              // exit once no job is running and none is offered for idle_exit
  std::chrono::milliseconds idle_exit{3000};
  std::optional<channel::ClientCurve> curve;  // CURVE: the coordinator's public key and this worker's key pair
  // Checkpoints (PROTOCOL.md 3.7): with a directory, every job saves its state there (resume_from unused) and a
  // leased job continues from the checkpoint its LEASE names, or from the directory's, when one loads.
  CheckpointOptions checkpoints;
  bool keep_checkpoints = false;  // keep a job's checkpoint after its RESULT is acknowledged
};

// Installs the SIGTERM/SIGINT/SIGUSR1 handlers the client reacts to. Call once before run_client.
void install_signal_handlers();

// Runs until drained, signalled or (with exit_when_idle) idle. Returns the process exit code.
int run_client(const ClientOptions& options);

// Default worker_info: host name, pid, and the Slurm job, array and node variables when present.
nlohmann::json default_worker_info();

}  // namespace sprout::worker

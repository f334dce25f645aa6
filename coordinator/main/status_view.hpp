#pragma once
// The human view of a status object (the STATUS_REPLY fields).
#include <nlohmann/json.hpp>

namespace sprout::cli {

// Prints a table of sweeps (total, pending, running, done, failed, diverged, cancelled), then the workers
// with their Slurm ids and running jobs, then throughput and ETA.
void print_status(const nlohmann::json& status);

}  // namespace sprout::cli

#pragma once
// Small helpers the sprout-worker commands share: reading --param and files, loading a result with its job
// spec, JSON reals, and finding programs on PATH. Everything that reads user input throws util::InputError
// naming what was read, where, and what was expected.
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "sprout/envs/env.hpp"
#include "sprout/protocol/job_spec.hpp"
#include "sprout/protocol/result.hpp"
#include "sprout/runner/replay.hpp"

namespace sprout::worker {

// JSON whose objects keep their keys in insertion order (the documented line formats).
using ojson = nlohmann::ordered_json;

// Parses "--param KEY=VALUE" items (VALUE a number, true or false) and validates them against `env_name`'s
// parameters (unknown env or key, out of bounds -> InputError). Returns the given values only (not resolved).
envs::EnvParams parse_env_params(const std::string& env_name, const std::vector<std::string>& items);

// A real as JSON: a number (printed with digits that read back bit for bit), or the strings "NaN", "Infinity",
// "-Infinity" as in result files.
ojson json_real(double x);
// An array of json_real.
ojson json_reals(std::span<const double> xs);

// A result file with the job spec it ran: the spec from the result's "spec" field, or from `job_path` (then
// its job id must equal the result's).
struct LoadedResult {
  protocol::JobResult result;
  protocol::JobSpec spec;
  std::string spec_source;  // where the spec came from: "RESULT (spec field)" or the job file
};
// Throws InputError naming the file when it cannot be read or parsed, when the result has no spec and no job
// file is given, or when the job file is not the result's job.
LoadedResult load_result(const std::string& result_path, const std::optional<std::string>& job_path);

// "best" or "final" ("last" is final's other name, as in `sprout env render --db`) as a runner::Policy. Throws
// InputError otherwise.
runner::Policy parse_policy(const std::string& text);
// The --policy flag's check: best, final or last, the value becoming best or final.
CLI::CheckedTransformer policy_names();
// The snapshot of `result` that `policy` names.
const protocol::ActorSnapshot& policy_actor(const protocol::JobResult& result, runner::Policy policy);

}  // namespace sprout::worker

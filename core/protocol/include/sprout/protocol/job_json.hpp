#pragma once
// The JSON form of a job spec: strict parsing with defaults filled in, the canonical form, and the job id.
// PROTOCOL.md ("Job spec") is the contract; this is its implementation. All functions are thread-safe.
#include <string>

#include <nlohmann/json.hpp>

#include "sprout/protocol/job_spec.hpp"

namespace sprout::protocol {

// Parses and validates a job spec, filling every default (env parameters from the catalogue) and canonicalising
// what does not affect the run (see PROTOCOL.md): a spec with transfer method none gets the default development
// section, a method other than ewc the default EWC parameters, and a plan's stages are sorted.
// Throws util::InputError naming `source_name`, the JSON path, the value and what was expected, on any unknown
// key, wrong type, value out of bounds (NaN included), unknown env, env parameter or limb group, or an
// inconsistent plan, pi_plus or trigger.
JobSpec parse_job_spec(const nlohmann::json& j, const std::string& source_name);

// The defaults of job spec version V (kOldestJobSpecVersion..kJobSpecVersion) that parse_job_spec starts from,
// before it fills in the env's parameters; JobSpec{} holds the newest version's.
JobSpec default_job_spec(int spec_version);

// Reads the file at `path` (JSON) and parses it as above. Throws util::InputError when the file cannot be read,
// is not valid JSON (the message gives the byte offset) or is not a valid job spec.
JobSpec load_job_spec(const std::string& path);

// The canonical form of a spec, equal to parse_job_spec of any equivalent JSON. Throws util::InputError (source
// "<job spec>") when the spec is invalid.
JobSpec canonicalize(const JobSpec& spec);

// The canonical JSON of a spec: every default filled in, reals always as JSON reals (1.0), integers as
// integers, pi_plus as a full vector, "development": null for transfer method none, "ewc": null unless the
// method is ewc, only the chosen algorithm's params. parse_job_spec(to_json(x)) == canonicalize(x).
// Throws util::InputError when the spec is invalid.
nlohmann::json to_json(const JobSpec& spec);

// canonical_dump(to_json(spec)): compact, keys sorted bytewise, PROTOCOL.md's number format.
std::string canonical_text(const JobSpec& spec);

// The canonical text of any JSON value: nlohmann's compact dump(), except that each real is written with the
// shortest digits that read back to the same double (std::to_chars; nlohmann's Grisu2 is sometimes one digit
// longer), laid out as dump() lays it out (0.001, 1e-05, 1.0, 1e+15). Throws std::invalid_argument on a
// non-finite real.
std::string canonical_dump(const nlohmann::json& value);

// The job id: the first 32 lower-case hex digits of SHA-256(canonical_text(spec)).
std::string job_id(const JobSpec& spec);

// Whether `text` can name a job or configuration: min_size to 32 lower-case hex digits (an id or a prefix of one).
bool is_id_prefix(const std::string& text, std::size_t min_size);

// The id of a job's run whatever its length: 32 hex digits of SHA-256("run " + the canonical text with
// budget.learning_episodes at its maximum, 10^8). Jobs that differ
// only in that budget share it, and the shorter one's curves are a prefix of the longer one's (nothing in a run
// depends on its budget), so a checkpoint of either continues the other (PROTOCOL.md 3.7).
std::string run_id(const JobSpec& spec);

// Text names of the enums, as they appear in the JSON form.
const char* algorithm_name(Algorithm a);
const char* transfer_method_name(TransferMethod m);

}  // namespace sprout::protocol

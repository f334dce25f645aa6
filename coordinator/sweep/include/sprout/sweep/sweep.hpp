#pragma once
// Sweep files and their expansion into jobs (DESIGN.md "The flow of one sweep"; sweeps/README.md is the format).
// A sweep file is parsed once, at the edge, into a SweepFile (structure and types checked); expand() then builds
// every job spec (base, block assignments, axes, plan, seed), validates it with protocol::parse_job_spec and
// gives each its canonical text and job id. Nothing partial: both either succeed completely or throw
// util::InputError naming the file, the JSON path in it, the value and what was expected.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sprout/protocol/job_spec.hpp"
#include "sprout/sweep/plan_generator.hpp"
#include "sprout/sweep/scoring.hpp"

namespace sprout::sweep {

// One dotted key set to one value, e.g. "transfer.ewc.beta" = 0.1: the value replaces that job spec JSON node.
struct Assignment {
  std::string key;           // dotted: "env.params.max_steps"
  nlohmann::json value;      // the JSON that replaces the node
  std::string path;          // where the value is in the sweep file ("/grid/0/set/transfer.method")
};

// One axis of a block's cartesian product.
struct Axis {
  std::string key;                    // dotted key
  std::vector<nlohmann::json> values; // non-empty
  std::string path;                   // "/grid/1/axes/transfer.ewc.beta" (value i at path + "/i")
};

// A partial assignment: a job whose spec matches every key is dropped.
struct Exclusion {
  std::vector<Assignment> keys;  // non-empty
  std::string path;              // "/exclude/0" or "/grid/2/exclude/1"
};

// The seeds of a block (or the file's default for its blocks).
struct SeedList {
  std::vector<std::uint64_t> seeds;  // distinct, each in [0, 2^53 - 1]
  std::string path;                  // "/seeds" or "/grid/0/seeds"
};

// One development plan of a block.
struct PlanOption {
  nlohmann::json plan;  // the development.plan JSON
  std::string label;    // plan_label() of it, for assignment strings
  std::string path;     // "/grid/0/plans/explicit/3", or "/grid/0/plans/generate" for a generated one
};

// A block's plans: listed or generated.
struct PlanChoice {
  std::vector<PlanOption> options;          // empty: the block does not set development.plan
  std::optional<PlanGeneration> generation; // set when generated; options are then its plans
  // A stage-wise search (a halving block only): options are the first race's plans (stage_candidates after
  // stagewise_start); the coordinator adds each later race's when the one before has closed.
  bool stagewise = false;
  std::vector<std::string> groups;          // generation: the chosen groups (ties included), for env checks
  std::string path;                         // "/grid/0/plans"
};

// A search instead of the full grid (issue 12; sweeps/README.md "Searches"): seed-aware asynchronous successive
// halving. The block's configurations run all their seeds to the first rung's budget; the coordinator admits the
// best fraction of those that completed a rung to the next (their seeds continue from their checkpoints), ranked
// by the score of the median over seeds, as `sprout query best --by` ranks them.
struct Halving {
  std::vector<int> rungs;       // increasing learning-episode budgets, the last the full one
  double keep = 1.0 / 3.0;      // the fraction admitted to the next rung
  Score score = Score::final;    // which score of the median curve ranks
  Metric metric = Metric::best;  // the curve scored, as `sprout query best --metric`
  bool admit_ties = false;      // admit those tied exactly with the last one admitted (plans sharing a first stage)
  // Per rung, how many of the block's seeds run it (empty: all of them at every rung). A promoted configuration's
  // seeds continue and the next ones of seed_pool start at episode 0: the last decisions, among few
  // configurations, see more seeds (bench_search).
  std::vector<int> seeds;
  std::vector<std::uint64_t> seed_pool;  // the block's seeds, in order: rung k runs the first seeds[k]
  std::string path;             // "/grid/0/halving"
};

// The rung of a halving block's job with `episodes` learning episodes, or -1 when it is none of the rungs.
int rung_of(const Halving& h, int episodes);

// One block of the grid: a cartesian product over its axes, plans and seeds, on top of the base.
struct Block {
  std::string name;                 // unique in the file; defaults to "block<i>"
  std::string path;                 // "/grid/<i>"
  std::vector<Assignment> set;      // fixed assignments
  std::vector<Axis> axes;           // in key order
  PlanChoice plans;
  std::optional<SeedList> seeds;    // overrides the file's
  std::vector<Exclusion> exclude;   // in addition to the file's
  std::optional<Halving> halving;   // a search: its jobs are the first rung's (budget.learning_episodes = rungs[0])
};

// A parsed sweep file.
struct SweepFile {
  std::string source;                // the file name (or the name given to parse_sweep), used in every error
  std::string name;                  // [A-Za-z0-9._-]+
  std::string description;
  int priority = 0;                  // higher runs first; in [-1000000, 1000000]
  nlohmann::json base = nlohmann::json::object();  // a partial job spec
  std::vector<Block> grid;           // non-empty; the union of the blocks' jobs
  std::optional<SeedList> seeds;     // default seeds of every block
  std::vector<Exclusion> exclude;    // apply to every block
  // The job spec version its jobs are read in (which defaults fill the keys they leave out): base.spec_version
  // when the file names it, else unset until settle_spec_version.
  std::optional<int> spec_version;
};

// Fixes the version a sweep's jobs are read in, so that a file expands into the same jobs after an upgrade: the
// version a stored sweep of that name was first stored with (`stored`), else the file's, else the newest. Sets
// base.spec_version. Throws util::InputError (at /base/spec_version) when the file names another version than
// the stored sweep's.
void settle_spec_version(SweepFile& sweep, std::optional<int> stored);

// Where a job came from: a block and the values of its axes and plan (the seed excluded), e.g.
// {"dl-ewc", "algorithm.params.tau=0.01 transfer.ewc.beta=0.1 plan=[][ankles][knees]"}.
struct JobLabel {
  std::string block;
  std::string assignment;  // "" when the block has no axis and no plan

  bool operator==(const JobLabel&) const = default;
};

// One distinct job of a sweep.
struct ExpandedJob {
  std::string id;                 // protocol::job_id(spec)
  protocol::JobSpec spec;         // canonical (protocol::parse_job_spec of the assembled JSON)
  std::string canonical_text;     // protocol::canonical_text(spec)
  std::string configuration_id;   // configuration_id(spec): the job id of the spec with seed 0
  std::vector<JobLabel> labels;   // every (block, assignment) that produced it, in expansion order, no repeats
};

// The expanded job of a lone spec (a search's next rung, a test's store): its id, canonical text and configuration
// id computed from it, under one label.
ExpandedJob expanded_job(protocol::JobSpec spec, JobLabel label);

// What one block contributed.
struct BlockCount {
  std::string name;
  std::size_t combinations = 0;  // axes product x plans x seeds
  std::size_t excluded = 0;      // combinations dropped by an exclusion
  std::size_t jobs = 0;          // distinct jobs of the block (after exclusion and dedup)
  std::size_t new_jobs = 0;      // of those, jobs that no earlier block produced
  std::size_t plans = 0;         // plans of the block (listed or generated; 0 when it sets none)
  bool plans_generated = false;  // the plans were generated
};

// The expansion of a sweep file.
struct Expansion {
  std::vector<ExpandedJob> jobs;   // distinct by id, in order of first appearance
  std::vector<BlockCount> blocks;  // one per block, in file order
  std::size_t plans_generated = 0; // plans generated over all blocks (listed plans not counted)
  std::size_t configurations = 0;  // distinct configuration ids among the jobs
};

inline constexpr std::size_t kMaxCombinations = 1000000;  // per sweep; more is a typo, not a grid

// The JSON document of the sweep file at `path` (// and /* */ comments allowed), unparsed as a sweep (`sprout
// submit` sends it as it is). Throws util::InputError when it cannot be read or is not JSON (with the byte offset).
nlohmann::json read_sweep_document(const std::string& path);
// Reads and parses the sweep file at `path`: parse_sweep(read_sweep_document(path), path).
SweepFile load_sweep_file(const std::string& path);

// Parses a sweep document; `source` names it in errors. Checks structure, types, unknown keys, dotted key
// syntax, key overlaps inside a block, seeds, plan lists and plan generation (group names unique, ties within
// the groups, at most kMaxGeneratedPlans plans). Values of job spec fields are checked by expand().
// Throws util::InputError. Thread-safe.
SweepFile parse_sweep(const nlohmann::json& document, const std::string& source);

// Expands every block into job specs, validates each with protocol::parse_job_spec (errors are reported at the
// sweep file path that set the offending field, with the block and assignment in the message), applies the
// exclusions and deduplicates by job id. Throws util::InputError on any invalid job, a limb group unknown to a
// job's env, an exclusion key that names no field of any job, a block with no job left, or more than
// kMaxCombinations combinations; nothing is returned then. Deterministic: the same file gives the same jobs in
// the same order. Thread-safe.
Expansion expand(const SweepFile& sweep);

// expand() as a stream, for sweeps too big to hold: `on_job` gets each distinct job once, at its first
// appearance (its labels hold that first label), and `on_repeat` (optional) the index of an earlier job (in the
// order of on_job calls) that a later combination produced again, with that combination's label. Memory is a
// few dozen bytes per job. Returns the counts, with `jobs` empty. Throws as expand() does, possibly after calls
// to on_job: a caller storing the jobs as they come does so inside a transaction.
Expansion expand_each(const SweepFile& sweep, const std::function<void(ExpandedJob&&)>& on_job,
                      const std::function<void(std::size_t, const JobLabel&)>& on_repeat = nullptr);

// The values of `block`'s axes and its plan label in an assignment label it produced (JobLabel::assignment), in the
// block's order: (axis key, value) and ("plan", label). A plan not among the block's options (a later stage-wise
// race's) is read from the label's word; a value not found is null.
std::vector<std::pair<std::string, nlohmann::json>> assignment_values(const Block& block, const std::string& assignment);

// The configuration id of a spec: protocol::job_id of the spec with its seed set to 0 (so jobs differing only in
// their seed share it, and the seed-0 job's id equals it).
std::string configuration_id(const protocol::JobSpec& spec);

// The expansion as JSON: {"sweep", "priority", "total_jobs", "configurations", "plans_generated", "blocks": [...],
// "jobs": [{"id", "configuration", "block", "assignment", "labels": [{"block", "assignment"}], "spec"}]} where
// "block"/"assignment" are the first label and "spec" is the canonical job spec JSON.
nlohmann::json expansion_to_json(const SweepFile& sweep, const Expansion& expansion);

}  // namespace sprout::sweep

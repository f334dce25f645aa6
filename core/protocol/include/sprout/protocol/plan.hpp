#pragma once
// A development plan resolved to dims: the stage at which each observation and action dim of the job's env is
// enabled, through the env catalogue's limb groups (REFERENCE.md 7.4, DESIGN.md "Development plans").
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "sprout/protocol/job_spec.hpp"

namespace sprout::protocol {

// Stage 0 is enabled at the first learning episode (not a transfer); stage k > 0 by the k-th transfer.
// A dim named in stage k is enabled at stage k; a dim named in no stage is always enabled (stage 0).
struct ResolvedPlan {
  std::vector<int> state_stage;   // one entry per observation dim
  std::vector<int> action_stage;  // one entry per action dim
  int num_stages = 1;             // plan.size(); 1 for transfer method none (everything at stage 0)

  bool operator==(const ResolvedPlan&) const = default;
};

// Resolves spec.development.plan for spec.env (dims follow the env's parameters, e.g. point_mass "dims").
// For transfer method none every dim is at stage 0 and num_stages is 1, whatever the plan says.
// Throws util::InputError naming `source_name` and the JSON path (/env/name, /development/plan/K/I) when the env
// is unknown, a group is not one of the env's limb groups or names a dim the env does not have, a dim is named
// twice, a group's action part is staged before its state part, a stage after stage 0 enables no dim, or the
// plan is empty while the method is not none. Thread-safe (reads the immutable catalogue only).
ResolvedPlan resolve_plan(const JobSpec& spec, const std::string& source_name = "<job spec>");

// The text form of a stage entry: "group", "group.state" or "group.action".
std::string stage_entry_text(const StageEntry& entry);
// The entry of that text form, or nullopt for another text (an empty group, another part).
std::optional<StageEntry> stage_entry_from_text(std::string_view text);
// A stage as a job spec holds it (canonical): "g.state" with "g.action" becomes "g"; entries sorted by group name.
Stage normalize_stage(const Stage& stage);

}  // namespace sprout::protocol

#pragma once
// Generation of every valid development plan over chosen limb groups (DESIGN.md "Development plans",
// sweeps/README.md "Plan generation"). Pure combinatorics over names: whether the groups exist in an env is
// checked when a plan meets a job spec (sweep expansion).
//
// Rule. The units are the chosen groups, a tie (a list of groups) counting as one unit. At group level a unit
// is one part; with split, a unit has a state part and an action part. A plan assigns every part a stage
// 0..K (K >= 1) such that
//   - every stage 1..K holds at least one part (stages are consecutive; each transfer enables something),
//   - stage 0 holds any subset of the parts, empty included, but not all of them (at least one transfer);
//     with start_empty it holds none,
//   - a unit's action part is never in an earlier stage than its state part (the same stage is allowed).
// Every part ends up enabled; dims of groups not chosen are always enabled (protocol resolve_plan).
// Counts (n units): group level 2 F(n) - 1 plans, or F(n) with start_empty, where F is the ordered Bell
// (Fubini) number 1, 1, 3, 13, 75, 541 (n = 0..5): n = 1, 2, 3, 4 give 1, 5, 25, 149 (start_empty 1, 3, 13, 75).
// Split: n = 1 gives 3 (start_empty 2), n = 2 gives 51 (start_empty 26).
#include <cstddef>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sprout/protocol/job_spec.hpp"

namespace sprout::sweep {

using Plan = std::vector<protocol::Stage>;

// What to generate plans over.
struct PlanGeneration {
  std::vector<std::vector<std::string>> units;  // each unit: one group, or several tied groups that move together
  bool split = false;        // a unit's state and action parts are separate parts (action not before state)
  bool start_empty = false;  // stage 0 holds no part (every unit is enabled by a transfer)
};

inline constexpr std::size_t kMaxGeneratedPlans = 100000;  // more is a mistake, not a sweep
inline constexpr std::size_t kMaxPlanParts = 16;

// Every valid plan under the rule above, each once, in a fixed order (stage 0 subsets in increasing bitmask
// order of the parts, then the later stages likewise). Within a stage, entries are sorted as the canonical form
// sorts them; a unit with both parts in one stage is written "group", else "group.state" / "group.action".
// Throws std::length_error when there are more than `limit` plans or more than kMaxPlanParts parts, and
// std::invalid_argument when there is no unit or a unit has no group. Thread-safe.
std::vector<Plan> generate_plans(const PlanGeneration& generation, std::size_t limit = kMaxGeneratedPlans);

// A stage-wise search (issue 12; sweeps/README.md "Stage-wise plan searches") picks a plan one stage at a time,
// for plan spaces too large to enumerate: each race fixes one more stage. A race's candidates are the stages
// `fixed` so far, then a choice S of the next stage, then every part left in one last stage: [fixed..., S, rest].
// stagewise_start is the first race's `fixed`: none, or the empty stage 0 with start_empty.
Plan stagewise_start(const PlanGeneration& generation);

// The plans of the race after `fixed`, in a fixed order (S in increasing bitmask order of the parts). S is any
// subset of what is left (the empty one too in stage 0) that keeps the split order, but never all of it: that
// plan, [fixed..., rest], is the previous race's candidate (in the first race after an empty stage 0, which has
// none, [[], all] is a candidate). Every plan of a race is valid under generate_plans' rule, and no plan is in two
// races. Empty when nothing is left to split. Throws as generate_plans does, and std::invalid_argument when
// `fixed` names a group that is none of the units'.
std::vector<Plan> stage_candidates(const PlanGeneration& generation, const Plan& fixed);

// The JSON form of a plan (the job spec's development.plan; for a generated plan, its canonical form).
nlohmann::json plan_to_json(const Plan& plan);

// A short text form of a plan for labels: each stage in brackets, entries comma-separated:
// "[][ankles][knees.state][knees.action]".
std::string plan_label(const Plan& plan);

}  // namespace sprout::sweep

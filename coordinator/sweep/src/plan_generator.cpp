#include "sprout/sweep/plan_generator.hpp"

#include <algorithm>
#include <cstdint>
#include <stdexcept>

#include "sprout/protocol/plan.hpp"

namespace sprout::sweep {
namespace {

using Mask = std::uint32_t;

// Parts are numbered: group level, part i is unit i; split, part 2i is unit i's state and 2i+1 its action.
std::size_t parts_of(const PlanGeneration& g) { return g.units.size() * (g.split ? 2 : 1); }
Mask all_parts(const PlanGeneration& g) { return static_cast<Mask>((Mask{1} << parts_of(g)) - 1); }

// With split, every action part in `chosen` has its state part in `placed | chosen`.
bool order_ok(const PlanGeneration& g, Mask chosen, Mask placed) {
  if (!g.split) return true;
  const Mask have = placed | chosen;
  for (std::size_t u = 0; u < g.units.size(); ++u) {
    const Mask state = Mask{1} << (2 * u), action = Mask{1} << (2 * u + 1);
    if ((chosen & action) && !(have & state)) return false;
  }
  return true;
}

protocol::Stage to_stage(const PlanGeneration& g, Mask m) {
  std::vector<std::pair<std::string, protocol::StageEntry::Part>> entries;
  for (std::size_t u = 0; u < g.units.size(); ++u) {
    protocol::StageEntry::Part part;
    if (!g.split) {
      if (!(m & (Mask{1} << u))) continue;
      part = protocol::StageEntry::Part::both;
    } else {
      const bool state = m & (Mask{1} << (2 * u)), action = m & (Mask{1} << (2 * u + 1));
      if (!state && !action) continue;
      part = state && action ? protocol::StageEntry::Part::both
                             : (state ? protocol::StageEntry::Part::state : protocol::StageEntry::Part::action);
    }
    for (const auto& group : g.units[u]) entries.emplace_back(group, part);
  }
  std::sort(entries.begin(), entries.end());
  protocol::Stage stage;
  for (auto& [group, part] : entries) stage.push_back({group, part});
  return stage;
}

// The parts a stage holds; throws std::invalid_argument for an entry that is no part of the generation.
Mask to_mask(const PlanGeneration& g, const protocol::Stage& stage) {
  Mask m = 0;
  for (const auto& entry : stage) {
    std::size_t u = 0;
    while (u < g.units.size() && std::find(g.units[u].begin(), g.units[u].end(), entry.group) == g.units[u].end()) ++u;
    if (u == g.units.size()) throw std::invalid_argument("\"" + entry.group + "\" is none of the plan's groups");
    if (!g.split) {
      m |= Mask{1} << u;
      continue;
    }
    if (entry.part != protocol::StageEntry::Part::action) m |= Mask{1} << (2 * u);
    if (entry.part != protocol::StageEntry::Part::state) m |= Mask{1} << (2 * u + 1);
  }
  return m;
}

// Submasks of `set` in increasing order: s = (s - set) & set steps through them, from the empty one.
template <typename F>
void for_each_subset(Mask set, F&& f) {
  Mask s = 0;
  do {
    f(s);
    s = (s - set) & set;
  } while (s != 0);
}

struct Enumerator {
  const PlanGeneration& g;
  std::size_t limit;
  Mask all;
  std::vector<Mask> stages;  // the current partial plan, one mask per stage
  std::vector<Plan> out;

  // Later stages: every non-empty subset of what is left, in increasing bitmask order.
  void later(Mask placed) {
    if (placed == all) {
      emit();
      return;
    }
    for_each_subset(all & ~placed, [&](Mask s) {
      if (s == 0 || !order_ok(g, s, placed)) return;
      stages.push_back(s);
      later(placed | s);
      stages.pop_back();
    });
  }

  void run() {
    // Stage 0: any subset but the whole set (at least one transfer), or the empty set only.
    for_each_subset(g.start_empty ? 0 : all, [&](Mask s0) {
      if (s0 == all || !order_ok(g, s0, 0)) return;
      stages.assign(1, s0);
      later(s0);
    });
  }

  void emit() {
    if (out.size() >= limit)
      throw std::length_error("more than " + std::to_string(limit) + " plans");
    Plan plan;
    for (Mask m : stages) plan.push_back(to_stage(g, m));
    out.push_back(std::move(plan));
  }
};

void check_generation(const PlanGeneration& g) {
  if (g.units.empty()) throw std::invalid_argument("plan generation needs at least one unit");
  for (const auto& u : g.units)
    if (u.empty()) throw std::invalid_argument("a plan generation unit has no group");
  if (parts_of(g) > kMaxPlanParts)
    throw std::length_error(std::to_string(parts_of(g)) + " parts (at most " + std::to_string(kMaxPlanParts) + ")");
}

}  // namespace

std::vector<Plan> generate_plans(const PlanGeneration& generation, std::size_t limit) {
  check_generation(generation);
  Enumerator e{generation, limit, all_parts(generation), {}, {}};
  e.run();
  return std::move(e.out);
}

Plan stagewise_start(const PlanGeneration& generation) {
  return generation.start_empty ? Plan{protocol::Stage{}} : Plan{};
}

std::vector<Plan> stage_candidates(const PlanGeneration& g, const Plan& fixed) {
  check_generation(g);
  Mask placed = 0;
  for (const auto& stage : fixed) placed |= to_mask(g, stage);
  const Mask left = all_parts(g) & ~placed;
  const bool first = fixed == stagewise_start(g);
  std::vector<Plan> out;
  for_each_subset(left, [&](Mask s) {
    // Stage 0 may be empty; a later stage may not. Taking all that is left ends the plan, which only the first
    // race may: later, that plan is the one the race before picked.
    if ((s == 0 && !fixed.empty()) || (s == left && !(first && !fixed.empty())) || !order_ok(g, s, placed)) return;
    Plan plan = fixed;
    plan.push_back(to_stage(g, s));
    if (s != left) plan.push_back(to_stage(g, left & ~s));
    out.push_back(std::move(plan));
  });
  return out;
}

nlohmann::json plan_to_json(const Plan& plan) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& stage : plan) {
    nlohmann::json s = nlohmann::json::array();
    for (const auto& entry : stage) s.push_back(protocol::stage_entry_text(entry));
    out.push_back(std::move(s));
  }
  return out;
}

std::string plan_label(const Plan& plan) {
  std::string out;
  for (const auto& stage : plan) {
    out += "[";
    for (std::size_t i = 0; i < stage.size(); ++i) {
      if (i) out += ',';
      out += protocol::stage_entry_text(stage[i]);
    }
    out += "]";
  }
  return out;
}

}  // namespace sprout::sweep

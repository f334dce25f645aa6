#include "sprout/sweep/plan_generator.hpp"

#include <algorithm>
#include <cstdint>
#include <stdexcept>

#include "sprout/protocol/plan.hpp"

namespace sprout::sweep {
namespace {

using Mask = std::uint32_t;

// Parts are numbered: group level, part i is unit i; split, part 2i is unit i's state and 2i+1 its action.
struct Enumerator {
  const PlanGeneration& g;
  std::size_t limit;
  std::size_t parts;
  Mask all;
  std::vector<Mask> stages;  // the current partial plan, one mask per stage
  std::vector<Plan> out;

  // With split, every action part in `chosen` has its state part in `placed | chosen`.
  bool order_ok(Mask chosen, Mask placed) const {
    if (!g.split) return true;
    const Mask have = placed | chosen;
    for (std::size_t u = 0; u < g.units.size(); ++u) {
      const Mask state = Mask{1} << (2 * u), action = Mask{1} << (2 * u + 1);
      if ((chosen & action) && !(have & state)) return false;
    }
    return true;
  }

  // Later stages: every non-empty subset of what is left, in increasing bitmask order.
  void later(Mask placed) {
    if (placed == all) {
      emit();
      return;
    }
    const Mask left = all & ~placed;
    // Submasks of `left` in increasing order: s = (s - left) & left steps through them.
    for (Mask s = (0 - left) & left; s != 0; s = (s - left) & left) {
      if (!order_ok(s, placed)) continue;
      stages.push_back(s);
      later(placed | s);
      stages.pop_back();
    }
  }

  void run() {
    // Stage 0: any subset but the whole set (at least one transfer), or the empty set only.
    for (Mask s0 = 0; s0 < all; s0 = g.start_empty ? all : ((s0 - all) & all)) {
      if (order_ok(s0, 0)) {
        stages.assign(1, s0);
        later(s0);
      }
    }
  }

  void emit() {
    if (out.size() >= limit)
      throw std::length_error("more than " + std::to_string(limit) + " plans");
    Plan plan;
    for (Mask m : stages) {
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
      plan.push_back(std::move(stage));
    }
    out.push_back(std::move(plan));
  }
};

}  // namespace

std::vector<Plan> generate_plans(const PlanGeneration& generation, std::size_t limit) {
  if (generation.units.empty()) throw std::invalid_argument("plan generation needs at least one unit");
  for (const auto& u : generation.units)
    if (u.empty()) throw std::invalid_argument("a plan generation unit has no group");
  const std::size_t parts = generation.units.size() * (generation.split ? 2 : 1);
  if (parts > kMaxPlanParts)
    throw std::length_error(std::to_string(parts) + " parts (at most " + std::to_string(kMaxPlanParts) + ")");
  Enumerator e{generation, limit, parts, static_cast<Mask>((Mask{1} << parts) - 1), {}, {}};
  e.run();
  return std::move(e.out);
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

#include "sprout/protocol/plan.hpp"

#include <map>

#include "sprout/protocol/json_read.hpp"
#include "sprout/protocol/catalogue.hpp"
#include "sprout/util/error.hpp"

namespace sprout::protocol {
namespace {

using util::InputError;

std::string quoted(const std::string& s) { return detail::json(s).dump(); }

std::string group_list(const CatalogueEntry& entry) {
  std::string all;
  for (const auto& g : entry.limb_groups) all += (all.empty() ? "" : ", ") + g.name;
  return all.empty() ? "no limb groups (this env has none)" : "one of " + all + " (optionally with .state or .action)";
}

std::string stage_path(std::size_t k) { return "/development/plan/" + std::to_string(k); }
std::string entry_path(std::size_t k, std::size_t i) { return stage_path(k) + "/" + std::to_string(i); }

// Marks the dims of one group part as enabled at stage k; throws on a dim the env lacks or one named before.
struct DimMarker {
  const std::string& source;
  const char* kind;                       // "observation" or "action"
  const std::vector<std::string>& names;  // the catalogue's dim names (may be shorter than the dims)
  std::vector<int>& stage_of;
  std::vector<std::string> named_at;      // the entry path that named each dim

  int mark(const std::vector<int>& dims, int k, const std::string& path, const StageEntry& e) {
    if (named_at.empty()) named_at.resize(stage_of.size());
    for (int d : dims) {
      const std::string dim_text = std::string(kind) + " dim " + std::to_string(d) +
                                   (d >= 0 && d < static_cast<int>(names.size()) ? " (" + names[d] + ")" : "");
      if (d < 0 || d >= static_cast<int>(stage_of.size()))
        throw InputError("limb group \"" + e.group + "\" names " + dim_text + ", which this env does not have",
                         {source, path, quoted(stage_entry_text(e)),
                          "a group within the env's " + std::to_string(stage_of.size()) + " " + kind + " dims"});
      if (!named_at[d].empty())
        throw InputError("the plan names " + dim_text + " twice (first at " + named_at[d] + ")",
                         {source, path, quoted(stage_entry_text(e)), "each dim in at most one stage entry"});
      named_at[d] = path;
      stage_of[d] = k;
    }
    return static_cast<int>(dims.size());
  }
};

}  // namespace

std::optional<StageEntry> stage_entry_from_text(std::string_view text) {
  const auto dot = text.find('.');
  StageEntry e;
  e.group = std::string(text.substr(0, dot));
  if (dot != std::string_view::npos) {
    const std::string_view part = text.substr(dot + 1);
    if (part == "state") e.part = StageEntry::Part::state;
    else if (part == "action") e.part = StageEntry::Part::action;
    else return std::nullopt;
  }
  if (e.group.empty()) return std::nullopt;
  return e;
}

Stage normalize_stage(const Stage& stage) {
  std::map<std::string, int> parts;  // bit 1: state, bit 2: action
  for (const auto& e : stage)
    parts[e.group] |= e.part == StageEntry::Part::both ? 3 : (e.part == StageEntry::Part::state ? 1 : 2);
  Stage out;
  for (const auto& [group, bits] : parts)
    out.push_back({group, bits == 3 ? StageEntry::Part::both
                                    : (bits == 1 ? StageEntry::Part::state : StageEntry::Part::action)});
  return out;
}

std::string stage_entry_text(const StageEntry& entry) {
  switch (entry.part) {
    case StageEntry::Part::state: return entry.group + ".state";
    case StageEntry::Part::action: return entry.group + ".action";
    case StageEntry::Part::both: break;
  }
  return entry.group;
}

ResolvedPlan resolve_plan(const JobSpec& spec, const std::string& source) {
  const CatalogueEntry* entry = find_catalogue_entry(spec.env.name);
  if (!entry) {
    std::string all;
    for (const auto& e : env_catalogue()) all += (all.empty() ? "" : ", ") + e.name;
    throw InputError("unknown env", {source, "/env/name", quoted(spec.env.name), "one of " + all});
  }
  const CatalogueEntry resolved = resolved_entry(*entry, spec.env.params);  // the names and groups of its dims
  entry = &resolved;
  const EnvDims dims = resolved_dims(*entry, spec.env.params);
  ResolvedPlan out{std::vector<int>(dims.obs_dim, 0), std::vector<int>(dims.action_dim, 0), 1};
  if (spec.transfer.method == TransferMethod::none) return out;

  const auto& plan = spec.development.plan;
  if (plan.empty())
    throw InputError("transfer method " + std::string(spec.transfer.method == TransferMethod::ewc ? "ewc" : "initialization") +
                         " needs a development plan",
                     {source, "/development/plan", "[]", "a list of stages with at least stage 0"});
  out.num_stages = static_cast<int>(plan.size());

  DimMarker states{source, "observation", entry->observation_names, out.state_stage, {}};
  DimMarker actions{source, "action", entry->action_names, out.action_stage, {}};
  struct PartStages {
    int state = -1;
    int action = -1;
    std::string action_path;
    const StageEntry* action_entry = nullptr;
  };
  std::map<std::string, PartStages> parts;  // per group named in the plan

  for (std::size_t k = 0; k < plan.size(); ++k) {
    int enabled = 0;
    for (std::size_t i = 0; i < plan[k].size(); ++i) {
      const StageEntry& e = plan[k][i];
      const std::string path = entry_path(k, i);
      const CatalogueLimbGroup* group = nullptr;
      for (const auto& g : entry->limb_groups)
        if (g.name == e.group) group = &g;
      if (!group)
        throw InputError("unknown limb group \"" + util::shorten(e.group) + "\" for env " + entry->name,
                         {source, path, quoted(stage_entry_text(e)), group_list(*entry)});
      const int stage = static_cast<int>(k);
      auto& p = parts[e.group];
      if (e.part != StageEntry::Part::action) {
        enabled += states.mark(group->state, stage, path, e);
        p.state = stage;
      }
      if (e.part != StageEntry::Part::state) {
        enabled += actions.mark(group->action, stage, path, e);
        p.action = stage;
        p.action_path = path;
        p.action_entry = &e;
      }
    }
    if (k > 0 && enabled == 0) {
      detail::json texts = detail::json::array();
      for (const auto& e : plan[k]) texts.push_back(stage_entry_text(e));
      throw InputError("stage " + std::to_string(k) + " enables no dim", {source, stage_path(k), detail::show(texts),
                                                                         "at least one limb group part with dims"});
    }
  }
  for (const auto& [name, p] : parts)
    if (p.state >= 0 && p.action >= 0 && p.action < p.state)
      throw InputError("the action part of limb group \"" + name + "\" is staged before its state part (stage " +
                           std::to_string(p.state) + ")",
                       {source, p.action_path, quoted(stage_entry_text(*p.action_entry)),
                        "\"" + name + ".action\" in stage " + std::to_string(p.state) + " or later"});
  return out;
}

}  // namespace sprout::protocol

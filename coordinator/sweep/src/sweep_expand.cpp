// Expansion of a parsed sweep into jobs (the second half of sweep.hpp).
#include <algorithm>
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <set>
#include <unordered_map>
#include <unordered_set>

#include "dotted_key.hpp"
#include "reader.hpp"
#include "sprout/protocol/catalogue.hpp"
#include "sprout/protocol/job_json.hpp"
#include "sprout/sweep/sweep.hpp"
#include "sprout/util/error.hpp"
#include "sprout/util/sha256.hpp"

namespace sprout::sweep {
namespace {

using detail::At;
using detail::json;

// Which sweep file value set a job spec node: errors in the job are reported there.
struct Source {
  std::string pointer;  // the job spec node ("/algorithm/params/tau")
  std::string path;     // the sweep file path of the value
  bool append_suffix;   // an error below the node is reported below `path` too (false for generated plans)
  std::string key_path; // where the key itself is (an axis: without the value index), for unknown-key errors
};

// One point of a block's product, assembled into a job spec JSON.
struct Combination {
  json doc;
  std::vector<Source> sources;
  std::string assignment;  // the label's assignment
  std::string seed_text;   // "seed=3", or "" when the block gives no seeds
};

// An exclusion and, per key, whether the key named a field of any job it was checked against.
struct ExclusionUse {
  const Exclusion* exclusion;
  std::vector<bool> resolved;
};

// Appends `word` to a space-separated list.
void append_word(std::string& list, const std::string& word) {
  if (!list.empty()) list += ' ';
  list += word;
}

std::string value_text(const json& v) { return v.is_string() ? v.get<std::string>() : v.dump(); }

std::string hash32(const std::string& text) { return util::sha256_hex(text).substr(0, 32); }

// A job or configuration id (32 hex digits) as 16 bytes: the dedup tables of a million-job sweep stay small.
struct IdKey {
  std::uint64_t high = 0, low = 0;
  bool operator==(const IdKey&) const = default;
};
struct IdKeyHash {
  std::size_t operator()(const IdKey& k) const noexcept { return static_cast<std::size_t>(k.low); }  // sha-256 bits
};
IdKey id_key(const std::string& id) {
  return {std::stoull(id.substr(0, 16), nullptr, 16), std::stoull(id.substr(16, 16), nullptr, 16)};
}

// Where a job was first seen, and the last block that counted it.
struct Seen {
  std::uint32_t index = 0, block = 0;
};

Combination assemble(const SweepFile& sweep, const Block& block, const std::vector<std::size_t>& axis_index,
                     std::size_t plan_index, const SeedList* seeds, std::size_t seed_index) {
  Combination c;
  c.doc = sweep.base;
  const auto assign = [&](const std::string& key, const json& value, const std::string& path, bool suffix,
                          const std::string& key_path) {
    detail::assign_dotted(c.doc, key, value, At{&sweep.source, path});
    c.sources.push_back({detail::dotted_to_pointer(key), path, suffix, key_path});
  };
  for (const auto& a : block.set) assign(a.key, a.value, a.path, true, a.path);
  for (std::size_t i = 0; i < block.axes.size(); ++i) {
    const Axis& axis = block.axes[i];
    const json& value = axis.values[axis_index[i]];
    assign(axis.key, value, axis.path + "/" + std::to_string(axis_index[i]), true, axis.path);
    append_word(c.assignment, axis.key + "=" + value_text(value));
  }
  if (!block.plans.options.empty()) {
    const PlanOption& plan = block.plans.options[plan_index];
    assign("development.plan", plan.plan, plan.path, !block.plans.generation.has_value(), block.plans.path);
    append_word(c.assignment, "plan=" + plan.label);
  }
  if (seeds) {
    const std::uint64_t seed = seeds->seeds[seed_index];
    assign("seed", json(seed), seeds->path, false, seeds->path);
    c.seed_text = "seed=" + std::to_string(seed);
  }
  return c;
}

}  // namespace

std::vector<std::pair<std::string, json>> assignment_values(const Block& block, const std::string& assignment) {
  const std::string words = " " + assignment + " ";
  const auto has = [&](const std::string& word) { return words.find(" " + word + " ") != std::string::npos; };
  std::vector<std::pair<std::string, json>> out;
  for (const Axis& axis : block.axes) {
    json found;
    for (const json& v : axis.values)
      if (has(axis.key + "=" + value_text(v))) found = v;
    out.emplace_back(axis.key, found);
  }
  if (!block.plans.options.empty() || block.plans.generation) {
    json found;
    for (const PlanOption& plan : block.plans.options)
      if (has("plan=" + plan.label)) found = plan.label;
    if (found.is_null())
      if (const auto at = words.find(" plan="); at != std::string::npos)
        found = words.substr(at + 6, words.find(' ', at + 6) - at - 6);
    out.emplace_back("plan", found);
  }
  return out;
}

namespace {

// The context of a job in error messages: block "dl" (transfer.ewc.beta=0.1 seed=0). Values can be any size.
std::string job_context(const Block& block, const Combination& c) {
  std::string what = c.assignment;
  if (!c.seed_text.empty()) append_word(what, c.seed_text);
  return "block \"" + block.name + "\"" + (what.empty() ? "" : " (" + util::shorten(what) + ")");
}

// Re-throws a job spec error at the sweep file path that set the offending node.
[[noreturn]] void rethrow_in_sweep(const util::InputError& e, const SweepFile& sweep, const Block& block,
                                   const Combination& c) {
  const std::string& p = e.context().path;
  const bool unknown_key = e.message().rfind("unknown key", 0) == 0;
  std::string path;
  std::size_t best = 0;
  for (const auto& s : c.sources) {  // the most specific assignment at or above the node
    if (detail::pointer_is_prefix(s.pointer, p) && (path.empty() || s.pointer.size() > best)) {
      best = s.pointer.size();
      if (unknown_key && s.pointer == p)
        path = s.key_path;  // the key itself is wrong: name the axis (or set key), not one of its values
      else
        path = s.path + (s.append_suffix ? p.substr(s.pointer.size()) : "");
    }
  }
  if (path.empty())
    for (const auto& s : c.sources)  // an error reported at a node that contains an assignment
      if (detail::pointer_is_prefix(p, s.pointer) && !p.empty()) {
        path = s.path;
        break;
      }
  if (path.empty()) {  // from the base: its deepest node on the way
    std::string node = p;
    while (!node.empty() && !detail::find_pointer(sweep.base, node)) node = node.substr(0, node.rfind('/'));
    path = node.empty() ? block.path : "/base" + node;
  }
  const std::string message = e.message() + " [in " + job_context(block, c) + ", job spec field " +
                              (p.empty() ? "/" : util::shorten(p)) + "]";
  throw util::InputError(message, {sweep.source, path, e.context().value, e.context().expected});
}

// Checks generated plans' groups against the job's env before parsing, so that the error names the group.
void check_generated_groups(const SweepFile& sweep, const Block& block, const Combination& c) {
  if (!block.plans.generation) return;
  std::string env = protocol::EnvSpec{}.name;
  if (const json* name = detail::find_pointer(c.doc, "/env/name"); name && name->is_string()) env = name->get<std::string>();
  const protocol::CatalogueEntry* known_env = protocol::find_catalogue_entry(env);
  if (!known_env) return;  // parse_job_spec reports the unknown env
  std::map<std::string, double> params;  // the groups of an env whose dims follow its parameters depend on them
  if (const json* p = detail::find_pointer(c.doc, "/env/params"); p && p->is_object())
    for (auto it = p->begin(); it != p->end(); ++it)
      if (it->is_number() || it->is_boolean()) params[it.key()] = it->is_boolean() ? it->get<bool>() : it->get<double>();
  const protocol::CatalogueEntry resolved = protocol::resolved_entry(*known_env, params);
  const protocol::CatalogueEntry* entry = &resolved;
  for (std::size_t i = 0; i < block.plans.groups.size(); ++i) {
    const std::string& group = block.plans.groups[i];
    bool known = false;
    std::string all;
    for (const auto& g : entry->limb_groups) {
      known = known || g.name == group;
      all += (all.empty() ? "" : ", ") + g.name;
    }
    if (!known)
      throw util::InputError("unknown limb group \"" + util::shorten(group) + "\" for env " + env + " [in " +
                                 job_context(block, c) + "]",
                             {sweep.source, block.plans.path + "/generate/groups/" + std::to_string(i),
                              json(group).dump(), all.empty() ? "an env with limb groups" : "one of " + all});
  }
}

// Whether every key of the exclusion matches the raw job JSON or (when given) its canonical form; records which
// keys named a field.
bool excluded_by(ExclusionUse& use, const json& raw, const json* canonical) {
  bool all = true;
  for (std::size_t k = 0; k < use.exclusion->keys.size(); ++k) {
    const Assignment& key = use.exclusion->keys[k];
    const std::string pointer = detail::dotted_to_pointer(key.key);
    const json* r = detail::find_pointer(raw, pointer);
    const json* n = canonical ? detail::find_pointer(*canonical, pointer) : nullptr;
    if (r || n) use.resolved[k] = true;
    all = all && ((r && *r == key.value) || (n && *n == key.value));
  }
  return all;
}

bool excluded(std::vector<ExclusionUse*>& uses, const json& raw, const json* canonical) {
  bool out = false;
  for (auto* u : uses) out = excluded_by(*u, raw, canonical) || out;  // every exclusion sees every job
  return out;
}

void check_resolved(const ExclusionUse& use, const std::string& source, const std::string& scope) {
  for (std::size_t k = 0; k < use.resolved.size(); ++k)
    if (!use.resolved[k]) {
      const Assignment& key = use.exclusion->keys[k];
      throw util::InputError("exclusion key names no field of any job of " + scope,
                             {source, key.path, json(key.key).dump(),
                              "a dotted key of the job spec (canonical form, PROTOCOL.md), e.g. \"transfer.method\""});
    }
}

// Product size of one block, saturating at SIZE_MAX.
std::size_t combinations_of(const Block& block, const SeedList* seeds) {
  std::size_t n = 1;
  const auto times = [&n](std::size_t k) {
    n = (k != 0 && n > std::numeric_limits<std::size_t>::max() / k) ? std::numeric_limits<std::size_t>::max() : n * k;
  };
  for (const auto& a : block.axes) times(a.values.size());
  times(std::max<std::size_t>(1, block.plans.options.size()));
  times(seeds ? seeds->seeds.size() : 1);
  return n;
}

// Steps `index` like an odometer (last axis fastest); false once every combination was visited.
bool next_index(std::vector<std::size_t>& index, const std::vector<std::size_t>& sizes) {
  for (std::size_t i = index.size(); i-- > 0;) {
    if (++index[i] < sizes[i]) return true;
    index[i] = 0;
  }
  return false;
}

}  // namespace

std::string configuration_id(const protocol::JobSpec& spec) {
  protocol::JobSpec s = spec;
  s.seed = 0;
  return protocol::job_id(s);
}

ExpandedJob expanded_job(protocol::JobSpec spec, JobLabel label) {
  ExpandedJob job{protocol::job_id(spec), {}, protocol::canonical_text(spec), configuration_id(spec), {std::move(label)}};
  job.spec = std::move(spec);
  return job;
}

Expansion expand_each(const SweepFile& sweep, const std::function<void(ExpandedJob&&)>& on_job,
                      const std::function<void(std::size_t, const JobLabel&)>& on_repeat) {
  // The size first: nothing is built for a grid that is too large.
  std::size_t total = 0;
  for (const auto& block : sweep.grid) {
    const SeedList* seeds = block.seeds ? &*block.seeds : (sweep.seeds ? &*sweep.seeds : nullptr);
    const std::size_t n = combinations_of(block, seeds);
    total = n > kMaxCombinations - std::min(total, kMaxCombinations) ? kMaxCombinations + 1 : total + n;
    if (total > kMaxCombinations)
      throw util::InputError("the sweep has too many combinations (block \"" + block.name + "\" reaches " +
                                 (n > kMaxCombinations ? "more than " + std::to_string(kMaxCombinations) : std::to_string(total)) + ")",
                             {sweep.source, block.path, "", "at most " + std::to_string(kMaxCombinations) + " combinations"});
  }

  Expansion out;
  std::unordered_map<IdKey, Seen, IdKeyHash> seen;  // job id -> where it was first seen
  std::unordered_set<IdKey, IdKeyHash> configurations;
  std::vector<ExclusionUse> file_uses;
  for (const auto& e : sweep.exclude) file_uses.push_back({&e, std::vector<bool>(e.keys.size(), false)});

  for (const auto& block : sweep.grid) {
    const SeedList* seeds = block.seeds ? &*block.seeds : (sweep.seeds ? &*sweep.seeds : nullptr);
    std::vector<ExclusionUse> block_uses;
    for (const auto& e : block.exclude) block_uses.push_back({&e, std::vector<bool>(e.keys.size(), false)});
    std::vector<ExclusionUse*> uses;
    for (auto& u : file_uses) uses.push_back(&u);
    for (auto& u : block_uses) uses.push_back(&u);

    BlockCount count;
    count.name = block.name;
    count.plans = block.plans.options.size();
    count.plans_generated = block.plans.generation.has_value();
    if (count.plans_generated) out.plans_generated += count.plans;
    const auto block_number = static_cast<std::uint32_t>(out.blocks.size() + 1);

    // The odometer: one digit per axis, then the plan, then the seed (fastest).
    std::vector<std::size_t> sizes;
    for (const auto& a : block.axes) sizes.push_back(a.values.size());
    sizes.push_back(std::max<std::size_t>(1, block.plans.options.size()));
    sizes.push_back(seeds ? seeds->seeds.size() : 1);
    std::vector<std::size_t> index(sizes.size(), 0);
    // Combinations that differ only in their seed (the fastest digit) share a configuration id: it is computed
    // once per run of seeds, not once per job.
    std::vector<std::size_t> config_of_index;
    std::string config_cached;
    do {
      ++count.combinations;
      const std::vector<std::size_t> axis_index(index.begin(), index.end() - 2);
      Combination c = assemble(sweep, block, axis_index, index[sizes.size() - 2], seeds, index.back());
      if (excluded(uses, c.doc, nullptr)) {  // excluded as written: such a combination need not even be valid
        ++count.excluded;
        continue;
      }
      check_generated_groups(sweep, block, c);
      protocol::JobSpec spec;
      try {
        spec = protocol::parse_job_spec(c.doc, sweep.source);
      } catch (const util::InputError& e) {
        rethrow_in_sweep(e, sweep, block, c);
      }
      json canonical = protocol::to_json(spec);
      if (excluded(uses, c.doc, &canonical)) {
        ++count.excluded;
        continue;
      }
      // canonical_text(spec) and job_id(spec), from the canonical JSON computed once (PROTOCOL.md 1.4).
      std::string text = protocol::canonical_dump(canonical);
      std::string id = hash32(text);
      if (!std::equal(index.begin(), index.end() - 1, config_of_index.begin(), config_of_index.end())) {
        config_of_index.assign(index.begin(), index.end() - 1);
        canonical["seed"] = 0;
        config_cached = hash32(protocol::canonical_dump(canonical));
      }
      std::string config = config_cached;
      const JobLabel label{block.name, c.assignment};
      const auto [it, fresh] = seen.try_emplace(id_key(id), Seen{static_cast<std::uint32_t>(seen.size()), 0});
      if (it->second.block != block_number) {
        it->second.block = block_number;
        ++count.jobs;
      }
      if (fresh) {
        ++count.new_jobs;
        configurations.insert(id_key(config));
        on_job({std::move(id), std::move(spec), std::move(text), std::move(config), {label}});
      } else if (on_repeat) {
        on_repeat(it->second.index, label);
      }
    } while (next_index(index, sizes));

    for (const auto& u : block_uses) check_resolved(u, sweep.source, "block \"" + block.name + "\"");
    if (count.jobs == 0)
      throw util::InputError("block \"" + block.name + "\" has no job left after its exclusions",
                             {sweep.source, block.path, "", "at least one job per block (" +
                                                                std::to_string(count.combinations) + " combinations, all excluded)"});
    out.blocks.push_back(std::move(count));
  }
  for (const auto& u : file_uses) check_resolved(u, sweep.source, "the sweep");
  out.configurations = configurations.size();
  return out;
}

Expansion expand(const SweepFile& sweep) {
  std::vector<ExpandedJob> jobs;
  Expansion out = expand_each(
      sweep, [&](ExpandedJob&& job) { jobs.push_back(std::move(job)); },
      [&](std::size_t index, const JobLabel& label) {
        auto& labels = jobs[index].labels;
        if (std::find(labels.begin(), labels.end(), label) == labels.end()) labels.push_back(label);
      });
  out.jobs = std::move(jobs);
  return out;
}

json expansion_to_json(const SweepFile& sweep, const Expansion& expansion) {
  json blocks = json::array();
  for (const auto& b : expansion.blocks)
    blocks.push_back({{"name", b.name}, {"combinations", b.combinations}, {"excluded", b.excluded}, {"jobs", b.jobs},
                      {"new_jobs", b.new_jobs}, {"plans", b.plans}, {"plans_generated", b.plans_generated}});
  json jobs = json::array();
  for (const auto& j : expansion.jobs) {
    json labels = json::array();
    for (const auto& l : j.labels) labels.push_back({{"block", l.block}, {"assignment", l.assignment}});
    jobs.push_back({{"id", j.id},
                    {"configuration", j.configuration_id},
                    {"block", j.labels.front().block},
                    {"assignment", j.labels.front().assignment},
                    {"labels", std::move(labels)},
                    {"spec", protocol::to_json(j.spec)}});
  }
  return {{"sweep", sweep.name},          {"description", sweep.description},
          {"priority", sweep.priority},   {"total_jobs", expansion.jobs.size()},
          {"configurations", expansion.configurations}, {"plans_generated", expansion.plans_generated},
          {"blocks", std::move(blocks)},  {"jobs", std::move(jobs)}};
}

}  // namespace sprout::sweep

// Parsing of sweep files into SweepFile (the structural half of sweep.hpp; sweep_expand.cpp expands).
#include <map>
#include <set>
#include <stdexcept>

#include "dotted_key.hpp"
#include "reader.hpp"
#include "sprout/protocol/json_text.hpp"
#include "sprout/protocol/plan.hpp"
#include "sprout/sweep/sweep.hpp"
#include "sprout/util/error.hpp"
#include "sprout/util/files.hpp"

namespace sprout::sweep {
namespace {

using detail::At;
using detail::json;
using detail::ObjectReader;

constexpr std::int64_t kMaxSeed = (std::int64_t{1} << 53) - 1;  // PROTOCOL.md: seed in [0, 2^53 - 1]
constexpr std::int64_t kMaxSeedCount = 1000000;
constexpr std::int64_t kMaxPriority = 1000000;

// Sweep and block names: used in labels, file names of figures and command lines.
std::string read_name(const json& v, const At& at) {
  const std::string name = detail::read_string(v, at);
  bool ok = !name.empty() && name.size() <= 100;
  for (char c : name) ok = ok && (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.');
  if (!ok) detail::fail(at, v, "bad name", "1 to 100 characters of [A-Za-z0-9._-]");
  return name;
}

SeedList parse_seeds(const json& v, const At& at) {
  SeedList out;
  out.path = at.path;
  if (v.is_number()) {
    const std::int64_t n = detail::read_integer(v, at, 1, kMaxSeedCount);
    for (std::int64_t s = 0; s < n; ++s) out.seeds.push_back(static_cast<std::uint64_t>(s));
  } else if (v.is_object()) {
    ObjectReader r(v, at, "seeds (a range)");
    const json* from = r.find("from");
    const json* to = r.find("to");
    r.finish();
    if (!from) detail::fail(at, v, "missing key \"from\"", "{\"from\": FIRST, \"to\": LAST} (both included)");
    if (!to) detail::fail(at, v, "missing key \"to\"", "{\"from\": FIRST, \"to\": LAST} (both included)");
    const std::int64_t lo = detail::read_integer(*from, at / "from", 0, kMaxSeed);
    const std::int64_t hi = detail::read_integer(*to, at / "to", lo, kMaxSeed);
    if (hi - lo + 1 > kMaxSeedCount)
      detail::fail(at, v, "too many seeds", "at most " + std::to_string(kMaxSeedCount) + " seeds");
    for (std::int64_t s = lo; s <= hi; ++s) out.seeds.push_back(static_cast<std::uint64_t>(s));
  } else if (v.is_array()) {
    const json& a = detail::read_array(v, at, /*non_empty=*/true);
    if (a.size() > static_cast<std::size_t>(kMaxSeedCount))
      detail::fail(at, v, "too many seeds", "at most " + std::to_string(kMaxSeedCount) + " seeds");
    std::set<std::uint64_t> seen;
    for (std::size_t i = 0; i < a.size(); ++i) {
      const auto s = static_cast<std::uint64_t>(detail::read_integer(a[i], at / i, 0, kMaxSeed));
      if (!seen.insert(s).second) detail::fail(at / i, a[i], "seed listed twice", "distinct seeds");
      out.seeds.push_back(s);
    }
  } else {
    detail::fail(at, v, std::string("wrong type: ") + detail::type_name(v),
                 "a seed count N (seeds 0..N-1), {\"from\": A, \"to\": B} or a list of seeds");
  }
  return out;
}

std::vector<Exclusion> parse_exclusions(const json& v, const At& at) {
  std::vector<Exclusion> out;
  const json& a = detail::read_array(v, at);
  for (std::size_t i = 0; i < a.size(); ++i) {
    const At ei = at / i;
    if (!a[i].is_object() || a[i].empty())
      detail::fail(ei, a[i], a[i].is_object() ? "empty exclusion" : std::string("wrong type: ") + detail::type_name(a[i]),
                   "an object of dotted keys and values, e.g. {\"transfer.method\": \"none\"}");
    Exclusion e;
    e.path = ei.path;
    for (const auto& [key, value] : a[i].items()) {
      detail::split_dotted_key(key, ei / key);
      e.keys.push_back({key, value, (ei / key).path});
    }
    out.push_back(std::move(e));
  }
  return out;
}

// The label of a development.plan JSON already checked to be an array of arrays of strings: the plan as its jobs
// hold it (each stage normalised, as the report's plan column shows it), or as written when an entry is malformed
// (the expansion reports it).
std::string plan_json_label(const json& plan) {
  Plan canonical;
  for (const auto& stage : plan) {
    protocol::Stage entries;
    for (const auto& text : stage) {
      const auto entry = protocol::stage_entry_from_text(text.get<std::string>());
      if (!entry) return plan.dump();
      entries.push_back(*entry);
    }
    canonical.push_back(protocol::normalize_stage(entries));
  }
  return plan_label(canonical);
}

void parse_explicit_plans(const json& v, const At& at, PlanChoice& out) {
  const json& plans = detail::read_array(v, at, /*non_empty=*/true);
  for (std::size_t p = 0; p < plans.size(); ++p) {
    const json& stages = detail::read_array(plans[p], at / p);
    for (std::size_t k = 0; k < stages.size(); ++k) {
      const json& entries = detail::read_array(stages[k], at / p / k);
      for (std::size_t i = 0; i < entries.size(); ++i) detail::read_string(entries[i], at / p / k / i);
    }
    out.options.push_back({plans[p], plan_json_label(plans[p]), (at / p).path});
  }
}

void parse_generated_plans(const json& v, const At& at, PlanChoice& out) {
  ObjectReader r(v, at, "plan generation");
  const json* groups = r.find("groups");
  const json* split = r.find("split");
  const json* ties = r.find("ties");
  const json* start_empty = r.find("start_empty");
  r.finish();
  if (!groups) detail::fail(at, v, "missing key \"groups\"", "the limb groups to generate plans over");
  PlanGeneration g;
  if (split) g.split = detail::read_bool(*split, at / "split");
  if (start_empty) g.start_empty = detail::read_bool(*start_empty, at / "start_empty");

  const json& ga = detail::read_array(*groups, at / "groups", /*non_empty=*/true);
  std::vector<std::string> names;
  for (std::size_t i = 0; i < ga.size(); ++i) {
    const std::string name = detail::read_string(ga[i], at / "groups" / i);
    for (const auto& n : names)
      if (n == name) detail::fail(at / "groups" / i, ga[i], "group listed twice", "distinct limb group names");
    if (name.empty() || name.find('.') != std::string::npos)
      detail::fail(at / "groups" / i, ga[i], "bad group name", "a limb group name (no .state/.action part)");
    names.push_back(name);
  }
  std::map<std::string, std::size_t> tie_of;  // group -> index of its tie
  std::vector<std::vector<std::string>> tie_list;
  if (ties) {
    const json& ta = detail::read_array(*ties, at / "ties");
    for (std::size_t t = 0; t < ta.size(); ++t) {
      const json& members = detail::read_array(ta[t], at / "ties" / t);
      if (members.size() < 2) detail::fail(at / "ties" / t, ta[t], "a tie needs two groups", "at least 2 groups");
      std::vector<std::string> tie;
      for (std::size_t i = 0; i < members.size(); ++i) {
        const At mi = at / "ties" / t / i;
        const std::string name = detail::read_string(members[i], mi);
        bool known = false;
        for (const auto& n : names) known = known || n == name;
        if (!known) detail::fail(mi, members[i], "tied group not in groups", "one of the groups listed in \"groups\"");
        if (tie_of.count(name)) detail::fail(mi, members[i], "group tied twice", "each group in at most one tie");
        tie_of[name] = t;
        tie.push_back(name);
      }
      tie_list.push_back(std::move(tie));
    }
  }
  // Units in the order of "groups": a tie at its first group's place.
  std::set<std::size_t> ties_done;
  for (const auto& name : names) {
    const auto it = tie_of.find(name);
    if (it == tie_of.end())
      g.units.push_back({name});
    else if (ties_done.insert(it->second).second)
      g.units.push_back(tie_list[it->second]);
  }
  std::vector<Plan> plans;
  try {
    plans = out.stagewise ? stage_candidates(g, stagewise_start(g)) : generate_plans(g);
  } catch (const std::length_error& e) {
    detail::fail(at, v, std::string("too many plans to generate (") + e.what() + ")",
                 "at most " + std::to_string(kMaxGeneratedPlans) + " plans and " + std::to_string(kMaxPlanParts) +
                     " parts (fewer groups, more ties, or no split)");
  }
  for (const auto& plan : plans) out.options.push_back({plan_to_json(plan), plan_label(plan), at.path});
  out.generation = std::move(g);
  out.groups = std::move(names);
}

PlanChoice parse_plans(const json& v, const At& at) {
  PlanChoice out;
  out.path = at.path;
  ObjectReader r(v, at, "plans");
  const json* listed = r.find("explicit");
  const json* generated = r.find("generate");
  const json* stagewise = r.find("stagewise");
  r.finish();
  if ((listed != nullptr) + (generated != nullptr) + (stagewise != nullptr) != 1)
    detail::fail(at, v, "plans need exactly one of \"explicit\", \"generate\" and \"stagewise\"",
                 "{\"explicit\": [PLAN, ...]}, {\"generate\": {\"groups\": [...], ...}} or {\"stagewise\": {...}}");
  out.stagewise = stagewise != nullptr;
  if (listed)
    parse_explicit_plans(*listed, at / "explicit", out);
  else
    parse_generated_plans(generated ? *generated : *stagewise, at / (generated ? "generate" : "stagewise"), out);
  return out;
}

// A key of this block, for the overlap check.
struct KeyUse {
  std::string pointer;
  std::string key;
  std::string path;
};

// No two keys of a block address the same node or one inside the other ("env" and "env.params.max_steps").
void check_overlaps(const std::vector<KeyUse>& uses, const std::string& source) {
  for (std::size_t i = 0; i < uses.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (detail::pointer_is_prefix(uses[i].pointer, uses[j].pointer) ||
          detail::pointer_is_prefix(uses[j].pointer, uses[i].pointer))
        throw util::InputError("key \"" + util::shorten(uses[i].key) + "\" overlaps \"" + util::shorten(uses[j].key) +
                                   "\" (set at " + util::shorten(uses[j].path) + ")",
                               {source, uses[i].path, json(uses[i].key).dump(),
                                "keys of one block that do not contain one another"});
}

Halving parse_halving(const json& v, const At& at) {
  Halving h;
  h.path = at.path;
  ObjectReader r(v, at, "a halving search ({\"rungs\": [EPISODES, ...], \"keep\": FRACTION, \"score\": ...})");
  const json* rungs = r.find("rungs");
  const json* keep = r.find("keep");
  const json* score = r.find("score");
  const json* metric = r.find("metric");
  const json* admit_ties = r.find("admit_ties");
  const json* seeds = r.find("seeds");
  r.finish();
  if (!rungs) detail::fail(at, v, "missing key \"rungs\"", "the rung budgets, e.g. [100, 300, 800]");
  const json& list = detail::read_array(*rungs, at / "rungs");
  if (list.size() < 2 || list.size() > 16) detail::fail(at / "rungs", *rungs, "bad rung count", "2 to 16 rung budgets");
  for (std::size_t k = 0; k < list.size(); ++k) {
    const std::int64_t lo = k == 0 ? 1 : h.rungs.back() + 1;
    h.rungs.push_back(static_cast<int>(detail::read_integer(list[k], at / "rungs" / k, lo, 100000000)));
  }
  if (keep) {
    if (!keep->is_number() || !(keep->get<double>() > 0.0 && keep->get<double>() < 1.0))
      detail::fail(at / "keep", *keep, "bad fraction", "a number in (0, 1), e.g. 0.333");
    h.keep = keep->get<double>();
  }
  if (score) {
    const auto parsed = parse_score(detail::read_string(*score, at / "score"));
    if (!parsed) detail::fail(at / "score", *score, "unknown score", score_choices());
    h.score = *parsed;
  }
  if (metric) {
    const auto parsed = parse_metric(detail::read_string(*metric, at / "metric"));
    if (!parsed) detail::fail(at / "metric", *metric, "unknown metric", metric_choices());
    h.metric = *parsed;
  }
  if (admit_ties) h.admit_ties = detail::read_bool(*admit_ties, at / "admit_ties");
  if (seeds) {
    const json& counts = detail::read_array(*seeds, at / "seeds");
    if (counts.size() != h.rungs.size())
      detail::fail(at / "seeds", *seeds, "not one seed count per rung", std::to_string(h.rungs.size()) + " counts");
    for (std::size_t k = 0; k < counts.size(); ++k) {
      const std::int64_t lo = k == 0 ? 1 : h.seeds.back();
      h.seeds.push_back(static_cast<int>(detail::read_integer(counts[k], at / "seeds" / k, lo, kMaxSeedCount)));
    }
  }
  return h;
}

// A halving block with seed counts per rung: its jobs are the first rung's seeds, the first of its seed list; the
// coordinator draws the later rungs' from the rest. Returns the block's seeds, now its own.
const SeedList* draw_rung_seeds(Block& b, const SeedList* seeds, const std::string& source) {
  Halving& h = *b.halving;
  const std::string where = h.path + "/seeds";
  if (!seeds)
    throw util::InputError("seed counts per rung need a seed list", {source, where, "", "\"seeds\" in the block or the file"});
  if (static_cast<std::size_t>(h.seeds.back()) > seeds->seeds.size())
    throw util::InputError("more seeds than the block has",
                           {source, where + "/" + std::to_string(h.seeds.size() - 1), std::to_string(h.seeds.back()),
                            "at most the " + std::to_string(seeds->seeds.size()) + " seeds of " + seeds->path});
  h.seed_pool = seeds->seeds;
  SeedList first = *seeds;
  first.seeds.resize(static_cast<std::size_t>(h.seeds.front()));
  b.seeds = std::move(first);
  return &*b.seeds;
}

Block parse_block(const json& v, const At& at, std::size_t index) {
  Block b;
  b.path = at.path;
  b.name = "block" + std::to_string(index);
  ObjectReader r(v, at, "a grid block");
  const json* name = r.find("name");
  const json* set = r.find("set");
  const json* axes = r.find("axes");
  const json* plans = r.find("plans");
  const json* seeds = r.find("seeds");
  const json* exclude = r.find("exclude");
  const json* halving = r.find("halving");
  r.finish();
  if (name) b.name = read_name(*name, at / "name");
  if (halving) {
    b.halving = parse_halving(*halving, at / "halving");
    // Its jobs are the first rung's; the coordinator adds the later rungs' as it promotes.
    b.set.push_back({"budget.learning_episodes", b.halving->rungs.front(), (at / "halving" / "rungs" / 0).path});
  }
  if (set) {
    ObjectReader s(*set, at / "set", "set (dotted keys and values)");
    for (const auto& [key, value] : set->items()) {
      detail::split_dotted_key(key, at / "set" / key);
      b.set.push_back({key, value, (at / "set" / key).path});
    }
  }
  if (axes) {
    ObjectReader s(*axes, at / "axes", "axes (dotted keys and lists of values)");
    for (const auto& [key, values] : axes->items()) {
      const At ak = at / "axes" / key;
      detail::split_dotted_key(key, ak);
      if (!values.is_array())
        detail::fail(ak, values, std::string("wrong type: ") + detail::type_name(values), "a list of values");
      if (values.empty()) detail::fail(ak, values, "empty axis (the block's product would be empty)", "at least one value");
      b.axes.push_back({key, std::vector<json>(values.begin(), values.end()), ak.path});
    }
  }
  if (plans) b.plans = parse_plans(*plans, at / "plans");
  if (b.plans.stagewise && !b.halving)
    detail::fail(at / "plans" / "stagewise", plans->at("stagewise"), "a stage-wise plan search races its candidates by halving",
                 "a block with \"halving\" too");
  if (seeds) b.seeds = parse_seeds(*seeds, at / "seeds");
  if (exclude) b.exclude = parse_exclusions(*exclude, at / "exclude");
  return b;
}

}  // namespace

int rung_of(const Halving& h, int episodes) {
  for (std::size_t k = 0; k < h.rungs.size(); ++k)
    if (h.rungs[k] == episodes) return static_cast<int>(k);
  return -1;
}

SweepFile parse_sweep(const json& document, const std::string& source) {
  SweepFile out;
  out.source = source;
  const At root{&out.source, ""};
  ObjectReader r(document, root, "the sweep file");
  const json* name = r.find("name");
  const json* description = r.find("description");
  const json* priority = r.find("priority");
  const json* base = r.find("base");
  const json* grid = r.find("grid");
  const json* seeds = r.find("seeds");
  const json* exclude = r.find("exclude");
  r.finish();  // a misspelt top-level key is reported before anything inside

  if (!name) detail::fail(root, document, "missing key \"name\"", "the sweep's name");
  out.name = read_name(*name, root / "name");
  if (description) out.description = detail::read_string(*description, root / "description");
  if (priority) out.priority = static_cast<int>(detail::read_integer(*priority, root / "priority", -kMaxPriority, kMaxPriority));
  if (base) {
    if (!base->is_object())
      detail::fail(root / "base", *base, std::string("wrong type: ") + detail::type_name(*base),
                   "an object (a partial job spec, PROTOCOL.md)");
    out.base = *base;
    if (const auto v = out.base.find("spec_version"); v != out.base.end())
      out.spec_version = static_cast<int>(detail::read_integer(*v, root / "base" / "spec_version",
                                                               protocol::kOldestJobSpecVersion,
                                                               protocol::kJobSpecVersion));
  }
  if (seeds) out.seeds = parse_seeds(*seeds, root / "seeds");
  if (exclude) out.exclude = parse_exclusions(*exclude, root / "exclude");
  if (!grid) detail::fail(root, document, "missing key \"grid\"", "a list of blocks ([{}] for the base alone)");
  const json& blocks = detail::read_array(*grid, root / "grid");
  if (blocks.empty()) detail::fail(root / "grid", *grid, "empty grid", "at least one block ([{}] for the base alone)");

  std::map<std::string, std::string> names;  // block name -> its path
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    Block b = parse_block(blocks[i], root / "grid" / i, i);
    const auto [it, fresh] = names.emplace(b.name, b.path);
    if (!fresh)
      throw util::InputError("block name used twice (first at " + it->second + ")",
                             {out.source, b.path + "/name", json(b.name).dump(), "a name unique in the sweep"});
    const auto refuse_version = [&](const std::string& key, const std::string& path) {
      if (key == "spec_version")
        throw util::InputError("a job spec version per block", {out.source, path, "", "base.spec_version (one per sweep)"});
    };
    for (const auto& a : b.set) refuse_version(a.key, a.path);
    for (const auto& a : b.axes) refuse_version(a.key, a.path);
    std::vector<KeyUse> uses;  // plans and seeds first, so that a clash is reported at the set or axis key
    if (!b.plans.options.empty()) uses.push_back({"/development/plan", "development.plan", b.plans.path});
    const SeedList* s = b.seeds ? &*b.seeds : (out.seeds ? &*out.seeds : nullptr);
    if (b.halving && !b.halving->seeds.empty()) s = draw_rung_seeds(b, s, out.source);
    if (s) uses.push_back({"/seed", "seed", s->path});
    for (const auto& a : b.set) uses.push_back({detail::dotted_to_pointer(a.key), a.key, a.path});
    for (const auto& a : b.axes) uses.push_back({detail::dotted_to_pointer(a.key), a.key, a.path});
    check_overlaps(uses, out.source);
    out.grid.push_back(std::move(b));
  }
  return out;
}

json read_sweep_document(const std::string& path) {
  const std::string text = util::read_text_file(path, "the sweep file");
  return protocol::parse_json(text, {path, "a JSON object (comments allowed)", /*comments=*/true});
}

void settle_spec_version(SweepFile& sweep, std::optional<int> stored) {
  if (stored && sweep.spec_version && *stored != *sweep.spec_version)
    throw util::InputError("the sweep " + sweep.name + " is stored with another job spec version; its jobs must "
                           "keep their reading",
                           {sweep.source, "/base/spec_version", std::to_string(*sweep.spec_version),
                            std::to_string(*stored) + " (or leave the key out)"});
  sweep.spec_version = stored ? *stored : sweep.spec_version.value_or(protocol::kJobSpecVersion);
  sweep.base["spec_version"] = *sweep.spec_version;
}

SweepFile load_sweep_file(const std::string& path) { return parse_sweep(read_sweep_document(path), path); }

}  // namespace sprout::sweep

#include "sprout/search/search.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <vector>

#include <spdlog/spdlog.h>

#include "sprout/ingest/sweep_store.hpp"
#include "sprout/protocol/job_json.hpp"
#include "sprout/protocol/json_text.hpp"
#include "sprout/report/halving.hpp"
#include "sprout/report/load.hpp"
#include "sprout/store/store_read.hpp"
#include "sprout/sweep/sweep.hpp"

namespace sprout::search {
namespace {

report::HalvingPlan plan_of(const sweep::Halving& h) {
  return {h.rungs, h.keep, h.score, h.metric, h.admit_ties};
}


// The configurations of one run family (the same spec but for its seed and budget), by rung.
using Family = std::vector<const report::Configuration*>;

bool finished(const report::Run& r) {
  return r.state == report::RunState::completed || r.state == report::RunState::diverged;
}

// The next rung's job of each seed of `from` (in the order of its runs: each continues from its seed's checkpoint),
// then those of the seeds the rung adds (they start at episode 0).
std::vector<store::NewJob> next_rung_jobs(store::Store& store, const report::Configuration& from, int rung,
                                          const sweep::Halving& h) {
  std::vector<store::NewJob> jobs;
  std::set<std::uint64_t> seeds;
  nlohmann::json spec;
  const auto add = [&](const std::string& source) {
    spec["budget"]["learning_episodes"] = h.rungs[rung];
    store::NewJob job = ingest::to_new_job(sweep::expanded_job(protocol::parse_job_spec(spec, source), {from.block, from.label}));
    job.rung = rung;
    job.keep_state = rung + 1 < static_cast<int>(h.rungs.size());
    jobs.push_back(std::move(job));
  };
  for (const auto& run : from.runs) {
    spec = protocol::parse_json(store::job_spec_text(store, run.job_id), {"the stored job " + run.job_id});
    seeds.insert(spec.value("seed", std::uint64_t{0}));
    add("the stored job " + run.job_id);
  }
  const std::size_t wanted = h.seeds.empty() ? 0 : static_cast<std::size_t>(h.seeds[rung]);
  for (std::size_t i = 0; i < wanted && i < h.seed_pool.size() && !from.runs.empty(); ++i)
    if (seeds.insert(h.seed_pool[i]).second) {
      spec["seed"] = h.seed_pool[i];
      add("a new seed of the stored job " + from.runs.front().job_id);
    }
  return jobs;
}

// How many seeds a configuration runs at rung k: all its first rung's, or the block's count for the rung.
std::size_t seeds_at(const sweep::Halving& h, const Family& family, std::size_t k) {
  return h.seeds.empty() ? family[0]->runs.size() : static_cast<std::size_t>(h.seeds[k]);
}

}  // namespace

namespace {

// One race of a sweep's halving block, loaded: its configurations grouped into families, and where each stands.
// A plain search is one race; a stage-wise one has a race per stage fixed so far.
struct LoadedSearch {
  const sweep::Block* block = nullptr;
  int race = -1;                               // the stage-wise race, -1 for a plain search
  sweep::Plan fixed;                           // the stages the race's plans share (stage-wise)
  std::vector<Family> families;                // in the order of their first rung's configuration
  std::vector<report::Contender> contenders;   // one per family
};

// A stage-wise race whose jobs are due: the race before it has closed with a new best configuration.
struct NextRace {
  const sweep::Block* block = nullptr;
  int race = 0;
  sweep::Plan fixed;
};

struct LoadedSweep {
  sweep::SweepFile file;
  std::vector<report::Configuration> configurations;
  std::vector<LoadedSearch> searches;
  std::vector<NextRace> next;
};

// The score of a complete rung's configuration, from the cache when its runs' results are those it was computed
// from.
double score_of(const report::Configuration& rung, const sweep::Halving& h, const report::HalvingPlan& plan,
                SearchCache* cache) {
  const auto compute = [&] {
    return report::rung_score(rung.runs, static_cast<int>(rung.episodes), plan.score, plan.metric);
  };
  if (!cache) return compute();
  std::string results = std::string(sweep::score_name(h.score)) + " " + sweep::metric_name(h.metric);
  for (const auto& run : rung.runs) results += " " + run.job_id + "@" + std::to_string(run.received);
  auto& [seen, score] = cache->scores[rung.id];
  if (seen != results) {
    score = compute();
    seen = std::move(results);
  }
  return score;
}

// The block's configurations grouped into run families (by the spec without its budget), with their standing.
LoadedSearch load_block(const sweep::Block& block, const std::vector<report::Configuration>& configurations,
                        SearchCache* cache) {
  const sweep::Halving& h = *block.halving;
  const report::HalvingPlan plan = plan_of(h);
  LoadedSearch search{&block, -1, {}, {}, {}};
  std::map<std::string, std::size_t> family_of;
  for (const auto& c : configurations) {
    const int rung = sweep::rung_of(h, static_cast<int>(c.episodes));
    if (c.block != block.name || rung < 0) continue;
    nlohmann::json any_length = c.spec;
    any_length["budget"].erase("learning_episodes");
    const auto [it, fresh] = family_of.try_emplace(any_length.dump(), search.families.size());
    if (fresh) search.families.emplace_back(h.rungs.size(), nullptr);
    search.families[it->second][rung] = &c;
  }
  for (const Family& family : search.families) {
    report::Contender c{family[0] ? family[0]->id : "", {}, 0};
    for (std::size_t k = 0; k < family.size() && family[0] && family[k]; ++k) {
      c.admitted = static_cast<int>(k);
      const auto& runs = family[k]->runs;
      const bool complete = runs.size() == seeds_at(h, family, k) && std::all_of(runs.begin(), runs.end(), finished);
      if (complete && c.scores.size() == k) c.scores.push_back(score_of(*family[k], h, plan, cache));
    }
    search.contenders.push_back(std::move(c));
  }
  return search;
}

// Splits a stage-wise block into its races, in order: the first race's plans are those of the stored sweep; each
// closed race's best, when it beats the best of the races before (a tie keeps the earlier, shorter split) and
// leaves parts to split, fixes one more stage for the next race. The races are disjoint, so a closed race's
// results, and so its decisions, never change. The next race is due when its jobs are not stored yet.
void split_races(LoadedSearch all, LoadedSweep& out) {
  const sweep::PlanGeneration& g = *all.block->plans.generation;
  const report::HalvingPlan halving = plan_of(*all.block->halving);
  const int last = static_cast<int>(halving.rungs.size()) - 1;
  // Each family's plan as its canonical JSON, which is plan_to_json's for a generated plan.
  std::vector<std::string> plans;
  for (const Family& f : all.families) plans.push_back(f[0] ? f[0]->spec["development"]["plan"].dump() : "");
  sweep::Plan fixed = sweep::stagewise_start(g);
  std::optional<double> best;  // the best race winner's score so far
  for (int race = 0;; ++race) {
    std::map<std::string, sweep::Plan> candidates;  // by their JSON
    for (auto& plan : sweep::stage_candidates(g, fixed)) candidates.emplace(sweep::plan_to_json(plan).dump(), std::move(plan));
    if (candidates.empty()) return;  // nothing left to split
    LoadedSearch s{all.block, race, fixed, {}, {}};
    std::vector<const sweep::Plan*> race_plans;  // of s.families
    for (std::size_t i = 0; i < all.families.size(); ++i)
      if (const auto it = candidates.find(plans[i]); it != candidates.end()) {
        s.families.push_back(all.families[i]);
        s.contenders.push_back(all.contenders[i]);
        race_plans.push_back(&it->second);
      }
    if (s.families.empty()) {
      out.next.push_back({all.block, race, fixed});
      return;
    }
    const bool closed = report::rung_closed(s.contenders, last, halving.keep);
    const report::Contender* won = closed ? report::winner(s.contenders, halving) : nullptr;
    const sweep::Plan plan = won ? *race_plans[won - s.contenders.data()] : sweep::Plan{};
    out.searches.push_back(std::move(s));
    const double score = won ? won->scores[last] : 0.0;
    if (!won || (best && !(score > *best)) || plan.size() != fixed.size() + 2) return;
    best = score;
    fixed.assign(plan.begin(), plan.end() - 1);
  }
}

// The sweep's halving blocks with their results so far (none: no halving block, or an unknown sweep).
LoadedSweep load_searches(store::Store& store, const std::string& sweep_name, SearchCache* cache) {
  LoadedSweep out;
  auto file = stored_sweep(store, sweep_name);
  if (!file) return out;
  out.file = std::move(*file);
  if (std::none_of(out.file.grid.begin(), out.file.grid.end(), [](const auto& b) { return b.halving.has_value(); }))
    return out;
  report::Selection selection;
  selection.sweeps = {sweep_name};
  out.configurations = report::load_configurations(store, selection, cache ? &cache->curves : nullptr);
  for (const auto& block : out.file.grid) {
    if (!block.halving) continue;
    LoadedSearch search = load_block(block, out.configurations, cache);
    if (block.plans.stagewise)
      split_races(std::move(search), out);
    else
      out.searches.push_back(std::move(search));
  }
  return out;
}

// The first-rung jobs of a stage-wise race: the block's expansion with the race's plans.
std::vector<store::NewJob> race_jobs(store::Store& store, const sweep::SweepFile& file, const std::string& sweep_name,
                                     const NextRace& next) {
  sweep::SweepFile one = file;
  sweep::settle_spec_version(one, store.sweep_spec_version(sweep_name));
  sweep::Block block = *next.block;
  block.plans.options.clear();
  for (const auto& plan : sweep::stage_candidates(*block.plans.generation, next.fixed))
    block.plans.options.push_back({sweep::plan_to_json(plan), sweep::plan_label(plan), block.plans.path});
  one.grid = {std::move(block)};
  std::vector<store::NewJob> jobs;
  for (const auto& job : sweep::expand(one).jobs) jobs.push_back(ingest::to_new_job(job, ingest::continued_by_next_rung(job, one)));
  return jobs;
}

// Where a contender stands, given the promotions due now.
StandingState state_of(const report::Contender& c, std::size_t rungs, bool promotion_due, bool rung_closed) {
  if (c.scores.size() == rungs) return StandingState::finished;
  if (static_cast<int>(c.scores.size()) <= c.admitted) return StandingState::running;
  if (promotion_due) return StandingState::promoted;
  return rung_closed ? StandingState::stopped : StandingState::waiting;
}

}  // namespace

std::optional<sweep::SweepFile> stored_sweep(store::Store& store, const std::string& sweep_name) {
  const std::string source = store::sweep_source(store, sweep_name);
  if (source.empty()) return std::nullopt;
  return sweep::parse_sweep(
      protocol::parse_json(source, {"the stored sweep " + sweep_name, "a sweep file", /*comments=*/true}),
      "the stored sweep " + sweep_name);
}

std::vector<std::pair<std::string, sweep::Halving>> search_plans(store::Store& store, const std::string& sweep_name) {
  std::vector<std::pair<std::string, sweep::Halving>> out;
  if (const auto file = stored_sweep(store, sweep_name))
    for (const auto& block : file->grid)
      if (block.halving) out.emplace_back(block.name, *block.halving);
  return out;
}

std::vector<SearchStanding> search_standings(store::Store& store, const std::string& sweep_name,
                                             SearchCache* cache) {
  std::vector<SearchStanding> out;
  const LoadedSweep loaded = load_searches(store, sweep_name, cache);
  for (const LoadedSearch& search : loaded.searches) {
    const sweep::Halving& h = *search.block->halving;
    const auto due = report::promotions(search.contenders, plan_of(h));
    std::vector<bool> closed;  // per rung, computed once
    for (int k = 0; k < static_cast<int>(h.rungs.size()); ++k) closed.push_back(report::rung_closed(search.contenders, k, h.keep));
    for (std::size_t i = 0; i < search.families.size(); ++i) {
      const report::Contender& c = search.contenders[i];
      if (!search.families[i][0]) continue;
      const int rung = c.admitted;
      const bool promotion_due = std::any_of(due.begin(), due.end(), [&](const auto& p) { return p.id == c.id; });
      const report::Configuration& top = *search.families[i][rung];
      std::vector<std::string> rung_ids;
      for (int k = 0; k <= rung; ++k) rung_ids.push_back(search.families[i][k] ? search.families[i][k]->id : "");
      out.push_back({search.block->name, c.id, std::move(rung_ids), top.label, rung, h.rungs[rung],
                     static_cast<int>(top.runs.size()), c.scores,
                     state_of(c, h.rungs.size(), promotion_due, closed[rung]), search.race,
                     search.race < 0 ? "" : sweep::plan_label(search.fixed)});
    }
  }
  return out;
}

namespace {

// The score a configuration is ranked by: its score at the highest rung it completed (NaN before its first).
double last_score(const SearchStanding& s) { return s.scores.empty() ? NAN : s.scores.back(); }

bool ranks_before(const SearchStanding& a, const SearchStanding& b) {
  if (a.scores.size() != b.scores.size()) return a.scores.size() > b.scores.size();
  const double x = last_score(a), y = last_score(b);
  if (std::isnan(x) != std::isnan(y)) return std::isnan(y);
  return x > y;
}

bool same_rank(const SearchStanding& a, const SearchStanding& b) {
  return a.scores.size() == b.scores.size() && !a.scores.empty() && last_score(a) == last_score(b);
}

}  // namespace

std::vector<Rank> rank_standings(std::vector<SearchStanding>& standings) {
  std::stable_sort(standings.begin(), standings.end(), ranks_before);
  std::vector<Rank> out;
  std::size_t first = 0;  // the first rank of the current score
  for (std::size_t i = 0; i < standings.size(); ++i) {
    if (i > 0 && !same_rank(standings[i - 1], standings[i])) first = i;
    const bool tied = first < i || (i + 1 < standings.size() && same_rank(standings[i + 1], standings[i]));
    out.push_back({static_cast<int>(i) + 1, tied ? static_cast<int>(first) + 1 : 0});
  }
  return out;
}

const char* standing_state_name(StandingState s) {
  switch (s) {
    case StandingState::finished: return "finished";
    case StandingState::running: return "running";
    case StandingState::promoted: return "promoted";
    case StandingState::waiting: return "waiting";
    case StandingState::stopped: return "stopped";
  }
  return "?";
}

std::size_t advance_search(store::Store& store, const std::string& sweep_name, double now,
                           SearchCache* cache) {
  const LoadedSweep loaded = load_searches(store, sweep_name, cache);
  std::size_t added = 0;
  for (const LoadedSearch& search : loaded.searches) {
    const sweep::Halving& h = *search.block->halving;
    for (const auto& p : report::promotions(search.contenders, plan_of(h))) {
      std::size_t i = 0;
      while (search.contenders[i].id != p.id) ++i;
      const report::Configuration& from = *search.families[i][p.rung - 1];
      const std::vector<store::NewJob> jobs = next_rung_jobs(store, from, p.rung, h);
      store::Transaction tx(store.database());
      store::AddSweepReport report;
      store.add_sweep_jobs(sweep_name, jobs.data(), jobs.size(), now, report);
      for (std::size_t s = 0; s < from.runs.size(); ++s)  // each seed continues from its run's final state
        if (const auto checkpoint = store.checkpoint_of(from.runs[s].job_id))
          store.record_checkpoint(jobs[s].id, *checkpoint, now);
      tx.commit();
      added += jobs.size();
    }
  }
  for (const NextRace& next : loaded.next) {
    const std::vector<store::NewJob> jobs = race_jobs(store, loaded.file, sweep_name, next);
    store::Transaction tx(store.database());
    store::AddSweepReport report;
    store.add_sweep_jobs(sweep_name, jobs.data(), jobs.size(), now, report);
    tx.commit();
    spdlog::info("sweep {}: block {}: race {} of its stage-wise plan search, after {}: {} job(s)", sweep_name,
                 next.block->name, next.race, sweep::plan_label(next.fixed), jobs.size());
    added += jobs.size();
  }
  return added;
}

}  // namespace sprout::search

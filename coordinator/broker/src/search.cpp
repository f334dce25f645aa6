#include "sprout/broker/search.hpp"

#include <map>
#include <vector>

#include "sprout/broker/broker.hpp"
#include "sprout/protocol/job_json.hpp"
#include "sprout/protocol/json_text.hpp"
#include "sprout/report/halving.hpp"
#include "sprout/report/load.hpp"
#include "sprout/sweep/sweep.hpp"

namespace sprout::broker {
namespace {

report::HalvingPlan plan_of(const sweep::Halving& h) {
  const report::Score score = h.score == "max" ? report::Score::max
                              : h.score == "area" ? report::Score::area : report::Score::final;
  return {h.rungs, h.keep, score};
}

std::string stored_source(store::Store& store, const std::string& sweep) {
  auto q = store.database().query("SELECT source FROM sweeps WHERE name = ?1");
  q->bind(1, sweep);
  return q->step() ? q->column_text(0) : "";
}

std::string job_spec_text(store::Store& store, const std::string& job_id) {
  auto q = store.database().query("SELECT spec FROM jobs WHERE id = ?1");
  q->bind(1, job_id);
  return q->step() ? q->column_text(0) : "";
}

// The configurations of one run family (the same spec but for its seed and budget), by rung.
using Family = std::vector<const report::Configuration*>;

bool finished(const report::Run& r) {
  return r.state == report::RunState::completed || r.state == report::RunState::diverged;
}

// The next rung's job of each seed of `from`, continuing from that seed's checkpoint.
std::vector<store::NewJob> next_rung_jobs(store::Store& store, const report::Configuration& from, int rung,
                                          const sweep::Halving& h) {
  std::vector<store::NewJob> jobs;
  for (const auto& run : from.runs) {
    nlohmann::json spec = protocol::parse_json(job_spec_text(store, run.job_id), {"the stored job " + run.job_id});
    spec["budget"]["learning_episodes"] = h.rungs[rung];
    store::NewJob job = to_new_job(protocol::parse_job_spec(spec, "the stored job " + run.job_id), from.block, from.label);
    job.rung = rung;
    job.keep_state = rung + 1 < static_cast<int>(h.rungs.size());
    jobs.push_back(std::move(job));
  }
  return jobs;
}

}  // namespace

std::size_t advance_search(store::Store& store, const std::string& sweep_name, double now) {
  const std::string source = stored_source(store, sweep_name);
  if (source.empty()) return 0;
  const sweep::SweepFile file = sweep::parse_sweep(
      protocol::parse_json(source, {"the stored sweep " + sweep_name, "a sweep file", /*comments=*/true}),
      "the stored sweep " + sweep_name);
  std::vector<const sweep::Block*> searches;
  for (const auto& b : file.grid)
    if (b.halving) searches.push_back(&b);
  if (searches.empty()) return 0;
  report::Selection selection;
  selection.sweeps = {sweep_name};
  const auto configurations = report::load_configurations(store, selection);
  std::size_t added = 0;
  for (const sweep::Block* block : searches) {
    const sweep::Halving& h = *block->halving;
    std::map<std::string, Family> families;  // by the spec without its budget
    for (const auto& c : configurations) {
      const int rung = sweep::rung_of(h, static_cast<int>(c.episodes));
      if (c.block != block->name || rung < 0) continue;
      nlohmann::json any_length = c.spec;
      any_length["budget"].erase("learning_episodes");
      Family& f = families[any_length.dump()];
      f.resize(h.rungs.size(), nullptr);
      f[rung] = &c;
    }
    std::vector<report::Contender> contenders;
    std::vector<const Family*> of_contender;
    for (const auto& [key, family] : families) {
      if (!family[0]) continue;
      report::Contender c{family[0]->id, {}, 0};
      for (std::size_t k = 0; k < family.size() && family[k]; ++k) {
        c.admitted = static_cast<int>(k);
        const auto& runs = family[k]->runs;
        const bool complete = runs.size() == family[0]->runs.size() && std::all_of(runs.begin(), runs.end(), finished);
        if (complete && static_cast<int>(c.scores.size()) == static_cast<int>(k))
          c.scores.push_back(report::rung_score(runs, h.rungs[k], plan_of(h).score));
      }
      contenders.push_back(std::move(c));
      of_contender.push_back(&family);
    }
    for (const auto& p : report::promotions(contenders, plan_of(h))) {
      std::size_t i = 0;
      while (contenders[i].id != p.id) ++i;
      const report::Configuration& from = *(*of_contender[i])[p.rung - 1];
      const std::vector<store::NewJob> jobs = next_rung_jobs(store, from, p.rung, h);
      store::Transaction tx(store.database());
      store::AddSweepReport report;
      store.add_sweep_jobs(sweep_name, jobs.data(), jobs.size(), now, report);
      for (std::size_t s = 0; s < jobs.size(); ++s)  // each seed continues from its run's final state
        if (const auto checkpoint = store.checkpoint_of(from.runs[s].job_id))
          store.record_checkpoint(jobs[s].id, *checkpoint, now);
      tx.commit();
      added += jobs.size();
    }
  }
  return added;
}

}  // namespace sprout::broker

#include "sprout/broker/sweep_store.hpp"

#include "sprout/protocol/job_json.hpp"

namespace sprout::broker {

store::NewJob to_new_job(const sweep::ExpandedJob& j) {
  const auto& first = j.labels.front();
  return {j.id, j.configuration_id, j.canonical_text, j.spec.env.name,
          protocol::algorithm_name(j.spec.algorithm.name), protocol::transfer_method_name(j.spec.transfer.method),
          j.spec.seed, first.block, first.assignment};
}

StoredSweep store_sweep(store::Store& store, const sweep::SweepFile& sweep, const std::string& source, double now) {
  StoredSweep out;
  store::Transaction tx(store.database());
  out.report = store.open_sweep(sweep.name, sweep.description, sweep.priority, source, now);
  std::vector<store::NewJob> chunk;
  chunk.reserve(kStoreChunkJobs);
  const auto flush = [&] {
    store.add_sweep_jobs(sweep.name, chunk.data(), chunk.size(), now, out.report);
    out.jobs += chunk.size();
    chunk.clear();
  };
  out.counts = sweep::expand_each(sweep, [&](sweep::ExpandedJob&& job) {
    chunk.push_back(to_new_job(job));
    if (chunk.size() == kStoreChunkJobs) flush();
  });
  flush();
  store.finish_sweep(sweep.name, now, out.report);
  tx.commit();
  return out;
}

}  // namespace sprout::broker

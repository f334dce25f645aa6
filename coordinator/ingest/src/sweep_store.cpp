#include "sprout/ingest/sweep_store.hpp"

#include "sprout/protocol/job_json.hpp"

namespace sprout::ingest {

store::NewJob to_new_job(const sweep::ExpandedJob& j, bool keep_state) {
  const auto& first = j.labels.front();
  store::NewJob out{j.id, j.configuration_id, j.canonical_text, j.spec.env.name,
                    protocol::algorithm_name(j.spec.algorithm.name),
                    protocol::transfer_method_name(j.spec.transfer.method), j.spec.seed, first.block, first.assignment};
  out.keep_state = keep_state;
  return out;
}

bool continued_by_next_rung(const sweep::ExpandedJob& j, const sweep::SweepFile& file) {
  for (const auto& block : file.grid)
    if (block.halving && block.name == j.labels.front().block) return true;
  return false;
}

std::vector<store::NewJob> to_new_jobs(const sweep::Expansion& expansion) {
  std::vector<store::NewJob> jobs;
  for (const auto& j : expansion.jobs) jobs.push_back(to_new_job(j));
  return jobs;
}

StoredSweep store_sweep(store::Store& store, sweep::SweepFile sweep, const std::string& source, double now) {
  StoredSweep out;
  store::Transaction tx(store.database());
  sweep::settle_spec_version(sweep, store.sweep_spec_version(sweep.name));
  out.report = store.open_sweep(sweep.name, sweep.description, sweep.priority, source, now, *sweep.spec_version);
  std::vector<store::NewJob> chunk;
  chunk.reserve(kStoreChunkJobs);
  const auto flush = [&] {
    store.add_sweep_jobs(sweep.name, chunk.data(), chunk.size(), now, out.report);
    out.jobs += chunk.size();
    chunk.clear();
  };
  out.counts = sweep::expand_each(sweep, [&](sweep::ExpandedJob&& job) {
    chunk.push_back(to_new_job(job, continued_by_next_rung(job, sweep)));
    if (chunk.size() == kStoreChunkJobs) flush();
  });
  flush();
  store.finish_sweep(sweep.name, now, out.report);
  tx.commit();
  return out;
}

SweepStream::SweepStream(std::function<sweep::SweepFile()> read, std::size_t chunk_jobs)
    : thread_([this, read = std::move(read), chunk_jobs] { produce(read, chunk_jobs); }) {}

SweepStream::~SweepStream() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  room_.notify_all();
  thread_.join();
}

namespace {
// Thrown inside the expansion's callback to end it early when the stream is destroyed.
struct Stopped {};
}  // namespace

void SweepStream::produce(const std::function<sweep::SweepFile()>& read, std::size_t chunk_jobs) {
  std::size_t jobs = 0;
  sweep::SweepFile file;
  try {
    file = read();
    (void)sweep::expand_each(file, [&](sweep::ExpandedJob&&) { ++jobs; });
  } catch (const std::exception& e) {
    std::lock_guard lock(mutex_);
    state_ = State::invalid;
    error_ = e.what();
    return;
  }
  {
    std::lock_guard lock(mutex_);
    jobs_ = jobs;
    file_ = file;
    state_ = State::streaming;
  }
  std::vector<store::NewJob> chunk;
  const auto hand_over = [&] {
    std::unique_lock lock(mutex_);
    room_.wait(lock, [&] { return stopping_ || chunks_.size() < kStreamAhead; });
    if (stopping_) throw Stopped{};
    chunks_.push_back(std::move(chunk));
    chunk.clear();
  };
  try {
    (void)sweep::expand_each(file, [&](sweep::ExpandedJob&& job) {
      chunk.push_back(to_new_job(job, continued_by_next_rung(job, file)));
      if (chunk.size() == chunk_jobs) hand_over();
    });
    if (!chunk.empty()) hand_over();
  } catch (const Stopped&) {
    return;
  }
  std::lock_guard lock(mutex_);
  produced_all_ = true;
}

SweepStream::State SweepStream::state() {
  std::lock_guard lock(mutex_);
  if (state_ == State::streaming && produced_all_ && chunks_.empty()) return State::finished;
  return state_;
}

const std::string& SweepStream::error() {
  std::lock_guard lock(mutex_);
  return error_;
}

const sweep::SweepFile& SweepStream::file() {
  std::lock_guard lock(mutex_);
  return file_;  // set once, before the state leaves checking, and never again
}

std::size_t SweepStream::jobs() {
  std::lock_guard lock(mutex_);
  return jobs_;
}

std::optional<std::vector<store::NewJob>> SweepStream::next_chunk() {
  std::optional<std::vector<store::NewJob>> out;
  {
    std::lock_guard lock(mutex_);
    if (chunks_.empty()) return out;
    out = std::move(chunks_.front());
    chunks_.pop_front();
  }
  room_.notify_all();
  return out;
}

}  // namespace sprout::ingest

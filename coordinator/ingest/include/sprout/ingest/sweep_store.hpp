#pragma once
// Sweep ingest: the store rows of expanded jobs, and a sweep into the store as it is expanded (a million-job sweep
// never exists in memory whole).
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "sprout/store/store.hpp"
#include "sprout/sweep/sweep.hpp"

namespace sprout::ingest {

// The store row of an expanded job, under its first label; keep_state: the worker keeps its final checkpoint (a
// search's job below its last rung). A job made from a lone spec: sweep::expanded_job.
store::NewJob to_new_job(const sweep::ExpandedJob& job, bool keep_state = false);
// True when `job` is a first-rung job of one of `file`'s halving blocks: its next rung continues from it.
bool continued_by_next_rung(const sweep::ExpandedJob& job, const sweep::SweepFile& file);
// The store rows of an expanded sweep (none kept for a next rung).
std::vector<store::NewJob> to_new_jobs(const sweep::Expansion& expansion);

struct StoredSweep {
  store::AddSweepReport report;
  sweep::Expansion counts;  // blocks, configurations, plans; `jobs` empty
  std::size_t jobs = 0;     // distinct jobs of the sweep
};

// Jobs per store call while streaming.
inline constexpr std::size_t kStoreChunkJobs = 4096;

// Expands `sweep` and adds it (with `source`, the sweep file's text, as sweeps.source) to `store` in one
// transaction, kStoreChunkJobs jobs at a time, in the job spec version a sweep of that name was stored with
// (sweep::settle_spec_version). Nothing is stored when the expansion fails (util::InputError).
StoredSweep store_sweep(store::Store& store, sweep::SweepFile sweep, const std::string& source, double now);

// A sweep read and expanded on a thread of its own for a consumer that stores it a chunk at a time (the
// coordinator, between its other messages). `read` (parsing a submitted text, a large one included) runs on that
// thread too. The sweep is expanded once to check it, so an invalid sweep hands over nothing,
// then again as chunks of `chunk_jobs`, at most kStreamAhead chunks ahead of the consumer: memory stays a few
// chunks whatever the sweep's size, at twice the expansion's CPU.
class SweepStream {
 public:
  enum class State { checking, invalid, streaming, finished };
  static constexpr std::size_t kStreamAhead = 4;

  SweepStream(std::function<sweep::SweepFile()> read, std::size_t chunk_jobs);
  ~SweepStream();  // stops the thread at its next chunk
  SweepStream(const SweepStream&) = delete;
  SweepStream& operator=(const SweepStream&) = delete;

  // finished: the check passed and every chunk was taken.
  State state();
  const std::string& error();  // the InputError's text, when invalid
  const sweep::SweepFile& file();  // what `read` gave, once the check passed
  std::size_t jobs();          // the sweep's distinct jobs, once the check passed
  // The next chunk when one is ready.
  std::optional<std::vector<store::NewJob>> next_chunk();

 private:
  void produce(const std::function<sweep::SweepFile()>& read, std::size_t chunk_jobs);

  std::mutex mutex_;
  std::condition_variable room_;  // the consumer took a chunk, or the stream is stopping
  std::deque<std::vector<store::NewJob>> chunks_;
  State state_ = State::checking;
  bool produced_all_ = false, stopping_ = false;
  std::string error_;
  sweep::SweepFile file_;
  std::size_t jobs_ = 0;
  std::thread thread_;
};

}  // namespace sprout::ingest

#pragma once
// The dashboard's JSON API (coordinator/dashboard/API.md): read-only answers about a Sprout database, computed on
// the calling thread through read-only connections of its own, never through the broker's. What only a running
// broker knows (its workers, its throughput) comes from the LiveBoard it publishes to. Figures and rankings are
// aggregated here (sprout_report) and cached until the sweep's job counts change; a large sweep is re-aggregated
// at most once per few times its aggregation takes, so a dashboard never keeps a core busy.
// Thread-safe: the HTTP server calls it from several threads.
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sprout/search/search.hpp"
#include "sprout/status/status.hpp"
#include "sprout/store/store.hpp"

namespace sprout::dashboard {

// A request the API cannot answer: an HTTP status (400 bad parameter, 404 unknown sweep or job) and a message that
// names the parameter.
class ApiError : public std::runtime_error {
 public:
  ApiError(int status, const std::string& message) : std::runtime_error(message), status_(status) {}
  int status() const { return status_; }

 private:
  int status_;
};

using Params = std::map<std::string, std::string>;

// A file to download: its bytes, Content-Type and the file name to save it as.
struct Download {
  std::string body, type, filename;
};

class Api {
 public:
  // `board` is the running broker's, or nullptr for a database without a coordinator (`sprout dashboard`).
  Api(std::string db_path, std::shared_ptr<const status::LiveBoard> board);
  ~Api();

  // GET /api/<endpoint>: the answer's JSON text, with its "version" (a hash of the rest); only {"version",
  // "unchanged": true} when the parameter `since` is that version. Throws ApiError for an unknown endpoint or a bad
  // parameter, store::StoreError when the database fails.
  std::string answer(const std::string& endpoint, const Params& params);

  nlohmann::json status();
  nlohmann::json sweeps();
  nlohmann::json workers();
  nlohmann::json configurations(const Params& params);  // api_runs.cpp
  nlohmann::json configuration(const Params& params);   // api_runs.cpp: one configuration and its runs
  nlohmann::json figure(const Params& params);
  // GET /api/figure.csv|svg|png (api_figure.cpp): one figure of /api/figure as the file `sprout figure` writes.
  Download figure_file(const std::string& format, const Params& params);
  nlohmann::json job(const Params& params);
  nlohmann::json search(const Params& params);

  // GET /api/job/gait.svg?id=ID&policy=best|final (api_gait.cpp): the job's saved actor's rollout as SVG, drawn by
  // `sprout-worker env render` in a subprocess (report/gait.hpp), one at a time, cached per job and policy.
  std::string gait_svg(const Params& params);

  // Aggregations run so far (each one loads a sweep's curves): for the tests of the cache.
  std::int64_t aggregations() const;

 private:
  class Connection;  // a pooled read-only store
  struct Gaits;      // the gait strips drawn so far (api_gait.cpp)
  struct Cached;     // a sweep's aggregated configurations under both views
  Connection connect();
  std::shared_ptr<const Cached> aggregated(store::Store& store, const std::string& sweep);
  std::shared_ptr<const status::LiveSnapshot> live(store::Store& store) const;
  std::vector<search::SearchStanding> standings(store::Store& store, const std::string& sweep);
  struct Figures;  // the figures of a /api/figure request (api_figure.cpp)
  Figures figures_of(store::Store& store, const Params& params);

  std::string db_path_;
  std::shared_ptr<const status::LiveBoard> board_;
  std::mutex pool_mutex_;
  std::vector<std::unique_ptr<store::Store>> pool_;
  mutable std::mutex cache_mutex_;  // guards cache_ and serializes aggregations: one core at most
  std::map<std::string, std::shared_ptr<const Cached>> cache_;  // by sweep
  std::int64_t aggregations_ = 0;
  std::mutex search_mutex_;             // guards search_cache_
  search::SearchCache search_cache_;    // the searches' curves and scores read so far: a page reads only new results
  static std::shared_ptr<Gaits> make_gaits();  // shared_ptr: its deleter is made where Gaits is complete
  std::shared_ptr<Gaits> gaits_;
};

}  // namespace sprout::dashboard

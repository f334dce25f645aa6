#pragma once
// What api.cpp and api_figure.cpp share: parameter checks, the rounding of numbers sent, and the cached
// aggregation of a sweep. Not a public header.
#include <chrono>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sprout/dashboard/api.hpp"
#include "sprout/report/figure.hpp"

namespace sprout::dashboard {

// Five significant digits: what a chart can show, and a third of the bytes of a double's shortest form.
double rounded(double v);
// Rounded, NaN as null.
nlohmann::json numbers(const std::vector<double>& values);
// The parameter `name`; ApiError 400 when it is missing or empty.
const std::string& required(const Params& params, const std::string& name);
// The parameter `sweep`, a sweep of the database (ApiError 404 otherwise).
const std::string& sweep_param(store::Store& store, const Params& params);
// The non-empty items of `text` between `sep`s.
std::vector<std::string> split(const std::string& text, char sep);
// Lower-case hex digits, min_size to 32 of them.
bool is_hex_prefix(const std::string& s, std::size_t min_size);

// A sweep's configurations aggregated under both views, and when.
struct Api::Cached {
  store::Progress progress;  // of the sweep when it was loaded: unchanged, nothing of its curves changed
  std::chrono::steady_clock::time_point at;
  double seconds = 0;        // what the aggregation took
  std::vector<report::Series> paper, episode;
};

// A pooled read-only store, back in the pool when it goes.
class Api::Connection {
 public:
  Connection(Api& api, std::unique_ptr<store::Store> store) : api_(api), store_(std::move(store)) {}
  ~Connection() {
    std::lock_guard lock(api_.pool_mutex_);
    api_.pool_.push_back(std::move(store_));
  }
  Connection(Connection&&) = default;
  store::Store& operator*() { return *store_; }
  store::Store* operator->() { return store_.get(); }

 private:
  Api& api_;
  std::unique_ptr<store::Store> store_;
};

}  // namespace sprout::dashboard

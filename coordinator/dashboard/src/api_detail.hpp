#pragma once
// What the API's endpoints share (api.cpp, api_figure.cpp, api_runs.cpp): numbers as the pages show them, the
// parameters, and the cached aggregation of a sweep. Not a public header.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "sprout/dashboard/api.hpp"
#include "sprout/protocol/job_json.hpp"
#include "sprout/report/figure.hpp"
#include "sprout/search/search.hpp"
#include "sprout/util/error.hpp"

namespace sprout::dashboard::detail {

// Five significant digits: what a chart can show, and a third of the bytes of a double's shortest form.
inline double rounded(double v) {
  if (!std::isfinite(v) || v == 0) return v;
  const double scale = std::pow(10.0, 4 - std::floor(std::log10(std::fabs(v))));
  return std::round(v * scale) / scale;
}

inline nlohmann::json score(double v) { return std::isnan(v) ? nlohmann::json() : nlohmann::json(rounded(v)); }

// Rounded, NaN as null.
inline nlohmann::json numbers(const std::vector<double>& values) {
  nlohmann::json out = nlohmann::json::array();
  for (double v : values) out.push_back(score(v));
  return out;
}

// The non-empty items of `text` between `sep`s.
inline std::vector<std::string> split(const std::string& text, char sep) {
  std::vector<std::string> out;
  std::string item;
  for (char ch : text) {
    if (ch == sep) {
      if (!item.empty()) out.push_back(item);
      item.clear();
    } else {
      item += ch;
    }
  }
  if (!item.empty()) out.push_back(item);
  return out;
}

inline const std::string& required(const Params& params, const std::string& name) {
  const auto it = params.find(name);
  if (it == params.end() || it->second.empty()) throw ApiError(400, "missing parameter " + name);
  return it->second;
}

// The parameter `sweep`, a sweep of the database.
inline const std::string& sweep_param(store::Store& store, const Params& params) {
  const std::string& sweep = required(params, "sweep");
  if (sweep.size() > 1000) throw ApiError(400, "parameter sweep: longer than 1000 characters");
  if (!store.progress(sweep)) throw ApiError(404, "no sweep named \"" + sweep + "\" in the database");
  return sweep;
}

using protocol::is_id_prefix;

// The series of `all` whose configuration id starts with `prefix`: ApiError 404 when there is none, 400 when there
// are several, naming the parameter `param`.
inline const report::Series& series_with_prefix(const std::vector<report::Series>& all, const std::string& prefix,
                                                const std::string& sweep, const std::string& param) {
  const report::Series* found = nullptr;
  for (const auto& s : all)
    if (s.config.id.compare(0, prefix.size(), prefix) == 0) {
      if (found) throw ApiError(400, "parameter " + param + ": " + prefix + " names more than one configuration");
      found = &s;
    }
  if (!found) throw ApiError(404, "parameter " + param + ": no configuration " + prefix + " in sweep " + sweep);
  return *found;
}

// The sweep's halving blocks. A sweep stored by an older Sprout whose file no longer parses is no search: its
// other pages still show.
inline std::vector<std::pair<std::string, sweep::Halving>> plans_of(store::Store& store, const std::string& sweep) {
  try {
    return search::search_plans(store, sweep);
  } catch (const util::InputError&) {
    return {};
  }
}

}  // namespace sprout::dashboard::detail

namespace sprout::dashboard {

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

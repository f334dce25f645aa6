#include <algorithm>
#include <map>

#include "sprout/protocol/result.hpp"

namespace sprout::protocol {
namespace {

struct EpisodeReturns {
  std::optional<double> train, test;
};

std::map<int, EpisodeReturns> per_episode(const JobResult& r) {
  std::map<int, EpisodeReturns> out;
  for (const auto& e : r.learning) out[e.episode].train = e.return_;
  std::map<int, std::pair<double, int>> sums;
  for (const auto& t : r.tests) {
    auto& [sum, n] = sums[t.episode];
    sum += t.return_;
    ++n;
  }
  for (const auto& [episode, s] : sums) out[episode].test = s.first / s.second;
  return out;
}

}  // namespace

std::vector<TransferShock> transfer_shocks(const JobResult& result, int window) {
  const std::map<int, EpisodeReturns> returns = per_episode(result);
  auto at = [&](int episode) {
    const auto it = returns.find(episode);
    return it == returns.end() ? EpisodeReturns{} : it->second;
  };
  std::vector<TransferShock> out;
  for (const Transfer& t : result.transfers) {
    TransferShock s;
    s.stage = t.stage;
    s.episode = t.episode;
    s.train_before = at(t.episode - 1).train;
    s.test_before = at(t.episode - 1).test;
    s.train_after = at(t.episode).train;
    s.test_after = at(t.episode).test;
    for (auto it = returns.lower_bound(t.episode); it != returns.end() && it->first < t.episode + window; ++it) {
      if (!it->second.test) continue;
      const double v = *it->second.test;
      s.test_max_window = s.test_max_window ? std::max(*s.test_max_window, v) : v;
      s.test_min_window = s.test_min_window ? std::min(*s.test_min_window, v) : v;
    }
    out.push_back(s);
  }
  return out;
}

}  // namespace sprout::protocol

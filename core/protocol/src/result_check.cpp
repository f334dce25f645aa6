// A result checked against its job's spec before the coordinator stores it (issue 23): a peer can send a
// well-formed RESULT that no run of that job could have produced; it must be refused, not stored as completed.
#include <cmath>
#include <string>

#include "sprout/protocol/catalogue.hpp"
#include "sprout/protocol/result.hpp"
#include "sprout/util/error.hpp"

namespace sprout::protocol {
namespace {

[[noreturn]] void reject(const std::string& field, const std::string& value, const std::string& expected,
                         const std::string& what) {
  throw util::InputError(what, {"RESULT", "/result" + field, value, expected});
}

std::string at(const char* column, std::size_t row) { return std::string("/") + column + "/" + std::to_string(row); }

// The actor's flat parameter count: each dense layer's weights and biases (nn::Mlp's layout); the dummy agent's
// actor is one linear layer.
std::size_t actor_parameters(const JobSpec& spec, const EnvDims& dims) {
  std::vector<int> widths;
  if (spec.algorithm.name != Algorithm::dummy) widths = spec.network.actor_hidden;
  widths.push_back(dims.action_dim);
  std::size_t count = 0;
  int in = dims.obs_dim;
  for (int out : widths) {
    count += static_cast<std::size_t>(in) * static_cast<std::size_t>(out) + static_cast<std::size_t>(out);
    in = out;
  }
  return count;
}

void check_actor(const ActorSnapshot& a, const std::string& field, const JobSpec& spec, const EnvDims& dims,
                 bool may_be_empty, bool finite) {
  if (may_be_empty && a.parameters.empty() && a.state_mask.empty()) return;
  const std::size_t params = actor_parameters(spec, dims);
  if (a.parameters.size() != params)
    reject(field + "/parameters", std::to_string(a.parameters.size()) + " values",
           std::to_string(params) + " (the actor network of the job's spec)", "an actor of another size");
  const bool bn = spec.algorithm.name != Algorithm::dummy && spec.network.actor_input_batch_norm;
  const std::size_t bn_size = bn ? 1 + 2 * static_cast<std::size_t>(dims.obs_dim) : 0;
  if (a.bn_running.size() != bn_size && !(bn && a.bn_running.empty()))
    reject(field + "/bn_running", std::to_string(a.bn_running.size()) + " values", std::to_string(bn_size),
           "batch-norm statistics of another size");
  if (a.state_mask.size() != static_cast<std::size_t>(dims.obs_dim))
    reject(field + "/state_mask", std::to_string(a.state_mask.size()) + " values", std::to_string(dims.obs_dim),
           "a state mask of another size");
  if (a.action_mask.size() != static_cast<std::size_t>(dims.action_dim))
    reject(field + "/action_mask", std::to_string(a.action_mask.size()) + " values", std::to_string(dims.action_dim),
           "an action mask of another size");
  if (!finite) return;
  for (std::size_t i = 0; i < a.parameters.size(); ++i)
    if (!std::isfinite(a.parameters[i]))
      reject(field + "/parameters/" + std::to_string(i), "a non-finite value", "finite (the run completed)",
             "a non-finite actor parameter");
}

}  // namespace

void check_result_against_spec(const JobResult& r, const JobSpec& spec) {
  if (r.build_id.size() > kMaxBuildIdChars)
    reject("/build_id", std::to_string(r.build_id.size()) + " characters",
           "at most " + std::to_string(kMaxBuildIdChars), "a build id too long");
  if (r.diverged_reason.size() > kMaxDivergedReasonChars)
    reject("/divergence/reason", std::to_string(r.diverged_reason.size()) + " characters",
           "at most " + std::to_string(kMaxDivergedReasonChars), "a divergence reason too long");
  const int budget = spec.budget.learning_episodes, tests = spec.budget.test_episodes;
  const bool diverged = r.status == JobStatus::diverged;
  const int last = diverged ? r.diverged_episode.value_or(-1) : budget - 1;  // the last learning episode played
  if (diverged && (last < 0 || last >= budget))
    reject("/divergence/episode", std::to_string(last), "0 .. " + std::to_string(budget - 1) + " (the budget)",
           "a divergence outside the job's budget");
  if (r.learning.size() != static_cast<std::size_t>(last + 1))
    reject("/learning/episode", std::to_string(r.learning.size()) + " rows",
           std::to_string(last + 1) + (diverged ? " (episodes up to the divergence)" : " (the budget)"),
           "a learning curve of another length");
  const int stages = spec.transfer.method == TransferMethod::none ? 1 : static_cast<int>(spec.development.plan.size());
  for (std::size_t i = 0; i < r.learning.size(); ++i) {
    const LearningEpisode& l = r.learning[i];
    if (l.episode != static_cast<int>(i))
      reject(at("learning/episode", i), std::to_string(l.episode), std::to_string(i) + " (episodes 0 .. N-1 in order)",
             "learning episodes out of order, repeated or missing");
    const bool last_row = diverged && l.episode == last;
    if (!last_row && !(std::isfinite(l.return_) && std::isfinite(l.discounted_return)))
      reject(at("learning/return", i), "a non-finite value", "finite (or a divergence at that episode)",
             "a non-finite return");
    if (l.stage < 0 || l.stage >= stages || (i > 0 && l.stage < r.learning[i - 1].stage))
      reject(at("learning/stage", i), std::to_string(l.stage),
             "0 .. " + std::to_string(stages - 1) + ", never decreasing (the plan's stages)", "a stage out of the plan");
  }
  std::size_t k = 0;
  for (int e = 0; e <= last; ++e) {
    int index = 0;
    for (; k < r.tests.size() && r.tests[k].episode == e; ++k, ++index) {
      const TestEpisode& t = r.tests[k];
      if (t.index != index || index >= tests)
        reject(at("tests/index", k), std::to_string(t.index),
               index < tests ? std::to_string(index) : "at most " + std::to_string(tests) + " test episodes",
               "test episodes out of order, repeated or too many");
      const bool last_row = diverged && e == last;
      if (!last_row && !(std::isfinite(t.return_) && std::isfinite(t.discounted_return)))
        reject(at("tests/return", k), "a non-finite value", "finite (or a divergence at that episode)",
               "a non-finite test return");
    }
    if (index < tests && !(diverged && e == last))
      reject("/tests/episode", std::to_string(index) + " test rows at episode " + std::to_string(e),
             std::to_string(tests) + " (budget.test_episodes)", "missing test episodes");
  }
  if (k != r.tests.size())
    reject(at("tests/episode", k), std::to_string(r.tests[k].episode),
           "a learning episode of the curve, in order (0 .. " + std::to_string(last) + ")",
           "test episodes out of order or after the curve");
  for (std::size_t i = 0; i < r.transfers.size(); ++i) {
    const Transfer& t = r.transfers[i];
    const bool ok = t.stage == static_cast<int>(i) + 1 && t.stage < stages && t.episode >= 0 && t.episode <= last &&
                    (i == 0 || t.episode > r.transfers[i - 1].episode);
    if (!ok)
      reject("/transfers/" + std::to_string(i), "stage " + std::to_string(t.stage) + " at episode " +
                                                    std::to_string(t.episode),
             "stages 1 .. " + std::to_string(stages - 1) + " in order, at episodes of the curve", "a transfer out of the plan");
  }
  const CatalogueEntry* env = find_catalogue_entry(spec.env.name);
  if (!env) return;  // the spec was validated against the catalogue when its job was stored
  const EnvDims dims = resolved_dims(*env, spec.env.params);
  check_actor(r.final_actor, "/final_actor", spec, dims, false, !diverged);
  check_actor(r.best_actor, "/best_actor", spec, dims, true, true);
}

}  // namespace sprout::protocol

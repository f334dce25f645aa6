#pragma once
// Elastic Weight Constraint on the actor (paper IV-A, REFERENCE.md 9 and 19.18).
//   Fisher estimate, after every actor gradient g of a batch of N samples: F <- bF F + N g^2, n <- bF n + N.
//   At a transfer: F <- (F / n) / max(F / n), frozen for the next phase; theta_source (the actor at the best
//   training episode since the last transfer) is written into the actor; the penalty multiplier restarts at 1.
//   Penalty gradient, added to the raw gradient before Adam: beta * eta^(t - t0) * F * (theta - theta_source).
// Only the actor's weights and biases are covered (never BN statistics or DL theta).
#include <optional>

#include "sprout/nn/types.hpp"
#include "sprout/util/state_archive_fwd.hpp"

namespace sprout::agents {

struct EwcConfig {
  double beta = 1.0;
  double eta = 0.995;          // per learning episode; < 0: no decay
  double fisher_beta = 0.99;   // per actor update
};

class Ewc {
 public:
  Ewc(Eigen::Index num_params, EwcConfig config);

  // Accumulates the Fisher estimate from a raw actor gradient of a batch of `batch_size` samples.
  void accumulate_fisher(const nn::Vector& grad, double batch_size);
  // Offers the actor parameters of a finished learning episode with its score; keeps the best (ties keep
  // the earlier one).
  void offer_source(double score, const nn::Vector& params);
  // At a transfer: freezes the normalised Fisher, writes theta_source into `actor_params` (when one was
  // offered), restarts the multiplier and a new estimate. Returns whether theta_source was written.
  bool transfer(nn::Vector& actor_params);
  // grad += beta * multiplier * F * (params - theta_source), once a transfer happened.
  void add_penalty(nn::Vector& grad, const nn::Vector& params) const;
  // End of a learning episode: multiplier *= eta.
  void end_learning_episode();

  bool active() const { return active_; }
  double multiplier() const { return multiplier_; }
  const nn::Vector& fisher() const { return fisher_; }
  const nn::Vector& fisher_sum() const { return fisher_sum_; }
  const nn::Vector& source() const { return source_; }
  const EwcConfig& config() const { return config_; }
  // Everything but the config, for checkpoints.
  void save(util::StateWriter& out) const;
  void load(util::StateReader& in);

 private:
  template <class Archive, class Self>
  static void fields(Archive& a, Self& self);
  EwcConfig config_;
  nn::Vector fisher_sum_, fisher_, source_, best_params_;
  double fisher_count_ = 0.0;
  std::optional<double> best_score_;
  double multiplier_ = 1.0;
  bool active_ = false;
};

}  // namespace sprout::agents

#include "sprout/agents/ewc.hpp"

#include "sprout/nn/state_io.hpp"

namespace sprout::agents {

using nn::Scalar;

Ewc::Ewc(Eigen::Index num_params, EwcConfig config)
    : config_(config), fisher_sum_(nn::Vector::Zero(num_params)), fisher_(nn::Vector::Zero(num_params)) {}

void Ewc::accumulate_fisher(const nn::Vector& grad, double batch_size) {
  const auto bf = static_cast<Scalar>(config_.fisher_beta);
  fisher_sum_ = bf * fisher_sum_ + static_cast<Scalar>(batch_size) * grad.cwiseProduct(grad);
  fisher_count_ = config_.fisher_beta * fisher_count_ + batch_size;
}

void Ewc::offer_source(double score, const nn::Vector& params) {
  if (best_score_ && score <= *best_score_) return;
  best_score_ = score;
  best_params_ = params;
}

bool Ewc::transfer(nn::Vector& actor_params) {
  fisher_ = fisher_count_ > 0.0 ? nn::Vector(fisher_sum_ / static_cast<Scalar>(fisher_count_)) : nn::Vector(fisher_sum_);
  const Scalar max = fisher_.size() > 0 ? fisher_.maxCoeff() : Scalar(0);
  if (max > Scalar(0)) fisher_ /= max;
  fisher_sum_.setZero();
  fisher_count_ = 0.0;
  multiplier_ = 1.0;
  active_ = true;
  const bool have_source = best_score_.has_value();
  source_ = have_source ? best_params_ : actor_params;
  if (have_source) actor_params = source_;
  best_score_.reset();
  return have_source;
}

void Ewc::add_penalty(nn::Vector& grad, const nn::Vector& params) const {
  if (!active_) return;
  const auto w = static_cast<Scalar>(config_.beta * multiplier_);
  grad.array() += w * fisher_.array() * (params - source_).array();
}

void Ewc::end_learning_episode() {
  if (config_.eta >= 0.0) multiplier_ *= config_.eta;
}

// source_ and best_params_ stay empty until the first transfer and the first offer.
template <class Archive, class Self>
void Ewc::fields(Archive& a, Self& self) {
  a.field("fisher_sum", nn::sized(self.fisher_sum_));
  a.field("fisher", nn::sized(self.fisher_));
  nn::resized_field(a, "source", self.source_);
  nn::resized_field(a, "best_params", self.best_params_);
  a.field("fisher_count", self.fisher_count_);
  util::optional_field(a, "has_best_score", "best_score", self.best_score_);
  a.field("multiplier", self.multiplier_);
  a.field("active", self.active_);
}

void Ewc::save(util::StateWriter& out) const { fields(out, *this); }
void Ewc::load(util::StateReader& in) { fields(in, *this); }

}  // namespace sprout::agents

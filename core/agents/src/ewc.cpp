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

void Ewc::save(util::StateWriter& out) const {
  nn::save_vector(out, "fisher_sum", fisher_sum_);
  nn::save_vector(out, "fisher", fisher_);
  nn::save_vector(out, "source", source_);
  nn::save_vector(out, "best_params", best_params_);
  out.f64("fisher_count", fisher_count_);
  out.flag("has_best_score", best_score_.has_value());
  out.f64("best_score", best_score_.value_or(0.0));
  out.f64("multiplier", multiplier_);
  out.flag("active", active_);
}

void Ewc::load(util::StateReader& in) {
  nn::load_vector(in, "fisher_sum", fisher_sum_);
  nn::load_vector(in, "fisher", fisher_);
  nn::load_resized(in, "source", source_);
  nn::load_resized(in, "best_params", best_params_);
  fisher_count_ = in.f64("fisher_count");
  const bool has_best_score = in.flag("has_best_score");
  const double best_score = in.f64("best_score");
  best_score_ = has_best_score ? std::optional(best_score) : std::nullopt;
  multiplier_ = in.f64("multiplier");
  active_ = in.flag("active");
}

}  // namespace sprout::agents

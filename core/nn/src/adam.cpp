#include "sprout/nn/adam.hpp"

#include <cmath>
#include <stdexcept>

#include "sprout/nn/state_io.hpp"

namespace sprout::nn {

Adam::Adam(Eigen::Index num_params, AdamConfig config)
    : config_(config), m_(Vector::Zero(num_params)), v_(Vector::Zero(num_params)) {}

void Adam::step(Vector& params, const Vector& grad) {
  if (grad.size() != m_.size() || params.size() != m_.size()) throw std::invalid_argument("Adam::step: size mismatch");
  ++t_;
  const auto b1 = static_cast<Scalar>(config_.beta1);
  const auto b2 = static_cast<Scalar>(config_.beta2);
  m_ = b1 * m_ + (Scalar(1) - b1) * grad;
  v_ = b2 * v_ + (Scalar(1) - b2) * grad.cwiseProduct(grad);
  const double correction = std::sqrt(1.0 - std::pow(config_.beta2, static_cast<double>(t_))) /
                            (1.0 - std::pow(config_.beta1, static_cast<double>(t_)));
  const auto step_size = static_cast<Scalar>(config_.learning_rate * correction);
  params.array() -= step_size * m_.array() / (v_.array().sqrt() + static_cast<Scalar>(config_.epsilon));
}

void Adam::reset() {
  m_.setZero();
  v_.setZero();
  t_ = 0;
}

template <class Archive, class Self>
void Adam::fields(Archive& a, Self& self) {
  a.field("m", sized(self.m_));
  a.field("v", sized(self.v_));
  a.field("t", self.t_);
}

void Adam::save(util::StateWriter& out) const { fields(out, *this); }
void Adam::load(util::StateReader& in) { fields(in, *this); }

}  // namespace sprout::nn

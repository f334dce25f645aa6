#include "sprout/nn/mlp.hpp"

#include <stdexcept>

#include "sprout/nn/state_io.hpp"

namespace sprout::nn {

Mlp::Mlp(const MlpShape& shape)
    : shape_(shape), input_dl_(shape.input), output_dl_(shape.output), bn_(shape.input_batch_norm ? shape.input : 0) {
  if (shape.input <= 0 || shape.output <= 0) throw std::invalid_argument("Mlp: input and output sizes must be positive");
  int in = shape.input;
  Eigen::Index offset = 0;
  std::vector<int> widths = shape.hidden;
  widths.push_back(shape.output);
  for (std::size_t l = 0; l < widths.size(); ++l) {
    layers_.emplace_back(in, widths[l], offset);
    const std::string prefix = "fc" + std::to_string(l);
    const Dense& layer = layers_.back();
    layout_.push_back({prefix + ".weight", offset, layer.weight_count()});
    layout_.push_back({prefix + ".bias", offset + layer.weight_count(), widths[l]});
    offset += layer.size();
    in = widths[l];
  }
  params_ = Vector::Zero(offset);
  grads_ = Vector::Zero(offset);
  inputs_.resize(layers_.size());
}

void Mlp::init_normal(util::Rng& rng, Scalar std) {
  for (Eigen::Index i = 0; i < params_.size(); ++i) params_[i] = static_cast<Scalar>(rng.normal(0.0, std));
}

void Mlp::infer_input(const Matrix& x, Matrix& gated, Matrix& out) const {
  if (!shape_.input_batch_norm) {
    out = x;
    input_dl_.apply(out);
    return;
  }
  gated = x;
  input_dl_.apply(gated);
  bn_.forward_infer(gated, out);
  if (shape_.ungated_input_statistics) input_dl_.apply(out);  // the raw statistics would shift gated-off zeros
}

const Matrix& Mlp::forward(const Matrix& x, Mode mode) {
  if (x.rows() != shape_.input) throw std::invalid_argument("Mlp::forward: input has the wrong number of rows");
  if (mode == Mode::train && shape_.input_batch_norm) {
    gated_input_ = x;
    input_dl_.apply(gated_input_);
    if (shape_.ungated_input_statistics)
      bn_.forward_train(gated_input_, inputs_[0], x);  // gated-off rows are 0 in the batch, so their output is 0
    else
      bn_.forward_train(gated_input_, inputs_[0]);
  } else {
    infer_input(x, gated_input_, inputs_[0]);
  }
  const Scalar* p = params_.data();
  const std::size_t last = layers_.size() - 1;
  for (std::size_t l = 0; l < last; ++l) {
    layers_[l].forward(p, inputs_[l], inputs_[l + 1]);
    activate(shape_.activation, inputs_[l + 1]);
  }
  layers_[last].forward(p, inputs_[last], output_);
  output_dl_.apply(output_);
  return output_;
}

Matrix Mlp::predict(const Matrix& x) const {
  if (x.rows() != shape_.input) throw std::invalid_argument("Mlp::predict: input has the wrong number of rows");
  Matrix gated, h, next;
  infer_input(x, gated, h);
  const Scalar* p = params_.data();
  const std::size_t last = layers_.size() - 1;
  for (std::size_t l = 0; l < last; ++l) {
    layers_[l].forward(p, h, next);
    activate(shape_.activation, next);
    h.swap(next);
  }
  layers_[last].forward(p, h, next);
  output_dl_.apply(next);
  return next;
}

void Mlp::backward(const Matrix& dy, bool with_param_grads, bool with_input_grad) {
  delta_ = dy;
  output_dl_.backward(delta_);
  const Scalar* p = params_.data();
  for (std::size_t l = layers_.size(); l-- > 0;) {
    if (with_param_grads) layers_[l].param_grads(inputs_[l], delta_, grads_.data());
    if (l == 0 && !with_input_grad) break;
    layers_[l].input_grad(p, delta_, back_);
    if (l > 0) activation_backward(shape_.activation, inputs_[l], back_);
    delta_.swap(back_);
  }
  if (!with_input_grad) return;
  if (shape_.input_batch_norm) {
    bn_.backward(delta_, input_grad_);
  } else {
    input_grad_.swap(delta_);
  }
  input_dl_.backward(input_grad_);
}

void Mlp::copy_from(const Mlp& other) {
  if (other.params_.size() != params_.size()) throw std::invalid_argument("Mlp::copy_from: shape mismatch");
  params_ = other.params_;
  bn_ = other.bn_;
  input_dl_ = other.input_dl_;
  output_dl_ = other.output_dl_;
}

void Mlp::soft_update_from(const Mlp& other, Scalar tau) {
  if (other.params_.size() != params_.size()) throw std::invalid_argument("Mlp::soft_update_from: shape mismatch");
  params_ = tau * other.params_ + (Scalar(1) - tau) * params_;
}

MlpState Mlp::state() const {
  MlpState s;
  s.params = params_;
  if (shape_.input_batch_norm) {
    s.bn_count = bn_.count();
    s.bn_mean_sum = bn_.mean_sum();
    s.bn_var_sum = bn_.var_sum();
  }
  s.input_theta = input_dl_.theta();
  s.output_theta = output_dl_.theta();
  return s;
}

void Mlp::set_state(const MlpState& s) {
  if (s.params.size() != params_.size()) throw std::invalid_argument("Mlp::set_state: parameter count mismatch");
  params_ = s.params;
  if (shape_.input_batch_norm) bn_.set_running(s.bn_count, s.bn_mean_sum, s.bn_var_sum);
  input_dl_.set_theta(s.input_theta);
  output_dl_.set_theta(s.output_theta);
}

// The DL theta goes through set_theta, which recomputes the gates.
template <class Archive, class Self>
void Mlp::fields(Archive& a, Self& self) {
  a.field("params", sized(self.params_));
  a.field("grads", sized(self.grads_));
  Vector input_theta = self.input_dl_.theta(), output_theta = self.output_dl_.theta();
  a.field("input_theta", sized(input_theta));
  a.field("output_theta", sized(output_theta));
  if constexpr (Archive::loading) {
    self.input_dl_.set_theta(input_theta);
    self.output_dl_.set_theta(output_theta);
  }
  a.section("batch_norm", self.bn_);
}

void Mlp::save(util::StateWriter& out) const { fields(out, *this); }
void Mlp::load(util::StateReader& in) { fields(in, *this); }

}  // namespace sprout::nn

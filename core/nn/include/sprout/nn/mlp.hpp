#pragma once
// A multilayer perceptron with developmental layers, the one network shape of the paper's agents:
//   x -> DL_in -> [BN] -> Dense -> act -> ... -> Dense -> DL_out -> y        (output layer linear)
// The actor is DL_s -> BN -> 50 -> 25 -> a -> DL_a; DDPG's Q critic takes concat(s, a) with DL_in the
// concatenation of DL_s and DL_a; NFAC's V critic is DL_s -> 50 -> 25 -> 1.
//
// Trainable parameters (weights and biases) live in one flat vector with a fixed layout (layout()), so the
// optimizer, EWC and soft updates are vector operations keyed by that stable layout. BN statistics and the DL
// theta are state, not parameters: soft updates and EWC never touch them. Not thread-safe.
#include <string>
#include <vector>

#include "sprout/nn/activation.hpp"
#include "sprout/nn/batch_norm.hpp"
#include "sprout/nn/dense.hpp"
#include "sprout/nn/developmental_layer.hpp"
#include "sprout/nn/types.hpp"
#include "sprout/util/rng.hpp"
#include "sprout/util/state_archive_fwd.hpp"

namespace sprout::nn {

struct MlpShape {
  int input = 0;
  std::vector<int> hidden;     // hidden layer widths
  int output = 0;
  Activation activation = Activation::leaky_relu;
  bool input_batch_norm = false;
  // With input BN: the running statistics of gated-off inputs come from the raw (ungated) input, and their
  // normalised output stays 0, so a dim that opens is normalised with statistics of its own.
  bool ungated_input_statistics = false;
};

// One named block of the flat parameter vector.
struct ParamBlock {
  std::string name;  // e.g. "fc0.weight", "fc2.bias"
  Eigen::Index offset = 0;
  Eigen::Index size = 0;
};

enum class Mode { train, infer };  // BN: batch statistics (and running update) or running statistics

// Everything that defines a network's function, for save/load and copies.
struct MlpState {
  Vector params;
  Scalar bn_count = 0;
  Vector bn_mean_sum, bn_var_sum;  // empty without BN
  Vector input_theta, output_theta;
};

class Mlp {
 public:
  explicit Mlp(const MlpShape& shape);

  const MlpShape& shape() const { return shape_; }
  const std::vector<ParamBlock>& layout() const { return layout_; }
  Eigen::Index num_params() const { return params_.size(); }

  // Weights and biases ~ N(0, std), drawn in layout order (so the draw depends on the shape only).
  void init_normal(util::Rng& rng, Scalar std);

  Vector& params() { return params_; }
  const Vector& params() const { return params_; }
  // Gradient of the last backward(), same layout as params().
  const Vector& grads() const { return grads_; }
  Vector& grads() { return grads_; }

  DevelopmentalLayer& input_dl() { return input_dl_; }
  const DevelopmentalLayer& input_dl() const { return input_dl_; }
  DevelopmentalLayer& output_dl() { return output_dl_; }
  const DevelopmentalLayer& output_dl() const { return output_dl_; }
  bool has_batch_norm() const { return shape_.input_batch_norm; }
  BatchNorm& batch_norm() { return bn_; }
  const BatchNorm& batch_norm() const { return bn_; }

  // Forward a batch (input x N); returns the output (output x N), valid until the next forward.
  // Mode::train updates the BN running statistics.
  const Matrix& forward(const Matrix& x, Mode mode);
  // The Mode::infer output of x, leaving the buffers of the last forward (and so backward) untouched.
  Matrix predict(const Matrix& x) const;
  // Back-propagates dL/dy of the last forward (which must have been Mode::train when BN is on).
  // with_param_grads: writes grads(); with_input_grad: makes input_grad() valid.
  void backward(const Matrix& dy, bool with_param_grads, bool with_input_grad);
  const Matrix& input_grad() const { return input_grad_; }

  // Copies everything (parameters, BN statistics, DL theta) from a network of the same shape.
  void copy_from(const Mlp& other);
  // params <- tau * other.params + (1 - tau) * params; BN statistics and theta untouched.
  void soft_update_from(const Mlp& other, Scalar tau);

  MlpState state() const;
  // Restores a saved state; throws std::invalid_argument on a size mismatch.
  void set_state(const MlpState& state);
  // Everything mutable but the per-forward buffers (parameters, last gradient, DL theta, BN sums), for checkpoints.
  void save(util::StateWriter& out) const;
  void load(util::StateReader& in);

 private:
  template <class Archive, class Self>
  static void fields(Archive& a, Self& self);
  // x gated by DL_in and normalised with the running statistics (the first layer's input in Mode::infer).
  void infer_input(const Matrix& x, Matrix& gated, Matrix& out) const;

  MlpShape shape_;
  std::vector<Dense> layers_;
  std::vector<ParamBlock> layout_;
  Vector params_, grads_;
  DevelopmentalLayer input_dl_, output_dl_;
  BatchNorm bn_;
  // Per-forward buffers: inputs_[0] is the (gated, normalised) network input, inputs_[l] the input of layer l.
  std::vector<Matrix> inputs_;
  Matrix gated_input_, output_, delta_, back_;
  Matrix input_grad_;
};

}  // namespace sprout::nn

#include "sprout/nn/developmental_layer.hpp"

#include <stdexcept>

namespace sprout::nn {

DevelopmentalLayer::DevelopmentalLayer(int dim) : theta_(Vector::Ones(dim)), gate_(Vector::Ones(dim)) {}

void DevelopmentalLayer::set_theta(const Vector& theta) {
  if (theta.size() != theta_.size()) throw std::invalid_argument("DevelopmentalLayer::set_theta: size mismatch");
  theta_ = theta.cwiseMax(Scalar(0)).cwiseMin(Scalar(1));
  gate_ = (theta_.array() >= kThreshold).select(Vector::Ones(dim()), Vector::Zero(dim()));
  all_enabled_ = dim() == 0 || gate_.minCoeff() == Scalar(1);
}

void DevelopmentalLayer::set_gate(const Vector& gate) {
  if (gate.size() != theta_.size()) throw std::invalid_argument("DevelopmentalLayer::set_gate: size mismatch");
  gate_ = gate.cwiseMax(Scalar(0)).cwiseMin(Scalar(1));
  theta_ = (gate_.array() > Scalar(0)).select(Vector::Ones(dim()), Vector::Zero(dim()));
  all_enabled_ = dim() == 0 || gate_.minCoeff() == Scalar(1);
}

void DevelopmentalLayer::apply(Matrix& x) const {
  if (all_enabled_) return;
  x.array().colwise() *= gate_.array();
}

}  // namespace sprout::nn

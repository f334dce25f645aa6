#pragma once
// Scalar and matrix types of the networks. Batches are matrices with one sample per column.
#include <Eigen/Core>

namespace sprout::nn {

#ifdef SPROUT_SCALAR_FLOAT
using Scalar = float;  // build option SPROUT_SCALAR=float
#else
using Scalar = double;  // default: the reference trains in double
#endif

using Matrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;  // rows: features, columns: samples
using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
using MatrixMap = Eigen::Map<Matrix>;
using ConstMatrixMap = Eigen::Map<const Matrix>;
using VectorMap = Eigen::Map<Vector>;
using ConstVectorMap = Eigen::Map<const Vector>;

}  // namespace sprout::nn

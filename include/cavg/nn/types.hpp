// Shared types of the nn layer. Convention for every batched matrix: rows = samples, columns =
// features. A minibatch of N rows usually holds whole frames (frame t's agents occupy consecutive
// rows). Graph inputs:
//   nbr_idx (N x K, K = max_neighbors + 1): row indices INTO THE SAME BATCH of each row's
//     neighbours; column 0 = the row itself; -1 = empty slot. A row with nbr_idx(i, 0) < 0 is
//     absent (a dead agent slot): graph layers and trunks output zeros for it, ignore its incoming
//     gradient, and never read it as a neighbour of another row.
//   nbr_w (N x K): adjacency weights M(i, j) of the slots (0 for empty slots; column 0 holds the
//     self loop A).
#pragma once

#include <Eigen/Core>

namespace cavg::nn {

using Mat = Eigen::MatrixXf;
using MatI = Eigen::MatrixXi;
using RowVec = Eigen::RowVectorXf;
/// Row-major float matrix, used internally where rows are gathered or scattered by index.
using RowMat = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using RowMatI = Eigen::Matrix<int, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// Element-wise activation functions.
enum class Activation { kIdentity, kRelu, kTanh };

/// True when row `i` of a graph batch is present (its self slot is filled).
inline bool row_present(const Eigen::Ref<const MatI>& nbr_idx, int i) { return nbr_idx(i, 0) >= 0; }

}  // namespace cavg::nn

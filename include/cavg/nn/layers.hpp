// Layers with forward and backward passes over batched float matrices (rows = samples).
//
// Common contract of every layer:
//  - forward() caches what backward() needs and returns a reference to an internal output buffer,
//    valid until the next forward() of the same layer.
//  - backward(dy) must follow the forward() whose output dy refers to; it ADDS parameter gradients
//    into the ParamStore's grad matrices and returns d(loss)/d(input) in an internal buffer (empty
//    when need_dx is false, which skips that product).
//  - Buffers are resized on first use and reused: with a constant batch size no Eigen allocation
//    happens after the first call (the big products use noalias()).
// Initialisation (deterministic from the caller's std::mt19937_64): weights scaled-uniform
// U(-g/sqrt(fan_in), g/sqrt(fan_in)) with gain g (default 1), biases zero.
#pragma once

#include <random>
#include <string>

#include "cavg/nn/param_store.hpp"
#include "cavg/nn/types.hpp"

namespace cavg::nn {

/// out = act(pre), element-wise. `pre` and `out` have the same shape; may alias.
void apply_activation(Activation act, const Eigen::Ref<const Mat>& pre, Eigen::Ref<Mat> out);
/// dx = dy * act'(pre), with the derivative computed from the OUTPUT `out` = act(pre)
/// (ReLU: out > 0; tanh: 1 - out^2; identity: 1). dx may alias dy.
void activation_backward(Activation act, const Eigen::Ref<const Mat>& out,
                         const Eigen::Ref<const Mat>& dy, Eigen::Ref<Mat> dx);

/// y = x W + b. Parameters "<name>.w" (in_dim x out_dim), "<name>.b" (1 x out_dim).
class Linear {
 public:
  Linear(ParamStore& store, const std::string& name, int in_dim, int out_dim,
         std::mt19937_64& rng, float init_gain = 1.0f);
  /// x (N x in_dim) -> y (N x out_dim). Copies x for backward.
  const Mat& forward(const Eigen::Ref<const Mat>& x);
  /// dy (N x out_dim) -> dx (N x in_dim).
  const Mat& backward(const Eigen::Ref<const Mat>& dy, bool need_dx = true);
  int in_dim() const { return in_dim_; }
  int out_dim() const { return out_dim_; }
  Param& weight() { return *w_; }
  Param& bias() { return *b_; }
  /// Re-points the layer at the same-named parameters of `store` (same shapes, else
  /// std::invalid_argument): a second layer object with its own buffers (e.g. for single-frame
  /// inference beside minibatch training) then shares the parameters of the first.
  void bind_params(ParamStore& store);

 private:
  int in_dim_, out_dim_;
  Param* w_;
  Param* b_;
  Mat x_, y_, dx_;
};

/// Element-wise activation as a layer (no parameters).
class ActivationLayer {
 public:
  explicit ActivationLayer(Activation act) : act_(act) {}
  const Mat& forward(const Eigen::Ref<const Mat>& x);
  const Mat& backward(const Eigen::Ref<const Mat>& dy);
  Activation activation() const { return act_; }

 private:
  Activation act_;
  Mat y_, dx_;
};

/// Graph convolution of method.md Eq. 5 over the neighbour slots of each row:
///   S_i = sum_j M_ij H_j, D_i = sum_j M_ij (over valid slots), Z_i = [S_i, S_i / D_i]
///   (S_i / D_i := 0 when D_i = 0), out_i = act(Z_i W + b).
/// A slot is valid when its index is >= 0 and names a present row. Absent rows output zeros.
/// Parameters "<name>.w" (2 in_dim x out_dim), "<name>.b" (1 x out_dim).
class GraphConv {
 public:
  GraphConv(ParamStore& store, const std::string& name, int in_dim, int out_dim,
            Activation act, std::mt19937_64& rng);
  /// h (N x in_dim), nbr_idx (N x K), nbr_w (N x K) -> out (N x out_dim).
  const Mat& forward(const Eigen::Ref<const Mat>& h, const Eigen::Ref<const MatI>& nbr_idx,
                     const Eigen::Ref<const Mat>& nbr_w);
  /// dy (N x out_dim) -> dh (N x in_dim). Gradient rows of absent rows are ignored.
  const Mat& backward(const Eigen::Ref<const Mat>& dy, bool need_dh = true);
  int in_dim() const { return in_dim_; }
  int out_dim() const { return out_dim_; }
  /// Re-points the layer at the same-named parameters of `store` (same shapes, else
  /// std::invalid_argument): a second layer object with its own buffers (e.g. for single-frame
  /// inference beside minibatch training) then shares the parameters of the first.
  void bind_params(ParamStore& store);

 private:
  int in_dim_, out_dim_;
  Activation act_;
  Param* w_;
  Param* b_;
  RowMatI idx_;     // (N x K) copy of nbr_idx with invalid slots set to -1
  Mat w_slot_;      // (N x K) weights of valid slots, 0 elsewhere
  Eigen::VectorXf inv_deg_;  // (N) 1 / D_i, 0 when D_i = 0
  Eigen::VectorXf present_;  // (N) 1 for present rows, 0 for absent
  RowMat hr_, z_, dz_, dhr_;
  Mat out_, dpre_, dh_;
};

/// Masked multi-head scaled dot-product attention over the neighbour slots of each row
/// (method.md Eq. 6-10). With a = model_dim, d = a / heads:
///   [Q K V] = h Wqkv; per head, phi_ik = softmax over valid slots k of q_i . k_j(k) / sqrt(d);
///   o_i = concat_heads(sum_k phi_ik v_j(k)); out_i = o_i Wo + bo.
/// Valid slots as in GraphConv; the self slot is always valid for a present row, so every softmax
/// is well defined. Absent rows output zeros. No biases on Q, K, V. Keys and values are
/// projected once per row and gathered by every row that has it as a neighbour.
/// Parameters "<name>.qkv.w" (in_dim x 3a), "<name>.o.w" (a x out_dim), "<name>.o.b" (1 x out_dim).
class MultiHeadAttention {
 public:
  /// 1 <= heads <= 64 and model_dim % heads == 0 (std::invalid_argument otherwise).
  MultiHeadAttention(ParamStore& store, const std::string& name, int in_dim, int model_dim,
                     int heads, int out_dim, std::mt19937_64& rng);
  /// h (N x in_dim), nbr_idx (N x K) -> out (N x out_dim).
  const Mat& forward(const Eigen::Ref<const Mat>& h, const Eigen::Ref<const MatI>& nbr_idx);
  /// dy (N x out_dim) -> dh (N x in_dim).
  const Mat& backward(const Eigen::Ref<const Mat>& dy, bool need_dh = true);
  /// Attention weights of the last forward: (N x K*heads), entry (i, k*heads + h); 0 on invalid
  /// slots and absent rows.
  const RowMat& attention_weights() const { return phi_; }
  int in_dim() const { return in_dim_; }
  int out_dim() const { return out_dim_; }
  int heads() const { return heads_; }
  /// Re-points the layer at the same-named parameters of `store` (same shapes, else
  /// std::invalid_argument): a second layer object with its own buffers (e.g. for single-frame
  /// inference beside minibatch training) then shares the parameters of the first.
  void bind_params(ParamStore& store);

 private:
  int in_dim_, model_dim_, heads_, head_dim_, out_dim_;
  Param* wqkv_;
  Param* wo_;
  Param* bo_;
  RowMatI idx_;     // (N x K) valid-slot indices, -1 elsewhere
  Eigen::VectorXf present_;
  Mat h_;
  // Working layout: head-interleaved columns (layers.cpp): qkv_, o_, do_, dqkv_ and the weight
  // copies wqkv_il_ (in_dim x 3a), wo_il_ (a x out_dim) and their gradients.
  RowMat qkv_, phi_, o_, do_, dqkv_;
  Mat wqkv_il_, wo_il_, gwqkv_il_, gwo_il_;
  Mat out_, dy_, dh_;
  Eigen::VectorXf ds_;  // (K * heads) per-row scratch of backward
};

}  // namespace cavg::nn

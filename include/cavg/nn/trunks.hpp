// Composite trunks: the CAVG trunk of method.md section 2 and a plain MLP trunk.
#pragma once

#include <memory>
#include <random>
#include <string>
#include <vector>

#include "cavg/nn/layers.hpp"

namespace cavg::nn {

struct CavgTrunkSettings {
  int obs_dim = 6;
  int encoder_hidden = 64;  // encoder obs -> encoder_hidden -> encoder_out, ReLU after both
  int encoder_out = 64;
  int gcn_out = 64;
  Activation gcn_activation = Activation::kRelu;
  int heads = 8;            // attention heads; 0 = attention omitted
  int attention_dim = 64;   // model width a of Q, K, V (divisible by heads)
  int attention_out = 64;   // width of the attention output projection Wo
};

/// obs -> encoder MLP (ReLU) -> e; GraphConv(e) -> g; attention(g) -> s (when heads > 0);
/// out = concat(e, g, s) (N x out_dim()). Absent rows (nbr_idx(i, 0) < 0): e is zeroed, so the
/// whole output row is zero and neither the row nor its gradient reaches other rows. When some
/// rows are absent the layers run on the present rows only (packed in order, indices remapped):
/// the same outputs, and parameter gradients that differ from a full-batch pass at most in
/// rounding (the zero contributions of absent rows are no longer summed).
/// Parameter names start with "<prefix>.": enc0, enc1, gcn, att.
class CavgTrunk {
 public:
  CavgTrunk(ParamStore& store, const std::string& prefix, const CavgTrunkSettings& settings,
            std::mt19937_64& rng);
  /// obs (N x obs_dim), nbr_idx (N x K), nbr_w (N x K) -> (N x out_dim()).
  const Mat& forward(const Eigen::Ref<const Mat>& obs, const Eigen::Ref<const MatI>& nbr_idx,
                     const Eigen::Ref<const Mat>& nbr_w);
  /// d_out (N x out_dim()) -> adds all parameter gradients (no input gradient).
  void backward(const Eigen::Ref<const Mat>& d_out);
  int out_dim() const { return out_dim_; }
  const CavgTrunkSettings& settings() const { return settings_; }
  /// Description of the architecture for checkpoint fingerprints, e.g. "cavg_trunk(obs=6,...)".
  std::string architecture() const;
  /// GEMM FLOPs of one forward+backward per sample (2 m n k per product, m = 1).
  double gemm_flops_per_sample() const;
  /// Re-points every layer at the same-named parameters of `store` (see Linear::bind_params).
  void bind_params(ParamStore& store);

 private:
  /// The layers on every row of the given batch (absent rows computed and zeroed).
  const Mat& forward_rows(const Eigen::Ref<const Mat>& obs, const Eigen::Ref<const MatI>& nbr_idx,
                          const Eigen::Ref<const Mat>& nbr_w);
  void backward_rows(const Eigen::Ref<const Mat>& d_out);

  CavgTrunkSettings settings_;
  int out_dim_;
  Linear enc0_, enc1_;
  GraphConv gcn_;
  std::unique_ptr<MultiHeadAttention> att_;
  Eigen::VectorXf present_;
  Mat e0_, e1_, out_, d_e1_, d_e0_, d_g_;
  // Compaction of the last forward (when some rows were absent): present rows in order, row ->
  // packed index (-1 absent), the packed inputs (grow-only capacity), the scattered output and
  // the packed output gradient.
  bool compact_ = false;
  std::vector<int> rows_, pos_;
  Mat cobs_, cw_, full_out_, cd_out_;
  MatI cidx_;
};

struct MlpTrunkSettings {
  int in_dim = 6;
  int hidden = 64;
  int layers = 2;  // number of hidden layers (>= 1): in -> hidden -> ... -> hidden
  Activation activation = Activation::kRelu;
};

/// x -> act(L1 x) -> act(L2 .) ... (N x hidden). Parameter names "<prefix>.l<k>".
/// Forward and backward run every layer on one panel of rows before the next panel, so that a
/// panel's activations and gradients stay in cache between layers (the products are those of
/// Linear: bias written first, panels of 128 rows, weight gradients accumulated panel by panel).
class MlpTrunk {
 public:
  MlpTrunk(ParamStore& store, const std::string& prefix, const MlpTrunkSettings& settings,
           std::mt19937_64& rng);
  const Mat& forward(const Eigen::Ref<const Mat>& x);
  /// y = forward(x) w + b for a one-output linear layer (w: hidden x 1, b: 1 x 1) without
  /// keeping the activations (panel scratch only; no backward may follow). Bit-identical to
  /// forward() followed by y = h w, y += b.
  void infer_linear1(const Eigen::Ref<const Mat>& x, const Mat& w, const Mat& b, Mat& y);
  /// d_out (N x hidden) -> adds parameter gradients (unless param_grads is false: then only the
  /// input gradient is computed); returns dx (N x in_dim) when need_dx, else an empty matrix.
  /// dx_first_col > 0: dx holds only the input columns [dx_first_col, in_dim) (N x (in_dim -
  /// dx_first_col)); a multiple of Eigen's kernel width (dx_col_multiple()) keeps every entry
  /// bit-identical to the same column of the full dx.
  const Mat& backward(const Eigen::Ref<const Mat>& d_out, bool need_dx = false,
                      bool param_grads = true, Eigen::Index dx_first_col = 0);
  /// backward(g * w^T, ...) of the trunk under a one-output linear layer (g: N x 1 that layer's
  /// output gradient, w: hidden x 1 its weight), with d_out formed panel by panel instead of as an
  /// N x hidden matrix; bit-identical to the product Eigen evaluates for g * w^T.
  const Mat& backward_rank1(const Eigen::Ref<const Mat>& g, const Eigen::Ref<const Mat>& w,
                            bool need_dx = false, bool param_grads = true,
                            Eigen::Index dx_first_col = 0);
  /// The column multiple of backward()'s dx_first_col (the register-block width of Eigen's
  /// float GEMM kernel: a column keeps its place within its block).
  static Eigen::Index dx_col_multiple();
  int out_dim() const { return settings_.hidden; }
  std::string architecture() const;
  /// GEMM FLOPs of one forward+backward per sample (2 k n per product: forward, dW, and dX for
  /// every layer but the first unless need_dx).
  double gemm_flops_per_sample(bool need_dx = false) const;
  /// Re-points every layer at the same-named parameters of `store` (see Linear::bind_params).
  void bind_params(ParamStore& store);

 private:
  // backward() and backward_rank1(): top(r0, m, d) writes the gradient of the last layer's
  // pre-activation for rows [r0, r0 + m) into d (m x hidden).
  template <typename Top>
  const Mat& backward_panels(const Top& top, bool need_dx, bool param_grads,
                             Eigen::Index dx_first_col);

  MlpTrunkSettings settings_;
  std::vector<Linear> lin_;  // parameter holders; the trunk runs the products itself
  Mat x_;                    // (N x in_dim) copy of the last input
  std::vector<Mat> act_out_;
  Mat d_a_, d_b_, dx_;       // per-panel gradient scratch (kPanelRows x hidden), dx (N x in_dim)
  Mat p_a_, p_b_;            // infer_linear1()'s per-panel activations
};

}  // namespace cavg::nn

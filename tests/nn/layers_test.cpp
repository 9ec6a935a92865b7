#include "cavg/nn/layers.hpp"

#include "nn_test_util.hpp"

namespace cavg::nn {
namespace {

using test::expect_input_grad;
using test::expect_param_grads;
using test::make_graph;
using test::random_mat;
using test::weighted_sum;

TEST(Linear, ForwardMatchesHandComputed) {
  std::mt19937_64 rng(1);
  ParamStore store;
  Linear lin(store, "l", 2, 1, rng);
  lin.weight().value << 2.0f, -1.0f;
  lin.bias().value << 0.5f;
  Mat x(2, 2);
  x << 1.0f, 3.0f, -2.0f, 0.25f;
  const Mat& y = lin.forward(x);
  EXPECT_FLOAT_EQ(y(0, 0), 2.0f - 3.0f + 0.5f);
  EXPECT_FLOAT_EQ(y(1, 0), -4.0f - 0.25f + 0.5f);
}

TEST(Linear, GradientsMatchFiniteDifferences) {
  std::mt19937_64 rng(2);
  ParamStore store;
  Linear lin(store, "l", 4, 3, rng);
  Mat x = random_mat(6, 4, 1.0f, rng);
  const Mat r = random_mat(6, 3, 1.0f, rng);
  auto loss = [&]() { return weighted_sum(lin.forward(x), r); };
  expect_param_grads(store, loss, [&]() {
    store.zero_grad();
    lin.forward(x);
    lin.backward(r);
  });
  lin.forward(x);
  const Mat dx = lin.backward(r);
  expect_input_grad(x, dx, loss);
}

TEST(Activation, ValuesAndFiniteDifferences) {
  std::mt19937_64 rng(3);
  Mat x = random_mat(5, 4, 2.0f, rng);
  x(0, 0) = -0.5f;
  const Mat r = random_mat(5, 4, 1.0f, rng);
  for (Activation act : {Activation::kIdentity, Activation::kRelu, Activation::kTanh}) {
    ActivationLayer layer(act);
    const Mat& y = layer.forward(x);
    const float want = act == Activation::kIdentity ? -0.5f
                       : act == Activation::kRelu   ? 0.0f
                                                    : std::tanh(-0.5f);
    EXPECT_FLOAT_EQ(y(0, 0), want);
    const Mat dx = layer.backward(r);
    expect_input_grad(x, dx, [&]() { return weighted_sum(layer.forward(x), r); });
  }
}

// Slow reference of Eq. 5 through a dense adjacency matrix.
Mat graph_conv_reference(const Mat& h, const test::GraphBatch& g, const Mat& w, const Mat& b,
                         Activation act) {
  const int n = static_cast<int>(h.rows());
  Mat m = Mat::Zero(n, n);
  for (int i = 0; i < n; ++i) {
    if (g.idx(i, 0) < 0) continue;
    for (int k = 0; k < g.idx.cols(); ++k) {
      const int j = g.idx(i, k);
      if (j >= 0 && g.idx(j, 0) >= 0) m(i, j) += g.w(i, k);
    }
  }
  Mat s = m * h;
  Mat z(n, 2 * h.cols());
  for (int i = 0; i < n; ++i) {
    const float d = m.row(i).sum();
    z.row(i).head(h.cols()) = s.row(i);
    z.row(i).tail(h.cols()) = (d != 0.0f ? 1.0f / d : 0.0f) * s.row(i);
  }
  Mat pre = z * w;
  pre.rowwise() += b.row(0);
  Mat out(n, w.cols());
  apply_activation(act, pre, out);
  for (int i = 0; i < n; ++i) {
    if (g.idx(i, 0) < 0) out.row(i).setZero();
  }
  return out;
}

TEST(GraphConv, ForwardMatchesDenseReference) {
  std::mt19937_64 rng(4);
  ParamStore store;
  GraphConv gc(store, "g", 3, 4, Activation::kTanh, rng);
  fill_uniform(store.get("g.b").value, 0.5f, rng);
  const test::GraphBatch g = make_graph(9, 4, {2, 7}, rng);
  const Mat h = random_mat(9, 3, 1.0f, rng);
  const Mat& out = gc.forward(h, g.idx, g.w);
  const Mat ref = graph_conv_reference(h, g, store.get("g.w").value, store.get("g.b").value,
                                       Activation::kTanh);
  EXPECT_LE((out - ref).cwiseAbs().maxCoeff(), 1e-5f);
  EXPECT_TRUE(out.row(2).isZero(0.0f));
  EXPECT_TRUE(out.row(7).isZero(0.0f));
}

TEST(GraphConv, GradientsMatchFiniteDifferencesWithMasks) {
  for (Activation act : {Activation::kRelu, Activation::kTanh}) {
    std::mt19937_64 rng(5);
    ParamStore store;
    GraphConv gc(store, "g", 3, 4, act, rng);
    fill_uniform(store.get("g.b").value, 0.3f, rng);
    const test::GraphBatch g = make_graph(10, 4, {3, 8}, rng);
    Mat h = random_mat(10, 3, 1.0f, rng);
    const Mat r = random_mat(10, 4, 1.0f, rng);
    auto loss = [&]() { return weighted_sum(gc.forward(h, g.idx, g.w), r); };
    expect_param_grads(store, loss, [&]() {
      store.zero_grad();
      gc.forward(h, g.idx, g.w);
      gc.backward(r);
    });
    gc.forward(h, g.idx, g.w);
    const Mat dh = gc.backward(r);
    expect_input_grad(h, dh, loss);
    // Absent rows neither receive gradient nor influence anything.
    EXPECT_TRUE(dh.row(3).isZero(0.0f));
    EXPECT_TRUE(dh.row(8).isZero(0.0f));
  }
}

TEST(GraphConv, ZeroDegreeRowIsFinite) {
  std::mt19937_64 rng(6);
  ParamStore store;
  GraphConv gc(store, "g", 2, 2, Activation::kRelu, rng);
  MatI idx(2, 2);
  idx << 0, 1, 1, -1;
  Mat w(2, 2);
  w << 0.0f, 0.0f, 1.0f, 0.0f;  // row 0: all weights zero, D = 0
  const Mat h = random_mat(2, 2, 1.0f, rng);
  const Mat& out = gc.forward(h, idx, w);
  EXPECT_TRUE(out.allFinite());
  EXPECT_TRUE(gc.backward(Mat::Ones(2, 2)).allFinite());
}

TEST(GraphConv, RejectsOutOfRangeIndex) {
  std::mt19937_64 rng(7);
  ParamStore store;
  GraphConv gc(store, "g", 2, 2, Activation::kRelu, rng);
  MatI idx(2, 2);
  idx << 0, 5, 1, -1;
  EXPECT_THROW(gc.forward(Mat::Ones(2, 2), idx, Mat::Ones(2, 2)), std::invalid_argument);
}

// Slow reference: per row and head, softmax over valid slots with small Eigen vectors.
Mat attention_reference(const Mat& h, const MatI& idx, ParamStore& store, int heads) {
  const Mat& wqkv = store.get("a.qkv.w").value;
  const int a = static_cast<int>(wqkv.cols() / 3), d = a / heads, n = static_cast<int>(h.rows());
  const Mat q = h * wqkv.leftCols(a), k = h * wqkv.middleCols(a, a), v = h * wqkv.rightCols(a);
  Mat o = Mat::Zero(n, a);
  for (int i = 0; i < n; ++i) {
    if (idx(i, 0) < 0) continue;
    for (int hh = 0; hh < heads; ++hh) {
      std::vector<double> s;
      std::vector<int> js;
      for (int kk = 0; kk < idx.cols(); ++kk) {
        const int j = idx(i, kk);
        if (j < 0 || idx(j, 0) < 0) continue;
        js.push_back(j);
        s.push_back(q.row(i).segment(hh * d, d).dot(k.row(j).segment(hh * d, d)) / std::sqrt(d));
      }
      const double mx = *std::max_element(s.begin(), s.end());
      double z = 0.0;
      for (double& x : s) z += (x = std::exp(x - mx));
      for (std::size_t c = 0; c < js.size(); ++c) {
        o.row(i).segment(hh * d, d) += static_cast<float>(s[c] / z) * v.row(js[c]).segment(hh * d, d);
      }
    }
  }
  Mat out = o * store.get("a.o.w").value;
  out.rowwise() += store.get("a.o.b").value.row(0);
  for (int i = 0; i < n; ++i) {
    if (idx(i, 0) < 0) out.row(i).setZero();
  }
  return out;
}

TEST(MultiHeadAttention, ForwardMatchesSlowReference) {
  std::mt19937_64 rng(8);
  ParamStore store;
  MultiHeadAttention att(store, "a", 5, 6, 3, 4, rng);
  fill_uniform(store.get("a.o.b").value, 0.5f, rng);
  const test::GraphBatch g = make_graph(11, 5, {0, 6}, rng);
  const Mat h = random_mat(11, 5, 1.5f, rng);
  const Mat& out = att.forward(h, g.idx);
  const Mat ref = attention_reference(h, g.idx, store, 3);
  EXPECT_LE((out - ref).cwiseAbs().maxCoeff(), 1e-5f);
  // Weights of each present row and head sum to 1 over valid slots, 0 on empty slots.
  const RowMat& phi = att.attention_weights();
  for (int i = 0; i < 11; ++i) {
    for (int hh = 0; hh < 3; ++hh) {
      float sum = 0.0f;
      for (int k = 0; k < 5; ++k) {
        if (g.idx(i, k) < 0) {
          EXPECT_EQ(phi(i, k * 3 + hh), 0.0f);
        }
        sum += phi(i, k * 3 + hh);
      }
      EXPECT_NEAR(sum, (i == 0 || i == 6) ? 0.0f : 1.0f, 1e-6f);
    }
  }
}

TEST(MultiHeadAttention, GradientsMatchFiniteDifferencesWithMasks) {
  for (int heads : {1, 2}) {
    std::mt19937_64 rng(9 + heads);
    ParamStore store;
    MultiHeadAttention att(store, "a", 3, 4, heads, 3, rng);
    const test::GraphBatch g = make_graph(9, 4, {1, 5}, rng);
    Mat h = random_mat(9, 3, 1.0f, rng);
    const Mat r = random_mat(9, 3, 1.0f, rng);
    auto loss = [&]() { return weighted_sum(att.forward(h, g.idx), r); };
    expect_param_grads(store, loss, [&]() {
      store.zero_grad();
      att.forward(h, g.idx);
      att.backward(r);
    });
    att.forward(h, g.idx);
    const Mat dh = att.backward(r);
    expect_input_grad(h, dh, loss);
    EXPECT_TRUE(dh.row(1).isZero(0.0f));
    EXPECT_TRUE(dh.row(5).isZero(0.0f));
  }
}

// The layer runs its per-slot loops in a head-interleaved layout with a separate code path per
// head count (1, 2, 4, 8, 16 and any other); every path must match the head-major reference and
// finite differences, the training default (8 heads of width 8) included.
TEST(MultiHeadAttention, EveryHeadCountPathMatchesReference) {
  for (int heads : {1, 2, 3, 4, 6, 8, 16}) {
    for (int head_dim : {1, 3, 8}) {
      std::mt19937_64 rng(100 + 7 * heads + head_dim);
      ParamStore store;
      const int a = heads * head_dim;
      MultiHeadAttention att(store, "a", 5, a, heads, 4, rng);
      fill_uniform(store.get("a.o.b").value, 0.5f, rng);
      const test::GraphBatch g = make_graph(13, 6, {2, 9}, rng);
      const Mat h = random_mat(13, 5, 1.5f, rng);
      const Mat& out = att.forward(h, g.idx);
      const Mat ref = attention_reference(h, g.idx, store, heads);
      EXPECT_LE((out - ref).cwiseAbs().maxCoeff(), 2e-5f) << heads << " heads of " << head_dim;
    }
  }
}

TEST(MultiHeadAttention, InterleavedPathGradientsMatchFiniteDifferences) {
  for (int heads : {3, 4, 8}) {
    std::mt19937_64 rng(40 + heads);
    ParamStore store;
    const int head_dim = heads == 8 ? 8 : 2;
    MultiHeadAttention att(store, "a", 4, heads * head_dim, heads, 3, rng);
    const test::GraphBatch g = make_graph(10, 5, {3}, rng);
    Mat h = random_mat(10, 4, 1.0f, rng);
    const Mat r = random_mat(10, 3, 1.0f, rng);
    auto loss = [&]() { return weighted_sum(att.forward(h, g.idx), r); };
    expect_param_grads(store, loss, [&]() {
      store.zero_grad();
      att.forward(h, g.idx);
      att.backward(r);
    });
    att.forward(h, g.idx);
    const Mat dh = att.backward(r);
    expect_input_grad(h, dh, loss);
    EXPECT_TRUE(dh.row(3).isZero(0.0f));
  }
}

TEST(MultiHeadAttention, AbsentRowsDoNotLeak) {
  std::mt19937_64 rng(12);
  ParamStore store;
  MultiHeadAttention att(store, "a", 3, 4, 2, 3, rng);
  const test::GraphBatch g = make_graph(8, 4, {2}, rng);
  Mat h = random_mat(8, 3, 1.0f, rng);
  const Mat before = att.forward(h, g.idx);
  h.row(2).setConstant(1e3f);  // garbage in the absent row
  const Mat after = att.forward(h, g.idx);
  EXPECT_TRUE(after.isApprox(before, 0.0f));
  EXPECT_TRUE(after.row(2).isZero(0.0f));
}

TEST(MultiHeadAttention, RejectsHeadsNotDividingWidth) {
  std::mt19937_64 rng(13);
  ParamStore store;
  EXPECT_THROW(MultiHeadAttention(store, "a", 3, 5, 2, 3, rng), std::invalid_argument);
  EXPECT_THROW(MultiHeadAttention(store, "b", 3, 4, 0, 3, rng), std::invalid_argument);
  EXPECT_THROW(MultiHeadAttention(store, "c", 3, 65, 65, 3, rng), std::invalid_argument);
}

}  // namespace
}  // namespace cavg::nn

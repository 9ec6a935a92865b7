#include "cavg/nn/trunks.hpp"

#include "nn_test_util.hpp"

namespace cavg::nn {
namespace {

using test::expect_param_grads;
using test::make_graph;
using test::random_mat;
using test::weighted_sum;

CavgTrunkSettings small_settings(int heads) {
  CavgTrunkSettings s;
  s.obs_dim = 3;
  s.encoder_hidden = 5;
  s.encoder_out = 4;
  s.gcn_out = 4;
  s.heads = heads;
  s.attention_dim = 4;
  s.attention_out = 3;
  return s;
}

TEST(CavgTrunk, OutputLayoutAndAbsentRows) {
  for (int heads : {0, 2}) {
    std::mt19937_64 rng(1);
    ParamStore store;
    CavgTrunk trunk(store, "actor", small_settings(heads), rng);
    EXPECT_EQ(trunk.out_dim(), heads > 0 ? 4 + 4 + 3 : 4 + 4);
    EXPECT_EQ(store.contains("actor.att.qkv.w"), heads > 0);
    const test::GraphBatch g = make_graph(10, 4, {4}, rng);
    Mat obs = random_mat(10, 3, 1.0f, rng);
    const Mat before = trunk.forward(obs, g.idx, g.w);
    EXPECT_EQ(before.cols(), trunk.out_dim());
    EXPECT_TRUE(before.allFinite());
    EXPECT_TRUE(before.row(4).isZero(0.0f));
    obs.row(4).setConstant(1e4f);  // whatever the absent slot holds, nobody sees it
    const Mat after = trunk.forward(obs, g.idx, g.w);
    EXPECT_TRUE(after == before);
  }
}

TEST(CavgTrunk, GradientsMatchFiniteDifferences) {
  for (int heads : {0, 1, 2}) {
    SCOPED_TRACE("heads=" + std::to_string(heads));
    std::mt19937_64 rng(20 + heads);
    ParamStore store;
    CavgTrunkSettings s = small_settings(heads);
    s.gcn_activation = heads == 1 ? Activation::kTanh : Activation::kRelu;
    CavgTrunk trunk(store, "t", s, rng);
    for (std::size_t p = 0; p < store.size(); ++p) {
      if (store.at(p).value.rows() == 1) fill_uniform(store.at(p).value, 0.2f, rng);  // biases
    }
    const test::GraphBatch g = make_graph(9, 4, {2, 6}, rng);
    const Mat obs = random_mat(9, 3, 1.0f, rng);
    const Mat r = random_mat(9, trunk.out_dim(), 1.0f, rng);
    auto loss = [&]() { return weighted_sum(trunk.forward(obs, g.idx, g.w), r); };
    expect_param_grads(
        store, loss,
        [&]() {
          store.zero_grad();
          trunk.forward(obs, g.idx, g.w);
          trunk.backward(r);
        },
        {}, 1000);
  }
}

TEST(CavgTrunk, DeterministicGivenSeed) {
  auto run = [](std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    ParamStore store;
    CavgTrunk trunk(store, "t", small_settings(2), rng);
    std::mt19937_64 data(77);
    const test::GraphBatch g = make_graph(8, 3, {1}, data);
    const Mat obs = random_mat(8, 3, 1.0f, data);
    return Mat(trunk.forward(obs, g.idx, g.w));
  };
  EXPECT_TRUE(run(5) == run(5));
  EXPECT_FALSE(run(5) == run(6));
}

TEST(CavgTrunk, ArchitectureStringNamesSettings) {
  std::mt19937_64 rng(1);
  ParamStore store;
  CavgTrunk trunk(store, "t", small_settings(2), rng);
  EXPECT_EQ(trunk.architecture(), "cavg_trunk(obs=3,enc=5-4,gcn=4:relu,heads=2,att=4-3)");
}

TEST(MlpTrunk, GradientsMatchFiniteDifferences) {
  std::mt19937_64 rng(3);
  ParamStore store;
  MlpTrunkSettings s;
  s.in_dim = 4;
  s.hidden = 5;
  s.layers = 2;
  MlpTrunk mlp(store, "m", s, rng);
  fill_uniform(store.get("m.l0.b").value, 0.2f, rng);
  Mat x = random_mat(6, 4, 1.0f, rng);
  const Mat r = random_mat(6, 5, 1.0f, rng);
  auto loss = [&]() { return weighted_sum(mlp.forward(x), r); };
  expect_param_grads(store, loss, [&]() {
    store.zero_grad();
    mlp.forward(x);
    mlp.backward(r);
  });
  mlp.forward(x);
  const Mat dx = mlp.backward(r, /*need_dx=*/true);
  test::expect_input_grad(x, dx, loss);
  EXPECT_EQ(mlp.out_dim(), 5);
}

// The trunk runs all layers panel by panel (128 rows): on a batch spanning three panels (the last
// one partial) its output and gradients must equal a dense layer-by-layer reference (finite
// differences on a small batch: GradientsMatchFiniteDifferences), the FLOP count must be the hand-computed one, and param_grads = false must give
// the same input gradient while leaving every parameter gradient untouched.
TEST(MlpTrunk, PanelPipelineMatchesLayerByLayerReference) {
  std::mt19937_64 rng(5);
  ParamStore store;
  MlpTrunkSettings s;
  s.in_dim = 3;
  s.hidden = 4;
  s.layers = 3;
  MlpTrunk mlp(store, "m", s, rng);
  for (int l = 0; l < 3; ++l) fill_uniform(store.get("m.l" + std::to_string(l) + ".b").value, 0.3f, rng);
  Mat x = random_mat(300, 3, 1.0f, rng);
  const Mat r = random_mat(300, 4, 1.0f, rng);
  auto w = [&](int l) -> const Mat& { return store.get("m.l" + std::to_string(l) + ".w").value; };
  auto b = [&](int l) -> const Mat& { return store.get("m.l" + std::to_string(l) + ".b").value; };
  std::vector<Mat> act = {x};
  for (int l = 0; l < 3; ++l) {
    Mat pre = act.back() * w(l);
    pre.rowwise() += b(l).row(0);
    act.push_back(pre.cwiseMax(0.0f));
  }
  EXPECT_LE((mlp.forward(x) - act.back()).cwiseAbs().maxCoeff(), 1e-5f);
  Mat d = (act[3].array() > 0.0f).select(r, 0.0f);
  std::vector<Mat> gw(3), gb(3);
  Mat dx_ref;
  for (int l = 2; l >= 0; --l) {
    gw[l] = act[l].transpose() * d;
    gb[l] = d.colwise().sum();
    const Mat dprev = d * w(l).transpose();
    if (l == 0) dx_ref = dprev;
    else d = (act[l].array() > 0.0f).select(dprev, 0.0f);
  }
  store.zero_grad();
  mlp.forward(x);
  const Mat dx = mlp.backward(r, /*need_dx=*/true);
  EXPECT_LE((dx - dx_ref).cwiseAbs().maxCoeff(), 1e-4f);
  for (int l = 0; l < 3; ++l) {
    const std::string p = "m.l" + std::to_string(l);
    EXPECT_LE((store.get(p + ".w").grad - gw[l]).cwiseAbs().maxCoeff(), 1e-3f) << p;
    EXPECT_LE((store.get(p + ".b").grad - gb[l]).cwiseAbs().maxCoeff(), 1e-3f) << p;
    EXPECT_GT(store.get(p + ".w").grad.cwiseAbs().maxCoeff(), 0.1f) << p;
  }
  std::vector<Mat> grads;
  for (std::size_t p = 0; p < store.size(); ++p) grads.push_back(store.at(p).grad);
  mlp.forward(x);
  const Mat dx_only = mlp.backward(r, /*need_dx=*/true, /*param_grads=*/false);
  EXPECT_TRUE(dx_only.isApprox(dx, 0.0f));
  for (std::size_t p = 0; p < store.size(); ++p) {
    EXPECT_TRUE(store.at(p).grad.isApprox(grads[p], 0.0f)) << store.at(p).name;
  }
  // forward 2 k n per layer, dW 2 k n each, dX 2 k n except the first layer.
  EXPECT_DOUBLE_EQ(mlp.gemm_flops_per_sample(), 2.0 * 3 * 4 * 2 + 2.0 * 4 * 4 * 3 * 2);
  EXPECT_DOUBLE_EQ(mlp.gemm_flops_per_sample(true), 2.0 * 3 * 4 * 3 + 2.0 * 4 * 4 * 3 * 2);
}

// The rank-1 output gradient and the partial input gradient give exactly the bits of the full
// backward (several 128-row panels; the input width is not a multiple of the kernel width).
TEST(MlpTrunk, Rank1AndPartialInputGradientAreBitIdentical) {
  std::mt19937_64 rng(5);
  ParamStore store;
  MlpTrunkSettings s;
  s.in_dim = 37;
  s.hidden = 64;
  MlpTrunk mlp(store, "m", s, rng);
  const Mat x = random_mat(300, 37, 1.0f, rng);
  const Mat g = random_mat(300, 1, 1.0f, rng);
  const Mat w = random_mat(64, 1, 1.0f, rng);
  const Mat d_out = g * w.transpose();
  auto grads = [&] {
    std::vector<Mat> v;
    for (std::size_t p = 0; p < store.size(); ++p) v.push_back(store.at(p).grad);
    return v;
  };
  store.zero_grad();
  mlp.forward(x);
  const Mat dx = mlp.backward(d_out, /*need_dx=*/true);
  const std::vector<Mat> ref = grads();
  const Eigen::Index first = 2 * MlpTrunk::dx_col_multiple();
  for (bool rank1 : {false, true}) {
    store.zero_grad();
    mlp.forward(x);
    const Mat part = rank1 ? mlp.backward_rank1(g, w, true, true, first)
                           : mlp.backward(d_out, true, true, first);
    ASSERT_EQ(part.cols(), 37 - first);
    EXPECT_TRUE((part.array() == dx.rightCols(37 - first).array()).all()) << rank1;
    const std::vector<Mat> got = grads();
    for (std::size_t p = 0; p < got.size(); ++p) {
      EXPECT_TRUE((got[p].array() == ref[p].array()).all()) << store.at(p).name << rank1;
    }
  }
  EXPECT_THROW(mlp.backward(d_out, true, true, 1), std::invalid_argument);
}

}  // namespace
}  // namespace cavg::nn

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

}  // namespace
}  // namespace cavg::nn

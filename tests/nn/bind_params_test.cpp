// bind_params(): a second layer object bound to another's parameters computes the same outputs
// (bit for bit) with its own buffers, follows parameter updates, and adds gradients to the
// shared parameters; mismatched layouts are rejected.
#include <stdexcept>

#include "cavg/nn/heads.hpp"
#include "cavg/nn/trunks.hpp"
#include "nn_test_util.hpp"

namespace cavg::nn {
namespace {

using test::make_graph;
using test::random_mat;

CavgTrunkSettings settings() {
  CavgTrunkSettings s;
  s.obs_dim = 3;
  s.encoder_hidden = 8;
  s.encoder_out = 8;
  s.gcn_out = 8;
  s.heads = 2;
  s.attention_dim = 8;
  s.attention_out = 4;
  return s;
}

TEST(BindParams, BoundTrunkSharesParametersWithItsOwnBuffers) {
  std::mt19937_64 rng(3), other_rng(99), data(5);
  ParamStore store, scratch;
  CavgTrunk trunk(store, "actor", settings(), rng);
  CavgTrunk frame(scratch, "actor", settings(), other_rng);
  frame.bind_params(store);
  // A big batch on one object, a small one on the other: neither disturbs the other's buffers.
  const Mat big = random_mat(40, 3, 1.0f, data), small = random_mat(6, 3, 1.0f, data);
  const auto gb = make_graph(40, 4, {5}, data), gs = make_graph(6, 4, {2}, data);
  const Mat out_big = trunk.forward(big, gb.idx, gb.w);
  const Mat out_small = frame.forward(small, gs.idx, gs.w);
  ParamStore ref_store;
  std::mt19937_64 rng2(3);
  CavgTrunk ref(ref_store, "actor", settings(), rng2);
  EXPECT_EQ(ref.forward(small, gs.idx, gs.w), out_small);  // same values as the original init
  EXPECT_EQ(trunk.out_dim(), frame.out_dim());
  // Backward of the big batch after the small forward of the other object still works and the
  // gradients land in the shared store.
  store.zero_grad();
  trunk.backward(Mat::Ones(40, trunk.out_dim()));
  double g = 0;
  for (std::size_t i = 0; i < store.size(); ++i) g += store.at(i).grad.squaredNorm();
  EXPECT_GT(g, 0.0);
  for (std::size_t i = 0; i < scratch.size(); ++i) EXPECT_EQ(scratch.at(i).grad.squaredNorm(), 0.0f);
  // A parameter change is seen by both.
  for (std::size_t i = 0; i < store.size(); ++i) store.at(i).value.array() += 0.01f;
  EXPECT_EQ(frame.forward(big, gb.idx, gb.w), trunk.forward(big, gb.idx, gb.w));
  EXPECT_NE(trunk.forward(big, gb.idx, gb.w), out_big);
}

TEST(BindParams, HeadsAndMismatchedLayouts) {
  std::mt19937_64 rng(1), data(2);
  ParamStore store, scratch, wrong;
  GaussianHeadSettings hs;
  GaussianHead pi(store, "pi", 5, hs, rng);
  GaussianHead pi2(scratch, "pi", 5, hs, rng);
  pi2.bind_params(store);
  store.get("pi.log_std").value.setConstant(-0.7f);
  EXPECT_EQ(pi2.log_std(), pi.log_std());
  const Mat x = random_mat(4, 5, 1.0f, data);
  EXPECT_EQ(pi2.forward(x), pi.forward(x));
  ValueHead v(wrong, "pi.mean", 6, rng);  // "pi.mean.w" is 6 x 1 there, 5 x 1 in store
  EXPECT_THROW(v.bind_params(store), std::invalid_argument);
  Linear missing(wrong, "nope", 5, 1, rng);
  EXPECT_THROW(missing.bind_params(store), std::invalid_argument);
}

}  // namespace
}  // namespace cavg::nn

// The CAVG trunk on a batch with absent rows equals, on the present rows, the trunk on those rows
// alone (packed, indices remapped), in outputs and in parameter gradients; absent rows are zero.
#include "cavg/nn/trunks.hpp"
#include "nn_test_util.hpp"

namespace cavg::nn {
namespace {

// The batch of the present rows (slot 0 >= 0) of graph `g`, `obs` and the output gradient `r`,
// packed in order with the neighbour indices remapped; pos[i] is row i's packed row (-1 absent).
struct Packed {
  Mat obs, w, r;
  MatI idx;
};

Packed pack_present_rows(const test::GraphBatch& g, const Mat& obs, const Mat& r,
                         std::vector<int>& pos) {
  const int n = static_cast<int>(obs.rows()), kk = static_cast<int>(g.idx.cols());
  std::vector<int> rows;
  pos.assign(n, -1);
  for (int i = 0; i < n; ++i) {
    if (g.idx(i, 0) >= 0) {
      pos[i] = static_cast<int>(rows.size());
      rows.push_back(i);
    }
  }
  const int np = static_cast<int>(rows.size());
  Packed p{Mat(np, obs.cols()), Mat(np, kk), Mat(np, r.cols()), MatI(np, kk)};
  for (int c = 0; c < np; ++c) {
    p.obs.row(c) = obs.row(rows[c]);
    p.r.row(c) = r.row(rows[c]);
    for (int k = 0; k < kk; ++k) {
      const int j = g.idx(rows[c], k);
      p.idx(c, k) = j >= 0 ? pos[j] : -1;
      p.w(c, k) = p.idx(c, k) >= 0 ? g.w(rows[c], k) : 0.0f;
    }
  }
  return p;
}

TEST(CavgTrunkCompaction, PresentRowsAloneGiveTheSameOutputsAndGradients) {
  for (int n : {40, 1300}) {  // a frame-sized batch and a minibatch (padded to 128 rows)
    SCOPED_TRACE("n=" + std::to_string(n));
    std::mt19937_64 rng(7), data(8);
    CavgTrunkSettings s;
    s.obs_dim = 6;
    s.encoder_hidden = s.encoder_out = s.gcn_out = 16;
    s.heads = 4;
    s.attention_dim = 16;
    s.attention_out = 16;
    ParamStore store;
    CavgTrunk trunk(store, "t", s, rng);
    std::vector<int> absent;
    for (int i = 0; i < n; ++i) {
      if (uniform01(data) < 0.6f) absent.push_back(i);
    }
    const test::GraphBatch g = test::make_graph(n, 5, absent, data);
    const Mat obs = test::random_mat(n, 6, 1.0f, data);
    const Mat r = test::random_mat(n, trunk.out_dim(), 1.0f, data);
    // The packed batch of the present rows.
    std::vector<int> pos;
    const Packed p = pack_present_rows(g, obs, r, pos);
    ASSERT_GT(p.obs.rows(), 0);
    ASSERT_LT(p.obs.rows(), n);
    store.zero_grad();
    const Mat out = trunk.forward(obs, g.idx, g.w);
    trunk.backward(r);
    std::vector<Mat> grads;
    for (std::size_t k = 0; k < store.size(); ++k) grads.push_back(store.at(k).grad);
    store.zero_grad();
    const Mat packed = trunk.forward(p.obs, p.idx, p.w);
    trunk.backward(p.r);
    for (int i = 0; i < n; ++i) {
      if (pos[i] < 0) {
        EXPECT_TRUE(out.row(i).isZero(0.0f)) << i;
      } else {
        EXPECT_LE((out.row(i) - packed.row(pos[i])).cwiseAbs().maxCoeff(), 1e-5f) << i;
      }
    }
    for (std::size_t k = 0; k < store.size(); ++k) {
      const Mat& a = grads[k];
      const Mat& b = store.at(k).grad;
      EXPECT_LE((a - b).cwiseAbs().maxCoeff(), 1e-4f * (1.0f + b.cwiseAbs().maxCoeff()))
          << store.at(k).name;
    }
  }
}

}  // namespace
}  // namespace cavg::nn

// The GEMM backends (nn.backend): every backend this build has passes the finite-difference
// checks, agrees with the Eigen backend within a stated tolerance, and is bit-reproducible;
// the products of every operand layout the layers use match a double-precision reference.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <vector>

#include "../support/temp_dir.hpp"
#include "cavg/common/config.hpp"
#include "cavg/common/error.hpp"
#include "cavg/nn/backend.hpp"
#include "cavg/nn/heads.hpp"
#include "cavg/nn/trunks.hpp"
#include "nn/layer_kernels.hpp"
#include "nn_test_util.hpp"

namespace cavg::nn {
namespace {

using test::random_mat;

std::vector<GemmBackend> built_backends() {
  std::vector<GemmBackend> out = {GemmBackend::kEigen};
  if (backend_available(GemmBackend::kXsmm)) out.push_back(GemmBackend::kXsmm);
  return out;
}

// |a - b| <= tol * max|b| entry by entry: the two sums differ by rounding order only.
void expect_close(const Mat& a, const Mat& b, double tol, const std::string& what) {
  ASSERT_EQ(a.rows(), b.rows()) << what;
  ASSERT_EQ(a.cols(), b.cols()) << what;
  const double scale = std::max(1e-30, static_cast<double>(b.cwiseAbs().maxCoeff()));
  const double err = (a - b).cwiseAbs().maxCoeff();
  EXPECT_LE(err, tol * scale) << what << ": max error " << err << " of scale " << scale;
}

TEST(GemmBackend, NamesAvailabilityAndScope) {
  EXPECT_EQ(parse_backend("eigen"), GemmBackend::kEigen);
  EXPECT_EQ(parse_backend("xsmm"), GemmBackend::kXsmm);
  EXPECT_FALSE(parse_backend("mkl").has_value());
  EXPECT_TRUE(backend_available(GemmBackend::kEigen));
  EXPECT_EQ(backend_available(GemmBackend::kXsmm), xsmm_built());
  EXPECT_EQ(gemm_backend(), GemmBackend::kEigen);  // the default
  if (!backend_available(GemmBackend::kXsmm)) {
    EXPECT_THROW(set_gemm_backend(GemmBackend::kXsmm), std::invalid_argument);
    EXPECT_EQ(xsmm_target_arch(), "");
  } else {
    ScopedGemmBackend scope(GemmBackend::kXsmm);
    EXPECT_EQ(gemm_backend(), GemmBackend::kXsmm);
    EXPECT_FALSE(xsmm_target_arch().empty());
  }
  EXPECT_EQ(gemm_backend(), GemmBackend::kEigen);
}

TEST(GemmBackend, ConfigKeyIsValidatedAndRecorded) {
  // The default is xsmm where the build has it (docs/performance.md, "The default backend").
  const Config def = parse_config("method: {name: marl_cavg}\n", "t.yaml");
  EXPECT_EQ(def.nn.backend, xsmm_built() ? NnBackend::kXsmm : NnBackend::kEigen);
  EXPECT_EQ(default_nn_backend(), def.nn.backend);
  EXPECT_NE(to_yaml(def).find(std::string("nn:\n  backend: ") +
                              (xsmm_built() ? "xsmm" : "eigen") + "\n"),
            std::string::npos);
  EXPECT_EQ(parse_config("nn: {backend: eigen}\n", "t.yaml").nn.backend, NnBackend::kEigen);
  try {
    parse_config("nn: {backend: mkl}\n", "t.yaml");
    ADD_FAILURE() << "an unknown backend was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("nn.backend"), std::string::npos) << e.what();
  }
  if (xsmm_built()) {
    const Config x = parse_config("nn: {backend: xsmm}\n", "t.yaml");
    EXPECT_EQ(x.nn.backend, NnBackend::kXsmm);
    EXPECT_NE(to_yaml(x).find("backend: xsmm"), std::string::npos);
  } else {
    try {
      parse_config("nn: {backend: xsmm}\n", "t.yaml");
      ADD_FAILURE() << "xsmm was accepted by a build without libxsmm";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("without libxsmm"), std::string::npos) << e.what();
    }
  }
}

// A run's stored config.yaml written before nn.backend existed ran Eigen: load_run_config gives it
// eigen (a --set still wins); a stored backend is kept; load_config gives the default.
TEST(GemmBackend, StoredRunConfigWithoutTheKeyIsEigen) {
  cavg_test::TempDir t("backend", "stored");
  std::filesystem::create_directories(t.sub(""));
  const std::string legacy = t.sub("legacy.yaml"), xsmm = t.sub("xsmm.yaml");
  std::ofstream(legacy) << "method:\n  name: marl_cavg\nmodel:\n  hidden: 32\n";
  std::ofstream(xsmm) << "method:\n  name: marl_cavg\nnn:\n  backend: xsmm\n";
  const Config old_run = load_run_config(legacy);
  EXPECT_EQ(old_run.nn.backend, NnBackend::kEigen);
  EXPECT_EQ(old_run.model.hidden, 32);
  EXPECT_EQ(load_config(legacy).nn.backend, default_nn_backend());
  if (xsmm_built()) {
    EXPECT_EQ(load_run_config(legacy, {"nn.backend=xsmm"}).nn.backend, NnBackend::kXsmm);
    EXPECT_EQ(load_run_config(xsmm).nn.backend, NnBackend::kXsmm);
  }
  std::ofstream(t.sub("bad.yaml")) << "method: [\n";
  EXPECT_THROW(load_run_config(t.sub("bad.yaml")), ConfigError);
}

// Every operand layout of the layers' products (column- and row-major outputs and inputs,
// transposed weights, A^T B over the batch, one output column, a batch over several panels with
// a partial last one), against a product in double.
TEST(GemmBackend, EveryLayoutMatchesADoubleReference) {
  std::mt19937_64 rng(5);
  for (GemmBackend be : built_backends()) {
    ScopedGemmBackend scope(be);
    SCOPED_TRACE(backend_name(be));
    for (int cols : {1, 7, 64}) {
      const int n = 300, k = 37;
      const Mat a = random_mat(n, k, 1.0f, rng), w = random_mat(k, cols, 1.0f, rng);
      const Mat bias = random_mat(1, cols, 1.0f, rng);
      const RowMat ar = a;
      const Mat ref = (a.cast<double>() * w.cast<double>()).cast<float>();
      Mat c(n, cols);
      RowMat cr(n, cols);
      kernels::gemm_rows(c, a, w, false);
      expect_close(c, ref, 1e-5, "col = col * col");
      kernels::gemm_rows(cr, a, w, false);
      expect_close(Mat(cr), ref, 1e-5, "row = col * col");
      kernels::gemm_rows(c, ar, w, false);
      expect_close(c, ref, 1e-5, "col = row * col");
      kernels::gemm_rows(c, ar, w, true);
      expect_close(c, 2.0f * ref, 1e-5, "col += row * col");
      kernels::gemm_rows_bias(c, a, w, bias);
      expect_close(c, ref + bias.replicate(n, 1), 1e-5, "col = col * col + bias");
      Mat d(n, k);
      kernels::gemm_rows(d, c, w.transpose(), false);  // dy W^T, as the layers' input gradients
      expect_close(d, (c.cast<double>() * w.cast<double>().transpose()).cast<float>(), 1e-5,
                   "col = col * W^T");
      RowMat dr(n, k);
      kernels::gemm_rows(dr, c, w.transpose(), false);
      expect_close(Mat(dr), d, 1e-5, "row = col * W^T");
      Mat g = Mat::Ones(k, cols);
      kernels::gemm_at_b_acc(g, a, c);
      const Mat gref = (Mat::Ones(k, cols).cast<double>() + a.cast<double>().transpose() *
                        c.cast<double>()).cast<float>();
      expect_close(g, gref, 1e-5, "grad += col^T col");
      g.setOnes();
      kernels::gemm_at_b_acc(g, ar, c);
      expect_close(g, gref, 1e-5, "grad += row^T col");
    }
  }
}

CavgTrunkSettings small_settings() {
  CavgTrunkSettings s;
  s.obs_dim = 3;
  s.encoder_hidden = 5;
  s.encoder_out = 4;
  s.gcn_out = 4;
  s.heads = 2;
  s.attention_dim = 4;
  s.attention_out = 3;
  return s;
}

// Finite differences with every backend: the CAVG trunk (encoder, GCN, attention) under a
// Gaussian head and a value head (nn_test_util.hpp's tolerances: atol 2e-3, rtol 2e-2).
TEST(GemmBackend, GradientsMatchFiniteDifferencesWithEveryBackend) {
  for (GemmBackend be : built_backends()) {
    ScopedGemmBackend scope(be);
    SCOPED_TRACE(backend_name(be));
    std::mt19937_64 rng(22);  // (seeds whose ReLU inputs are all further than eps from 0)
    ParamStore store;
    CavgTrunk trunk(store, "t", small_settings(), rng);
    ValueHead head(store, "v", trunk.out_dim(), rng);
    for (std::size_t p = 0; p < store.size(); ++p)
      if (store.at(p).value.rows() == 1) fill_uniform(store.at(p).value, 0.2f, rng);
    const test::GraphBatch g = test::make_graph(9, 4, {2, 6}, rng);
    Mat obs = random_mat(9, 3, 1.0f, rng);
    const Mat r = random_mat(9, 1, 1.0f, rng);
    auto loss = [&]() { return test::weighted_sum(head.forward(trunk.forward(obs, g.idx, g.w)), r); };
    test::expect_param_grads(
        store, loss,
        [&]() {
          store.zero_grad();
          head.forward(trunk.forward(obs, g.idx, g.w));
          trunk.backward(head.backward(r));
        },
        {}, 1000);
    MlpTrunkSettings ms;
    ms.in_dim = 4;
    ms.hidden = 5;
    ms.layers = 2;
    ParamStore mstore;
    rng.seed(3);
    MlpTrunk mlp(mstore, "m", ms, rng);
    fill_uniform(mstore.get("m.l0.b").value, 0.2f, rng);
    Mat x = random_mat(6, 4, 1.0f, rng);
    const Mat rm = random_mat(6, 5, 1.0f, rng);
    auto mloss = [&]() { return test::weighted_sum(mlp.forward(x), rm); };
    test::expect_param_grads(mstore, mloss, [&]() {
      mstore.zero_grad();
      mlp.forward(x);
      mlp.backward(rm);
    });
    mlp.forward(x);
    const Mat dx = mlp.backward(rm, true);
    test::expect_input_grad(x, dx, mloss);
  }
}

struct PassResult {
  Mat out;
  std::vector<Mat> grads;
};

// A full-width actor pass (the bench's sizes: obs 6, width 64, 8 heads) on 300 rows of 17-agent
// frames: the output and every parameter gradient.
PassResult actor_pass(GemmBackend be) {
  ScopedGemmBackend scope(be);
  std::mt19937_64 rng(7);
  ParamStore store;
  CavgTrunkSettings s;
  s.obs_dim = 6;
  CavgTrunk trunk(store, "a", s, rng);
  GaussianHeadSettings hs;
  GaussianHead head(store, "pi", trunk.out_dim(), hs, rng);
  const test::GraphBatch g = test::make_graph(300, 7, {3, 150}, rng);
  const Mat obs = random_mat(300, 6, 1.0f, rng);
  const Mat d_mean = random_mat(300, hs.action_dim, 1.0f, rng);
  PassResult r;
  store.zero_grad();
  r.out = head.forward(trunk.forward(obs, g.idx, g.w));
  trunk.backward(head.backward_mean(d_mean));
  for (std::size_t p = 0; p < store.size(); ++p) r.grads.push_back(store.at(p).grad);
  return r;
}

// Against the Eigen backend at full width: outputs within 1e-5 and gradients within 1e-4 of each
// tensor's largest entry (float sums of up to 300 terms in another order); and each backend gives
// the same bits twice.
TEST(GemmBackend, AgreesWithEigenAndIsBitReproducible) {
  const PassResult ref = actor_pass(GemmBackend::kEigen);
  for (GemmBackend be : built_backends()) {
    SCOPED_TRACE(backend_name(be));
    const PassResult a = actor_pass(be), b = actor_pass(be);
    EXPECT_TRUE(a.out == b.out);
    for (std::size_t p = 0; p < a.grads.size(); ++p) EXPECT_TRUE(a.grads[p] == b.grads[p]) << p;
    expect_close(a.out, ref.out, 1e-5, "output");
    for (std::size_t p = 0; p < a.grads.size(); ++p)
      expect_close(a.grads[p], ref.grads[p], 1e-4, "gradient " + std::to_string(p));
  }
}

}  // namespace
}  // namespace cavg::nn

namespace cavg::nn {
namespace {

TEST(GemmBackend, ProductTimingCountsOnlyWhileOn) {
  for (GemmBackend b : built_backends()) {
    ScopedGemmBackend scope(b);
    const Mat a = Mat::Random(300, 64), w = Mat::Random(64, 64), bias = Mat::Random(1, 64);
    Mat c(300, 64), g = Mat::Zero(64, 64);
    ASSERT_FALSE(product_timing());
    const double s0 = product_seconds();
    kernels::gemm_rows_bias(c, a, w, bias);
    EXPECT_EQ(product_seconds(), s0) << "timing is off by default";
    set_product_timing(true);
    kernels::gemm_rows_bias(c, a, w, bias);
    kernels::gemm_at_b_acc(g, a, a);
    set_product_timing(false);
    const double s1 = product_seconds();
    EXPECT_GT(s1, s0) << backend_name(b);
    kernels::gemm_rows(c, a, w, false);
    EXPECT_EQ(product_seconds(), s1) << "off again";
  }
}

}  // namespace
}  // namespace cavg::nn

#include "cavg/nn/heads.hpp"

#include "nn_test_util.hpp"

namespace cavg::nn {
namespace {

using test::expect_input_grad;
using test::expect_param_grads;
using test::random_mat;

TEST(GaussianHead, MeanLogProbAndEntropyHandComputed) {
  std::mt19937_64 rng(1);
  ParamStore store;
  GaussianHeadSettings s;
  s.action_dim = 1;
  s.action_min = -3.0f;
  s.action_max = 1.0f;  // scale 2, offset -1
  s.init_log_std = std::log(0.5f);
  GaussianHead head(store, "pi", 2, s, rng);
  store.get("pi.mean.w").value.setZero();
  store.get("pi.mean.b").value << 0.5f;
  const Mat x = Mat::Zero(2, 2);
  const Mat& mean = head.forward(x);
  const float mu = 2.0f * std::tanh(0.5f) - 1.0f;
  EXPECT_FLOAT_EQ(mean(0, 0), mu);
  Mat a(2, 1);
  a << mu, mu + 1.0f;
  Mat lp(2, 1);
  head.log_prob(a, lp);
  // N(a | mu, 0.25): log p = -0.5 ((a - mu) / 0.5)^2 - log 0.5 - 0.5 log(2 pi).
  EXPECT_NEAR(lp(0, 0), -std::log(0.5) - 0.5 * std::log(2.0 * M_PI), 1e-5);
  EXPECT_NEAR(lp(1, 0), -2.0 - std::log(0.5) - 0.5 * std::log(2.0 * M_PI), 1e-5);
  EXPECT_NEAR(head.entropy(), 0.5 * std::log(2.0 * M_PI * std::exp(1.0) * 0.25), 1e-5);
}

TEST(GaussianHead, MeanStaysInsideActionBounds) {
  std::mt19937_64 rng(2);
  ParamStore store;
  GaussianHeadSettings s;
  s.action_dim = 2;
  s.action_min = -3.0f;
  s.action_max = 2.0f;
  s.mean_init_gain = 50.0f;  // saturate
  GaussianHead head(store, "pi", 3, s, rng);
  const Mat& mean = head.forward(random_mat(50, 3, 10.0f, rng));
  EXPECT_GE(mean.minCoeff(), -3.0f);
  EXPECT_LE(mean.maxCoeff(), 2.0f);
  EXPECT_LT(mean.minCoeff(), -2.5f);
  EXPECT_GT(mean.maxCoeff(), 1.5f);
}

TEST(GaussianHead, BackwardMatchesFiniteDifferences) {
  std::mt19937_64 rng(3);
  ParamStore store;
  GaussianHeadSettings s;
  s.action_dim = 2;
  s.action_min = -2.0f;
  s.action_max = 3.0f;
  s.init_log_std = -0.3f;
  s.mean_init_gain = 1.0f;
  GaussianHead head(store, "pi", 4, s, rng);
  store.get("pi.log_std").value << -0.3f, 0.2f;
  fill_uniform(store.get("pi.mean.b").value, 0.5f, rng);
  const int n = 7;
  Mat x = random_mat(n, 4, 1.0f, rng);
  const Mat actions = random_mat(n, 2, 2.0f, rng);
  const Mat g = random_mat(n, 1, 1.0f, rng);  // dL/dlogp_i
  const float c_ent = -0.7f;                   // L += c_ent * sum_i entropy_i
  auto loss = [&]() {
    head.forward(x);
    Mat lp(n, 1);
    head.log_prob(actions, lp);
    return test::weighted_sum(lp, g) + c_ent * n * static_cast<double>(head.entropy());
  };
  expect_param_grads(store, loss, [&]() {
    store.zero_grad();
    head.forward(x);
    head.backward(actions, g, c_ent * n);
  });
  head.forward(x);
  const Mat dx = head.backward(actions, g, c_ent * n);
  expect_input_grad(x, dx, loss);
}

// The masked Gaussian (a centralised policy's dimensions are agent slots; dead ones do not count):
// log-prob and entropy by hand, and the backward against finite differences.
TEST(GaussianHead, MaskedLogProbEntropyAndBackward) {
  std::mt19937_64 rng(5);
  ParamStore store;
  GaussianHeadSettings s;
  s.action_dim = 3;
  s.action_min = -2.0f;
  s.action_max = 1.0f;
  s.mean_init_gain = 1.0f;
  GaussianHead head(store, "pi", 4, s, rng);
  store.get("pi.log_std").value << -0.4f, 0.1f, 0.3f;
  const int n = 5;
  Mat x = random_mat(n, 4, 1.0f, rng);
  const Mat actions = random_mat(n, 3, 2.0f, rng);
  Mat mask = Mat::Ones(n, 3);
  mask(0, 1) = 0.0f;
  mask(2, 0) = mask(2, 2) = 0.0f;
  mask(4, 0) = mask(4, 1) = mask(4, 2) = 0.0f;
  const Mat& mean = head.forward(x);
  Mat lp(n, 1), h(n, 1);
  head.log_prob(actions, lp, &mask);
  head.masked_entropy(mask, h);
  const RowVec ls = head.log_std();
  for (int i = 0; i < n; ++i) {
    double want_lp = 0.0, want_h = 0.0;
    for (int d = 0; d < 3; ++d) {
      if (mask(i, d) < 0.5f) continue;
      const double z = (actions(i, d) - mean(i, d)) / std::exp(ls(d));
      want_lp += -0.5 * z * z - ls(d) - 0.5 * std::log(2.0 * M_PI);
      want_h += 0.5 + 0.5 * std::log(2.0 * M_PI) + ls(d);
    }
    EXPECT_NEAR(lp(i, 0), want_lp, 1e-5) << i;
    EXPECT_NEAR(h(i, 0), want_h, 1e-5) << i;
  }
  EXPECT_EQ(lp(4, 0), 0.0f);  // every slot dead
  const Mat g = random_mat(n, 1, 1.0f, rng);   // dL/dlogp_i
  const Mat ge = random_mat(n, 1, 1.0f, rng);  // dL/dentropy_i
  auto loss = [&]() {
    head.forward(x);
    Mat l(n, 1), e(n, 1);
    head.log_prob(actions, l, &mask);
    head.masked_entropy(mask, e);
    return test::weighted_sum(l, g) + test::weighted_sum(e, ge);
  };
  expect_param_grads(store, loss, [&]() {
    store.zero_grad();
    head.forward(x);
    head.masked_backward(actions, mask, g, ge);
  });
  head.forward(x);
  const Mat dx = head.masked_backward(actions, mask, g, ge);
  expect_input_grad(x, dx, loss);
}

TEST(GaussianHead, SampleIsDeterministicAndHasTheRightSpread) {
  std::mt19937_64 rng(4);
  ParamStore store;
  GaussianHeadSettings s;
  s.init_log_std = std::log(0.3f);
  GaussianHead head(store, "pi", 1, s, rng);
  head.forward(Mat::Zero(20000, 1));
  Mat a1(20000, 1), a2(20000, 1);
  std::mt19937_64 r1(9), r2(9);
  head.sample(r1, a1);
  head.sample(r2, a2);
  EXPECT_TRUE(a1 == a2);
  const double mean = a1.cast<double>().mean();
  const double sd = std::sqrt((a1.cast<double>().array() - mean).square().mean());
  EXPECT_NEAR(mean, head.mean()(0, 0), 0.01);
  EXPECT_NEAR(sd, 0.3, 0.01);
}

TEST(ValueHead, GradientsMatchFiniteDifferences) {
  std::mt19937_64 rng(5);
  ParamStore store;
  ValueHead vf(store, "vf", 5, rng);
  Mat x = random_mat(6, 5, 1.0f, rng);
  const Mat r = random_mat(6, 1, 1.0f, rng);
  auto loss = [&]() { return test::weighted_sum(vf.forward(x), r); };
  expect_param_grads(store, loss, [&]() {
    store.zero_grad();
    vf.forward(x);
    vf.backward(r);
  });
  vf.forward(x);
  const Mat dx = vf.backward(r);
  expect_input_grad(x, dx, loss);
  EXPECT_EQ(vf.forward(x).cols(), 1);
}


// method.md "Exploration in traffic": z_t = (e_t - rho e_(t-1)) / sqrt(1 + rho^2).
TEST(TemporalNoise, IndependentDrawsAtRhoZeroBitForBit) {
  std::mt19937_64 a(5), b(5);
  TemporalNoise noise(0.0);
  for (int t = 0; t < 100; ++t) EXPECT_EQ(noise.next(a, t % 3), standard_normal(b));
}

TEST(TemporalNoise, HandComputedSequenceAndReset) {
  const double rho = 0.5;
  std::mt19937_64 a(9), b(9);
  TemporalNoise noise(rho);
  const float inv = static_cast<float>(1.0 / std::sqrt(1.0 + rho * rho));
  // Entries keep their own sequences: draws alternate between entries 0 and 1.
  float prev[2] = {0.0f, 0.0f};
  for (int t = 0; t < 10; ++t) {
    const int k = t % 2;
    const float e = standard_normal(b);
    EXPECT_FLOAT_EQ(noise.next(a, k), (e - 0.5f * prev[k]) * inv) << t;
    prev[k] = e;
  }
  noise.reset();  // a new episode starts from e_(-1) = 0
  const float e = standard_normal(b);
  EXPECT_FLOAT_EQ(noise.next(a, 0), e * inv);
}

TEST(TemporalNoise, UnitVarianceAndShrunkenDrift) {
  // Per-step variance 1; the variance of the sum over n steps is
  // ((1 - rho)^2 (n - 1) + 1) / (1 + rho^2) against n for independent draws.
  const double rho = 0.9;
  const int n = 100, reps = 4000;
  std::mt19937_64 rng(11);
  TemporalNoise noise(rho);
  double var_step = 0.0, var_sum = 0.0;
  for (int r = 0; r < reps; ++r) {
    noise.reset();
    double sum = 0.0;
    for (int t = 0; t < n; ++t) {
      const double z = noise.next(rng, 0);
      if (t > 0) var_step += z * z / ((n - 1.0) * reps);
      sum += z;
    }
    var_sum += sum * sum / reps;
  }
  const double expected_sum =
      ((1 - rho) * (1 - rho) * (n - 1) + 1) / (1 + rho * rho);  // 1.10 vs n = 100
  EXPECT_NEAR(var_step, 1.0, 0.02);
  EXPECT_NEAR(var_sum, expected_sum, 0.1 * expected_sum);
}

TEST(GaussianHead, SampleWithNoiseProcessUsesItsDraws) {
  std::mt19937_64 rng(1);
  ParamStore store;
  GaussianHeadSettings s;
  s.action_dim = 1;
  s.init_log_std = std::log(0.5f);
  GaussianHead head(store, "pi", 2, s, rng);
  std::mt19937_64 xr(4);
  const Mat x = random_mat(3, 2, 1.0f, xr);
  const Mat mean = head.forward(x);
  std::mt19937_64 r1(3), r2(3);
  TemporalNoise noise(0.7), ref(0.7);
  Mat a(3, 1);
  for (int step = 0; step < 4; ++step) {
    head.sample(r1, a, &noise);
    for (int i = 0; i < 3; ++i) EXPECT_FLOAT_EQ(a(i, 0), mean(i, 0) + 0.5f * ref.next(r2, i));
  }
}

}  // namespace
}  // namespace cavg::nn

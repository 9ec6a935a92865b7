#include "cavg/nn/adam.hpp"

#include "nn_test_util.hpp"

namespace cavg::nn {
namespace {

TEST(Adam, TwoStepsMatchHandComputation) {
  ParamStore store;
  Param& p = store.add("p", 1, 2);
  p.value << 1.0f, -2.0f;
  AdamSettings s;
  s.lr = 0.1f;
  Adam adam(store, s);
  p.grad << 0.5f, -0.1f;
  adam.step();
  // Step 1: bias-corrected m_hat = g, v_hat = g^2, so each entry moves by lr * sign(g).
  EXPECT_NEAR(p.value(0, 0), 0.9f, 1e-6f);
  EXPECT_NEAR(p.value(0, 1), -1.9f, 1e-6f);
  EXPECT_NEAR(adam.first_moments()[0](0, 0), 0.05f, 1e-7f);
  EXPECT_NEAR(adam.second_moments()[0](0, 1), 1e-5f, 1e-9f);  // (1 - 0.999f) is inexact
  p.grad << 0.5f, 0.3f;
  adam.step();
  // Step 2: m = [0.095, 0.021], v = [4.9975e-4, 9.999e-5], m_hat = m / 0.19,
  // v_hat = v / 0.001999: p = [0.8, -1.9 - 0.1 * 0.110526 / 0.223652] = [0.8, -1.949419].
  EXPECT_NEAR(p.value(0, 0), 0.8f, 1e-5f);
  EXPECT_NEAR(p.value(0, 1), -1.949419f, 1e-5f);
  EXPECT_EQ(adam.step_count(), 2);
}

TEST(Adam, RefusesParametersAddedLater) {
  ParamStore store;
  store.add("a", 1, 1);
  Adam adam(store, {});
  store.add("b", 1, 1);
  EXPECT_THROW(adam.step(), std::logic_error);
}

TEST(ParamStore, GlobalGradNormAndClipping) {
  ParamStore store;
  Param& a = store.add("a", 1, 2);
  Param& b = store.add("b", 2, 1);
  a.grad << 3.0f, 4.0f;
  b.grad << 0.0f, 12.0f;
  EXPECT_DOUBLE_EQ(store.grad_norm(), 13.0);
  EXPECT_DOUBLE_EQ(store.clip_grad_norm(20.0), 13.0);  // below the limit: unchanged
  EXPECT_EQ(a.grad(0, 1), 4.0f);
  EXPECT_DOUBLE_EQ(store.clip_grad_norm(6.5), 13.0);   // scaled by 0.5
  EXPECT_FLOAT_EQ(a.grad(0, 0), 1.5f);
  EXPECT_FLOAT_EQ(a.grad(0, 1), 2.0f);
  EXPECT_FLOAT_EQ(b.grad(1, 0), 6.0f);
  EXPECT_NEAR(store.grad_norm(), 6.5, 1e-6);
  store.zero_grad();
  EXPECT_EQ(store.grad_norm(), 0.0);
}

TEST(ParamStore, NamesShapesAndLayoutOps) {
  ParamStore s1, s2;
  s1.add("w", 2, 3).value.setConstant(2.0f);
  s2.add("w", 2, 3).value.setConstant(4.0f);
  EXPECT_THROW(s1.add("w", 1, 1), std::invalid_argument);
  EXPECT_THROW(s1.get("nope"), std::out_of_range);
  EXPECT_EQ(s1.layout(), "w:2x3;");
  EXPECT_EQ(s1.num_values(), 6);
  s1.lerp_values_from(s2, 0.25f);
  EXPECT_FLOAT_EQ(s1.get("w").value(1, 2), 2.5f);
  s1.copy_values_from(s2);
  EXPECT_TRUE(s1.get("w").value == s2.get("w").value);
  ParamStore s3;
  s3.add("w", 3, 2);
  EXPECT_THROW(s1.copy_values_from(s3), std::invalid_argument);
  s1.get("w").grad.setConstant(1.5f);
  std::vector<float> flat;
  s1.pack_grads(flat);
  ASSERT_EQ(flat.size(), 6u);
  flat[4] = -1.0f;
  s1.unpack_grads(flat);
  EXPECT_EQ(s1.get("w").grad.data()[4], -1.0f);
}

}  // namespace
}  // namespace cavg::nn

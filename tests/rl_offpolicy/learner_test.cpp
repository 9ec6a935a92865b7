// Off-policy building blocks: Polyak target update on hand-made values and the checkpoint bundle
// round trip (the gradients: gradients_test.cpp; the replay ring: replay_test.cpp).

#include <gtest/gtest.h>

#include <filesystem>
#include <unistd.h>

#include "cavg/common/error.hpp"
#include "cavg/rl/offpolicy/ddpg.hpp"
#include "cavg/rl/offpolicy/replay.hpp"
#include "learner_helpers.hpp"

namespace cavg::rl {
namespace {

namespace fs = std::filesystem;
using nn::Mat;
using offtest::make_batch;
using offtest::small_settings;

// ----------------------------------------------------------------------------------------------
// Polyak

TEST(Polyak, LerpOnHandMadeValues) {
  nn::ParamStore online, target;
  online.add("w", 1, 3).value << 1.0f, 2.0f, -4.0f;
  target.add("w", 1, 3).value << 0.0f, 2.0f, 4.0f;
  target.lerp_values_from(online, 0.25f);
  // 0.75 * target + 0.25 * online
  EXPECT_FLOAT_EQ(target.get("w").value(0, 0), 0.25f);
  EXPECT_FLOAT_EQ(target.get("w").value(0, 1), 2.0f);
  EXPECT_FLOAT_EQ(target.get("w").value(0, 2), 2.0f);
  target.lerp_values_from(online, 0.25f);
  EXPECT_FLOAT_EQ(target.get("w").value(0, 0), 0.4375f);
  EXPECT_FLOAT_EQ(target.get("w").value(0, 2), 0.5f);
}

TEST(Polyak, LearnerTargetsStartEqualAndFollowWithTau) {
  OffPolicyLearner l(small_settings("maddpg"), 5);
  for (nn::ParamStore* pair : {&l.actor_params(), &l.critic_params()}) {
    nn::ParamStore& targ = pair == &l.actor_params() ? l.target_actor_params() : l.target_critic_params();
    ASSERT_EQ(pair->size(), targ.size());
    for (std::size_t i = 0; i < pair->size(); ++i) {
      EXPECT_TRUE(pair->at(i).value == targ.at(i).value) << pair->at(i).name;
    }
  }
  // Hand-made values: online all 1, target all -3, tau 0.25 -> -2, then -1.25.
  for (std::size_t i = 0; i < l.actor_params().size(); ++i) {
    l.actor_params().at(i).value.setConstant(1.0f);
    l.target_actor_params().at(i).value.setConstant(-3.0f);
  }
  for (std::size_t i = 0; i < l.critic_params().size(); ++i) {
    l.critic_params().at(i).value.setConstant(2.0f);
    l.target_critic_params().at(i).value.setConstant(0.0f);
  }
  l.soft_update_targets();
  EXPECT_FLOAT_EQ(l.target_actor_params().at(0).value(0, 0), -2.0f);
  EXPECT_FLOAT_EQ(l.target_critic_params().at(0).value(0, 0), 0.5f);
  l.soft_update_targets();
  for (std::size_t i = 0; i < l.target_actor_params().size(); ++i) {
    EXPECT_TRUE((l.target_actor_params().at(i).value.array() == -1.25f).all());
  }
  for (std::size_t i = 0; i < l.target_critic_params().size(); ++i) {
    EXPECT_TRUE((l.target_critic_params().at(i).value.array() == 0.875f).all());
  }
  // The online networks are not touched by the target update.
  EXPECT_TRUE((l.actor_params().at(0).value.array() == 1.0f).all());
}

TEST(Polyak, UpdateMovesTargetsByTauTowardsTheSteppedOnline) {
  OffPolicySettings s = small_settings("ddpg");
  OffPolicyLearner l(s, 9);
  const ReplayBatch batch = make_batch(5, s.max_agents, s.obs_dim, 3);
  const Mat targ_before = l.target_critic_params().at(0).value;
  l.update(batch);
  const Mat& online_after = l.critic_params().at(0).value;
  const Mat expect = 0.75f * targ_before + 0.25f * online_after;
  EXPECT_LT((l.target_critic_params().at(0).value - expect).cwiseAbs().maxCoeff(), 1e-6f);
  EXPECT_GT((online_after - targ_before).cwiseAbs().maxCoeff(), 0.0f);  // the critic stepped
}

// ----------------------------------------------------------------------------------------------
// Checkpoint bundle

TEST(Bundle, SaveLoadRestoresEveryNetworkAndBothOptimisers) {
  const OffPolicySettings s = small_settings("maddpg");
  const std::string dir =
      (fs::temp_directory_path() / ("cavg_offp_bundle_" + std::to_string(::getpid()))).string();
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string file = dir + "/x.ckpt";
  OffPolicyLearner a(s, 1);
  const ReplayBatch batch = make_batch(6, s.max_agents, s.obs_dim, 5);
  for (int k = 0; k < 3; ++k) a.update(batch);
  a.save(file, std::string("blob\0with nul", 13));
  OffPolicyLearner b(s, 2);
  EXPECT_EQ(b.load(file), std::string("blob\0with nul", 13));
  auto same = [](nn::ParamStore& x, nn::ParamStore& y) {
    for (std::size_t i = 0; i < x.size(); ++i)
      if (!(x.at(i).value == y.at(i).value)) return false;
    return true;
  };
  EXPECT_TRUE(same(a.actor_params(), b.actor_params()));
  EXPECT_TRUE(same(a.critic_params(), b.critic_params()));
  EXPECT_TRUE(same(a.target_actor_params(), b.target_actor_params()));
  EXPECT_TRUE(same(a.target_critic_params(), b.target_critic_params()));
  EXPECT_EQ(b.actor_adam().step_count(), 3);
  EXPECT_EQ(b.critic_adam().step_count(), 3);
  // The next step is identical too (moments restored).
  a.update(batch);
  b.update(batch);
  EXPECT_TRUE(same(a.actor_params(), b.actor_params()));
  EXPECT_TRUE(same(a.critic_params(), b.critic_params()));
  // Another architecture is refused.
  OffPolicySettings s2 = small_settings("ddpg");
  ASSERT_EQ(s2.max_agents, s.max_agents);
  OffPolicyLearner c(s2, 1);
  try {
    c.load(file);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("architecture"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace cavg::rl

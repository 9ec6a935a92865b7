// Data-parallel training under `mpirun -np 2` (ctest label mpi): the ranks' parameters are
// bit-identical after every update, the metrics are finite and count both ranks' episodes, the
// ranks' episode seeds are distinct, a 2-rank run is reproducible and differs from a 1-rank run
// (both ranks' gradients count), a 1-rank MPI group equals the single-process run exactly, and a
// stop requested on one rank stops both, after which a resume equals the uninterrupted run.
// Real SUMO with experiments/smoke.yaml (ring, 100-step horizon).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "cavg/common/config.hpp"
#include "cavg/common/seeds.hpp"
#include "cavg/env/sumo_env.hpp"
#include "cavg/rl/parallel/mpi_reducer.hpp"
#include "cavg/rl/onpolicy/trainer.hpp"
#include "../support/metrics_csv.hpp"
#include "mpi_test_util.hpp"


using cavg_test::metrics_without_timing;
using cavg_test::param_bytes;
using cavg_test::read_text;
using cavg_test::shared_dir;
using cavg_test::world_rank;
using cavg_test::read_csv;
namespace fs = std::filesystem;
using cavg::Config;
using cavg::rl::MpiReducer;

namespace {

Config smoke(int episodes) {
  return cavg::load_config(std::string(CAVG_SOURCE_DIR) + "/experiments/smoke.yaml",
                           {"train.episodes=" + std::to_string(episodes)});
}

struct RunOutcome {
  cavg::rl::TrainResult result;
  std::vector<std::string> params_after;  ///< parameter bytes after each update (this rank)
  std::vector<bool> identical_after;      ///< all ranks held the same bytes after each update
};

// Trains `cfg` into `out` as a member of `reducer`'s group (nullptr: single process).
RunOutcome run(const Config& cfg, cavg::env::SumoMultiAgentEnv& env, const std::string& out,
               MpiReducer* reducer, bool resume = false, std::function<bool()> stop = nullptr) {
  RunOutcome o;
  cavg::rl::TrainOptions opt;
  opt.out_dir = out;
  opt.resume = resume;
  opt.reducer = reducer;
  opt.stop_requested = std::move(stop);
  opt.after_update = [&](int, const cavg::nn::ParamStore& p) {
    const std::string mine = param_bytes(p);
    o.params_after.push_back(mine);
    bool same = true;
    if (reducer) {
      for (const std::string& other : reducer->all_gather(mine)) same = same && other == mine;
    }
    o.identical_after.push_back(same);
  };
  o.result = cavg::rl::train(cfg, env, opt);
  return o;
}

class MpiTrain : public ::testing::Test {
 protected:
  void SetUp() override {
    int size = 0;
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    ASSERT_EQ(size, 2) << "run this binary under mpirun -np 2";
    rank_ = world_rank();
    world_ = std::make_unique<MpiReducer>(MPI_COMM_WORLD);
    base_ = shared_dir(::testing::UnitTest::GetInstance()->current_test_info()->name());
    cfg_ = smoke(3);
    env_ = std::make_unique<cavg::env::SumoMultiAgentEnv>(
        cfg_, base_ + "/network_rank" + std::to_string(rank_));
  }
  void TearDown() override {
    env_.reset();
    MPI_Barrier(MPI_COMM_WORLD);
    if (rank_ == 0 && !HasFailure()) fs::remove_all(base_);
  }

  int rank_ = 0;
  std::unique_ptr<MpiReducer> world_;
  std::string base_;
  Config cfg_;
  std::unique_ptr<cavg::env::SumoMultiAgentEnv> env_;
};

}  // namespace

TEST_F(MpiTrain, TwoRanksHoldBitIdenticalParametersAfterEveryUpdate) {
  const std::string out = base_ + "/run";
  const RunOutcome o = run(cfg_, *env_, out, world_.get());
  EXPECT_EQ(o.result.updates, 3);
  EXPECT_EQ(o.result.episodes, 6);  // 3 updates x 1 episode x 2 ranks
  EXPECT_EQ(o.result.env_steps, 600);
  ASSERT_EQ(o.identical_after.size(), 3u);
  for (std::size_t k = 0; k < o.identical_after.size(); ++k)
    EXPECT_TRUE(o.identical_after[k]) << "ranks' parameters differ after update " << k + 1;
  // Each update changed the parameters (so the comparison is not of untouched initial values).
  EXPECT_NE(o.params_after[0], o.params_after[1]);
  EXPECT_NE(o.params_after[1], o.params_after[2]);

  if (rank_ == 0) {
    const auto rows = read_csv(out + "/metrics.csv");
    ASSERT_EQ(rows.size(), 4u);
    for (std::size_t i = 1; i < rows.size(); ++i) {
      ASSERT_EQ(rows[i].size(), rows[0].size());
      for (const auto& cell : rows[i]) EXPECT_TRUE(std::isfinite(std::stod(cell))) << cell;
      EXPECT_EQ(rows[i][1], std::to_string(2 * i));    // episodes over both ranks
      EXPECT_EQ(rows[i][2], std::to_string(200 * i));  // env_steps over both ranks
    }
    const auto seeds = read_csv(out + "/seeds.csv");
    ASSERT_EQ(seeds.size(), 7u);
    EXPECT_EQ(seeds[0], (std::vector<std::string>{"update", "rank", "episode", "seed"}));
    std::set<std::string> distinct;
    for (std::size_t i = 1; i < seeds.size(); ++i) {
      distinct.insert(seeds[i][3]);
      const std::uint64_t expected =
          cavg::derive_seed(cfg_.seed, cavg::SeedStream::kTrainEpisodes, std::stoull(seeds[i][2]),
                            std::stoull(seeds[i][1]));
      EXPECT_EQ(seeds[i][3], std::to_string(expected));
    }
    EXPECT_EQ(distinct.size(), 6u);
    // The run directory holds rank 0's files only (the trainer's part of them).
    std::set<std::string> names;
    for (const auto& e : fs::directory_iterator(out)) names.insert(e.path().filename().string());
    EXPECT_EQ(names, (std::set<std::string>{"checkpoints", "metrics.csv", "seeds.csv"}));
  }
}

TEST_F(MpiTrain, TwoRankRunIsReproducibleAndUsesBothRanksData) {
  const RunOutcome a = run(cfg_, *env_, base_ + "/a", world_.get());
  const RunOutcome b = run(cfg_, *env_, base_ + "/b", world_.get());
  EXPECT_EQ(a.params_after, b.params_after);
  // A single process (this rank alone) trained on rank 0's data only: different parameters.
  const RunOutcome solo = run(cfg_, *env_, base_ + "/solo" + std::to_string(rank_), nullptr);
  EXPECT_NE(solo.params_after.back(), a.params_after.back());
  if (rank_ == 0) {
    EXPECT_EQ(metrics_without_timing(base_ + "/a"), metrics_without_timing(base_ + "/b"));
    EXPECT_NE(metrics_without_timing(base_ + "/a"), metrics_without_timing(base_ + "/solo0"));
  }
}

TEST_F(MpiTrain, OneRankGroupEqualsTheSingleProcessRun) {
  // Each world rank forms its own 1-rank communicator and trains through the MPI code path.
  MPI_Comm self;
  MPI_Comm_split(MPI_COMM_WORLD, rank_, 0, &self);
  {
    MpiReducer one(self);
    const std::string tag = base_ + "/rank" + std::to_string(rank_);
    const RunOutcome mpi = run(cfg_, *env_, tag + "_mpi1", &one);
    const RunOutcome plain = run(cfg_, *env_, tag + "_plain", nullptr);
    EXPECT_EQ(mpi.params_after, plain.params_after);
    EXPECT_EQ(metrics_without_timing(tag + "_mpi1"), metrics_without_timing(tag + "_plain"));
    EXPECT_EQ(read_text(tag + "_mpi1/seeds.csv"), read_text(tag + "_plain/seeds.csv"));
  }
  MPI_Comm_free(&self);
}

TEST_F(MpiTrain, StopOnOneRankStopsBothAndResumeEqualsUninterrupted) {
  const RunOutcome full = run(cfg_, *env_, base_ + "/full", world_.get());
  // Only rank 1 asks to stop, once one update is done.
  int polls = 0;
  auto stop = [&]() { return rank_ == 1 && ++polls > 1; };
  const RunOutcome first = run(cfg_, *env_, base_ + "/split", world_.get(), false, stop);
  EXPECT_TRUE(first.result.stopped);
  EXPECT_EQ(first.result.updates, 1);  // both ranks, after the same update
  const RunOutcome rest = run(cfg_, *env_, base_ + "/split", world_.get(), true);
  EXPECT_FALSE(rest.result.stopped);
  EXPECT_EQ(rest.result.updates, 3);
  ASSERT_EQ(rest.params_after.size(), 2u);
  EXPECT_EQ(rest.params_after.back(), full.params_after.back());
  for (bool same : rest.identical_after) EXPECT_TRUE(same);
  if (rank_ == 0) {
    EXPECT_EQ(metrics_without_timing(base_ + "/split"), metrics_without_timing(base_ + "/full"));
    EXPECT_EQ(read_text(base_ + "/split/seeds.csv"), read_text(base_ + "/full/seeds.csv"));
  }
}

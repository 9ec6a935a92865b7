// The training loop on a scripted TrainingAlgorithm (no env, no learning): the rows of
// metrics.csv and seeds.csv, the checkpoint blob's bytes, its cadence, and a resume that hands
// every field back to the algorithm (the codec itself: tests/nn/state_codec_test.cpp). The blob
// of a real method is checked by the trainer tests'
// resume-equals-uninterrupted runs; this pins the layout they rely on.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "cavg/nn/checkpoint.hpp"
#include "rl/loop/training_loop.hpp"

namespace cavg::rl {
namespace {

namespace fs = std::filesystem;

// Update k yields episodes seeded 100 * k + i with return k (one env step each) and a metrics
// cell "k*10"; its state is one 1x1 tensor, a counter line and a sized block that holds a newline.
class ScriptedAlgorithm final : public TrainingAlgorithm {
 public:
  ScriptedAlgorithm() { params.add("w", 1, 1).value(0, 0) = 0.5f; }
  std::vector<std::string> metrics_columns() const override { return {"score"}; }
  int episodes_per_update() const override { return 2; }
  AlgorithmFormat format() const override {
    return {"scripted-state 1", "a scripted", "scripted", {{"calls", "", false}, {"block", "", true}},
            {}};
  }
  AlgorithmState state() override {
    ++state_calls;
    return {{{"", &params, nullptr}},
            {{"calls", std::to_string(calls), false}, {"block", "a\nb", true}},
            {}};
  }
  void load_state(const AlgorithmState& s, const LoopCounters&, const std::string&) override {
    calls = std::stoi(s.worker[0].value);
    restored_block = s.worker[1].value;
  }
  UpdateData update(int k, int first, int count) override {
    ++calls;
    UpdateData d;
    for (int i = 0; i < count; ++i) {
      run::EpisodeMetrics m;
      m.seed = static_cast<std::uint64_t>(100 * k + i);
      m.steps = 1;
      m.return_sum = k;
      d.episodes.push_back(m);
    }
    d.env_steps = count;
    firsts.push_back(first);
    last_k = k;
    return d;
  }
  std::vector<std::string> metrics_cells(GradientReducer&) override {
    return {std::to_string(last_k * 10)};
  }

  int calls = 0, last_k = 0, state_calls = 0;
  std::vector<int> firsts;
  std::string restored_block;
  nn::ParamStore params;
};

class TrainingLoop : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = (fs::temp_directory_path() / ("cavg_loop_" + std::to_string(::getpid()))).string();
    fs::remove_all(dir_);
    cfg_.source = "loop_test.yaml";
    cfg_.method.name = "ppo";
    cfg_.train.episodes = 5;  // updates of 2, 2 and 1 episodes
    cfg_.train.checkpoint_every = 2;
  }
  void TearDown() override { fs::remove_all(dir_); }
  TrainOptions options() const {
    TrainOptions o;
    o.out_dir = dir_;
    return o;
  }
  std::string dir_;
  Config cfg_;
};

TEST_F(TrainingLoop, WritesTheRowsAndTheBlobOfTheLayout) {
  ScriptedAlgorithm algo;
  const TrainResult r = run_training(loop_settings(cfg_), algo, options());
  EXPECT_EQ(r.updates, 3);
  EXPECT_EQ(r.total_updates, 3);
  EXPECT_EQ(r.episodes, 5);
  EXPECT_EQ(r.env_steps, 5);
  EXPECT_EQ(algo.firsts, (std::vector<int>{0, 2, 4}));
  // Checkpoints after update 2 (cadence) and 3 (the end): state() at the start (its tensors) and
  // once per checkpoint.
  EXPECT_EQ(algo.state_calls, 3);
  const std::string b = nn::read_checkpoint_blob(checkpoint_path(dir_));
  const std::string head = "scripted-state 1\nupdate 3\nepisodes 5\nenv_steps 5\nwall_s ";
  EXPECT_EQ(b.substr(0, head.size()), head);
  const std::string tail = "\ncalls 3\nblock 3\na\nb";
  ASSERT_GT(b.size(), tail.size());
  EXPECT_EQ(b.substr(b.size() - tail.size()), tail);

  const std::string metrics = read_text_file(dir_ + "/metrics.csv");
  EXPECT_EQ(metrics.substr(0, metrics.find('\n')),
            "update,episodes,env_steps,wall_s,return_mean,velocity_mean_mps,accel_abs_mean_mps2,"
            "collisions,score,env_steps_per_s");
  EXPECT_NE(metrics.find("\n3,5,5,"), std::string::npos);
  EXPECT_NE(metrics.find(",3,0,0,0,30,"), std::string::npos) << metrics;  // return 3, score 30
  const std::string seeds = read_text_file(dir_ + "/seeds.csv");
  EXPECT_NE(seeds.find("\n2,0,2,200\n2,0,3,201\n3,0,4,300\n"), std::string::npos) << seeds;
}

TEST_F(TrainingLoop, ResumeHandsTheStateBackAndContinues) {
  cfg_.train.episodes = 4;
  {
    ScriptedAlgorithm first;
    run_training(loop_settings(cfg_), first, options());
  }
  cfg_.train.episodes = 5;
  ScriptedAlgorithm algo;
  TrainOptions o = options();
  o.resume = true;
  int resumed_at = -1;
  o.on_resume = [&](int update) { resumed_at = update; };
  const TrainResult r = run_training(loop_settings(cfg_), algo, o);
  EXPECT_EQ(resumed_at, 2);
  EXPECT_EQ(algo.restored_block, "a\nb");
  EXPECT_EQ(algo.calls, 3);  // 2 before the checkpoint, then update 3
  EXPECT_EQ(algo.firsts, (std::vector<int>{4}));
  EXPECT_EQ(r.updates, 3);
  EXPECT_EQ(r.episodes, 5);
}

TEST_F(TrainingLoop, AForeignBlobNamesTheFileAndWhatIsWrong) {
  {
    ScriptedAlgorithm first;
    run_training(loop_settings(cfg_), first, options());
  }
  const std::string ckpt = checkpoint_path(dir_);
  std::string blob = nn::read_checkpoint_blob(ckpt);
  blob.replace(blob.find("block 3"), 7, "block 9");
  ScriptedAlgorithm algo;
  nn::save_checkpoint(ckpt, algo.params, nullptr, "scripted", blob);
  TrainOptions o = options();
  o.resume = true;
  try {
    run_training(loop_settings(cfg_), algo, o);
    FAIL() << "resumed a corrupt blob";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              ckpt + ": not a scripted training checkpoint (block size mismatch)");
  }
}

}  // namespace
}  // namespace cavg::rl

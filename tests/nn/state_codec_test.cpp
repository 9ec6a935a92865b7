// The checkpoint codec of an algorithm's state (cavg/nn/state_codec.hpp) on its own: the blob's
// bytes, a round trip, the checkpoints of the format written before the codec existed (the PPO
// family's single store with its Adam section, the off-policy bundle with "adam_steps"), built
// here as the old writers built them, and its errors.
#include "cavg/nn/state_codec.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <tuple>

#include "cavg/common/error.hpp"
#include "cavg/nn/checkpoint.hpp"
#include "nn_test_util.hpp"

namespace cavg::nn {
namespace {

namespace fs = std::filesystem;

StateSchema schema() {
  return {"test-state 1", "a test", {{"update", "", false}}, {{"rng", "", false}, {"buf", "", true}},
          {{"sync", "", false}}};
}

std::string bytes_of(const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct TempFile {
  std::string path = (fs::temp_directory_path() /
                      ("cavg_codec_" + std::to_string(::getpid()) + ".ckpt")).string();
  ~TempFile() { fs::remove(path); }
};

TEST(StateCodec, BlobBytesOfTwoWorkersAndBack) {
  StateBlob b;
  b.run_id = "r1";
  b.config_hash = "h1";
  b.head = {{"update", "3", false}};
  b.ranks = 2;
  b.group = {{"sync", "7", false}};
  b.workers = {{{"rng", "11", false}, {"buf", "x\ny", true}},
               {{"rng", "12", false}, {"buf", "", true}}};
  const std::string text = encode_state_blob("test-state 1", b);
  EXPECT_EQ(text,
            "test-state 1\nrun_id r1\nconfig_hash h1\nupdate 3\nrng 11\nbuf 3\nx\ny"
            "ranks 2\nsync 7\nrng.1 12\nbuf.1 0\n");
  const StateBlob d = decode_state_blob(schema(), text, "f.ckpt");
  EXPECT_EQ(d.run_id, "r1");
  EXPECT_EQ(d.ranks, 2);
  ASSERT_EQ(d.workers.size(), 2u);
  EXPECT_EQ(d.workers[0][1].value, "x\ny");
  EXPECT_EQ(d.workers[1][0].value, "12");
  EXPECT_EQ(d.group[0].value, "7");
  EXPECT_EQ(encode_state_blob("test-state 1", d), text);
  // One worker, no identity: no ranks line.
  StateBlob one;
  one.head = {{"update", "1", false}};
  one.workers = {{{"rng", "5", false}, {"buf", "ab", true}}};
  EXPECT_EQ(encode_state_blob("test-state 1", one), "test-state 1\nupdate 1\nrng 5\nbuf 2\nab");
  const std::vector<StateField> packed =
      unpack_state_fields(schema().worker, pack_state_fields(one.workers[0]), "a test", "f");
  EXPECT_EQ(packed[1].value, "ab");
}

TEST(StateCodec, BadBlobsNameTheFileAndWhatIsWrong) {
  auto error_of = [](const std::string& text) -> std::string {
    try {
      decode_state_blob(schema(), text, "f.ckpt");
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(error_of("other 1\nupdate 1\nrng 5\nbuf 0\n"),
            "f.ckpt: not a test training checkpoint (bad state header)");
  EXPECT_EQ(error_of("test-state 1\nupdate 1\nrng 5\nbuf 9\nab"),
            "f.ckpt: not a test training checkpoint (buf size mismatch)");
  EXPECT_EQ(error_of("test-state 1\nupdate 1\nrng 5\n"),
            "f.ckpt: not a test training checkpoint (truncated state)");
  EXPECT_EQ(error_of("test-state 1\nupdate 1\nrng 5\nbuf 0\nranks 1\n"),
            "f.ckpt: not a test training checkpoint (bad ranks)");
  EXPECT_EQ(error_of("test-state 1\nupdate 1\nrng 5\nbuf 0\nranks 2\nsync 1\nrng.1 2\nbuf.1 0\nz"),
            "f.ckpt: not a test training checkpoint (trailing bytes)");
}

// The PPO family's checkpoint as it was written before the codec: nn::save_checkpoint of the
// policy's store with its Adam state and the blob.
TEST(StateCodec, LoadsTheSingleStoreLayout) {
  std::mt19937_64 rng(1);
  ParamStore store;
  fill_uniform(store.add("a.w", 2, 3).value, 1.0f, rng);
  fill_uniform(store.add("a.b", 1, 3).value, 1.0f, rng);
  Adam adam(store, AdamSettings{});
  store.at(0).grad.setConstant(0.25f);
  adam.step();
  TempFile f;
  const std::string blob = "cavg-rl-ppo-state 1\nupdate 2\nepisodes 2\n";
  save_checkpoint(f.path, store, &adam, "arch", blob);
  const std::string old_bytes = bytes_of(f.path);

  ParamStore back;
  back.add("a.w", 2, 3);
  back.add("a.b", 1, 3);
  Adam back_adam(back, AdamSettings{});
  EXPECT_EQ(load_state_checkpoint(f.path, {{"", &back, &back_adam}}, "arch", "a PPO"), blob);
  EXPECT_TRUE(back.at(0).value == store.at(0).value);
  EXPECT_EQ(back_adam.step_count(), 1);
  EXPECT_TRUE(back_adam.first_moments()[0] == adam.first_moments()[0]);
  save_state_checkpoint(f.path, {{"", &back, &back_adam}}, "arch", blob);
  EXPECT_EQ(bytes_of(f.path), old_bytes);  // the codec writes the same bytes
}

// The four stores and two optimisers of an off-policy state, and the old writer's bundle of
// them (by hand).
struct OldBundle {
  ParamStore actor, critic, t_actor, t_critic;
  std::unique_ptr<Adam> a_adam, c_adam;
  ParamStore bundle;
  OldBundle() {
    std::mt19937_64 rng(2);
    for (ParamStore* s : {&actor, &critic, &t_actor, &t_critic}) {
      fill_uniform(s->add("w", 2, 2).value, 1.0f, rng);
      fill_uniform(s->add("b", 1, 2).value, 1.0f, rng);
    }
    a_adam = std::make_unique<Adam>(actor, AdamSettings{});
    c_adam = std::make_unique<Adam>(critic, AdamSettings{});
    for (Adam* a : {a_adam.get(), c_adam.get()}) {
      std::vector<Mat> m, v;
      for (int i = 0; i < 2; ++i) {
        m.push_back(test::random_mat(i == 0 ? 2 : 1, 2, 1.0f, rng));
        v.push_back(test::random_mat(i == 0 ? 2 : 1, 2, 1.0f, rng).cwiseAbs());
      }
      a->set_state(a == a_adam.get() ? 3 : 4, m, v);
    }
    const std::pair<const char*, ParamStore*> stores[] = {
        {"actor", &actor}, {"critic", &critic}, {"target_actor", &t_actor},
        {"target_critic", &t_critic}};
    for (const auto& [tag, st] : stores)
      for (std::size_t i = 0; i < st->size(); ++i)
        bundle.add(std::string(tag) + "/" + st->at(i).name, static_cast<int>(st->at(i).value.rows()),
                   2).value = st->at(i).value;
    for (const auto& [tag, st, ad] : {std::tuple{"adam_actor", &actor, a_adam.get()},
                                      std::tuple{"adam_critic", &critic, c_adam.get()}}) {
      for (std::size_t i = 0; i < st->size(); ++i) {
        const int r = static_cast<int>(st->at(i).value.rows());
        bundle.add(std::string(tag) + ".m/" + st->at(i).name, r, 2).value = ad->first_moments()[i];
        bundle.add(std::string(tag) + ".v/" + st->at(i).name, r, 2).value = ad->second_moments()[i];
      }
    }
  }
};

// The off-policy checkpoint as it was written before the codec: one bundle of "actor/...",
// "critic/...", "target_actor/...", "target_critic/...", then "adam_actor.m/..", ".v/..",
// "adam_critic.m/..", ".v/..", and a blob starting "adam_steps SA SC\n".
TEST(StateCodec, LoadsTheBundleLayout) {
  OldBundle old;
  const ParamStore& bundle = old.bundle;
  TempFile f;
  save_checkpoint(f.path, bundle, nullptr, "off", "adam_steps 3 4\nthe blob\n");
  const std::string old_bytes = bytes_of(f.path);

  ParamStore b[4];
  for (ParamStore& s : b) {
    s.add("w", 2, 2);
    s.add("b", 1, 2);
  }
  Adam ba(b[0], AdamSettings{}), bc(b[1], AdamSettings{});
  const std::vector<StateTensors> tensors = {{"actor", &b[0], &ba},
                                             {"critic", &b[1], &bc},
                                             {"target_actor", &b[2], nullptr},
                                             {"target_critic", &b[3], nullptr}};
  EXPECT_EQ(load_state_checkpoint(f.path, tensors, "off", "an off-policy"), "the blob\n");
  EXPECT_TRUE(b[3].at(1).value == old.t_critic.at(1).value);
  EXPECT_EQ(ba.step_count(), 3);
  EXPECT_EQ(bc.step_count(), 4);
  EXPECT_TRUE(bc.second_moments()[1] == old.c_adam->second_moments()[1]);
  save_state_checkpoint(f.path, tensors, "off", "the blob\n");
  EXPECT_EQ(bytes_of(f.path), old_bytes);

  // Without the step counts: refused, nothing loaded.
  save_checkpoint(f.path, bundle, nullptr, "off", "the blob\n");
  b[0].at(0).value.setZero();
  try {
    load_state_checkpoint(f.path, tensors, "off", "an off-policy");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              f.path + ": not an off-policy checkpoint (no optimiser step counts)");
  }
  EXPECT_TRUE(b[0].at(0).value.isZero());
}

}  // namespace
}  // namespace cavg::nn

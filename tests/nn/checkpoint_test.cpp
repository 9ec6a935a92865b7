#include "cavg/nn/checkpoint.hpp"

#include <unistd.h>

#include <cstring>
#include <fstream>

#include "cavg/common/error.hpp"
#include "cavg/nn/trunks.hpp"
#include "nn_test_util.hpp"

namespace cavg::nn {
namespace {

namespace fs = std::filesystem;

// A CAVG trunk + its Adam state after two steps, in one bundle.
struct Net {
  explicit Net(std::uint64_t seed, int heads = 2) : rng(seed), heads(heads) {
    CavgTrunkSettings s;
    s.obs_dim = 3;
    s.encoder_hidden = 6;
    s.encoder_out = 4;
    s.gcn_out = 4;
    s.heads = heads;
    s.attention_dim = 4;
    s.attention_out = 2;
    trunk = std::make_unique<CavgTrunk>(store, "actor", s, rng);
    adam = std::make_unique<Adam>(store, AdamSettings{});
  }
  void train_steps(int steps) {
    std::mt19937_64 data(3);
    const test::GraphBatch g = test::make_graph(8, 3, {5}, data);
    const Mat obs = test::random_mat(8, 3, 1.0f, data);
    for (int k = 0; k < steps; ++k) {
      store.zero_grad();
      const Mat& out = trunk->forward(obs, g.idx, g.w);
      trunk->backward(Mat::Ones(out.rows(), out.cols()));
      adam->step();
    }
  }
  std::string arch() const { return trunk->architecture(); }
  std::mt19937_64 rng;
  int heads;
  ParamStore store;
  std::unique_ptr<CavgTrunk> trunk;
  std::unique_ptr<Adam> adam;
};

bool bit_equal(const Mat& a, const Mat& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), sizeof(float) * a.size()) == 0;
}

bool same_state(const Net& a, const Net& b) {
  if (a.adam->step_count() != b.adam->step_count()) return false;
  for (std::size_t i = 0; i < a.store.size(); ++i) {
    if (!bit_equal(a.store.at(i).value, b.store.at(i).value)) return false;
    if (!bit_equal(a.adam->first_moments()[i], b.adam->first_moments()[i])) return false;
    if (!bit_equal(a.adam->second_moments()[i], b.adam->second_moments()[i])) return false;
  }
  return true;
}

// Snapshot of a net's state, to prove a failed load changed nothing.
struct Snapshot {
  explicit Snapshot(const Net& n) : ref(12345, n.heads) {
    ref.store.copy_values_from(n.store);
    ref.adam->set_state(n.adam->step_count(), n.adam->first_moments(), n.adam->second_moments());
  }
  Net ref;
};

class CheckpointTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("cavg_nn_ckpt_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string message_of_load(const fs::path& f, Net& n) {
    try {
      load_checkpoint(f, n.store, n.adam.get(), n.arch());
    } catch (const InputError& e) {
      return e.what();
    }
    return "no error";
  }
  fs::path dir_;
};

TEST_F(CheckpointTest, RoundTripIsBitExactAndTrainingContinuesIdentically) {
  Net a(1);
  a.train_steps(3);
  const fs::path f = dir_ / "ckpt" / "latest.ckpt";
  const std::string blob("rng\0state\xff", 10);
  save_checkpoint(f, a.store, a.adam.get(), a.arch(), blob);
  EXPECT_FALSE(fs::exists(f.string() + ".tmp"));
  Net b(2);  // different init
  EXPECT_FALSE(same_state(a, b));
  EXPECT_EQ(load_checkpoint(f, b.store, b.adam.get(), b.arch()), blob);
  EXPECT_TRUE(same_state(a, b));
  a.train_steps(2);
  b.train_steps(2);
  EXPECT_TRUE(same_state(a, b));
  // Overwriting an existing checkpoint works (atomic rename over the old file).
  save_checkpoint(f, a.store, a.adam.get(), a.arch(), "x");
  EXPECT_EQ(load_checkpoint(f, b.store, nullptr, b.arch()), "x");
}

TEST_F(CheckpointTest, ArchitectureMismatchNamesFileAndBothFingerprints) {
  Net a(1, /*heads=*/2);
  const fs::path f = dir_ / "a.ckpt";
  save_checkpoint(f, a.store, a.adam.get(), a.arch(), "");
  Net other(1, /*heads=*/0);
  const Snapshot snap(other);
  const std::string msg = message_of_load(f, other);
  EXPECT_NE(msg.find(f.string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("architecture mismatch"), std::string::npos) << msg;
  EXPECT_NE(msg.find(fingerprint_hex(architecture_fingerprint(a.store, a.arch()))),
            std::string::npos) << msg;
  EXPECT_NE(msg.find(fingerprint_hex(architecture_fingerprint(other.store, other.arch()))),
            std::string::npos) << msg;
  EXPECT_TRUE(same_state(other, snap.ref));
  // Same parameter layout, different architecture string: also a mismatch.
  Net same(3, 2);
  EXPECT_THROW(load_checkpoint(f, same.store, nullptr, same.arch() + "+other_head"), InputError);
}

TEST_F(CheckpointTest, TruncatedFileIsAnInputErrorAndChangesNothing) {
  Net a(1);
  a.train_steps(1);
  const fs::path f = dir_ / "t.ckpt";
  save_checkpoint(f, a.store, a.adam.get(), a.arch(), "blob");
  const auto full = fs::file_size(f);
  for (std::uintmax_t size : {full - 1, full / 2, std::uintmax_t{20}, std::uintmax_t{5},
                              std::uintmax_t{0}}) {
    save_checkpoint(f, a.store, a.adam.get(), a.arch(), "blob");
    fs::resize_file(f, size);
    Net b(2);
    const Snapshot snap(b);
    const std::string msg = message_of_load(f, b);
    EXPECT_NE(msg.find(f.string()), std::string::npos) << size << ": " << msg;
    EXPECT_TRUE(msg.find("truncated") != std::string::npos ||
                msg.find("corrupt") != std::string::npos) << size << ": " << msg;
    EXPECT_TRUE(same_state(b, snap.ref)) << size;
  }
}

TEST_F(CheckpointTest, CorruptByteIsAnInputErrorAndChangesNothing) {
  Net a(1);
  a.train_steps(1);
  const fs::path f = dir_ / "c.ckpt";
  save_checkpoint(f, a.store, a.adam.get(), a.arch(), "blob");
  const auto size = fs::file_size(f);
  for (std::uintmax_t pos : {std::uintmax_t{9}, size / 3, size / 2, size - 12, size - 1}) {
    save_checkpoint(f, a.store, a.adam.get(), a.arch(), "blob");
    {
      std::fstream io(f, std::ios::in | std::ios::out | std::ios::binary);
      io.seekg(static_cast<std::streamoff>(pos));
      char c;
      io.read(&c, 1);
      c = static_cast<char>(c ^ 0x5a);
      io.seekp(static_cast<std::streamoff>(pos));
      io.write(&c, 1);
    }
    Net b(2);
    const Snapshot snap(b);
    const std::string msg = message_of_load(f, b);
    EXPECT_NE(msg.find(f.string()), std::string::npos) << pos << ": " << msg;
    EXPECT_TRUE(msg.find("corrupt") != std::string::npos ||
                msg.find("version") != std::string::npos) << pos << ": " << msg;
    EXPECT_TRUE(same_state(b, snap.ref)) << pos;
  }
}

TEST_F(CheckpointTest, MissingFileAndMissingOptimiserState) {
  Net a(1);
  EXPECT_THROW(load_checkpoint(dir_ / "none.ckpt", a.store, a.adam.get(), a.arch()), InputError);
  const fs::path f = dir_ / "noadam.ckpt";
  save_checkpoint(f, a.store, nullptr, a.arch(), "");
  Net b(2);
  const Snapshot snap(b);
  EXPECT_NE(message_of_load(f, b).find("optimiser"), std::string::npos);
  EXPECT_TRUE(same_state(b, snap.ref));
  EXPECT_NO_THROW(load_checkpoint(f, b.store, nullptr, b.arch()));  // evaluation needs no Adam
}

TEST_F(CheckpointTest, FingerprintDependsOnNamesShapesAndArchitecture) {
  ParamStore s1, s2, s3;
  s1.add("a", 2, 3);
  s2.add("a", 3, 2);
  s3.add("b", 2, 3);
  const auto f1 = architecture_fingerprint(s1, "x");
  EXPECT_EQ(f1, architecture_fingerprint(s1, "x"));
  EXPECT_NE(f1, architecture_fingerprint(s2, "x"));
  EXPECT_NE(f1, architecture_fingerprint(s3, "x"));
  EXPECT_NE(f1, architecture_fingerprint(s1, "y"));
  EXPECT_EQ(fingerprint_hex(0xabcull), "0000000000000abc");
}

}  // namespace
}  // namespace cavg::nn

// The run identity file (cavg/common/identity.hpp): ids, hashes, run.json read back, and the
// check that config.yaml was not edited since the run wrote it.
#include "cavg/common/identity.hpp"

#include <gtest/gtest.h>

#include <fstream>

#include "../support/temp_dir.hpp"
#include "cavg/common/config.hpp"
#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"

TEST(Identity, RunIdsAreRandomHex) {
  const std::string a = cavg::new_run_id(), b = cavg::new_run_id();
  EXPECT_EQ(a.size(), 32u);
  EXPECT_EQ(a.find_first_not_of("0123456789abcdef"), std::string::npos);
  EXPECT_NE(a, b);
}

TEST(Identity, ConfigHashIsTheHashOfConfigYamlBytes) {
  cavg_test::TempDir t("identity", "hash");
  const std::string d = t.sub("run");
  cavg::make_dirs(d);
  const cavg::Config cfg = cavg::parse_config("seed: 4\n", "t");
  cavg::write_file_atomic(cavg::path_join(d, "config.yaml"), cavg::to_yaml(cfg));
  EXPECT_EQ(cavg::file_hash(cavg::path_join(d, "config.yaml")), cavg::config_hash(cfg));
  EXPECT_THROW(cavg::file_hash(cavg::path_join(d, "missing")), cavg::InputError);
}

TEST(Identity, WrittenAndReadBack) {
  cavg_test::TempDir t("identity", "roundtrip");
  const std::string d = t.sub("run");
  cavg::make_dirs(d);
  EXPECT_FALSE(cavg::read_identity(d).has_value());
  cavg::RunIdentity id = cavg::make_identity("0123456789abcdef");
  id.config_hashes.push_back("fedcba9876543210");
  id.config_hash = "fedcba9876543210";
  id.summary_hash = "00000000000000ff";
  cavg::write_identity(d, id);
  const auto back = cavg::read_identity(d);
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->run_id, id.run_id);
  EXPECT_EQ(back->config_hash, "fedcba9876543210");
  EXPECT_EQ(back->config_hashes, id.config_hashes);
  EXPECT_EQ(back->summary_hash, "00000000000000ff");
  EXPECT_TRUE(back->has_hash("0123456789abcdef"));
  EXPECT_FALSE(back->has_hash("0123456789abcdee"));
  cavg::write_file_atomic(cavg::path_join(d, "run.json"), "{\"run_id\": \"xyz\"}\n");
  EXPECT_THROW(cavg::read_identity(d), cavg::InputError);
}

TEST(Identity, AnEditedConfigYamlIsRefusedNamingBoth) {
  cavg_test::TempDir t("identity", "edited");
  const std::string d = t.sub("run");
  cavg::make_dirs(d);
  const cavg::Config cfg = cavg::parse_config("seed: 4\n", "t");
  cavg::write_file_atomic(cavg::path_join(d, "config.yaml"), cavg::to_yaml(cfg));
  const cavg::RunIdentity id = cavg::make_identity(cavg::config_hash(cfg));
  EXPECT_NO_THROW(cavg::check_config_unedited(d, id));
  {
    std::ofstream out(cavg::path_join(d, "config.yaml"), std::ios::app);
    out << "# a comment is an edit too\n";
  }
  try {
    cavg::check_config_unedited(d, id);
    FAIL() << "an edited config.yaml was accepted";
  } catch (const cavg::InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(cavg::path_join(d, "config.yaml") + ": edited since the run wrote it"),
              std::string::npos)
        << m;
    EXPECT_NE(m.find(cavg::path_join(d, "run.json") + " records " + id.config_hash),
              std::string::npos)
        << m;
  }
}

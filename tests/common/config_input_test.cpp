// Reading configs: missing, unreadable, special and huge files, YAML syntax errors, duplicate,
// complex and null keys, a second document, binary data, and write failures naming the OS reason.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>

#include "cavg/common/config.hpp"
#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "config_test_util.hpp"

using cavg::config_test::error_of;

TEST(Config, MissingFileIsInputError) {
  try {
    cavg::load_config("does/not/exist.yaml");
    FAIL();
  } catch (const cavg::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("does/not/exist.yaml"), std::string::npos);
    EXPECT_EQ(e.exit_code(), 2);
  }
}

TEST(Config, SyntaxErrorNamesLine) {
  const std::string e = error_of("env: {horizon: 3\nseed: [");
  EXPECT_NE(e.find("YAML syntax error"), std::string::npos) << e;
}
// Issue 12, D1: yaml-cpp keeps the last of two equal keys; a config names the second one.
TEST(Config, DuplicateKeysAreErrorsWithLine) {
  EXPECT_EQ(error_of("seed: 1\nseed: 2\n"), "test.yaml:2: key 'seed': duplicate key");
  // A repeated mapping.
  EXPECT_EQ(error_of("env:\n  horizon: 10\ntraffic: {vehicles: 5}\nenv:\n  warmup_steps: 3\n"),
            "test.yaml:4: key 'env': duplicate key");
  // A key repeated inside a block mapping and inside a flow mapping.
  EXPECT_EQ(error_of("env:\n  horizon: 10\n  horizon: 20\n"),
            "test.yaml:3: key 'env.horizon': duplicate key");
  EXPECT_EQ(error_of("env: {horizon: 10, warmup_steps: 1, horizon: 20}\n"),
            "test.yaml:1: key 'env.horizon': duplicate key");
  // A --set value is checked the same way.
  EXPECT_NE(error_of("", {"scenario.ring.length_m={a: 1, a: 2}"}).find("duplicate key"),
            std::string::npos);
  // Equal keys in different mappings are fine.
  EXPECT_EQ(error_of("scenario: {ring: {lanes: 1}, figure_eight: {lanes: 1}}\n"), "");
}

// D3: a complex key made yaml-cpp throw a conversion error naming no file (exit 1).
TEST(Config, ComplexAndNullKeysAreErrorsWithLine) {
  EXPECT_EQ(error_of("seed: 1\n? [a, b]\n: 1\n"),
            "test.yaml:2: a key must be a plain name, not a list, mapping or alias");
  EXPECT_EQ(error_of("env:\n  ? {a: 1}\n  : 2\n"),
            "test.yaml:2: key 'env': a key must be a plain name, not a list, mapping or alias");
  EXPECT_NE(error_of("~: 1\n").find("test.yaml:1: a key must be a plain name"), std::string::npos);
  EXPECT_NE(error_of("a: &x 1\n*x : 2\n").find("test.yaml:2:"), std::string::npos);
}

// D4: the second document was silently ignored.
TEST(Config, SecondDocumentIsAnError) {
  const std::string e = error_of("seed: 1\n---\nseed: 2\nbogus: 1\n");
  EXPECT_NE(e.find("test.yaml:"), std::string::npos) << e;
  EXPECT_NE(e.find("second YAML document"), std::string::npos) << e;
  EXPECT_NE(error_of("seed: 1\n---\n").find("second YAML document"), std::string::npos);
  // One explicit document is fine.
  EXPECT_EQ(error_of("---\nseed: 1\n...\n"), "");
}

TEST(Config, BinaryDataIsAnError) {
  EXPECT_NE(error_of(std::string("seed: 1\n\0\x01\x02", 11)).find("test.yaml: binary data"),
            std::string::npos);
}

// D2 and `--config /dev/zero`: only regular files of bounded size are read.
TEST(Config, DirectoriesDevicesAndHugeFilesAreInputErrors) {
  auto input_error = [](const std::string& path) -> std::string {
    try {
      cavg::load_config(path);
    } catch (const cavg::InputError& e) {
      return e.what();
    }
    return "";
  };
  const std::string dir = ::testing::TempDir();
  EXPECT_NE(input_error(dir).find(dir + ": cannot read the config file: it is a directory"),
            std::string::npos)
      << input_error(dir);
  EXPECT_NE(input_error("/dev/zero").find("/dev/zero: cannot read the config file: not a regular"),
            std::string::npos);
  const std::string big = dir + "/cavg_big_config.yaml";
  {
    std::ofstream out(big);
    out << "seed: 1\n" << std::string(cavg::kMaxConfigBytes, '#');
  }
  EXPECT_NE(input_error(big).find("larger than"), std::string::npos);
  std::remove(big.c_str());
}

TEST(Config, UnreadableFileIsInputError) {
  // A regular file whose read() fails, for root too: /proc/self/mem at offset 0 (EIO).
  try {
    cavg::load_config("/proc/self/mem");
    ADD_FAILURE() << "read /proc/self/mem";
  } catch (const cavg::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/proc/self/mem: cannot read the config file: "),
              std::string::npos)
        << e.what();
  }
  if (::geteuid() == 0) GTEST_SKIP() << "root reads files whatever their mode";
  const std::string path = ::testing::TempDir() + "/cavg_unreadable.yaml";
  std::ofstream(path) << "seed: 1\n";
  ::chmod(path.c_str(), 0);
  try {
    cavg::load_config(path);
    ADD_FAILURE() << "read an unreadable file";
  } catch (const cavg::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": cannot read the config file"),
              std::string::npos);
  }
  std::remove(path.c_str());
}
// Issue 12: disk-full errors omitted the OS reason. /dev/full fails every write with ENOSPC.
TEST(Files, WriteFailuresNameTheOsReason) {
  const std::string path = ::testing::TempDir() + "/cavg_full.txt";
  std::remove((path + ".partial").c_str());
  ASSERT_EQ(::symlink("/dev/full", (path + ".partial").c_str()), 0);
  try {
    cavg::write_file_atomic(path, std::string(1 << 16, 'x'));
    ADD_FAILURE() << "wrote to /dev/full";
  } catch (const cavg::RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": write failed: No space left on device"),
              std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(std::ifstream(path).good());  // nothing under the final name
  std::remove((path + ".partial").c_str());
}

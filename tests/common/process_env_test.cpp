// children_share_cores (common/process.hpp): parallel children get one update thread each,
// unless the user chose.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "cavg/common/process.hpp"

namespace cavg {
namespace {

std::string threads_var() {
  const char* v = std::getenv("CAVG_THREADS");
  return v ? v : "<unset>";
}

TEST(ChildrenShareCores, OneThreadEachOnlyWhenSeveralRunAtOnce) {
  const char* old = std::getenv("CAVG_THREADS");
  const std::string saved = old ? old : "";
  unsetenv("CAVG_THREADS");
  children_share_cores(1);
  EXPECT_EQ(threads_var(), "<unset>");  // one child: it may use both cores
  children_share_cores(2);
  EXPECT_EQ(threads_var(), "1");
  setenv("CAVG_THREADS", "2", 1);
  children_share_cores(4);
  EXPECT_EQ(threads_var(), "2");  // the user's choice is kept
  if (old) {
    setenv("CAVG_THREADS", saved.c_str(), 1);
  } else {
    unsetenv("CAVG_THREADS");
  }
}

}  // namespace
}  // namespace cavg

// nn/lanes.hpp: the two lanes of the update, their thread count and its default.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>

#include "cavg/nn/lanes.hpp"

namespace cavg::nn {
namespace {

// Sets an environment variable for a scope and restores what was there.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    if (value) {
      setenv(name, value, 1);
    } else {
      unsetenv(name);
    }
  }
  ~ScopedEnv() {
    if (old_) {
      setenv(name_, old_->c_str(), 1);
    } else {
      unsetenv(name_);
    }
  }

 private:
  const char* name_;
  std::optional<std::string> old_;
};

class ScopedThreads {
 public:
  explicit ScopedThreads(int n) : old_(threads()) { set_threads(n); }
  ~ScopedThreads() { set_threads(old_); }

 private:
  int old_;
};

TEST(Lanes, ThreadCountIsOneOrTwo) {
  EXPECT_EQ(threads(), 1);  // the default until a command sets it
  EXPECT_THROW(set_threads(0), std::invalid_argument);
  EXPECT_THROW(set_threads(3), std::invalid_argument);
  EXPECT_EQ(threads(), 1);
}

TEST(Lanes, OneThreadRunsBothInOrderOnTheCaller) {
  const ScopedThreads t(1);
  std::string order;
  std::thread::id ida, idb;
  lanes([&] { order += "a", ida = std::this_thread::get_id(); },
        [&] { order += "b", idb = std::this_thread::get_id(); });
  EXPECT_EQ(order, "ab");
  EXPECT_EQ(ida, std::this_thread::get_id());
  EXPECT_EQ(idb, std::this_thread::get_id());
}

TEST(Lanes, TwoThreadsRunTheSecondLaneOnTheHelper) {
  const ScopedThreads t(2);
  for (int k = 0; k < 200; ++k) {  // the helper is reused
    int a = 0, b = 0;
    std::thread::id ida, idb;
    lanes([&] { a = k, ida = std::this_thread::get_id(); },
          [&] { b = 2 * k, idb = std::this_thread::get_id(); });
    ASSERT_EQ(a, k);
    ASSERT_EQ(b, 2 * k);  // visible after lanes() returns
    ASSERT_EQ(ida, std::this_thread::get_id());
    ASSERT_NE(idb, std::this_thread::get_id());
  }
}

TEST(Lanes, ErrorsOfEitherLaneReachTheCallerAfterBothFinished) {
  for (int n : {1, 2}) {
    SCOPED_TRACE(n);
    const ScopedThreads t(n);
    bool b_ran = false;
    try {
      lanes([] { throw std::runtime_error("lane a"); }, [&] { b_ran = true; });
      ADD_FAILURE() << "no error";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "lane a");
    }
    EXPECT_TRUE(b_ran);
    try {
      lanes([] {}, [] { throw std::runtime_error("lane b"); });
      ADD_FAILURE() << "no error";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "lane b");
    }
    try {  // both fail: a's error
      lanes([] { throw std::runtime_error("lane a"); }, [] { throw std::runtime_error("lane b"); });
      ADD_FAILURE() << "no error";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "lane a");
    }
    int after_a = 0, after_b = 0;
    lanes([&] { after_a = 1; }, [&] { after_b = 2; });  // still works
    EXPECT_EQ(after_a + after_b, 3);
  }
}

TEST(Lanes, BackgroundJobRunsBesideTheCallerAndIsWaitedFor) {
  for (int n : {1, 2}) {
    SCOPED_TRACE(n);
    const ScopedThreads t(n);
    for (int k = 0; k < 100; ++k) {
      int got = 0;
      std::thread::id id;
      run_in_background([&, k] { got = k + 1, id = std::this_thread::get_id(); });
      wait_background();
      ASSERT_EQ(got, k + 1);
      ASSERT_EQ(id == std::this_thread::get_id(), n == 1);  // 2 threads: the helper ran it
    }
    wait_background();  // nothing running: returns
  }
}

TEST(Lanes, BackgroundErrorsReachTheWaitAndMisuseIsALogicError) {
  for (int n : {1, 2}) {
    SCOPED_TRACE(n);
    const ScopedThreads t(n);
    run_in_background([] { throw std::runtime_error("job failed"); });
    try {
      wait_background();
      ADD_FAILURE() << "no error";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "job failed");
    }
    wait_background();  // the error was delivered once
  }
  const ScopedThreads t(2);
  std::atomic<bool> release{false};
  run_in_background([&] {
    while (!release.load()) std::this_thread::yield();
  });
  EXPECT_THROW(lanes([] {}, [] {}), std::logic_error);
  EXPECT_THROW(run_in_background([] {}), std::logic_error);
  EXPECT_THROW(set_threads(1), std::logic_error);
  release.store(true);
  wait_background();
  lanes([] {}, [] {});  // usable again
}

TEST(Lanes, DefaultFromTheEnvironmentAndTheCpus) {
  const ScopedEnv no_ompi("OMPI_COMM_WORLD_SIZE", nullptr), no_pmi("PMI_SIZE", nullptr),
      no_pmix("PMIX_SIZE", nullptr);
  {
    const ScopedEnv e("CAVG_THREADS", "1");
    EXPECT_EQ(default_threads(), 1);
  }
  {
    const ScopedEnv e("CAVG_THREADS", "2");
    EXPECT_EQ(default_threads(), 2);
  }
  for (const char* bad : {"0", "3", "two", "2 "}) {
    const ScopedEnv e("CAVG_THREADS", bad);
    try {
      default_threads();
      ADD_FAILURE() << "CAVG_THREADS=" << bad << " accepted";
    } catch (const std::invalid_argument& x) {
      EXPECT_NE(std::string(x.what()).find("CAVG_THREADS=" + std::string(bad)), std::string::npos)
          << x.what();
    }
  }
  const ScopedEnv unset("CAVG_THREADS", nullptr);
  const int cpus_default = default_threads();
  EXPECT_TRUE(cpus_default == 1 || cpus_default == 2);
  {
    const ScopedEnv rank("OMPI_COMM_WORLD_SIZE", "2");
    EXPECT_EQ(default_threads(), 1);  // an MPI rank: one thread
  }
  {
    const ScopedEnv rank("PMI_SIZE", "1");
    EXPECT_EQ(default_threads(), cpus_default);  // a world of one is not shared
  }
}

}  // namespace
}  // namespace cavg::nn

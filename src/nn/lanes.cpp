#include "cavg/nn/lanes.hpp"

#include <sched.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>

namespace cavg::nn {

namespace {

// The helper thread: waits for a job, runs it, reports it done. Joined at exit.
class Helper {
 public:
  Helper() : thread_([this] { loop(); }) {}
  ~Helper() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      stop_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }
  void post(const std::function<void()>* job) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      job_ = job;
      error_ = nullptr;
      done_ = false;
      pending_.store(true);
      finished_.store(false);
    }
    cv_.notify_all();
  }
  std::exception_ptr wait() {
    spin_until(finished_);
    std::unique_lock<std::mutex> lock(mu_);
    cv_.wait(lock, [this] { return done_; });
    return error_;
  }

 private:
  void loop() {
    std::unique_lock<std::mutex> lock(mu_);
    while (true) {
      if (job_ == nullptr && !stop_) {  // the next job usually follows within microseconds
        lock.unlock();
        spin_until(pending_);
        lock.lock();
      }
      cv_.wait(lock, [this] { return stop_ || job_ != nullptr; });
      pending_.store(false);
      if (job_ == nullptr) return;  // stopped
      const std::function<void()>* job = job_;
      lock.unlock();
      std::exception_ptr error;
      try {
        (*job)();
      } catch (...) {
        error = std::current_exception();
      }
      lock.lock();
      job_ = nullptr;
      error_ = error;
      done_ = true;
      finished_.store(true);
      cv_.notify_all();
    }
  }

  // Polls `flag` for up to kSpin before the caller sleeps on the condition variable: a sleeping
  // thread's wake-up costs tens of microseconds on some virtual machines, more than the gap
  // between an update's two lanes calls.
  static void spin_until(const std::atomic<bool>& flag) {
    const auto end = std::chrono::steady_clock::now() + kSpin;
    for (unsigned k = 1; !flag.load(); ++k) {
#if defined(__x86_64__) || defined(__i386__)
      __builtin_ia32_pause();
#endif
      if (k % 64 == 0 && std::chrono::steady_clock::now() >= end) return;
    }
  }
  static constexpr std::chrono::microseconds kSpin{300};

  std::atomic<bool> pending_{false}, finished_{false};
  std::mutex mu_;
  std::condition_variable cv_;
  const std::function<void()>* job_ = nullptr;
  std::exception_ptr error_;
  bool done_ = false, stop_ = false;
  std::thread thread_;
};

int g_threads = 1;

Helper& helper() {
  static Helper h;
  return h;
}

// The background job (run_in_background): owned here while the helper runs it.
std::function<void()> g_background;
bool g_background_running = false;
std::exception_ptr g_background_error;  // of a job run on the caller (1 thread)

void check_no_background(const char* what) {
  if (g_background_running)
    throw std::logic_error(std::string(what) + " while a background job runs (wait_background)");
}

}  // namespace

void set_threads(int n) {
  if (n != 1 && n != 2)
    throw std::invalid_argument("threads: " + std::to_string(n) + " (expected 1 or 2)");
  check_no_background("set_threads");
  g_threads = n;
}

void run_in_background(std::function<void()> job) {
  check_no_background("run_in_background");
  if (g_background_error) std::rethrow_exception(std::exchange(g_background_error, nullptr));
  if (g_threads < 2) {
    try {
      job();
    } catch (...) {
      g_background_error = std::current_exception();
    }
    return;
  }
  g_background = std::move(job);
  g_background_running = true;
  helper().post(&g_background);
}

void wait_background() {
  std::exception_ptr error = std::exchange(g_background_error, nullptr);
  if (g_background_running) {
    error = helper().wait();
    g_background_running = false;
    g_background = nullptr;
  }
  if (error) std::rethrow_exception(error);
}

int threads() { return g_threads; }

int default_threads() {
  if (const char* v = std::getenv("CAVG_THREADS"); v != nullptr && *v != '\0') {
    const std::string s(v);
    if (s == "1") return 1;
    if (s == "2") return 2;
    throw std::invalid_argument("CAVG_THREADS=" + s + ": expected 1 or 2");
  }
  // An MPI rank shares the machine with its peers: one thread each.
  for (const char* size_var : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE"}) {
    const char* v = std::getenv(size_var);
    if (v != nullptr && std::atoi(v) > 1) return 1;
  }
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) != 0) return 1;
  return CPU_COUNT(&set) >= 2 ? 2 : 1;
}

void lanes(const std::function<void()>& a, const std::function<void()>& b) {
  check_no_background("lanes");
  const bool two = g_threads >= 2;
  if (two) helper().post(&b);
  std::exception_ptr error_a, error_b;
  try {
    a();
  } catch (...) {
    error_a = std::current_exception();
  }
  if (two) {
    error_b = helper().wait();
  } else {
    try {
      b();
    } catch (...) {
      error_b = std::current_exception();
    }
  }
  if (error_a) std::rethrow_exception(error_a);
  if (error_b) std::rethrow_exception(error_b);
}

}  // namespace cavg::nn

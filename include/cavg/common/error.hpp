// Project errors. Every error that reaches the CLI is printed as one line on stderr; the exception
// type decides the exit code (interface.md): 2 for bad usage, config or input files, 1 for failures
// while running (SUMO errors, NaNs in training, I/O failures).
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace cavg {

/// Base of every project error. `what()` is the complete one-line message.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& msg) : std::runtime_error(msg) {}
  /// Exit code the CLI returns for this error.
  virtual int exit_code() const { return 1; }
};

/// Bad command line (unknown flag, missing argument). Exit code 2.
class UsageError : public Error {
 public:
  explicit UsageError(const std::string& msg) : Error(msg) {}
  int exit_code() const override { return 2; }
};

/// Bad configuration: unknown key, wrong type, out-of-range value. Names the file and the key.
class ConfigError : public Error {
 public:
  ConfigError(const std::string& where, const std::string& key, const std::string& msg)
      : Error(where + ": " + (key.empty() ? std::string() : "key '" + key + "': ") + msg),
        key_(key) {}
  /// Every error of `all` (non-empty) in one line: the first one's message, then "; and N more: "
  /// with the others' messages; key() is the first one's.
  explicit ConfigError(const std::vector<ConfigError>& all)
      : Error(joined(all)), key_(all.empty() ? std::string() : all.front().key()) {}
  const std::string& key() const { return key_; }
  int exit_code() const override { return 2; }

 private:
  static std::string joined(const std::vector<ConfigError>& all) {
    if (all.empty()) return "config error";
    std::string s = all.front().what();
    if (all.size() > 1) s += "; and " + std::to_string(all.size() - 1) + " more:";
    for (std::size_t i = 1; i < all.size(); ++i) s += std::string(i > 1 ? ";" : "") + " " + all[i].what();
    return s;
  }
  std::string key_;
};

/// A required input is missing or unreadable (config file, network file, checkpoint, a tool such
/// as netconvert). Exit code 2.
class InputError : public Error {
 public:
  explicit InputError(const std::string& msg) : Error(msg) {}
  int exit_code() const override { return 2; }
};

/// SUMO reported an error. Carries the simulation time and the vehicle involved, when known.
class SumoError : public Error {
 public:
  SumoError(const std::string& msg, double sim_time_s, const std::string& vehicle_id)
      : Error("SUMO error at t=" + std::to_string(sim_time_s) + " s" +
              (vehicle_id.empty() ? std::string() : " (vehicle '" + vehicle_id + "')") + ": " +
              msg),
        sim_time_s_(sim_time_s),
        vehicle_id_(vehicle_id) {}
  double sim_time_s() const { return sim_time_s_; }
  const std::string& vehicle_id() const { return vehicle_id_; }

 private:
  double sim_time_s_;
  std::string vehicle_id_;
};

/// A failure while running that is not SUMO's: non-finite values in training, I/O failure.
class RuntimeError : public Error {
 public:
  explicit RuntimeError(const std::string& msg) : Error(msg) {}
};

/// The work was stopped on request (SIGINT/SIGTERM) before it completed. The exit code is the
/// shell's for the signal: 128 + its number (130 SIGINT, 143 SIGTERM).
class Stopped : public Error {
 public:
  Stopped(const std::string& msg, int exit_code) : Error(msg), code_(exit_code) {}
  int exit_code() const override { return code_; }

 private:
  int code_;
};

}  // namespace cavg

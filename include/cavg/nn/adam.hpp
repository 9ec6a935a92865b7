// Adam optimiser (bias-corrected) over every parameter of a ParamStore.
#pragma once

#include <cstdint>
#include <vector>

#include "cavg/nn/param_store.hpp"

namespace cavg::nn {

struct AdamSettings {
  float lr = 3e-4f;
  float beta1 = 0.9f;
  float beta2 = 0.999f;
  float eps = 1e-8f;
};

/// Per step t (1-based): m = b1 m + (1 - b1) g; v = b2 v + (1 - b2) g^2;
/// p -= lr * (m / (1 - b1^t)) / (sqrt(v / (1 - b2^t)) + eps).
/// Construct after every parameter has been added to the store; the store must outlive Adam.
class Adam {
 public:
  Adam(ParamStore& store, const AdamSettings& settings);
  /// One update from the current gradients (they are not cleared).
  void step();
  void set_lr(float lr) { settings_.lr = lr; }
  const AdamSettings& settings() const { return settings_; }
  std::int64_t step_count() const { return t_; }
  /// Moments, one matrix per parameter in store order (for checkpoints).
  const std::vector<Mat>& first_moments() const { return m_; }
  const std::vector<Mat>& second_moments() const { return v_; }
  /// Replaces the whole state (shapes must match the store; std::invalid_argument otherwise).
  void set_state(std::int64_t step_count, std::vector<Mat> m, std::vector<Mat> v);

 private:
  ParamStore* store_;
  AdamSettings settings_;
  std::int64_t t_ = 0;
  std::vector<Mat> m_, v_;
};

}  // namespace cavg::nn

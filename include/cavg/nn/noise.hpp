// Exploration noise anti-correlated in time (method.md "Exploration in traffic").
#pragma once

#include <cmath>
#include <random>
#include <vector>

#include "cavg/nn/param_store.hpp"

namespace cavg::nn {

/// Unit Gaussian noise per entry k (an agent slot, or an action dimension):
///   z_t = (e_t - rho * e_(t-1)) / sqrt(1 + rho^2),  e i.i.d. N(0, 1) drawn from the caller's rng,
/// with e_(-1) = 0 after reset(). Every z_t (t > 0) has unit variance, so the per-step exploration
/// of an action keeps its size, while the sum over n steps, which is what an acceleration noise
/// integrates into (the speed a vehicle drifts by), has the standard deviation
/// sqrt(((1 - rho)^2 (n - 1) + 1) / (1 + rho^2)) instead of sqrt(n). rho = 0 gives the
/// independent draws e_t themselves, bit for bit.
class TemporalNoise {
 public:
  explicit TemporalNoise(double rho = 0.0) { set_rho(rho); }
  void set_rho(double rho) {
    rho_ = static_cast<float>(rho);
    inv_norm_ = static_cast<float>(1.0 / std::sqrt(1.0 + rho * rho));
  }
  double rho() const { return rho_; }
  /// Starts a new sequence for every entry (call at every episode start).
  void reset() { std::fill(prev_.begin(), prev_.end(), 0.0f); }
  /// The next draw of entry k.
  float next(std::mt19937_64& rng, std::size_t k) {
    const float e = standard_normal(rng);
    if (rho_ == 0.0f) return e;
    if (k >= prev_.size()) prev_.resize(k + 1, 0.0f);
    const float z = (e - rho_ * prev_[k]) * inv_norm_;
    prev_[k] = e;
    return z;
  }

 private:
  float rho_ = 0.0f, inv_norm_ = 1.0f;
  std::vector<float> prev_;
};

}  // namespace cavg::nn

// Named trainable parameters (value + gradient matrices) of one network or a group of networks.
#pragma once

#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "cavg/nn/types.hpp"

namespace cavg::nn {

/// One trainable tensor. `grad` has the shape of `value`; backward passes ADD into it.
struct Param {
  std::string name;
  Mat value;
  Mat grad;
};

/// Owns the parameters; references returned by add()/get() stay valid for the store's lifetime
/// (parameters are heap-allocated individually). Order of insertion is the canonical order used by
/// checkpoints, the fingerprint and Adam.
class ParamStore {
 public:
  ParamStore() = default;
  ParamStore(const ParamStore&) = delete;
  ParamStore& operator=(const ParamStore&) = delete;

  /// Adds a zero-initialised (rows x cols) parameter. Throws std::invalid_argument on a duplicate
  /// name or a non-positive shape.
  Param& add(const std::string& name, int rows, int cols);
  /// The parameter called `name`; throws std::out_of_range when there is none.
  Param& get(const std::string& name);
  const Param& get(const std::string& name) const;
  bool contains(const std::string& name) const;
  /// The parameter of this store with the name and shape of `p` (a parameter of another store
  /// with the same layout); std::invalid_argument when it is missing or shaped differently. Used
  /// by the layers' bind_params().
  Param& same_as(const Param& p);

  std::size_t size() const { return params_.size(); }
  Param& at(std::size_t i) { return *params_[i]; }
  const Param& at(std::size_t i) const { return *params_[i]; }
  /// Total number of scalars over all parameters.
  std::int64_t num_values() const;
  /// "name:rowsxcols;" for every parameter, in order (input of the architecture fingerprint).
  std::string layout() const;

  /// Sets every gradient to zero.
  void zero_grad();
  /// Global L2 norm of all gradients (accumulated in double).
  double grad_norm() const;
  /// Scales all gradients by max_norm / norm when the global norm exceeds max_norm (> 0).
  /// Returns the norm before clipping.
  double clip_grad_norm(double max_norm);

  /// Copies all values from `src`, which must have the same layout (std::invalid_argument if not).
  void copy_values_from(const ParamStore& src);
  /// value = (1 - tau) * value + tau * src.value for every parameter (Polyak / target networks);
  /// same layout required.
  void lerp_values_from(const ParamStore& src, float tau);
  /// Appends all gradients to `out` in canonical order (e.g. for an MPI all-reduce) / reads them
  /// back from `in` (size must equal num_values()).
  void pack_grads(std::vector<float>& out) const;
  void unpack_grads(const std::vector<float>& in);

 private:
  void check_same_layout(const ParamStore& src) const;
  std::vector<std::unique_ptr<Param>> params_;
};

/// Deterministic uniform float in [0, 1) from a 64-bit engine (24 random bits; portable across
/// standard libraries, unlike std::uniform_real_distribution).
float uniform01(std::mt19937_64& rng);
/// Fills `m` with U(-bound, bound) draws, column-major order.
void fill_uniform(Mat& m, float bound, std::mt19937_64& rng);
/// Standard normal draw (Box-Muller over uniform01; portable).
float standard_normal(std::mt19937_64& rng);

}  // namespace cavg::nn

// The exploration part of the off-policy methods (cavg/rl/offpolicy/ddpg.hpp).
#include <algorithm>
#include <memory>

#include "cavg/nn/noise.hpp"
#include "cavg/rl/offpolicy/ddpg.hpp"

namespace cavg::rl {

namespace {

// u_i <- clip(u_i + std * n_i, -1, 1), n the unit temporal noise, one stream per slot.
class GaussianExploration final : public Exploration {
 public:
  explicit GaussianExploration(const TrainConfig& train)
      : std_(static_cast<float>(train.off_policy.exploration_std)),
        noise_(train.noise_anticorrelation) {}
  void reset() override { noise_.reset(); }
  void perturb(Eigen::VectorXf& u, std::mt19937_64& rng) override {
    for (Eigen::Index i = 0; i < u.size(); ++i)
      u(i) = std::clamp(u(i) + std_ * noise_.next(rng, static_cast<std::size_t>(i)), -1.0f, 1.0f);
  }

 private:
  float std_;
  nn::TemporalNoise noise_;
};

}  // namespace

std::unique_ptr<Exploration> make_gaussian_exploration(const TrainConfig& train) {
  return std::make_unique<GaussianExploration>(train);
}

}  // namespace cavg::rl

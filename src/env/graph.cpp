#include "cavg/env/graph.hpp"

#include <algorithm>
#include <cmath>

namespace cavg::env {

GraphParams GraphParams::from(const GraphConfig& g, double target_speed_mps) {
  GraphParams p;
  p.scan_scale_m = g.scan_scale_m;
  p.max_neighbors = g.max_neighbors;
  p.mode = g.adjacency;
  p.length_scale_m = g.length_scale_m;
  p.amplitude = g.amplitude;
  p.target_speed_mps = target_speed_mps;
  return p;
}

double adjacency_weight(const GraphParams& p, double d_m, double v_i_mps, double v_j_mps) {
  const double k =
      p.amplitude * std::exp(-(d_m * d_m) / (2.0 * p.length_scale_m * p.length_scale_m));
  const double s = 1.0 + std::abs(v_j_mps - v_i_mps) / p.target_speed_mps;
  switch (p.mode) {
    case AdjacencyMode::kPosition:
      return k;
    case AdjacencyMode::kVelocity:
      return s;
    case AdjacencyMode::kBoth:
    default:
      return k * s;
  }
}

GraphBuilder::GraphBuilder(int max_agents) { cand_.reserve(static_cast<size_t>(max_agents)); }

void GraphBuilder::build(const GraphParams& p, const Eigen::Ref<const Eigen::VectorXf>& alive,
                         const Eigen::Ref<const Eigen::VectorXd>& x_m,
                         const Eigen::Ref<const Eigen::VectorXd>& y_m,
                         const Eigen::Ref<const Eigen::VectorXd>& speed_mps, RowMatXi& nbr_idx,
                         RowMatXf& nbr_w) {
  const int n = static_cast<int>(alive.size());
  const int cols = static_cast<int>(nbr_idx.cols());
  const int m = std::min(p.max_neighbors, cols - 1);
  const double sc2 = p.scan_scale_m * p.scan_scale_m;
  nbr_idx.setConstant(-1);
  nbr_w.setZero();
  for (int i = 0; i < n; ++i) {
    if (alive[i] <= 0.5f) continue;
    nbr_idx(i, 0) = i;
    nbr_w(i, 0) = static_cast<float>(p.amplitude);
    cand_.clear();
    for (int j = 0; j < n; ++j) {
      if (j == i || alive[j] <= 0.5f) continue;
      const double dx = x_m[j] - x_m[i], dy = y_m[j] - y_m[i];
      const double d2 = dx * dx + dy * dy;
      if (d2 > sc2) continue;
      cand_.push_back({j, adjacency_weight(p, std::sqrt(d2), speed_mps[i], speed_mps[j]), d2});
    }
    const int take = std::min(m, static_cast<int>(cand_.size()));
    std::partial_sort(cand_.begin(), cand_.begin() + take, cand_.end(),
                      [](const Candidate& a, const Candidate& b) {
                        if (a.w != b.w) return a.w > b.w;
                        if (a.d2 != b.d2) return a.d2 < b.d2;
                        return a.j < b.j;
                      });
    for (int k = 0; k < take; ++k) {
      nbr_idx(i, k + 1) = cand_[k].j;
      nbr_w(i, k + 1) = static_cast<float>(cand_[k].w);
    }
  }
}

}  // namespace cavg::env

// The connected automated vehicle graph (method.md section 2): neighbour sets by Euclidean distance
// within the scan scale, at most max_neighbors ranked by the adjacency weight M(i,j), self in
// column 0. Pure functions on agent-slot arrays; no SUMO.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "cavg/common/config.hpp"
#include "cavg/env/multi_agent_env.hpp"

namespace cavg::env {

struct GraphParams {
  double scan_scale_m = 40.0;   ///< SC
  int max_neighbors = 6;        ///< m
  AdjacencyMode mode = AdjacencyMode::kBoth;
  double length_scale_m = 4.0;  ///< sigma
  double amplitude = 1.0;       ///< A
  double target_speed_mps = 30.0 / 3.6;  ///< v_T of the speed term
  static GraphParams from(const GraphConfig& g, double target_speed_mps);
};

/// M(i,j) for j != i at Euclidean distance `d_m`, speeds v_i, v_j (m/s):
/// K = A exp(-d^2 / (2 sigma^2)), S = 1 + |v_j - v_i| / v_T; both: K*S, position: K, velocity: S.
/// (The caller applies the scan-scale cut; the self loop is A.)
double adjacency_weight(const GraphParams& p, double d_m, double v_i_mps, double v_j_mps);

/// Builds nbr_idx / nbr_w in place for all slots. Inputs are per agent slot (length max_agents):
/// alive (1 = present), x_m, y_m, speed_mps. For every alive slot i: nbr_idx(i,0) = i with weight A,
/// then the alive j != i with |p_j - p_i| <= SC, the max_neighbors largest M(i,j) in decreasing
/// order (ties: nearer first, then lower slot); remaining columns -1 / 0. Dead rows are all -1 / 0.
/// The outputs must already have shape (max_agents x (max_neighbors + 1)). Allocates nothing after
/// construction.
class GraphBuilder {
 public:
  explicit GraphBuilder(int max_agents);
  void build(const GraphParams& p, const Eigen::Ref<const Eigen::VectorXf>& alive,
             const Eigen::Ref<const Eigen::VectorXd>& x_m,
             const Eigen::Ref<const Eigen::VectorXd>& y_m,
             const Eigen::Ref<const Eigen::VectorXd>& speed_mps, RowMatXi& nbr_idx,
             RowMatXf& nbr_w);

 private:
  struct Candidate {
    int j;
    double w;
    double d2;
  };
  std::vector<Candidate> cand_;  ///< scratch, capacity max_agents
};

}  // namespace cavg::env

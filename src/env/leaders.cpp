// Leader search of SumoMultiAgentEnv: each vehicle's leader and bumper gap, by the order along
// the lap on the ring and by the simulator's leader query elsewhere.
#include <algorithm>
#include <cmath>

#include "env/sumo_env_impl.hpp"

namespace cavg::env {

namespace {

constexpr double kLeaderRangeM = 2000.0;
/// Below this (m) a leader distance is no distance: a real one is negative only by an overlap of
/// some vehicle lengths.
constexpr double kNoDistanceM = -1e9;

/// The simulator's leader distance `d` of a found leader, made a distance. SUMO's getLeader
/// reports a leader on a conflicting path inside a junction (a foe the ego must let pass) at
/// -DBL_MAX, its internal "brake now" marker: that leader is taken at distance 0 (bumper gap =
/// the ego's minGap). Unchanged otherwise.
double leader_distance(double d) { return d > kNoDistanceM && std::isfinite(d) ? d : 0.0; }

}  // namespace

void SumoMultiAgentEnv::Impl::find_leaders() {
  if (facts_->lookahead_m > 0.0) {
    // Along the vehicle's route, across junctions, up to the look-ahead (SUMO may report a
    // leader beyond it, within its braking distance: none then).
    const double range = facts_->lookahead_m;
    for (const int r : active_) {
      Veh& h = vehs_[r];
      const double d = leader_distance(sim_->leader(ids_[r], range, str_buf_));
      h.leader = str_buf_.empty() ? -1 : index_.find(ids_, str_buf_);
      if (h.leader >= 0 && d + h.min_gap_m > range) h.leader = -1;
      h.gap = h.leader >= 0 ? d + h.min_gap_m : range;
    }
    return;
  }
  if (!net_->ordered_loop) {
    for (const int r : active_) {
      Veh& h = vehs_[r];
      const double d = leader_distance(sim_->leader(ids_[r], kLeaderRangeM, str_buf_));
      h.leader = str_buf_.empty() ? -1 : index_.find(ids_, str_buf_);
      h.gap = h.leader >= 0 ? d + h.min_gap_m : net_->layout.total_length_m;
    }
    return;
  }
  // Sorted by position along the lap; each vehicle's leader is the next one (wrapping round).
  const double L = net_->layout.total_length_m;
  order_.clear();
  for (const int r : active_) {
    const Veh& h = vehs_[r];
    order_.emplace_back(net_->edges[net_->lanes[h.lane_ref].edge].offset_m + h.lane_pos, r);
  }
  std::sort(order_.begin(), order_.end());
  const size_t n = order_.size();
  for (size_t k = 0; k < n; ++k) {
    Veh& h = vehs_[order_[k].second];
    h.leader = -1;
    h.gap = L;
    if (n < 2) continue;
    const size_t kl = k + 1 < n ? k + 1 : 0;
    const double d = order_[kl].first - order_[k].first + (kl == 0 ? L : 0.0);
    const double gap = d - vehs_[order_[kl].second].length_m;
    if (gap - h.min_gap_m > kLeaderRangeM) continue;
    h.leader = order_[kl].second;
    h.gap = gap;
  }
}

}  // namespace cavg::env

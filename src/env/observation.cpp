// The observation/reward writer of SumoMultiAgentEnv: the vehicle records, the agents'
// observations (method.md section 3), the step information, the adjacency and the reward.
#include <algorithm>
#include <cmath>

#include "env/sumo_env_impl.hpp"

namespace cavg::env {

namespace {

constexpr double kMovingSpeedMps = 0.1;  ///< "moves" for the time-headway statistics

}  // namespace

const std::vector<VehicleRecord>& SumoMultiAgentEnv::Impl::vehicles() const {
  if (records_xy_stamp_ != output_stamp_) {
    int n = 0;
    for (const int r : active_) {
      const Veh& h = vehs_[r];
      VehicleRecord& rec = records_[n++];
      if (h.xy_stamp == output_stamp_) {
        rec.x_m = h.x;
        rec.y_m = h.y;
      } else {
        sim_->position_xy(ids_[r], rec.x_m, rec.y_m);
      }
    }
    records_xy_stamp_ = output_stamp_;
  }
  return records_;
}

void SumoMultiAgentEnv::Impl::write_records(StepInfo& info) {
  double speed_sum = 0.0;
  int cavs = 0;
  int n = 0;
  for (const int r : active_) {
    const Veh& h = vehs_[r];
    speed_sum += h.v;
    cavs += h.cav ? 1 : 0;
    VehicleRecord& rec = records_[n++];
    rec.id = ids_[r];
    rec.cav = h.cav;
    const scenario::LaneInfo& li = net_->lanes[h.lane_ref];
    const scenario::EdgeInfo& e = net_->edges[li.edge];
    rec.edge = e.id;
    rec.lane = li.lane;
    rec.position_m = e.offset_m + h.lane_pos;
    rec.speed_mps = h.v;
    rec.accel_mps2 = h.is_new ? 0.0 : (h.v - h.v_prev) / (dt_s_ * cfg_.env.sims_per_step);
  }
  for (const int r : active_) vehs_[r].is_new = false;
  info.vehicles = n;
  info.cavs = cavs;
  info.mean_speed_mps = n > 0 ? speed_sum / n : 0.0;
}

// Features 6..9: the nearest leading and following CAV along the leader chain.
void SumoMultiAgentEnv::Impl::write_cav_relative(int r, double L, Eigen::Ref<Eigen::RowVectorXf> o) {
  const Veh& h = vehs_[r];
  double dist = h.gap;
  int k = h.leader;
  int guard = 0;
  while (k >= 0 && k != r && !vehs_[k].cav && guard++ < capacity_) {
    dist += vehs_[k].length_m + vehs_[k].gap;
    k = vehs_[k].leader;
  }
  const bool lead_ok = k >= 0 && k != r && vehs_[k].cav;
  o[6] = static_cast<float>(((lead_ok ? vehs_[k].v : v_max_) - h.v) / v_max_);
  o[7] = static_cast<float>((lead_ok ? std::min(dist, L) : L) / L);
  dist = h.follower_gap;
  k = h.follower;
  guard = 0;
  while (k >= 0 && k != r && !vehs_[k].cav && guard++ < capacity_) {
    dist += vehs_[k].length_m + vehs_[k].follower_gap;
    k = vehs_[k].follower;
  }
  const bool follow_ok = k >= 0 && k != r && vehs_[k].cav;
  o[8] = static_cast<float>((h.v - (follow_ok ? vehs_[k].v : 0.0)) / v_max_);
  o[9] = static_cast<float>((follow_ok ? std::min(dist, L) : L) / L);
}

// Slot s (record r): its observation row, its graph inputs and its share of the statistics.
void SumoMultiAgentEnv::Impl::write_agent(int s, int r, double L, AgentStats& st) {
  Veh& h = vehs_[r];
  sim_->position_xy(ids_[r], h.x, h.y);
  h.xy_stamp = output_stamp_;
  out_.alive[s] = 1.0f;
  const scenario::LaneInfo& li = net_->lanes[h.lane_ref];
  // A user's network: x / L is the fraction of its route driven (L = the look-ahead for gaps).
  const double x =
      facts_->lookahead_m > 0.0
          ? L * std::clamp(sim_->distance_m(ids_[r]) / std::max(h.route_length_m, 1.0), 0.0, 1.0)
          : net_->edges[li.edge].offset_m + h.lane_pos;
  const double v_lead = h.leader >= 0 ? vehs_[h.leader].v : v_max_;
  const double v_follow = h.follower >= 0 ? vehs_[h.follower].v : 0.0;
  const double gap_follow = h.follower >= 0 ? h.follower_gap : L;
  auto o = out_.obs.row(s);
  o[0] = static_cast<float>(x / L);
  o[1] = static_cast<float>(h.v / v_max_);
  o[2] = static_cast<float>((v_lead - h.v) / v_max_);
  o[3] = static_cast<float>(h.gap / L);
  o[4] = static_cast<float>((h.v - v_follow) / v_max_);
  o[5] = static_cast<float>(gap_follow / L);
  if (dims_.obs_dim == 10) write_cav_relative(r, L, o);
  slot_x_[s] = h.x;
  slot_y_[s] = h.y;
  slot_v_[s] = h.v;
  if (h.commanded) {
    st.a_sum += std::abs(h.a_cmd);
    ++st.a_n;
  }
  if (h.leader >= 0 && h.v > kMovingSpeedMps) {
    const double th = h.gap / h.v;
    st.h_min = st.h_n == 0 ? th : std::min(st.h_min, th);
    st.h_sum += th;
    ++st.h_n;
  }
}

void SumoMultiAgentEnv::Impl::write_output() {
  ++output_stamp_;
  StepInfo& info = out_.info;
  info = StepInfo{};
  const double L = net_->layout.total_length_m > 0.0 ? net_->layout.total_length_m : 1.0;
  write_records(info);
  info.collisions = collisions_step_;
  info.arrived = arrived_step_;
  info.arrived_travel_s = arrived_travel_s_;
  info.teleports = teleports_step_;
  if (!net_->spec.closed) info.waiting = sim_->pending_number();
  info.time_s = sim_->time_s();

  // Agents.
  out_.obs.setZero();
  out_.alive.setZero();
  AgentStats st;
  for (int s = 0; s < dims_.max_agents; ++s) {
    if (slot_rec_[s] >= 0) write_agent(s, slot_rec_[s], L, st);
    out_.terminated[s] = slot_left_[s] ? 1.0f : 0.0f;
    out_.agent_uid[s] = slot_uid_[s];
    slot_left_[s] = 0;
  }
  info.cav_accel_abs_mps2 = st.a_n > 0 ? st.a_sum / st.a_n : 0.0;
  info.mean_time_headway_s = st.h_n > 0 ? st.h_sum / st.h_n : 0.0;
  info.min_time_headway_s = st.h_min;

  // Centralised observation: obs flattened row-major, then the mask.
  const int a = dims_.max_agents, d = dims_.obs_dim;
  out_.central_obs.leftCols(a * d) = Eigen::Map<const Eigen::RowVectorXf>(out_.obs.data(), a * d);
  out_.central_obs.rightCols(a) = out_.alive.transpose();

  graph_.build(graph_params_, out_.alive, slot_x_, slot_y_, slot_v_, out_.nbr_idx, out_.nbr_w);

  // v_bar: on an open network the waiting vehicles may count at 0 m/s (closed ones refuse it).
  const double v_bar =
      reward_params_.waiting_at_zero ? speed_with_waiting_mps(info) : info.mean_speed_mps;
  const double r = reward_params_.merge
                       ? merge_reward(reward_params_, v_bar, info.mean_time_headway_s, st.h_n > 0)
                       : closed_reward(reward_params_, v_bar, info.cav_accel_abs_mps2);
  out_.reward = static_cast<float>(r);
}

}  // namespace cavg::env

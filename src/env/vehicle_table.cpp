// The vehicle table of SumoMultiAgentEnv: records of the vehicles entering and leaving, the state
// read from the simulator once per SUMO step, and the agent slots of the CAVs.
#include <algorithm>
#include <cmath>

#include "cavg/common/error.hpp"
#include "env/sumo_env_impl.hpp"

namespace cavg::env {

void SumoMultiAgentEnv::Impl::clear_vehicles() {
  active_.clear();
  free_.clear();
  for (int r = capacity_ - 1; r >= 0; --r) free_.push_back(r);
  index_.clear();
  std::fill(slot_rec_.begin(), slot_rec_.end(), -1);
  next_slot_ = 0;
  arrived_total_ = 0;
}

void SumoMultiAgentEnv::Impl::register_departed() {
  sim_->departed_ids(departed_buf_);
  for (const std::string& id : departed_buf_) {
    if (free_.empty())
      throw RuntimeError("vehicle table full (" + std::to_string(capacity_) + " vehicles)");
    const int r = free_.back();
    free_.pop_back();
    ids_[r] = id;
    vehs_[r] = Veh{};
    Veh& h = vehs_[r];
    sim_->type_id(id, type_buf_);
    h.cav = type_buf_ == "cav";
    h.min_gap_m = sim_->type_min_gap_m(type_buf_);
    auto len = net_->type_length_m.find(type_buf_);
    h.length_m = len != net_->type_length_m.end() ? len->second : 5.0;
    sim_->set_speed_mode(id, facts_->human_speed_mode);
    h.speed_mode = facts_->human_speed_mode;
    if (h.cav && facts_->multi_lane) sim_->set_lane_change_mode(id, 512);
    index_.insert(ids_, r);
    active_.push_back(r);
  }
}

void SumoMultiAgentEnv::Impl::remove_arrived() {
  if (sim_->arrived_number() == 0) return;
  sim_->arrived_ids(arrived_buf_);
  for (const std::string& id : arrived_buf_) {
    const int r = index_.find(ids_, id);
    if (r < 0) continue;
    index_.erase(ids_, id);
    Veh& h = vehs_[r];
    if (h.slot >= 0) slot_rec_[h.slot] = -1;
    h.slot = -1;
    active_.erase(std::find(active_.begin(), active_.end(), r));
    free_.push_back(r);
    ++arrived_step_;
    ++arrived_total_;
  }
}

void SumoMultiAgentEnv::Impl::read_state() {
  for (const int r : active_) {
    Veh& h = vehs_[r];
    const std::string& id = ids_[r];
    const double old_pos = h.lane_pos;
    h.v_prev = h.v;
    h.v = sim_->speed_mps(id);
    if (h.sumo_driven) {
      // The acceleration statistics of a vehicle SUMO drives are of its realised acceleration.
      h.a_cmd = (h.v - h.v_prev) / dt_s_;
      h.commanded = true;
    }
    h.lane_pos = sim_->lane_position_m(id);
    // Single-lane edges: still on the lane iff the position advanced by exactly v_new * dt (a
    // lane change shifts it by at least the shortest lane length, 0.1 m).
    constexpr double kSameLaneTolM = 1e-6;
    if (net_->single_lane_edges && h.lane_ref >= 0 &&
        std::abs(h.lane_pos - (old_pos + h.v * dt_s_)) <= kSameLaneTolM)
      continue;
    std::string& lane = lane_buf_[r];
    sim_->lane_id(id, str_buf_);
    if (h.lane_ref < 0 || str_buf_ != lane) {
      lane.swap(str_buf_);
      auto li = net_->lane_index.find(lane);
      if (li == net_->lane_index.end())
        throw SumoError("lane '" + lane + "' is not in the network layout", sim_->time_s(), id);
      h.lane_ref = li->second;
    }
  }
  for (const int r : active_) {
    Veh& h = vehs_[r];
    h.follower = -1;
    h.follower_gap = 0.0;
  }
  find_leaders();
  for (const int r : active_) {
    const Veh& h = vehs_[r];
    if (h.leader < 0) continue;
    Veh& l = vehs_[h.leader];
    if (l.follower < 0 || h.gap < l.follower_gap) {
      l.follower = r;
      l.follower_gap = h.gap;
    }
  }
  if (net_->spec.closed) {
    // Continuous router: on the last edge of its route a vehicle gets the loop route of its edge.
    for (const int r : active_) {
      Veh& h = vehs_[r];
      const scenario::LaneInfo& li = net_->lanes[h.lane_ref];
      if (li.internal) continue;
      if (h.route_last_edge >= 0 && li.edge != h.route_last_edge) continue;
      const scenario::EdgeInfo& e = net_->edges[li.edge];
      if (e.loop_route < 0) continue;
      sim_->set_route_id(ids_[r], net_->loop_route_ids[e.loop_route]);
      h.route_last_edge = e.loop_last_edge;
    }
  }
}

void SumoMultiAgentEnv::Impl::assign_new_slots() {
  if (next_slot_ >= dims_.max_agents) return;
  for (const int r : active_) {
    Veh& h = vehs_[r];
    if (!h.cav || h.slot >= 0 || h.slot_denied) continue;
    if (next_slot_ >= dims_.max_agents) {
      h.slot_denied = true;
      continue;
    }
    h.slot = next_slot_++;
    slot_rec_[h.slot] = r;
  }
}

}  // namespace cavg::env

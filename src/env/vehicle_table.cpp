// The vehicle table of SumoMultiAgentEnv: records of the vehicles entering and leaving, the state
// read from the simulator once per SUMO step, and the agent slots of the CAVs.
#include <algorithm>
#include <cmath>

#include "cavg/common/error.hpp"
#include "cavg/common/hash.hpp"
#include "env/sumo_env_impl.hpp"

namespace cavg::env {

void SumoMultiAgentEnv::Impl::clear_vehicles() {
  active_.clear();
  free_.clear();
  for (int r = capacity_ - 1; r >= 0; --r) free_.push_back(r);
  index_.clear();
  std::fill(slot_rec_.begin(), slot_rec_.end(), -1);
  std::fill(slot_uid_.begin(), slot_uid_.end(), -1);
  std::fill(slot_left_.begin(), slot_left_.end(), 0);
  next_slot_ = 0;
  vacated_slots_ = 0;
  next_uid_ = 0;
  arrived_total_ = 0;
}

void SumoMultiAgentEnv::Impl::register_departed() {
  sim_->departed_ids(departed_buf_);
  register_ids(departed_buf_);
}

void SumoMultiAgentEnv::Impl::register_ids(const std::vector<std::string>& ids) {
  for (const std::string& id : ids) {
    if (free_.empty())
      throw RuntimeError("vehicle table full (" + std::to_string(capacity_) + " vehicles)");
    const int r = free_.back();
    free_.pop_back();
    ids_[r] = id;
    vehs_[r] = Veh{};
    Veh& h = vehs_[r];
    h.depart_s = sim_->time_s();
    sim_->type_id(id, type_buf_);
    h.cav = is_cav(type_buf_, id);
    h.min_gap_m = sim_->type_min_gap_m(type_buf_);
    auto len = net_->type_length_m.find(type_buf_);
    h.length_m = len != net_->type_length_m.end() ? len->second : 5.0;
    sim_->set_speed_mode(id, facts_->human_speed_mode);
    h.speed_mode = facts_->human_speed_mode;
    if (h.cav && facts_->multi_lane && !facts_->cavs_change_lanes)
      sim_->set_lane_change_mode(id, 512);
    if (facts_->lookahead_m > 0.0) user_network_record(id, h);
    index_.insert(ids_, r);
    active_.push_back(r);
  }
}

// A user's network: the length of the vehicle's route (for x / L) and, back from a teleport, its
// first departure.
void SumoMultiAgentEnv::Impl::user_network_record(const std::string& id, Veh& h) {
  sim_->route_edges(id, route_buf_);
  for (const std::string& e : route_buf_) {
    auto len = net_->layout.edge_length_m.find(e);
    if (len != net_->layout.edge_length_m.end()) h.route_length_m += len->second;
  }
  auto t = teleport_depart_s_.find(id);
  if (t != teleport_depart_s_.end()) {
    h.depart_s = t->second;
    teleport_depart_s_.erase(t);
  }
}

bool SumoMultiAgentEnv::Impl::is_cav(const std::string& type, const std::string& id) const {
  const auto& cav = net_->cav_types;
  if (std::find(cav.begin(), cav.end(), type) != cav.end()) return true;
  const auto& drawn = net_->drawn_cav_types;
  if (drawn.empty() || std::find(drawn.begin(), drawn.end(), type) == drawn.end()) return false;
  // A uniform draw in [0, 1) from the episode seed and the id: insertion order cannot change it.
  std::uint64_t z = fnv1a64(id, episode_seed_ ^ 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * 0x1.0p-53 < cfg_.traffic.penetration;
}

void SumoMultiAgentEnv::Impl::handle_teleports() {
  if (sim_->starting_teleport_number() > 0) {
    sim_->starting_teleport_ids(arrived_buf_);
    for (const std::string& id : arrived_buf_) {
      const int r = index_.find(ids_, id);
      if (r < 0) continue;
      teleport_depart_s_[id] = vehs_[r].depart_s;
      remove_record(r);
      ++teleports_step_;
    }
  }
  sim_->ending_teleport_ids(departed_buf_);
  if (!departed_buf_.empty()) register_ids(departed_buf_);
}

void SumoMultiAgentEnv::Impl::remove_arrived() {
  if (sim_->arrived_number() == 0) return;
  sim_->arrived_ids(arrived_buf_);
  for (const std::string& id : arrived_buf_) {
    const int r = index_.find(ids_, id);
    if (r < 0) {
      if (!teleport_depart_s_.empty()) teleport_depart_s_.erase(id);  // a teleport's end
      continue;
    }
    arrived_travel_s_ += sim_->time_s() - vehs_[r].depart_s;
    ++arrived_step_;
    ++arrived_total_;
    remove_record(r);
  }
}

// Drops record r; a CAV's slot gets its terminal step: the output of this decision step shows it
// dead with terminated set, and it takes a new CAV from the next decision step on.
void SumoMultiAgentEnv::Impl::remove_record(int r) {
  index_.erase(ids_, ids_[r]);
  Veh& h = vehs_[r];
  if (h.slot >= 0) {
    slot_rec_[h.slot] = -1;
    slot_uid_[h.slot] = -1;
    slot_left_[h.slot] = 1;
    slot_free_from_[h.slot] = out_.step + 1;
    ++vacated_slots_;
  }
  h.slot = -1;
  active_.erase(std::find(active_.begin(), active_.end(), r));
  free_.push_back(r);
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

// A CAV without a slot takes the lowest slot never used in this episode; once every slot has been
// used, a slot vacated before the current decision step (so that at least one output shows it
// dead between two occupants). A CAV that finds none drives as a human until one frees.
void SumoMultiAgentEnv::Impl::assign_new_slots() {
  if (next_slot_ >= dims_.max_agents && vacated_slots_ == 0) return;
  int reuse_from = 0;  // vacated slots below it are taken or not free yet
  for (const int r : active_) {
    Veh& h = vehs_[r];
    if (!h.cav || h.slot >= 0) continue;
    int slot = -1;
    if (next_slot_ < dims_.max_agents) {
      slot = next_slot_++;
    } else {
      while (reuse_from < dims_.max_agents &&
             (slot_rec_[reuse_from] >= 0 || slot_free_from_[reuse_from] > out_.step))
        ++reuse_from;
      if (reuse_from < dims_.max_agents) {
        slot = reuse_from;
        --vacated_slots_;
      }
    }
    if (slot < 0) {
      h.slot_denied = true;
      if (vacated_slots_ == 0) return;
      continue;
    }
    h.slot = slot;
    slot_rec_[slot] = r;
    slot_uid_[slot] = next_uid_++;
  }
}

}  // namespace cavg::env

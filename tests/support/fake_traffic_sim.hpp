// A fake TrafficSim of a single-lane closed network (the ring), so that the env's bookkeeping can
// be tested without SUMO running. Vehicles live on one lap of the network's layout (the lanes of
// lane index 0, laid end to end at their edges' offsets). Its physics is the part of SUMO the env
// relies on, and nothing else:
//  - add_vehicle() queues a vehicle; the next step() inserts every queued one at depart_pos on
//    lane 0 of its route's first edge with depart_speed, without moving anything (SUMO's
//    insertion step);
//  - a later step() gives every vehicle with a speed hold (set_speed >= 0) that speed, keeps the
//    speed of the others, and moves each by speed * step length along the lap;
//  - leader() is the next vehicle along the lap (gap = distance - its length - the ego's minGap);
//  - no collisions, no arrivals.
// Every speed command is recorded, for tests to check what the env commanded.
#pragma once

#include <cmath>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "cavg/scenario/scenario.hpp"
#include "cavg/sim/traffic_sim.hpp"

namespace cavg_test {

class FakeTrafficSim : public cavg::sim::TrafficSim {
 public:
  struct Vehicle {
    std::string id, type;
    double x = 0.0;  ///< along the lap (m)
    double v = 0.0;
    double hold = -1.0;  ///< speed hold in force, < 0 = none
    int speed_mode = -1;
    std::string route;
  };

  /// The lap of `layout`; routes and vehicle types (length, minGap) of `spec`.
  FakeTrafficSim(const cavg::scenario::ScenarioSpec& spec,
                 const cavg::scenario::NetworkLayout& layout)
      : total_m_(layout.total_length_m) {
    for (const auto& [lane, len] : layout.lane_length_m) {
      const std::string edge = lane.substr(0, lane.rfind('_'));
      if (lane.substr(lane.rfind('_') + 1) != "0") continue;
      lanes_.push_back({lane, edge, layout.edge_offset_m.at(edge), len});
    }
    for (const auto& r : spec.routes) route_first_edge_[r.id] = r.edges.front();
    for (const auto& t : spec.vtypes) {
      length_m_[t.id] = t.length_m;
      min_gap_m_[t.id] = t.min_gap_m;
    }
  }

  void start(const std::vector<std::string>& args) override {
    args_ = args;
    for (size_t i = 0; i + 1 < args.size(); ++i)
      if (args[i] == "--step-length") dt_s_ = std::stod(args[i + 1]);
    vehicles_.clear();
    queued_.clear();
    departed_.clear();
    time_s_ = 0.0;
    running_ = true;
  }
  void close() override { running_ = false; }
  bool running() const override { return running_; }
  void step() override {
    departed_.clear();
    if (!queued_.empty()) {
      for (Vehicle& q : queued_) {
        departed_.push_back(q.id);
        vehicles_.push_back(std::move(q));
      }
      queued_.clear();
    } else {
      for (Vehicle& v : vehicles_) {
        if (v.hold >= 0.0) v.v = v.hold;
        v.x = std::fmod(v.x + v.v * dt_s_, total_m_);
      }
    }
    time_s_ += dt_s_;
  }
  double time_s() const override { return time_s_; }
  const std::string& version() const override { return version_; }
  const std::vector<std::string>& args() const override { return args_; }

  void add_vehicle(const cavg::sim::VehicleInsert& in) override {
    Vehicle v;
    v.id = in.id;
    v.type = in.type_id;
    v.route = in.route_id;
    v.x = lane_on(route_first_edge_.at(in.route_id)).offset_m + std::stod(in.depart_pos);
    v.v = std::stod(in.depart_speed);
    queued_.push_back(std::move(v));
  }
  double speed_mps(const std::string& id) override { return get(id).v; }
  double lane_position_m(const std::string& id) override {
    const Vehicle& v = get(id);
    return v.x - lane_at(v.x).offset_m;
  }
  void lane_id(const std::string& id, std::string& out) override { out = lane_at(get(id).x).id; }
  void position_xy(const std::string& id, double& x_m, double& y_m) override {
    x_m = get(id).x;  // the lap unrolled onto the x axis
    y_m = 0.0;
  }
  double leader(const std::string& id, double range_m, std::string& leader_id) override {
    const Vehicle& ego = get(id);
    const Vehicle* best = nullptr;
    double best_d = 0.0;
    for (const Vehicle& o : vehicles_) {
      if (o.id == id) continue;
      const double d = std::fmod(o.x - ego.x + total_m_, total_m_);
      if (!best || d < best_d) best = &o, best_d = d;
    }
    leader_id.clear();
    if (!best) return -1.0;
    const double gap = best_d - length_m_.at(best->type) - min_gap_m_.at(ego.type);
    if (gap > range_m) return -1.0;
    leader_id = best->id;
    return gap;
  }
  void type_id(const std::string& id, std::string& out) override { out = get(id).type; }
  double type_min_gap_m(const std::string& type_id) override { return min_gap_m_.at(type_id); }
  void slow_down(const std::string& id, double speed_mps, double) override {
    get(id).hold = speed_mps;
  }
  void set_speed(const std::string& id, double speed_mps) override {
    get(id).hold = speed_mps;
    commands.emplace_back(id, speed_mps);
  }
  void set_speed_mode(const std::string& id, int mode) override { get(id).speed_mode = mode; }
  void set_lane_change_mode(const std::string&, int) override {}
  void set_route_id(const std::string& id, const std::string& route_id) override {
    get(id).route = route_id;
  }
  int colliding_number() override { return 0; }
  void departed_ids(std::vector<std::string>& out) override { out = departed_; }
  void arrived_ids(std::vector<std::string>& out) override { out.clear(); }
  int arrived_number() override { return 0; }
  int pending_number() override { return pending; }

  Vehicle& get(const std::string& id) {
    for (Vehicle& v : vehicles_)
      if (v.id == id) return v;
    throw std::runtime_error("FakeTrafficSim: no vehicle '" + id + "'");
  }
  double total_m() const { return total_m_; }

  /// (vehicle id, speed) of every set_speed call, in order.
  std::vector<std::pair<std::string, double>> commands;
  /// What pending_number() returns (the insertion backlog a test sets).
  int pending = 0;

 private:
  struct Lane {
    std::string id, edge;
    double offset_m = 0.0, length_m = 0.0;
  };
  const Lane& lane_on(const std::string& edge) const {
    for (const Lane& l : lanes_)
      if (l.edge == edge) return l;
    throw std::runtime_error("FakeTrafficSim: no lane on edge '" + edge + "'");
  }
  const Lane& lane_at(double x) const {
    for (const Lane& l : lanes_)
      if (x >= l.offset_m - 1e-9 && x < l.offset_m + l.length_m - 1e-9) return l;
    throw std::runtime_error("FakeTrafficSim: no lane at lap position " + std::to_string(x));
  }

  double total_m_;
  double dt_s_ = 0.1, time_s_ = 0.0;
  bool running_ = false;
  std::string version_ = "fake";
  std::vector<std::string> args_;
  std::vector<Lane> lanes_;
  std::map<std::string, std::string> route_first_edge_;
  std::map<std::string, double> length_m_, min_gap_m_;
  std::vector<Vehicle> vehicles_, queued_;
  std::vector<std::string> departed_;
};

}  // namespace cavg_test

#include "cavg/rl/onpolicy/rollout.hpp"

#include <string>

#include "cavg/common/error.hpp"

namespace cavg::rl {

void compute_gae(const GaeInputs& in, double gamma, double lambda, RowMatXf& advantages,
                 RowMatXf& returns) {
  const auto& rewards = in.rewards;
  const auto& values = in.values;
  const auto& next_values = in.next_values;
  const auto& mask = in.mask;
  const auto& cont = in.cont;
  const Eigen::Index t_len = values.rows(), units = values.cols();
  advantages.resize(t_len, units);
  returns.resize(t_len, units);
  for (Eigen::Index u = 0; u < units; ++u) {
    double g_next = 0.0;  // lambda-return of frame t+1 (valid when cont(t,u) = 1)
    for (Eigen::Index t = t_len - 1; t >= 0; --t) {
      if (mask(t, u) < 0.5f) {
        advantages(t, u) = returns(t, u) = 0.0f;
        g_next = 0.0;
        continue;
      }
      const double nv = next_values(t, u);
      double g;
      if (cont(t, u) > 0.5f && t + 1 < t_len) {
        g = rewards(t) + gamma * ((1.0 - lambda) * nv + lambda * g_next);
      } else {
        g = rewards(t) + gamma * nv;
      }
      returns(t, u) = static_cast<float>(g);
      advantages(t, u) = static_cast<float>(g - values(t, u));
      g_next = g;
    }
  }
}

RolloutBuffer::RolloutBuffer(const env::EnvDims& dims, int units_per_frame, int capacity_frames)
    : dims_(dims), units_(units_per_frame), capacity_(capacity_frames) {
  const int a = dims.max_agents, k = dims.neighbor_slots(), c = capacity_frames;
  obs_.setZero(static_cast<Eigen::Index>(c) * a, dims.obs_dim);
  nbr_idx_.setConstant(static_cast<Eigen::Index>(c) * a, k, -1);
  nbr_w_.setZero(static_cast<Eigen::Index>(c) * a, k);
  central_.setZero(c, dims.central_obs_dim());
  alive_.setZero(c, a);
  actions_.setZero(c, a);
  for (RowMatXf* m :
       {&log_prob_, &value_, &mask_, &next_value_, &next_mask_, &cont_, &adv_, &ret_}) {
    m->setZero(c, units_);
  }
  reward_.setZero(c);
  episode_end_.setZero(c);
}

int RolloutBuffer::add(const env::EnvOutput& out, const ActOutput& act,
                       const Eigen::Ref<const Eigen::VectorXf>& unit_mask) {
  if (frames_ >= capacity_) {
    throw RuntimeError("rollout buffer full (" + std::to_string(capacity_) + " frames)");
  }
  const int f = frames_++;
  const int a = dims_.max_agents;
  obs_.middleRows(static_cast<Eigen::Index>(f) * a, a) = out.obs;
  nbr_idx_.middleRows(static_cast<Eigen::Index>(f) * a, a) = out.nbr_idx;
  nbr_w_.middleRows(static_cast<Eigen::Index>(f) * a, a) = out.nbr_w;
  central_.row(f) = out.central_obs.row(0);
  alive_.row(f) = out.alive.transpose();
  actions_.row(f) = act.actions.transpose();
  log_prob_.row(f) = act.log_prob.transpose();
  value_.row(f).setZero();
  mask_.row(f) = unit_mask.transpose();
  next_value_.row(f).setZero();
  next_mask_.row(f).setZero();
  cont_.row(f).setZero();
  reward_(f) = 0.0f;
  episode_end_(f) = 1;
  return f;
}

void RolloutBuffer::set_outcome(int frame, float reward, bool episode_end,
                                const Eigen::Ref<const Eigen::VectorXf>& next_mask) {
  reward_(frame) = reward;
  episode_end_(frame) = episode_end ? 1 : 0;
  for (int u = 0; u < units_; ++u) {
    const bool next_alive = next_mask(u) > 0.5f;
    next_mask_(frame, u) = next_alive ? 1.0f : 0.0f;
    cont_(frame, u) = (mask_(frame, u) > 0.5f && next_alive && !episode_end) ? 1.0f : 0.0f;
  }
}

void RolloutBuffer::set_values(int frame, const Eigen::Ref<const Eigen::VectorXf>& value,
                               const Eigen::Ref<const Eigen::VectorXf>& next_value) {
  value_.row(frame) = value.transpose();
  for (int u = 0; u < units_; ++u) {
    // An agent absent at t+1 (it left the network) bootstraps from 0.
    next_value_(frame, u) = next_mask_(frame, u) > 0.5f ? next_value(u) : 0.0f;
  }
}

void RolloutBuffer::compute_advantages(double gamma, double lambda) {
  const int t = frames_;
  RowMatXf adv, ret;
  compute_gae({reward_.head(t), value_.topRows(t), next_value_.topRows(t), mask_.topRows(t),
               cont_.topRows(t)},
              gamma, lambda, adv, ret);
  adv_.topRows(t) = adv;
  ret_.topRows(t) = ret;
}

void RolloutBuffer::gather(const std::vector<int>& frame_ids, FrameBatch& batch) const {
  const int n = static_cast<int>(frame_ids.size()), a = dims_.max_agents;
  batch.resize(dims_, n);
  for (int j = 0; j < n; ++j) {
    const Eigen::Index f = frame_ids[j];
    const Eigen::Index src = f * a, dst = static_cast<Eigen::Index>(j) * a;
    if (f < 0) {  // padding: a frame without agents
      batch.obs.middleRows(dst, a).setZero();
      batch.central_obs.row(j).setZero();
      batch.alive.middleRows(dst, a).setZero();
      batch.actions.middleRows(dst, a).setZero();
      batch.nbr_idx.middleRows(dst, a).setConstant(-1);
      batch.nbr_w.middleRows(dst, a).setZero();
      continue;
    }
    batch.obs.middleRows(dst, a) = obs_.middleRows(src, a);
    batch.central_obs.row(j) = central_.row(f);
    const Eigen::VectorXf alive = alive_.row(f).transpose();
    batch.alive.middleRows(dst, a) = alive;
    batch.actions.middleRows(dst, a) = actions_.row(f).transpose();
    slots_to_rows(alive, nbr_idx_.middleRows(src, a), nbr_w_.middleRows(src, a),
                  static_cast<int>(dst), batch.nbr_idx.middleRows(dst, a),
                  batch.nbr_w.middleRows(dst, a));
  }
}

void RolloutBuffer::gather_units(const RowMatXf& src, const std::vector<int>& frame_ids,
                                 Eigen::VectorXf& out) const {
  const int n = static_cast<int>(frame_ids.size());
  out.resize(static_cast<Eigen::Index>(n) * units_);
  for (int j = 0; j < n; ++j) {
    if (frame_ids[j] < 0) {
      out.segment(static_cast<Eigen::Index>(j) * units_, units_).setZero();
    } else {
      out.segment(static_cast<Eigen::Index>(j) * units_, units_) =
          src.row(frame_ids[j]).transpose();
    }
  }
}

}  // namespace cavg::rl

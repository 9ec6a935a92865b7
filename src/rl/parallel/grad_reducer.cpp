#include "cavg/rl/parallel/grad_reducer.hpp"

#include <cstring>
#include <stdexcept>

#include "cavg/common/error.hpp"
#include "cavg/common/seeds.hpp"

namespace cavg::rl {

int average_gradients(GradientReducer& reducer, nn::ParamStore& params, std::vector<double>& stats,
                      bool participate) {
  // Layout of the reduced vector: [participating flag, stats..., gradients...].
  const std::size_t n_stats = stats.size();
  std::vector<double> buf(1 + n_stats + static_cast<std::size_t>(params.num_values()), 0.0);
  if (participate) {
    buf[0] = 1.0;
    std::copy(stats.begin(), stats.end(), buf.begin() + 1);
    std::size_t off = 1 + n_stats;
    for (std::size_t i = 0; i < params.size(); ++i) {
      const nn::Mat& g = params.at(i).grad;
      for (Eigen::Index j = 0; j < g.size(); ++j) buf[off + j] = g.data()[j];
      off += static_cast<std::size_t>(g.size());
    }
  }
  reducer.sum(buf);
  const int workers = static_cast<int>(buf[0] + 0.5);
  if (workers == 0) {
    params.zero_grad();
    std::fill(stats.begin(), stats.end(), 0.0);
    return 0;
  }
  const double inv = 1.0 / workers;
  for (std::size_t i = 0; i < n_stats; ++i)
    stats[i] = buf[1 + i] * inv;  // exact for one worker (x * 1.0)
  std::size_t off = 1 + n_stats;
  for (std::size_t i = 0; i < params.size(); ++i) {
    nn::Mat& g = params.at(i).grad;
    for (Eigen::Index j = 0; j < g.size(); ++j) {
      g.data()[j] = static_cast<float>(buf[off + j] * inv);
    }
    off += static_cast<std::size_t>(g.size());
  }
  return workers;
}

namespace {

void append_floats(std::string& out, const float* data, Eigen::Index n) {
  out.append(reinterpret_cast<const char*>(data), static_cast<std::size_t>(n) * sizeof(float));
}

void read_floats(const std::string& in, std::size_t& off, float* data, Eigen::Index n) {
  const std::size_t bytes = static_cast<std::size_t>(n) * sizeof(float);
  if (off + bytes > in.size()) throw std::invalid_argument("broadcast_parameters: short state");
  std::memcpy(data, in.data() + off, bytes);
  off += bytes;
}

}  // namespace

void broadcast_parameters(GradientReducer& reducer, nn::ParamStore& params, nn::Adam* adam) {
  if (reducer.size() == 1) return;
  std::string bytes;
  if (reducer.rank() == 0) {
    for (std::size_t i = 0; i < params.size(); ++i) {
      const nn::Mat& v = params.at(i).value;
      append_floats(bytes, v.data(), v.size());
    }
    if (adam) {
      const std::int64_t t = adam->step_count();
      bytes.append(reinterpret_cast<const char*>(&t), sizeof(t));
      for (const nn::Mat& m : adam->first_moments()) append_floats(bytes, m.data(), m.size());
      for (const nn::Mat& v : adam->second_moments()) append_floats(bytes, v.data(), v.size());
    }
  }
  reducer.broadcast(bytes);
  if (reducer.rank() == 0) return;
  std::size_t off = 0;
  for (std::size_t i = 0; i < params.size(); ++i) {
    nn::Mat& v = params.at(i).value;
    read_floats(bytes, off, v.data(), v.size());
  }
  if (adam) {
    std::int64_t t = 0;
    if (off + sizeof(t) > bytes.size())
      throw std::invalid_argument("broadcast_parameters: short state");
    std::memcpy(&t, bytes.data() + off, sizeof(t));
    off += sizeof(t);
    std::vector<nn::Mat> m, v;
    for (std::size_t i = 0; i < params.size(); ++i) {
      const nn::Mat& p = params.at(i).value;
      m.emplace_back(p.rows(), p.cols());
      read_floats(bytes, off, m.back().data(), m.back().size());
    }
    for (std::size_t i = 0; i < params.size(); ++i) {
      const nn::Mat& p = params.at(i).value;
      v.emplace_back(p.rows(), p.cols());
      read_floats(bytes, off, v.back().data(), v.back().size());
    }
    adam->set_state(t, std::move(m), std::move(v));
  }
  if (off != bytes.size()) throw std::invalid_argument("broadcast_parameters: layout mismatch");
}

std::uint64_t parameter_hash(const nn::ParamStore& params) {
  std::uint64_t h = mix64(static_cast<std::uint64_t>(params.num_values()));
  for (std::size_t i = 0; i < params.size(); ++i) {
    const nn::Mat& v = params.at(i).value;
    for (Eigen::Index j = 0; j < v.size(); ++j) {
      std::uint32_t bits = 0;
      std::memcpy(&bits, v.data() + j, sizeof(bits));
      h = mix64(h ^ bits);
    }
  }
  return h;
}

bool any_worker(GradientReducer& reducer, bool flag) {
  if (reducer.size() == 1) return flag;
  std::vector<double> v = {flag ? 1.0 : 0.0};
  reducer.sum(v);
  return v[0] > 0.0;
}

void require_identical_parameters(GradientReducer& reducer,
                                  const std::vector<const nn::ParamStore*>& stores,
                                  const std::string& where) {
  if (reducer.size() == 1) return;
  std::string mine;
  for (const nn::ParamStore* p : stores) {
    const std::uint64_t h = parameter_hash(*p);
    mine.append(reinterpret_cast<const char*>(&h), sizeof(h));
  }
  const std::vector<std::string> all = reducer.all_gather(mine);
  for (std::size_t r = 0; r < all.size(); ++r) {
    if (all[r] != mine) {
      throw RuntimeError(where + ": the workers' parameters differ after the gradient averaging "
                         "(worker " + std::to_string(r) + " against worker " +
                         std::to_string(reducer.rank()) + ")");
    }
  }
}

}  // namespace cavg::rl

#include "cavg/rl/offpolicy/replay.hpp"

#include <algorithm>
#include <cstring>
#include <stdexcept>

#include "cavg/common/error.hpp"

namespace cavg::rl {

namespace {

constexpr char kReplayMagic[8] = {'C', 'A', 'V', 'G', 'R', 'P', 'L', '1'};

template <typename T>
void put(std::string& s, T v) {
  s.append(reinterpret_cast<const char*>(&v), sizeof(T));
}

template <typename T>
T get(const std::string& s, std::size_t& pos, const std::string& where) {
  if (pos + sizeof(T) > s.size()) throw InputError(where + ": replay buffer image truncated");
  T v;
  std::memcpy(&v, s.data() + pos, sizeof(T));
  pos += sizeof(T);
  return v;
}

}  // namespace

ReplayBuffer::ReplayBuffer(int capacity, int max_agents, int obs_dim)
    : capacity_(capacity), max_agents_(max_agents), obs_dim_(obs_dim) {
  if (capacity < 1 || max_agents < 1 || obs_dim < 1) {
    throw std::invalid_argument("ReplayBuffer: capacity, max_agents and obs_dim must be >= 1");
  }
  record_floats_ = 2 * max_agents * obs_dim + 3 * max_agents + 2;
}

void ReplayBuffer::add(const Eigen::Ref<const env::RowMatXf>& obs,
                       const Eigen::Ref<const Eigen::VectorXf>& alive,
                       const Eigen::Ref<const Eigen::VectorXf>& actions, float reward,
                       const Eigen::Ref<const env::RowMatXf>& next_obs,
                       const Eigen::Ref<const Eigen::VectorXf>& next_alive, bool terminal) {
  const int a = max_agents_, d = obs_dim_;
  if (obs.rows() != a || obs.cols() != d || next_obs.rows() != a || next_obs.cols() != d ||
      alive.size() != a || next_alive.size() != a || actions.size() != a) {
    throw std::invalid_argument("ReplayBuffer::add: shapes do not match the buffer");
  }
  if (size_ < capacity_) {
    const std::size_t need = static_cast<std::size_t>(size_ + 1) * record_floats_;
    if (need > data_.capacity()) {  // geometric growth, never beyond the full ring
      const std::size_t full = static_cast<std::size_t>(capacity_) * record_floats_;
      data_.reserve(std::min(full, std::max(need, 2 * data_.capacity())));
    }
    data_.resize(need);
  }
  float* r = data_.data() + static_cast<std::size_t>(next_) * record_floats_;
  float* p = r;
  for (int i = 0; i < a; ++i) {
    const bool on = alive(i) >= 0.5f;
    for (int k = 0; k < d; ++k) *p++ = on ? obs(i, k) : 0.0f;
  }
  for (int i = 0; i < a; ++i) *p++ = alive(i) >= 0.5f ? 1.0f : 0.0f;
  for (int i = 0; i < a; ++i) *p++ = alive(i) >= 0.5f ? actions(i) : 0.0f;
  *p++ = reward;
  for (int i = 0; i < a; ++i) {
    const bool on = next_alive(i) >= 0.5f;
    for (int k = 0; k < d; ++k) *p++ = on ? next_obs(i, k) : 0.0f;
  }
  for (int i = 0; i < a; ++i) *p++ = next_alive(i) >= 0.5f ? 1.0f : 0.0f;
  *p++ = terminal ? 1.0f : 0.0f;
  if (size_ < capacity_) ++size_;
  next_ = (next_ + 1) % capacity_;
  ++total_added_;
}

void ReplayBuffer::sample_indices(int batch, std::mt19937_64& rng,
                                  std::vector<int>& indices) const {
  if (size_ < 1) throw std::logic_error("ReplayBuffer::sample_indices: the buffer is empty");
  indices.resize(batch);
  const std::uint64_t n = static_cast<std::uint64_t>(size_);
  for (int b = 0; b < batch; ++b) {
    indices[b] = static_cast<int>(((rng() >> 32) * n) >> 32);
  }
}

void ReplayBuffer::gather(const std::vector<int>& indices, ReplayBatch& out) const {
  const int a = max_agents_, d = obs_dim_, ad = a * d;
  const int n = static_cast<int>(indices.size());
  out.max_agents = a;
  out.obs_dim = d;
  out.obs.resize(n, ad);
  out.alive.resize(n, a);
  out.actions.resize(n, a);
  out.reward.resize(n, 1);
  out.next_obs.resize(n, ad);
  out.next_alive.resize(n, a);
  out.terminal.resize(n, 1);
  // Blocks of kBlock records: each column of the batch then gets kBlock consecutive entries at
  // a time instead of one entry per record (the batch matrices are column-major).
  constexpr int kBlock = 8;
  const float* rec[kBlock];
  for (int b0 = 0; b0 < n; b0 += kBlock) {
    const int m = std::min(kBlock, n - b0);
    for (int q = 0; q < m; ++q) {
      const int idx = indices[b0 + q];
      if (idx < 0 || idx >= size_)
        throw std::out_of_range("ReplayBuffer::gather: index out of range");
      rec[q] = record(idx);
    }
    int off = 0;  // offset of the next field in a record
    auto take = [&](nn::Mat& dst, int cols) {
      for (int c = 0; c < cols; ++c) {
        float* col = &dst(b0, c);
        for (int q = 0; q < m; ++q) col[q] = rec[q][off + c];
      }
      off += cols;
    };
    take(out.obs, ad);
    take(out.alive, a);
    take(out.actions, a);
    take(out.reward, 1);
    take(out.next_obs, ad);
    take(out.next_alive, a);
    take(out.terminal, 1);
  }
}

void ReplayBuffer::sample(int batch, std::mt19937_64& rng, ReplayBatch& out) {
  sample_indices(batch, rng, scratch_);
  gather(scratch_, out);
}

std::string ReplayBuffer::serialize() const {
  std::string s;
  s.reserve(48 + data_.size() * sizeof(float));
  s.append(kReplayMagic, sizeof(kReplayMagic));
  put<std::int32_t>(s, capacity_);
  put<std::int32_t>(s, max_agents_);
  put<std::int32_t>(s, obs_dim_);
  put<std::int32_t>(s, record_floats_);
  put<std::int64_t>(s, size_);
  put<std::int64_t>(s, next_);
  put<std::int64_t>(s, total_added_);
  s.append(reinterpret_cast<const char*>(data_.data()), data_.size() * sizeof(float));
  return s;
}

void ReplayBuffer::deserialize(const std::string& image, const std::string& where) {
  if (image.size() < sizeof(kReplayMagic) ||
      std::memcmp(image.data(), kReplayMagic, sizeof(kReplayMagic)) != 0) {
    throw InputError(where + ": not a replay buffer image (bad magic)");
  }
  std::size_t pos = sizeof(kReplayMagic);
  const auto cap = get<std::int32_t>(image, pos, where);
  const auto agents = get<std::int32_t>(image, pos, where);
  const auto od = get<std::int32_t>(image, pos, where);
  const auto rf = get<std::int32_t>(image, pos, where);
  const auto size = get<std::int64_t>(image, pos, where);
  const auto next = get<std::int64_t>(image, pos, where);
  const auto total = get<std::int64_t>(image, pos, where);
  if (cap != capacity_ || agents != max_agents_ || od != obs_dim_ || rf != record_floats_) {
    throw InputError(where + ": replay buffer of capacity " + std::to_string(cap) + " for " +
                     std::to_string(agents) + " agents x " + std::to_string(od) +
                     " features, expected capacity " + std::to_string(capacity_) + " for " +
                     std::to_string(max_agents_) + " x " + std::to_string(obs_dim_) +
                     " (train.replay_size or the env changed)");
  }
  if (size < 0 || size > cap || next < 0 || next >= cap || total < size ||
      (size < cap && next != size)) {
    throw InputError(where + ": replay buffer image has inconsistent counters");
  }
  const std::size_t bytes = static_cast<std::size_t>(size) * rf * sizeof(float);
  if (image.size() - pos != bytes) throw InputError(where + ": replay buffer image truncated");
  std::vector<float> data(static_cast<std::size_t>(size) * rf);
  std::memcpy(data.data(), image.data() + pos, bytes);
  data_ = std::move(data);
  size_ = static_cast<int>(size);
  next_ = static_cast<int>(next);
  total_added_ = total;
}

}  // namespace cavg::rl

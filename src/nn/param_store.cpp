#include "cavg/nn/param_store.hpp"

#include <cmath>
#include <stdexcept>


namespace cavg::nn {

Param& ParamStore::add(const std::string& name, int rows, int cols) {
  if (rows <= 0 || cols <= 0) {
    throw std::invalid_argument("ParamStore::add: parameter '" + name + "' has non-positive shape");
  }
  if (contains(name)) {
    throw std::invalid_argument("ParamStore::add: duplicate parameter name '" + name + "'");
  }
  auto p = std::make_unique<Param>();
  p->name = name;
  p->value = Mat::Zero(rows, cols);
  p->grad = Mat::Zero(rows, cols);
  params_.push_back(std::move(p));
  return *params_.back();
}

bool ParamStore::contains(const std::string& name) const {
  for (const auto& p : params_) {
    if (p->name == name) return true;
  }
  return false;
}

Param& ParamStore::get(const std::string& name) {
  for (auto& p : params_) {
    if (p->name == name) return *p;
  }
  throw std::out_of_range("ParamStore::get: no parameter named '" + name + "'");
}

Param& ParamStore::same_as(const Param& p) {
  if (!contains(p.name)) throw std::invalid_argument("ParamStore::same_as: no parameter '" + p.name + "'");
  Param& q = get(p.name);
  if (q.value.rows() != p.value.rows() || q.value.cols() != p.value.cols())
    throw std::invalid_argument("ParamStore::same_as: parameter '" + p.name + "' has another shape");
  return q;
}

const Param& ParamStore::get(const std::string& name) const {
  return const_cast<ParamStore*>(this)->get(name);
}

std::int64_t ParamStore::num_values() const {
  std::int64_t n = 0;
  for (const auto& p : params_) n += p->value.size();
  return n;
}

std::string ParamStore::layout() const {
  std::string s;
  for (const auto& p : params_) {
    s += p->name + ":" + std::to_string(p->value.rows()) + "x" + std::to_string(p->value.cols()) +
         ";";
  }
  return s;
}

void ParamStore::zero_grad() {
  for (auto& p : params_) p->grad.setZero();
}

double ParamStore::grad_norm() const {
  double sq = 0.0;
  for (const auto& p : params_) sq += p->grad.cast<double>().squaredNorm();
  return std::sqrt(sq);
}

double ParamStore::clip_grad_norm(double max_norm) {
  if (!(max_norm > 0.0)) throw std::invalid_argument("clip_grad_norm: max_norm must be > 0");
  const double norm = grad_norm();
  if (norm > max_norm) {
    const float scale = static_cast<float>(max_norm / norm);
    for (auto& p : params_) p->grad *= scale;
  }
  return norm;
}

void ParamStore::check_same_layout(const ParamStore& src) const {
  if (layout() != src.layout()) {
    throw std::invalid_argument("ParamStore: layouts differ (" + layout() + " vs " + src.layout() +
                                ")");
  }
}

void ParamStore::copy_values_from(const ParamStore& src) {
  check_same_layout(src);
  for (std::size_t i = 0; i < params_.size(); ++i) params_[i]->value = src.params_[i]->value;
}

void ParamStore::lerp_values_from(const ParamStore& src, float tau) {
  check_same_layout(src);
  for (std::size_t i = 0; i < params_.size(); ++i) {
    params_[i]->value = (1.0f - tau) * params_[i]->value + tau * src.params_[i]->value;
  }
}

void ParamStore::pack_grads(std::vector<float>& out) const {
  for (const auto& p : params_) out.insert(out.end(), p->grad.data(), p->grad.data() + p->grad.size());
}

void ParamStore::unpack_grads(const std::vector<float>& in) {
  if (static_cast<std::int64_t>(in.size()) != num_values()) {
    throw std::invalid_argument("ParamStore::unpack_grads: size mismatch");
  }
  std::size_t off = 0;
  for (auto& p : params_) {
    std::copy(in.begin() + off, in.begin() + off + p->grad.size(), p->grad.data());
    off += p->grad.size();
  }
}

float uniform01(std::mt19937_64& rng) {
  return static_cast<float>(rng() >> 40) * (1.0f / 16777216.0f);
}

void fill_uniform(Mat& m, float bound, std::mt19937_64& rng) {
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = bound * (2.0f * uniform01(rng) - 1.0f);
}

float standard_normal(std::mt19937_64& rng) {
  const double u1 = (static_cast<double>(rng() >> 11) + 1.0) * (1.0 / 9007199254740993.0);
  const double u2 = static_cast<double>(rng() >> 11) * (1.0 / 9007199254740992.0);
  return static_cast<float>(std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2));
}

}  // namespace cavg::nn

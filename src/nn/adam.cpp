#include "cavg/nn/adam.hpp"

#include <cmath>
#include <stdexcept>


namespace cavg::nn {

Adam::Adam(ParamStore& store, const AdamSettings& settings) : store_(&store), settings_(settings) {
  for (std::size_t i = 0; i < store.size(); ++i) {
    const Mat& p = store.at(i).value;
    m_.push_back(Mat::Zero(p.rows(), p.cols()));
    v_.push_back(Mat::Zero(p.rows(), p.cols()));
  }
}

void Adam::step() {
  if (store_->size() != m_.size()) {
    throw std::logic_error("Adam::step: parameters were added to the store after Adam was built");
  }
  ++t_;
  const float b1 = settings_.beta1, b2 = settings_.beta2;
  const float c1 = 1.0f / static_cast<float>(1.0 - std::pow(static_cast<double>(b1), t_));
  const float c2 = 1.0f / static_cast<float>(1.0 - std::pow(static_cast<double>(b2), t_));
  for (std::size_t i = 0; i < m_.size(); ++i) {
    Param& p = store_->at(i);
    m_[i] = b1 * m_[i] + (1.0f - b1) * p.grad;
    v_[i] = b2 * v_[i] + (1.0f - b2) * p.grad.cwiseAbs2();
    p.value.array() -=
        settings_.lr * (m_[i].array() * c1) / ((v_[i].array() * c2).sqrt() + settings_.eps);
  }
}

void Adam::set_state(std::int64_t step_count, std::vector<Mat> m, std::vector<Mat> v) {
  if (m.size() != store_->size() || v.size() != store_->size() || step_count < 0) {
    throw std::invalid_argument("Adam::set_state: state does not match the store");
  }
  for (std::size_t i = 0; i < m.size(); ++i) {
    const Mat& p = store_->at(i).value;
    if (m[i].rows() != p.rows() || m[i].cols() != p.cols() || v[i].rows() != p.rows() ||
        v[i].cols() != p.cols()) {
      throw std::invalid_argument("Adam::set_state: moment shape mismatch for '" +
                                  store_->at(i).name + "'");
    }
  }
  t_ = step_count;
  m_ = std::move(m);
  v_ = std::move(v);
}

}  // namespace cavg::nn

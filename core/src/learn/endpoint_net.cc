#include "evtraj/core/learn/endpoint_net.h"

#include <cmath>

#include "evtraj/core/util/error.h"
#include "evtraj/core/util/rng.h"
#include "lstm_cell.h"

namespace evtraj {

namespace {

template <typename T>
using RowMat = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
template <typename T>
using MapM = Eigen::Map<RowMat<T>>;
template <typename T>
using CMapM = Eigen::Map<const RowMat<T>>;
template <typename T>
using MapV = Eigen::Map<Eigen::Matrix<T, Eigen::Dynamic, 1>>;
template <typename T>
using CMapV = Eigen::Map<const Eigen::Matrix<T, Eigen::Dynamic, 1>>;

// Stream of DeriveSeed reserved for the end-point model's initialisation.
constexpr uint64_t kEndPointInitStream = 0xE9D0;
constexpr int kChannels = 3;

}  // namespace

void EndPointShape::Validate() const {
  EVTRAJ_CHECK(w_in >= 1 && w_in <= 10000, "end-point shape: w_in must be in [1, 10000], got ",
               w_in);
  EVTRAJ_CHECK(hidden_size >= 1 && hidden_size <= 1024,
               "end-point shape: hidden_size must be in [1, 1024], got ", hidden_size);
}

size_t EndPointShape::parameter_count() const {
  const auto layout = EndPointParamLayout(*this);
  return layout.back().offset + layout.back().size();
}

std::vector<ParamTensor> EndPointParamLayout(const EndPointShape& shape) {
  const int g = 4 * shape.hidden_size;
  std::vector<ParamTensor> layout = {
      {"encoder.weight_ih_l0", g, kChannels, 0},
      {"encoder.weight_hh_l0", g, shape.hidden_size, 0},
      {"encoder.bias_ih_l0", g, 1, 0},
      {"encoder.bias_hh_l0", g, 1, 0},
      {"head.weight", kChannels, shape.hidden_size, 0},
      {"head.bias", kChannels, 1, 0},
  };
  size_t offset = 0;
  for (auto& t : layout) {
    t.offset = offset;
    offset += t.size();
  }
  return layout;
}

std::vector<double> InitEndPointParams(const EndPointShape& shape, uint64_t seed) {
  shape.Validate();
  const double bound = 1.0 / std::sqrt(static_cast<double>(shape.hidden_size));
  Rng rng(DeriveSeed(seed, 0, kEndPointInitStream));
  std::vector<double> params(shape.parameter_count());
  for (double& p : params) p = rng.Uniform(-bound, bound);
  return params;
}

template <typename T>
EndPointNet<T>::EndPointNet(const EndPointShape& shape, int max_batch)
    : shape_(shape), max_batch_(max_batch), layout_(EndPointParamLayout(shape)) {
  shape_.Validate();
  EVTRAJ_CHECK(max_batch >= 1, "EndPointNet: max_batch must be >= 1, got ", max_batch);
  const size_t b = max_batch, n = shape.hidden_size, g = 4 * n, ti = shape.w_in;
  x_.resize(kChannels * ti * b);
  target_.resize(kChannels * b);
  y_.resize(kChannels * b);
  dy_.resize(kChannels * b);
  ge_.resize(g * ti * b);
  he_.resize(n * (ti + 1) * b);
  ce_.resize(n * (ti + 1) * b);
  tce_.resize(n * ti * b);
  bias_.resize(g);
  dh_.resize(n * b);
  dc_.resize(n * b);
  tmp_.resize(n * b);
}

template <typename T>
void EndPointNet<T>::LoadBatch(const double* inputs, const double* targets,
                               std::span<const size_t> index) {
  EVTRAJ_CHECK(!index.empty() && index.size() <= static_cast<size_t>(max_batch_),
               "EndPointNet::LoadBatch: batch of ", index.size(), " windows, expected 1..",
               max_batch_);
  batch_ = static_cast<int>(index.size());
  const size_t b = batch_, ti = shape_.w_in;
  for (size_t k = 0; k < b; ++k) {
    const double* src = inputs + index[k] * ti * kChannels;
    for (size_t t = 0; t < ti; ++t)
      for (size_t c = 0; c < kChannels; ++c)
        x_[c * ti * b + t * b + k] = static_cast<T>(src[t * kChannels + c]);
    if (targets == nullptr) continue;
    for (size_t c = 0; c < kChannels; ++c)
      target_[c * b + k] = static_cast<T>(targets[index[k] * kChannels + c]);
  }
}

template <typename T>
void EndPointNet<T>::Forward(std::span<const T> params) {
  EVTRAJ_CHECK(params.size() == shape_.parameter_count(), "EndPointNet::Forward: ", params.size(),
               " parameters, the shape needs ", shape_.parameter_count());
  EVTRAJ_CHECK(batch_ > 0, "EndPointNet::Forward: no batch loaded");
  const T* p = params.data();
  const int n = shape_.hidden_size, g = 4 * n, ti = shape_.w_in, b = batch_;
  const auto& L = layout_;
  CMapM<T> w_ih(p + L[0].offset, g, kChannels), w_hh(p + L[1].offset, g, n);
  CMapM<T> w_head(p + L[4].offset, kChannels, n);
  CMapV<T> b_head(p + L[5].offset, kChannels);
  MapV<T> bias(bias_.data(), g);
  bias = CMapV<T>(p + L[2].offset, g) + CMapV<T>(p + L[3].offset, g);
  MapM<T> x(x_.data(), kChannels, ti * b), ge(ge_.data(), g, ti * b);
  MapM<T> he(he_.data(), n, (ti + 1) * b), ce(ce_.data(), n, (ti + 1) * b);
  MapM<T> tce(tce_.data(), n, ti * b), y(y_.data(), kChannels, b);
  ge.noalias() = w_ih * x;
  ge.colwise() += bias;
  he.leftCols(b).setZero();
  ce.leftCols(b).setZero();
  for (int t = 0; t < ti; ++t) {
    detail::CellForward(w_hh, ge.middleCols(t * b, b), he.middleCols(t * b, b),
                        ce.middleCols(t * b, b), he.middleCols((t + 1) * b, b),
                        ce.middleCols((t + 1) * b, b), tce.middleCols(t * b, b), n);
  }
  y.noalias() = w_head * he.rightCols(b);
  y.colwise() += b_head;
}

template <typename T>
double EndPointNet<T>::SquaredError() const {
  const Eigen::Index size = static_cast<Eigen::Index>(kChannels) * batch_;
  using V = Eigen::Map<const Eigen::Matrix<T, Eigen::Dynamic, 1>>;
  return static_cast<double>((V(y_.data(), size) - V(target_.data(), size)).squaredNorm());
}

template <typename T>
void EndPointNet<T>::Backward(std::span<const T> params, T scale, std::span<T> grads) {
  EVTRAJ_CHECK(grads.size() == shape_.parameter_count(), "EndPointNet::Backward: ", grads.size(),
               " gradient slots, the shape needs ", shape_.parameter_count());
  Forward(params);
  const T* p = params.data();
  T* gr = grads.data();
  const int n = shape_.hidden_size, g = 4 * n, ti = shape_.w_in, b = batch_;
  const auto& L = layout_;
  CMapM<T> w_hh(p + L[1].offset, g, n), w_head(p + L[4].offset, kChannels, n);
  MapM<T> dw_ih(gr + L[0].offset, g, kChannels), dw_hh(gr + L[1].offset, g, n);
  MapV<T> db_ih(gr + L[2].offset, g), db_hh(gr + L[3].offset, g);
  MapM<T> dw_head(gr + L[4].offset, kChannels, n);
  MapV<T> db_head(gr + L[5].offset, kChannels);
  MapM<T> x(x_.data(), kChannels, ti * b), ge(ge_.data(), g, ti * b);
  MapM<T> he(he_.data(), n, (ti + 1) * b), ce(ce_.data(), n, (ti + 1) * b);
  MapM<T> tce(tce_.data(), n, ti * b);
  MapM<T> y(y_.data(), kChannels, b), target(target_.data(), kChannels, b);
  MapM<T> dy(dy_.data(), kChannels, b);
  MapM<T> dh(dh_.data(), n, b), dc(dc_.data(), n, b), tmp(tmp_.data(), n, b);

  // d(scale * sum of squares)/dy, through the head into the encoder's final h.
  dy = (T(2) * scale) * (y - target);
  dw_head.noalias() = dy * he.rightCols(b).transpose();
  db_head = dy.rowwise().sum();
  dh.noalias() = w_head.transpose() * dy;
  dc.setZero();
  for (int t = ti - 1; t >= 0; --t) {
    detail::CellBackward(ge.middleCols(t * b, b), ce.middleCols(t * b, b), tce.middleCols(t * b, b),
                         dh, dc, tmp, n);
    if (t > 0) dh.noalias() = w_hh.transpose() * ge.middleCols(t * b, b);
  }
  dw_hh.noalias() = ge * he.leftCols(ti * b).transpose();
  dw_ih.noalias() = ge * x.transpose();
  db_ih = ge.rowwise().sum();
  db_hh = db_ih;
}

template <typename T>
void EndPointNet<T>::CopyOutputs(double* out) const {
  const size_t b = batch_;
  for (size_t k = 0; k < b; ++k)
    for (size_t c = 0; c < kChannels; ++c) out[k * kChannels + c] = y_[c * b + k];
}

template class EndPointNet<float>;
template class EndPointNet<double>;

}  // namespace evtraj

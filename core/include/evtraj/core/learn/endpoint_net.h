// The direct end-point model (issue 16 (b)): the seq2seq model's encoder LSTM (x px, y px, dT ms
// over w_in steps from a zero state) and a linear head on its final h giving the end point and the
// time left (x px, y px, ms), all normalised as window.h's Normalization. Forward and backward on
// a batch with preallocated workspaces, laid out as Seq2SeqNet (batch as columns, time steps side
// by side). Float for training and inference, double for the finite-difference check.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

#include "evtraj/core/learn/seq2seq.h"

namespace evtraj {

struct EndPointShape {
  // Input samples per query (default 20, the seq2seq model's w_in).
  int w_in = 20;
  // LSTM state size (default 25, the paper's).
  int hidden_size = 25;

  // Throws evtraj::Error naming the offending field.
  void Validate() const;
  size_t parameter_count() const;
  friend bool operator==(const EndPointShape&, const EndPointShape&) = default;
};

// Flat parameter layout: encoder.weight_ih_l0 (4H x 3), encoder.weight_hh_l0 (4H x H),
// encoder.bias_ih_l0 (4H), encoder.bias_hh_l0 (4H), head.weight (3 x H), head.bias (3), row-major.
std::vector<ParamTensor> EndPointParamLayout(const EndPointShape& shape);
// PyTorch's default initialisation, U(-1/sqrt(H), 1/sqrt(H)); values fixed by the seed alone.
std::vector<double> InitEndPointParams(const EndPointShape& shape, uint64_t seed);

// Not thread-safe (workspaces); one per thread.
template <typename T>
class EndPointNet {
 public:
  using Buffer = std::vector<T, Eigen::aligned_allocator<T>>;

  // Workspaces for batches of up to `max_batch` windows; nothing is allocated later.
  EndPointNet(const EndPointShape& shape, int max_batch);

  const EndPointShape& shape() const { return shape_; }
  int batch() const { return batch_; }

  // Loads windows index[0..n) (1 <= n <= max_batch) from WindowSet-layout arrays (inputs
  // [w][w_in][3], targets [w][3]; targets may be null for inference); n becomes the batch size.
  void LoadBatch(const double* inputs, const double* targets, std::span<const size_t> index);
  // Forward pass of the loaded batch; `params` has parameter_count() values in the layout order.
  void Forward(std::span<const T> params);
  // Sum over the batch of squared output errors against the loaded targets (after Forward).
  double SquaredError() const;
  // Gradient of scale * SquaredError() written to `grads` (parameter_count() values). Runs its own
  // Forward(params) first, so it cannot be fed the activations of other parameters.
  void Backward(std::span<const T> params, T scale, std::span<T> grads);
  // Outputs of the last Forward(), [batch][3].
  void CopyOutputs(double* out) const;

 private:
  EndPointShape shape_;
  int max_batch_;
  int batch_ = 0;
  std::vector<ParamTensor> layout_;
  Buffer x_, target_, y_, dy_, ge_, he_, ce_, tce_, bias_, dh_, dc_, tmp_;
};

extern template class EndPointNet<float>;
extern template class EndPointNet<double>;

}  // namespace evtraj

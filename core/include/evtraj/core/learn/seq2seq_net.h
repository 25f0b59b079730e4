// The seq2seq LSTM's forward and backward passes on a batch, with preallocated workspaces.
//
// Activations are Eigen row-major matrices with the batch as columns and the time steps side by
// side (column t * batch + b is window b at step t), so every time step is one matrix-matrix
// product and the input projections and weight gradients are single large products over all
// steps. Float for speed, double for golden checks; both instantiated in seq2seq_net.cc.
#pragma once

#include <Eigen/Core>
#include <span>
#include <vector>

#include "evtraj/core/learn/seq2seq.h"

namespace evtraj {

// Thread-safety: a net owns the workspaces of one batch, so one instance per thread (the trainer
// keeps one per worker); the parameters are passed in and only read by Forward/Backward.
template <typename T>
class Seq2SeqNet {
 public:
  using RowMat = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  // Storage aligned to the widest SIMD register: Eigen peels unaligned heads with scalar
  // (non-FMA) code, so results would otherwise depend on where a buffer happens to sit.
  using Buffer = std::vector<T, Eigen::aligned_allocator<T>>;

  // Allocates workspaces for batches of up to `max_batch` windows; nothing is allocated later.
  Seq2SeqNet(const Seq2SeqShape& shape, int max_batch);

  const Seq2SeqShape& shape() const { return shape_; }
  int max_batch() const { return max_batch_; }
  int batch() const { return batch_; }

  // Loads windows index[0..n) (n <= max_batch) from WindowSet-layout arrays: window w's inputs
  // at inputs + w * w_in * input_size, its targets at targets + w * w_out * output_size
  // (targets may be null for inference). Makes n the current batch size.
  void LoadBatch(const double* inputs, const double* targets, std::span<const size_t> index);

  // Forward pass of the loaded batch with `params` in the ParamLayout order.
  void Forward(const T* params);
  // Sum over the batch of squared output errors against the loaded targets (after Forward).
  double SquaredError() const;
  // Gradient of loss = scale * SquaredError() with respect to every parameter, written (not
  // added) to `grads` in the ParamLayout order (64-byte aligned for run-to-run identical bits).
  // Needs the Forward() of the same params; the forward activations are overwritten.
  void Backward(const T* params, T scale, T* grads);

  // Outputs of the last Forward() in [batch][w_out][output_size] layout.
  void CopyOutputs(double* out) const;
  // Encoder final state of window b, component j (after Forward).
  T encoder_final_h(int b, int j) const;
  T encoder_final_c(int b, int j) const;

 private:
  Seq2SeqShape shape_;
  int max_batch_;
  int batch_ = 0;
  std::vector<ParamTensor> layout_;
  // workspaces, sized for max_batch_ (see seq2seq_net.cc for the shapes).
  Buffer x_, target_, y_, dy_, u_;
  Buffer ge_, he_, ce_, tce_;
  Buffer gd_, hd_, cd_, tcd_, dhh_;
  Buffer bias_e_, bias_d_, pre_, dh_, dc_, tmp_;
};

extern template class Seq2SeqNet<float>;
extern template class Seq2SeqNet<double>;

}  // namespace evtraj

// Adam (Kingma & Ba 2015) on a flat parameter vector, with PyTorch's bias-corrected update.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace evtraj {

struct AdamOptions {
  // Step size. Default 0.01 (the paper).
  double learning_rate = 0.01;
  // Decay rates of the first and second moment estimates. Defaults 0.9 and 0.999.
  double beta1 = 0.9;
  double beta2 = 0.999;
  // Added to the denominator for stability. Default 1e-8.
  double epsilon = 1e-8;

  // Throws evtraj::Error naming the offending field.
  void Validate() const;
};

// The optimiser state (moments and step count) for `size` parameters. Not thread-safe: one
// optimiser per training, stepped by one thread.
template <typename T>
class Adam {
 public:
  Adam(size_t size, const AdamOptions& options);

  // One update (params 64-byte aligned for results independent of the address): m = b1 m + (1-b1)
  // g; v = b2 v + (1-b2) g^2; p -= lr / (1 - b1^t) * m / (sqrt(v) / sqrt(1 - b2^t) + eps), as
  // torch.optim.Adam.
  void Step(T* params, const T* grads);

  int64_t step_count() const { return step_; }
  using Buffer = std::vector<T, Eigen::aligned_allocator<T>>;
  const Buffer& m() const { return m_; }
  const Buffer& v() const { return v_; }
  // Restores a saved state (for resuming); sizes must match.
  void Restore(int64_t step, const std::vector<T>& m, const std::vector<T>& v);

 private:
  AdamOptions options_;
  int64_t step_ = 0;
  Buffer m_, v_;
};

extern template class Adam<float>;
extern template class Adam<double>;

}  // namespace evtraj

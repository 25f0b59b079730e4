#include "evtraj/core/async_predictor.h"

#include <cmath>

#include "evtraj/core/error.h"
#include "evtraj/core/seq2seq_net.h"
#include "evtraj/core/windows.h"

namespace evtraj {

AsyncPredictor::AsyncPredictor(const Seq2SeqModel& model)
    : model_(model), params_(model.params.begin(), model.params.end()) {
  model_.shape.Validate();
  EVTRAJ_CHECK(model_.params.size() == model_.shape.parameter_count(), "AsyncPredictor: model has ",
               model_.params.size(), " parameters, its shape needs ",
               model_.shape.parameter_count());
  EVTRAJ_CHECK(model_.shape.input_size == 3 && model_.shape.output_size == 3,
               "AsyncPredictor: the model must take and give 3 channels");
  net_ = std::make_unique<Seq2SeqNet<float>>(model_.shape, 1);
  ring_.resize(samples_needed());
  input_.resize(static_cast<size_t>(model_.shape.w_in) * 3);
  output_.resize(static_cast<size_t>(model_.shape.w_out) * 3);
  points_.resize(model_.shape.w_out);
}

AsyncPredictor::~AsyncPredictor() = default;

void AsyncPredictor::Reset() {
  count_ = 0;
  head_ = 0;
}

std::span<const PredictedPoint> AsyncPredictor::Push(int64_t t_us, double x_px, double y_px) {
  const size_t slots = ring_.size();
  if (count_ > 0) {
    const int64_t last = ring_[(head_ + slots - 1) % slots].t_us;
    EVTRAJ_CHECK(t_us >= last, "AsyncPredictor: sample at ", t_us, " us precedes the previous one at ",
                 last, " us");
  }
  ring_[head_] = {t_us, x_px, y_px};
  head_ = (head_ + 1) % slots;
  if (count_ < slots) ++count_;
  if (count_ < slots) return {};

  // the oldest sample (at head_) only supplies dT of the first input.
  const Normalization& n = model_.normalization;
  for (size_t k = 0; k + 1 < slots; ++k) {
    const Sample& prev = ring_[(head_ + k) % slots];
    const Sample& cur = ring_[(head_ + k + 1) % slots];
    const double raw[3] = {cur.x_px, cur.y_px, static_cast<double>(cur.t_us - prev.t_us) * 1e-3};
    for (int c = 0; c < 3; ++c) input_[3 * k + c] = (raw[c] - n.input_mean[c]) / n.input_std[c];
  }
  static constexpr size_t kIndex[1] = {0};
  net_->LoadBatch(input_.data(), nullptr, kIndex);
  net_->Forward(params_.data());
  net_->CopyOutputs(output_.data());
  DenormalizePredictions(output_, n);
  for (size_t k = 0; k < points_.size(); ++k) {
    const double toa = output_[3 * k + 2];
    points_[k] = {t_us + static_cast<int64_t>(std::llround(toa * 1e3)), output_[3 * k],
                  output_[3 * k + 1], toa};
  }
  return points_;
}

}  // namespace evtraj

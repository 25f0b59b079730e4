#include "evtraj/core/learn/trainer.h"

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numeric>

#include "evtraj/core/learn/model_file.h"
#include "evtraj/core/learn/seq2seq_net.h"
#include "evtraj/core/learn/windows.h"
#include "evtraj/core/util/error.h"
#include "evtraj/core/util/parallel_for.h"
#include "evtraj/core/util/progress.h"
#include "evtraj/core/util/rng.h"

namespace evtraj {

namespace {

// DeriveSeed stream of the per-epoch shuffles: epoch e's order depends on (seed, e) alone, so a
// resumed run shuffles exactly as an uninterrupted one.
constexpr uint64_t kShuffleStream = 0x5F1E;

// 64-byte aligned float storage (see Seq2SeqNet::Buffer).
using FloatBuffer = Seq2SeqNet<float>::Buffer;

bool SameNormalization(const Normalization& a, const Normalization& b) {
  return a.input_mean == b.input_mean && a.input_std == b.input_std &&
         a.target_mean == b.target_mean && a.target_std == b.target_std;
}

void CheckWindows(const WindowSet& set, const Seq2SeqShape& shape, const char* what) {
  EVTRAJ_CHECK(set.w_in == shape.w_in && set.w_out == shape.w_out, "train: ", what, " windows are ",
               set.w_in, " -> ", set.w_out, " samples, the model expects ", shape.w_in, " -> ",
               shape.w_out);
  EVTRAJ_CHECK(shape.input_size == 3 && shape.output_size == 3, "train: windows have 3 channels, ",
               "the model has input_size ", shape.input_size, ", output_size ", shape.output_size);
  EVTRAJ_CHECK(set.inputs.size() == set.size() * set.w_in * 3 &&
                   set.targets.size() == set.size() * set.w_out * 3,
               "train: ", what, " window arrays do not match its ", set.size(), " windows");
}

// `set` in normalised units: itself, or a normalised copy in `storage`.
const WindowSet& Normalised(const WindowSet& set, const Normalization& norm, WindowSet* storage) {
  if (set.normalized) return set;
  *storage = set;
  Normalize(*storage, norm);
  return *storage;
}

// Sum of squared errors over `set` with float params, chunked over the pool's nets.
double SetSquaredError(const WindowSet& set, const FloatBuffer& p, int chunk, ThreadPool& pool,
                       std::vector<Seq2SeqNet<float>>& nets, std::vector<size_t>& index,
                       std::vector<double>& sse) {
  const size_t n = set.size();
  if (n == 0) return 0;
  if (index.size() != n) {
    index.resize(n);
    std::iota(index.begin(), index.end(), 0);
  }
  const int tasks = static_cast<int>((n + chunk - 1) / chunk);
  sse.assign(tasks, 0.0);
  pool.ParallelFor(tasks, [&](int64_t k, int w) {
    const size_t begin = static_cast<size_t>(k) * chunk;
    const size_t len = std::min<size_t>(chunk, n - begin);
    nets[w].LoadBatch(set.inputs.data(), set.targets.data(), {index.data() + begin, len});
    nets[w].Forward(p.data());
    sse[k] = nets[w].SquaredError();
  });
  return std::accumulate(sse.begin(), sse.end(), 0.0);
}

template <class V>
std::vector<double> ToDouble(const V& v) {
  return {v.begin(), v.end()};
}
FloatBuffer ToFloat(const std::vector<double>& v) { return {v.begin(), v.end()}; }

}  // namespace

void TrainOptions::Validate() const {
  EVTRAJ_CHECK(epochs >= 0, "train options: epochs must be >= 0, got ", epochs);
  EVTRAJ_CHECK(batch_windows >= 1, "train options: batch_windows must be >= 1, got ",
               batch_windows);
  EVTRAJ_CHECK(threads >= 1 && threads <= 256, "train options: threads must be in [1, 256], got ",
               threads);
  EVTRAJ_CHECK(chunk_windows >= 1, "train options: chunk_windows must be >= 1, got ",
               chunk_windows);
  EVTRAJ_CHECK(!resume || !checkpoint_dir.empty(), "train options: resume needs a checkpoint_dir");
  adam.Validate();
}

std::string TrainSummary::BriefReport() const {
  char buf[256];
  std::snprintf(
      buf, sizeof buf, "%s: %d epochs, best epoch %d (val loss %.6g), %.1f s, %.0f windows/s%s%s%s",
      ok ? "ok" : "FAILED", epochs_done, best_epoch, best_val_loss, seconds, windows_per_second,
      resumed ? ", resumed" : "", message.empty() ? "" : ": ", message.c_str());
  return buf;
}

double ValidationLoss(const Seq2SeqModel& model, const WindowSet& windows, int threads) {
  EVTRAJ_CHECK(windows.normalized, "ValidationLoss: windows must be normalised");
  CheckWindows(windows, model.shape, "validation");
  EVTRAJ_CHECK(windows.size() > 0, "ValidationLoss: no windows");
  constexpr int kChunk = 256;
  ThreadPool pool(threads);
  std::vector<Seq2SeqNet<float>> nets;
  for (int w = 0; w < threads; ++w) nets.emplace_back(model.shape, kChunk);
  std::vector<size_t> index;
  std::vector<double> sse;
  const auto p = ToFloat(model.params);
  return SetSquaredError(windows, p, kChunk, pool, nets, index, sse) /
         (static_cast<double>(windows.size()) * windows.w_out * 3);
}

TrainSummary Train(const WindowSet& train, const WindowSet& validation, const TrainOptions& options,
                   Seq2SeqModel* model) {
  options.Validate();
  EVTRAJ_CHECK(model != nullptr, "train: null model");
  const Seq2SeqShape shape = model->shape;
  shape.Validate();
  CheckWindows(train, shape, "training");
  EVTRAJ_CHECK(train.size() > 0, "train: no training windows");
  if (validation.size() > 0) CheckWindows(validation, shape, "validation");
  if (options.fine_tune) {
    EVTRAJ_CHECK(!model->params.empty(), "train: fine-tuning needs a model with weights");
    for (const WindowSet* set : {&train, &validation}) {
      EVTRAJ_CHECK(!set->normalized || SameNormalization(set->normalization, model->normalization),
                   "train: fine-tuning normalises the windows with the model's normalisation; "
                   "pass them in original units");
    }
  }
  const Normalization norm = options.fine_tune ? model->normalization : train.normalization;
  EVTRAJ_CHECK(options.fine_tune || validation.size() == 0 ||
                   SameNormalization(validation.normalization, norm),
               "train: the validation windows carry another normalisation than the training ones");
  WindowSet train_store, val_store;
  const WindowSet& tn = Normalised(train, norm, &train_store);
  const WindowSet& vn =
      validation.size() > 0 ? Normalised(validation, norm, &val_store) : validation;

  if (model->params.empty()) model->params = InitParams(shape, options.seed);
  const size_t num_params = shape.parameter_count();
  EVTRAJ_CHECK(model->params.size() == num_params, "train: the model has ", model->params.size(),
               " parameters, its shape needs ", num_params);

  TrainingRecord record;
  record.epochs = options.epochs;
  record.batch_windows = options.batch_windows;
  record.learning_rate = options.adam.learning_rate;
  record.beta1 = options.adam.beta1;
  record.beta2 = options.adam.beta2;
  record.epsilon = options.adam.epsilon;
  record.seed = options.seed;
  record.chunk_windows = options.chunk_windows;
  record.threads = options.threads;
  record.train_windows = tn.size();
  record.validation_windows = vn.size();

  TrainSummary summary;
  FloatBuffer p = ToFloat(model->params);
  FloatBuffer best = p;
  Adam<float> adam(num_params, options.adam);
  if (options.resume && CheckpointExists(options.checkpoint_dir)) {
    TrainingCheckpoint c = LoadCheckpoint(options.checkpoint_dir);
    const auto where = (options.checkpoint_dir / "checkpoint.json").string();
    const TrainingRecord& r = c.model.training;
    EVTRAJ_CHECK(c.model.shape == shape, where,
                 ": the checkpoint's architecture differs from "
                 "the model being trained");
    EVTRAJ_CHECK(
        r.batch_windows == record.batch_windows && r.chunk_windows == record.chunk_windows &&
            r.learning_rate == record.learning_rate && r.beta1 == record.beta1 &&
            r.beta2 == record.beta2 && r.epsilon == record.epsilon && r.seed == record.seed,
        where,
        ": training.{batch_windows, chunk_windows, learning_rate, beta1, beta2, "
        "epsilon, seed} differ from this run's options; resume needs the same ones");
    EVTRAJ_CHECK(r.train_windows == record.train_windows &&
                     r.validation_windows == record.validation_windows &&
                     SameNormalization(c.model.normalization, norm),
                 where, ": the checkpoint was trained on other data (", r.train_windows, "/",
                 r.validation_windows, " windows, now ", record.train_windows, "/",
                 record.validation_windows, ")");
    p = ToFloat(c.model.params);
    best = ToFloat(c.best_params);
    adam.Restore(c.adam_step, std::vector<float>(c.adam_m.begin(), c.adam_m.end()),
                 std::vector<float>(c.adam_v.begin(), c.adam_v.end()));
    record.epochs_done = r.epochs_done;
    record.best_epoch = r.best_epoch;
    record.best_val_loss = r.best_val_loss;
    record.final_train_loss = r.final_train_loss;
    summary.train_loss = c.train_loss;
    summary.val_loss = c.val_loss;
    summary.resumed = true;
  }

  const int chunk = options.chunk_windows;
  const int threads = options.threads;
  const int max_chunks = (std::min<int>(options.batch_windows, tn.size()) + chunk - 1) / chunk;
  ThreadPool pool(threads);
  std::vector<Seq2SeqNet<float>> nets;
  for (int w = 0; w < threads; ++w) nets.emplace_back(shape, chunk);
  std::vector<FloatBuffer> grads(max_chunks, FloatBuffer(num_params));
  std::vector<double> chunk_sse(max_chunks);
  std::vector<size_t> order(tn.size()), val_index;
  std::vector<double> val_sse;
  const size_t n = tn.size();
  const double values_per_window = static_cast<double>(shape.w_out) * shape.output_size;

  // fine-tuning: the initial weights are the epoch-0 candidate (kept unless an epoch beats them)
  const bool initial_competes = options.fine_tune && !summary.resumed && vn.size() > 0;
  if (initial_competes) {
    record.best_val_loss = SetSquaredError(vn, p, chunk, pool, nets, val_index, val_sse) /
                           (static_cast<double>(vn.size()) * values_per_window);
  }

  const int first_epoch = record.epochs_done;
  Progress progress("train", static_cast<int64_t>(std::max(0, options.epochs - first_epoch)) * n,
                    "windows", options.quiet);
  const auto start = std::chrono::steady_clock::now();
  size_t trained = 0;
  summary.ok = true;
  for (int epoch = first_epoch; epoch < options.epochs; ++epoch) {
    std::iota(order.begin(), order.end(), 0);
    Rng rng(DeriveSeed(options.seed, epoch, kShuffleStream));
    for (size_t i = n - 1; i > 0; --i) std::swap(order[i], order[rng.Below(i + 1)]);

    double epoch_sse = 0;
    for (size_t s = 0; s < n; s += options.batch_windows) {
      const size_t batch = std::min<size_t>(options.batch_windows, n - s);
      const int tasks = static_cast<int>((batch + chunk - 1) / chunk);
      const float scale =
          static_cast<float>(1.0 / (static_cast<double>(batch) * values_per_window));
      pool.ParallelFor(tasks, [&](int64_t k, int w) {
        const size_t begin = s + static_cast<size_t>(k) * chunk;
        const size_t len = std::min<size_t>(chunk, s + batch - begin);
        auto& net = nets[w];
        net.LoadBatch(tn.inputs.data(), tn.targets.data(), {order.data() + begin, len});
        net.Forward(p.data());
        chunk_sse[k] = net.SquaredError();
        net.Backward(p.data(), scale, grads[k].data());
      });
      // sum the chunks in a fixed order: the result does not depend on the thread count.
      Eigen::Map<Eigen::ArrayXf> total(grads[0].data(), num_params);
      double batch_sse = chunk_sse[0];
      for (int k = 1; k < tasks; ++k) {
        total += Eigen::Map<const Eigen::ArrayXf>(grads[k].data(), num_params);
        batch_sse += chunk_sse[k];
      }
      if (!std::isfinite(batch_sse) || !total.isFinite().all()) {
        summary.ok = false;
        summary.message = "non-finite loss or gradient in epoch " + std::to_string(epoch + 1) +
                          "; keeping the best weights so far";
        break;
      }
      adam.Step(p.data(), grads[0].data());
      epoch_sse += batch_sse;
      trained += batch;
    }
    if (!summary.ok) break;

    const double train_loss = epoch_sse / (static_cast<double>(n) * values_per_window);
    const double val_loss = vn.size() > 0
                                ? SetSquaredError(vn, p, chunk, pool, nets, val_index, val_sse) /
                                      (static_cast<double>(vn.size()) * values_per_window)
                                : train_loss;
    summary.train_loss.push_back(train_loss);
    summary.val_loss.push_back(val_loss);
    record.epochs_done = epoch + 1;
    record.final_train_loss = train_loss;
    if (val_loss < record.best_val_loss) {
      record.best_val_loss = val_loss;
      record.best_epoch = epoch + 1;
      best = p;
    }
    char note[160];
    std::snprintf(note, sizeof note, "epoch %d/%d  loss %.5g  val %.5g  best %.5g @%d", epoch + 1,
                  options.epochs, train_loss, val_loss, record.best_val_loss, record.best_epoch);
    progress.SetNote(note);
    progress.Advance(static_cast<int64_t>(n));

    if (!options.checkpoint_dir.empty()) {
      TrainingCheckpoint c;
      c.model.shape = shape;
      c.model.normalization = norm;
      c.model.params = ToDouble(p);
      c.model.training = record;
      c.best_params = ToDouble(best);
      c.adam_m = ToDouble(adam.m());
      c.adam_v = ToDouble(adam.v());
      c.adam_step = adam.step_count();
      c.train_loss = summary.train_loss;
      c.val_loss = summary.val_loss;
      SaveCheckpoint(c, options.checkpoint_dir);
    }
  }
  progress.Finish();
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  summary.windows_per_second = summary.seconds > 0 ? trained / summary.seconds : 0;
  summary.epochs_done = record.epochs_done;
  summary.best_epoch = record.best_epoch;
  summary.best_val_loss = record.best_val_loss;

  // no epoch improved on the initial weights (e.g. epochs = 0): keep them. A fine-tune whose
  // initial weights stayed best on validation keeps them (best_epoch 0).
  model->params = ToDouble(record.best_epoch > 0 || options.fine_tune ? best : p);
  model->normalization = norm;
  model->training = record;
  return summary;
}

}  // namespace evtraj

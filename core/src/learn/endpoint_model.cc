#include "evtraj/core/learn/endpoint_model.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <numeric>

#include "evtraj/core/learn/windows.h"
#include "evtraj/core/util/atomic_file.h"
#include "evtraj/core/util/error.h"
#include "evtraj/core/util/parallel_for.h"
#include "evtraj/core/util/progress.h"
#include "evtraj/core/util/rng.h"

namespace evtraj {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using FloatBuffer = EndPointNet<float>::Buffer;

// DeriveSeed stream of the per-epoch shuffles (epoch e's order depends on (seed, e) alone).
constexpr uint64_t kEndPointShuffleStream = 0xE95F;
constexpr const char* kEndPointFormat = "evtraj-endpoint-model-1";

void CheckSet(const WindowSet& set, const EndPointShape& shape, const char* what) {
  EVTRAJ_CHECK(set.w_in == shape.w_in && set.w_out == 1, "end-point training: ", what,
               " windows are ", set.w_in, " -> ", set.w_out, " samples, the model expects ",
               shape.w_in, " -> 1 (MakeEndPointWindows)");
  EVTRAJ_CHECK(
      set.inputs.size() == set.size() * set.w_in * 3 && set.targets.size() == set.size() * 3,
      "end-point training: ", what, " window arrays do not match its ", set.size(), " windows");
}

const WindowSet& Normalised(const WindowSet& set, const Normalization& norm, WindowSet* storage) {
  if (set.normalized) return set;
  *storage = set;
  Normalize(*storage, norm);
  return *storage;
}

// Sum of squared errors of `set` (normalised) under `p`, in chunks over the pool's nets.
double SetSquaredError(const WindowSet& set, const FloatBuffer& p, int chunk, ThreadPool& pool,
                       std::vector<EndPointNet<float>>& nets) {
  const size_t n = set.size();
  if (n == 0) return 0;
  std::vector<size_t> index(n);
  std::iota(index.begin(), index.end(), 0);
  const int tasks = static_cast<int>((n + chunk - 1) / chunk);
  std::vector<double> sse(tasks, 0.0);
  pool.ParallelFor(tasks, [&](int64_t k, int w) {
    const size_t begin = static_cast<size_t>(k) * chunk;
    const size_t len = std::min<size_t>(chunk, n - begin);
    nets[w].LoadBatch(set.inputs.data(), set.targets.data(), {index.data() + begin, len});
    nets[w].Forward(p);
    sse[k] = nets[w].SquaredError();
  });
  return std::accumulate(sse.begin(), sse.end(), 0.0);
}

}  // namespace

void EndPointTrainOptions::Validate() const {
  EVTRAJ_CHECK(epochs >= 0, "end-point train options: epochs must be >= 0, got ", epochs);
  EVTRAJ_CHECK(batch_windows >= 1, "end-point train options: batch_windows must be >= 1, got ",
               batch_windows);
  EVTRAJ_CHECK(threads >= 1 && threads <= 256,
               "end-point train options: threads must be in [1, 256], got ", threads);
  EVTRAJ_CHECK(chunk_windows >= 1, "end-point train options: chunk_windows must be >= 1, got ",
               chunk_windows);
  adam.Validate();
}

EndPointTrainSummary TrainEndPointModel(const WindowSet& train, const WindowSet& validation,
                                        const EndPointTrainOptions& options, EndPointModel* model) {
  options.Validate();
  EVTRAJ_CHECK(model != nullptr, "end-point training: null model");
  const EndPointShape shape = model->shape;
  shape.Validate();
  CheckSet(train, shape, "training");
  EVTRAJ_CHECK(train.size() > 0, "end-point training: no training windows");
  if (validation.size() > 0) CheckSet(validation, shape, "validation");
  const Normalization norm = train.normalized ? train.normalization : ComputeNormalization(train);
  WindowSet train_store, val_store;
  const WindowSet& tn = Normalised(train, norm, &train_store);
  const WindowSet& vn =
      validation.size() > 0 ? Normalised(validation, norm, &val_store) : validation;
  if (model->params.empty()) model->params = InitEndPointParams(shape, options.seed);
  const size_t num_params = shape.parameter_count();
  EVTRAJ_CHECK(model->params.size() == num_params, "end-point training: the model has ",
               model->params.size(), " parameters, its shape needs ", num_params);

  EndPointTrainSummary summary;
  summary.ok = true;
  FloatBuffer p(model->params.begin(), model->params.end());
  FloatBuffer best = p;
  double best_loss = std::numeric_limits<double>::infinity();
  int best_epoch = 0;
  Adam<float> adam(num_params, options.adam);
  const int chunk = options.chunk_windows;
  const size_t n = tn.size();
  const int max_chunks = (std::min<int>(options.batch_windows, n) + chunk - 1) / chunk;
  ThreadPool pool(options.threads);
  std::vector<EndPointNet<float>> nets;
  for (int w = 0; w < options.threads; ++w) nets.emplace_back(shape, chunk);
  std::vector<FloatBuffer> grads(max_chunks, FloatBuffer(num_params));
  std::vector<double> chunk_sse(max_chunks);
  std::vector<size_t> order(n);

  Progress progress("train end point", static_cast<int64_t>(options.epochs) * n, "windows",
                    options.quiet);
  const auto start = std::chrono::steady_clock::now();
  for (int epoch = 0; epoch < options.epochs && summary.ok; ++epoch) {
    std::iota(order.begin(), order.end(), 0);
    Rng rng(DeriveSeed(options.seed, epoch, kEndPointShuffleStream));
    for (size_t i = n - 1; i > 0; --i) std::swap(order[i], order[rng.Below(i + 1)]);
    double epoch_sse = 0;
    for (size_t s = 0; s < n; s += options.batch_windows) {
      const size_t batch = std::min<size_t>(options.batch_windows, n - s);
      const int tasks = static_cast<int>((batch + chunk - 1) / chunk);
      const float scale = static_cast<float>(1.0 / (static_cast<double>(batch) * 3));
      pool.ParallelFor(tasks, [&](int64_t k, int w) {
        const size_t begin = s + static_cast<size_t>(k) * chunk;
        const size_t len = std::min<size_t>(chunk, s + batch - begin);
        nets[w].LoadBatch(tn.inputs.data(), tn.targets.data(), {order.data() + begin, len});
        nets[w].Backward(p, scale, grads[k]);
        chunk_sse[k] = nets[w].SquaredError();
      });
      // chunks summed in a fixed order: independent of the thread count.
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
    }
    if (!summary.ok) break;
    const double train_loss = epoch_sse / (static_cast<double>(n) * 3);
    const double val_loss = vn.size() > 0 ? SetSquaredError(vn, p, chunk, pool, nets) /
                                                (static_cast<double>(vn.size()) * 3)
                                          : train_loss;
    summary.train_loss.push_back(train_loss);
    summary.val_loss.push_back(val_loss);
    summary.epochs_done = epoch + 1;
    if (val_loss < best_loss) {
      best_loss = val_loss;
      best_epoch = epoch + 1;
      best = p;
    }
    char note[160];
    std::snprintf(note, sizeof note, "epoch %d/%d  loss %.5g  val %.5g  best %.5g @%d", epoch + 1,
                  options.epochs, train_loss, val_loss, best_loss, best_epoch);
    progress.SetNote(note);
    progress.Advance(static_cast<int64_t>(n));
  }
  progress.Finish();
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  summary.best_epoch = best_epoch;
  summary.best_val_loss = best_loss;
  const FloatBuffer& kept = best_epoch > 0 ? best : p;
  model->params.assign(kept.begin(), kept.end());
  model->normalization = norm;
  model->epochs_done = summary.epochs_done;
  model->best_epoch = best_epoch;
  model->best_val_loss = best_loss;
  model->seed = options.seed;
  model->train_windows = n;
  return summary;
}

std::vector<double> PredictEndPoints(const EndPointModel& model, const WindowSet& windows) {
  EVTRAJ_CHECK(!windows.normalized, "PredictEndPoints: windows must be in original units");
  CheckSet(windows, model.shape, "prediction");
  EVTRAJ_CHECK(model.params.size() == model.shape.parameter_count(),
               "PredictEndPoints: the model has ", model.params.size(),
               " parameters, its shape needs ", model.shape.parameter_count());
  WindowSet normalised = windows;
  Normalize(normalised, model.normalization);
  const int chunk = 256;
  EndPointNet<float> net(model.shape, chunk);
  const FloatBuffer p(model.params.begin(), model.params.end());
  std::vector<double> out(windows.size() * 3);
  std::vector<size_t> index(chunk);
  for (size_t s = 0; s < windows.size(); s += chunk) {
    const size_t len = std::min<size_t>(chunk, windows.size() - s);
    std::iota(index.begin(), index.begin() + len, s);
    net.LoadBatch(normalised.inputs.data(), nullptr, {index.data(), len});
    net.Forward(p);
    net.CopyOutputs(out.data() + s * 3);
  }
  DenormalizePredictions(out, model.normalization);
  return out;
}

void SaveEndPointModel(const EndPointModel& model, const fs::path& path) {
  const fs::path file = fs::is_directory(path) ? path / "endpoint_model.json" : path;
  json j;
  j["format"] = kEndPointFormat;
  j["shape"] = {{"w_in", model.shape.w_in}, {"hidden_size", model.shape.hidden_size}};
  j["normalization"] = NormalizationToJson(model.normalization);
  j["params"] = model.params;  // nlohmann writes doubles with round-trip precision
  j["training"] = {{"epochs_done", model.epochs_done},
                   {"best_epoch", model.best_epoch},
                   {"best_val_loss",
                    std::isfinite(model.best_val_loss) ? json(model.best_val_loss) : json(nullptr)},
                   {"seed", model.seed},
                   {"train_windows", model.train_windows}};
  WriteFileAtomic(file, j.dump(1) + "\n");
}

EndPointModel LoadEndPointModel(const fs::path& path) {
  const fs::path file = fs::is_directory(path) ? path / "endpoint_model.json" : path;
  const std::string where = file.string();
  const std::string text = ReadFile(file);
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    Fail(where, ": invalid JSON at byte ", e.byte, ": ", e.what());
  }
  EVTRAJ_CHECK(j.is_object() && j.contains("format") && j["format"] == kEndPointFormat, where,
               ": field .format: expected \"", kEndPointFormat, "\" (an end-point model file)");
  EndPointModel m;
  try {
    const json& s = j.at("shape");
    m.shape.w_in = s.at("w_in").get<int>();
    m.shape.hidden_size = s.at("hidden_size").get<int>();
    m.params = j.at("params").get<std::vector<double>>();
    const json& t = j.at("training");
    m.epochs_done = t.at("epochs_done").get<int>();
    m.best_epoch = t.at("best_epoch").get<int>();
    m.best_val_loss = t.at("best_val_loss").is_null() ? std::numeric_limits<double>::infinity()
                                                      : t.at("best_val_loss").get<double>();
    m.seed = t.at("seed").get<uint64_t>();
    m.train_windows = t.at("train_windows").get<size_t>();
  } catch (const json::exception& e) {
    Fail(where, ": fields .shape/.params/.training: ", e.what());
  }
  try {
    m.shape.Validate();
  } catch (const Error& e) {
    Fail(where, ": field .shape: ", e.what());
  }
  EVTRAJ_CHECK(j.contains("normalization"), where, ": missing field .normalization");
  m.normalization = NormalizationFromJson(j["normalization"], where);
  EVTRAJ_CHECK(m.params.size() == m.shape.parameter_count(), where, ": field .params has ",
               m.params.size(), " values, the shape needs ", m.shape.parameter_count());
  for (size_t i = 0; i < m.params.size(); ++i)
    EVTRAJ_CHECK(std::isfinite(m.params[i]), where, ": field .params[", i, "] is not finite");
  return m;
}

}  // namespace evtraj

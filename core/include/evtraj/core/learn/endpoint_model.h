// The direct end-point model (endpoint_net.h): what a model file holds, its training (our Adam,
// minibatches, best-on-validation weights) and batched inference.
#pragma once

#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "evtraj/core/learn/adam.h"
#include "evtraj/core/learn/endpoint_net.h"
#include "evtraj/core/learn/window.h"

namespace evtraj {

struct EndPointModel {
  EndPointShape shape;
  // Inputs (x, y, dT) and targets (end x, end y, time left ms): WindowSet conventions.
  Normalization normalization;
  // Flat parameters in EndPointParamLayout(shape) order.
  std::vector<double> params;
  // Provenance: epochs run, the (1-based) epoch kept and its validation loss (normalised MSE).
  int epochs_done = 0;
  int best_epoch = 0;
  double best_val_loss = std::numeric_limits<double>::infinity();
  uint64_t seed = 0;
  size_t train_windows = 0;
};

struct EndPointTrainOptions {
  // Passes over the training windows. Default 60.
  int epochs = 60;
  // Windows per Adam step. Default 128 (the paper's batch).
  int batch_windows = 128;
  // Adam: lr 0.01 (the paper), beta1 0.9, beta2 0.999, eps 1e-8.
  AdamOptions adam;
  // Seeds the initial weights (when the model has none) and the per-epoch shuffles.
  uint64_t seed = 1;
  // Worker threads. Results do not depend on it: chunks of chunk_windows are computed alone and
  // summed in a fixed order. Default 2.
  int threads = 2;
  // Windows per chunk (results depend on it). Default 64.
  int chunk_windows = 64;
  // No progress lines on stderr.
  bool quiet = false;

  // Throws evtraj::Error naming the offending field.
  void Validate() const;
};

// What a training did (it never dies halfway on a numeric failure: the best weights so far stay).
struct EndPointTrainSummary {
  bool ok = false;
  std::string message;
  int epochs_done = 0;
  int best_epoch = 0;
  double best_val_loss = 0;
  std::vector<double> train_loss;
  std::vector<double> val_loss;
  double seconds = 0;
};

// Trains `model` on end-point windows (endpoint_windows.h: w_out = 1, original units or
// normalised), keeping the epoch with the lowest loss on `validation` (may be empty: then the
// training loss). The normalisation is computed on `train` when it is in original units.
// model->shape gives w_in (must match) and the hidden size; empty params are initialised from
// options.seed. Deterministic for (data, options), whatever options.threads.
EndPointTrainSummary TrainEndPointModel(const WindowSet& train, const WindowSet& validation,
                                        const EndPointTrainOptions& options, EndPointModel* model);

// Predictions [n][3] (end x px, end y px, time left ms) for every window of `windows` (original
// units), float inference in batches.
std::vector<double> PredictEndPoints(const EndPointModel& model, const WindowSet& windows);

// Model file: one JSON document (shape, normalisation, params, provenance), written atomically.
// `path` is a file, or a folder holding endpoint_model.json. Load errors name the file and field.
void SaveEndPointModel(const EndPointModel& model, const std::filesystem::path& path);
EndPointModel LoadEndPointModel(const std::filesystem::path& path);

}  // namespace evtraj

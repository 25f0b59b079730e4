// Training of the seq2seq LSTM: full BPTT, MSE, Adam, minibatches, best-on-validation weights,
// atomic per-epoch checkpoints and bit-identical resume.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "evtraj/core/learn/adam.h"
#include "evtraj/core/learn/seq2seq_model.h"
#include "evtraj/core/learn/window.h"

namespace evtraj {

struct TrainOptions {
  // Passes over the training windows. Default 200 (the paper).
  int epochs = 200;
  // Windows per Adam step. Default 128 (the paper).
  int batch_windows = 128;
  // Adam: lr 0.01 (the paper), beta1 0.9, beta2 0.999, eps 1e-8.
  AdamOptions adam;
  // Seeds the initial weights (when the model has none) and the per-epoch shuffles.
  uint64_t seed = 1;
  // Worker threads (the batch's chunks are spread over them). Default 2. Results do not depend
  // on it: each chunk's gradient is computed alone and the chunks are summed in a fixed order.
  int threads = 2;
  // Windows per chunk, the unit of work of one thread (results depend on it; default 64).
  int chunk_windows = 64;
  // Folder for the per-epoch checkpoint (checkpoint.json + checkpoint.bin); empty = none.
  std::filesystem::path checkpoint_dir;
  // Continue from the checkpoint in checkpoint_dir when there is one (else start afresh).
  bool resume = false;
  // Fine-tuning: the model's weights *and its normalisation* are the starting point. The sets
  // are normalised with the model's normalisation (so the weights see inputs in the units they
  // were trained on, not the new data's statistics), and the initial weights compete as epoch 0
  // on validation, so fine-tuning can only keep or lower the validation loss.
  bool fine_tune = false;
  // No progress lines on stderr.
  bool quiet = false;

  // Throws evtraj::Error naming the offending field.
  void Validate() const;
};

// What a training run did (ceres-style): it never dies halfway on a numeric failure.
struct TrainSummary {
  bool ok = false;
  std::string message;
  // Epochs run in total (including those before a resume) and the epoch (1-based) kept.
  int epochs_done = 0;
  int best_epoch = 0;
  // Losses are MSE on normalised values, per epoch (train: mean over the epoch's batches as
  // they were trained; validation: after the epoch; = train loss when there is no validation set).
  double best_val_loss = 0;
  std::vector<double> train_loss;
  std::vector<double> val_loss;
  bool resumed = false;
  // Wall time and training throughput of this call (forward + backward + Adam).
  double seconds = 0;
  double windows_per_second = 0;

  std::string BriefReport() const;
};

// Trains `model` on `train`, picking the epoch with the lowest loss on `validation` (may be
// empty). The sets are used as they are when normalised, else normalised with
// train.normalization (as windows.h's BuildDataset leaves them). `model->shape` gives the
// architecture (w_in, w_out must match the sets); `model->params` are the initial weights, or
// InitParams(shape, seed) when empty. On return the model holds the best weights, the
// normalisation and the training record.
TrainSummary Train(const WindowSet& train, const WindowSet& validation, const TrainOptions& options,
                   Seq2SeqModel* model);

// MSE (normalised units) of `model` on normalised `windows` with float inference.
double ValidationLoss(const Seq2SeqModel& model, const WindowSet& windows, int threads = 1);

}  // namespace evtraj

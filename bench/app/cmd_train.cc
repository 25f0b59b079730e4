// `evtraj train`: the seq2seq LSTM on a folder of sampled trajectories (split by throw, x-flip
// augmentation, normalised on the training split), best-on-validation weights to a model folder.
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "app/cli_checks.h"
#include "app/commands.h"
#include "app/lstm_cli.h"
#include "evtraj/core/learn/model_file.h"
#include "evtraj/core/learn/predictor.h"
#include "evtraj/core/learn/trainer.h"
#include "evtraj/core/learn/windows.h"
#include "evtraj/core/util/atomic_file.h"

namespace evtraj::app {

namespace {

struct TrainCommandOptions {
  std::filesystem::path in_dir;
  std::filesystem::path out_dir;
  TrainOptions train;
  Seq2SeqShape shape;
  std::string decoder = "repeat";
  std::string split = "470/20/10";
  bool flip_x = true;
  int width_px = kAtisWidthPx;
  // A trained model to start from (pretrain -> fine-tune); empty = fresh weights.
  std::filesystem::path init_dir;
};

void RunTrain(TrainCommandOptions o) {
  o.shape.decoder = ParseDecoderInput(o.decoder);
  o.shape.Validate();
  o.train.checkpoint_dir = o.out_dir;
  o.train.Validate();

  DatasetOptions data;
  data.windows.w_in = o.shape.w_in;
  data.windows.w_out = o.shape.w_out;
  ParseSplit(o.split, &data.split);
  data.split.seed = o.train.seed;
  data.flip_x = o.flip_x;
  data.width_px = o.width_px;
  const Dataset dataset = BuildDataset(ReadTrackDir(o.in_dir), data);
  std::fprintf(stderr, "train: %zu/%zu/%zu throws -> %zu/%zu/%zu windows (train/val/test)\n",
               dataset.split.train.size(), dataset.split.validation.size(),
               dataset.split.test.size(), dataset.train.size(), dataset.validation.size(),
               dataset.test.size());

  Seq2SeqModel model;
  model.shape = o.shape;
  if (!o.init_dir.empty()) {
    // fine-tuning: the initial model's weights (its shape must be the one asked for)
    model = LoadModel(o.init_dir);
    o.train.fine_tune = true;
    EVTRAJ_CHECK(model.shape.w_in == o.shape.w_in && model.shape.w_out == o.shape.w_out &&
                     model.shape.hidden_size == o.shape.hidden_size &&
                     model.shape.decoder == o.shape.decoder,
                 "--init ", o.init_dir.string(), ": the model has w_in ", model.shape.w_in,
                 ", w_out ", model.shape.w_out, ", hidden ", model.shape.hidden_size, ", decoder ",
                 DecoderInputName(model.shape.decoder), "; expected ", o.shape.w_in, ", ",
                 o.shape.w_out, ", ", o.shape.hidden_size, ", ", DecoderInputName(o.shape.decoder),
                 " (pass the same --w-in/--w-out/--hidden/--decoder)");
    std::fprintf(stderr, "train: starting from the weights of %s\n", o.init_dir.string().c_str());
  }
  const TrainSummary summary = Train(dataset.train, dataset.validation, o.train, &model);
  SaveModel(model, o.out_dir);
  std::fprintf(stderr, "train: %s\n", summary.BriefReport().c_str());

  nlohmann::json report = {{"ok", summary.ok},
                           {"message", summary.message},
                           {"epochs_done", summary.epochs_done},
                           {"best_epoch", summary.best_epoch},
                           {"best_val_loss", summary.best_val_loss},
                           {"train_loss", summary.train_loss},
                           {"val_loss", summary.val_loss},
                           {"seconds", summary.seconds},
                           {"windows_per_second", summary.windows_per_second},
                           {"train_windows", dataset.train.size()},
                           {"validation_windows", dataset.validation.size()},
                           {"test_windows", dataset.test.size()}};
  if (dataset.test.size() > 0) {
    const PredictionErrors e = EvaluateModel(model, dataset.test);
    report["test"] = {{"spatial_rmse_px", e.spatial_rmse_px},
                      {"temporal_rmse_ms", e.temporal_rmse_ms},
                      {"final_spatial_rmse_px", e.final_spatial_rmse_px},
                      {"final_temporal_rmse_ms", e.final_temporal_rmse_ms},
                      {"windows", e.windows}};
    std::fprintf(stderr, "train: test split: spatial RMSE %.3f px, temporal RMSE %.3f ms\n",
                 e.spatial_rmse_px, e.temporal_rmse_ms);
  }
  WriteFileAtomic(o.out_dir / "train_summary.json", report.dump(2) + "\n");
  EVTRAJ_CHECK(summary.ok, "training failed: ", summary.message);
}

}  // namespace

void AddTrainCommand(CLI::App& app) {
  auto o = std::make_shared<TrainCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "train",
      "Train the seq2seq LSTM on sampled trajectories; writes MODEL_DIR/model.json, "
      "weights.bin, checkpoint.* and train_summary.json");
  cmd->add_option("--in", o->in_dir, "Folder of sampled trajectory CSVs (required)")->required();
  cmd->add_option("--out", o->out_dir, "Model folder to write (required)")->required();
  cmd->add_option("--init", o->init_dir,
                  "Model folder to start from, e.g. one trained on synthetic throws, to fine-tune "
                  "on --in with its own normalisation; its weights compete as epoch 0 on "
                  "validation (empty = fresh weights; use a smaller --lr, e.g. 0.001)");
  cmd->add_option("--epochs", o->train.epochs, "Training epochs");
  cmd->add_option("--batch", o->train.batch_windows, "Windows per Adam step");
  cmd->add_option("--lr", o->train.adam.learning_rate, "Adam learning rate");
  cmd->add_option("--hidden", o->shape.hidden_size, "LSTM hidden size, units");
  cmd->add_option("--w-in", o->shape.w_in, "Input window, samples");
  cmd->add_option("--w-out", o->shape.w_out, "Predicted points per window");
  cmd->add_option("--decoder", o->decoder, "Decoder input: repeat | ar | zeros");
  cmd->add_option("--seed", o->train.seed, "Seed of the initial weights, shuffles and split")
      ->check(SeedRange());
  cmd->add_option("--threads", o->train.threads, "Worker threads; results do not depend on it");
  cmd->add_option("--chunk", o->train.chunk_windows,
                  "Windows per thread work unit; results depend on it");
  cmd->add_flag("--resume", o->train.resume,
                "Continue from MODEL_DIR/checkpoint.json when present");
  cmd->add_option("--split", o->split, "Train/validation/test proportions of the throws");
  cmd->add_option("--flip-x", o->flip_x, "Add each throw's mirror image in the same split");
  cmd->add_option("--width", o->width_px, "Image width for the flip, px");
  cmd->add_flag("--quiet", o->train.quiet, "No progress lines on stderr");
  cmd->callback([o] { RunTrain(*o); });
}

}  // namespace evtraj::app

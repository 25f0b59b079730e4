// Training: a small model learns bouncing parabolas; runs are deterministic whatever the thread
// count; a resumed run equals an uninterrupted one bit for bit; the best epoch is kept.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <vector>

#include "evtraj/core/learn/model_file.h"
#include "evtraj/core/learn/predictor.h"
#include "evtraj/core/learn/trainer.h"
#include "evtraj/core/learn/windows.h"
#include "evtraj/core/util/error.h"
#include "lstm_test_data.h"

namespace evtraj {
namespace {

namespace fs = std::filesystem;

struct Data {
  WindowSet train, val, test;
};

// 50/5/5 tracks of 80 samples; train and validation normalised by the training statistics,
// test left in original units.
Data MakeData(int w_in, int w_out, int tracks = 60) {
  const auto all = testing::BouncingParabolas(tracks, 80, 3);
  const int n_val = tracks / 12;
  std::vector<Track> train(all.begin(), all.end() - 2 * n_val);
  std::vector<Track> val(all.end() - 2 * n_val, all.end() - n_val);
  std::vector<Track> test(all.end() - n_val, all.end());
  Data d{testing::Windows(train, w_in, w_out), testing::Windows(val, w_in, w_out),
         testing::Windows(test, w_in, w_out)};
  const Normalization norm = ComputeNormalization(d.train);
  Normalize(d.train, norm);
  Normalize(d.val, norm);
  d.test.normalization = norm;
  return d;
}

Seq2SeqModel SmallModel(int w_in, int w_out, int hidden) {
  Seq2SeqModel model;
  model.shape.w_in = w_in;
  model.shape.w_out = w_out;
  model.shape.hidden_size = hidden;
  return model;
}

fs::path TempDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("evtraj_lstm_train_" + name);
  fs::remove_all(dir);
  return dir;
}

TEST(LstmTrain, LearnsBouncingParabolas) {
  const Data d = MakeData(10, 10);
  Seq2SeqModel model = SmallModel(10, 10, 16);
  TrainOptions options;
  options.epochs = 60;
  options.quiet = true;
  const TrainSummary summary = Train(d.train, d.val, options, &model);
  ASSERT_TRUE(summary.ok) << summary.message;
  EXPECT_EQ(summary.epochs_done, 60);

  // baseline: the ball stays where it was last seen, arriving at the mean sample interval.
  std::vector<double> still(d.test.size() * 10 * 3);
  for (size_t w = 0; w < d.test.size(); ++w) {
    const double* last = d.test.input(w) + 9 * 3;
    for (int k = 0; k < 10; ++k) {
      still[(w * 10 + k) * 3] = last[0];
      still[(w * 10 + k) * 3 + 1] = last[1];
      still[(w * 10 + k) * 3 + 2] = 4.5 * (k + 1);
    }
  }
  const PredictionErrors base = ComputeErrors(d.test, still);
  const PredictionErrors err = EvaluateModel(model, d.test);
  std::printf(
      "test windows %zu: spatial RMSE %.2f px (still %.2f px), temporal RMSE %.3f ms "
      "(still %.3f), final point %.2f px\n",
      err.windows, err.spatial_rmse_px, base.spatial_rmse_px, err.temporal_rmse_ms,
      base.temporal_rmse_ms, err.final_spatial_rmse_px);
  // measured 2.47 px (still 12.4 px) after 60 epochs.
  EXPECT_LT(err.spatial_rmse_px, 3.0);
  EXPECT_LT(err.spatial_rmse_px, 0.25 * base.spatial_rmse_px);
  // the sample intervals are i.i.d., so the mean interval (the baseline's) is the best possible
  // time-of-arrival guess: the model must come close to it.
  EXPECT_LT(err.temporal_rmse_ms, 1.15 * base.temporal_rmse_ms);
  EXPECT_LT(summary.val_loss.back(), 0.2 * summary.val_loss.front());
}

TEST(LstmTrain, SameResultWhateverTheThreadCount) {
  const Data d = MakeData(6, 8, 24);
  TrainOptions options;
  options.epochs = 2;
  options.batch_windows = 128;
  options.chunk_windows = 32;
  options.quiet = true;
  std::vector<std::vector<double>> results;
  for (int threads : {1, 2, 3, 2}) {
    options.threads = threads;
    Seq2SeqModel model = SmallModel(6, 8, 8);
    const TrainSummary s = Train(d.train, d.val, options, &model);
    ASSERT_TRUE(s.ok);
    results.push_back(model.params);
    results.back().push_back(s.val_loss.back());
  }
  for (size_t k = 1; k < results.size(); ++k) EXPECT_EQ(results[k], results[0]) << k;
}

TEST(LstmTrain, ResumeEqualsUninterruptedRun) {
  const Data d = MakeData(6, 8, 24);
  TrainOptions options;
  options.batch_windows = 100;
  options.chunk_windows = 32;
  options.quiet = true;

  options.epochs = 5;
  const fs::path full_dir = TempDir("full");
  options.checkpoint_dir = full_dir;
  Seq2SeqModel full = SmallModel(6, 8, 8);
  const TrainSummary s_full = Train(d.train, d.val, options, &full);
  ASSERT_TRUE(s_full.ok);

  options.checkpoint_dir = TempDir("parts");
  options.epochs = 2;
  Seq2SeqModel part = SmallModel(6, 8, 8);
  ASSERT_TRUE(Train(d.train, d.val, options, &part).ok);
  options.epochs = 5;
  options.resume = true;
  Seq2SeqModel resumed = SmallModel(6, 8, 8);
  const TrainSummary s_resumed = Train(d.train, d.val, options, &resumed);
  ASSERT_TRUE(s_resumed.ok);
  EXPECT_TRUE(s_resumed.resumed);

  EXPECT_EQ(resumed.params, full.params);
  EXPECT_EQ(s_resumed.train_loss, s_full.train_loss);
  EXPECT_EQ(s_resumed.val_loss, s_full.val_loss);
  EXPECT_EQ(s_resumed.best_epoch, s_full.best_epoch);
  // the checkpoints agree too (current weights and optimiser state).
  const auto a = LoadCheckpoint(full_dir);
  const auto b = LoadCheckpoint(options.checkpoint_dir);
  EXPECT_EQ(a.model.params, b.model.params);
  EXPECT_EQ(a.adam_m, b.adam_m);
  EXPECT_EQ(a.adam_v, b.adam_v);
  EXPECT_EQ(a.adam_step, b.adam_step);

  // a checkpoint trained with other options is refused.
  options.seed = 99;
  Seq2SeqModel other = SmallModel(6, 8, 8);
  EXPECT_THROW(Train(d.train, d.val, options, &other), Error);
}

TEST(LstmTrain, KeepsTheBestEpoch) {
  const Data d = MakeData(6, 8, 24);
  TrainOptions options;
  options.epochs = 6;
  options.adam.learning_rate = 0.05;  // noisy enough that the last epoch is not always the best
  options.quiet = true;
  Seq2SeqModel model = SmallModel(6, 8, 8);
  const TrainSummary s = Train(d.train, d.val, options, &model);
  ASSERT_TRUE(s.ok);
  const auto best = std::min_element(s.val_loss.begin(), s.val_loss.end());
  EXPECT_EQ(s.best_epoch, 1 + (best - s.val_loss.begin()));
  EXPECT_EQ(s.best_val_loss, *best);
  EXPECT_NEAR(ValidationLoss(model, d.val), *best, 1e-5 * *best);
  EXPECT_EQ(model.training.best_epoch, s.best_epoch);
}

// Fine-tuning starts from the model's weights in the model's own units, and never ends worse on
// validation than it started.
TEST(LstmTrain, FineTuneKeepsTheModelsNormalisationAndItsWeightsWhenBest) {
  const Data d = MakeData(6, 8, 24);
  TrainOptions options;
  options.epochs = 8;
  options.quiet = true;
  Seq2SeqModel pretrained = SmallModel(6, 8, 8);
  ASSERT_TRUE(Train(d.train, d.val, options, &pretrained).ok);

  // new data, shifted 40 px: its own statistics differ from the pretraining's
  auto tracks = testing::BouncingParabolas(24, 80, 7);
  for (auto& track : tracks)
    for (auto& s : track) s.u_px += 40;
  const std::vector<Track> train(tracks.begin(), tracks.end() - 4),
      val(tracks.end() - 4, tracks.end());
  WindowSet new_train = testing::Windows(train, 6, 8), new_val = testing::Windows(val, 6, 8);
  new_train.normalization = ComputeNormalization(new_train);
  new_val.normalization = new_train.normalization;
  ASSERT_NE(new_train.normalization.input_mean[0], pretrained.normalization.input_mean[0]);

  WindowSet val_in_model_units = new_val;
  Normalize(val_in_model_units, pretrained.normalization);
  const double initial_loss = ValidationLoss(pretrained, val_in_model_units);

  options.fine_tune = true;
  options.epochs = 3;
  options.adam.learning_rate = 0.001;
  Seq2SeqModel tuned = pretrained;
  const TrainSummary gentle = Train(new_train, new_val, options, &tuned);
  ASSERT_TRUE(gentle.ok) << gentle.message;
  EXPECT_EQ(tuned.normalization.input_mean, pretrained.normalization.input_mean);
  EXPECT_EQ(tuned.normalization.target_std, pretrained.normalization.target_std);
  EXPECT_LE(gentle.best_val_loss, initial_loss);
  EXPECT_NEAR(ValidationLoss(tuned, val_in_model_units), gentle.best_val_loss,
              1e-5 * gentle.best_val_loss);

  // steps so large that every epoch is worse: the pretrained weights are kept as epoch 0
  options.adam.learning_rate = 1.0;
  Seq2SeqModel wrecked = pretrained;
  const TrainSummary s = Train(new_train, new_val, options, &wrecked);
  EXPECT_EQ(s.best_epoch, 0);
  ASSERT_EQ(s.val_loss.size(), 3u);
  for (double loss : s.val_loss) EXPECT_GT(loss, initial_loss);
  EXPECT_EQ(wrecked.params, pretrained.params);

  // sets normalised with another normalisation are refused, and so is a model without weights
  WindowSet other = new_train;
  Normalize(other, new_train.normalization);
  EXPECT_THROW(Train(other, new_val, options, &wrecked), Error);
  Seq2SeqModel empty = SmallModel(6, 8, 8);
  EXPECT_THROW(Train(new_train, new_val, options, &empty), Error);
}

TEST(LstmTrain, RejectsBadInput) {
  const Data d = MakeData(6, 8, 24);
  TrainOptions options;
  options.quiet = true;
  options.epochs = 1;
  Seq2SeqModel wrong = SmallModel(7, 8, 8);
  EXPECT_THROW(Train(d.train, d.val, options, &wrong), Error);
  Seq2SeqModel model = SmallModel(6, 8, 8);
  options.batch_windows = 0;
  EXPECT_THROW(Train(d.train, d.val, options, &model), Error);
  options.batch_windows = 128;
  options.resume = true;  // without a checkpoint folder
  EXPECT_THROW(Train(d.train, d.val, options, &model), Error);
}

}  // namespace
}  // namespace evtraj

// The learning stages: trainings with their evaluations, the baselines, sim-to-real and the
// recorded Fig. 5a sweep. Each takes a run's RunWindows (sampled and windowed once).

#include <cmath>
#include <cstdio>

#include "aggregate.h"
#include "evtraj/core/learn/baselines.h"
#include "evtraj/core/learn/metrics.h"
#include "evtraj/core/learn/model_file.h"
#include "evtraj/core/learn/predictor.h"
#include "evtraj/core/learn/stats.h"
#include "evtraj/core/learn/trainer.h"
#include "evtraj/core/util/error.h"
#include "evtraj/study/options_json.h"
#include "evtraj/study/score.h"
#include "stage_util.h"
#include "stages.h"

namespace evtraj::study {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

// What a run trained on: its sampling, rates and window counts.
json RunSummary(const RunSpec& run, const std::vector<Track>& sampled, const Dataset& dataset) {
  return {{"label", run.Label()},
          {"strategy", run.strategy},
          {"parameter", run.parameter},
          {"w_in", run.w_in},
          {"w_out", run.w_out},
          {"rates", RatesToJson(ComputeRateStats(sampled))},
          {"windows",
           {{"train", dataset.train.size()},
            {"validation", dataset.validation.size()},
            {"test", dataset.test.size()}}}};
}

json SplitJson(const Split& split) {
  return {{"train", split.train}, {"validation", split.validation}, {"test", split.test}};
}

json BootstrapJson(const BenchConfig& c) {
  const BootstrapOptions b = StudyBootstrap(c);
  return {{"resamples", b.resamples},
          {"level", b.level},
          {"seed", b.seed},
          {"method", b.method == IntervalMethod::kBca ? "bca" : "percentile"}};
}

// The LSTM's score on `set` (original units); {} for an empty set.
json EvaluateLstm(const BenchConfig& c, const Seq2SeqModel& model, const WindowSet& set) {
  json out = json::object();
  if (set.size() > 0) out["lstm"] = ScoreJson(c, set, PredictWindows(model, set));
  return out;
}

// The two baselines on `set`, the ballistic one with `ballistic`'s fitted table line and gravity.
json EvaluateBaselines(const BenchConfig& c, const WindowSet& set,
                       const BallisticOptions& ballistic) {
  json out = json::object();
  if (set.size() == 0) return out;
  out["constant_velocity"] = ScoreJson(c, set, PredictConstantVelocity(set));
  out["ballistic"] = ScoreJson(c, set, PredictBallistic(set, ballistic));
  return out;
}

// The ballistic baseline's free parameters fitted on training windows, as JSON (finite only).
BallisticOptions FitBallistic(const WindowSet& train, double restitution, json* fitted) {
  BallisticOptions b;
  b.restitution = restitution;
  b.table_line_px = train.size() > 0 ? EstimateTableLinePx(train) : NAN;
  b.gravity_px_per_ms2 = train.size() > 0 ? EstimateGravityPxPerMs2(train) : NAN;
  *fitted = {{"restitution", restitution}};
  if (std::isfinite(b.table_line_px)) (*fitted)["table_line_px"] = b.table_line_px;
  if (std::isfinite(b.gravity_px_per_ms2)) (*fitted)["gravity_px_per_ms2"] = b.gravity_px_per_ms2;
  return b;
}

}  // namespace

// The training options of a stage; checkpoints live outside the stage directory, which an
// interrupted stage empties, so an interrupted training resumes from its last epoch.
TrainOptions ToTrainOptions(const StageContext& context, const StageKey* key, uint64_t seed) {
  const TrainingConfig& c = context.config->training;
  TrainOptions t;
  t.epochs = c.epochs;
  t.batch_windows = c.batch;
  t.adam.learning_rate = c.learning_rate;
  t.seed = seed;
  t.threads = c.threads;
  if (key != nullptr) {
    t.checkpoint_dir = context.cache->root() / "checkpoints" / (key->stage + "-" + key->hash);
    t.resume = true;
  }
  t.quiet = context.quiet;
  return t;
}

Seq2SeqShape ModelShape(const TrainingConfig& c, const RunSpec& run) {
  Seq2SeqShape shape;
  shape.hidden_size = c.hidden;
  shape.w_in = run.w_in;
  shape.w_out = run.w_out;
  shape.decoder = ParseDecoderInput(c.decoder);
  return shape;
}

namespace {

Seq2SeqModel NewModel(const TrainingConfig& c, const RunSpec& run) {
  Seq2SeqModel model;
  model.shape = ModelShape(c, run);
  return model;
}

// Everything a training's result depends on.
// The fine-tuning of a pretrained model on the recorded throws (checkpoint and resume are set by
// the stage).
TrainOptions FineTuneOptions(const StageContext& context, uint64_t seed, double learning_rate) {
  const RecordedConfig& r = context.config->recorded;
  TrainOptions t = ToTrainOptions(context, nullptr, seed);
  t.adam.learning_rate = learning_rate;
  if (r.finetune_epochs > 0) t.epochs = r.finetune_epochs;
  t.fine_tune = true;
  return t;
}

json TrainingOptionsJson(const StageContext& context, const RunSpec& run, uint64_t seed) {
  return {{"train", ToTrainOptions(context, nullptr, seed)},
          {"model", ModelShape(context.config->training, run)},
          {"bootstrap", BootstrapJson(*context.config)}};
}

json BaselineOptionsJson(const BenchConfig& c) {
  BallisticOptions b;
  b.restitution = c.baselines.restitution;
  return {{"restitution", b.restitution},
          {"bounce_prominence_px", b.bounce_prominence_px},
          {"min_fit_samples", b.min_fit_samples},
          {"constant_velocity_fit_samples", ConstantVelocityOptions{}.fit_samples},
          {"bootstrap", BootstrapJson(c)}};
}

// One training, its model saved as <dir>/<name> and its checkpoint removed (the stage is about
// to be marked complete).
TrainSummary TrainAndSave(const TrainOptions& options, const WindowSet& train,
                          const WindowSet& validation, const fs::path& path, Seq2SeqModel* model) {
  const TrainSummary trained = Train(train, validation, options, model);
  SaveModel(*model, path);
  fs::remove_all(options.checkpoint_dir);
  return trained;
}

}  // namespace

StageKey TrainKey(const BenchConfig& c, const StageKey& tracked, const std::string& recorded_hash,
                  const RunSpec& run, uint64_t seed) {
  StageContext context{&c, nullptr, "", true, 0};
  json options = RunOptionsJson(c, run);
  options["training"] = TrainingOptionsJson(context, run, seed);
  return KeyOf("train", RunInputsJson(tracked.hash, recorded_hash), std::move(options), kLearnCode);
}

StageOutput TrainStage(const StageContext& context, const StageOutput& tracked,
                       const std::string& recorded_hash, const RunWindows& w, uint64_t seed) {
  const BenchConfig& c = *context.config;
  const RunSpec& run = w.run;
  StageKey key = TrainKey(c, tracked.key, recorded_hash, run, seed);
  const TrainOptions train_options = ToTrainOptions(context, &key, seed);
  return RunCached(context, std::move(key), [&](const fs::path& dir) {
    const Dataset& dataset = w.synthetic;
    EVTRAJ_CHECK(
        dataset.train.size() > 0, "run ", run.Label(),
        ": no training windows — the sampled trajectories are shorter than w_in + w_out + 1 = ",
        run.w_in + run.w_out + 1, " samples");
    if (!context.quiet) {
      std::fprintf(stderr, "run %s seed %llu: %zu train / %zu validation / %zu test windows\n",
                   run.Label().c_str(), static_cast<unsigned long long>(seed), dataset.train.size(),
                   dataset.validation.size(), dataset.test.size());
    }
    Seq2SeqModel model = NewModel(c.training, run);
    const TrainSummary trained =
        TrainAndSave(train_options, dataset.train, dataset.validation, dir / "model", &model);

    json summary = RunSummary(run, w.sampled, dataset);
    summary["seed"] = seed;
    summary["split"] = SplitJson(dataset.split);
    summary["training"] = TrainingToJson(trained);
    // The baselines are their own stage (BaselineStage), evaluated on the same windows.
    summary["test"] = EvaluateLstm(c, model, dataset.test);
    if (!w.recorded_sampled.empty()) {
      summary["recorded"] = EvaluateLstm(c, model, w.recorded_all);
      summary["recorded_rates"] = RatesToJson(ComputeRateStats(w.recorded_sampled));
    }
    return summary;
  });
}

StageOutput BaselineStage(const StageContext& context, const StageOutput& tracked,
                          const std::string& recorded_hash, const RunWindows& w) {
  const BenchConfig& c = *context.config;
  json options = RunOptionsJson(c, w.run);
  options["baselines"] = BaselineOptionsJson(c);
  StageKey key = KeyOf("baselines", RunInputsJson(tracked.key.hash, recorded_hash),
                       std::move(options), kLearnCode);
  return RunCached(context, std::move(key), [&](const fs::path&) {
    json fitted;
    const BallisticOptions ballistic =
        FitBallistic(w.synthetic.train, c.baselines.restitution, &fitted);
    json summary = {{"label", w.run.Label()}, {"fitted", fitted}};
    summary["test"] = EvaluateBaselines(c, w.synthetic.test, ballistic);
    // all recorded throws with the synthetic fit, as the synthetic-trained LSTM sees them (the
    // recorded folds' baselines, fitted on each fold's recorded training throws, are in
    // RecordedStage)
    if (!w.recorded_sampled.empty())
      summary["recorded"] = EvaluateBaselines(c, w.recorded_all, ballistic);
    return summary;
  });
}

StageOutput RecordedStage(const StageContext& context, const StageOutput& synthetic_run,
                          const std::string& recorded_hash, const RunWindows& w, int fold) {
  const BenchConfig& c = *context.config;
  const RunSpec& run = w.run;
  const uint64_t seed = c.training.AllSeeds().front();
  json options = RunOptionsJson(c, run);
  options["training"] = TrainingOptionsJson(context, run, seed);
  options["baselines"] = BaselineOptionsJson(c);
  options["fold"] = fold;
  std::vector<TrainOptions> tune_candidates;
  for (double rate : c.recorded.finetune_learning_rates)
    tune_candidates.push_back(FineTuneOptions(context, seed, rate));
  options["finetune"] = tune_candidates;
  StageKey key =
      KeyOf("recorded", {{"synthetic_run", synthetic_run.key.hash}, {"recorded", recorded_hash}},
            std::move(options), kLearnCode);
  const TrainOptions train_options = ToTrainOptions(context, &key, seed);
  return RunCached(context, std::move(key), [&](const fs::path& dir) {
    const Dataset& dataset = w.recorded_folds.at(static_cast<size_t>(fold));
    EVTRAJ_CHECK(dataset.train.size() > 0 && dataset.test.size() > 0,
                 "recorded trajectories, fold ", fold,
                 ": too few windows for w_in + w_out = ", run.w_in + run.w_out);
    Seq2SeqModel real = NewModel(c.training, run);
    const TrainSummary trained =
        TrainAndSave(train_options, dataset.train, dataset.validation, dir / "model", &real);

    // Synthetic + recorded: the synthetic run's own training windows (same split) beside the
    // recorded ones, validated on the recorded validation split.
    const WindowSet mixed_train = ConcatWindows(w.synthetic.train, dataset.train);
    if (!context.quiet) {
      std::fprintf(stderr, "recorded fold %d: %zu recorded + %zu synthetic training windows\n",
                   fold, dataset.train.size(), w.synthetic.train.size());
    }
    TrainOptions mixed_options = train_options;
    mixed_options.checkpoint_dir += "-mixed";
    Seq2SeqModel mixed = NewModel(c.training, run);
    WindowSet mixed_validation = dataset.validation;
    mixed_validation.normalization = mixed_train.normalization;
    const TrainSummary mixed_trained =
        TrainAndSave(mixed_options, mixed_train, mixed_validation, dir / "model_mixed", &mixed);

    // Pretrain -> fine-tune: the synthetic model's weights (and normalisation) trained further
    // on the recorded training throws, once per candidate learning rate; the rate and epoch kept
    // (possibly the pretrained weights themselves) are the best on the validation throws.
    const Seq2SeqModel synthetic = LoadModel(synthetic_run.dir / "model");
    Seq2SeqModel tuned;
    TrainSummary tuned_trained;
    json tune_record = json::array();
    for (size_t k = 0; k < tune_candidates.size(); ++k) {
      TrainOptions tune_options = tune_candidates[k];
      tune_options.checkpoint_dir = train_options.checkpoint_dir;
      tune_options.checkpoint_dir += "-finetune" + std::to_string(k);
      tune_options.resume = train_options.resume;
      Seq2SeqModel candidate = synthetic;
      // checkpoints are kept until every candidate is done: an interrupted stage resumes each
      const TrainSummary s = Train(dataset.train, dataset.validation, tune_options, &candidate);
      tune_record.push_back({{"learning_rate", tune_options.adam.learning_rate},
                             {"best_epoch", s.best_epoch},
                             {"best_val_loss", s.best_val_loss}});
      if (k == 0 || s.best_val_loss < tuned_trained.best_val_loss) {
        tuned = std::move(candidate);
        tuned_trained = s;
      }
    }
    SaveModel(tuned, dir / "model_finetuned");
    for (size_t k = 0; k < tune_candidates.size(); ++k) {
      fs::path done = train_options.checkpoint_dir;
      done += "-finetune" + std::to_string(k);
      fs::remove_all(done);
    }

    json fitted;
    const BallisticOptions ballistic =
        FitBallistic(dataset.train, c.baselines.restitution, &fitted);
    json summary = {{"label", run.Label()},
                    {"fold", fold},
                    {"split", SplitJson(dataset.split)},
                    {"windows",
                     {{"train", dataset.train.size()},
                      {"validation", dataset.validation.size()},
                      {"test", dataset.test.size()}}},
                    {"training", TrainingToJson(trained)},
                    {"training_mixed", TrainingToJson(mixed_trained)},
                    {"training_finetuned", TrainingToJson(tuned_trained)},
                    {"finetune_candidates", tune_record},
                    {"finetune_learning_rate", tuned.training.learning_rate},
                    {"mixed_train_windows",
                     {{"synthetic", w.synthetic.train.size()}, {"recorded", dataset.train.size()}}},
                    {"baselines_fitted", fitted}};
    summary["trained_on_recorded"] = EvaluateLstm(c, real, dataset.test);
    summary["trained_on_recorded"].update(EvaluateBaselines(c, dataset.test, ballistic));
    summary["trained_on_synthetic_plus_recorded"] = EvaluateLstm(c, mixed, dataset.test);
    summary["pretrained_synthetic_finetuned_recorded"] = EvaluateLstm(c, tuned, dataset.test);
    summary["trained_on_synthetic"] = EvaluateLstm(c, synthetic, dataset.test);
    return summary;
  });
}

StageOutput RecordedSweepStage(const StageContext& context, const std::string& recorded_hash,
                               const RunWindows& w, int fold) {
  const BenchConfig& c = *context.config;
  const RunSpec& run = w.run;
  const uint64_t seed = c.training.AllSeeds().front();
  json options = RunOptionsJson(c, run);
  options.erase("synthetic_dataset");
  options["training"] = TrainingOptionsJson(context, run, seed);
  options["baselines"] = BaselineOptionsJson(c);
  options["fold"] = fold;
  StageKey key =
      KeyOf("recorded_sweep", {{"recorded", recorded_hash}}, std::move(options), kLearnCode);
  const TrainOptions train_options = ToTrainOptions(context, &key, seed);
  return RunCached(context, std::move(key), [&](const fs::path& dir) {
    const Dataset& dataset = w.recorded_folds.at(static_cast<size_t>(fold));
    json summary = RunSummary(run, w.recorded_sampled, dataset);
    summary["fold"] = fold;
    if (dataset.train.size() == 0 || dataset.test.size() == 0) {
      summary["skipped"] = "too few recorded windows for w_in + w_out + 1 = " +
                           std::to_string(run.w_in + run.w_out + 1) + " samples";
      return summary;
    }
    Seq2SeqModel model = NewModel(c.training, run);
    summary["training"] = TrainingToJson(
        TrainAndSave(train_options, dataset.train, dataset.validation, dir / "model", &model));
    summary["test"] = EvaluateLstm(c, model, dataset.test);
    json fitted;
    const BallisticOptions ballistic =
        FitBallistic(dataset.train, c.baselines.restitution, &fitted);
    if (c.baselines.enabled) summary["test"].update(EvaluateBaselines(c, dataset.test, ballistic));
    return summary;
  });
}

}  // namespace evtraj::study

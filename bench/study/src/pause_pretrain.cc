// Pretraining with tracker pauses and its fine-tuned ensemble on the recorded folds (issue 13;
// see pause_pretrain.h for why). Its own file and code hash, so the stages of learn_stages.cc
// keep their cache.

#include "pause_pretrain.h"

#include <cmath>
#include <cstdio>

#include "evtraj/core/learn/model_file.h"
#include "evtraj/core/learn/predictor.h"
#include "evtraj/core/learn/trainer.h"
#include "evtraj/core/learn/windows.h"
#include "evtraj/core/util/error.h"
#include "evtraj/core/util/rng.h"
#include "evtraj/study/options_json.h"
#include "evtraj/study/score.h"
#include "stage_util.h"

namespace evtraj::study {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

// DeriveSeed stream of the pauses of throw i.
constexpr uint64_t kPauseStream = 0x9A05E;

const CodeModules kPauseCode = {"core_util",     "core_events", "core_track",    "core_learn",
                                "stage_windows", "stage_learn", "stage_pretrain"};

// The study's training options (ToTrainOptions) with member `part`'s own checkpoint.
TrainOptions MemberTrainOptions(const StageContext& context, const StageKey& key, uint64_t seed,
                                const std::string& part) {
  TrainOptions t = ToTrainOptions(context, &key, seed);
  t.checkpoint_dir += part;
  return t;
}

// "<what>-<k>": a member's checkpoint and model suffix (appended, not operator+: GCC 12's
// -Wrestrict misfires on const char* + std::string&&).
std::string MemberSuffix(const char* what, size_t k) {
  std::string s = what;
  s += '-';
  s += std::to_string(k);
  return s;
}

}  // namespace

json ScoreEnsemble(const BenchConfig& c, const std::vector<Seq2SeqModel>& models,
                   const WindowSet& set) {
  std::vector<double> mean(set.size() * static_cast<size_t>(set.w_out) * 3, 0.0);
  for (const Seq2SeqModel& m : models) {
    const std::vector<double> p = PredictWindows(m, set);
    for (size_t i = 0; i < mean.size(); ++i) mean[i] += p[i];
  }
  for (double& v : mean) v /= static_cast<double>(models.size());
  return {{"lstm", ScoreJson(c, set, mean)}};
}

void PauseOptions::Validate() const {
  EVTRAJ_CHECK(std::isfinite(per_throw) && per_throw >= 0,
               "pause options: per_throw must be >= 0, got ", per_throw);
  EVTRAJ_CHECK(min_ms > 0 && max_ms >= min_ms && std::isfinite(max_ms),
               "pause options: need 0 < min_ms <= max_ms, got min_ms ", min_ms, ", max_ms ",
               max_ms);
}

json PausesJson(const PauseOptions& p) {
  return {{"per_throw", p.per_throw}, {"min_ms", p.min_ms}, {"max_ms", p.max_ms}};
}

PauseOptions PausesOf(const BenchConfig& config) {
  PauseOptions p;
  p.per_throw = config.recorded.finetune_pauses_per_throw;
  p.min_ms = config.recorded.finetune_pause_min_ms;
  p.max_ms = config.recorded.finetune_pause_max_ms;
  return p;
}

Track AddTrackerPauses(const Track& track, const PauseOptions& options, uint64_t seed) {
  options.Validate();
  Track out = track;
  if (out.size() < 2 || options.per_throw == 0) return out;
  Rng rng(seed);
  // Poisson(per_throw) pauses: the arrivals of a unit-rate process within [0, per_throw]
  double clock = rng.Exponential(1.0);
  const double lo = std::log(options.min_ms), hi = std::log(options.max_ms);
  while (clock <= options.per_throw) {
    const size_t at = 1 + static_cast<size_t>(rng.Below(out.size() - 1));
    const auto pause_us = static_cast<int64_t>(std::llround(std::exp(rng.Uniform(lo, hi)) * 1e3));
    for (size_t i = at; i < out.size(); ++i) out[i].t_us += pause_us;
    clock += rng.Exponential(1.0);
  }
  return out;
}

StageOutput PausePretrainStage(const StageContext& context, const StageOutput& tracked,
                               const std::string& recorded_hash, const RunWindows& w,
                               uint64_t seed) {
  const BenchConfig& c = *context.config;
  const PauseOptions pauses = PausesOf(c);
  json options = RunOptionsJson(c, w.run);
  options["pauses"] = PausesJson(pauses);
  options["train"] = ToTrainOptions(context, nullptr, seed);
  options["model"] = ModelShape(c.training, w.run);
  StageKey key = KeyOf("pause_pretrain", RunInputsJson(tracked.key.hash, recorded_hash),
                       std::move(options), kPauseCode);
  const TrainOptions train = ToTrainOptions(context, &key, seed);
  return RunCached(context, std::move(key), [&](const fs::path& dir) {
    // pauses on the joined throw (so a throw's draws do not depend on its cuts), then cut again
    // where the run cut it: pauses only delay samples, they never add or drop one
    std::vector<std::vector<Track>> paused;
    paused.reserve(w.sampled.size());
    for (size_t i = 0; i < w.sampled.size(); ++i) {
      paused.push_back(
          CutLike(AddTrackerPauses(w.sampled[i], pauses, DeriveSeed(seed, i, kPauseStream)),
                  w.sampled_stretches[i]));
    }
    const Dataset dataset = BuildDataset(paused, SyntheticDataset(c, w.run));
    Seq2SeqModel model;
    model.shape = ModelShape(c.training, w.run);
    const TrainSummary trained = Train(dataset.train, dataset.validation, train, &model);
    SaveModel(model, dir / "model");
    fs::remove_all(train.checkpoint_dir);
    json summary = {{"label", w.run.Label()},
                    {"seed", seed},
                    {"training", TrainingToJson(trained)},
                    {"dt_std_ms", dataset.train.normalization.input_std[2]}};
    if (!w.recorded_sampled.empty()) {
      summary["recorded"] = {
          {"lstm", ScoreJson(c, w.recorded_all, PredictWindows(model, w.recorded_all))}};
    }
    return summary;
  });
}

StageOutput PauseFineTuneStage(const StageContext& context,
                               const std::vector<StageOutput>& pretrained,
                               const StageOutput& recorded_fold, const std::string& recorded_hash,
                               const RunWindows& w, int fold) {
  const BenchConfig& c = *context.config;
  const std::vector<uint64_t> seeds = c.training.AllSeeds();
  EVTRAJ_CHECK(pretrained.size() == seeds.size(), "pause fine-tune: ", pretrained.size(),
               " pretrained models for ", seeds.size(), " training seeds");
  json inputs = {{"recorded", recorded_hash}, {"recorded_fold", recorded_fold.key.hash}};
  for (const StageOutput& p : pretrained) inputs["pretrained"].push_back(p.key.hash);
  json options = RunOptionsJson(c, w.run);
  options["fold"] = fold;
  options["learning_rate"] = c.recorded.finetune_pause_learning_rate;
  options["finetune_epochs"] = c.recorded.finetune_epochs;
  json trains = json::array();
  for (uint64_t s : seeds) trains.push_back(ToTrainOptions(context, nullptr, s));
  options["train"] = trains;
  options["statistics"] = c.ToJson()["statistics"];
  StageKey key = KeyOf("pause_finetune", std::move(inputs), std::move(options), kPauseCode);
  const StageKey key_copy = key;
  return RunCached(context, std::move(key), [&](const fs::path& dir) {
    const Dataset& d = w.recorded_folds.at(static_cast<size_t>(fold));
    EVTRAJ_CHECK(d.train.size() > 0 && d.test.size() > 0, "recorded trajectories, fold ", fold,
                 ": too few windows for w_in + w_out = ", w.run.w_in + w.run.w_out);
    std::vector<Seq2SeqModel> tuned, scratch;
    json record = json::array();
    for (size_t k = 0; k < seeds.size(); ++k) {
      const std::string part = MemberSuffix("", k);
      TrainOptions t =
          MemberTrainOptions(context, key_copy, seeds[k], MemberSuffix("-finetune", k));
      t.adam.learning_rate = c.recorded.finetune_pause_learning_rate;
      if (c.recorded.finetune_epochs > 0) t.epochs = c.recorded.finetune_epochs;
      t.fine_tune = true;
      Seq2SeqModel m = LoadModel(pretrained[k].dir / "model");
      const TrainSummary s = Train(d.train, d.validation, t, &m);
      SaveModel(m, dir / ("model_finetuned" + part));
      tuned.push_back(std::move(m));
      json r = {{"seed", seeds[k]}, {"finetuned", TrainingToJson(s)}};
      // the first seed's recorded-only model is RecordedStage's own (same options)
      if (k == 0) {
        scratch.push_back(LoadModel(recorded_fold.dir / "model"));
      } else {
        Seq2SeqModel fresh;
        fresh.shape = ModelShape(c.training, w.run);
        const TrainSummary r2 = Train(
            d.train, d.validation, MemberTrainOptions(context, key_copy, seeds[k], part), &fresh);
        SaveModel(fresh, dir / ("model_recorded" + part));
        r["recorded"] = TrainingToJson(r2);
        scratch.push_back(std::move(fresh));
      }
      record.push_back(r);
    }
    for (size_t k = 0; k < seeds.size(); ++k) {
      const std::string part = MemberSuffix("", k);
      fs::remove_all(MemberTrainOptions(context, key_copy, seeds[k], MemberSuffix("-finetune", k))
                         .checkpoint_dir);
      fs::remove_all(MemberTrainOptions(context, key_copy, seeds[k], part).checkpoint_dir);
    }
    // validation spatial RMSE of each ensemble (what a recipe is chosen on; never the test part)
    auto validation_px = [&](const std::vector<Seq2SeqModel>& models) {
      std::vector<double> mean(d.validation.size() * static_cast<size_t>(w.run.w_out) * 3, 0.0);
      for (const Seq2SeqModel& m : models) {
        const std::vector<double> p = PredictWindows(m, d.validation);
        for (size_t i = 0; i < mean.size(); ++i)
          mean[i] += p[i] / static_cast<double>(models.size());
      }
      return d.validation.size() > 0 ? ComputeErrors(d.validation, mean).spatial_rmse_px : NAN;
    };
    return json{{"label", w.run.Label()},
                {"fold", fold},
                {"members", record},
                {"validation_spatial_rmse_px",
                 {{"ensemble_pause_pretrained_finetuned", validation_px(tuned)},
                  {"ensemble_trained_on_recorded", validation_px(scratch)}}},
                {"ensemble_pause_pretrained_finetuned", ScoreEnsemble(c, tuned, d.test)},
                {"ensemble_trained_on_recorded", ScoreEnsemble(c, scratch, d.test)}};
  });
}

}  // namespace evtraj::study

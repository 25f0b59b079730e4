#include "sim_to_real.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <memory>
#include <utility>

#include "aggregate.h"
#include "evtraj/core/learn/metrics.h"
#include "evtraj/core/learn/model_file.h"
#include "evtraj/core/learn/predictor.h"
#include "evtraj/core/util/error.h"
#include "evtraj/study/score.h"
#include "pause_pretrain.h"

namespace evtraj::study {

using json = nlohmann::json;

namespace {

// The study under training seed `seed` alone (the stages train with their config's first seed).
// Held by unique_ptr: `context` points into `config`.
struct SeedContext {
  BenchConfig config;
  StageContext context;
};

// One context per training seed, in config order; the first is the study's own, so its stages
// keep the keys they had before the other seeds were trained.
std::vector<std::unique_ptr<SeedContext>> SeedContexts(const StageContext& study) {
  std::vector<std::unique_ptr<SeedContext>> out;
  const std::vector<uint64_t> seeds = study.config->training.AllSeeds();
  for (size_t j = 0; j < seeds.size(); ++j) {
    auto s = std::make_unique<SeedContext>();
    s->config = *study.config;
    if (j > 0) s->config.training.seeds = {seeds[j]};
    s->context = study;
    s->context.config = &s->config;
    out.push_back(std::move(s));
  }
  return out;
}

// Timing name of a seed's stage: the first seed's keeps the name it had with one seed.
std::string SeedPart(const BenchConfig& config, size_t j) {
  return j == 0 ? "" : "/seed" + std::to_string(config.training.AllSeeds()[j]);
}

void AppendClaims(const json& gap, const std::vector<std::pair<const char*, const char*>>& claims,
                  const BenchConfig& config, json* comparisons) {
  for (const auto& [a, b] : claims) {
    if (gap.contains(a) && gap.contains(b))
      comparisons->push_back(Compare("recorded (k-fold): " + std::string(a) + " vs " + b, a, gap[a],
                                     b, gap[b], config));
  }
}

// Where along its track each window lies: true for the first `entry` windows of each trajectory
// of the set (by time of their last input), false after.
std::vector<bool> EntryWindows(const WindowSet& set, int entry) {
  std::map<int32_t, std::vector<std::pair<int64_t, size_t>>> by_track;
  for (size_t i = 0; i < set.size(); ++i)
    by_track[set.trajectory[i]].push_back({set.t_now_us[i], i});
  std::vector<bool> out(set.size(), false);
  for (auto& [track, windows] : by_track) {
    std::sort(windows.begin(), windows.end());
    for (size_t r = 0; r < windows.size() && r < static_cast<size_t>(entry); ++r)
      out[windows[r].second] = true;
  }
  return out;
}

// The recorded-only and synthetic-only models' spatial errors over every (seed, fold), split
// between the windows of each recorded track's entry (the first kEntryWindows, whose input holds
// the hand's release and the tracker's acquisition) and the rest: where along the track the
// synthetic models lose. Prediction only, no stage.
constexpr int kEntryWindows = 20;
json AlongTheTrack(const std::vector<std::unique_ptr<SeedContext>>& seeds,
                   const std::vector<StageOutput>& synthetic_runs, const std::string& recorded_hash,
                   const RunWindows& main, const json& per_fold) {
  const char* models[] = {"trained_on_recorded", "trained_on_synthetic"};
  std::array<std::array<double, 2>, 2> squared{}, points{};  // [model][entry?]
  std::array<int64_t, 2> windows = {0, 0};
  std::vector<Seq2SeqModel> synthetic;  // each seed's, the same on every fold
  for (const StageOutput& s : synthetic_runs) synthetic.push_back(LoadModel(s.dir / "model"));
  for (const json& brief : per_fold) {
    const int k = brief["fold"].get<int>();
    const WindowSet& test = main.recorded_folds.at(static_cast<size_t>(k)).test;
    const std::vector<bool> entry = EntryWindows(test, kEntryWindows);
    for (bool e : entry) ++windows[e ? 1 : 0];
    for (size_t j = 0; j < seeds.size(); ++j) {
      const StageOutput fold =
          RecordedStage(seeds[j]->context, synthetic_runs[j], recorded_hash, main, k);
      if (fold.summary.contains("skipped") || test.size() == 0) continue;
      const Seq2SeqModel recorded_only = LoadModel(fold.dir / "model");
      const Seq2SeqModel* m[] = {&recorded_only, &synthetic[j]};
      for (int r = 0; r < 2; ++r) {
        const WindowErrors e = ComputeWindowErrors(test, PredictWindows(*m[r], test));
        for (size_t w = 0; w < e.size(); ++w) {
          squared[r][entry[w] ? 1 : 0] += e.spatial_px2[w];
          points[r][entry[w] ? 1 : 0] += e.points;
        }
      }
    }
  }
  json rmse = json::object();
  for (int r = 0; r < 2; ++r) {
    const auto& s = squared[r];
    const auto& n = points[r];
    auto root = [](double sq, double pts) { return pts > 0 ? std::sqrt(sq / pts) : NAN; };
    rmse[models[r]] = {{"entry", root(s[1], n[1])},
                       {"rest", root(s[0], n[0])},
                       {"all", root(s[0] + s[1], n[0] + n[1])}};
  }
  // the synthetic model's extra squared error, and the share of it in the entry windows
  const double extra_entry = squared[1][1] - squared[0][1];
  const double extra = extra_entry + squared[1][0] - squared[0][0];
  return {{"entry_windows_per_track", kEntryWindows},
          {"windows", {{"entry", windows[1]}, {"rest", windows[0]}}},
          {"rmse_px", rmse},
          {"entry_share_of_synthetic_excess", extra != 0 ? extra_entry / extra : NAN}};
}

}  // namespace

json SimToReal(const StageContext& context, const std::vector<StageOutput>& synthetic_runs,
               const std::string& recorded_hash, const RunWindows& main, json* timings,
               json* comparisons) {
  const BenchConfig& config = *context.config;
  const auto seeds = SeedContexts(context);
  EVTRAJ_CHECK(synthetic_runs.size() == seeds.size(), "sim-to-real: ", synthetic_runs.size(),
               " synthetic trainings for ", seeds.size(), " training seeds");
  std::map<std::string, std::vector<json>> by_model;  // model -> per (seed, fold)
  json per_fold = json::array();
  for (int k = 0; k < static_cast<int>(main.recorded_folds.size()); ++k) {
    if (!config.recorded.RunsFold(k)) continue;
    json brief = {{"fold", k}};
    std::map<std::string, std::vector<double>> fold_rmse;  // model -> per seed
    json rates = json::array();
    for (size_t j = 0; j < seeds.size(); ++j) {
      const StageOutput gap =
          RecordedStage(seeds[j]->context, synthetic_runs[j], recorded_hash, main, k);
      (*timings)["recorded/fold" + std::to_string(k) + SeedPart(config, j)] = gap.compute_seconds;
      if (j == 0) {
        brief["test_throws"] = gap.summary["split"]["test"];
        if (gap.summary.contains("finetune_learning_rate"))
          brief["finetune_learning_rate"] = gap.summary["finetune_learning_rate"];
      }
      if (gap.summary.contains("finetune_learning_rate"))
        rates.push_back(gap.summary["finetune_learning_rate"]);
      for (const char* model :
           {"trained_on_recorded", "trained_on_synthetic", "trained_on_synthetic_plus_recorded",
            "pretrained_synthetic_finetuned_recorded"}) {
        for (const auto& [predictor, score] : gap.summary[model].items()) {
          const bool lstm = predictor == "lstm";
          if (!lstm && j > 0) continue;  // a baseline has no seed: once per fold
          const std::string name = lstm ? std::string(model) : predictor;
          by_model[name].push_back(score);
          fold_rmse[name].push_back(score["spatial_rmse_px"].get<double>());
        }
      }
    }
    for (const auto& [name, values] : fold_rmse) {
      brief[name] = SummarizeSeeds(values).mean;
      if (seeds.size() > 1) brief["per_seed"][name] = values;
    }
    if (seeds.size() > 1) brief["finetune_learning_rates"] = rates;
    per_fold.push_back(brief);
  }
  // The seeds' synthetic-only models averaged, beside trained_on_synthetic (each alone): how
  // much of its error on recorded throws is the seeds disagreeing off their training
  // distribution rather than a bias they share. Prediction only, no stage: no cached key moves.
  if (seeds.size() > 1) {
    std::vector<Seq2SeqModel> members;
    for (const StageOutput& s : synthetic_runs) members.push_back(LoadModel(s.dir / "model"));
    std::vector<json> scores;
    for (json& brief : per_fold) {
      const WindowSet& test = main.recorded_folds.at(brief["fold"].get<size_t>()).test;
      scores.push_back(ScoreEnsemble(config, members, test)["lstm"]);
      brief["ensemble_trained_on_synthetic"] = scores.back()["spatial_rmse_px"];
    }
    if (!scores.empty()) by_model["ensemble_trained_on_synthetic"] = std::move(scores);
  }
  // Real to sim, the other direction: each (seed, fold)'s recorded-only model on the main run's
  // synthetic test throws, beside the seed's synthetic-only model on the same throws (once per
  // fold too, so the two rows weigh the same and pair by throw). A recorded-only model as good
  // on them as on its own recorded test throws says the synthetic throws lie inside what it
  // learned; the gap to the synthetic-only model is what that model knows of the synthetic world
  // alone. Prediction only, no stage.
  if (main.synthetic.test.size() > 0) {
    const WindowSet& test = main.synthetic.test;
    std::vector<Seq2SeqModel> synthetic_models;
    for (const StageOutput& s : synthetic_runs)
      synthetic_models.push_back(LoadModel(s.dir / "model"));
    for (json& brief : per_fold) {
      const int k = brief["fold"].get<int>();
      for (size_t j = 0; j < seeds.size(); ++j) {
        const StageOutput fold =
            RecordedStage(seeds[j]->context, synthetic_runs[j], recorded_hash, main, k);
        const Seq2SeqModel recorded_only = LoadModel(fold.dir / "model");
        by_model["trained_on_recorded_on_synthetic_test"].push_back(
            ScoreJson(config, test, PredictWindows(recorded_only, test)));
        by_model["trained_on_synthetic_on_synthetic_test"].push_back(
            ScoreJson(config, test, PredictWindows(synthetic_models[j], test)));
      }
    }
  }
  json gap = {{"label", main.run.Label()},
              {"folds", per_fold},
              {"training_seeds", config.training.AllSeeds()}};
  if (!per_fold.empty())
    gap["along_the_track"] = AlongTheTrack(seeds, synthetic_runs, recorded_hash, main, per_fold);
  for (auto& [model, scores] : by_model) gap[model] = CombineScores(scores, config);
  AppendClaims(gap,
               {{"ensemble_trained_on_synthetic", "trained_on_synthetic"},
                {"trained_on_recorded", "trained_on_synthetic"},
                {"trained_on_synthetic", "ballistic"},
                {"pretrained_synthetic_finetuned_recorded", "trained_on_recorded"},
                {"trained_on_synthetic_plus_recorded", "trained_on_recorded"},
                {"trained_on_recorded", "ballistic"}},
               config, comparisons);
  // on synthetic throws: not a "recorded (k-fold)" claim (no recorded holdout subset applies)
  const char* real_to_sim[] = {"trained_on_synthetic_on_synthetic_test",
                               "trained_on_recorded_on_synthetic_test"};
  if (gap.contains(real_to_sim[0]))
    comparisons->push_back(Compare(
        std::string("synthetic test (real to sim): ") + real_to_sim[0] + " vs " + real_to_sim[1],
        real_to_sim[0], gap[real_to_sim[0]], real_to_sim[1], gap[real_to_sim[1]], config));
  return gap;
}

std::vector<StageOutput> PausePretrained(const StageContext& context, const StageOutput& tracked,
                                         const std::string& recorded_hash, const RunWindows& main,
                                         json* timings) {
  const BenchConfig& c = *context.config;
  std::vector<StageOutput> out;
  if (PausesOf(c).per_throw <= 0 || main.recorded_all.size() == 0) return out;
  for (uint64_t seed : c.training.AllSeeds()) {
    out.push_back(PausePretrainStage(context, tracked, recorded_hash, main, seed));
    (*timings)["pause_pretrain/seed" + std::to_string(seed)] = out.back().compute_seconds;
  }
  return out;
}

json PausedOnRecorded(const std::vector<StageOutput>& pretrained, const BenchConfig& config) {
  std::vector<json> scores;
  for (const StageOutput& p : pretrained)
    if (p.summary.contains("recorded")) scores.push_back(p.summary["recorded"]["lstm"]);
  return scores.empty() ? json() : CombineScores(scores, config);
}

void AddPauseRows(const StageContext& context, const std::vector<StageOutput>& pretrained,
                  const StageOutput& synthetic_run, const std::string& recorded_hash,
                  const RunWindows& main, json* gap, json* timings, json* comparisons) {
  const BenchConfig& c = *context.config;
  if (pretrained.empty() || main.recorded_folds.empty()) return;
  const std::vector<uint64_t> seeds = c.training.AllSeeds();
  std::vector<Seq2SeqModel> synthetic_only;
  for (const StageOutput& p : pretrained) synthetic_only.push_back(LoadModel(p.dir / "model"));
  const char* ensembles[] = {"ensemble_pause_pretrained_finetuned", "ensemble_trained_on_recorded"};
  const char* single = "pause_pretrained_finetuned";
  const char* paused = "trained_on_synthetic_with_pauses";
  std::map<std::string, std::vector<json>> by_row;
  for (json& brief : (*gap)["folds"]) {
    const int k = brief["fold"].get<int>();
    const StageOutput fold = RecordedStage(context, synthetic_run, recorded_hash, main, k);
    const StageOutput tuned = PauseFineTuneStage(context, pretrained, fold, recorded_hash, main, k);
    (*timings)["pause_finetune/fold" + std::to_string(k)] = tuned.compute_seconds;
    for (const char* row : ensembles) {
      by_row[row].push_back(tuned.summary[row]["lstm"]);
      brief[row] = tuned.summary[row]["lstm"]["spatial_rmse_px"];
    }
    // each seed's model alone, scored as every single-model row
    const WindowSet& test = main.recorded_folds.at(static_cast<size_t>(k)).test;
    auto score_members = [&](const char* row, const std::vector<Seq2SeqModel>& models) {
      std::vector<double> members;
      for (const Seq2SeqModel& m : models) {
        json score = ScoreJson(c, test, PredictWindows(m, test));
        members.push_back(score["spatial_rmse_px"].get<double>());
        by_row[row].push_back(std::move(score));
      }
      brief[row] = SummarizeSeeds(members).mean;
      if (seeds.size() > 1) brief["per_seed"][row] = members;
    };
    std::vector<Seq2SeqModel> finetuned;
    for (size_t j = 0; j < seeds.size(); ++j)
      finetuned.push_back(LoadModel(tuned.dir / ("model_finetuned-" + std::to_string(j))));
    score_members(single, finetuned);
    score_members(paused, synthetic_only);
  }
  for (auto& [row, scores] : by_row) (*gap)[row] = CombineScores(scores, c);
  (*gap)["pauses"] = PausesJson(PausesOf(c));
  (*gap)["ensemble_size"] = pretrained.size();
  AppendClaims(*gap,
               {{single, "trained_on_recorded"},
                {"ensemble_pause_pretrained_finetuned", "ensemble_trained_on_recorded"},
                {"ensemble_trained_on_recorded", "ensemble_trained_on_synthetic"},
                {paused, "trained_on_synthetic"},
                {"trained_on_recorded", paused},
                {paused, "ballistic"}},
               c, comparisons);
}

json RecordedSweep(const StageContext& context, const std::vector<Track>& recorded,
                   const std::string& recorded_hash, json* timings) {
  const BenchConfig& config = *context.config;
  const auto seeds = SeedContexts(context);
  json sweep = json::object();
  for (const RunSlot& slot : StudySlots(config)) {
    if (slot.figure != "fig5a") continue;
    const RunSpec spec = ResolveSlot(config, slot, recorded);
    const RunWindows w = SampleAndWindow(config, {}, recorded, spec);
    std::map<std::string, std::vector<json>> scores;
    json r;
    for (int k = 0; k < static_cast<int>(w.recorded_folds.size()); ++k) {
      if (!config.recorded.RunsFold(k)) continue;
      for (size_t j = 0; j < seeds.size(); ++j) {
        const StageOutput f = RecordedSweepStage(seeds[j]->context, recorded_hash, w, k);
        (*timings)["recorded_sweep/" + spec.Label() + "/fold" + std::to_string(k) +
                   SeedPart(config, j)] = f.compute_seconds;
        if (r.is_null()) r = f.summary;
        if (f.summary.contains("skipped")) continue;
        for (const auto& [predictor, score] : f.summary["test"].items())
          if (predictor == "lstm" || j == 0) scores[predictor].push_back(score);
      }
    }
    r.erase("fold");
    r.erase("training");
    r["test"] = json::object();
    for (auto& [predictor, s] : scores) r["test"][predictor] = CombineScores(s, config);
    sweep[spec.Label()] = r;
  }
  return sweep;
}

}  // namespace evtraj::study

// End to end: a tiny study (projected ground truth, few throws, few epochs) runs every stage,
// writes its results, reuses every stage on a rerun and redoes only what a changed option touches.
#include "evtraj/study/study.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "../shared_data.h"
#include "evtraj/core/util/atomic_file.h"
#include "evtraj/core/util/error.h"
#include "evtraj/study/cache.h"
#include "evtraj/study/config.h"

namespace evtraj::study {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

std::string TinyConfig(int epochs, const std::string& recorded = R"({"enabled": false})") {
  return R"({
    "name": "tiny",
    "scene": ")" +
         (fs::path(EVTRAJ_SOURCE_DIR) / "scenes/icub_table.json").string() + R"(",
    "dataset": {"throws": 8, "seed": 3, "flips": true, "threads": 2},
    "split": {"train": 12, "validation": 2, "test": 2},
    "emulation": {"enabled": false},
    "windows": {"w_in": 10, "w_out": 15, "w_out_sweep": [], "w_in_sweep": [], "sweep_d_px": 4},
    "sampling": {"spatial_d_px": [4], "fixed_f_ms": [10], "input_window_ms": 60, "output_window_ms": 90},
    "training": {"epochs": )" +
         std::to_string(epochs) + R"(, "batch": 64, "learning_rate": 0.01,
                 "hidden": 8, "decoder": "repeat", "seed": 1, "threads": 1},
    "baselines": {"enabled": true, "restitution": 0.8},
    "recorded": )" +
         recorded + R"(
  })";
}

// A fresh scratch folder for one test (removed first) and quiet options writing into it.
StudyOptions ScratchOptions(const fs::path& root) {
  fs::remove_all(root);
  StudyOptions options;
  options.cache_dir = root / "cache";
  options.results_dir = root / "results";
  options.quiet = true;
  return options;
}

TEST(Study, RunsEndToEndAndReusesItsStages) {
  const fs::path root = fs::temp_directory_path() / "evtraj_study_test";
  const StudyOptions options = ScratchOptions(root);

  const BenchConfig config = ParseBenchConfig(TinyConfig(3), "tiny.json", root);
  const json first = RunStudy(config, options);
  // The main run (D = 4, 10 in, 15 out) and the two same-time-span runs of Fig. 5a.
  ASSERT_TRUE(first["runs"].contains("spatial_D4_in10_out15"));
  EXPECT_EQ(first["figures"]["fig5a"].size(), 2u);
  for (const auto& [label, run] : first["runs"].items()) {
    SCOPED_TRACE(label);
    EXPECT_GT(run["windows"]["train"].get<int>(), 0);
    EXPECT_GT(run["windows"]["test"].get<int>(), 0);
    for (const char* p : {"lstm", "constant_velocity", "ballistic"}) {
      const double e = run["test"][p]["spatial_rmse_px"].get<double>();
      EXPECT_TRUE(std::isfinite(e) && e > 0) << p;
    }
  }
  for (const char* f : {"results.json", "report.md", "table1_rates.png", "fig5a_strategies.png",
                        "fig3_trajectory.png", "fig5b_rate_over_time.png"})
    EXPECT_TRUE(fs::exists(options.results_dir / f)) << f;

  // A rerun reuses every stage and gives the same numbers, and no figure of an earlier config
  // (this one has no Fig. 4 sweep and no recorded throws) survives.
  for (const char* stale : {"fig4a_spatial.png", "fig5a_recorded.png"})
    WriteFileAtomic(options.results_dir / stale, "stale");
  const json second = RunStudy(config, options);
  EXPECT_EQ(second["runs"], first["runs"]);
  EXPECT_FALSE(fs::exists(options.results_dir / "fig4a_spatial.png"));
  EXPECT_FALSE(fs::exists(options.results_dir / "fig5a_recorded.png"));
  EXPECT_TRUE(fs::exists(options.results_dir / "fig5a_strategies.png"));
  auto complete_stages = [&] {
    size_t n = 0;
    for (const auto& s : StageCache(options.cache_dir).List()) n += s.complete ? 1 : 0;
    return n;
  };
  const size_t stages = complete_stages();

  // More epochs: simulate and track are reused, only the trainings are new.
  const json third = RunStudy(ParseBenchConfig(TinyConfig(4), "tiny.json", root), options);
  EXPECT_EQ(third["simulate"], first["simulate"]);
  EXPECT_EQ(complete_stages(), stages + first["runs"].size());
  EXPECT_NE(third["runs"]["spatial_D4_in10_out15"]["training"]["epochs_done"],
            first["runs"]["spatial_D4_in10_out15"]["training"]["epochs_done"]);
}

TEST(Study, DatasetSeedsTrainEachRunOnEachDataSet) {
  const fs::path root =
      fs::temp_directory_path() / ("evtraj_study_datasets_" + std::to_string(getpid()));
  const StudyOptions options = ScratchOptions(root);
  // One data set (seed 3, as dataset.seed): the plain study's figures.
  const json one = RunStudy(ParseBenchConfig(TinyConfig(2), "tiny.json", root), options);
  json two_config = json::parse(TinyConfig(2));
  two_config["dataset"]["seeds"] = {3, 4};
  const json two = RunStudy(ParseBenchConfig(two_config.dump(), "tiny.json", root), options);
  ASSERT_EQ(two["datasets"].size(), 2u);
  EXPECT_NE(two["datasets"][0]["simulate"], two["datasets"][1]["simulate"]);  // other throws
  EXPECT_EQ(two["simulate"], one["simulate"]);  // the first data set is the plain one
  const json& run = two["runs"]["spatial_D4_in10_out15"];
  const json& plain = one["runs"]["spatial_D4_in10_out15"];
  ASSERT_EQ(run["seeds"].size(), 2u);
  EXPECT_EQ(run["seeds"][1]["dataset_seed"], 4);
  // the first data set's training is the plain study's (reused from the cache)
  EXPECT_EQ(run["seeds"][0]["test"]["spatial_rmse_px"], plain["test"]["lstm"]["spatial_rmse_px"]);
  for (const char* p : {"lstm", "ballistic"}) {
    SCOPED_TRACE(p);
    const json& score = run["test"][p];
    EXPECT_EQ(score["evaluations"], 2);
    // the two data sets' test throws are different throws: pooled, twice as many
    EXPECT_EQ(score["per_throw"]["spatial"]["ids"].size(),
              2 * plain["test"][p]["per_throw"]["spatial"]["ids"].size());
    EXPECT_NEAR(score["spatial_rmse_px"].get<double>(),
                score["over"]["spatial_rmse_px"]["mean"].get<double>(), 1e-12);
  }
  fs::remove_all(root);
}

TEST(Study, RecordedTrajectoriesGiveTheSimToRealGapAndTheShapeComparison) {
  EVTRAJ_REQUIRE_SHARED("recorded/trajectories");
  const fs::path root =
      fs::temp_directory_path() / ("evtraj_study_recorded_" + std::to_string(getpid()));
  const StudyOptions options = ScratchOptions(root);
  // the last 5 recorded throws as the list the scene was not calibrated on
  fs::create_directories(root);
  WriteFileAtomic(
      root / "holdout.txt",
      "# not calibrated on\nreal_traj_00066.txt\nreal_traj_00067.txt\n"
      "real_traj_00068\nreal_traj_00069.txt  # stems work too\n\nreal_traj_00070.txt\n");
  const std::string recorded = R"({"enabled": true, "path": ")" +
                               (testing::SharedDir() / "recorded/trajectories").string() +
                               R"(", "holdout": ")" + (root / "holdout.txt").string() + R"("})";
  const json r = RunStudy(ParseBenchConfig(TinyConfig(3, recorded), "tiny.json", root), options);
  auto finite_positive = [](const json& errors) {
    const double e = errors["spatial_rmse_px"].get<double>();
    return std::isfinite(e) && e > 0;
  };
  // A model trained on synthetic data has a finite RMSE on all 70 recorded trajectories...
  const json& main_run = r["runs"]["spatial_D4_in10_out15"];
  EXPECT_TRUE(finite_positive(main_run["recorded"]["lstm"]));
  EXPECT_TRUE(finite_positive(main_run["recorded"]["ballistic"]));
  // ...and beside the recorded-trained, mixed and fine-tuned models, k-fold over the recorded
  // throws: every recorded throw is tested exactly once.
  const json& gap = r["sim_to_real"];
  for (const char* model :
       {"trained_on_synthetic", "trained_on_recorded", "trained_on_synthetic_plus_recorded",
        "pretrained_synthetic_finetuned_recorded", "constant_velocity", "ballistic"}) {
    EXPECT_TRUE(finite_positive(gap[model])) << model;
    EXPECT_EQ(gap[model]["evaluations"], gap["folds"].size()) << model;
    // every recorded throw with at least one window (one of the 70 has only 7 points)
    EXPECT_GE(gap[model]["per_throw"]["spatial"]["ids"].size(), 68u) << model;
    EXPECT_LE(gap[model]["per_throw"]["spatial"]["ids"].size(), 70u) << model;
  }
  std::vector<int> tested;
  for (const json& f : gap["folds"])
    for (const json& t : f["test_throws"]) tested.push_back(t.get<int>());
  std::sort(tested.begin(), tested.end());
  ASSERT_EQ(tested.size(), 70u);
  for (int i = 0; i < 70; ++i) EXPECT_EQ(tested[i], i);
  // the paper's comparisons come with verdicts
  ASSERT_FALSE(r["comparisons"].empty());
  for (const json& c : r["comparisons"]) {
    const std::string v = c["verdict"].get<std::string>();
    EXPECT_TRUE(v == "holds" || v == "reversed" || v == "not resolved at this scale") << v;
  }
  // each k-fold comparison again on the 5 listed throws alone
  int kfold = 0, holdout = 0;
  for (const json& c : r["comparisons"]) {
    const std::string name = c["name"].get<std::string>();
    if (name.rfind("recorded (k-fold): ", 0) == 0) ++kfold;
    if (name.rfind("recorded, 5 throws not calibrated on (k-fold): ", 0) == 0) {
      ++holdout;
      EXPECT_EQ(c["throws"], 5) << name;
      // a subset has no row of its own: each side's RMSE over the 5 throws comes with it
      EXPECT_GT(c["pooled_rmse_px"]["a"].get<double>(), 0) << name;
      EXPECT_GT(c["pooled_rmse_px"]["b"].get<double>(), 0) << name;
    }
  }
  EXPECT_GT(kfold, 0);
  EXPECT_EQ(holdout, kfold);
  // The shape table covers both sets; the recorded balls travel right to left, as the scene's.
  EXPECT_EQ(r["sim_vs_recorded"]["recorded"]["trajectories"], 70);
  EXPECT_EQ(r["sim_vs_recorded"]["synthetic"]["trajectories"], 8);
  EXPECT_LT(r["sim_vs_recorded"]["recorded"]["u_travel_px"]["median"].get<double>(), -200);
  EXPECT_LT(r["sim_vs_recorded"]["synthetic"]["u_travel_px"]["median"].get<double>(), -200);
  EXPECT_TRUE(fs::exists(options.results_dir / "sim_vs_recorded.png"));
  const std::string report = ReadFile(options.results_dir / "report.md");
  EXPECT_NE(report.find("trained on synthetic + recorded"), std::string::npos);
  EXPECT_NE(report.find("| trained_on_recorded ("), std::string::npos);  // with its pooled RMSE
  // a failing fidelity row of a diagnosed statistic says, from the data, what it is missing
  int diagnosed = 0;
  for (const json& row : r["fidelity"]["rows"]) {
    if (!row.contains("diagnosis")) continue;
    ++diagnosed;
    EXPECT_LT(row["ks_p"].get<double>(), 0.05) << row["statistic"];
    EXPECT_EQ(row["missing"], row["diagnosis"]["text"]);
    EXPECT_NE(report.find(row["missing"].get<std::string>()), std::string::npos);
  }
  EXPECT_GT(diagnosed, 0);
  // With tracker pauses on (recorded.finetune.pauses), the two ensemble rows appear beside the
  // others, each scored on the same recorded throws, and a one-seed "ensemble" of recorded-only
  // models is the recorded-only model itself.
  json paused = json::parse(TinyConfig(3, recorded));
  paused["recorded"]["finetune"]["pauses"] = {{"per_throw", 1.5}};
  const json p = RunStudy(ParseBenchConfig(paused.dump(), "tiny.json", root), options);
  for (const char* row : {"ensemble_pause_pretrained_finetuned", "ensemble_trained_on_recorded"})
    EXPECT_TRUE(finite_positive(p["sim_to_real"][row])) << row;
  EXPECT_EQ(p["sim_to_real"]["ensemble_trained_on_recorded"]["spatial_rmse_px"],
            p["sim_to_real"]["trained_on_recorded"]["spatial_rmse_px"]);
  EXPECT_FALSE(r["sim_to_real"].contains("ensemble_trained_on_recorded"));  // off by default
  // The pause-pretrained models alone are a synthetic-only row: one model per seed, the same on
  // every fold (no recorded throw trained it), scored on each fold's test throws, and again on
  // every recorded throw in the main run; a different model from the pause-free one.
  const json& with_pauses = p["sim_to_real"]["trained_on_synthetic_with_pauses"];
  EXPECT_TRUE(finite_positive(with_pauses));
  EXPECT_EQ(with_pauses["evaluations"], p["sim_to_real"]["folds"].size());
  EXPECT_GE(with_pauses["per_throw"]["spatial"]["ids"].size(), 68u);
  const json& main_recorded = p["runs"][p["main_run"].get<std::string>()]["recorded"];
  EXPECT_TRUE(finite_positive(main_recorded["lstm_tracker_pauses"]));
  EXPECT_NE(main_recorded["lstm_tracker_pauses"]["spatial_rmse_px"],
            main_recorded["lstm"]["spatial_rmse_px"]);
  EXPECT_FALSE(
      r["runs"][r["main_run"].get<std::string>()]["recorded"].contains("lstm_tracker_pauses"));
  // whether study `r` made the comparison called `name`
  auto compared = [](const json& r, const std::string& name) {
    for (const json& c : r["comparisons"])
      if (c["name"] == name) return true;
    return false;
  };
  EXPECT_TRUE(compared(p,
                       "recorded (k-fold): trained_on_synthetic_with_pauses vs "
                       "trained_on_synthetic"));
  EXPECT_NE(
      ReadFile(options.results_dir / "report.md").find("trained on synthetic with tracker pauses"),
      std::string::npos);

  // With two training seeds every LSTM row is trained once per seed and fold, the baselines
  // once per fold; the first seed's figures are the one-seed study's (its stages reused), the
  // second seed's are its own.
  paused["training"]["seeds"] = {1, 2};
  const json two = RunStudy(ParseBenchConfig(paused.dump(), "tiny.json", root), options);
  const json& g2 = two["sim_to_real"];
  const size_t folds = g2["folds"].size();
  for (const char* row :
       {"trained_on_recorded", "trained_on_synthetic", "trained_on_synthetic_plus_recorded",
        "pretrained_synthetic_finetuned_recorded", "pause_pretrained_finetuned",
        "trained_on_synthetic_with_pauses"})
    EXPECT_EQ(g2[row]["evaluations"], 2 * folds) << row;
  for (const char* row : {"ballistic", "ensemble_trained_on_recorded"})
    EXPECT_EQ(g2[row]["evaluations"], folds) << row;
  for (size_t k = 0; k < folds; ++k) {
    const json& one = p["sim_to_real"]["folds"][k];
    const json& per_seed = g2["folds"][k]["per_seed"];
    for (const char* row : {"trained_on_recorded", "trained_on_synthetic_plus_recorded"}) {
      EXPECT_EQ(per_seed[row][0], one[row]) << row << " fold " << k;
      EXPECT_NE(per_seed[row][1], one[row]) << row << " fold " << k;
    }
  }
  // The two synthetic-only models averaged: one evaluation per fold, absent with one seed, and
  // on each fold no worse than its members on average (the squared error of a mean prediction
  // is at most the mean of the members' squared errors).
  EXPECT_FALSE(p["sim_to_real"].contains("ensemble_trained_on_synthetic"));
  ASSERT_TRUE(finite_positive(g2["ensemble_trained_on_synthetic"]));
  EXPECT_EQ(g2["ensemble_trained_on_synthetic"]["evaluations"], folds);
  for (size_t k = 0; k < folds; ++k) {
    const json& members = g2["folds"][k]["per_seed"]["trained_on_synthetic"];
    ASSERT_EQ(members.size(), 2u);
    const double a = members[0].get<double>(), b = members[1].get<double>();
    EXPECT_NE(a, b) << "fold " << k;
    EXPECT_LE(g2["folds"][k]["ensemble_trained_on_synthetic"].get<double>(),
              std::sqrt((a * a + b * b) / 2) + 1e-9)
        << "fold " << k;
  }
  // Real to sim: each (seed, fold)'s recorded-only model on the synthetic test throws, beside
  // each seed's synthetic-only model on the same throws, which is the main run's test score of
  // that model, once per fold; the two rows differ and are compared throw by throw.
  const json& main_test = two["runs"][two["main_run"].get<std::string>()]["test"]["lstm"];
  const json& synthetic_on_synthetic = g2["trained_on_synthetic_on_synthetic_test"];
  const json& recorded_on_synthetic = g2["trained_on_recorded_on_synthetic_test"];
  ASSERT_TRUE(finite_positive(synthetic_on_synthetic));
  ASSERT_TRUE(finite_positive(recorded_on_synthetic));
  EXPECT_EQ(synthetic_on_synthetic["evaluations"], 2 * folds);
  EXPECT_EQ(recorded_on_synthetic["evaluations"], 2 * folds);
  EXPECT_NEAR(synthetic_on_synthetic["spatial_rmse_px"].get<double>(),
              main_test["spatial_rmse_px"].get<double>(), 1e-9);
  EXPECT_EQ(recorded_on_synthetic["per_throw"]["spatial"]["ids"],
            synthetic_on_synthetic["per_throw"]["spatial"]["ids"]);
  EXPECT_NE(recorded_on_synthetic["spatial_rmse_px"], synthetic_on_synthetic["spatial_rmse_px"]);
  EXPECT_TRUE(compared(two,
                       "synthetic test (real to sim): trained_on_synthetic_on_synthetic_test vs "
                       "trained_on_recorded_on_synthetic_test"));
  EXPECT_NE(ReadFile(options.results_dir / "report.md")
                .find("| real to sim: trained on recorded, on the synthetic test throws |"),
            std::string::npos);
  // Along the track: the entry and the rest partition every fold's test windows, and pooled
  // over both each model's RMSE is its row's pooled RMSE (the same (seed, fold) evaluations).
  const json& along = g2["along_the_track"];
  double points = 0;  // every (seed, fold) evaluation's predicted points: windows x w_out x seeds
  for (const json& n : g2["trained_on_recorded"]["per_throw"]["spatial"]["points"])
    points += n.get<double>();
  EXPECT_DOUBLE_EQ(points, static_cast<double>(along["windows"]["entry"].get<int64_t>() +
                                               along["windows"]["rest"].get<int64_t>()) *
                               two["config"]["windows"]["w_out"].get<double>() * 2);
  EXPECT_GT(along["windows"]["entry"].get<int64_t>(), 0);
  for (const char* row : {"trained_on_recorded", "trained_on_synthetic"}) {
    EXPECT_NEAR(along["rmse_px"][row]["all"].get<double>(),
                g2[row]["pooled"]["spatial"]["value"].get<double>(), 1e-9)
        << row;
    EXPECT_NE(along["rmse_px"][row]["entry"], along["rmse_px"][row]["rest"]);
  }
  EXPECT_NE(ReadFile(options.results_dir / "report.md").find("### Where along the track"),
            std::string::npos);
  // Which recorded throws the synthetic-only model loses on: over the throws both rows scored,
  // each row's association counts the throws that have the statistic (a duration every one).
  const json& excess = g2["excess_by_throw"];
  const size_t scored = g2["trained_on_synthetic"]["per_throw"]["spatial"]["ids"].size();
  EXPECT_EQ(excess["a"], "trained_on_synthetic");
  EXPECT_EQ(excess["throws"], scored);
  ASSERT_GE(excess["rows"].size(), 10u);
  EXPECT_EQ(excess["rows"][0]["statistic"], "duration");
  EXPECT_EQ(excess["rows"][0]["value"]["throws"], scored);
  for (const json& row : excess["rows"]) {
    if (!row["value"]["rho"].is_null()) {
      EXPECT_LE(std::abs(row["value"]["rho"].get<double>()), 1.0) << row["statistic"];
    }
  }
  EXPECT_NE(ReadFile(options.results_dir / "report.md")
                .find("### Which recorded throws the synthetic-only model loses on"),
            std::string::npos);
  // the recorded Fig. 5a runs, too
  for (const auto& [label, run] : two["recorded_fig5a"].items()) {
    EXPECT_EQ(run["test"]["lstm"]["evaluations"], 2 * folds) << label;
    EXPECT_EQ(run["test"]["ballistic"]["evaluations"], folds) << label;
  }
  fs::remove_all(root);
}

TEST(Study, GivenRecordedFoldsTestEachListAloneAndOnlyFoldsRunsOne) {
  EVTRAJ_REQUIRE_SHARED("recorded/trajectories");
  const fs::path root =
      fs::temp_directory_path() / ("evtraj_study_folds_" + std::to_string(getpid()));
  const StudyOptions options = ScratchOptions(root);
  fs::create_directories(root);
  // two "sessions": the first 40 recorded throws and the last 30
  std::string first, second;
  for (int i = 1; i <= 70; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "real_traj_%05d.txt\n", i);
    (i <= 40 ? first : second) += name;
  }
  WriteFileAtomic(root / "first.txt", first);
  WriteFileAtomic(root / "second.txt", second);
  // the recorded section as JSON text (json, not string concatenation: GCC 12's -Wrestrict)
  auto recorded = [&](const char* a, const char* b, const json& only_folds) {
    json r = {{"enabled", true},
              {"path", (testing::SharedDir() / "recorded/trajectories").string()},
              {"fold_lists", {(root / a).string(), (root / b).string()}}};
    if (!only_folds.is_null()) r["only_folds"] = only_folds;
    return r.dump();
  };
  const json r = RunStudy(
      ParseBenchConfig(TinyConfig(2, recorded("first.txt", "second.txt", json::array({1}))),
                       "tiny.json", root),
      options);
  // one fold ran: the second list's throws, tested by models that never saw them
  const json& gap = r["sim_to_real"];
  ASSERT_EQ(gap["folds"].size(), 1u);
  EXPECT_EQ(gap["folds"][0]["fold"], 1);
  std::vector<int> tested;
  for (const json& t : gap["folds"][0]["test_throws"]) tested.push_back(t.get<int>());
  ASSERT_EQ(tested.size(), 30u);
  for (int i = 0; i < 30; ++i) EXPECT_EQ(tested[size_t(i)], 40 + i);
  for (const char* row : {"trained_on_recorded", "trained_on_synthetic"}) {
    EXPECT_EQ(gap[row]["evaluations"], 1) << row;
    for (const json& id : gap[row]["per_throw"]["spatial"]["ids"]) EXPECT_GE(id.get<int>(), 40);
  }
  for (const auto& [label, run] : r["recorded_fig5a"].items())
    EXPECT_EQ(run["test"]["lstm"]["evaluations"], 1) << label;
  const std::string report = ReadFile(options.results_dir / "report.md");
  EXPECT_NE(report.find("2-fold cross-validation by the given lists of throws"), std::string::npos);
  EXPECT_NE(report.find("Only fold 1 ran"), std::string::npos);
  // a throw in two lists, or in none, is refused when the config is read
  WriteFileAtomic(root / "overlap.txt", "real_traj_00040.txt\n" + second);
  try {
    ParseBenchConfig(TinyConfig(2, recorded("first.txt", "overlap.txt", nullptr)), "tiny.json",
                     root);
    ADD_FAILURE() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("real_traj_00040"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("overlap.txt"), std::string::npos) << e.what();
  }
  WriteFileAtomic(root / "short.txt", "real_traj_00041.txt\n");
  try {
    ParseBenchConfig(TinyConfig(2, recorded("first.txt", "short.txt", nullptr)), "tiny.json", root);
    ADD_FAILURE() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("real_traj_00042"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("none of the 2 fold lists"), std::string::npos)
        << e.what();
  }
  fs::remove_all(root);
}

}  // namespace
}  // namespace evtraj::study

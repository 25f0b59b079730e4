#include "evtraj/study/config.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include "evtraj/core/util/error.h"

namespace evtraj::study {
namespace {

namespace fs = std::filesystem;

const fs::path kBench = fs::path(EVTRAJ_SOURCE_DIR) / "bench";

TEST(BenchConfig, PaperConfigHasThePapersValues) {
  const BenchConfig c = LoadBenchConfig(kBench / "paper.json");
  EXPECT_EQ(c.name, "paper");
  EXPECT_EQ(c.scene, (kBench / "../scenes/icub_table_calibrated_release.json").lexically_normal());
  EXPECT_TRUE(fs::exists(c.scene));
  EXPECT_EQ(c.dataset.throws, 250);
  EXPECT_EQ(c.dataset.trajectories(), 500);
  EXPECT_FALSE(c.split.fractions);
  EXPECT_DOUBLE_EQ(c.split.train_fraction(), 0.94);
  EXPECT_DOUBLE_EQ(c.split.validation_fraction(), 0.04);
  EXPECT_EQ(c.windows.w_in, 20);
  EXPECT_EQ(c.windows.w_out, 45);
  EXPECT_EQ(c.training.epochs, 200);
  EXPECT_EQ(c.training.batch, 128);
  EXPECT_DOUBLE_EQ(c.training.learning_rate, 0.01);
  EXPECT_EQ(c.sampling.spatial_d_px, (std::vector<double>{2, 4, 6, 8, 10, 12}));
  EXPECT_EQ(c.recorded.mode, "auto");
  EXPECT_EQ(c.recorded.enabled, fs::is_directory(c.recorded.path));
}

TEST(BenchConfig, EveryShippedConfigLoadsAndRoundTrips) {
  for (const char* name : {"paper", "default", "ci"}) {
    const BenchConfig c = LoadBenchConfig(kBench / (std::string(name) + ".json"));
    EXPECT_EQ(c.name, name);
    // ToJson is a complete config: parsing it gives the same config back
    const BenchConfig again = ParseBenchConfig(c.ToJson().dump(), "roundtrip", kBench);
    EXPECT_EQ(again.ToJson(), c.ToJson()) << name;
  }
}

TEST(BenchConfig, CalibrationBlockConfigsEachHaveTheirSceneAndTheBlocksPartitionTheThrows) {
  const fs::path scenes = kBench / "../scenes/calibration_blocks";
  std::set<std::string> listed;
  size_t lines = 0;
  for (int k = 0; k < 5; ++k) {
    for (const char* suffix : {"", "_250"}) {
      const std::string name = "block" + std::to_string(k) + suffix;
      const BenchConfig c = LoadBenchConfig(kBench / "calibration_blocks" / (name + ".json"));
      EXPECT_EQ(c.scene, (scenes / ("scene" + std::to_string(k) + ".json")).lexically_normal());
      EXPECT_TRUE(fs::exists(c.scene)) << c.scene;
      EXPECT_FALSE(c.recorded.cross_validation) << name;  // scored on every throw, no k-fold
      EXPECT_EQ(c.training.seeds.size(), 3u) << name;
    }
    std::ifstream in(scenes / ("block" + std::to_string(k) + ".txt"));
    for (std::string line; std::getline(in, line);) {
      if (line.empty() || line[0] == '#') continue;
      listed.insert(line);
      ++lines;
    }
  }
  // five blocks of 14 consecutive throws: each of the 70 recorded throws exactly once
  EXPECT_EQ(lines, 70u);
  ASSERT_EQ(listed.size(), 70u);
  EXPECT_EQ(*listed.begin(), "real_traj_00001.txt");
  EXPECT_EQ(*listed.rbegin(), "real_traj_00070.txt");
}

TEST(BenchConfig, DefaultsFillMissingSections) {
  const BenchConfig c = ParseBenchConfig(R"({"name": "x", "scene": "s.json"})", "inline", "/base");
  EXPECT_EQ(c.scene, fs::path("/base/s.json"));
  EXPECT_EQ(c.dataset.throws, 250);
  EXPECT_TRUE(c.split.fractions);
  EXPECT_DOUBLE_EQ(c.split.train_fraction(), 0.94);
  EXPECT_EQ(c.training.decoder, "repeat");
  EXPECT_EQ(c.recorded.finetune_learning_rates, (std::vector<double>{0.01, 0.003, 0.001}));
  EXPECT_EQ(c.recorded.finetune_epochs, 0);
  const BenchConfig fractions = ParseBenchConfig(
      R"({"name": "x", "scene": "s.json",
          "split": {"train": 0.8, "validation": 0.1, "test": 0.1}})",
      "inline", "/base");
  EXPECT_TRUE(fractions.split.fractions);
  EXPECT_DOUBLE_EQ(fractions.split.validation_fraction(), 0.1);
}

// Parsing `text` fails with a message containing every one of `needles`.
void ExpectError(const std::string& text, std::initializer_list<std::string> needles) {
  try {
    ParseBenchConfig(text, "bench/bad.json", "/base");
    ADD_FAILURE() << "no error for " << text;
  } catch (const Error& e) {
    for (const auto& n : needles) {
      EXPECT_NE(std::string(e.what()).find(n), std::string::npos)
          << "'" << e.what() << "' lacks '" << n << "'";
    }
  }
}

// "tracker_bias" is a path like "scene": resolved against the config's folder, kept as written
// in ToJson (absent when not given), and an empty one is an error naming the field.
TEST(BenchConfig, TrackerBiasIsAPathResolvedLikeTheScene) {
  const BenchConfig none =
      ParseBenchConfig(R"({"name": "x", "scene": "s.json"})", "inline", "/base");
  EXPECT_TRUE(none.tracker_bias.empty());
  EXPECT_FALSE(none.ToJson().contains("tracker_bias"));
  const BenchConfig c = ParseBenchConfig(
      R"({"name": "x", "scene": "s.json", "tracker_bias": "../fields/b.json"})", "inline", "/base");
  EXPECT_EQ(c.tracker_bias, std::filesystem::path("/fields/b.json"));
  EXPECT_EQ(c.ToJson().at("tracker_bias"), "../fields/b.json");
  try {
    ParseBenchConfig(R"({"name": "x", "scene": "s.json", "tracker_bias": ""})", "bench/b.json",
                     "/base");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("bench/b.json"), std::string::npos) << m;
    EXPECT_NE(m.find("/tracker_bias"), std::string::npos) << m;
  }
}

TEST(BenchConfig, ErrorsNameFilePathAndExpectation) {
  const std::string head = R"({"name": "x", "scene": "s.json", )";
  // not JSON
  ExpectError("{", {"bench/bad.json", "not valid JSON"});
  // missing
  ExpectError(R"({"scene": "s.json"})", {"/name", "missing"});
  ExpectError(R"({"name": "x"})", {"/scene", "missing"});
  // unknown keys, at the top and nested
  ExpectError(head + R"("extra": 1})", {"bench/bad.json", "/extra", "unknown key"});
  ExpectError(head + R"("training": {"epoch": 3}})", {"/training/epoch", "unknown key", "epochs"});
  // wrong types
  ExpectError(head + R"("training": {"epochs": "many"}})",
              {"/training/epochs", "expected an integer", "\"many\" (string)"});
  ExpectError(head + R"("training": {"epochs": 20.5}})", {"/training/epochs", "integer"});
  ExpectError(head + R"("dataset": {"flips": 1}})", {"/dataset/flips", "true or false"});
  ExpectError(head + R"("sampling": {"spatial_d_px": 2}})",
              {"/sampling/spatial_d_px", "an array of numbers"});
  ExpectError(head + R"("windows": []})", {"/windows", "an object"});
  ExpectError(head + R"("dataset": {"seed": -1}})", {"/dataset/seed", "non-negative"});
  // out of range
  ExpectError(head + R"("training": {"epochs": 0}})", {"/training/epochs", "[1, 100000]"});
  ExpectError(head + R"("training": {"learning_rate": -0.1}})", {"/training/learning_rate"});
  ExpectError(head + R"("sampling": {"fixed_f_ms": [5, 0]}})", {"/sampling/fixed_f_ms/1"});
  ExpectError(head + R"("sampling": {"spatial_d_px": [2, 2]}})", {"distinct"});
  ExpectError(head + R"("sampling": {"max_gap_ms": -1}})", {"/sampling/max_gap_ms", "[0, 100000]"});
  ExpectError(head + R"("windows": {"w_in_sweep": [20, 1]}})", {"/windows/w_in_sweep/1"});
  ExpectError(head + R"("baselines": {"restitution": 1.2}})", {"/baselines/restitution", "[0, 1]"});
  ExpectError(head + R"("training": {"decoder": "lstm"}})", {"/training/decoder", "\"repeat\""});
  ExpectError(R"({"name": "a b", "scene": "s.json"})", {"/name"});
  // split consistency
  ExpectError(head + R"("split": {"train": 470, "validation": 20, "test": 20}})",
              {"/split", "add up to the 500 trajectories"});
  ExpectError(head + R"("split": {"train": 471, "validation": 19, "test": 10}})",
              {"/split", "even"});
  ExpectError(head + R"("split": {"train": 0.8, "validation": 0.1, "test": 0.2}})",
              {"/split", "add up to 1"});
  ExpectError(head + R"("split": {"train": 470}})", {"/split", "all of"});
  // recorded set required but absent
  ExpectError(head + R"("recorded": {"enabled": true, "path": "/no/such/dir"}})",
              {"/recorded/path", "/no/such/dir"});
  ExpectError(head + R"("recorded": {"enabled": "yes"}})", {"/recorded/enabled", "\"auto\""});
  ExpectError(head + R"("recorded": {"enabled": true, "path": ")" + kBench.string() +
                  R"(", "holdout": "/no/such/list.txt"}})",
              {"/recorded/holdout", "/no/such/list.txt", "one per line"});
  ExpectError(head + R"("recorded": {"enabled": true, "path": ")" + kBench.string() +
                  R"(", "fold_lists": ["/no/such/a.txt", "/no/such/b.txt"]}})",
              {"/recorded/fold_lists/0", "/no/such/a.txt", "one per line"});
  ExpectError(head + R"("recorded": {"fold_lists": ["a.txt"]}})",
              {"/recorded/fold_lists", "at least 2"});
  ExpectError(head + R"("recorded": {"fold_lists": ["a.txt", 3]}})", {"/recorded/fold_lists/1"});
  ExpectError(head + R"("recorded": {"folds": 5, "fold_lists": ["a.txt", "b.txt"]}})",
              {"/recorded/folds", "number of fold_lists (2)"});
  ExpectError(head + R"("recorded": {"folds": 3, "only_folds": [3]}})",
              {"/recorded/only_folds/0", "[0, 2]"});
  ExpectError(head + R"("recorded": {"finetune": {"learning_rates": [0.01, 0]}}})",
              {"/recorded/finetune/learning_rates/1", "(0, 1]"});
  ExpectError(head + R"("recorded": {"finetune": {"learning_rates": []}}})",
              {"/recorded/finetune/learning_rates", "at least one"});
  ExpectError(head + R"("recorded": {"finetune": {"lr": 0.1}}})",
              {"/recorded/finetune/lr", "unknown key"});
  // end-point section (issue 16)
  ExpectError(head + R"("endpoint": {"enabled": 1}})", {"/endpoint/enabled", "true or false"});
  ExpectError(head + R"("endpoint": {"w_in": 0}})", {"/endpoint/w_in"});
  ExpectError(head + R"("endpoint": {"compare_fixed_f_ms": 0}})", {"/endpoint/compare_fixed_f_ms"});
  ExpectError(head + R"("endpoint": {"epoch": 3}})", {"/endpoint/epoch", "unknown key"});
}

}  // namespace
}  // namespace evtraj::study

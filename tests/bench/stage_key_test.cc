// Stage keys are computed, never written by hand: every option a stage runs with, and the code of
// every module it runs, is in its key; equal inputs give equal keys.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <tuple>

#include "evtraj/core/util/atomic_file.h"
#include "evtraj/core/util/error.h"
#include "evtraj/study/code_hash.h"
#include "evtraj/study/config.h"
#include "stages.h"

namespace evtraj::study {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

BenchConfig Parse(const json& j) {
  return ParseBenchConfig(j.dump(), "test.json", EVTRAJ_SOURCE_DIR "/bench");
}

json BaseConfig() {
  BenchConfig c = LoadBenchConfig(EVTRAJ_SOURCE_DIR "/bench/ci.json");
  json j = c.ToJson();
  j["recorded"]["enabled"] = false;
  return j;
}

// Every leaf (number, boolean, string) of `value` with its JSON pointer.
void Leaves(const json& value, const std::string& path, std::vector<std::string>* out) {
  if (value.is_object()) {
    for (const auto& [k, v] : value.items()) Leaves(v, path + "/" + k, out);
  } else if (!value.is_array()) {
    out->push_back(path);
  }
}

// A different valid value for the leaf at `path` of a config.
json Perturbed(const json& leaf, const std::string& path) {
  if (leaf.is_boolean()) return !leaf.get<bool>();
  if (path == "/emulation/renderer") return leaf == "osmesa" ? "analytic" : "osmesa";
  if (path == "/tracker/kind") return leaf == "roi" ? "com" : "roi";
  if (path == "/tracker/com/stamp") return leaf == "newest" ? "oldest" : "newest";
  if (leaf.is_number_integer()) return leaf.get<int64_t>() + 1;
  if (leaf.is_number()) return leaf.get<double>() * 1.01 + 1e-3;
  ADD_FAILURE() << "no perturbation for " << path;
  return leaf;
}

TEST(StageKey, EveryEmulatorAndTrackerOptionIsInTheTrackKey) {
  const json base = BaseConfig();
  const BenchConfig c = Parse(base);
  const std::string simulate = SimulateKey(c).hash;
  const std::string track = TrackKey(c, SimulateKey(c)).hash;
  std::vector<std::string> leaves;
  Leaves(base["emulation"], "/emulation", &leaves);
  Leaves(base["tracker"], "/tracker", &leaves);
  // renderer, 6 timing, 12 pixel-model, kind + 6 ROI + 7 COM tracker fields, enabled
  ASSERT_GE(leaves.size(), 34u);
  for (const std::string& leaf : leaves) {
    json j = base;
    const json::json_pointer p(leaf);
    j[p] = Perturbed(j[p], leaf);
    if (leaf == "/emulation/timing/min_frame_interval_us") j[p] = 60;
    BenchConfig changed;
    ASSERT_NO_THROW(changed = Parse(j)) << leaf;
    EXPECT_EQ(SimulateKey(changed).hash, simulate) << leaf << " must not touch the simulate key";
    EXPECT_NE(TrackKey(changed, SimulateKey(changed)).hash, track) << leaf;
  }
}

TEST(StageKey, SamplerDatasetAndTrainingOptionsAreInTheTrainKey) {
  const json base = BaseConfig();
  const BenchConfig c = Parse(base);
  const StageKey track = TrackKey(c, SimulateKey(c));
  const RunSpec main = MainRun(c);
  const std::string key = TrainKey(c, track, "none", main, 1).hash;
  // the run itself: strategy, parameter, window lengths
  for (RunSpec other : {RunSpec{"fixed", 2, 20, 45}, RunSpec{"spatial", 3, 20, 45},
                        RunSpec{"spatial", 2, 21, 45}, RunSpec{"spatial", 2, 20, 44}}) {
    EXPECT_NE(TrainKey(c, track, "none", other, 1).hash, key) << other.Label();
  }
  // every training option but threads, the split and flips
  for (const char* leaf : {"/training/epochs", "/training/batch", "/training/learning_rate",
                           "/training/hidden", "/training/seed", "/split/train"}) {
    json j = base;
    const json::json_pointer p(leaf);
    if (std::string(leaf) == "/split/train") {
      j["split"] = {{"train", 38}, {"validation", 6}, {"test", 4}};
    } else {
      j[p] = Perturbed(j[p], leaf);
    }
    const BenchConfig changed = Parse(j);
    EXPECT_NE(TrainKey(changed, track, "none", MainRun(changed), 1).hash, key) << leaf;
  }
  {
    // flips (with a split given as fractions, valid either way)
    json j = base;
    j["split"] = {{"train", 0.8}, {"validation", 0.1}, {"test", 0.1}};
    const BenchConfig with = Parse(j);
    j["dataset"]["flips"] = false;
    const BenchConfig without = Parse(j);
    EXPECT_NE(TrainKey(with, track, "none", main, 1).hash,
              TrainKey(without, track, "none", main, 1).hash);
  }
  {
    json j = base;
    j["sampling"]["spatial_mode"] = "first-past";
    EXPECT_NE(TrainKey(Parse(j), track, "none", main, 1).hash, key);
  }
  {
    json j = base;
    j["training"]["decoder"] = "ar";
    EXPECT_NE(TrainKey(Parse(j), track, "none", main, 1).hash, key);
  }
  // threads do not change results, so they are not in any key
  json j = base;
  j["training"]["threads"] = 1;
  j["dataset"]["threads"] = 1;
  const BenchConfig one = Parse(j);
  EXPECT_EQ(TrainKey(one, track, "none", main, 1).hash, key);
  EXPECT_EQ(TrackKey(one, SimulateKey(one)).hash, track.hash);
  // upstream: other tracks or another recorded set
  StageKey other_track = track;
  other_track.hash = "0123456789abcdef";
  EXPECT_NE(TrainKey(c, other_track, "none", main, 1).hash, key);
  EXPECT_NE(TrainKey(c, track, "fedcba9876543210", main, 1).hash, key);
}

TEST(StageKey, KeysHoldTheCodeOfTheModulesTheStageRuns) {
  const BenchConfig c = Parse(BaseConfig());
  const StageKey simulate = SimulateKey(c);
  const StageKey track = TrackKey(c, simulate);
  const StageKey train = TrainKey(c, track, "none", MainRun(c), 1);
  EXPECT_EQ(simulate.key["code"]["sim"], CodeHash("sim"));
  EXPECT_FALSE(simulate.key["code"].contains("emulator"));
  EXPECT_EQ(track.key["code"]["emulator"], CodeHash("emulator"));
  // the OSMesa renderer's code is in the key of a study that renders with it, and only there
  json osmesa = BaseConfig(), analytic = BaseConfig();
  osmesa["emulation"]["renderer"] = "osmesa";
  analytic["emulation"]["renderer"] = "analytic";
  const StageKey with = TrackKey(Parse(osmesa), simulate);
  const StageKey without = TrackKey(Parse(analytic), simulate);
  EXPECT_EQ(with.key["code"]["emulator_osmesa"], CodeHash("emulator_osmesa"));
  EXPECT_FALSE(without.key["code"].contains("emulator_osmesa"));
  EXPECT_NE(CodeHash("emulator_osmesa"), CodeHash("emulator"));
  EXPECT_EQ(track.key["code"]["core_track"], CodeHash("core_track"));
  EXPECT_EQ(train.key["code"]["core_learn"], CodeHash("core_learn"));
  EXPECT_EQ(train.key["code"]["stage_learn"], CodeHash("stage_learn"));
  // and every key the build's toolchain (compiler, type, flags), readable in Toolchain()
  for (const json* k : {&simulate.key, &track.key, &train.key})
    EXPECT_EQ((*k)["code"]["toolchain"], CodeHash("toolchain"));
  EXPECT_NE(Toolchain().find("GNU"), std::string::npos) << Toolchain();
  EXPECT_NE(Toolchain().find("-march="), std::string::npos) << Toolchain();
  // a different code hash is a different key
  EXPECT_NE(KeyOf("train", train.key["inputs"], train.key["options"], {"core_learn"}).hash,
            KeyOf("train", train.key["inputs"], train.key["options"], {"core_track"}).hash);
  EXPECT_THROW(CodeHash("no_such_module"), Error);
  // the same config twice gives the same keys (the rerun reuses everything: study_test)
  const BenchConfig again = Parse(BaseConfig());
  EXPECT_EQ(TrainKey(again, TrackKey(again, SimulateKey(again)), "none", MainRun(again), 1).hash,
            train.hash);
}

// The generator behind CodeHash: any edit of a hashed file changes its module's hash, a file
// of another module does not; another toolchain changes the toolchain entry alone.
TEST(StageKey, CodeHashChangesWithAnyEditOfTheModulesFiles) {
  const fs::path dir = fs::temp_directory_path() / ("evtraj_code_hash_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  WriteFileAtomic(dir / "a.cc", "int a() { return 1; }\n");
  WriteFileAtomic(dir / "b.cc", "int b() { return 2; }\n");
  auto inputs = [&](const std::string& toolchain) {
    WriteFileAtomic(dir / "inputs.cmake",
                    "set(EVTRAJ_CODE_HASH_NAMES mod_a mod_b)\n"
                    "set(EVTRAJ_TOOLCHAIN \"" +
                        toolchain +
                        "\")\n"
                        "set(EVTRAJ_CODE_HASH_FILES_mod_a \"" +
                        (dir / "a.cc").string() +
                        "\")\n"
                        "set(EVTRAJ_CODE_HASH_FILES_mod_b \"" +
                        (dir / "b.cc").string() + "\")\n");
  };
  inputs("GNU 12.2.0, Release: -O3 -march=x86-64-v3");
  auto generate = [&] {
    const std::string cmd = "cmake -DINPUTS=" + (dir / "inputs.cmake").string() +
                            " -DOUT=" + (dir / "table.cc").string() + " -DROOT=" + dir.string() +
                            " -P " EVTRAJ_SOURCE_DIR "/cmake/code_hash_write.cmake";
    EXPECT_EQ(std::system(cmd.c_str()), 0);
    const std::string text = ReadFile(dir / "table.cc");
    auto hash_of = [&](const std::string& m) {
      const size_t at = text.find("{\"" + m + "\", \"");
      return at == std::string::npos ? std::string() : text.substr(at + m.size() + 6, 16);
    };
    return std::tuple{hash_of("mod_a"), hash_of("mod_b"), hash_of("toolchain")};
  };
  const auto before = generate();
  ASSERT_EQ(std::get<0>(before).size(), 16u);
  ASSERT_EQ(std::get<2>(before).size(), 16u);
  WriteFileAtomic(dir / "a.cc", "int a() { return 1; }  // a comment\n");
  const auto after = generate();
  EXPECT_NE(std::get<0>(after), std::get<0>(before));
  EXPECT_EQ(std::get<1>(after), std::get<1>(before));
  EXPECT_EQ(std::get<2>(after), std::get<2>(before));
  // another build of the same files: only the toolchain entry moves
  inputs("GNU 12.2.0, RelWithDebInfo: -O2 -g -march=x86-64-v3 -fsanitize=address,undefined");
  const auto rebuilt = generate();
  EXPECT_EQ(std::get<0>(rebuilt), std::get<0>(after));
  EXPECT_NE(std::get<2>(rebuilt), std::get<2>(after));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace evtraj::study

// The open benchmark end to end through the evtraj program: a tiny study, its main run exported,
// our LSTM's predictions written by `evtraj predict` and scored by `evtraj score` (must give
// results.json's figures exactly), the scorer against known offsets, every bad submission, the
// online replay of the shipped asynchronous predictor, and the two example predictors.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "../shared_data.h"
#include "evtraj/core/util/atomic_file.h"
#include "evtraj/core/util/npz.h"

namespace evtraj {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

const std::string kEvtraj = EVTRAJ_BINARY;

struct Result {
  int code = -1;
  std::string out, err;
};

// Runs a shell command, capturing stdout and stderr.
Result Shell(const std::string& command, const fs::path& dir) {
  const fs::path out = dir / "cmd.out", err = dir / "cmd.err";
  const int status = std::system((command + " > " + out.string() + " 2> " + err.string()).c_str());
  Result r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = fs::exists(out) ? ReadFile(out) : "";
  r.err = fs::exists(err) ? ReadFile(err) : "";
  return r;
}

std::string NumpyPython() {
  for (const char* p : {"/usr/bin/python3", "python3"}) {
    const std::string cmd = std::string(p) + " -c 'import numpy' >/dev/null 2>&1";
    if (std::system(cmd.c_str()) == 0) return p;
  }
  return "";
}

// A tiny study as tests/bench/study_test.cc's (projected ground truth, 10 throws of which 3 are
// tested, 3 epochs).
std::string TinyConfig(const std::string& recorded) {
  return R"({
    "name": "openbench_tiny",
    "scene": ")" +
         (fs::path(EVTRAJ_SOURCE_DIR) / "scenes/icub_table.json").string() + R"(",
    "dataset": {"throws": 10, "seed": 3, "flips": true, "threads": 2},
    "split": {"train": 12, "validation": 2, "test": 6},
    "emulation": {"enabled": false},
    "windows": {"w_in": 10, "w_out": 15, "w_out_sweep": [], "w_in_sweep": [], "sweep_d_px": 4},
    "sampling": {"spatial_d_px": [4], "fixed_f_ms": [10], "input_window_ms": 60, "output_window_ms": 90},
    "training": {"epochs": 3, "batch": 64, "learning_rate": 0.01, "hidden": 8, "seed": 1, "threads": 1},
    "statistics": {"resamples": 200},
    "recorded": )" +
         recorded + R"(
  })";
}

class OpenBench : public ::testing::Test {
 protected:
  // The cache is shared by the test processes (stage locks make that safe); everything else is
  // this process's own.
  static void SetUpTestSuite() {
    base_ = fs::temp_directory_path() / "evtraj_open_bench_test";
    dir_ = base_ / std::to_string(getpid());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    WriteFileAtomic(dir_ / "tiny.json", TinyConfig(R"({"enabled": false})"));
    const std::string common =
        " --config " + (dir_ / "tiny.json").string() + " --cache " + (base_ / "cache").string();
    Result r = Shell(
        kEvtraj + " bench" + common + " --out " + (dir_ / "results").string() + " --quiet", dir_);
    ASSERT_EQ(r.code, 0) << r.err;
    for (const char* format : {"npz", "csv"}) {
      r = Shell(kEvtraj + " export --study " + (dir_ / "tiny.json").string() + " --cache " +
                    (base_ / "cache").string() + " --run main --quiet --format " + format +
                    " --out " + (dir_ / (std::string("export_") + format)).string(),
                dir_);
      ASSERT_EQ(r.code, 0) << r.err;
    }
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  static fs::path Export(const std::string& format = "npz") { return dir_ / ("export_" + format); }
  static json ResultsJson() { return json::parse(ReadFile(dir_ / "results" / "results.json")); }
  static json Dataset() { return json::parse(ReadFile(Export() / "dataset.json")); }

  // `evtraj score` of `predictions` on the test set; its JSON (fails the test on an error).
  static json Score(const fs::path& predictions, const std::string& name,
                    const fs::path& windows = Export()) {
    const fs::path out = dir_ / ("score_" + name + ".json");
    const Result r = Shell(kEvtraj + " score --windows " + windows.string() + " --predictions " +
                               predictions.string() + " --name " + name + " --out " + out.string(),
                           dir_);
    EXPECT_EQ(r.code, 0) << r.err;
    return r.code == 0 ? json::parse(ReadFile(out)) : json();
  }

  // The stderr of a score that must fail.
  static std::string ScoreError(const fs::path& predictions) {
    const Result r = Shell(kEvtraj + " score --windows " + Export().string() + " --predictions " +
                               predictions.string(),
                           dir_);
    EXPECT_EQ(r.code, 1) << "expected an error for " << predictions << ", got: " << r.out;
    return r.err;
  }

  static fs::path base_, dir_;
};
fs::path OpenBench::base_, OpenBench::dir_;

TEST_F(OpenBench, RoundTripGivesTheFiguresOfResultsJson) {
  const json results = ResultsJson();
  const json& lstm = results["runs"][results["main_run"].get<std::string>()]["test"]["lstm"];
  for (const char* format : {"npz", "csv"}) {
    SCOPED_TRACE(format);
    const fs::path p = dir_ / (std::string("lstm.") + format);
    const Result r =
        Shell(kEvtraj + " predict --model " + (Export(format) / "models/lstm_seed1").string() +
                  " --windows " + Export(format).string() + " --out " + p.string(),
              dir_);
    ASSERT_EQ(r.code, 0) << r.err;
    const json s = Score(p, "lstm", Export(format));
    ASSERT_FALSE(s.is_null());
    for (const char* m : {"spatial_rmse_px", "temporal_rmse_ms", "final_spatial_rmse_px",
                          "final_temporal_rmse_ms", "windows"})
      EXPECT_EQ(s["score"][m], lstm[m]) << m;
    EXPECT_EQ(s["score"]["stats"], lstm["stats"]);
    EXPECT_EQ(s["score"]["per_throw"], lstm["per_throw"]);
    // the paired test against the ballistic baseline is the study's, verdict included
    bool compared = false;
    for (const json& c : results["comparisons"]) {
      if (c["name"] != "synthetic: LSTM vs ballistic (main run)") continue;
      for (const json& d : s["comparisons"]) {
        if (d["b"] != "ballistic") continue;
        compared = true;
        ASSERT_TRUE(c.contains("comparison")) << c.dump();
        EXPECT_EQ(d.value("comparison", json()).dump(), c["comparison"].dump());
        EXPECT_EQ(d["verdict"], c["verdict"]);
      }
    }
    EXPECT_TRUE(compared);
  }
}

TEST_F(OpenBench, ScorerMatchesKnownOffsets) {
  const json d = Dataset();
  const NpzMembers test = ReadNpz(Export() / d["sets"]["test"]["file"].get<std::string>());
  std::vector<double> targets = NpzMember(test, "targets", "test").ToDoubles("targets");
  const NpyArray& ids = NpzMember(test, "window_id", "test");
  const std::vector<int64_t> shape = NpzMember(test, "targets", "test").shape;
  ASSERT_GT(shape[0], 10);
  // (3, 4) px off everywhere: spatial RMSE 5 px, temporal 0; then 2 ms late: temporal 2 ms
  std::vector<double> p = targets;
  for (size_t i = 0; i < p.size(); i += 3) p[i] += 3, p[i + 1] += 4;
  WriteNpz(dir_ / "offset.npz", {{"window_id", ids},
                                 {"predictions", NpyArray::Float64(shape, p)},
                                 {"units", NpyArray::String("px,px,ms")}});
  json s = Score(dir_ / "offset.npz", "offset")["score"];
  EXPECT_NEAR(s["spatial_rmse_px"].get<double>(), 5.0, 1e-12);
  EXPECT_NEAR(s["final_spatial_rmse_px"].get<double>(), 5.0, 1e-12);
  EXPECT_EQ(s["temporal_rmse_ms"].get<double>(), 0.0);
  EXPECT_NEAR(s["stats"]["spatial_rmse_px"]["ci_low"].get<double>(), 5.0, 1e-12);
  for (size_t i = 2; i < p.size(); i += 3) p[i] += 2;
  WriteNpz(dir_ / "late.npz", {{"window_id", ids},
                               {"predictions", NpyArray::Float64(shape, p)},
                               {"units", NpyArray::String("px,px,ms")}});
  s = Score(dir_ / "late.npz", "late")["score"];
  EXPECT_NEAR(s["temporal_rmse_ms"].get<double>(), 2.0, 1e-12);

  // the truth itself, normalised with the set's training normalisation and flagged so
  const json& n = d["sets"]["test"]["normalization"];
  std::vector<double> norm = targets;
  for (size_t i = 0; i < norm.size(); ++i)
    norm[i] =
        (norm[i] - n["target_mean"][i % 3].get<double>()) / n["target_std"][i % 3].get<double>();
  WriteNpz(dir_ / "normalized.npz", {{"window_id", ids},
                                     {"predictions", NpyArray::Float64(shape, norm)},
                                     {"units", NpyArray::String("normalized")}});
  s = Score(dir_ / "normalized.npz", "normalized")["score"];
  EXPECT_LT(s["spatial_rmse_px"].get<double>(), 1e-9);
  EXPECT_LT(s["temporal_rmse_ms"].get<double>(), 1e-9);
}

TEST_F(OpenBench, BadSubmissionsGiveClearErrors) {
  const json d = Dataset();
  const NpzMembers test = ReadNpz(Export() / d["sets"]["test"]["file"].get<std::string>());
  const std::vector<double> targets = NpzMember(test, "targets", "test").ToDoubles("targets");
  const std::vector<int64_t> ids = NpzMember(test, "window_id", "test").ToInt64s("ids");
  const int64_t n = static_cast<int64_t>(ids.size()), w_out = d["run"]["w_out"].get<int64_t>();
  auto write = [&](const std::string& name, std::vector<int64_t> id, std::vector<double> p,
                   std::vector<int64_t> shape, const char* units) {
    NpzMembers m = {{"window_id", NpyArray::Int64({static_cast<int64_t>(id.size())}, id)},
                    {"predictions", NpyArray::Float64(shape, p)}};
    if (units != nullptr) m.push_back({"units", NpyArray::String(units)});
    WriteNpz(dir_ / name, m);
    return dir_ / name;
  };
  const std::vector<int64_t> full = {n, w_out, 3};
  const size_t per = static_cast<size_t>(w_out) * 3;

  std::vector<int64_t> fewer(ids.begin(), ids.end() - 1);
  std::vector<double> fewer_p(targets.begin(), targets.end() - static_cast<int64_t>(per));
  EXPECT_NE(ScoreError(write("missing.npz", fewer, fewer_p, {n - 1, w_out, 3}, "px,px,ms"))
                .find("have no prediction (missing window ids " + std::to_string(ids.back())),
            std::string::npos);

  std::vector<int64_t> extra = ids;
  extra[0] = 1000000000;
  EXPECT_NE(ScoreError(write("extra.npz", extra, targets, full, "px,px,ms"))
                .find("extra window id 1000000000"),
            std::string::npos);
  extra[0] = 0;  // the first training window
  EXPECT_NE(ScoreError(write("train_id.npz", extra, targets, full, "px,px,ms"))
                .find("it is a window of set 'train'"),
            std::string::npos);

  std::vector<int64_t> twice = ids;
  twice[1] = twice[0];
  EXPECT_NE(ScoreError(write("twice.npz", twice, targets, full, "px,px,ms")).find("appears twice"),
            std::string::npos);

  std::vector<double> short_p(static_cast<size_t>(n) * (per - 3));
  EXPECT_NE(ScoreError(write("shape.npz", ids, short_p, {n, w_out - 1, 3}, "px,px,ms"))
                .find("predictions has shape (" + std::to_string(n) + ", " +
                      std::to_string(w_out - 1) + ", 3), expected"),
            std::string::npos);

  std::vector<double> nan = targets;
  nan[per + 4] = NAN;  // window 1, point 2, y
  EXPECT_NE(ScoreError(write("nan.npz", ids, nan, full, "px,px,ms"))
                .find("window id " + std::to_string(ids[1]) + ", point 2, y: nan is not a finite"),
            std::string::npos);

  EXPECT_NE(ScoreError(write("units.npz", ids, targets, full, "m,m,s")).find("units 'm,m,s'"),
            std::string::npos);
  EXPECT_NE(
      ScoreError(write("no_units.npz", ids, targets, full, nullptr)).find("no member 'units'"),
      std::string::npos);

  WriteFileAtomic(dir_ / "header.csv", "window_id,k,x,y,t\n");
  EXPECT_NE(ScoreError(dir_ / "header.csv").find("header 'window_id,k,x,y,t'"), std::string::npos);
  WriteFileAtomic(dir_ / "k.csv",
                  "window_id,k,x_px,y_px,toa_ms\n" + std::to_string(ids[0]) + ",99,1,2,3\n");
  EXPECT_NE(ScoreError(dir_ / "k.csv").find(":2: k = 99, expected 1.." + std::to_string(w_out)),
            std::string::npos);
}

TEST_F(OpenBench, OnlineReplayScoresTheAsyncPredictorAsOffline) {
  const fs::path model = Export() / "models/lstm_seed1";
  ASSERT_EQ(Shell(kEvtraj + " predict --model " + model.string() + " --windows " +
                      Export().string() + " --out " + (dir_ / "offline.npz").string(),
                  dir_)
                .code,
            0);
  const json offline = Score(dir_ / "offline.npz", "offline");
  const fs::path out = dir_ / "online.json";
  const Result r = Shell(kEvtraj + " score --quiet --windows " + Export().string() + " --online '" +
                             kEvtraj + " predict --serve --model " + model.string() +
                             "' --name online --out " + out.string(),
                         dir_);
  ASSERT_EQ(r.code, 0) << r.err;
  const json online = json::parse(ReadFile(out));
  // the async predictor's float path equals PredictWindows to float rounding, no more
  for (const char* m : {"spatial_rmse_px", "temporal_rmse_ms"}) {
    const double a = online["score"][m].get<double>(), b = offline["score"][m].get<double>();
    EXPECT_NEAR(a, b, 1e-5 * b) << m;
  }
  EXPECT_EQ(online["score"]["windows"], offline["score"]["windows"]);
  // one query per sample of the test trajectories, each timed
  const std::string samples = ReadFile(Export() / "test_samples.csv");
  const int64_t lines = std::count(samples.begin(), samples.end(), '\n') - 1;
  EXPECT_EQ(online["latency_us"]["count"].get<int64_t>(), lines);
  EXPECT_GT(online["latency_us"]["median"].get<double>(), 0);
  EXPECT_NE(r.out.find("Latency per query"), std::string::npos);
}

TEST_F(OpenBench, OnlineReplayReportsBrokenPredictors) {
  auto online_error = [&](const std::string& command) {
    const Result r = Shell(kEvtraj + " score --quiet --timeout 2 --windows " + Export().string() +
                               " --online '" + command + "'",
                           dir_);
    EXPECT_EQ(r.code, 1) << command;
    return r.err;
  };
  // exits at once: its output closes (or its input, if the hello comes after it died)
  EXPECT_NE(online_error("true").find("the hello line"), std::string::npos);
  EXPECT_NE(online_error("cat").find("expected an object with \"prediction\""), std::string::npos);
  EXPECT_NE(online_error("sleep 30").find("gave no reply to the hello line within 2 s"),
            std::string::npos);
  // replies, but never a prediction
  EXPECT_NE(online_error("while read l; do echo \"{\\\"prediction\\\": null}\"; done")
                .find("no prediction for sample 10 of trajectory"),
            std::string::npos);
}

TEST_F(OpenBench, ExamplePredictorsScoreAndAgree) {
  const Result cpp = Shell(std::string(EVTRAJ_EXAMPLE_BINARY) + " " + Export().string() + " " +
                               (dir_ / "cpp.npz").string(),
                           dir_);
  ASSERT_EQ(cpp.code, 0) << cpp.err;
  const json c = Score(dir_ / "cpp.npz", "const_accel_cpp");
  const double cpp_rmse = c["score"]["spatial_rmse_px"].get<double>();
  EXPECT_TRUE(std::isfinite(cpp_rmse) && cpp_rmse > 0);
  EXPECT_EQ(c["comparisons"].size(), 3u);  // vs lstm, ballistic, constant velocity

  const std::string py = NumpyPython();
  if (py.empty()) GTEST_SKIP() << "python3-numpy not installed: the Python example is not scored";
  const Result r = Shell(
      py + " " + (fs::path(EVTRAJ_SOURCE_DIR) / "examples/python_const_accel/predict.py").string() +
          " " + Export().string() + " " + (dir_ / "py.npz").string(),
      dir_);
  ASSERT_EQ(r.code, 0) << r.err;
  const json p = Score(dir_ / "py.npz", "const_accel_py");
  // two implementations of one method in two languages: equal to least-squares rounding
  for (const char* m : {"spatial_rmse_px", "temporal_rmse_ms"})
    EXPECT_NEAR(p["score"][m].get<double>(), c["score"][m].get<double>(),
                1e-6 * c["score"][m].get<double>())
        << m;
  // the same Python predictor online: its inputs rebuilt from the replayed samples are the
  // exported windows bit for bit, so the figures are the offline ones exactly
  const fs::path out = dir_ / "py_online.json";
  const Result o =
      Shell(kEvtraj + " score --quiet --windows " + Export().string() + " --online '" + py + " " +
                (fs::path(EVTRAJ_SOURCE_DIR) / "examples/python_const_accel/online.py").string() +
                "' --name const_accel_py_online --out " + out.string(),
            dir_);
  ASSERT_EQ(o.code, 0) << o.err;
  const json online = json::parse(ReadFile(out));
  EXPECT_EQ(online["score"]["stats"], p["score"]["stats"]);
  EXPECT_EQ(online["score"]["spatial_rmse_px"], p["score"]["spatial_rmse_px"]);
}

TEST_F(OpenBench, ExportIsDeterministicAndNamesItsFiles) {
  const fs::path again = dir_ / "export_again";
  const Result r =
      Shell(kEvtraj + " export --quiet --threads 1 --study " + (dir_ / "tiny.json").string() +
                " --cache " + (base_ / "cache").string() + " --out " + again.string(),
            dir_);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(ReadFile(again / "dataset.json"), ReadFile(Export() / "dataset.json"));
  const json d = Dataset();
  for (const auto& [file, entry] : d["files"].items()) {
    EXPECT_EQ(ReadFile(Export() / file), ReadFile(again / file)) << file;
    EXPECT_EQ(fs::file_size(Export() / file), entry["bytes"].get<size_t>()) << file;
  }
  for (const char* set : {"train", "validation", "test"}) EXPECT_TRUE(d["sets"].contains(set));
  EXPECT_EQ(d["split"]["test"].size(), 3u);  // 6 trajectories = 3 throws and their flips
  // a tampered file is refused by its hash
  WriteFileAtomic(again / "test.npz", ReadFile(again / "test.npz") + " ");
  const Result t = Shell(kEvtraj + " score --windows " + again.string() + " --predictions " +
                             (dir_ / "x.npz").string(),
                         dir_);
  EXPECT_NE(t.err.find("the file changed since the export"), std::string::npos) << t.err;
  // exporting over an export replaces it whole: none of the old files stays behind
  const Result csv = Shell(kEvtraj + " export --quiet --no-reference --format csv --study " +
                               (dir_ / "tiny.json").string() + " --cache " +
                               (base_ / "cache").string() + " --out " + again.string(),
                           dir_);
  ASSERT_EQ(csv.code, 0) << csv.err;
  EXPECT_TRUE(fs::exists(again / "test.csv"));
  EXPECT_FALSE(fs::exists(again / "test.npz"));
  EXPECT_FALSE(fs::exists(again / "reference.json"));
  EXPECT_FALSE(fs::exists(again / "models"));
  // a folder that holds something else is refused
  fs::create_directories(dir_ / "other");
  WriteFileAtomic(dir_ / "other" / "notes.txt", "mine");
  const Result other =
      Shell(kEvtraj + " export --quiet --study " + (dir_ / "tiny.json").string() + " --cache " +
                (base_ / "cache").string() + " --out " + (dir_ / "other").string(),
            dir_);
  EXPECT_NE(other.err.find("not empty and holds no export"), std::string::npos) << other.err;
  // an unknown run lists the study's runs
  const Result u =
      Shell(kEvtraj + " export --quiet --study " + (dir_ / "tiny.json").string() + " --cache " +
                (base_ / "cache").string() + " --run nope --out " + (dir_ / "nope").string(),
            dir_);
  EXPECT_NE(
      u.err.find("no run 'nope' in study openbench_tiny; its runs: main, spatial_D4_in10_out15"),
      std::string::npos)
      << u.err;
}

TEST_F(OpenBench, RecordedSetsAreExportedAndScored) {
  EVTRAJ_REQUIRE_SHARED("recorded/trajectories");
  const fs::path config = dir_ / "tiny_recorded.json";
  WriteFileAtomic(config, TinyConfig(R"({"enabled": true, "path": ")" +
                                     (testing::SharedDir() / "recorded/trajectories").string() +
                                     R"(", "folds": 2})"));
  const fs::path e = dir_ / "export_recorded";
  Result r = Shell(kEvtraj + " export --quiet --study " + config.string() + " --cache " +
                       (base_ / "cache").string() + " --out " + e.string(),
                   dir_);
  ASSERT_EQ(r.code, 0) << r.err;
  const json d = json::parse(ReadFile(e / "dataset.json"));
  for (const char* set :
       {"recorded", "recorded_fold0_train", "recorded_fold0_test", "recorded_fold1_test"})
    EXPECT_TRUE(d["sets"].contains(set)) << set;
  EXPECT_EQ(d["recorded_folds"].size(), 2u);
  r = Shell(kEvtraj + " predict --model " + (e / "models/lstm_seed1").string() + " --windows " +
                e.string() + " --set recorded --out " + (dir_ / "rec.npz").string(),
            dir_);
  ASSERT_EQ(r.code, 0) << r.err;
  const fs::path out = dir_ / "rec.json";
  r = Shell(kEvtraj + " score --set recorded --windows " + e.string() + " --predictions " +
                (dir_ / "rec.npz").string() + " --out " + out.string(),
            dir_);
  ASSERT_EQ(r.code, 0) << r.err;
  const json s = json::parse(ReadFile(out));
  const json ref = json::parse(ReadFile(e / "reference.json"));
  EXPECT_EQ(s["score"]["spatial_rmse_px"], ref["recorded"]["lstm_seed1"]["spatial_rmse_px"]);
  EXPECT_EQ(s["score"]["stats"], ref["recorded"]["lstm_seed1"]["stats"]);
}

// With sampling.max_gap_ms the recorded throws are cut where the tracker lost the ball (10 of
// the 70 throws have a step over 50 ms): no window spans a cut, the exported sample indices jump
// over it, and the online replay, which streams each throw's samples whole, still queries the
// predictor at exactly the windows' samples and scores as offline.
TEST_F(OpenBench, RecordedThrowsCutAtTrackingLossesReplayAsOffline) {
  EVTRAJ_REQUIRE_SHARED("recorded/trajectories");
  std::string text =
      TinyConfig(R"({"enabled": true, "path": ")" +
                 (testing::SharedDir() / "recorded/trajectories").string() + R"(", "folds": 2})");
  const std::string plain = R"("output_window_ms": 90})";
  ASSERT_NE(text.find(plain), std::string::npos);
  std::string cut = text;
  cut.replace(cut.find(plain), plain.size(), R"("output_window_ms": 90, "max_gap_ms": 50})");
  json windows;
  for (const auto& [name, config_text] : {std::pair{"uncut", text}, {"cut", cut}}) {
    const fs::path config = dir_ / (std::string("gap_") + name + ".json");
    WriteFileAtomic(config, config_text);
    const fs::path e = dir_ / (std::string("export_gap_") + name);
    const Result r = Shell(kEvtraj + " export --quiet --format csv --study " + config.string() +
                               " --cache " + (base_ / "cache").string() + " --out " + e.string(),
                           dir_);
    ASSERT_EQ(r.code, 0) << r.err;
    windows[name] = json::parse(ReadFile(e / "dataset.json"))["sets"]["recorded"]["windows"];
  }
  // the windows that spanned a loss are gone, and only those: 70 throws, 10 of them cut
  EXPECT_LT(windows["cut"].get<int64_t>(), windows["uncut"].get<int64_t>());
  EXPECT_GT(windows["cut"].get<int64_t>(), windows["uncut"].get<int64_t>() * 8 / 10);

  const fs::path e = dir_ / "export_gap_cut";
  // sample_index (column 5): a throw's windows end at increasing samples, the first at w_in (10)
  // unless the throw was cut before it (its earlier stretch too short for a window), and a later
  // window resumes more than one sample after the previous one only across a cut
  const std::string csv = ReadFile(e / "recorded.csv");
  std::istringstream lines(csv);
  std::string line;
  std::getline(lines, line);
  int resumed = 0;
  int64_t last_trajectory = -1, last_index = -1;
  while (std::getline(lines, line)) {
    std::istringstream fields(line);
    std::string f[5];
    for (auto& x : f) std::getline(fields, x, ',');
    const int64_t trajectory = std::stoll(f[1]), index = std::stoll(f[4]);
    if (trajectory == last_trajectory) {
      ASSERT_GT(index, last_index);
      if (index > last_index + 1) ++resumed;
    } else {
      ASSERT_GE(index, 10);
      if (index > 10) ++resumed;
    }
    last_trajectory = trajectory, last_index = index;
  }
  EXPECT_GT(resumed, 0) << "no window of a cut throw comes after its cut";

  const fs::path model = e / "models/lstm_seed1";
  ASSERT_EQ(Shell(kEvtraj + " predict --model " + model.string() + " --windows " + e.string() +
                      " --set recorded --out " + (dir_ / "gap_offline.npz").string(),
                  dir_)
                .code,
            0);
  Result r = Shell(kEvtraj + " score --set recorded --windows " + e.string() + " --predictions " +
                       (dir_ / "gap_offline.npz").string() + " --out " +
                       (dir_ / "gap_offline.json").string(),
                   dir_);
  ASSERT_EQ(r.code, 0) << r.err;
  r = Shell(kEvtraj + " score --quiet --set recorded --windows " + e.string() + " --online '" +
                kEvtraj + " predict --serve --model " + model.string() + "' --out " +
                (dir_ / "gap_online.json").string(),
            dir_);
  ASSERT_EQ(r.code, 0) << r.err;
  const json offline = json::parse(ReadFile(dir_ / "gap_offline.json"));
  const json online = json::parse(ReadFile(dir_ / "gap_online.json"));
  EXPECT_EQ(online["score"]["windows"], offline["score"]["windows"]);
  const double a = online["score"]["spatial_rmse_px"].get<double>();
  const double b = offline["score"]["spatial_rmse_px"].get<double>();
  EXPECT_NEAR(a, b, 1e-5 * b);
}

TEST_F(OpenBench, EveryRunOfTheStudyExportsItsWindows) {
  // spatial and fixed-rate runs alike, with the window counts the study trained and tested on
  const json results = ResultsJson();
  for (const auto& [label, run] : results["runs"].items()) {
    SCOPED_TRACE(label);
    const fs::path e = dir_ / ("run_" + label);
    const Result r = Shell(
        kEvtraj + " export --quiet --no-reference --study " + (dir_ / "tiny.json").string() +
            " --cache " + (base_ / "cache").string() + " --run " + label + " --out " + e.string(),
        dir_);
    ASSERT_EQ(r.code, 0) << r.err;
    const json d = json::parse(ReadFile(e / "dataset.json"));
    EXPECT_EQ(d["run"]["label"], label);
    for (const char* set : {"train", "validation", "test"})
      EXPECT_EQ(d["sets"][set]["windows"], run["windows"][set]) << set;
    EXPECT_FALSE(fs::exists(e / "reference.json"));
    EXPECT_TRUE(d["models"].empty());
  }
}

}  // namespace
}  // namespace evtraj

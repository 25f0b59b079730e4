// Two users on one cache: three `evtraj bench` processes of a small ci-style study (Bullet
// throws, analytic renderer, pixel model, tracker, training, baselines) started together on one
// --cache, two of them writing the same --out. All must exit 0 with the same figures, each stage
// must be computed by exactly one of them (the others wait on its lock and reuse it), and the
// shared results folder must hold whole files and no temporaries.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "../shared_data.h"
#include "evtraj/core/util/atomic_file.h"

namespace evtraj {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

// ci.json at a smaller scale (fewer throws and epochs, no recorded set) so that the test stays
// well under a minute on two shared cores.
std::string SmallConfig() {
  return R"({
    "name": "concurrent",
    "scene": ")" +
         (testing::SourceDir() / "scenes/icub_table_calibrated.json").string() + R"(",
    "dataset": {"throws": 10, "seed": 7, "flips": true, "threads": 2},
    "split": {"train": 14, "validation": 2, "test": 4},
    "emulation": {"enabled": true, "renderer": "analytic"},
    "tracker": {"kind": "com"},
    "windows": {"w_in": 20, "w_out": 45, "w_out_sweep": [], "w_in_sweep": [], "sweep_d_px": 2},
    "sampling": {"spatial_d_px": [2, 8], "fixed_f_ms": [5, 20],
                 "input_window_ms": 90, "output_window_ms": 200},
    "training": {"epochs": 4, "batch": 128, "learning_rate": 0.01, "hidden": 12,
                 "decoder": "repeat", "seed": 1, "threads": 2},
    "baselines": {"enabled": true, "restitution": 0.8},
    "recorded": {"enabled": false},
    "statistics": {"resamples": 200}
  })";
}

// Runs the evtraj program with `args`, its stdout and stderr into `log`; returns the exit code.
int RunEvtraj(const std::string& args, const fs::path& log) {
  const std::string command =
      std::string(EVTRAJ_BINARY) + " " + args + " > '" + log.string() + "' 2>&1";
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// (stage, hash) -> "done" or "reused", from a run's "stage <name> <hash>: done in ..." lines.
std::map<std::string, std::string> StageLines(const std::string& log) {
  std::map<std::string, std::string> out;
  const std::regex line(R"(stage (\S+) ([0-9a-f]{16}): (done|reused) in)");
  for (auto it = std::sregex_iterator(log.begin(), log.end(), line); it != std::sregex_iterator();
       ++it)
    out[(*it)[1].str() + " " + (*it)[2].str()] = (*it)[3].str();
  return out;
}

// The figures of a results.json: everything but the wall-clock timings of this process (stage
// summaries, their compute times included, come from the one cached copy of each stage).
json Figures(const fs::path& results) {
  json r = json::parse(ReadFile(results));
  r.erase("timings_s");
  return r;
}

TEST(ConcurrentBench, ThreeRunsOnOneCacheAgreeAndComputeEachStageOnce) {
  const fs::path tmp =
      fs::temp_directory_path() / ("evtraj_concurrent_bench_" + std::to_string(getpid()));
  fs::remove_all(tmp);
  fs::create_directories(tmp);
  { std::ofstream(tmp / "concurrent.json") << SmallConfig(); }
  const std::string common = "bench --config '" + (tmp / "concurrent.json").string() +
                             "' --cache '" + (tmp / "cache").string() + "' --out ";
  const std::vector<std::string> outs = {"shared", "shared", "own"};
  std::vector<int> codes(outs.size(), -1);
  std::vector<std::thread> runs;
  for (size_t i = 0; i < outs.size(); ++i)
    runs.emplace_back([&, i] {
      codes[i] = RunEvtraj(common + "'" + (tmp / outs[i]).string() + "'",
                           tmp / ("run" + std::to_string(i) + ".log"));
    });
  for (std::thread& t : runs) t.join();

  std::vector<std::string> logs;
  for (size_t i = 0; i < outs.size(); ++i) {
    logs.push_back(ReadFile(tmp / ("run" + std::to_string(i) + ".log")));
    EXPECT_EQ(codes[i], 0) << "run " << i << ":\n" << logs[i];
  }
  ASSERT_TRUE(fs::exists(tmp / "shared" / "results.json")) << logs[0];
  ASSERT_TRUE(fs::exists(tmp / "own" / "results.json")) << logs[2];

  // every run went through the same stages; each stage was computed by exactly one run
  const auto first = StageLines(logs[0]);
  ASSERT_GE(first.size(), 8u) << logs[0];
  std::map<std::string, int> computed;
  for (size_t i = 0; i < logs.size(); ++i) {
    const auto stages = StageLines(logs[i]);
    std::set<std::string> a, b;
    for (const auto& [s, _] : stages) a.insert(s);
    for (const auto& [s, _] : first) b.insert(s);
    EXPECT_EQ(a, b) << "run " << i << " went through other stages";
    for (const auto& [s, how] : stages) computed[s] += how == "done";
  }
  for (const auto& [stage, n] : computed) EXPECT_EQ(n, 1) << stage << " computed " << n << " times";

  // equal figures: the program's summary lines, and results.json of both folders
  const std::regex figure(R"(\n  \S+ +LSTM spatial [^\n]*)");
  std::vector<std::string> printed;
  for (const std::string& log : logs) {
    std::string lines;
    for (auto it = std::sregex_iterator(log.begin(), log.end(), figure);
         it != std::sregex_iterator(); ++it)
      lines += it->str();
    printed.push_back(lines);
  }
  EXPECT_FALSE(printed[0].empty()) << logs[0];
  EXPECT_EQ(printed[0], printed[1]);
  EXPECT_EQ(printed[0], printed[2]);
  const json shared = Figures(tmp / "shared" / "results.json");
  const json own = Figures(tmp / "own" / "results.json");
  EXPECT_EQ(shared, own) << "diff: " << json::diff(shared, own).dump(1);
  // the figures are real ones: every run has a finite, positive test RMSE over some windows
  ASSERT_TRUE(shared.contains("runs"));
  for (const auto& [label, run] : shared["runs"].items()) {
    const double e = run["test"]["lstm"]["spatial_rmse_px"].get<double>();
    EXPECT_TRUE(e > 0 && e < 1e3) << label << ": " << e;
  }

  // both writers of the shared folder left whole files: the report, the plots, no temporaries
  for (const char* name : {"results.json", "report.md"})
    EXPECT_GT(fs::file_size(tmp / "shared" / name), 100u) << name;
  int plots = 0;
  for (const auto& e : fs::recursive_directory_iterator(tmp / "shared")) {
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
    if (e.path().extension() == ".png") {
      ++plots;
      EXPECT_EQ(ReadFile(e.path()).substr(0, 8), "\x89PNG\r\n\x1a\n") << e.path();
      EXPECT_EQ(ReadFile(e.path()), ReadFile(tmp / "own" / e.path().filename())) << e.path();
    }
  }
  EXPECT_GE(plots, 3);
  fs::remove_all(tmp);
}

}  // namespace
}  // namespace evtraj

// `evtraj bench --config bench/<name>.json`: a whole study end to end, cached by stage, with
// the CI regression check against a committed baseline.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "app/commands.h"
#include "evtraj/core/atomic_file.h"
#include "evtraj/core/error.h"
#include "evtraj/study/cache.h"
#include "evtraj/study/config.h"
#include "evtraj/study/regression.h"
#include "evtraj/study/study.h"

namespace evtraj::app {

namespace {

struct BenchArgs {
  std::string config;
  std::string results_dir;
  std::string cache_dir = "out/cache";
  std::string check;
  std::string write_baseline;
  double relative_tolerance = 0.02;
  bool status = false;
  bool quiet = false;
};

void RunBench(const BenchArgs& args) {
  const study::BenchConfig config = study::LoadBenchConfig(args.config);
  if (args.status) {
    std::printf("%s", study::FormatStatus(study::StageCache(args.cache_dir).List()).c_str());
    return;
  }
  study::StudyOptions options;
  options.cache_dir = args.cache_dir;
  options.results_dir = args.results_dir;
  options.program_version = EVTRAJ_VERSION;
  options.quiet = args.quiet;
  const nlohmann::json results = study::RunStudy(config, options);
  const std::filesystem::path out =
      args.results_dir.empty() ? std::filesystem::path("results") / config.name
                                : std::filesystem::path(args.results_dir);
  std::printf("bench %s: results in %s (results.json, report.md, *.png)\n", config.name.c_str(),
              out.string().c_str());
  for (const auto& [label, run] : results["runs"].items()) {
    if (!run.contains("test") || !run["test"].contains("lstm")) continue;
    std::printf("  %-30s LSTM spatial %7.3f px  temporal %7.3f ms", label.c_str(),
                run["test"]["lstm"]["spatial_rmse_px"].get<double>(),
                run["test"]["lstm"]["temporal_rmse_ms"].get<double>());
    if (run["test"].contains("constant_velocity"))
      std::printf("  | const-vel %7.3f px  ballistic %7.3f px",
                  run["test"]["constant_velocity"]["spatial_rmse_px"].get<double>(),
                  run["test"]["ballistic"]["spatial_rmse_px"].get<double>());
    std::printf("\n");
  }
  if (!args.write_baseline.empty()) {
    WriteFileAtomic(args.write_baseline, study::BaselineFromResults(results).dump(2) + "\n");
    std::printf("baseline written to %s\n", args.write_baseline.c_str());
  }
  if (!args.check.empty()) {
    nlohmann::json baseline;
    try {
      baseline = nlohmann::json::parse(ReadFile(args.check));
    } catch (const nlohmann::json::exception& e) {
      Fail(args.check, ": not a valid baseline JSON file: ", e.what());
    }
    study::RegressionOptions regression;
    regression.relative_tolerance = args.relative_tolerance;
    const study::RegressionReport report = study::CheckRegression(results, baseline, regression);
    std::printf("regression check against %s:\n%s", args.check.c_str(), report.text.c_str());
    if (!report.ok)
      Fail("RMSE regression: ", report.regressions, " of ", report.compared,
           " figures are worse than ", args.check, " beyond the tolerance");
    std::printf("regression check: %d figures within tolerance\n", report.compared);
  }
}

}  // namespace

void AddBenchCommand(CLI::App& app) {
  auto args = std::make_shared<BenchArgs>();
  CLI::App* cmd = app.add_subcommand(
      "bench",
      "Run a study end to end (simulate, emulate, track, sample, train, evaluate) from a bench "
      "config; every stage is cached, so a rerun redoes only what changed.");
  cmd->add_option("--config", args->config, "Bench config JSON (bench/ci.json, default.json, paper.json)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", args->results_dir,
                  "Results directory (default: results/<config name>)");
  cmd->add_option("--cache", args->cache_dir, "Stage cache root (default: out/cache)");
  cmd->add_option("--check", args->check,
                  "Baseline JSON to compare the LSTM's spatial/temporal RMSE with; exit 1 on a "
                  "regression (default: none)");
  cmd->add_option("--write-baseline", args->write_baseline,
                  "Write this run's figures as a new baseline JSON (refresh deliberately)");
  cmd->add_option("--tolerance", args->relative_tolerance,
                  "Relative RMSE tolerance of --check (default 0.02 = 2%; absolute floor 0.05 "
                  "px / 0.05 ms)");
  cmd->add_flag("--status", args->status, "List the stage cache (complete/incomplete) and exit");
  cmd->add_flag("--quiet", args->quiet, "No progress lines on stderr");
  cmd->callback([args] { RunBench(*args); });
}

}  // namespace evtraj::app

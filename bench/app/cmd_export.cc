// `evtraj export`: a study run's exact windows (every set, npz or csv), the test trajectories'
// samples, our reference scores and models, and dataset.json (study/open_bench.h).
#include <cstdio>
#include <memory>
#include <string>

#include "app/commands.h"
#include "evtraj/study/config.h"
#include "evtraj/study/open_bench.h"

namespace evtraj::app {

namespace {

struct ExportArgs {
  std::string config;
  study::ExportOptions options;
};

void RunExport(const ExportArgs& a) {
  study::ExportOptions o = a.options;
  o.program_version = EVTRAJ_VERSION;
  const nlohmann::json d = study::ExportRun(study::LoadBenchConfig(a.config), o);
  size_t windows = 0;
  for (const auto& [name, s] : d["sets"].items()) windows += s["windows"].get<size_t>();
  std::fprintf(stderr, "export: run %s of study %s: %zu sets, %zu windows, %zu files -> %s\n",
               d["run"]["label"].get<std::string>().c_str(), d["study"].get<std::string>().c_str(),
               d["sets"].size(), windows, d["files"].size(), o.out_dir.string().c_str());
}

}  // namespace

void AddExportCommand(CLI::App& app) {
  auto a = std::make_shared<ExportArgs>();
  CLI::App* cmd = app.add_subcommand(
      "export",
      "A study run's train/validation/test (and recorded) windows, exactly as the study trains "
      "and tests on them, for predictors outside evtraj (docs/open_benchmark.md)");
  cmd->add_option("--study", a->config, "Bench config of the study (bench/<name>.json) (required)")
      ->required();
  cmd->add_option("--run", a->options.run, "Run label (e.g. spatial_D2_in20_out45) or main");
  cmd->add_option("--out", a->options.out_dir,
                  "Output folder (new, empty or a previous export) "
                  "(required)")
      ->required();
  cmd->add_option("--format", a->options.format, "npz (NumPy archives) or csv")
      ->check(CLI::IsMember({"npz", "csv"}));
  cmd->add_option("--cache", a->options.cache_dir, "Stage cache of the study (as evtraj bench)");
  cmd->add_flag("!--no-reference", a->options.reference,
                "Skip our LSTM's and baselines' reference scores and models (no training)");
  cmd->add_option("--threads", a->options.threads,
                  "Threads of any stage not yet cached (0 = the config's)");
  cmd->add_flag("--quiet", a->options.quiet, "No progress lines");
  cmd->callback([a] { RunExport(*a); });
}

}  // namespace evtraj::app

// `evtraj score`: a submission (or an online predictor) scored on an export's windows with the
// study's scorer: RMSEs, intervals over throws, window types, paired verdicts against our LSTM and
// baselines (study/open_bench.h).
#include <cstdio>
#include <memory>
#include <string>

#include "app/commands.h"
#include "evtraj/core/util/atomic_file.h"
#include "evtraj/core/util/error.h"
#include "evtraj/study/open_bench.h"

namespace evtraj::app {

namespace {

struct ScoreArgs {
  std::filesystem::path windows;
  std::filesystem::path predictions;
  std::string online;
  std::string set = "test";
  std::string name = "submission";
  std::filesystem::path out;
  std::filesystem::path markdown;
  double timeout_s = 30;
  bool quiet = false;
};

void RunScore(const ScoreArgs& a) {
  EVTRAJ_CHECK(a.predictions.empty() != a.online.empty(),
               "score: give either --predictions FILE or --online COMMAND");
  nlohmann::json s;
  if (!a.online.empty()) {
    study::OnlineOptions o;
    o.command = a.online;
    o.timeout_s = a.timeout_s;
    o.quiet = a.quiet;
    s = study::ScoreOnline(a.windows, a.set, a.name, o);
  } else {
    s = study::ScoreSubmission(a.windows, a.set, a.predictions, a.name);
  }
  const std::string md = study::ScoreMarkdown(s);
  if (!a.out.empty()) WriteFileAtomic(a.out, s.dump(1) + "\n");
  if (!a.markdown.empty()) WriteFileAtomic(a.markdown, md);
  std::printf("%s", md.c_str());
}

}  // namespace

void AddScoreCommand(CLI::App& app) {
  auto a = std::make_shared<ScoreArgs>();
  CLI::App* cmd = app.add_subcommand(
      "score",
      "Score predictions for an exported set (evtraj export) with the study's scorer, or an "
      "online predictor replayed sample by sample (docs/open_benchmark.md)");
  cmd->add_option("--windows", a->windows, "Export folder (evtraj export --out) (required)")
      ->required();
  cmd->add_option("--predictions", a->predictions,
                  "Submission .npz (window_id, predictions, units) or .csv "
                  "(window_id,k,x_px,y_px,toa_ms)");
  cmd->add_option("--online", a->online,
                  "Predictor command (run by /bin/sh -c): one JSON line per sample on its stdin, "
                  "one prediction line on its stdout");
  cmd->add_option("--set", a->set, "Window set scored (test, recorded, recorded_fold0_test, ...)");
  cmd->add_option("--name", a->name, "The predictor's name in the tables");
  cmd->add_option("--out", a->out, "JSON of the figures and comparisons");
  cmd->add_option("--markdown", a->markdown, "Markdown table (also printed on stdout)");
  cmd->add_option("--timeout", a->timeout_s, "Online: seconds to wait for each reply");
  cmd->add_flag("--quiet", a->quiet, "No progress lines");
  cmd->callback([a] { RunScore(*a); });
}

}  // namespace evtraj::app

// `evtraj compare`: the study's paired comparison of two rows of results files (the same or two
// studies), on every throw both were scored on or on a list of recorded throws: e.g. a
// synthetic-only model whose scene was calibrated without a block of throws, on that block,
// against the recorded-only k-fold (docs/calibration.md, calibration by blocks). With --by-throw,
// also which recorded throws A loses on against B, by per-throw statistic (excess_by_throw.h).
#include <algorithm>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "app/commands.h"
#include "evtraj/core/track/recorded.h"
#include "evtraj/core/track/track.h"
#include "evtraj/core/util/atomic_file.h"
#include "evtraj/core/util/error.h"
#include "evtraj/study/compare_rows.h"
#include "evtraj/study/excess_by_throw.h"

namespace evtraj::app {

namespace {

struct CompareArgs {
  std::vector<std::filesystem::path> a;
  std::vector<std::filesystem::path> b;
  std::string a_row, b_row;
  std::vector<std::filesystem::path> only;
  std::filesystem::path recorded;
  std::filesystem::path out;
  bool by_throw = false;
  std::filesystem::path synthetic_tracks;
  std::filesystem::path by_throw_out;
};

std::string Fmt(double x, int digits = 2) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, x);
  return buf;
}

// The name a row goes by in the table: its last pointer segment.
std::string RowName(const std::string& pointer) {
  const size_t slash = pointer.find_last_of('/');
  return slash == std::string::npos ? pointer : pointer.substr(slash + 1);
}

// The excess table of A over B on the recorded throws (their ids: --recorded's sorted names),
// the distance rows against the median of --synthetic-tracks when given.
void PrintByThrow(const CompareArgs& a, const nlohmann::json& sa, const nlohmann::json& sb) {
  EVTRAJ_CHECK(!a.recorded.empty(),
               "compare: --by-throw needs --recorded DIR, the recorded trajectories the rows "
               "were scored on (their per-throw statistics)");
  const std::vector<Track> recorded = ReadRecordedTrajectories(a.recorded);
  std::vector<Track> synthetic;
  if (!a.synthetic_tracks.empty()) {
    EVTRAJ_CHECK(std::filesystem::is_directory(a.synthetic_tracks), "compare: --synthetic-tracks ",
                 a.synthetic_tracks.string(), ": not a directory of track CSVs");
    std::vector<std::filesystem::path> files;
    for (const auto& e : std::filesystem::directory_iterator(a.synthetic_tracks))
      if (e.path().extension() == ".csv") files.push_back(e.path());
    std::sort(files.begin(), files.end());
    EVTRAJ_CHECK(!files.empty(), "compare: --synthetic-tracks ", a.synthetic_tracks.string(),
                 ": no .csv track files");
    for (const auto& f : files) synthetic.push_back(ReadTrack(f));
  }
  const nlohmann::json t = study::ExcessByThrowJson(
      synthetic, recorded, study::LogRatioPerThrow(sa, sb, recorded.size()), RowName(a.a_row),
      RowName(a.b_row));
  if (!a.by_throw_out.empty()) WriteFileAtomic(a.by_throw_out, t.dump(1) + "\n");
  std::printf("log(A / B) per throw over %d throws, Spearman rho [95 %% interval], Holm p:\n\n",
              t["throws"].get<int>());
  std::printf(
      "| statistic | throws | rho of the value | p | rho of the distance from the "
      "synthetic median | p |\n|---|---|---|---|---|---|\n");
  auto cell = [](const nlohmann::json& x) {
    if (x["rho"].is_null()) return std::string("– | –");
    return Fmt(x["rho"]) + " [" + Fmt(x["ci_low"]) + ", " + Fmt(x["ci_high"]) + "] | " +
           Fmt(x["p_holm"], 3);
  };
  for (const nlohmann::json& row : t["rows"])
    std::printf("| %s | %d | %s | %s |\n", row["statistic"].get<std::string>().c_str(),
                row["value"]["throws"].get<int>(), cell(row["value"]).c_str(),
                cell(row["distance"]).c_str());
  std::printf("\n");
}

void RunCompare(const CompareArgs& a) {
  EVTRAJ_CHECK(a.only.size() == a.a.size() || (a.a.size() == 1 && a.only.empty()),
               "compare: ", a.a.size(), " --a files need ",
               a.a.size() > 1 ? "one --only list each" : "at most one --only list", " (got ",
               a.only.size(), ")");
  EVTRAJ_CHECK(a.b.size() == 1 || a.b.size() == a.a.size(), "compare: ", a.b.size(),
               " --b files for ", a.a.size(),
               " --a files; expected one, or one per --a (each "
               "joined on its --only list, as A)");
  std::vector<nlohmann::json> scores, b_scores;
  for (const auto& path : a.a) scores.push_back(study::ScoreAt(path, a.a_row));
  for (const auto& path : a.b) b_scores.push_back(study::ScoreAt(path, a.b_row));
  // the joined A holds the listed throws only, so the comparison needs no list of its own
  nlohmann::json sa = scores[0], sb = b_scores[0];
  if (!a.only.empty()) {
    EVTRAJ_CHECK(!a.recorded.empty(),
                 "compare: --only needs --recorded DIR, the folder the studies read (its sorted "
                 "file names give the throws' ids)");
    std::vector<std::string> names;
    ReadRecordedTrajectories(a.recorded, &names);
    std::vector<std::vector<int32_t>> lists;
    for (const auto& list : a.only) lists.push_back(study::ListedThrows(list, names));
    sa = study::JoinScores(scores, lists);
    // one B per block too: e.g. each block's recorded-only model trained without that block
    if (b_scores.size() > 1) sb = study::JoinScores(b_scores, lists);
  }
  if (a.by_throw) PrintByThrow(a, sa, sb);
  std::string an = RowName(a.a_row), bn = RowName(a.b_row);
  if (an == bn) an += " (A)", bn += " (B)";
  const nlohmann::json c = study::CompareScores(an, sa, bn, sb);
  if (!a.out.empty()) WriteFileAtomic(a.out, c.dump(1) + "\n");
  std::printf(
      "| throws | A | B | A / B | A - B (px) [interval] | Wilcoxon p | A better on | "
      "verdict on \"A beats B\" |\n|---|---|---|---|---|---|---|---|\n");
  if (!c.contains("comparison")) {
    std::printf("| %d | %s | %s | n/a | n/a | n/a | n/a | %s (%s) |\n", c["throws"].get<int>(),
                an.c_str(), bn.c_str(), c["verdict"].get<std::string>().c_str(),
                c.value("note", "").c_str());
    return;
  }
  const double pa = c["pooled_rmse_px"]["a"], pb = c["pooled_rmse_px"]["b"];
  const nlohmann::json& d = c["comparison"]["difference"];
  std::printf("| %d | %s %s px | %s %s px | %s | %s [%s, %s] | %.2g | %d / %d | %s |\n",
              c["throws"].get<int>(), an.c_str(), Fmt(pa).c_str(), bn.c_str(), Fmt(pb).c_str(),
              Fmt(pa / pb).c_str(), Fmt(d["value"]).c_str(), Fmt(d["ci_low"]).c_str(),
              Fmt(d["ci_high"]).c_str(), c["comparison"]["wilcoxon"]["p"].get<double>(),
              c["per_throw"]["a_better"].get<int>(), c["throws"].get<int>(),
              c["verdict"].get<std::string>().c_str());
}

}  // namespace

void AddCompareCommand(CLI::App& app) {
  auto a = std::make_shared<CompareArgs>();
  CLI::App* cmd = app.add_subcommand(
      "compare",
      "Paired comparison (pooled RMSE difference with its bootstrap interval, Wilcoxon, per-throw "
      "count, verdict) of two score rows of results.json files, on the throws both were scored "
      "on or on a list of recorded throws");
  cmd->add_option("--a", a->a,
                  "results.json of predictor A (required); several, each with its own --only "
                  "list, make one A of their listed throws (a calibration by blocks)")
      ->required();
  cmd->add_option("--a-row", a->a_row,
                  "JSON pointer to A's score, e.g. /runs/spatial_D2_in20_out45/recorded/lstm "
                  "(required)")
      ->required();
  cmd->add_option("--b", a->b,
                  "results.json of predictor B (required); one per --a joins B on the same --only "
                  "lists (e.g. each block's own recorded-only model)")
      ->required();
  cmd->add_option("--b-row", a->b_row,
                  "JSON pointer to B's score, e.g. /sim_to_real/"
                  "trained_on_recorded (required)")
      ->required();
  cmd->add_option("--only", a->only,
                  "file listing the recorded throws to compare on (one name a line, # comments), "
                  "e.g. scenes/recorded_holdout.txt; one per --a file");
  cmd->add_option("--recorded", a->recorded,
                  "the recorded trajectories folder both studies read (with --only)");
  cmd->add_option("--out", a->out, "JSON of the comparison");
  cmd->add_flag("--by-throw", a->by_throw,
                "also which recorded throws A loses on: Spearman rho of each per-throw statistic "
                "of the --recorded throws with log(A / B) (excess_by_throw.h)");
  cmd->add_option("--synthetic-tracks", a->synthetic_tracks,
                  "--by-throw: a folder of synthetic track CSVs (evtraj track output) whose "
                  "median of each statistic the distance rows measure from")
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--by-throw-out", a->by_throw_out, "--by-throw: JSON of the table");
  cmd->callback([a] { RunCompare(*a); });
}

}  // namespace evtraj::app

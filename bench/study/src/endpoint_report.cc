// The report's end-point section and plots (endpoint_stages.h), apart from the stages so that
// their cache keys do not change with the report's wording.
#include <cstdio>
#include <string>

#include "endpoint_stages.h"
#include "evtraj/core/learn/endpoint_metrics.h"
#include "evtraj/plot/line_plot.h"

namespace evtraj::study {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

// What each method is, for the report.
const std::pair<const char*, const char*> kMethods[] = {
    {"peer", "peer (event-driven-robotics/end-point-prediction, recorded columns 4-6)"},
    {"direct_recorded", "direct end-point LSTM, trained on recorded"},
    {"direct_synthetic", "direct end-point LSTM, trained on synthetic"},
    {"direct_both", "direct end-point LSTM, trained on synthetic + recorded"},
    {"rollout_recorded", "seq2seq LSTM rollout, trained on recorded"},
    {"rollout_synthetic", "seq2seq LSTM rollout, trained on synthetic"},
    {"ballistic", "ballistic + bounce (fitted on the training throws)"},
};

std::string Fmt(const json& v, int digits = 1) {
  if (!v.is_number()) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v.get<double>());
  return buf;
}

void TableMarkdown(const json& methods, std::ostringstream& md) {
  md << "| method | throws | median px | p90 px | 1st fifth | 2nd | 3rd | 4th | 5th | "
        "time left median ms |\n|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& [name, what] : kMethods) {
    if (!methods.contains(name) || methods[name].empty()) continue;
    const json& m = methods[name];
    md << "| " << what << " | " << m["trajectories"] << " | **" << Fmt(m["median_px"]) << "** | "
       << Fmt(m["p90_px"]);
    for (int k = 0; k < kEndPointParts; ++k) md << " | " << Fmt(m["fifths_px"][k]);
    md << " | " << Fmt(m["median_time_left_ms"], 0) << " |\n";
  }
  md << "\n";
}

}  // namespace

void EndPointMarkdown(const BenchConfig& config, const StudyResults& results,
                      std::ostringstream& md) {
  if (results.endpoint.is_null()) return;
  const json& e = results.endpoint;
  md << "## End-point prediction (issue 16)\n\n"
        "At every tracker sample, where the trajectory ends (its last tracked point) and the time "
        "left until then, scored as the peer reports it: per throw the mean end-point error over "
        "its points, then the median and p90 over throws, and the median by fifth of the elapsed "
        "time. Our methods see the samples of the main run's sampling ("
     << e["run"].get<std::string>()
     << ") and are scored at every tracker point with their latest answer; before a method "
        "answers, a point counts as predicting the current sample and 0 ms left.\n\n";
  if (e.contains("recorded")) {
    md << "### Recorded throws (" << e["recorded"]["folds"]
       << "-fold by throw, every throw held out once)\n\n";
    TableMarkdown(e["recorded"]["methods"], md);
    // the target: <= 15 px median and better than the peer in every fifth.
    const json& methods = e["recorded"]["methods"];
    if (methods.contains("peer") && !methods["peer"].empty()) {
      const json& peer = methods["peer"];
      md << "Against the issue's target (median <= 15 px, better than the peer in every "
            "fifth):\n\n";
      for (const auto& [name, what] : kMethods) {
        if (std::string(name) == "peer" || !methods.contains(name) || methods[name].empty())
          continue;
        const json& m = methods[name];
        int better = 0;
        for (int k = 0; k < kEndPointParts; ++k)
          if (m["fifths_px"][k].is_number() && peer["fifths_px"][k].is_number() &&
              m["fifths_px"][k].get<double>() < peer["fifths_px"][k].get<double>())
            ++better;
        const bool met = m["median_px"].get<double>() <= 15 && better == kEndPointParts;
        md << "- " << what << ": median " << Fmt(m["median_px"]) << " px, better than the peer in "
           << better << "/" << kEndPointParts << " fifths: **" << (met ? "met" : "not met")
           << "**\n";
      }
      md << "\n";
    }
    const json& sf = e["recorded_spatial_vs_fixed"];
    md << "### Spatial vs fixed-rate sampling for the end point (recorded, k-fold)\n\n"
          "The same models trained and queried on spatial samples (the main run's D) and on "
          "fixed-rate samples (F = "
       << Fmt(json(config.endpoint.compare_fixed_f_ms), 0)
       << " ms); median over throws of the per-throw mean error (px).\n\n| method | "
       << sf["spatial"].get<std::string>()
       << " | F = " << Fmt(json(config.endpoint.compare_fixed_f_ms), 0) << " ms |\n|---|---|---|\n";
    for (const char* m : {"direct_recorded", "ballistic"}) {
      md << "| " << m << " | " << Fmt(sf["spatial_methods"][m].value("median_px", json())) << " | "
         << Fmt(sf["fixed_methods"].value(m, json::object()).value("median_px", json())) << " |\n";
    }
    md << "\n![end point vs time to go, recorded](endpoint_to_go_recorded.png)\n\n";
  }
  md << "### Synthetic test throws (end point: where the ground truth leaves the sensor)\n\n";
  TableMarkdown(e["synthetic"]["methods"], md);
  md << "![end point vs time to go, synthetic](endpoint_to_go_synthetic.png)\n\n";
}

void EndPointPlots(const StudyResults& results, const fs::path& results_dir) {
  if (results.endpoint.is_null()) return;
  for (const char* set : {"recorded", "synthetic"}) {
    if (!results.endpoint.contains(set)) continue;
    const json& curves = results.endpoint[set]["to_go"];
    plot::LinePlot p;
    p.title = std::string("End-point error vs time to go (") + set + ")";
    p.x_axis.label = "time to go (ms)";
    p.x_axis.reversed = true;
    p.y_axis.label = "mean end-point error (px)";
    for (const auto& [name, what] : kMethods) {
      if (!curves.contains(name)) continue;
      plot::Series s;
      s.name = name;
      s.x = curves[name]["to_go_ms"].get<std::vector<double>>();
      s.y = curves[name]["mean_px"].get<std::vector<double>>();
      if (!s.x.empty()) p.series.push_back(std::move(s));
    }
    if (!p.series.empty())
      plot::WritePng(results_dir / (std::string("endpoint_to_go_") + set + ".png"), p);
  }
}

}  // namespace evtraj::study

#include "report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <sstream>
#include <tuple>

#include "endpoint_stages.h"
#include "evtraj/core/learn/model_file.h"
#include "evtraj/core/learn/predictor.h"
#include "evtraj/core/learn/windows.h"
#include "evtraj/core/track/sampler.h"
#include "evtraj/core/track/track_shape.h"
#include "evtraj/core/util/atomic_file.h"
#include "evtraj/plot/line_plot.h"
#include "evtraj/plot/trajectory_plot.h"
#include "stages.h"

namespace evtraj::study {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

// ", seed S" or, for several data sets, ", data sets of seeds S1, S2 (each run trained on each)".
std::string DatasetSeedsText(const BenchConfig& config) {
  const std::vector<uint64_t> seeds = config.dataset.AllSeeds();
  if (seeds.size() == 1) return ", seed " + std::to_string(seeds[0]);
  std::string out = ", " + std::to_string(seeds.size()) + " data sets (seeds";
  for (size_t i = 0; i < seeds.size(); ++i) out += (i ? ", " : " ") + std::to_string(seeds[i]);
  return out + "; each run trained on each, figures over data sets and training seeds)";
}

// The paper's Table 1 (Hz) and headline figures of Sec. IV-B.
constexpr double kPaperSpatialD2Px = 7.52;
constexpr double kPaperFixed200HzPx = 10.08;

const char* kPredictors[] = {"lstm", "constant_velocity", "ballistic"};
const char* kPredictorNames[] = {"LSTM", "constant velocity", "ballistic + bounce"};

std::string Fmt(double x, int digits = 2) {
  if (!std::isfinite(x)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, x);
  return buf;
}

// A score's figure by metric name.
double MetricOf(const ScoreResult& score, const std::string& metric) {
  if (metric == "spatial_rmse_px") return score.spatial_rmse_px;
  if (metric == "temporal_rmse_ms") return score.temporal_rmse_ms;
  if (metric == "final_spatial_rmse_px") return score.final_spatial_rmse_px;
  return score.final_temporal_rmse_ms;
}

double Metric(const RunResult& run, const char* set, const char* predictor, const char* metric) {
  const ScoreResult* score = run.Score(set, predictor);
  return score == nullptr ? NAN : MetricOf(*score, metric);
}

// The std over seeds (or folds) of a figure; 0 for a single evaluation.
double MetricStd(const RunResult& run, const char* set, const char* predictor, const char* metric) {
  const ScoreResult* score = run.Score(set, predictor);
  return score == nullptr ? 0 : score->Spread(metric);
}

// "x" or, for a figure over several seeds or folds, "mean ± std".
std::string Cell(const ScoreResult* score, const char* metric, int digits = 2) {
  if (score == nullptr) return "n/a";
  std::string out = Fmt(MetricOf(*score, metric), digits);
  if (score->over.count(metric) && score->over.at(metric).n > 1)
    out += " ± " + Fmt(score->over.at(metric).std, digits);
  return out;
}

// A score's spatial RMSE with its 95 % interval over test throws: "x [lo, hi]".
std::string CellWithInterval(const ScoreResult* score) {
  if (score == nullptr) return "n/a";
  std::string out = Cell(score, "spatial_rmse_px");
  if (const IntervalResult* ci = score->SpatialInterval())
    out += " [" + Fmt(ci->ci_low) + ", " + Fmt(ci->ci_high) + "]";
  return out;
}

std::string ErrorCells(const RunResult& run, const char* set) {
  std::string out;
  for (const char* p : kPredictors) {
    const ScoreResult* score = run.Score(set, p);
    out += " " + Cell(score, "spatial_rmse_px") + " / " + Cell(score, "temporal_rmse_ms") + " |";
  }
  return out;
}

// Line plot of spatial (or temporal) RMSE against a run parameter, one series per predictor.
void SweepPlot(const StudyResults& results, const std::string& figure, const char* x_field,
               const std::string& x_label, const char* metric, const std::string& y_label,
               const std::string& title, const fs::path& path) {
  plot::LinePlot p;
  p.title = title;
  p.x_axis.label = x_label;
  p.y_axis.label = y_label;
  for (size_t k = 0; k < 3; ++k) {
    plot::Series s;
    s.name = kPredictorNames[k];
    for (const std::string& label : results.figures.at(figure)) {
      const RunResult& run = results.Run(label);
      const double y = Metric(run, "test", kPredictors[k], metric);
      if (!std::isfinite(y)) continue;
      s.x.push_back(x_field == std::string("w_in") ? run.w_in : run.w_out);
      s.y.push_back(y);
      s.y_std.push_back(MetricStd(run, "test", kPredictors[k], metric));
    }
    // error bars (± std over seeds) only where there is a spread
    if (std::all_of(s.y_std.begin(), s.y_std.end(), [](double v) { return v == 0; }))
      s.y_std.clear();
    if (!s.x.empty()) p.series.push_back(std::move(s));
  }
  if (!p.series.empty()) plot::WritePng(path, p);
}

// Spatial RMSE against the mean sampling rate, fixed-rate F against spatial D, one pair of series
// per predictor in `predictors` (indices into kPredictors), over `runs`.
void StrategyPlot(const std::vector<const RunResult*>& runs,
                  std::initializer_list<size_t> predictors, const std::string& title,
                  const std::string& x_label, const std::string& y_label, const fs::path& path) {
  plot::LinePlot p;
  p.title = title;
  p.x_axis.label = x_label;
  p.y_axis.label = y_label;
  // Log scale: the baselines are 3-30x the LSTM, which would flatten its two curves.
  p.y_axis.log = true;
  const char* strategies[] = {"spatial", "fixed"};
  const char* names[] = {"spatial (D px)", "fixed-rate (F ms)"};
  for (size_t k : predictors) {
    for (int s = 0; s < 2; ++s) {
      plot::Series series;
      series.name = std::string(kPredictorNames[k]) + ", " + names[s];
      series.color = plot::PaletteColor(2 * k + s);
      series.marker = s == 0 ? plot::Marker::kCircle : plot::Marker::kSquare;
      std::vector<std::tuple<double, double, double>> points;  // rate, RMSE, its std
      for (const RunResult* run : runs) {
        if (run->strategy != strategies[s]) continue;
        const double y = Metric(*run, "test", kPredictors[k], "spatial_rmse_px");
        if (std::isfinite(y))
          points.push_back(
              {run->rates.mean_hz, y, MetricStd(*run, "test", kPredictors[k], "spatial_rmse_px")});
      }
      std::sort(points.begin(), points.end());
      bool spread = false;
      for (auto [x, y, sd] : points) {
        series.x.push_back(x);
        series.y.push_back(y);
        // the log axis needs y - std > 0
        series.y_std.push_back(std::min(sd, 0.9 * y));
        spread = spread || sd > 0;
      }
      if (!spread) series.y_std.clear();
      if (spread) series.name += " (+/- std)";  // the plot font is ASCII
      if (k > 0) series.line_width_px = 1;
      if (!series.x.empty()) p.series.push_back(std::move(series));
    }
  }
  if (!p.series.empty()) plot::WritePng(path, p);
}

// Table 1 as a plot: mean ± std rate per D, synthetic, recorded and the paper.
void RatePlot(const StudyResults& results, const fs::path& path) {
  plot::LinePlot p;
  p.title = "Computational rate of spatial sampling (Table 1)";
  p.x_axis.label = "spatial step D (px)";
  p.y_axis.label = "rate (Hz), mean +- std over trajectories";
  auto add = [&](const RateTableResult& table, const std::string& name, bool paper) {
    plot::Series s;
    s.name = name;
    for (const RateRowResult& row : table.rows) {
      if (row.strategy != "spatial") continue;
      const double mean = paper ? row.paper_mean_hz : row.mean_hz;
      if (paper && mean == 0) continue;
      s.x.push_back(row.D_px);
      s.y.push_back(mean);
      s.y_std.push_back(paper ? row.paper_std_hz : row.std_hz);
    }
    if (!s.x.empty()) p.series.push_back(std::move(s));
  };
  add(results.rates.synthetic, "synthetic", false);
  if (!results.rates.recorded.rows.empty()) add(results.rates.recorded, "recorded", false);
  add(results.rates.synthetic, "paper", true);
  plot::WritePng(path, p);
}

// Fig. 5b: the sampling rate over time of one trajectory, for each D (rate = samples in a
// sliding 40 ms window, every 5 ms).
void RateOverTimePlot(const ReportInputs& in, const fs::path& path) {
  const Track& track = in.rate_track;
  if (track.size() < 2) return;
  plot::LinePlot p;
  p.title = "Spatial sampling rate over time (one trajectory)";
  p.x_axis.label = "time (ms)";
  p.y_axis.label = "sampling rate (Hz), 40 ms sliding window";
  constexpr int64_t kWindowUs = 40'000, kStepUs = 5'000;
  for (const auto& [d, sampled] : in.rate_sampled) {
    plot::Series s;
    s.name = "D = " + Fmt(d, 0) + " px";
    s.marker = plot::Marker::kNone;
    size_t lo = 0, hi = 0;
    for (int64_t t = track.front().t_us + kWindowUs; t <= track.back().t_us; t += kStepUs) {
      while (hi < sampled.size() && sampled[hi].t_us < t) ++hi;
      while (lo < hi && sampled[lo].t_us < t - kWindowUs) ++lo;
      s.x.push_back((t - track.front().t_us) / 1e3);
      s.y.push_back(static_cast<double>(hi - lo) / (kWindowUs / 1e6));
    }
    if (!s.x.empty()) p.series.push_back(std::move(s));
  }
  if (!p.series.empty()) plot::WritePng(path, p);
}

// Fig. 3: a test trajectory with three asynchronous queries of the main model.
void TrajectoryFigure(const ReportInputs& in, const fs::path& path) {
  const WindowSet& windows = in.query_windows;
  const Track& sampled = in.query_track;
  if (windows.size() == 0 || sampled.empty()) return;
  plot::TrajectoryPlot p;
  p.title = "Test trajectory: input (green), LSTM prediction (purple), ground truth (black)";
  const int64_t t0 = sampled.front().t_us;
  for (const auto& q : sampled) p.trajectory.push_back({(q.t_us - t0) / 1e3, q.u_px, q.v_px});
  const size_t per = static_cast<size_t>(windows.w_out) * 3;
  for (size_t k : {windows.size() / 6, windows.size() / 2, 5 * windows.size() / 6}) {
    plot::TrajectoryQuery query = plot::QueryFromWindow(
        windows, k, std::span<const double>(in.query_predictions.data() + k * per, per));
    for (auto* points : {&query.input, &query.prediction, &query.truth})
      for (auto& pt : *points) pt.t_ms -= t0 / 1e3;
    p.queries.push_back(std::move(query));
  }
  plot::WritePng(path, p);
}

// Synthetic and recorded trajectories overlaid in the image plane (y down, as the camera sees).
void OverlayPlot(const std::vector<Track>& synthetic, const std::vector<Track>& recorded,
                 const fs::path& path) {
  constexpr size_t kEach = 20;
  plot::LinePlot p;
  p.title = "Synthetic (blue) and recorded (orange) trajectories, first 20 of each";
  p.x_axis.label = "x (px)";
  p.y_axis.label = "y (px, down)";
  p.x_axis.min = 0;
  p.x_axis.max = 304;
  p.y_axis.min = 0;
  p.y_axis.max = 240;
  p.y_axis.reversed = true;
  p.legend = plot::LegendPosition::kBottomRight;
  p.width_px = 912;
  p.height_px = 760;
  auto add = [&](const std::vector<Track>& set, const char* name, size_t color) {
    for (size_t i = 0; i < std::min(kEach, set.size()); ++i) {
      plot::Series s;
      s.name = i == 0 ? name : "";
      s.color = plot::PaletteColor(color);
      s.marker = plot::Marker::kNone;
      s.line_width_px = 1;
      for (const TrackPoint& q : set[i]) {
        s.x.push_back(q.u_px);
        s.y.push_back(q.v_px);
      }
      if (s.x.size() >= 2) p.series.push_back(std::move(s));
    }
  };
  add(synthetic, "synthetic (tracked emulated events)", 0);
  add(recorded, "recorded (ATIS, real tracker)", 1);
  if (!p.series.empty()) plot::WritePng(path, p);
}

std::string ShapeCell(const ShapeResult& stats, const char* field, int digits) {
  const auto it = stats.fields.find(field);
  if (it == stats.fields.end()) return "n/a";
  const QuantilesResult& d = it->second;
  return Fmt(d.median, digits) + " [" + Fmt(d.p10, digits) + ", " + Fmt(d.p90, digits) + "]";
}

std::string ShapeTableMarkdown(const ShapeResult& synthetic, const ShapeResult& recorded) {
  const bool rec = recorded.trajectories > 0;
  std::ostringstream md;
  md << "| per trajectory (median [p10, p90]) | synthetic (" << synthetic.trajectories << ") |"
     << (rec ? " recorded (" + std::to_string(recorded.trajectories) + ") |" : "") << "\n|---|---|"
     << (rec ? "---|" : "") << "\n";
  const std::tuple<const char*, const char*, int> rows[] = {
      {"duration_s", "duration (s)", 2},      {"mean_speed_pxps", "mean image speed (px/s)", 0},
      {"bounces", "table bounces seen", 0},   {"v_min_px", "highest point, y (px)", 0},
      {"v_max_px", "bounce line, y (px)", 0}, {"u_min_px", "leftmost x (px)", 0},
      {"u_max_px", "rightmost x (px)", 0},    {"u_travel_px", "x travel, last - first (px)", 0},
      {"points", "tracker points", 0}};
  for (const auto& [field, name, digits] : rows) {
    md << "| " << name << " | " << ShapeCell(synthetic, field, digits) << " |";
    if (rec) md << " " << ShapeCell(recorded, field, digits) << " |";
    md << "\n";
  }
  return md.str();
}

std::string RateTableMarkdown(const RateTableResult& table) {
  std::ostringstream md;
  md << "| strategy | measured mean ± std (Hz) | paper (Hz) | trajectories |\n|---|---|---|---|\n";
  for (const RateRowResult& row : table.rows) {
    const bool raw = row.strategy == "raw";
    md << "| " << (raw ? std::string("raw") : "D = " + Fmt(row.D_px, 0) + " px") << " | "
       << Fmt(row.mean_hz, 0) << " ± " << Fmt(row.std_hz, 0) << " | "
       << (row.paper_mean_hz > 0 ? Fmt(row.paper_mean_hz, 0) + " ± " + Fmt(row.paper_std_hz, 0)
                                 : "")
       << " | " << row.trajectories << " |\n";
  }
  return md.str();
}

}  // namespace

namespace {

// Every figure a report may draw (WritePlots, EndPointPlots) is removed first: a figure this
// config does not draw (no Fig. 4 sweep, no recorded folds) must not survive from an earlier run.
void RemoveFigures(const fs::path& results_dir) {
  static const char* const kFigures[] = {
      "table1_rates.png",    "fig4a_spatial.png",           "fig4a_temporal.png",
      "fig4b_spatial.png",   "fig4b_temporal.png",          "fig5a_strategies.png",
      "sim_vs_recorded.png", "fig5a_recorded.png",          "fig5b_rate_over_time.png",
      "fig3_trajectory.png", "endpoint_to_go_recorded.png", "endpoint_to_go_synthetic.png"};
  for (const char* name : kFigures) fs::remove(results_dir / name);
}

// The PNG figures: Table 1, Fig. 4a/b, Fig. 5a (synthetic and recorded), Fig. 5b, Fig. 3 and the
// synthetic-vs-recorded overlay.
void WritePlots(const BenchConfig& config, const StudyResults& results, const ReportInputs& inputs,
                const fs::path& results_dir) {
  const std::vector<Track>& tracks = inputs.tracks;
  const std::vector<Track>& recorded = inputs.recorded;
  RatePlot(results, results_dir / "table1_rates.png");
  SweepPlot(results, "fig4a", "w_out", "w_out (predicted samples)", "spatial_rmse_px",
            "spatial RMSE (px)",
            "Fig. 4a: spatial RMSE vs w_out (w_in = " + std::to_string(config.windows.w_in) + ")",
            results_dir / "fig4a_spatial.png");
  SweepPlot(results, "fig4a", "w_out", "w_out (predicted samples)", "temporal_rmse_ms",
            "temporal RMSE (ms)", "Fig. 4a: temporal RMSE vs w_out",
            results_dir / "fig4a_temporal.png");
  SweepPlot(results, "fig4b", "w_in", "w_in (input samples)", "spatial_rmse_px",
            "spatial RMSE (px)",
            "Fig. 4b: spatial RMSE vs w_in (w_out = " + std::to_string(config.windows.w_out) + ")",
            results_dir / "fig4b_spatial.png");
  SweepPlot(results, "fig4b", "w_in", "w_in (input samples)", "temporal_rmse_ms",
            "temporal RMSE (ms)", "Fig. 4b: temporal RMSE vs w_in",
            results_dir / "fig4b_temporal.png");
  std::vector<const RunResult*> fig5a;
  for (const std::string& label : results.figures.at("fig5a")) fig5a.push_back(&results.Run(label));
  StrategyPlot(fig5a, {0, 1, 2}, "Spatial RMSE vs mean sampling rate (same time windows)",
               "mean sampling rate (Hz)", "spatial RMSE (px, log)",
               results_dir / "fig5a_strategies.png");
  OverlayPlot(tracks, recorded, results_dir / "sim_vs_recorded.png");
  if (!results.recorded_fig5a.empty()) {
    std::vector<const RunResult*> recorded_runs;
    for (const auto& [label, run] : results.recorded_fig5a) recorded_runs.push_back(&run);
    StrategyPlot(recorded_runs, {0, 2},
                 "Recorded: spatial RMSE vs mean sampling rate (same time windows)",
                 "mean sampling rate on the recorded trajectories (Hz)",
                 "spatial RMSE (px, log), recorded test split", results_dir / "fig5a_recorded.png");
  }
  RateOverTimePlot(inputs, results_dir / "fig5b_rate_over_time.png");
  TrajectoryFigure(inputs, results_dir / "fig3_trajectory.png");
}

// The study, its tracker error, the shape comparison and Table 1.
void HeaderMarkdown(const BenchConfig& config, const StudyResults& results,
                    std::ostringstream& md) {
  md << "# evtraj study `" << config.name << "`\n\n"
     << "Generated by `evtraj bench --config " << config.source.filename().string() << "` (evtraj "
     << results.program_version << "). " << config.dataset.throws << " throws"
     << (config.dataset.flips ? " (+ x-flips)" : "") << DatasetSeedsText(config) << ", "
     << (config.emulation.enabled
             ? (config.tracker.kind == TrackerKind::kCenterOfMass ? "centre-of-mass" : "ROI") +
                   std::string(" tracker on emulated ATIS events")
             : "projected ground truth as tracker output")
     << ", " << config.training.epochs << " epochs, batch " << config.training.batch << ", Adam "
     << config.training.learning_rate << ", hidden " << config.training.hidden << ", decoder `"
     << config.training.decoder << "`.\n\n";
  if (results.track.has_tracker_error) {
    md << "Tracker error against the projected ground truth: mean "
       << Fmt(results.track.tracker_error_mean_px) << " px, p95 "
       << Fmt(results.track.tracker_error_p95_px) << " px.\n\n";
  }
  if (results.has_shapes) {
    md << "## Synthetic vs recorded trajectories\n\n"
       << ShapeTableMarkdown(results.synthetic_shape, results.recorded_shape)
       << "\nImage y grows downwards; bounces are counted by `core/track_shape.h`.\n\n"
       << "![sim vs recorded](sim_vs_recorded.png)\n\n";
  }
  md << "## Table 1: computational rate\n\n" << RateTableMarkdown(results.rates.synthetic);
  if (!results.rates.recorded.rows.empty())
    md << "\nRecorded trajectories:\n\n" << RateTableMarkdown(results.rates.recorded);
  md << "\n![rates](table1_rates.png)\n\n";
}

// Fig. 5a on synthetic and on recorded data.
void Fig5aMarkdown(const BenchConfig& config, const StudyResults& results, std::ostringstream& md) {
  md << "## Spatial vs fixed-rate sampling (Fig. 5a)\n\n"
     << "Same time spans for every strategy: w_in ≈ " << config.sampling.input_window_ms
     << " ms and w_out ≈ " << config.sampling.output_window_ms
     << " ms of samples at its mean rate. Cells: spatial RMSE px / temporal RMSE ms on the "
        "synthetic test split.\n\n"
     << "| strategy | mean rate (Hz) | w_in | w_out | LSTM | constant velocity | ballistic + "
        "bounce |\n"
     << "|---|---|---|---|---|---|---|\n";
  auto row = [&](const RunResult& run) {
    const bool spatial = run.strategy == "spatial";
    md << "| " << run.strategy << " " << (spatial ? "D = " : "F = ") << Fmt(run.parameter, 0)
       << (spatial ? " px" : " ms") << " | " << Fmt(run.rates.mean_hz, 0) << " | " << run.w_in
       << " | " << run.w_out << " |" << ErrorCells(run, "test") << "\n";
  };
  for (const std::string& label : results.figures.at("fig5a")) row(results.Run(label));
  md << "\nPaper: " << kPaperSpatialD2Px << " px at D = 2 px against " << kPaperFixed200HzPx
     << " px at 200 Hz (F = 5 ms).\n\n![fig5a](fig5a_strategies.png)\n\n"
     << "![fig5b](fig5b_rate_over_time.png)\n\n";
  if (!results.recorded_fig5a.empty()) {
    md << "### The same comparison on the recorded trajectories\n\n"
       << "Trained and tested on the recorded trajectories, " << config.recorded.folds
       << "-fold cross-validation by throw (every throw tested once; with flips); windows span "
          "the same times at each sampling's mean rate on them. Cells: mean ± std over (training "
          "seed, fold) for the LSTM, over folds for the baselines.\n\n"
       << "| strategy | mean rate (Hz) | w_in | w_out | LSTM | constant velocity | ballistic + "
          "bounce |\n"
       << "|---|---|---|---|---|---|---|\n";
    std::vector<const RunResult*> rows;
    for (const auto& [label, run] : results.recorded_fig5a) rows.push_back(&run);
    std::sort(rows.begin(), rows.end(), [](const RunResult* a, const RunResult* b) {
      return std::make_pair(a->strategy != "spatial", a->parameter) <
             std::make_pair(b->strategy != "spatial", b->parameter);
    });
    for (const RunResult* run : rows) {
      if (!run->skipped.empty()) continue;
      row(*run);
    }
    md << "\n![fig5a recorded](fig5a_recorded.png)\n\n";
  }
}

// Fig. 4a/b: the window sweeps.
void Fig4Markdown(const BenchConfig& config, const StudyResults& results, std::ostringstream& md) {
  const size_t all = config.training.AllSeeds().size(), sweep = config.RunSeeds(true).size();
  for (const char* fig : {"fig4a", "fig4b"}) {
    if (results.figures.at(fig).empty()) continue;
    md << "## "
       << (fig == std::string("fig4a") ? "Fig. 4a: RMSE vs w_out" : "Fig. 4b: RMSE vs w_in")
       << " (spatial D = " << Fmt(config.windows.sweep_d_px, 0) << " px)\n\n";
    if (sweep < all)
      md << "Runs that only this figure uses are trained with " << sweep << " of the " << all
         << " seeds (`windows.sweep_seeds`); the main run with all of them.\n\n";
    md << "| w_in | w_out | LSTM | constant velocity | ballistic + bounce "
          "|\n|---|---|---|---|---|\n";
    for (const std::string& label : results.figures.at(fig)) {
      const RunResult& run = results.Run(label);
      md << "| " << run.w_in << " | " << run.w_out << " |" << ErrorCells(run, "test") << "\n";
    }
    md << "\n![" << fig << "](" << fig << "_spatial.png) ![" << fig << "](" << fig
       << "_temporal.png)\n\n";
  }
}

// The main run, with its errors by window type.
void MainRunMarkdown(const BenchConfig& config, const StudyResults& results,
                     std::ostringstream& md) {
  (void)config;
  const RunResult& main_run = results.Run(results.main_run);
  md << "## Main run `" << results.main_run << "`\n\n"
     << "| test set | LSTM | constant velocity | ballistic + bounce |\n|---|---|---|---|\n"
     << "| synthetic |" << ErrorCells(main_run, "test") << "\n";
  if (!main_run.recorded.empty())
    md << "| recorded (all 70, model trained on synthetic) |" << ErrorCells(main_run, "recorded")
       << "\n";
  if (const ScoreResult* paused = main_run.Score("recorded", "lstm_tracker_pauses")) {
    md << "| recorded (all 70, model trained on synthetic with tracker pauses) | "
       << Cell(paused, "spatial_rmse_px") << " / " << Cell(paused, "temporal_rmse_ms")
       << " | | |\n";
  }
  md << "\n![fig3](fig3_trajectory.png)\n\n";
  // where the error comes from: per window type (first seed's test split)
  const ScoreResult* lstm = main_run.Score("test", "lstm");
  if (lstm != nullptr && lstm->stats.windows > 0) {
    md << "### Main run by window type (synthetic test split)\n\n"
       << "| window type | windows | throws | LSTM | constant velocity | ballistic + bounce |\n"
       << "|---|---|---|---|---|---|\n";
    for (const char* type : {"free_flight", "bounce_ahead", "bounce_in_input"}) {
      const auto lt = lstm->stats.by_window_type.find(type);
      const WindowTypeResult t =
          lt == lstm->stats.by_window_type.end() ? WindowTypeResult{} : lt->second;
      md << "| " << type << " | " << t.windows << " | " << t.throws << " |";
      for (const char* p : kPredictors) {
        const ScoreResult* score = main_run.Score("test", p);
        const auto bt = score == nullptr ? std::map<std::string, WindowTypeResult>::const_iterator{}
                                         : score->stats.by_window_type.find(type);
        const bool has =
            score != nullptr && bt != score->stats.by_window_type.end() && bt->second.windows > 0;
        md << " " << (has ? Fmt(bt->second.spatial_rmse_px.value) : "n/a") << " |";
      }
      md << "\n";
    }
    md << "\nSpatial RMSE px.\n\n";
  }
}

// Synthetic vs recorded, statistic by statistic, with KS tests.
void FidelityMarkdown(const BenchConfig& config, const StudyResults& results,
                      std::ostringstream& md) {
  (void)config;
  if (results.has_fidelity) {
    md << "## Fidelity: synthetic vs recorded, statistic by statistic\n\n"
       << "Per trajectory (gravity and apex ratio: per arc), median [p10, p90]; two-sample "
          "Kolmogorov–Smirnov p (p < 0.05: the distributions differ; the last column names the "
          "physical effect to look at).\n\n"
       << "| statistic | synthetic | recorded | KS p | if different |\n|---|---|---|---|---|\n";
    auto q = [](const QuantilesResult& d) {
      if (d.n == 0) return std::string("n/a");
      return Fmt(d.median) + " [" + Fmt(d.p10) + ", " + Fmt(d.p90) + "] (" + std::to_string(d.n) +
             ")";
    };
    for (const FidelityRowResult& row : results.fidelity.rows) {
      md << "| " << row.statistic << (row.unit.empty() ? "" : " (" + row.unit + ")") << " | "
         << q(row.synthetic) << " | " << q(row.recorded) << " | " << Fmt(row.ks_p, 3) << " | "
         << row.missing << " |\n";
    }
    md << "\n";
  }
}

// The cuts at tracking losses, before the sim-to-real table (which they change most).
void TrackingLossesMarkdown(const StudyResults& results, std::ostringstream& md) {
  if (!results.has_tracking_losses) return;
  const TrackingLossResult& l = results.tracking_losses;
  auto side = [&](const TrackingLossSide& s) {
    md << s.throws_cut << " of " << s.throws << " throws cut (" << s.stretches << " stretches), "
       << s.windows << " windows of the main run against " << s.windows_uncut << " uncut";
  };
  md << "Tracks are cut where the tracker emitted nothing for more than " << Fmt(l.max_gap_ms, 0)
     << " ms (`sampling.max_gap_ms`: the ball left the image or was lost); each stretch is sampled "
        "on its own and no window spans two. ";
  md << "Synthetic: ";
  side(l.synthetic);
  if (l.has_recorded) {
    md << "; recorded: ";
    side(l.recorded);
  }
  md << " (flips not counted).\n\n";
}

// Where along the recorded tracks the synthetic-only model loses: the entry against the rest.
void AlongTheTrackMarkdown(const AlongTheTrackResult& a, std::ostringstream& md) {
  if (a.entry_windows_per_track == 0) return;
  md << "### Where along the track\n\n"
     << "Pooled spatial RMSE (px) over every (training seed, fold) on the first "
     << a.entry_windows_per_track
     << " windows of each recorded track (their input holds the track's start: the hand's "
        "release and the tracker's acquisition; "
     << a.entry_windows << " windows) and on the rest (" << a.rest_windows << "). "
     << "Share of the synthetic-only model's extra squared error in the entry windows: "
     << Fmt(100 * a.entry_share_of_synthetic_excess, 0) << " %.\n\n"
     << "| model | entry | rest | all |\n|---|---|---|---|\n";
  for (const auto& [model, name] :
       {std::pair<const char*, const char*>{"trained_on_recorded", "trained on recorded"},
        {"trained_on_synthetic", "trained on synthetic"}}) {
    if (!a.entry_rmse_px.count(model)) continue;
    md << "| " << name << " | " << Fmt(a.entry_rmse_px.at(model)) << " | "
       << Fmt(a.rest_rmse_px.at(model)) << " | " << Fmt(a.all_rmse_px.at(model)) << " |\n";
  }
  md << "\n";
}

// Which recorded throws the synthetic-only model loses on, by per-throw statistic.
void ExcessByThrowMarkdown(const BenchConfig& config, const ExcessByThrowResult& e,
                           std::ostringstream& md) {
  if (e.rows.empty()) return;
  const double alpha = config.statistics.alpha;
  md << "### Which recorded throws the synthetic-only model loses on\n\n"
     << "Over the " << e.throws << " recorded throws scored, Spearman's ρ of each per-throw "
     << "statistic with log(`" << e.a << "` RMSE / `" << e.b << "` RMSE), both out of fold; "
     << "\"distance\" is the throw's distance from the synthetic tracks' median of the "
        "statistic. A fidelity mismatch that costs transfer shows as a positive ρ of the "
        "distance; one that does not, as none, however low its KS p. In brackets the "
     << Fmt(100 * config.statistics.level, 0)
     << " % bootstrap interval over throws; p: permutation, Holm-adjusted over the table "
        "(bold below "
     << Fmt(alpha, 2) << ").\n\n"
     << "| statistic | throws | synthetic median | ρ of the value | p | ρ of the distance | p "
        "|\n|---|---|---|---|---|---|---|\n";
  auto cell = [&](const ThrowAssociationResult& a) {
    if (!std::isfinite(a.rho)) return std::string("– | –");
    const std::string p = Fmt(a.p_holm, 3);
    return Fmt(a.rho, 2) + " [" + Fmt(a.ci_low, 2) + ", " + Fmt(a.ci_high, 2) + "] | " +
           (a.p_holm < alpha ? "**" + p + "**" : p);
  };
  for (const ExcessRowResult& row : e.rows)
    md << "| " << row.statistic << (row.unit.empty() ? "" : " (" + row.unit + ")") << " | "
       << row.value.throws << " | "
       << (std::isfinite(row.synthetic_median) ? Fmt(row.synthetic_median, 3) : "–") << " | "
       << cell(row.value) << " | " << cell(row.distance) << " |\n";
  md << "\n";
}

// Sim-to-real over the recorded folds.
void SimToRealMarkdown(const BenchConfig& config, const StudyResults& results,
                       std::ostringstream& md) {
  if (results.has_sim_to_real) {
    const SimToRealResult& gap = results.sim_to_real;
    const RecordedConfig& r = config.recorded;
    md << "## Sim-to-real (recorded trajectories, " << r.folds << "-fold cross-validation by "
       << (r.fold_lists.empty() ? "throw" : "the given lists of throws") << ")\n\n";
    if (!r.fold_lists.empty())
      md << "The folds are `recorded.fold_lists` (fold k tests the throws of list k, and its "
            "models never see them). ";
    if (!r.only_folds.empty()) {
      std::string folds;
      for (int k : r.only_folds) folds += (folds.empty() ? "" : ", ") + std::to_string(k);
      md << "Only fold " << folds
         << " ran (`recorded.only_folds`): the rows hold its test throws "
            "alone. ";
    } else {
      md << "Every recorded throw is tested once. ";
    }
    md << "Cells: mean ± std over "
       << (gap.training_seeds > 1
               ? "(training seed, fold) for the LSTM rows, each trained once per seed (" +
                     std::to_string(gap.training_seeds) +
                     " seeds), and over folds for the "
                     "baselines"
               : std::string("folds"))
       << "; in brackets the 95 % bootstrap interval (over throws) of the RMSE pooled over "
          "them.\n\n";
    TrackingLossesMarkdown(results, md);
    md << "| model | spatial RMSE (px) | temporal RMSE (ms) |\n|---|---|---|\n";
    const std::pair<const char*, const char*> models[] = {
        {"trained_on_recorded", "trained on recorded"},
        {"trained_on_synthetic", "trained on synthetic"},
        {"trained_on_synthetic_with_pauses", "trained on synthetic with tracker pauses"},
        {"trained_on_synthetic_plus_recorded", "trained on synthetic + recorded"},
        {"pretrained_synthetic_finetuned_recorded", "synthetic pretrain → recorded fine-tune"},
        {"pause_pretrained_finetuned",
         "synthetic pretrain with tracker pauses → recorded fine-tune"},
        {"ensemble_trained_on_synthetic",
         "trained on synthetic, mean of the training seeds' models"},
        {"ensemble_trained_on_recorded", "trained on recorded, mean of the training seeds' models"},
        {"ensemble_pause_pretrained_finetuned",
         "synthetic pretrain with tracker pauses → recorded fine-tune, mean over the seeds"},
        {"trained_on_recorded_on_synthetic_test",
         "real to sim: trained on recorded, on the synthetic test throws"},
        {"trained_on_synthetic_on_synthetic_test",
         "trained on synthetic, on the same synthetic test throws"},
        {"constant_velocity", "constant velocity (no training)"},
        {"ballistic", "ballistic + bounce (fitted on the fold's recorded training throws)"}};
    for (const auto& [key, name] : models) {
      const auto it = gap.models.find(key);
      if (it == gap.models.end()) continue;
      md << "| " << name << " | " << CellWithInterval(&it->second) << " | "
         << Cell(&it->second, "temporal_rmse_ms") << " |\n";
    }
    std::string rates;  // fold by fold, "/" between the seeds
    for (const SimToRealFoldResult& fold : gap.folds) {
      std::vector<double> chosen = fold.finetune_learning_rates;
      if (chosen.empty()) chosen = {fold.finetune_learning_rate};
      std::string cell;
      for (double r : chosen)
        if (std::isfinite(r)) cell += (cell.empty() ? "" : "/") + Fmt(r, 4);
      if (!cell.empty()) rates += (rates.empty() ? "" : ", ") + cell;
    }
    if (!rates.empty()) {
      md << "\nFine-tuning starts from the synthetic model (its weights and normalisation); the "
            "learning rate and the epoch kept are chosen on each fold's validation throws, the "
            "pretrained weights counting as epoch 0. Rates chosen, fold by fold (seeds separated "
            "by /): "
         << rates << ".\n";
    }
    md << "\n";
    AlongTheTrackMarkdown(gap.along_the_track, md);
    ExcessByThrowMarkdown(config, gap.excess_by_throw, md);
  }
}

// The paper's comparisons as paired tests, with verdicts.
void ComparisonsMarkdown(const BenchConfig& config, const StudyResults& results,
                         std::ostringstream& md) {
  if (!results.comparisons.empty()) {
    md << "## The paper's comparisons, tested\n\n"
       << "Each is a paired comparison over the same test throws (spatial RMSE per throw; LSTM "
          "errors pooled over seeds or folds): the difference of the pooled RMSE with its "
       << Fmt(100 * config.statistics.level, 0)
       << " % paired bootstrap interval, and the "
          "Wilcoxon signed-rank p. Verdict: \"holds\" when A is better with the interval "
          "excluding 0 and p < "
       << Fmt(config.statistics.alpha, 2)
       << ", \"reversed\" when B is, else \"not resolved at this scale\". Per throw: on how "
          "many throws A's RMSE is lower, and the median over throws of A's RMSE / B's (a few "
          "throws with large errors can decide the pooled difference against what most throws "
          "show; the Wilcoxon test sees the throws).\n\n"
       << "| comparison | throws | A | B | A − B (px) [interval] | Wilcoxon p | A better on | "
          "median A / B | verdict |\n"
       << "|---|---|---|---|---|---|---|---|---|\n";
    for (const ComparisonResult& cmp : results.comparisons) {
      // each side with its pooled RMSE over these throws, when the results carry it
      auto side = [](const std::string& name, double pooled) {
        return std::isnan(pooled) ? name : name + " (" + Fmt(pooled) + " px)";
      };
      md << "| " << cmp.name << " | " << cmp.throws << " | " << side(cmp.a, cmp.pooled_a) << " | "
         << side(cmp.b, cmp.pooled_b) << " | ";
      if (cmp.tested) {
        const IntervalResult& d = cmp.difference;
        md << Fmt(d.value) << " [" << Fmt(d.ci_low) << ", " << Fmt(d.ci_high) << "] | "
           << Fmt(cmp.wilcoxon_p, 4) << " | ";
        if (cmp.a_better_throws >= 0)
          md << cmp.a_better_throws << " / " << cmp.throws << " | " << Fmt(cmp.median_ratio, 3)
             << " | ";
        else
          md << "n/a | n/a | ";
      } else {
        md << "n/a | n/a | n/a | n/a | ";
      }
      md << "**" << cmp.verdict << "** |\n";
    }
    md << "\n";
  }
}

// What computing each stage took.
void TimingsMarkdown(const BenchConfig& config, const StudyResults& results,
                     std::ostringstream& md) {
  (void)config;
  md << "## Stage timings (s)\n\nWhat computing each stage took (also when this run reused it); "
        "`total` is this run's wall time.\n\n| stage | seconds |\n|---|---|\n";
  for (const auto& [stage, seconds] : results.timings_s)
    md << "| " << stage << " | " << Fmt(seconds, 1) << " |\n";
}

}  // namespace

void WriteReport(const BenchConfig& config, const StudyResults& results, const ReportInputs& inputs,
                 const fs::path& results_dir) {
  RemoveFigures(results_dir);
  WritePlots(config, results, inputs, results_dir);
  EndPointPlots(results, results_dir);
  std::ostringstream md;
  for (auto* section :
       {HeaderMarkdown, Fig5aMarkdown, Fig4Markdown, MainRunMarkdown, FidelityMarkdown,
        SimToRealMarkdown, ComparisonsMarkdown, EndPointMarkdown, TimingsMarkdown})
    section(config, results, md);
  WriteFileAtomic(results_dir / "report.md", md.str());
}

}  // namespace evtraj::study

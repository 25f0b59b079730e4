// `evtraj calibrate`: fit recorded throws with the scene's physics and camera, write a calibrated
// scene (docs/calibration.md).
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <set>
#include <string>

#include "app/commands.h"
#include "evtraj/calib/calibrate.h"
#include "evtraj/core/track/fidelity_table.h"
#include "evtraj/core/track/recorded.h"
#include "evtraj/core/util/atomic_file.h"
#include "evtraj/core/util/error.h"
#include "evtraj/scene/scene.h"
#include "evtraj/sim/dataset.h"
#include "evtraj/study/fidelity_diagnosis.h"

namespace evtraj::app {

namespace {
namespace fs = std::filesystem;

struct CalibrateArgs {
  fs::path recorded_dir;
  fs::path scene_path = "scenes/icub_table.json";
  fs::path out_path;
  fs::path exclude_path;
  fs::path only_path;
  fs::path report_path;
  fs::path compare_dir;
  fs::path compare_tracks_dir;
  double compare_d_px = 2;
  std::string name;
  fs::path tracker_bias_path;
  fs::path tracker_bias_out_path;
  std::vector<int> tracker_bias_cells;
  std::vector<double> focal_bounds_px;
  calib::CalibrationOptions options;
};

// The recorded tracks kept by --exclude / --only; every listed name must exist in the folder.
void Select(const CalibrateArgs& a, std::vector<Track>* tracks, std::vector<std::string>* names) {
  const bool exclude = !a.exclude_path.empty();
  const fs::path& list_path = exclude ? a.exclude_path : a.only_path;
  if (list_path.empty()) return;
  const std::vector<std::string> list = calib::ReadNameList(list_path);
  std::set<std::string> listed;
  std::set<std::string> present;
  for (const std::string& n : *names) present.insert(n);
  for (const std::string& entry : list) {
    const std::string stem = fs::path(entry).stem().string();
    EVTRAJ_CHECK(present.count(stem) == 1, list_path.string(), ": lists '", entry,
                 "', which is not a trajectory of ", a.recorded_dir.string());
    listed.insert(stem);
  }
  std::vector<Track> kept_tracks;
  std::vector<std::string> kept_names;
  for (size_t i = 0; i < names->size(); ++i) {
    if ((listed.count((*names)[i]) == 1) != exclude) {
      kept_tracks.push_back(std::move((*tracks)[i]));
      kept_names.push_back((*names)[i]);
    }
  }
  *tracks = std::move(kept_tracks);
  *names = std::move(kept_names);
}

void PrintStats(const char* label, const nlohmann::ordered_json& s) {
  std::fprintf(stderr, "  %-9s", label);
  for (const char* k : {"apex_ratio", "gravity_pxps2", "bounce_v_px", "bounces", "duration_s"}) {
    const auto& d = s[k];
    std::fprintf(stderr, "  %s %.3g [%.3g, %.3g]", k, d["median"].get<double>(),
                 d["p10"].get<double>(), d["p90"].get<double>());
  }
  std::fprintf(stderr, "\n");
}

// The trajectory CSVs of a directory (tracker output, or ground truth: ball 0 in view), in name
// order.
std::vector<Track> ReadTrackDir(const fs::path& dir) {
  EVTRAJ_CHECK(fs::is_directory(dir), dir.string(), ": not a directory of track CSVs");
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (n.starts_with("trajectory_") && n.ends_with(".csv")) files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  EVTRAJ_CHECK(!files.empty(), dir.string(), ": no trajectory_*.csv files");
  std::vector<Track> out;
  for (const fs::path& f : files) out.push_back(ReadTrack(f, 0, /*in_view_only=*/true));
  return out;
}

// The report's fidelity table of tracker output vs the recorded throws, one row a line.
void PrintFidelity(const nlohmann::json& table) {
  auto cell = [](const nlohmann::json& d) {
    if (d["n"].get<size_t>() == 0) return std::string("-");
    char buf[96];
    std::snprintf(buf, sizeof buf, "%.4g [%.4g, %.4g] (%zu)", d["median"].get<double>(),
                  d["p10"].get<double>(), d["p90"].get<double>(), d["n"].get<size_t>());
    return std::string(buf);
  };
  std::printf("| statistic | synthetic | recorded | KS p |\n|---|---|---|---|\n");
  for (const nlohmann::json& r : table["rows"]) {
    std::string name = r["statistic"].get<std::string>();
    if (!r["unit"].get<std::string>().empty()) name += " (" + r["unit"].get<std::string>() + ")";
    std::printf("| %s | %s | %s | %.3g |\n", name.c_str(), cell(r["synthetic"]).c_str(),
                cell(r["recorded"]).c_str(), r["ks_p"].get<double>());
  }
  for (const nlohmann::json& r : table["rows"])
    if (r.contains("diagnosis"))
      std::printf("\n%s: %s\n", r["statistic"].get<std::string>().c_str(),
                  r["diagnosis"]["text"].get<std::string>().c_str());
}

void Run(const CalibrateArgs& a) {
  EVTRAJ_CHECK(a.exclude_path.empty() || a.only_path.empty(),
               "calibrate: --exclude and --only are exclusive; give one list");
  std::vector<std::string> names;
  std::vector<Track> tracks = ReadRecordedTrajectories(a.recorded_dir, &names);
  Select(a, &tracks, &names);
  EVTRAJ_CHECK(!tracks.empty(), "calibrate: no recorded trajectory left after --exclude/--only");

  if (!a.compare_tracks_dir.empty()) {
    // the study report's fidelity table: tracker output vs the (selected) recorded throws
    const std::vector<Track> synthetic = ReadTrackDir(a.compare_tracks_dir);
    nlohmann::json table = FidelityTableJson(synthetic, tracks, a.compare_d_px);
    study::AddFidelityDiagnosis(synthetic, tracks, &table);
    if (!a.report_path.empty()) WriteFileAtomic(a.report_path, table.dump(2) + "\n");
    PrintFidelity(table);
    return;
  }
  if (!a.compare_dir.empty()) {
    // shape statistics only: recorded vs the ground truth of a SIMDIR
    std::vector<Track> sim;
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(a.compare_dir)) {
      const std::string n = e.path().filename().string();
      if (n.starts_with("trajectory_") && n.ends_with(".csv")) files.push_back(e.path());
    }
    std::sort(files.begin(), files.end());
    EVTRAJ_CHECK(!files.empty(), a.compare_dir.string(), ": no trajectory_*.csv files");
    for (const fs::path& f : files) sim.push_back(ReadTrack(f, 0, true));
    nlohmann::ordered_json j;
    j["recorded"] = calib::ArcShapeStats(tracks);
    j["simulated"] = calib::ArcShapeStats(sim);
    PrintStats("recorded", j["recorded"]);
    PrintStats("simulated", j["simulated"]);
    const std::string text = j.dump(2) + "\n";
    if (!a.report_path.empty()) WriteFileAtomic(a.report_path, text);
    std::printf("%s", text.c_str());
    return;
  }

  EVTRAJ_CHECK(!a.out_path.empty(), "calibrate: --out is required (the calibrated scene file)");
  const std::string scene_text = ReadFile(a.scene_path);
  const scene::SceneModel scene = scene::ParseScene(scene_text, a.scene_path.string());
  calib::CalibrationOptions options = a.options;
  if (!a.tracker_bias_path.empty())
    options.held_tracker_bias = calib::ReadTrackerBias(a.tracker_bias_path);
  if (!a.tracker_bias_cells.empty()) {
    options.tracker_bias_cells_u = a.tracker_bias_cells[0];
    options.tracker_bias_cells_v = a.tracker_bias_cells[1];
  }
  if (!a.focal_bounds_px.empty()) {
    options.focal_min_px = a.focal_bounds_px[0];
    options.focal_max_px = a.focal_bounds_px[1];
  }
  if (!options.quiet)
    std::fprintf(stderr, "calibrate: %zu recorded throws of %s, scene %s\n", tracks.size(),
                 a.recorded_dir.string().c_str(), a.scene_path.string().c_str());
  const calib::CalibrationResult result = calib::Calibrate(scene, tracks, names, options);
  const calib::FittedDistributions dist = calib::SummarizeFits(scene, result, options);
  const std::string name = a.name.empty() ? scene.name + "_calibrated" : a.name;
  const std::string out_text = calib::CalibratedSceneJson(scene_text, a.scene_path.string(), result,
                                                          dist, name, options.write_fitted_throws);
  // the written scene must load
  scene::ParseScene(out_text, a.out_path.string());
  WriteFileAtomic(a.out_path, out_text);
  const nlohmann::ordered_json report = calib::ReportToJson(result, dist, options);
  if (!a.report_path.empty()) WriteFileAtomic(a.report_path, report.dump(2) + "\n");
  // a fitted tracker bias goes to its own file beside the scene: it is the recorded tracker's,
  // not the scene's
  fs::path bias_out = a.tracker_bias_out_path;
  if (options.fit_tracker_bias && bias_out.empty())
    bias_out = fs::path(a.out_path).replace_extension(".tracker_bias.json");
  if (!bias_out.empty() && result.tracker_bias.has_value())
    WriteFileAtomic(bias_out, report["tracker_bias"].dump(2) + "\n");

  for (const calib::ThrowFit& f : result.throws) {
    if (!f.fitted) {
      std::fprintf(stderr, "  %s: %s\n", f.name.c_str(), f.message.c_str());
      continue;
    }
    std::fprintf(stderr, "  %s: %d points, RMSE %.2f px (max %.1f), %d bounces (%d measured)",
                 f.name.c_str(), f.points, f.rmse_px, f.max_error_px, f.bounces_in_track,
                 f.measured_bounces);
    for (int k = 0; k < f.measured_bounces && k < calib::kModelBounces; ++k)
      std::fprintf(stderr, " e%d %.3f loss%d %.3f", k, f.params[6 + k], k,
                   f.params[6 + calib::kModelBounces + k]);
    std::fprintf(stderr, "\n");
  }
  for (const auto& [label, r] :
       {std::pair{"near bounces (20 ms)", &result.near_bounce},
        std::pair{"entry (first 50 ms)", &result.entry}, std::pair{"free flight", &result.flight}})
    std::fprintf(stderr, "  residual %-20s RMSE %.2f px, mean dv %+.2f px, %lld points, %.0f%%\n",
                 label, r->rmse_px, r->mean_dv_px, static_cast<long long>(r->points),
                 100 * r->share);
  const auto& cam = report["camera"]["correction"];
  std::printf(
      "calibrate: %d/%zu throws fitted; reconstruction RMSE median %.3f px, p90 %.3f px\n"
      "  camera: eye z %+.4f m, pitch %+.3f deg, roll %+.3f deg, focal x %.4f\n"
      "  restitution %.3f ± %.3f (%lld bounces), tangential loss %.3f ± %.3f\n"
      "  gravity as seen %.0f ± %.0f px/s^2; bounces in track %d..%d; tracker window %.2f ms\n"
      "  wrote %s%s%s\n",
      result.fitted_throws, result.throws.size(), result.median_rmse_px, result.p90_rmse_px,
      cam["eye_z_m"].get<double>(), cam["pitch_deg"].get<double>(), cam["roll_deg"].get<double>(),
      cam["fx_ratio"].get<double>(), dist.restitution.mean, dist.restitution.stddev,
      static_cast<long long>(dist.restitution.count), dist.tangential_loss.mean,
      dist.tangential_loss.stddev, dist.gravity_pxps2.mean, dist.gravity_pxps2.stddev,
      dist.min_bounces, dist.max_bounces, result.tracker_window_ms, a.out_path.string().c_str(),
      a.report_path.empty() ? "" : " and ", a.report_path.string().c_str());
  if (result.tracker_bias.has_value()) {
    const auto& b = result.tracker_bias_at_points;
    std::printf(
        "  tracker bias (%s, %d x %d cells, %d free parameters): at the fitted points RMS %.3f px, "
        "du [%+.2f, %+.2f] px, dv [%+.2f, %+.2f] px; camera fx %.2f px, eye z %.4f m%s%s\n",
        options.fit_tracker_bias ? "fitted" : "held", result.tracker_bias->cells_u(),
        result.tracker_bias->cells_v(), b.free_parameters, b.rms_px, b.min_px[0], b.max_px[0],
        b.min_px[1], b.max_px[1], result.camera_fitted[6], result.camera_fitted[2],
        bias_out.empty() ? "" : "; wrote ", bias_out.string().c_str());
  }
}
}  // namespace

void AddCalibrateCommand(CLI::App& app) {
  auto a = std::make_shared<CalibrateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "calibrate",
      "Fit recorded ball trajectories with the scene's physics seen through its camera (Ceres): "
      "per throw the start state and each bounce's restitution and tangential loss, shared the "
      "camera height, pitch, roll and focal length; write a scene with the fitted camera and "
      "distributions (docs/calibration.md).");
  cmd->add_option("--recorded", a->recorded_dir,
                  "folder of recorded trajectories (*.txt, dt , x , y , c4 , c5 , c6); required")
      ->required();
  cmd->add_option("--scene", a->scene_path, "scene to calibrate (camera start, physics)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", a->out_path,
                  "calibrated scene to write (JSON); required unless --compare");
  auto* ex = cmd->add_option("--exclude", a->exclude_path,
                             "file listing trajectory files to leave out (one name a line, # "
                             "comments), e.g. scenes/recorded_holdout.txt");
  auto* only =
      cmd->add_option("--only", a->only_path, "file listing the only trajectory files to use");
  ex->excludes(only);
  cmd->add_option("--seed", a->options.seed, "seed of the perturbed restarts");
  cmd->add_option("--report", a->report_path,
                  "JSON report: per-throw fits and RMSE, camera, distributions (with --compare: "
                  "the shape statistics)");
  cmd->add_option("--name", a->name, "name of the written scene (empty = <scene name>_calibrated)");
  cmd->add_option("--rounds", a->options.rounds,
                  "alternations of per-throw fits and the joint camera fit");
  cmd->add_option("--focal-prior", a->options.focal_prior_sigma_frac,
                  "prior sigma of the focal length, fraction of the scene's (focal length and "
                  "depth trade off; keep it tight when the scene's focal is known)");
  cmd->add_option("--huber-px", a->options.huber_px, "Huber loss scale, px");
  cmd->add_option("--edge-margin", a->options.edge_margin_px,
                  "points this close to the image border are not fitted, px");
  cmd->add_option("--entry-skip-ms", a->options.entry_skip_ms,
                  "the first ms of each track (the tracker's acquisition, the entry hook) are "
                  "not fitted");
  cmd->add_flag(
      "--independent-throws", [a](int64_t) { a->options.write_fitted_throws = false; },
      "write only independent ranges of the throw state and bounce distributions, not the "
      "fitted throws (their joint distribution)");
  cmd->add_flag("--fit-tracker-window", a->options.fit_tracker_window,
                "fit one centre-of-mass tracker window shared by all throws: the model point is "
                "the mean of the ball over the trailing window the tracker's event queue spans, "
                "which rounds the bounces as the tracker does");
  cmd->add_option("--tracker-window-ms", a->options.tracker_window_ms,
                  "the tracker window held (or, with --fit-tracker-window, the start of its fit), "
                  "ms; 0 = the plain projection")
      ->capture_default_str();
  cmd->add_flag("--fit-entry-hook", a->options.fit_entry_hook,
                "fit each throw's tracker acquisition hook: an image offset decaying as "
                "exp(-t / --hook-tau-ms) from the first fitted point");
  cmd->add_option("--hook-tau-ms", a->options.hook_tau_ms, "decay time of the acquisition hook, ms")
      ->capture_default_str();
  cmd->add_flag("--fit-principal-point", a->options.fit_principal_point,
                "also fit the principal point (cx, cy) and the tangential distortion (p1, p2), "
                "written to the scene's camera");
  auto* fit_bias = cmd->add_flag(
      "--fit-tracker-bias", a->options.fit_tracker_bias,
      "fit the recorded tracker's static image-position bias: one smooth field b(u, v) (cubic "
      "B-splines over the fitted points' box) added to every throw's model point, free of what "
      "a camera change does to the image (no mean, linear trend, perspective or radial part over "
      "the fitted points), written to --tracker-bias-out, never into the scene");
  cmd->add_option("--tracker-bias-cells", a->tracker_bias_cells,
                  "cells of the bias field along u and v (default 8 4)")
      ->expected(2);
  cmd->add_option("--tracker-bias-free-degree", a->options.tracker_bias_free_degree,
                  "the bias field has no polynomial part of this degree or lower over the fitted "
                  "points (1: no mean or linear trend; 2: also none of pitch/yaw perspective or "
                  "the shapes that trade focal length against depth)")
      ->capture_default_str();
  cmd->add_option("--tracker-bias-prior-px", a->options.tracker_bias_prior_px,
                  "zero-mean prior sigma of each bias coefficient, px")
      ->capture_default_str();
  cmd->add_option("--tracker-bias-smooth-px", a->options.tracker_bias_smooth_px,
                  "prior sigma of each second difference of neighbouring bias coefficients, px")
      ->capture_default_str();
  cmd->add_option("--tracker-bias", a->tracker_bias_path,
                  "hold this bias field (a --tracker-bias-out file) instead of fitting one, e.g. "
                  "with --fixed-camera on held-out throws")
      ->check(CLI::ExistingFile)
      ->excludes(fit_bias);
  cmd->add_option("--tracker-bias-out", a->tracker_bias_out_path,
                  "file for the fitted (or held) bias field (default with --fit-tracker-bias: "
                  "OUT with extension .tracker_bias.json)");
  cmd->add_option("--focal-bounds", a->focal_bounds_px,
                  "bounds of the fitted focal length fx, px (LO HI)")
      ->expected(2);
  cmd->add_flag(
      "--fixed-camera", [a](int64_t) { a->options.fit_camera = false; },
      "keep the scene's camera (fit the throws, and with --fit-tracker-bias the bias field, "
      "through it)");
  cmd->add_option("--compare", a->compare_dir,
                  "instead of calibrating: shape statistics (apex ratio, gravity per arc, bounce "
                  "line, bounces, duration) of the recorded throws vs a SIMDIR's ground truth");
  auto* compare_tracks = cmd->add_option(
      "--compare-tracks", a->compare_tracks_dir,
      "instead of calibrating: the study report's fidelity table (KS tests of duration, bounces, "
      "bounce line, gravity, apex ratio, jitter, rate and spacing) of a directory of tracker "
      "output (evtraj track --out DIR) vs the recorded throws");
  cmd->add_option("--compare-d", a->compare_d_px,
                  "with --compare-tracks: the spatial step D of the sampled rows, px")
      ->check(CLI::PositiveNumber);
  compare_tracks->excludes("--compare");
  cmd->add_flag("--quiet", a->options.quiet, "no progress lines on stderr");
  cmd->callback([a]() { Run(*a); });
}

}  // namespace evtraj::app

// Real-to-sim calibration behind `evtraj calibrate` (docs/calibration.md): fits recorded image
// trajectories of a bouncing ball with the analytic model of bounce_model.h, seen through the
// scene's camera, by nonlinear least squares (Ceres, private to calibrate.cc), and turns the fits
// into a calibrated scene whose camera, throw and per-bounce distributions are the fitted ones.
//
// Per throw: position and velocity at its first point, restitution e_k and tangential loss at each
// bounce k (bounce times follow from the state: the analytic time of contact with the table
// plane). Shared: camera height, pitch, roll, focal length and radial distortion k1, k2, with
// Gaussian priors around the scene's camera. The camera's x, y and yaw are not observable (the
// model's table is an unbounded plane: moving the camera and every throw together changes no image)
// and stay at the scene's.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "evtraj/calib/bounce_model.h"
#include "evtraj/calib/tracker_bias.h"
#include "evtraj/core/track/track.h"
#include "evtraj/scene/scene.h"

namespace evtraj::calib {

// Upper bound of the fitted tracker window, ms.
inline constexpr double kMaxTrackerWindowMs = 40.0;

struct CalibrationOptions {
  // Scale of the Huber loss on image residuals, px (tracker outliers). Default 2.
  double huber_px = 2.0;
  // Points closer than this to the image border are not fitted, px: the tracker's centroid of a
  // ball partly out of view is biased inwards (the recorded throws enter with a hook). Default 12.
  double edge_margin_px = 12.0;
  // The first points of a track, this long (ms) from its first point away from the border, are
  // not fitted either: the centre-of-mass tracker's acquisition, whose first means lag the ball
  // entering the view by many px (the "entry hook": 45% of the squared residual in its first
  // 50 ms with 0). The synthetic pipeline runs the same tracker, so it makes its own hook.
  // Default 0 (fit from the first point); scenes/icub_table_calibrated.json used 30.
  double entry_skip_ms = 0.0;
  // Prior standard deviations of the camera around the scene's: eye height (m), pitch and roll
  // (degrees), focal length (fraction of the scene's). Defaults 0.1 m, 5 deg, 0.1.
  double eye_prior_sigma_m = 0.1;
  double angle_prior_sigma_deg = 5.0;
  double focal_prior_sigma_frac = 0.1;
  // Prior standard deviation of the radial distortion k1, k2 around the scene's. Default 0.5.
  double distortion_prior_sigma = 0.5;
  // The centre-of-mass tracker's window (bounce_model.h, TrackedPoint): the model point is the
  // mean of the projected ball over the trailing window its event queue spans, which rounds the
  // bounces as the tracker does. fit_tracker_window: one window shared by all throws, fitted in
  // the joint fit (0..kMaxTrackerWindowMs), starting from tracker_window_ms; otherwise
  // tracker_window_ms is held (0: the plain projection, the behaviour before). Defaults false, 0.
  bool fit_tracker_window = false;
  double tracker_window_ms = 0.0;
  // The tracker's acquisition hook: per throw, an image offset (du, dv) (px, within ±40) added
  // to the model point and decaying as exp(-t / hook_tau_ms) from the throw's first fitted
  // point — the centre-of-mass tracker's first means lag the entering ball. Defaults false, 30.
  bool fit_entry_hook = false;
  double hook_tau_ms = 30.0;
  // Also fit the principal point (cx, cy) and the tangential distortion (p1, p2) in the joint
  // fit, with Gaussian priors of these sigmas (px; dimensionless) around the scene's. Defaults
  // false (held at the scene's), 10 px, 0.01.
  bool fit_principal_point = false;
  double principal_point_prior_sigma_px = 10.0;
  double tangential_prior_sigma = 0.01;
  // The recorded tracker's static image-position bias (tracker_bias.h): one smooth field b(u, v)
  // added to every throw's model point, fitted in the joint fit over tracker_bias_cells_u x
  // tracker_bias_cells_v cubic B-spline cells spanning the fitted points' box. It is kept out of
  // the camera's business: constrained orthogonal, over the fitted points, to every CameraModes
  // field of degree tracker_bias_free_degree (a shift, the linear maps, and from 2 the
  // perspective of pitch and yaw and the smooth shapes that trade focal length against depth),
  // radial distortion (and p1, p2 with fit_principal_point), so it has no mean or linear trend
  // there; and held by a zero-mean Gaussian prior of tracker_bias_prior_px on each coefficient
  // and tracker_bias_smooth_px on each second difference of neighbouring coefficients. Defaults
  // false, 8 x 4 cells, degree 2, 5 px, 2 px.
  bool fit_tracker_bias = false;
  int tracker_bias_cells_u = 8;
  int tracker_bias_cells_v = 4;
  int tracker_bias_free_degree = 2;
  double tracker_bias_prior_px = 5.0;
  double tracker_bias_smooth_px = 2.0;
  // A bias field held fixed instead (e.g. one fitted on other throws, read by ReadTrackerBias).
  // Exclusive with fit_tracker_bias. Default none.
  std::optional<TrackerBiasField> held_tracker_bias;
  // Bounds of the focal length fx in the joint fit, px; 0 = unbounded. A focal length outside
  // them (e.g. the scene's) starts the joint fit at the nearest bound. Defaults 0, 0.
  double focal_min_px = 0;
  double focal_max_px = 0;
  // Fit the camera (false: the scene's camera is kept; the throws, and a fitted tracker bias
  // field, are fitted through it). Default true.
  bool fit_camera = true;
  // Throws with fewer points are skipped (reported, not fitted). Default 20.
  int min_points = 20;
  // Alternation rounds: per-throw fits with the camera fixed, then one joint fit. Default 2.
  int rounds = 2;
  // Ceres iterations per solve. Default 100.
  int max_iterations = 100;
  // Seed of the perturbed restarts of throws whose first fit is poor. Default 1.
  uint64_t seed = 1;
  // A throw whose per-throw RMSE exceeds this (px) after its fit is restarted from perturbed
  // initial depths (restarts tries). Defaults 3 px, 3.
  double restart_above_px = 3.0;
  int restarts = 3;
  // A bounce's e and loss count as measured with at least this many points and this long (s) of
  // flight after it in the track. Defaults 8 and 0.06 s.
  int min_points_after_bounce = 8;
  double min_time_after_bounce_s = 0.06;
  // Throws with a final RMSE above this (px) are left out of the fitted distributions. Default 3.
  double max_rmse_for_distributions_px = 3.0;
  // Write the fitted throws themselves (`fitted_throws`: the joint distribution, drawn by a
  // smoothed bootstrap) into the calibrated scene. false: only the independent ranges and bounce
  // distributions (the behaviour before). Default true.
  bool write_fitted_throws = true;
  // No progress lines on stderr.
  bool quiet = false;

  // Throws evtraj::Error naming the bad field.
  void Validate() const;
};

// The fit of one recorded throw.
struct ThrowFit {
  std::string name;
  // Points of the track and those fitted (away from the image border).
  int points = 0;
  int fitted_points = 0;
  // False when skipped (too few points); `message` says why.
  bool fitted = false;
  std::string message;
  // Model parameters (bounce_model.h layout) and the time of its first point, microseconds.
  std::array<double, kThrowParams> params{};
  int64_t t0_us = 0;
  // Reconstruction error of the final fit over all points (no robust loss), px.
  double rmse_px = 0;
  double max_error_px = 0;
  // Model bounces between the first and the last point, and how many of them have enough flight
  // after them to measure e and loss (the first `measured_bounces`).
  int bounces_in_track = 0;
  int measured_bounces = 0;
  // Model bounce times, seconds from t0.
  std::vector<double> bounce_times_s;
  // Image-plane vertical acceleration of the model over its first arc (as seen), px/s^2.
  double gravity_pxps2 = 0;
  // Restarts tried.
  int restarts = 0;
  // The fitted acquisition hook (du, dv) at the first fitted point, px (0 when not modelled).
  std::array<double, 2> hook_px{};
};

struct CalibrationResult {
  ModelConstants constants;
  // Camera parameters (bounce_model.h layout) of the scene and fitted.
  std::array<double, kCameraParams> camera_initial{};
  std::array<double, kCameraParams> camera_fitted{};
  // The tracker window of the model, fitted or held (CalibrationOptions), ms.
  double tracker_window_ms = 0;
  std::vector<ThrowFit> throws;
  // The tracker bias field of the model, fitted or held (CalibrationOptions); none when not
  // modelled. Over the fitted points (at the model points): its RMS magnitude and the range of
  // each component, px, and its free parameters (fitted: the coefficients less the camera modes).
  std::optional<TrackerBiasField> tracker_bias;
  struct BiasSummary {
    double rms_px = 0;
    std::array<double, 2> min_px{}, max_px{};
    int free_parameters = 0;
  } tracker_bias_at_points;
  // Over fitted throws: per-throw RMSE median and p90, px.
  double median_rmse_px = 0;
  double p90_rmse_px = 0;
  // Where the residual is, pooled over the fitted throws' points: within 20 ms of a model bounce,
  // in the first 50 ms of a track (the entry hook), and the rest (free flight). Per part: RMSE
  // (px), mean signed v residual (track - model, px; < 0: the track is above the model), points,
  // and its share of the total squared residual.
  struct ResidualPart {
    double rmse_px = 0, mean_dv_px = 0, share = 0;
    int64_t points = 0;
  };
  ResidualPart near_bounce, entry, flight;
  int fitted_throws = 0;
};

// Model constants and camera parameters of a scene (first ball's radius).
ModelConstants ConstantsFromScene(const scene::SceneModel& scene);
std::array<double, kCameraParams> CameraParamsFromScene(const scene::CameraModel& camera);

// Fits `tracks` (names for the report, same size). Throws evtraj::Error for bad options or a
// scene without balls; throws that cannot be fitted are reported in ThrowFit::message.
CalibrationResult Calibrate(const scene::SceneModel& scene, const std::vector<Track>& tracks,
                            const std::vector<std::string>& names,
                            const CalibrationOptions& options = {});

// Mean, standard deviation and range of a sample.
struct SampleStats {
  double mean = 0, stddev = 0, min = 0, max = 0;
  int64_t count = 0;
};
SampleStats Describe(const std::vector<double>& values);

// The distributions of a calibration, over throws with RMSE <= max_rmse_for_distributions_px.
struct FittedDistributions {
  // e and tangential loss of measured bounces: all, and per bounce index (0 = first bounce).
  SampleStats restitution, tangential_loss;
  std::vector<SampleStats> restitution_by_bounce, tangential_loss_by_bounce;
  // Throw state where the ball crosses the plane x = start_x_m (the scene's start x), world.
  double start_x_m = 0;
  std::array<SampleStats, 3> start_position_m, start_velocity_mps;
  // Model bounces seen in the tracks.
  int min_bounces = 0, max_bounces = 0;
  SampleStats gravity_pxps2;
  int throws = 0;
  // Each throw's state at x = start_x_m and its measured bounces' coefficients (bounce 0 first),
  // in the order of the fits: the joint distribution the scene's `fitted_throws` resamples.
  struct State {
    Eigen::Vector3d position_m, velocity_mps;
    std::vector<double> restitution, tangential_loss;
  };
  std::vector<State> states;
};

// Silverman's rule of thumb for a Gaussian kernel in `dims` dimensions over `n` points, in units
// of the sample's spread: (4 / (dims + 2))^(1 / (dims + 4)) n^(-1 / (dims + 4)).
double SilvermanKernelScale(int dims, int n);
FittedDistributions SummarizeFits(const scene::SceneModel& scene, const CalibrationResult& result,
                                  const CalibrationOptions& options = {});

// The calibrated scene: `scene_json` (the input scene file's text, `source` for errors) with the
// fitted camera (eye, target, roll_deg, fx_px, fy_px), throw ranges (mean ± sqrt(3) std of the
// fitted start states, a uniform of the same spread), bounce counts, bounce_restitution and
// bounce_tangential_loss, `name`, and (with write_fitted_throws) `fitted_throws`: every state
// of `distributions.states`, kernel_scale by Silverman's rule for the 6 state dimensions.
// Returns the JSON text.
std::string CalibratedSceneJson(const std::string& scene_json, const std::string& source,
                                const CalibrationResult& result,
                                const FittedDistributions& distributions, const std::string& name,
                                bool write_fitted_throws = true);

// The report: options, camera before/after, per-throw fits, RMSE summary, distributions.
nlohmann::ordered_json ReportToJson(const CalibrationResult& result,
                                    const FittedDistributions& distributions,
                                    const CalibrationOptions& options);

// File names (one per line; blank lines and lines starting with '#' ignored), for --exclude and
// --only. Errors name the file and line.
std::vector<std::string> ReadNameList(const std::filesystem::path& path);

// Shape statistics of image trajectories, for comparing synthetic throws with recorded ones.
// Bounces as in track_shape.h (local maxima of v with 12 px prominence); arcs between bounces (and
// the track ends) are fitted with v = a + b t + c t^2 over the points more than 15 ms from a
// bounce, when they span >= 80 ms with >= 8 points.
struct ArcShape {
  int bounces = 0;
  double duration_s = 0;
  // v at each bounce, px (the bounce line).
  std::vector<double> bounce_v_px;
  // 2c of each fitted arc, px/s^2.
  std::vector<double> gravity_pxps2;
  // Height above bounce k's line of the apex after it over that of the apex before it, for
  // bounces with a fitted arc whose vertex lies inside it on both sides.
  std::vector<double> apex_ratios;
};
ArcShape MeasureArcs(const Track& track);
// {"trajectories", "apex_ratio", "bounce_v_px", "bounces", "duration_s", "gravity_pxps2"}, each
// a Summarize() distribution (median, p10, p90, ...) pooled over the tracks.
nlohmann::ordered_json ArcShapeStats(const std::vector<Track>& tracks);

}  // namespace evtraj::calib

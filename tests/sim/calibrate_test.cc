#include "evtraj/calib/calibrate.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <numbers>

#include "../shared_data.h"
#include "evtraj/core/track/recorded.h"
#include "evtraj/core/util/atomic_file.h"
#include "evtraj/core/util/error.h"
#include "evtraj/core/util/rng.h"
#include "evtraj/scene/camera.h"
#include "evtraj/sim/simulator.h"

namespace evtraj::calib {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

scene::SceneModel DefaultScene() {
  return scene::LoadScene(testing::SourceDir() / "scenes" / "icub_table.json");
}

// A track of the analytic model seen through camera `cam`, every 4 ms while in view, with
// Gaussian noise of `noise_px`.
Track AnalyticTrack(const std::array<double, kThrowParams>& q,
                    const std::array<double, kCameraParams>& cam, const ModelConstants& c,
                    double duration_s, double noise_px, Rng& rng) {
  Track out;
  for (double t = 0; t <= duration_s; t += 0.004) {
    double u, v;
    if (!ProjectPoint(cam.data(), c, BallPosition(q.data(), c, t), &u, &v)) continue;
    if (u < 0 || u > 303 || v < 0 || v > 239) continue;
    out.push_back(
        {std::llround(t * 1e6), u + noise_px * rng.Normal(), v + noise_px * rng.Normal()});
  }
  return out;
}

// A throw's parameters (start position and velocity, e and tangential loss per bounce) drawn from
// the ranges the recovery tests use.
std::array<double, kThrowParams> RandomThrow(Rng& rng) {
  std::array<double, kThrowParams> q{};
  q[0] = rng.Uniform(0.5, 0.6), q[1] = rng.Uniform(-0.05, 0.05), q[2] = rng.Uniform(1.0, 1.12);
  q[3] = rng.Uniform(-2.0, -1.5), q[4] = rng.Uniform(-0.03, 0.03), q[5] = rng.Uniform(-0.8, 0);
  for (int k = 0; k < kModelBounces; ++k) {
    q[6 + k] = rng.Uniform(0.75, 0.95);
    q[6 + kModelBounces + k] = rng.Uniform(0.05, 0.2);
  }
  return q;
}

TEST(BounceModel, ProjectionMatchesTheSceneCamera) {
  scene::SceneModel s = DefaultScene();
  for (double roll_deg : {0.0, 2.5}) {
    s.camera.roll_rad = roll_deg * kDeg;
    // off-centre principal point and tangential distortion (fitted with --fit-principal-point)
    s.camera.cx_px = 151.5 + 2 * roll_deg;
    s.camera.cy_px = 119.5 - roll_deg;
    s.camera.distortion = {-0.1, 0.05, 0.002 * roll_deg, -0.001 * roll_deg, 0.0};
    s.camera.T_world_camera =
        scene::LookAt({0.0, -0.85, 1.15}, {0.0, 0.0, 0.85}, s.camera.roll_rad);
    const auto cam = CameraParamsFromScene(s.camera);
    const ModelConstants c = ConstantsFromScene(s);
    for (const Eigen::Vector3d& p :
         {Eigen::Vector3d(0.3, 0.05, 0.9), Eigen::Vector3d(-0.4, 0, 0.78)}) {
      const scene::Projection ref = scene::Project(s.camera, p);
      double u, v;
      ASSERT_TRUE(ProjectPoint(cam.data(), c, p, &u, &v));
      EXPECT_NEAR(u, ref.u_px, 1e-9) << roll_deg;
      EXPECT_NEAR(v, ref.v_px, 1e-9) << roll_deg;
    }
  }
}

TEST(BounceModel, BouncesAtTheTablePlaneWithItsCoefficients) {
  ModelConstants c;
  std::array<double, kThrowParams> q{};
  q[0] = 0.6, q[2] = 1.1, q[3] = -1.8, q[5] = -0.5;
  for (int k = 0; k < kModelBounces; ++k) q[6 + k] = 0.8, q[6 + kModelBounces + k] = 0.25;
  const double g = c.gravity_mps2;
  const double t_b = (q[5] + std::sqrt(q[5] * q[5] + 2 * g * (q[2] - c.contact_z_m))) / g;
  int b = 0;
  EXPECT_NEAR(BallPosition(q.data(), c, t_b - 1e-9, &b).z(), c.contact_z_m, 1e-6);
  EXPECT_EQ(b, 0);
  const double h = 1e-6;
  const Eigen::Vector3d p1 = BallPosition(q.data(), c, t_b + h, &b);
  const Eigen::Vector3d p2 = BallPosition(q.data(), c, t_b + 2 * h);
  EXPECT_EQ(b, 1);
  EXPECT_NEAR((p2.z() - p1.z()) / h, 0.8 * (g * t_b - q[5]), 1e-3);
  EXPECT_NEAR((p2.x() - p1.x()) / h, 0.75 * q[3], 1e-6);
}

// Throws of the analytic model through a camera that differs from the scene's, 0.3 px noise:
// the fit recovers the restitutions, loss, velocities and focal length.
TEST(Calibrate, RecoversKnownParametersFromNoisySyntheticThrows) {
  const scene::SceneModel s = DefaultScene();
  const ModelConstants c = ConstantsFromScene(s);
  auto truth_cam = CameraParamsFromScene(s.camera);
  truth_cam[2] += 0.02;        // eye 2 cm higher
  truth_cam[4] += 1.0 * kDeg;  // pitched 1 deg up
  truth_cam[5] = 0.8 * kDeg;   // rolled
  truth_cam[6] = 252;          // focal 252 px instead of 240
  truth_cam[7] = -0.12;        // barrel distortion
  Rng rng(7);
  std::vector<Track> tracks;
  std::vector<std::string> names;
  std::vector<std::array<double, kThrowParams>> truths;
  for (int i = 0; i < 12; ++i) {
    const std::array<double, kThrowParams> q = RandomThrow(rng);
    truths.push_back(q);
    tracks.push_back(AnalyticTrack(q, truth_cam, c, 0.9, 0.3, rng));
    names.push_back("synthetic_" + std::to_string(i));
  }
  CalibrationOptions options;
  options.quiet = true;
  const CalibrationResult r = Calibrate(s, tracks, names, options);
  ASSERT_EQ(r.fitted_throws, 12);
  // the 2-D noise alone has an RMSE of 0.3 * sqrt(2) = 0.42 px
  EXPECT_LT(r.median_rmse_px, 0.47);
  EXPECT_NEAR(r.camera_fitted[6], 252, 252 * 0.02);
  EXPECT_NEAR(r.camera_fitted[2], truth_cam[2], 0.01);
  EXPECT_NEAR(r.camera_fitted[4], truth_cam[4], 0.3 * kDeg);
  EXPECT_NEAR(r.camera_fitted[5], truth_cam[5], 0.3 * kDeg);
  EXPECT_NEAR(r.camera_fitted[7], truth_cam[7], 0.03);
  int measured = 0;
  for (size_t i = 0; i < tracks.size(); ++i) {
    const ThrowFit& f = r.throws[i];
    EXPECT_LT(f.rmse_px, 0.5) << f.name;
    // the fit's t = 0 is its first point away from the image border
    const double t0 = f.t0_us * 1e-6, h = 1e-4;
    const Eigen::Vector3d p0 = BallPosition(truths[i].data(), c, t0);
    const Eigen::Vector3d v0 =
        (BallPosition(truths[i].data(), c, t0 + h) - BallPosition(truths[i].data(), c, t0 - h)) /
        (2 * h);
    for (int a = 0; a < 3; ++a) {
      EXPECT_NEAR(f.params[a], p0[a], 0.02) << f.name << " p" << a;
      EXPECT_NEAR(f.params[3 + a], v0[a], 0.05) << f.name << " v" << a;
    }
    for (int k = 0; k < f.measured_bounces; ++k, ++measured) {
      EXPECT_NEAR(f.params[6 + k], truths[i][6 + k], 0.03) << f.name << " e" << k;
      EXPECT_NEAR(f.params[6 + kModelBounces + k], truths[i][6 + kModelBounces + k], 0.03)
          << f.name << " loss" << k;
    }
  }
  EXPECT_GE(measured, 12);
}

// Throws seen by a centre-of-mass tracker whose queue spans 8 ms (the model point averaged over
// the trailing window, bounce_model.h TrackedPoint), 0.3 px noise, camera off the scene's: the fit
// with --fit-tracker-window recovers the window with the camera and bounces; without it, the
// rounded bounces leave a larger residual near the bounces.
TEST(Calibrate, RecoversTheTrackerWindowFromNoisySyntheticThrows) {
  const scene::SceneModel s = DefaultScene();
  const ModelConstants c = ConstantsFromScene(s);
  auto truth_cam = CameraParamsFromScene(s.camera);
  truth_cam[2] += 0.02;
  truth_cam[6] = 252;
  constexpr double kWindowS = 0.008;
  Rng rng(31);
  std::vector<Track> tracks;
  std::vector<std::string> names;
  std::vector<std::array<double, kThrowParams>> truths;
  for (int i = 0; i < 10; ++i) {
    const std::array<double, kThrowParams> q = RandomThrow(rng);
    Track t;
    for (double time = 0; time <= 0.9; time += 0.004) {
      double u, v;
      if (!TrackedPoint(q.data(), truth_cam.data(), kWindowS, c, time, &u, &v)) continue;
      if (u < 0 || u > 303 || v < 0 || v > 239) continue;
      t.push_back({std::llround(time * 1e6), u + 0.3 * rng.Normal(), v + 0.3 * rng.Normal()});
    }
    truths.push_back(q);
    tracks.push_back(t);
    names.push_back("windowed_" + std::to_string(i));
  }
  CalibrationOptions options;
  options.quiet = true;
  const CalibrationResult plain = Calibrate(s, tracks, names, options);
  options.fit_tracker_window = true;
  options.tracker_window_ms = 2;  // started away from the truth
  const CalibrationResult r = Calibrate(s, tracks, names, options);
  ASSERT_EQ(r.fitted_throws, 10);
  EXPECT_NEAR(r.tracker_window_ms, 1e3 * kWindowS, 1.0);
  EXPECT_EQ(plain.tracker_window_ms, 0);
  EXPECT_LT(r.median_rmse_px, 0.47);
  EXPECT_LT(r.near_bounce.rmse_px, plain.near_bounce.rmse_px);
  EXPECT_NEAR(r.camera_fitted[6], 252, 252 * 0.02);
  EXPECT_NEAR(r.camera_fitted[2], truth_cam[2], 0.01);
  int measured = 0;
  for (size_t i = 0; i < tracks.size(); ++i) {
    const ThrowFit& f = r.throws[i];
    for (int k = 0; k < f.measured_bounces; ++k, ++measured) {
      EXPECT_NEAR(f.params[6 + k], truths[i][6 + k], 0.03) << f.name << " e" << k;
      EXPECT_NEAR(f.params[6 + kModelBounces + k], truths[i][6 + kModelBounces + k], 0.03)
          << f.name << " loss" << k;
    }
  }
  EXPECT_GE(measured, 10);
  options.tracker_window_ms = kMaxTrackerWindowMs + 1;
  EXPECT_THROW(Calibrate(s, tracks, names, options), Error);
}

// The tracker's acquisition hook as an offset decaying over 30 ms from the first point inside
// the margin (known amplitudes per throw): --fit-entry-hook recovers each throw's offset and the
// bounces, and leaves the noise-only residual.
TEST(Calibrate, RecoversEachThrowsEntryHook) {
  const scene::SceneModel s = DefaultScene();
  const ModelConstants c = ConstantsFromScene(s);
  const auto cam = CameraParamsFromScene(s.camera);
  Rng rng(41);
  std::vector<Track> tracks;
  std::vector<std::string> names;
  std::vector<std::array<double, 2>> hooks;
  std::vector<std::array<double, kThrowParams>> truths;
  for (int i = 0; i < 8; ++i) {
    std::array<double, kThrowParams> q{};
    q[0] = rng.Uniform(0.5, 0.6), q[1] = rng.Uniform(-0.05, 0.05), q[2] = rng.Uniform(1.0, 1.12);
    q[3] = rng.Uniform(-2.0, -1.5), q[4] = 0, q[5] = rng.Uniform(-0.8, 0);
    for (int k = 0; k < kModelBounces; ++k) q[6 + k] = 0.88, q[6 + kModelBounces + k] = 0.15;
    Track t = AnalyticTrack(q, cam, c, 0.9, 0.2, rng);
    const std::array<double, 2> hook = {rng.Uniform(-15, -5), rng.Uniform(-6, 6)};
    size_t first = 0;
    while (first < t.size() && t[first].u_px > 304 - 0.5 - 12) ++first;  // as ToObs
    for (size_t j = first; j < t.size(); ++j) {
      const double decay = std::exp(-(t[j].t_us - t[first].t_us) / 30'000.0);
      t[j].u_px += hook[0] * decay;
      t[j].v_px += hook[1] * decay;
    }
    hooks.push_back(hook);
    truths.push_back(q);
    tracks.push_back(t);
    names.push_back("hooked_" + std::to_string(i));
  }
  CalibrationOptions options;
  options.quiet = true;
  options.fit_camera = false;
  const CalibrationResult plain = Calibrate(s, tracks, names, options);
  options.fit_entry_hook = true;
  const CalibrationResult r = Calibrate(s, tracks, names, options);
  ASSERT_EQ(r.fitted_throws, 8);
  EXPECT_LT(r.median_rmse_px, 0.32);  // the noise alone: 0.2 * sqrt(2) = 0.28 px
  EXPECT_LT(r.entry.rmse_px, 0.5 * plain.entry.rmse_px);
  for (size_t i = 0; i < tracks.size(); ++i) {
    const ThrowFit& f = r.throws[i];
    EXPECT_NEAR(f.hook_px[0], hooks[i][0], 1.0) << f.name;
    EXPECT_NEAR(f.hook_px[1], hooks[i][1], 1.0) << f.name;
    for (int k = 0; k < f.measured_bounces; ++k)
      EXPECT_NEAR(f.params[6 + k], 0.88, 0.02) << f.name << " e" << k;
  }
  options.hook_tau_ms = 0;
  EXPECT_THROW(Calibrate(s, tracks, names, options), Error);
}

// A camera whose principal point is off the image centre, with tangential distortion: the fit
// with --fit-principal-point recovers it (without, the pitch and focal length absorb part of it
// and the residual stays larger).
TEST(Calibrate, RecoversThePrincipalPointFromNoisySyntheticThrows) {
  const scene::SceneModel s = DefaultScene();
  const ModelConstants c = ConstantsFromScene(s);
  auto truth_cam = CameraParamsFromScene(s.camera);
  truth_cam[6] = 252;
  truth_cam[7] = -0.12;
  truth_cam[9] = 0.004;    // p1
  truth_cam[10] = -0.003;  // p2
  truth_cam[11] = 157.0;   // cx, 5.5 px right of the centre
  truth_cam[12] = 115.0;   // cy, 4.5 px up
  Rng rng(51);
  std::vector<Track> tracks;
  std::vector<std::string> names;
  for (int i = 0; i < 14; ++i) {
    std::array<double, kThrowParams> q{};
    q[0] = rng.Uniform(0.5, 0.6), q[1] = rng.Uniform(-0.1, 0.1), q[2] = rng.Uniform(1.0, 1.15);
    q[3] = rng.Uniform(-2.0, -1.5), q[4] = rng.Uniform(-0.05, 0.05), q[5] = rng.Uniform(-0.8, 0);
    for (int k = 0; k < kModelBounces; ++k) {
      q[6 + k] = rng.Uniform(0.75, 0.95);
      q[6 + kModelBounces + k] = rng.Uniform(0.05, 0.2);
    }
    tracks.push_back(AnalyticTrack(q, truth_cam, c, 0.9, 0.3, rng));
    names.push_back("synthetic_" + std::to_string(i));
  }
  CalibrationOptions options;
  options.quiet = true;
  const CalibrationResult plain = Calibrate(s, tracks, names, options);
  options.fit_principal_point = true;
  const CalibrationResult r = Calibrate(s, tracks, names, options);
  ASSERT_EQ(r.fitted_throws, 14);
  EXPECT_LT(r.median_rmse_px, 0.47);
  EXPECT_LT(r.median_rmse_px, plain.median_rmse_px);
  EXPECT_NEAR(r.camera_fitted[11], truth_cam[11], 1.5);
  // cy trades off with the pitch (both move the image vertically), only the lens and the
  // table's perspective separate them
  EXPECT_NEAR(r.camera_fitted[12], truth_cam[12], 4.0);
  EXPECT_LT(std::abs(r.camera_fitted[12] - truth_cam[12]),
            std::abs(plain.camera_fitted[12] - truth_cam[12]));
  EXPECT_NEAR(r.camera_fitted[6], 252, 252 * 0.02);
  EXPECT_NEAR(r.camera_fitted[7], truth_cam[7], 0.04);
  // without the flag they are held at the scene's
  EXPECT_EQ(plain.camera_fitted[11], s.camera.cx_px);
  EXPECT_EQ(plain.camera_fitted[10], s.camera.distortion[3]);
}

TEST(TrackerBias, CubicBSplinesReproduceAffineFieldsAndRoundTripThroughJson) {
  TrackerBiasField f({10, 290, 30, 140}, 5, 3);
  ASSERT_EQ(f.Size(), 2 * 8 * 6);
  // uniform B-splines reproduce affine functions from coefficients affine in the node index
  const int nu = f.cells_u() + 3, n = f.BasisSize();
  const double hu = 280.0 / 5, hv = 110.0 / 3;
  Eigen::VectorXd c(f.Size());
  for (int j = 0; j < f.cells_v() + 3; ++j) {
    for (int i = 0; i < nu; ++i) {
      const double u = 10 + (i - 1) * hu, v = 30 + (j - 1) * hv;  // node i's centre
      c[j * nu + i] = 0.5 + 0.01 * u - 0.02 * v;
      c[n + j * nu + i] = -1 + 0.03 * v;
    }
  }
  f.set_coefficients(c);
  for (const auto& [u, v] : {std::pair{10.0, 30.0}, std::pair{150.3, 77.7}, std::pair{290.0, 140.0},
                             std::pair{61.0, 139.0}}) {
    Eigen::Matrix2d J;
    const Eigen::Vector2d b = f.At(u, v, &J);
    EXPECT_NEAR(b.x(), 0.5 + 0.01 * u - 0.02 * v, 1e-9) << u << " " << v;
    EXPECT_NEAR(b.y(), -1 + 0.03 * v, 1e-9) << u << " " << v;
    EXPECT_NEAR(J(0, 0), 0.01, 1e-9);
    EXPECT_NEAR(J(0, 1), -0.02, 1e-9);
    EXPECT_NEAR(J(1, 1), 0.03, 1e-9);
  }
  // flat outside the box
  EXPECT_NEAR(f.At(0, 150).x(), f.At(10, 140).x(), 1e-12);
  // second differences vanish on affine coefficients
  EXPECT_LT((f.SecondDifferences() * c).cwiseAbs().maxCoeff(), 1e-9);
  // the file round trip
  Rng rng(3);
  for (int k = 0; k < c.size(); ++k) c[k] = rng.Normal();
  f.set_coefficients(c);
  const TrackerBiasField g =
      TrackerBiasField::FromJson(nlohmann::json::parse(f.ToJson().dump()), "f");
  EXPECT_EQ(g.box_px(), f.box_px());
  EXPECT_EQ(g.coefficients(), f.coefficients());
  // bad files name the JSON path
  nlohmann::json bad = nlohmann::json::parse(f.ToJson().dump());
  bad["coefficients_v_px"].erase(0);
  try {
    TrackerBiasField::FromJson(bad, "bias.json");
    FAIL() << "no error for a short coefficient list";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bias.json: /coefficients_v_px"), std::string::npos)
        << e.what();
  }
  bad = nlohmann::json::parse(f.ToJson().dump());
  bad["box_px"] = {10, 5, 0, 1};
  EXPECT_THROW(TrackerBiasField::FromJson(bad, "bias.json"), Error);
}

// The fit's bias fields (the mode-free basis times any parameters) have nothing of a camera
// mode over the points they were made for, while the grid itself can make every mode.
TEST(TrackerBias, ModeFreeFieldsAreOrthogonalToTheCameraModesOverThePoints) {
  Rng rng(5);
  std::vector<Eigen::Vector2d> points;
  for (int i = 0; i < 800; ++i) points.emplace_back(rng.Uniform(12, 290), rng.Uniform(30, 140));
  TrackerBiasField f({12, 290, 30, 140}, 8, 4);
  const CameraModes modes;
  const Eigen::MatrixXd N = ModeFreeBasis(f, modes, points);
  ASSERT_EQ(N.rows(), f.Size());
  ASSERT_EQ(N.cols(), f.Size() - modes.Count());
  EXPECT_LT((N.transpose() * N - Eigen::MatrixXd::Identity(N.cols(), N.cols())).norm(), 1e-9);
  Eigen::VectorXd phi(N.cols());
  for (int k = 0; k < phi.size(); ++k) phi[k] = rng.Normal();
  f.set_coefficients(N * phi);
  Eigen::VectorXd dot = Eigen::VectorXd::Zero(modes.Count());
  double squares = 0;
  for (const Eigen::Vector2d& p : points) {
    const Eigen::Vector2d b = f.At(p.x(), p.y());
    dot += modes.At(p.x(), p.y()).transpose() * b;
    squares += b.squaredNorm();
  }
  EXPECT_GT(squares / points.size(), 0.1);  // a field of ~1 px
  EXPECT_LT(dot.cwiseAbs().maxCoeff(), 1e-8 * points.size());
}

// A smooth bias field with nothing of a camera change in it (camera modes removed over the
// throws' points by least squares, here, independently of the fit): the value the recorded
// tracker adds to the ball's projected centre. Two bumps of 1.6 and 1.2 px.
struct PlantedBias {
  CameraModes modes;
  Eigen::VectorXd alpha;
  static Eigen::Vector2d Bumps(double u, double v) {
    const double a = std::exp(-0.5 * (std::pow((u - 170) / 30, 2) + std::pow((v - 90) / 35, 2)));
    const double b = std::exp(-0.5 * (std::pow((u - 90) / 35, 2) + std::pow((v - 110) / 30, 2)));
    return {1.6 * a - 0.8 * b, -1.2 * b + 0.6 * a};
  }
  Eigen::Vector2d At(double u, double v) const { return Bumps(u, v) - modes.At(u, v) * alpha; }
  PlantedBias(const CameraModes& m, const std::vector<Eigen::Vector2d>& points) : modes(m) {
    Eigen::MatrixXd A(2 * points.size(), m.Count());
    Eigen::VectorXd y(2 * points.size());
    for (size_t i = 0; i < points.size(); ++i) {
      A.middleRows(2 * i, 2) = m.At(points[i].x(), points[i].y());
      y.segment<2>(2 * i) = Bumps(points[i].x(), points[i].y());
    }
    alpha = A.colPivHouseholderQr().solve(y);
  }
  // The camera modes a fit through `cam` removes from its field.
  static CameraModes ModesOf(const scene::CameraModel& cam) {
    CameraModes m;
    m.cx_px = cam.cx_px, m.cy_px = cam.cy_px;
    m.fx_px = cam.fx_px, m.fy_px = cam.fy_px;
    return m;
  }
  // `t` as the biased tracker sees it: the field plus `noise_px` Gaussian noise per axis; adds
  // the field's squares and point count to `squares` and `count` when given.
  Track AddTo(Track t, double noise_px, Rng& rng, double* squares = nullptr,
              int* count = nullptr) const {
    for (TrackPoint& p : t) {
      const Eigen::Vector2d b = At(p.u_px, p.v_px);
      if (squares) *squares += b.squaredNorm(), ++*count;
      p.u_px += b.x() + noise_px * rng.Normal();
      p.v_px += b.y() + noise_px * rng.Normal();
    }
    return t;
  }
  // RMS over the points 12 px inside the image of `fitted` - this field, or (null) of this field.
  double RmsInside(const std::vector<Eigen::Vector2d>& points,
                   const TrackerBiasField* fitted = nullptr) const {
    double squares = 0;
    int n = 0;
    for (const Eigen::Vector2d& p : points) {
      if (p.x() < 12 || p.x() > 291 || p.y() < 12 || p.y() > 227) continue;
      const Eigen::Vector2d b = At(p.x(), p.y());
      squares += (fitted ? Eigen::Vector2d(fitted->At(p.x(), p.y()) - b) : b).squaredNorm();
      ++n;
    }
    return std::sqrt(squares / n);
  }
};

// Throws through a camera off the scene's, seen by a tracker with a static bias field, 0.3 px
// noise: --fit-tracker-bias recovers the field, and the camera as well as the fit of the same
// throws seen without the field; without the term the field stays in the residual. The null
// case: no field planted, the fitted field is ~0 and the camera that of the plain fit.
TEST(Calibrate, RecoversAStaticTrackerBiasFieldAndKeepsTheCamera) {
  const scene::SceneModel s = DefaultScene();
  const ModelConstants c = ConstantsFromScene(s);
  auto truth_cam = CameraParamsFromScene(s.camera);
  truth_cam[2] += 0.02;
  truth_cam[4] += 1.0 * kDeg;
  truth_cam[5] = 0.8 * kDeg;
  truth_cam[6] = 252;
  truth_cam[7] = -0.12;
  Rng rng(61);
  std::vector<std::array<double, kThrowParams>> truths;
  std::vector<std::string> names;
  std::vector<Eigen::Vector2d> points;
  for (int i = 0; i < 14; ++i) {
    truths.push_back(RandomThrow(rng));
    names.push_back("biased_" + std::to_string(i));
    const Track t = AnalyticTrack(truths.back(), truth_cam, c, 0.9, 0, rng);
    for (const TrackPoint& p : t) points.emplace_back(p.u_px, p.v_px);
  }
  // the fit's modes: the scene camera's frame
  const PlantedBias planted(PlantedBias::ModesOf(s.camera), points);
  std::vector<Track> clean, biased;
  double planted_squares = 0;
  int planted_points = 0;
  for (const auto& q : truths) {
    clean.push_back(AnalyticTrack(q, truth_cam, c, 0.9, 0.3, rng));
    biased.push_back(planted.AddTo(AnalyticTrack(q, truth_cam, c, 0.9, 0, rng), 0.3, rng,
                                   &planted_squares, &planted_points));
  }
  const double planted_rms = std::sqrt(planted_squares / planted_points);
  ASSERT_GT(planted_rms, 0.4);

  CalibrationOptions options;
  options.quiet = true;
  const CalibrationResult plain_clean = Calibrate(s, clean, names, options);
  const CalibrationResult plain_biased = Calibrate(s, biased, names, options);
  options.fit_tracker_bias = true;
  const CalibrationResult r = Calibrate(s, biased, names, options);
  const CalibrationResult null = Calibrate(s, clean, names, options);
  ASSERT_EQ(r.fitted_throws, 14);
  ASSERT_TRUE(r.tracker_bias.has_value());
  EXPECT_FALSE(plain_biased.tracker_bias.has_value());

  // the field, at the truth's image points
  const double error_rms = planted.RmsInside(points, &*r.tracker_bias);
  std::fprintf(
      stderr,
      "planted field RMS %.3f px, fitted %.3f px, error %.3f px; fx %.2f (plain fit of the "
      "biased throws %.2f, of clean throws %.2f, truth 252)\n",
      planted_rms, r.tracker_bias_at_points.rms_px, error_rms, r.camera_fitted[6],
      plain_biased.camera_fitted[6], plain_clean.camera_fitted[6]);
  EXPECT_LT(error_rms, planted_rms / 3) << "planted RMS " << planted_rms;
  EXPECT_NEAR(r.tracker_bias_at_points.rms_px, planted_rms, 0.25 * planted_rms);
  // the residual is the noise's with the term (0.42 px), larger without
  EXPECT_LT(r.median_rmse_px, 0.47);
  EXPECT_GT(plain_biased.median_rmse_px, r.median_rmse_px);
  // the camera. Unmodelled, the field pulls the focal length 9 % low; with the term the camera
  // is recovered within the plain recovery test's tolerances, except the focal length: within 4 %
  // (0.6 % from clean throws) — the field and the trade of focal length against the throws'
  // depth are not fully separable (docs/calibration.md)
  auto camera_near = [](const CalibrationResult& a, const std::array<double, kCameraParams>& b,
                        double fx_frac, double eye_m, double deg, const char* what) {
    EXPECT_NEAR(a.camera_fitted[6], b[6], fx_frac * b[6]) << what;
    EXPECT_NEAR(a.camera_fitted[2], b[2], eye_m) << what;
    EXPECT_NEAR(a.camera_fitted[4], b[4], deg * kDeg) << what;
    EXPECT_NEAR(a.camera_fitted[5], b[5], deg * kDeg) << what;
    EXPECT_NEAR(a.camera_fitted[7], b[7], 0.04) << what;
  };
  camera_near(plain_clean, truth_cam, 0.02, 0.01, 0.3, "plain fit of clean throws vs truth");
  camera_near(r, truth_cam, 0.04, 0.01, 0.3, "bias fit vs truth");
  EXPECT_LT(std::abs(r.camera_fitted[6] - 252),
            0.5 * std::abs(plain_biased.camera_fitted[6] - 252));
  // null case: nothing planted, nothing fitted, the camera that of the plain fit
  ASSERT_TRUE(null.tracker_bias.has_value());
  EXPECT_LT(null.tracker_bias_at_points.rms_px, 0.1);
  camera_near(null, plain_clean.camera_fitted, 0.01, 0.003, 0.1, "null bias fit vs plain fit");
  EXPECT_NEAR(null.median_rmse_px, plain_clean.median_rmse_px, 0.02);

  // fitting a field and holding one are exclusive
  options.held_tracker_bias = r.tracker_bias;
  EXPECT_THROW(Calibrate(s, biased, names, options), Error);
}

// With the camera held (--fixed-camera, the scene's camera is the truth's), --fit-tracker-bias
// still fits the field, through the held camera: the planted field is recovered and the camera
// is left exactly as the scene has it.
TEST(Calibrate, FitsTheTrackerBiasFieldThroughAHeldCamera) {
  const scene::SceneModel s = DefaultScene();
  const ModelConstants c = ConstantsFromScene(s);
  const auto cam = CameraParamsFromScene(s.camera);
  Rng rng(67);
  std::vector<std::array<double, kThrowParams>> truths;
  std::vector<std::string> names;
  std::vector<Eigen::Vector2d> points;
  for (int i = 0; i < 12; ++i) {
    truths.push_back(RandomThrow(rng));
    names.push_back("held_" + std::to_string(i));
    for (const TrackPoint& p : AnalyticTrack(truths.back(), cam, c, 0.9, 0, rng))
      points.emplace_back(p.u_px, p.v_px);
  }
  const PlantedBias planted(PlantedBias::ModesOf(s.camera), points);
  std::vector<Track> biased;
  for (const auto& q : truths)
    biased.push_back(planted.AddTo(AnalyticTrack(q, cam, c, 0.9, 0, rng), 0.3, rng));
  CalibrationOptions options;
  options.quiet = true;
  options.fit_camera = false;
  const CalibrationResult plain = Calibrate(s, biased, names, options);
  options.fit_tracker_bias = true;
  const CalibrationResult r = Calibrate(s, biased, names, options);
  ASSERT_TRUE(r.tracker_bias.has_value());
  const double planted_rms = planted.RmsInside(points);
  ASSERT_GT(planted_rms, 0.4);
  EXPECT_LT(planted.RmsInside(points, &*r.tracker_bias), planted_rms / 3)
      << "planted RMS " << planted_rms;
  EXPECT_LT(r.median_rmse_px, 0.47);
  EXPECT_GT(plain.median_rmse_px, r.median_rmse_px + 0.1);
  for (int k = 0; k < kCameraParams; ++k) EXPECT_EQ(r.camera_fitted[k], cam[k]) << "camera " << k;
}

// --focal-bounds: throws seen with a focal length of 252 px, fitted from the scene's 240 px
// with fx bounded to [200, 246] px: the fit ends on the upper bound, not at the truth.
TEST(Calibrate, FocalBoundsHoldTheJointFit) {
  const scene::SceneModel s = DefaultScene();
  const ModelConstants c = ConstantsFromScene(s);
  auto truth_cam = CameraParamsFromScene(s.camera);
  truth_cam[6] = 252;
  Rng rng(71);
  std::vector<Track> tracks;
  std::vector<std::string> names;
  for (int i = 0; i < 6; ++i) {
    tracks.push_back(AnalyticTrack(RandomThrow(rng), truth_cam, c, 0.9, 0.3, rng));
    names.push_back("bounded_" + std::to_string(i));
  }
  CalibrationOptions options;
  options.quiet = true;
  options.focal_min_px = 200;
  options.focal_max_px = 246;
  const CalibrationResult r = Calibrate(s, tracks, names, options);
  EXPECT_LE(r.camera_fitted[6], 246 + 1e-9);
  EXPECT_GT(r.camera_fitted[6], 245);
  options.focal_min_px = 250;
  EXPECT_THROW(Calibrate(s, tracks, names, options), Error);
}

TEST(Calibrate, EntrySkipLeavesTheTrackersAcquisitionHookOut) {
  // the centre-of-mass tracker's first means lag a ball entering the view: the first 30 ms of
  // each track are dragged 8 px back along the motion; skipped, the fit is the noise-only one
  const scene::SceneModel s = DefaultScene();
  const ModelConstants c = ConstantsFromScene(s);
  const auto cam = CameraParamsFromScene(s.camera);
  Rng rng(21);
  std::vector<Track> tracks;
  std::vector<std::string> names;
  std::vector<std::array<double, kThrowParams>> truths;
  for (int i = 0; i < 6; ++i) {
    std::array<double, kThrowParams> q{};
    q[0] = rng.Uniform(0.5, 0.6), q[1] = rng.Uniform(-0.05, 0.05), q[2] = rng.Uniform(1.0, 1.12);
    q[3] = rng.Uniform(-2.0, -1.5), q[4] = 0, q[5] = rng.Uniform(-0.8, 0);
    for (int k = 0; k < kModelBounces; ++k) q[6 + k] = 0.9, q[6 + kModelBounces + k] = 0.15;
    Track t = AnalyticTrack(q, cam, c, 0.9, 0.2, rng);
    size_t first = 0;
    while (first < t.size() && t[first].u_px > 303 - 12.5) ++first;
    for (size_t j = first; j < t.size() && t[j].t_us - t[first].t_us < 30'000; ++j)
      t[j].u_px += 8 * (1 - (t[j].t_us - t[first].t_us) / 30'000.0);
    truths.push_back(q);
    tracks.push_back(t);
    names.push_back("hooked_" + std::to_string(i));
  }
  CalibrationOptions options;
  options.quiet = true;
  options.fit_camera = false;
  const CalibrationResult with_hook = Calibrate(s, tracks, names, options);
  options.entry_skip_ms = 30;
  const CalibrationResult skipped = Calibrate(s, tracks, names, options);
  // the hook dominates the residual where it is fitted, and is gone when skipped
  EXPECT_GT(with_hook.entry.share, 0.5);
  EXPECT_GT(with_hook.entry.rmse_px, 1.0);  // 5x the noise
  EXPECT_NEAR(skipped.near_bounce.share + skipped.entry.share + skipped.flight.share, 1.0, 1e-9);
  EXPECT_LT(skipped.median_rmse_px, 0.35);
  EXPECT_LT(skipped.median_rmse_px, with_hook.median_rmse_px);
  for (const ThrowFit& f : skipped.throws)
    for (int k = 0; k < f.measured_bounces; ++k)
      EXPECT_NEAR(f.params[6 + k], 0.9, 0.02) << f.name << " e" << k;
  options.entry_skip_ms = -1;
  EXPECT_THROW(Calibrate(s, tracks, names, options), Error);
}

// A scene with per-bounce coefficients, simulated by Bullet and fitted with the analytic model
// through the scene's camera: the model is the simulator's physics.
TEST(Calibrate, FitsABulletThrowOfAScene) {
  std::string text = ReadFile(testing::SourceDir() / "scenes" / "icub_table.json");
  const std::string anchor = "\"min_bounces\"";
  text.insert(
      text.find(anchor),
      "\"bounce_restitution\": {\"mean\": 0.86, \"std\": 0, \"min\": 0.86, \"max\": 0.86},\n"
      "\"bounce_tangential_loss\": {\"mean\": 0.12, \"std\": 0, \"min\": 0.12, \"max\": "
      "0.12},\n");
  const scene::SceneModel s = scene::ParseScene(text, "test scene");
  ASSERT_TRUE(s.throw_distribution.has_bounce_restitution);
  std::vector<Track> tracks;
  std::vector<std::string> names;
  for (int i = 0; i < 3; ++i) {
    const sim::Trajectory t = sim::SimulateTrajectory(s, 5, i);
    Track track;
    for (const scene::BallState& row : t.result.truth.rows)
      if (row.in_view && row.t_us % 4000 == 0) track.push_back({row.t_us, row.u_px, row.v_px});
    tracks.push_back(track);
    names.push_back("bullet_" + std::to_string(i));
  }
  CalibrationOptions options;
  options.quiet = true;
  options.fit_camera = false;
  const CalibrationResult r = Calibrate(s, tracks, names, options);
  for (const ThrowFit& f : r.throws) {
    EXPECT_LT(f.rmse_px, 0.3) << f.name;
    ASSERT_GE(f.measured_bounces, 1) << f.name;
    for (int k = 0; k < f.measured_bounces; ++k) {
      EXPECT_NEAR(f.params[6 + k], 0.86, 0.015) << f.name << " e" << k;
      EXPECT_NEAR(f.params[6 + kModelBounces + k], 0.12, 0.015) << f.name << " loss" << k;
    }
  }
}

TEST(Calibrate, WrittenSceneLoadsAndSamplesTheFittedDistribution) {
  const std::filesystem::path in = testing::SourceDir() / "scenes" / "icub_table.json";
  const scene::SceneModel s = scene::LoadScene(in);
  CalibrationResult r;
  r.constants = ConstantsFromScene(s);
  r.camera_initial = r.camera_fitted = CameraParamsFromScene(s.camera);
  r.camera_fitted[2] += 0.01;
  r.camera_fitted[5] = 1.0 * kDeg;
  r.camera_fitted[6] = 245;
  r.camera_fitted[7] = -0.1;
  FittedDistributions d;
  d.throws = 10;
  d.restitution = {0.88, 0.04, 0.75, 0.99, 20};
  d.tangential_loss = {0.1, 0.05, -0.05, 0.3, 20};
  d.start_x_m = 0.65;
  for (int a = 0; a < 3; ++a) {
    d.start_position_m[a] = {a == 2 ? 1.1 : 0.0, 0.01, 0, 0, 10};
    d.start_velocity_mps[a] = {a == 0 ? -1.8 : 0.0, 0.1, 0, 0, 10};
  }
  d.min_bounces = 1;
  d.max_bounces = 3;
  const std::string text = CalibratedSceneJson(ReadFile(in), in.string(), r, d, "cal");
  const scene::SceneModel cal = scene::ParseScene(text, "calibrated");
  EXPECT_EQ(cal.name, "cal");
  EXPECT_NEAR(cal.camera.fx_px, 245, 1e-9);
  EXPECT_NEAR(cal.camera.distortion[0], -0.1, 1e-9);
  EXPECT_NEAR(cal.camera.roll_rad, 1.0 * kDeg, 1e-6);
  EXPECT_NEAR(cal.camera.T_world_camera.translation().z(), r.camera_fitted[2], 1e-5);
  EXPECT_EQ(cal.throw_distribution.min_bounces, 1);
  ASSERT_TRUE(cal.throw_distribution.has_bounce_restitution);
  ASSERT_TRUE(cal.throw_distribution.has_bounce_tangential_loss);
  EXPECT_NEAR(cal.throw_distribution.velocity_mps.min.x(), -1.8 - std::sqrt(3.0) * 0.1, 1e-4);
  // the simulator's draws follow the truncated normal
  std::vector<double> e;
  for (uint64_t i = 0; i < 2000; ++i) {
    Rng rng(DeriveSeed(3, i));
    const sim::ThrowState t = sim::DrawThrow(cal, rng);
    ASSERT_EQ(t[0].bounce_restitution.size(), static_cast<size_t>(sim::kDrawnBounces));
    ASSERT_EQ(t[0].bounce_tangential_loss.size(), static_cast<size_t>(sim::kDrawnBounces));
    for (double x : t[0].bounce_restitution) {
      ASSERT_GE(x, 0.75);
      ASSERT_LE(x, 0.99);
      e.push_back(x);
    }
  }
  const SampleStats st = Describe(e);
  // truncation at (-3.25, +2.75) sigma moves the mean by < 0.01 sigma
  EXPECT_NEAR(st.mean, 0.88, 0.003);
  EXPECT_NEAR(st.stddev, 0.04, 0.003);
  // same seed, same draws; old scenes draw no coefficients
  Rng a(11), b(11), c(11);
  EXPECT_EQ(sim::DrawThrow(cal, a)[0].bounce_restitution,
            sim::DrawThrow(cal, b)[0].bounce_restitution);
  EXPECT_TRUE(sim::DrawThrow(s, c)[0].bounce_restitution.empty());
}

TEST(Calibrate, BadInputsNameTheFileAndLine) {
  try {
    ReadRecordedTrajectories("/nonexistent/recorded");
    FAIL() << "no error for a missing folder";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/recorded"), std::string::npos) << e.what();
  }
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "evtraj_calib_test";
  std::filesystem::create_directories(dir);
  {
    std::ofstream f(dir / "real_traj_00001.txt");
    f << "0.001 , 10 , 20 , 0 , 0 , 0\n0.002 , 11 , oops , 0 , 0 , 0\n";
  }
  try {
    ReadRecordedTrajectories(dir);
    FAIL() << "no error for a malformed file";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("real_traj_00001.txt:2"), std::string::npos) << m;
  }
  {
    std::ofstream f(dir / "list.txt");
    f << "# held out\nreal_traj_00001.txt\nreal traj 2\n";
  }
  try {
    ReadNameList(dir / "list.txt");
    FAIL() << "no error for a bad list line";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("list.txt:3"), std::string::npos) << e.what();
  }
  // a bad per-bounce distribution names its JSON path
  std::string text = ReadFile(testing::SourceDir() / "scenes" / "icub_table.json");
  text.insert(text.find("\"min_bounces\""),
              "\"bounce_restitution\": {\"mean\": 0.5, \"std\": 0.1, \"min\": 0.6, \"max\": 0.9},");
  try {
    scene::ParseScene(text, "bad.json");
    FAIL() << "no error for mean outside [min, max]";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.json: /throw_distribution/bounce_restitution/mean"),
              std::string::npos)
        << e.what();
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace evtraj::calib

// LoadScene / ParseScene: scenes/*.json to SceneModel, validating every field (scenes/README.md
// documents them).
#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>
#include <numbers>

#include "evtraj/core/util/atomic_file.h"
#include "evtraj/core/util/error.h"
#include "evtraj/core/util/hash.h"
#include "evtraj/scene/camera.h"
#include "evtraj/scene/scene.h"
#include "json_fields.h"

namespace evtraj::scene {

namespace {
using detail::AnyFinite;
using detail::AtLeast;
using detail::Between;
using detail::Fields;
using detail::Positive;
using detail::Vector3;

// Bullet clamps combined friction at 10; larger values mean nothing.
constexpr double kMaxFriction = 10.0;

Appearance ReadAppearance(Fields f) {
  Appearance a;
  a.albedo = f.Number("albedo", Between(0, 1), "linear albedo");
  a.checker_size_m =
      f.Number("checker_size_m", AtLeast(0), "checker square size, metres, 0 = none");
  a.checker_contrast = f.Number("checker_contrast", Between(0, 1), "dark-square albedo / albedo");
  f.Finish();
  return a;
}

CameraModel ReadCamera(Fields f) {
  CameraModel c;
  c.width_px = static_cast<int>(f.Integer("width_px", 1, 16384, "image width, pixels"));
  c.height_px = static_cast<int>(f.Integer("height_px", 1, 16384, "image height, pixels"));
  c.fx_px = f.Number("fx_px", Positive(), "focal length along x, pixels");
  c.fy_px = f.Number("fy_px", Positive(), "focal length along y, pixels");
  c.cx_px = f.Number("cx_px", AnyFinite(), "principal point x, pixels");
  c.cy_px = f.Number("cy_px", AnyFinite(), "principal point y, pixels");
  if (f.Has("distortion")) {
    const auto d = f.Numbers("distortion", 5, AnyFinite(), "k1, k2, p1, p2, k3");
    for (size_t i = 0; i < 5; ++i) c.distortion[i] = d[i];
  }
  const Eigen::Vector3d eye = Vector3(f, "eye_m", AnyFinite(), "camera centre, world, metres");
  const Eigen::Vector3d target =
      Vector3(f, "target_m", AnyFinite(), "point on the optical axis, world, metres");
  EVTRAJ_CHECK((target - eye).norm() > 1e-6, f.source(), ": ", f.PathOf("target_m"),
               ": equals eye_m; expected a point the camera looks at, away from the eye");
  if (f.Has("roll_deg")) {
    c.roll_rad = f.Number("roll_deg", Between(-180, 180),
                          "rotation about the optical axis, degrees (optional, default 0)") *
                 std::numbers::pi / 180.0;
  }
  c.T_world_camera = LookAt(eye, target, c.roll_rad);
  f.Finish();
  return c;
}

Table ReadTable(Fields f) {
  Table t;
  t.size_m = Vector3(f, "size_m", Positive(), "box extents x, y, z, metres");
  t.top_center_m = Vector3(f, "top_center_m", AnyFinite(), "centre of the top face, metres");
  EVTRAJ_CHECK(t.top_center_m.z() - t.size_m.z() >= -1e-9, f.source(), ": ", f.PathOf("size_m"),
               "/2: found height ", t.size_m.z(), " m with the top at z = ", t.top_center_m.z(),
               " m, expected the box to stand on the floor or above it");
  t.restitution = f.Number("restitution", Between(0, 1), "coefficient of restitution");
  t.friction = f.Number("friction", Between(0, kMaxFriction), "Coulomb friction coefficient");
  t.appearance = ReadAppearance(f.Object("appearance"));
  f.Finish();
  return t;
}

Floor ReadFloor(Fields f) {
  Floor fl;
  fl.restitution = f.Number("restitution", Between(0, 1), "coefficient of restitution");
  fl.friction = f.Number("friction", Between(0, kMaxFriction), "Coulomb friction coefficient");
  fl.appearance = ReadAppearance(f.Object("appearance"));
  f.Finish();
  return fl;
}

Ball ReadBall(Fields f) {
  Ball b;
  b.radius_m = f.Number("radius_m", {0, 1, true, false}, "ball radius, metres");
  b.mass_kg = f.Number("mass_kg", {0, 100, true, false}, "ball mass, kilograms");
  b.restitution = f.Number("restitution", Between(0, 1), "coefficient of restitution");
  b.friction = f.Number("friction", Between(0, kMaxFriction), "Coulomb friction coefficient");
  b.rolling_friction =
      f.Number("rolling_friction", Between(0, kMaxFriction), "rolling friction coefficient");
  b.spinning_friction =
      f.Number("spinning_friction", Between(0, kMaxFriction), "spinning friction coefficient");
  b.appearance = ReadAppearance(f.Object("appearance"));
  f.Finish();
  return b;
}

Lighting ReadLighting(Fields f) {
  Lighting l;
  l.ambient = f.Number("ambient", Between(0, 1), "ambient light fraction");
  l.directional_intensity =
      f.Number("directional_intensity", AtLeast(0), "directional light intensity");
  l.direction = Vector3(f, "direction", AnyFinite(), "direction the light travels, world");
  EVTRAJ_CHECK(l.direction.norm() > 1e-9, f.source(), ": ", f.PathOf("direction"),
               ": found a zero vector, expected a non-zero direction");
  l.exposure = f.Number("exposure", Positive(), "luminance per unit of shaded albedo");
  f.Finish();
  return l;
}

Range3 ReadRange(Fields f, const std::string& what) {
  Range3 r;
  r.min = Vector3(f, "min", AnyFinite(), "lower bound of " + what);
  r.max = Vector3(f, "max", AnyFinite(), "upper bound of " + what);
  for (int i = 0; i < 3; ++i) {
    EVTRAJ_CHECK(r.min[i] <= r.max[i], f.source(), ": ", f.PathOf("min"), "/", i, ": found ",
                 r.min[i], " > max ", r.max[i], ", expected min <= max");
  }
  f.Finish();
  return r;
}

// {"mean", "std", "min", "max"} within [lo, hi], min <= mean <= max.
TruncatedNormal ReadTruncatedNormal(Fields f, double lo, double hi, const std::string& what) {
  TruncatedNormal d;
  d.mean = f.Number("mean", Between(lo, hi), "mean of " + what);
  d.stddev = f.Number("std", Between(0, hi - lo), "standard deviation of " + what);
  d.min = f.Number("min", Between(lo, hi), "lower truncation bound of " + what);
  d.max = f.Number("max", Between(lo, hi), "upper truncation bound of " + what);
  EVTRAJ_CHECK(d.min <= d.mean && d.mean <= d.max, f.source(), ": ", f.PathOf("mean"), ": found ",
               d.mean, " outside [min, max] = [", d.min, ", ", d.max,
               "], expected min <= mean <= max");
  f.Finish();
  return d;
}

// Per bounce index: mean and sample standard deviation of the values the throws list for it.
void BounceMoments(const std::vector<FittedThrow>& throws, std::vector<double> FittedThrow::*values,
                   std::vector<double>* mean, std::vector<double>* stddev) {
  for (size_t k = 0;; ++k) {
    double sum = 0, squares = 0;
    int n = 0;
    for (const FittedThrow& t : throws) {
      if ((t.*values).size() <= k) continue;
      sum += (t.*values)[k];
      ++n;
    }
    if (n == 0) return;
    const double m = sum / n;
    for (const FittedThrow& t : throws)
      if ((t.*values).size() > k) squares += ((t.*values)[k] - m) * ((t.*values)[k] - m);
    mean->push_back(m);
    stddev->push_back(n > 1 ? std::sqrt(squares / (n - 1)) : 0.0);
  }
}

FittedThrows ReadFittedThrows(Fields f) {
  FittedThrows d;
  d.kernel_scale =
      f.Number("kernel_scale", Between(0, 10),
               "kernel width of the smoothed bootstrap, in units of the fitted spread");
  for (Fields& t : f.Objects("throws", 1)) {
    FittedThrow x;
    x.position_m = Vector3(t, "position_m", AnyFinite(), "fitted start position, metres");
    x.velocity_mps = Vector3(t, "velocity_mps", AnyFinite(), "fitted start velocity, m/s");
    x.restitution =
        t.NumberArray("restitution", 1000, Between(0, 1), "fitted restitution of each bounce");
    x.tangential_loss = t.NumberArray("tangential_loss", 1000, Between(-1, 1),
                                      "fitted tangential loss of each bounce");
    t.Finish();
    d.throws.push_back(std::move(x));
  }
  f.Finish();
  // the state's mean and a square root of its covariance (eigen-decomposition: the covariance
  // may be singular, e.g. every throw starts at the same x)
  const auto n = static_cast<double>(d.throws.size());
  std::vector<Eigen::Matrix<double, 6, 1>> states;
  for (const FittedThrow& t : d.throws) {
    Eigen::Matrix<double, 6, 1> s;
    s << t.position_m, t.velocity_mps;
    states.push_back(s);
    d.state_mean += s / n;
  }
  Eigen::Matrix<double, 6, 6> cov = Eigen::Matrix<double, 6, 6>::Zero();
  for (const auto& s : states) cov += (s - d.state_mean) * (s - d.state_mean).transpose();
  if (states.size() > 1) cov /= n - 1;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(cov);
  d.state_sqrt_cov = eig.eigenvectors() * eig.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal();
  BounceMoments(d.throws, &FittedThrow::restitution, &d.restitution_mean, &d.restitution_std);
  BounceMoments(d.throws, &FittedThrow::tangential_loss, &d.loss_mean, &d.loss_std);
  return d;
}

ThrowDistribution ReadThrow(Fields f) {
  ThrowDistribution t;
  t.position_m = ReadRange(f.Object("position_m"), "the start position, metres");
  t.velocity_mps = ReadRange(f.Object("velocity_mps"), "the start velocity, m/s");
  t.spin_radps = ReadRange(f.Object("spin_radps"), "the start angular velocity, rad/s");
  if (f.Has("bounce_restitution")) {
    t.has_bounce_restitution = true;
    t.bounce_restitution = ReadTruncatedNormal(f.Object("bounce_restitution"), 0, 1,
                                               "the ball-table restitution of each bounce");
  }
  if (f.Has("bounce_tangential_loss")) {
    t.has_bounce_tangential_loss = true;
    t.bounce_tangential_loss =
        ReadTruncatedNormal(f.Object("bounce_tangential_loss"), -1, 1,
                            "the fraction of horizontal velocity lost at each bounce");
  }
  if (f.Has("arc_acceleration_mps2")) {
    t.has_arc_acceleration = true;
    t.arc_acceleration_mps2 =
        ReadTruncatedNormal(f.Object("arc_acceleration_mps2"), -5, 5,
                            "the extra vertical acceleration of each arc of flight, m/s^2");
  }
  if (f.Has("release")) {
    t.has_release = true;
    Fields r = f.Object("release");
    auto& x = t.release;
    x.probability = r.Number("probability", Between(0, 1), "share of throws held before release");
    x.approach_ms =
        r.Number("approach_ms", Between(0, 1000), "time the hand brings the ball in, ms");
    x.approach_speed_fraction =
        r.Number("approach_speed_fraction", Between(0, 1),
                 "speed the ball comes in with, as a fraction of its launch speed");
    r.Number("approach_end_speed_fraction", Between(0, 1), &x.approach_end_speed_fraction);
    x.hold_min_ms = r.Number("hold_min_ms", Between(0.001, 10'000), "shortest hold, ms");
    x.hold_max_ms = r.Number("hold_max_ms", Between(0.001, 10'000), "longest hold, ms");
    EVTRAJ_CHECK(x.hold_min_ms <= x.hold_max_ms, r.source(), ": ", r.PathOf("hold_min_ms"),
                 ": found ", x.hold_min_ms, " > hold_max_ms ", x.hold_max_ms,
                 ", expected hold_min_ms <= hold_max_ms");
    r.Finish();
  }
  t.min_bounces =
      static_cast<int>(f.Integer("min_bounces", 0, 1000, "fewest accepted table bounces in view"));
  t.max_bounces = static_cast<int>(
      f.Integer("max_bounces", t.min_bounces, 1000, "most accepted table bounces, >= min_bounces"));
  t.max_attempts = static_cast<int>(
      f.Integer("max_attempts", 1, 1'000'000, "throws drawn per trajectory before giving up"));
  if (f.Has("fitted_throws")) {
    t.has_fitted_throws = true;
    t.fitted_throws = ReadFittedThrows(f.Object("fitted_throws"));
    // a throw's listed coefficients are truncated to the bounce distribution's bounds, which
    // also serves the bounces it does not list
    const auto& throws = t.fitted_throws.throws;
    for (size_t i = 0; i < throws.size(); ++i) {
      EVTRAJ_CHECK(throws[i].restitution.empty() || t.has_bounce_restitution, f.source(), ": ",
                   f.PathOf("fitted_throws"), "/throws/", i,
                   "/restitution: found a list without /throw_distribution/bounce_restitution; "
                   "expected bounce_restitution to be given too");
      EVTRAJ_CHECK(throws[i].tangential_loss.empty() || t.has_bounce_tangential_loss, f.source(),
                   ": ", f.PathOf("fitted_throws"), "/throws/", i,
                   "/tangential_loss: found a list without "
                   "/throw_distribution/bounce_tangential_loss; expected it to be given too");
    }
  }
  f.Finish();
  return t;
}

Physics ReadPhysics(Fields f) {
  Physics p;
  p.gravity_mps2 = f.Number("gravity_mps2", Between(0, 100), "gravity along -z, m/s^2");
  p.step_us = f.Integer("step_us", 1, 100'000, "fixed physics step, microseconds");
  p.substeps = static_cast<int>(f.Integer("substeps", 1, 1000, "Bullet substeps per step"));
  p.max_duration_us = f.Integer("max_duration_us", p.step_us, 3'600'000'000LL,
                                "time limit of a trajectory, microseconds, >= step_us");
  f.Finish();
  return p;
}
}  // namespace

SceneModel ParseScene(const std::string& json_text, const std::string& source) {
  const nlohmann::json root = detail::ParseJsonText(json_text, source);
  Fields f(root, "", source);
  SceneModel scene;
  scene.name = f.String("name", "scene name");
  scene.camera = ReadCamera(f.Object("camera"));
  scene.table = ReadTable(f.Object("table"));
  scene.floor = ReadFloor(f.Object("floor"));
  for (Fields& ball : f.Objects("balls", 1)) scene.balls.push_back(ReadBall(std::move(ball)));
  scene.lighting = ReadLighting(f.Object("lighting"));
  scene.throw_distribution = ReadThrow(f.Object("throw_distribution"));
  scene.physics = ReadPhysics(f.Object("physics"));
  f.Finish();
  EVTRAJ_CHECK(!scene.throw_distribution.has_bounce_restitution || scene.table.restitution > 0,
               source,
               ": /table/restitution: found 0 with /throw_distribution/bounce_restitution "
               "set; expected > 0 (the ball's restitution is set to e / table restitution)");
  // Canonical dump: sorted keys, no whitespace, so formatting does not change the hash.
  scene.content_hash = ContentHash(root.dump());
  return scene;
}

SceneModel LoadScene(const std::filesystem::path& path) {
  return ParseScene(ReadFile(path), path.string());
}

}  // namespace evtraj::scene

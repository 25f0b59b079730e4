// The parsed, immutable description of a scene (scenes/*.json): camera, table, floor, balls,
// lighting, throw distribution and physics settings. Like MuJoCo's mjModel it never changes
// once loaded; simulation state lives elsewhere.
//
// Frames: world is right-handed with z up, gravity along -z, the floor at z = 0. The camera frame
// is OpenCV's: x right, y down, z forward (optical axis). Poses are named T_a_b (b in a).
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "evtraj/core/events/event.h"

namespace evtraj::scene {

// Pinhole camera with optional Brown-Conrady distortion, at the sensor's resolution.
struct CameraModel {
  int width_px = kAtisWidthPx;
  int height_px = kAtisHeightPx;
  double fx_px = 0, fy_px = 0, cx_px = 0, cy_px = 0;
  // k1, k2, p1, p2, k3 (OpenCV order); all zero = no distortion.
  std::array<double, 5> distortion{0, 0, 0, 0, 0};
  // Camera pose in the world (camera-to-world transform).
  Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();
  // Rotation of the camera about its optical axis, radians (optional `roll_deg` in the file,
  // default 0; already applied to T_world_camera): the camera's x axis turns towards its y axis
  // (x' = cos r x + sin r y), so the image content turns counter-clockwise.
  double roll_rad = 0.0;
};

// Surface appearance for the renderers: linear albedo in [0, 1] and an optional checker pattern
// (checker_size_m > 0) alternating between albedo and albedo * checker_contrast.
struct Appearance {
  double albedo = 0.5;
  double checker_size_m = 0.0;
  double checker_contrast = 1.0;
};

struct Table {
  // Full extents of the box (x, y, z), metres; centre of the top face at `top_center_m`.
  Eigen::Vector3d size_m{1.2, 0.8, 0.75};
  Eigen::Vector3d top_center_m{0, 0, 0.75};
  double restitution = 0.8;
  double friction = 0.3;
  Appearance appearance;
};

struct Floor {
  double restitution = 0.5;
  double friction = 0.5;
  Appearance appearance;
};

struct Ball {
  double radius_m = 0.03;
  double mass_kg = 0.0027;
  double restitution = 0.9;
  double friction = 0.3;
  double rolling_friction = 0.0;
  double spinning_friction = 0.0;
  Appearance appearance;
};

// Lambertian lighting: ambient + one directional light (direction the light travels, world).
struct Lighting {
  double ambient = 0.3;
  double directional_intensity = 0.7;
  Eigen::Vector3d direction{0.3, 0.2, -1.0};
  // Scale from shaded albedo to linear luminance (arbitrary units, e.g. lux-like).
  double exposure = 100.0;
};

// Closed interval per component, uniform sampling.
struct Range3 {
  Eigen::Vector3d min = Eigen::Vector3d::Zero();
  Eigen::Vector3d max = Eigen::Vector3d::Zero();
};

// A normal distribution truncated to [min, max] (drawn by rejection, then clamped after 64
// rejections), for per-bounce contact coefficients.
struct TruncatedNormal {
  double mean = 0, stddev = 0, min = 0, max = 0;
};

// One fitted throw of a calibrated scene (`evtraj calibrate`): its start state, world frame, and
// the coefficients of the bounces measured in its recording (bounce 0 first; may be empty).
struct FittedThrow {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_mps = Eigen::Vector3d::Zero();
  std::vector<double> restitution;
  std::vector<double> tangential_loss;
};

// Optional `fitted_throws`: the joint distribution of the fitted throws, drawn by a smoothed
// bootstrap (sim/include/evtraj/sim/simulator.h, DrawThrow): pick one fitted throw, add a Gaussian
// kernel of kernel_scale times the fitted states' covariance, and shrink towards the mean by
// 1 / sqrt(1 + kernel_scale^2) so the variance stays the fitted one. Keeps the correlations of
// the fitted states (depth with depth velocity, height with vertical velocity, ...) that
// independent uniform ranges lose. Derived at load: the mean and a square root of the covariance
// of the 6 start-state components, and mean and standard deviation of each bounce's coefficients.
struct FittedThrows {
  double kernel_scale = 0.5;
  std::vector<FittedThrow> throws;
  Eigen::Matrix<double, 6, 1> state_mean = Eigen::Matrix<double, 6, 1>::Zero();
  // S with S S^T = covariance of (position, velocity) over the fitted throws.
  Eigen::Matrix<double, 6, 6> state_sqrt_cov = Eigen::Matrix<double, 6, 6>::Zero();
  // Per bounce index k: mean and standard deviation over the throws that measured it.
  std::vector<double> restitution_mean, restitution_std;
  std::vector<double> loss_mean, loss_std;
};

// Distribution of throws: initial position, linear velocity and angular velocity of each ball,
// and optionally (calibrated scenes) the contact coefficients of each table bounce.
struct ThrowDistribution {
  Range3 position_m;
  Range3 velocity_mps;
  Range3 spin_radps;
  // Optional `bounce_restitution`: the ball-table coefficient of restitution e of each table bounce
  // (the combined one: v_z out = -e v_z in), drawn independently per bounce of each throw. When set
  // it replaces the product table.restitution * ball.restitution. Off when has_ is false.
  bool has_bounce_restitution = false;
  TruncatedNormal bounce_restitution;
  // Optional `bounce_tangential_loss`: the fraction of the horizontal velocity lost at each table
  // bounce (v_xy out = (1 - loss) v_xy in), drawn independently per bounce of each throw. When set,
  // the ball-table contact has no Coulomb friction (so spin has no effect on the bounce).
  bool has_bounce_tangential_loss = false;
  TruncatedNormal bounce_tangential_loss;
  // Optional `arc_acceleration_mps2`: an extra vertical acceleration (world +z, m/s^2) of each arc
  // of flight, the first from the throw to the first table bounce and one after each bounce, drawn
  // independently per arc of each throw. The effective term for what makes the fall differ from
  // arc to arc in the recordings (the Magnus lift of the spin each bounce leaves the ball with, the
  // tracker bending an arc): the recorded arcs' image-plane gravity spreads about three times as
  // wide as a constant-gravity simulation's (docs/calibration.md, "Arc to arc"). Off when has_ is
  // false.
  bool has_arc_acceleration = false;
  TruncatedNormal arc_acceleration_mps2;
  // Optional `fitted_throws` (calibrated scenes): when set, the start position and velocity are
  // drawn from it instead of the uniform ranges, and each bounce's coefficients from the picked
  // throw's measured ones (the bounce distributions above give their truncation bounds; bounces
  // it did not measure borrow those of another fitted throw that did, else the truncated normal).
  bool has_fitted_throws = false;
  FittedThrows fitted_throws;
  // Optional `release`: how the recorded throws begin. The hand brings the ball in along its launch
  // direction, slowing down, and throws it, sometimes after holding it still: the recorded
  // tracker's points spread out over the first ~50 ms of most throws, and in ~10 % of them it
  // pauses for 50-500 ms (a still ball makes no events). Every throw first approaches its start
  // position for approach_ms, decelerating uniformly from approach_speed_fraction x its launch
  // speed to approach_end_speed_fraction x it (optional, default 0: to rest; the recorded hand
  // lets go of a ball still moving); with probability `probability` it then rests for a hold
  // log-uniform in
  // [hold_min_ms, hold_max_ms]; the physics (Bullet) starts after that. Drawn after every other
  // number of the throw, so scenes without it draw as before.
  bool has_release = false;
  struct Release {
    double probability = 0;
    double approach_ms = 0;
    double approach_speed_fraction = 0;
    double approach_end_speed_fraction = 0;
    double hold_min_ms = 0;
    double hold_max_ms = 0;
  } release;
  // Accepted bounce counts on the table inside the field of view (paper: 2 or 3).
  int min_bounces = 2;
  int max_bounces = 3;
  // Redraws allowed per trajectory before giving up with an error.
  int max_attempts = 200;
};

struct Physics {
  double gravity_mps2 = 9.81;
  // Fixed physics step in microseconds (1 kHz default) and Bullet substeps per step.
  int64_t step_us = 1000;
  int substeps = 1;
  // A trajectory ends when the ball leaves the table or the view, or at this time limit.
  int64_t max_duration_us = 3'000'000;
};

struct SceneModel {
  std::string name;
  CameraModel camera;
  Table table;
  Floor floor;
  std::vector<Ball> balls;
  Lighting lighting;
  ThrowDistribution throw_distribution;
  Physics physics;
  // Hash of the canonical JSON content (manifests refuse a DIR made from another scene).
  std::string content_hash;
};

// Loads and validates a scene file. Throws evtraj::Error naming the file, the JSON path (e.g.
// /balls/0/radius_m), the value found and what was expected, for: malformed JSON, unknown key,
// missing key, wrong type, non-finite or out-of-range value.
SceneModel LoadScene(const std::filesystem::path& path);
// Same, from JSON text; `source` names it in errors.
SceneModel ParseScene(const std::string& json_text, const std::string& source);

}  // namespace evtraj::scene

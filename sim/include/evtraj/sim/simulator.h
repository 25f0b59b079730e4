// The Bullet simulation of one throw in a scene, recorded at every physics step. No Bullet type
// appears here: callers get plain ground truth (evtraj/scene/ground_truth.h).
//
// Contacts: Bullet combines the two bodies' coefficients by multiplication
// (btManifoldResult::calculateCombinedRestitution returns r_ball * r_table), so a ball of
// restitution 0.9 on a table of 0.9 bounces with e = 0.81; friction likewise multiplies (clamped
// at 10). Bullet applies no restitution below an impact speed of 0.2 m/s
// (btContactSolverInfo::m_restitutionVelocityThreshold), which is how a ball ends up rolling.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "evtraj/core/util/rng.h"
#include "evtraj/scene/ground_truth.h"
#include "evtraj/scene/scene.h"

namespace evtraj::sim {

// The initial state of one ball, world frame.
struct BallThrow {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_mps = Eigen::Vector3d::Zero();
  Eigen::Vector3d spin_radps = Eigen::Vector3d::Zero();
  // Per table bounce k (0, 1, ...; the last entry repeats), the combined ball-table restitution
  // and the fraction of horizontal velocity lost. Empty: the scene's fixed Bullet coefficients
  // (restitution product, Coulomb friction). A non-empty tangential loss turns the ball-table
  // friction off and applies the loss to the velocity at the step the bounce begins.
  std::vector<double> bounce_restitution;
  std::vector<double> bounce_tangential_loss;
  // Per arc of flight k (0 before the first table bounce, k after bounce k; the last entry
  // repeats), the extra vertical acceleration, m/s^2 (+z: the ball falls slower). Empty: none.
  std::vector<double> arc_acceleration_mps2;
  // The release before the physics (scene.h, ThrowDistribution::release), the same for every
  // ball of a throw: the ball comes in along its launch direction for approach_us, slowing
  // uniformly from approach_speed_mps to approach_end_speed_mps (0: to rest) at position_m, and
  // is held there for hold_us (0: thrown as it arrives). Both times 0: thrown at t = 0.
  int64_t approach_us = 0;
  int64_t hold_us = 0;
  double approach_speed_mps = 0;
  double approach_end_speed_mps = 0;
};

// Bounces drawn per ball when the scene has per-bounce distributions.
inline constexpr int kDrawnBounces = 8;

// One throw: the initial state of every ball of the scene, in scene order.
using ThrowState = std::vector<BallThrow>;

// Draws a throw from scene.throw_distribution: for each ball in turn, position, velocity and
// spin, each component uniform in its range (x, y, z order); then, only if the scene has them,
// for each ball kDrawnBounces restitutions and then kDrawnBounces tangential losses (so scenes
// without them draw exactly as before). With fitted_throws, each ball's position and velocity
// are instead one fitted throw (a uniform pick) smoothed by 6 normals (scene.h, FittedThrows),
// and its bounce coefficients follow that throw's measured ones. A scene with a release then
// draws whether the throw starts held and the hold (two uniforms, whatever the outcome), and a
// scene with arc accelerations last draws kDrawnBounces + 1 of them per ball (so a scene without
// draws exactly as before).
ThrowState DrawThrow(const scene::SceneModel& scene, Rng& rng);

// When a ball is done. The trajectory ends when every ball is done or at
// scene.physics.max_duration_us.
struct StopRules {
  // Done once it has been above the table top and its centre leaves the table's footprint, or
  // once it is below the table top (it missed the table or fell off).
  bool off_table = true;
  // Done once it has been in view and its centre leaves the view.
  bool out_of_view = true;
};

// A simulated throw: ground truth at every step (t = 0 is the throw, or the start of its
// release, which then takes the first steps) and contact counts.
struct SimulatedThrow {
  scene::GroundTruth truth;
  // Per ball: table bounces (contact begins), and those with the ball's centre in view.
  std::vector<int> table_bounces;
  std::vector<int> table_bounces_in_view;
};

// Simulates a throw at the scene's fixed step (physics.step_us, physics.substeps) in a fresh
// Bullet world, so the result depends on the scene and the throw alone.
SimulatedThrow SimulateThrow(const scene::SceneModel& scene, const ThrowState& throw_state,
                             const StopRules& rules = {});

// Whether every ball bounced on the table in view between min_bounces and max_bounces times.
bool IsAccepted(const scene::SceneModel& scene, const SimulatedThrow& result);

// Trajectory `index` of a dataset: attempt k (0, 1, ...) draws its throw with
// Rng(DeriveSeed(global_seed, index, k)) until one is accepted. Throws evtraj::Error after
// throw_distribution.max_attempts rejections.
struct Trajectory {
  SimulatedThrow result;
  // Seed of the accepted throw and number of rejected throws before it.
  uint64_t seed = 0;
  int redraws = 0;
};
Trajectory SimulateTrajectory(const scene::SceneModel& scene, uint64_t global_seed, int64_t index);

}  // namespace evtraj::sim

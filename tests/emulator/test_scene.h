// A small table scene built in code for the emulator tests (independent of scenes/*.json).
#pragma once

#include "evtraj/scene/camera.h"
#include "evtraj/scene/ground_truth.h"
#include "evtraj/scene/scene.h"

namespace evtraj::emulator::testing {

inline scene::SceneModel TableScene() {
  scene::SceneModel s;
  s.name = "test_table";
  s.camera.width_px = kAtisWidthPx;
  s.camera.height_px = kAtisHeightPx;
  s.camera.fx_px = 260;
  s.camera.fy_px = 260;
  s.camera.cx_px = 151.5;
  s.camera.cy_px = 119.5;
  s.camera.T_world_camera =
      scene::LookAt(Eigen::Vector3d(0, -1.0, 1.35), Eigen::Vector3d(0, 0.05, 0.75));
  s.table.size_m = {1.2, 0.8, 0.75};
  s.table.top_center_m = {0, 0, 0.75};
  s.table.appearance = {0.6, 0.05, 0.5};
  s.floor.appearance = {0.4, 0.25, 0.6};
  scene::Ball ball;
  ball.radius_m = 0.03;
  ball.appearance = {0.9, 0, 1};
  s.balls = {ball};
  s.lighting.ambient = 0.3;
  s.lighting.directional_intensity = 0.7;
  s.lighting.direction = {0.3, 0.2, -1.0};
  s.lighting.exposure = 100;
  return s;
}

inline scene::SceneSnapshot BallAt(const Eigen::Vector3d& p, int64_t t_us = 0) {
  scene::SceneSnapshot snap;
  snap.t_us = t_us;
  snap.balls.push_back({p, Eigen::Quaterniond::Identity()});
  return snap;
}

// A ball flying in a straight line over the table at 1 m/s, ground truth every 1 ms.
inline scene::GroundTruth StraightFlight(const scene::SceneModel& s, int64_t duration_us) {
  scene::GroundTruth truth;
  truth.num_balls = 1;
  for (int64_t t = 0; t <= duration_us; t += 1000) {
    scene::BallState row;
    row.t_us = t;
    row.position_m = {-0.25 + 1.0 * t * 1e-6, 0.05, 0.9};
    row.velocity_mps = {1.0, 0, 0};
    const auto p = scene::Project(s.camera, row.position_m);
    row.u_px = p.u_px;
    row.v_px = p.v_px;
    row.in_view = p.in_view;
    row.radius_px = scene::ApparentRadiusPx(s.camera, row.position_m, s.balls[0].radius_m);
    truth.rows.push_back(row);
  }
  return truth;
}

}  // namespace evtraj::emulator::testing

// Ground truth of one simulated trajectory: the state of every ball at every physics step.
// It travels with the data (rpg_esim's SimulatorData::Groundtruth): evaluation never asks the
// simulator again. File format: docs/formats.md ("trajectory file").
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <filesystem>
#include <vector>

#include "evtraj/scene/camera.h"

namespace evtraj::scene {

enum class Contact : int { kNone = 0, kTable = 1, kFloor = 2 };

// One ball at one instant.
struct BallState {
  int64_t t_us = 0;
  int ball = 0;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_mps = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  // Image projection of the centre and apparent radius.
  double u_px = 0, v_px = 0;
  bool in_view = false;
  double radius_px = 0;
  // Set on the first step of a new contact (a bounce), kNone otherwise.
  Contact contact = Contact::kNone;
};

// Rows ordered by (t_us, ball).
struct GroundTruth {
  int num_balls = 1;
  std::vector<BallState> rows;
};

// What a renderer needs of one instant: plain poses, never physics objects.
struct SceneSnapshot {
  int64_t t_us = 0;
  struct BallPose {
    Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
    Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  };
  std::vector<BallPose> balls;
};

// Snapshot at time t_us, interpolating positions linearly and orientations by slerp between the
// two bracketing physics steps (clamped at the ends).
SceneSnapshot SnapshotAt(const GroundTruth& truth, int64_t t_us);

// CSV trajectory file (atomic write) and its reader; reader errors name the file and line.
void WriteGroundTruth(const std::filesystem::path& path, const GroundTruth& truth);
GroundTruth ReadGroundTruth(const std::filesystem::path& path);

}  // namespace evtraj::scene

// The recorded tracker's static image-position bias (`evtraj calibrate --fit-tracker-bias`,
// docs/calibration.md): a smooth field b(u, v), px, that the tracker adds to the ball's projected
// centre wherever in the image the ball is — a centre-of-mass tracker's centroid shifts with the
// static background under the ball. It belongs to the recorded tracker, not to the physics or the
// camera: the calibration fits it beside the camera and writes it to its own file, never into a
// scene.
//
// The field is a tensor product of uniform cubic B-splines over a box of the image (the fitted
// points' bounding box) split into cells_u x cells_v cells: (cells_u + 3) (cells_v + 3)
// coefficients per image axis, each about the field's value near its node. Outside the box the
// field holds the value at the nearest box point.
#pragma once

#include <Eigen/Core>
#include <array>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace evtraj::calib {

// Most cells per axis of a bias field.
inline constexpr int kMaxBiasCells = 64;

class TrackerBiasField {
 public:
  // The nonzero basis functions at one image point: 4 x 4 coefficient indices (per image axis;
  // the v component's index is this plus BasisSize()), their values and their derivatives
  // along u and v (1/px; 0 outside the box along that axis).
  struct Weights {
    std::array<int, 16> index{};
    std::array<double, 16> w{}, du{}, dv{};
  };

  TrackerBiasField() = default;
  // Zero field over the box [u_min, u_max] x [v_min, v_max] (px) with cells_u x cells_v cells.
  // Throws evtraj::Error for an empty box or cells outside 1..kMaxBiasCells.
  TrackerBiasField(std::array<double, 4> box_px, int cells_u, int cells_v);

  // Coefficients per image axis, and all of them (u component first, then v).
  int BasisSize() const { return (cells_u_ + 3) * (cells_v_ + 3); }
  int Size() const { return 2 * BasisSize(); }
  const std::array<double, 4>& box_px() const { return box_; }
  int cells_u() const { return cells_u_; }
  int cells_v() const { return cells_v_; }
  const Eigen::VectorXd& coefficients() const { return coefficients_; }
  // Throws evtraj::Error unless the size is Size().
  void set_coefficients(const Eigen::VectorXd& c);

  Weights BasisAt(double u_px, double v_px) const;
  // The bias (du, dv) at image point (u, v), px; `jacobian` (if given) receives d(bias)/d(u, v).
  Eigen::Vector2d At(double u_px, double v_px, Eigen::Matrix2d* jacobian = nullptr) const;

  // Coefficient second differences along u and along v (per image axis), rows of a matrix on
  // the coefficient vector: the curvature the fit's smoothness prior holds.
  Eigen::MatrixXd SecondDifferences() const;

  // {"format": "evtraj-tracker-bias", "basis", "box_px", "cells", "coefficients_u_px",
  // "coefficients_v_px"} and, for readers, "samples": the field every `sample_step_px` over the
  // box (u, v, du, dv rows).
  nlohmann::ordered_json ToJson(double sample_step_px = 8.0) const;
  // Reads ToJson()'s output ("samples" and "summary" ignored); errors name `source` and the JSON
  // path.
  static TrackerBiasField FromJson(const nlohmann::json& j, const std::string& source);

 private:
  std::array<double, 4> box_{0, 1, 0, 1};
  int cells_u_ = 1, cells_v_ = 1;
  Eigen::VectorXd coefficients_ = Eigen::VectorXd::Zero(32);
};

// Reads a bias field file (TrackerBiasField::ToJson); errors name the file and the JSON path.
TrackerBiasField ReadTrackerBias(const std::filesystem::path& path);

// The image displacement fields a camera change makes, which a tracker bias must leave to the
// camera: every polynomial field of degree <= polynomial_degree along u and along v (degree 1: a
// shift and the linear maps of the image — focal length, aspect, roll, shear; degree 2 adds the
// perspective of a small pitch or yaw and the smooth shapes that trade focal length against the
// throws' depth), and radial distortion k1, k2 (with `tangential`, also p1 and p2), in
// normalised coordinates x = (u - cx) / fx, y = (v - cy) / fy.
struct CameraModes {
  double cx_px = 151.5, cy_px = 119.5, fx_px = 240, fy_px = 240;
  int polynomial_degree = 2;
  bool tangential = false;
  int Count() const;
  // Column k: mode k's (du, dv) at (u, v).
  Eigen::Matrix<double, 2, Eigen::Dynamic> At(double u_px, double v_px) const;
};

// An orthonormal basis (columns) of the coefficient vectors of `field`'s grid whose field is
// orthogonal to every camera mode over `points` (sum over the points of b . mode = 0): the bias
// field of the fit is this basis times its free parameters, so it has no mean, no linear trend
// and none of the modes over the fitted points, whatever its values.
Eigen::MatrixXd ModeFreeBasis(const TrackerBiasField& field, const CameraModes& modes,
                              const std::vector<Eigen::Vector2d>& points);

}  // namespace evtraj::calib

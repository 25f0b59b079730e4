// The shading rules both renderers share (renderer.h), in one place.
#pragma once

#include <Eigen/Core>
#include <cmath>

#include "evtraj/scene/scene.h"

namespace evtraj::emulator {

// Albedo factor of a checker pattern at surface coordinates (u, v), metres: 1 on even cells,
// checker_contrast on odd ones; 1 everywhere without a pattern.
inline double CheckerFactor(const scene::Appearance& a, double u, double v) {
  if (a.checker_size_m <= 0) return 1.0;
  const long cell = static_cast<long>(std::floor(u / a.checker_size_m)) +
                    static_cast<long>(std::floor(v / a.checker_size_m));
  return (cell & 1) ? a.checker_contrast : 1.0;
}

// Normalised undistorted coordinates of a distorted pixel (fixed-point iteration, as OpenCV's
// undistortPoints).
inline Eigen::Vector2d Undistort(const scene::CameraModel& cam, double u, double v) {
  const double xd = (u - cam.cx_px) / cam.fx_px;
  const double yd = (v - cam.cy_px) / cam.fy_px;
  const auto& d = cam.distortion;
  if (d[0] == 0 && d[1] == 0 && d[2] == 0 && d[3] == 0 && d[4] == 0) return {xd, yd};
  double x = xd, y = yd;
  for (int it = 0; it < 50; ++it) {
    const double r2 = x * x + y * y;
    const double radial = 1 + d[0] * r2 + d[1] * r2 * r2 + d[4] * r2 * r2 * r2;
    const double dx = 2 * d[2] * x * y + d[3] * (r2 + 2 * x * x);
    const double dy = d[2] * (r2 + 2 * y * y) + 2 * d[3] * x * y;
    x = (xd - dx) / radial;
    y = (yd - dy) / radial;
  }
  return {x, y};
}

// Unit vector from a surface towards the light.
inline Eigen::Vector3d ToLight(const scene::Lighting& lighting) {
  return -lighting.direction.normalized();
}

// Table box corners.
inline Eigen::Vector3d TableMin(const scene::Table& t) {
  return {t.top_center_m.x() - 0.5 * t.size_m.x(), t.top_center_m.y() - 0.5 * t.size_m.y(),
          t.top_center_m.z() - t.size_m.z()};
}
inline Eigen::Vector3d TableMax(const scene::Table& t) {
  return {t.top_center_m.x() + 0.5 * t.size_m.x(), t.top_center_m.y() + 0.5 * t.size_m.y(),
          t.top_center_m.z()};
}

// True when the ray p + s * to_light (s > 0) meets the ball (centre c, radius r).
inline bool InBallShadow(const Eigen::Vector3f& p, const Eigen::Vector3f& c, float r,
                         const Eigen::Vector3f& to_light) {
  const Eigen::Vector3f w = c - p;
  const float along = w.dot(to_light);
  if (along <= 0) return false;
  return w.squaredNorm() - along * along < r * r;
}

}  // namespace evtraj::emulator

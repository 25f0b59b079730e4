// The analytic model that `evtraj calibrate` fits to recorded throws: a ball in free fall (no
// drag, as in the Bullet world: linear damping 0) bouncing on the table plane, seen through a
// pinhole camera. Templated on the scalar so Ceres can differentiate it (calibrate.cc); plain
// doubles elsewhere (tests, synthetic throws).
//
// Physics, matching sim/src/simulator.cc for a scene with per-bounce coefficients: gravity g along
// -z; the ball's centre touches the table when z = table top + radius; at bounce k (0, 1, ...) the
// vertical velocity becomes -e_k v_z and the horizontal velocity (1 - loss_k) v_xy. After the
// last parameterised bounce the ball flies on through the table (callers give enough bounces).
//
// Camera: eye (world, m), optical axis from yaw/pitch (rad; axis = (cos p cos y, cos p sin y,
// sin p)), roll about it as in scene::LookAt, focal fx (px) with fy = fx * fy_over_fx, principal
// point and Brown-Conrady distortion as in scene::Project (k1, k2 from the camera parameters).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>

namespace evtraj::calib {

// Fixed quantities of the model, from the scene.
struct ModelConstants {
  // Gravity along -z, m/s^2, and the height of the ball's centre at contact, m.
  double gravity_mps2 = 9.81;
  double contact_z_m = 0.78;
  // The table's footprint in y, less the ball radius (bounds of the fitted start y), m.
  double table_y_min_m = -0.42, table_y_max_m = 0.42;
  // Principal point (px), fy / fx, distortion (k1, k2, p1, p2, k3).
  double cx_px = 151.5, cy_px = 119.5;
  double fy_over_fx = 1.0;
  std::array<double, 5> distortion{0, 0, 0, 0, 0};
};

// Number of bounces parameterised per throw.
inline constexpr int kModelBounces = 4;
// Per-throw parameters: position (3, m) and velocity (3, m/s) at t = 0, then e_0..e_{K-1}, then
// loss_0..loss_{K-1}.
inline constexpr int kThrowParams = 6 + 2 * kModelBounces;
// Camera parameters: eye x, y, z (m), yaw, pitch, roll (rad), fx (px), radial distortion k1, k2,
// tangential distortion p1, p2, principal point cx, cy (px) (these replace
// ModelConstants::distortion[0..3] and cx_px, cy_px).
inline constexpr int kCameraParams = 13;

// Ball centre at time t_s (seconds since the throw's t = 0; a double, or T when the time itself
// is differentiated, as in TrackedPoint); `bounces` (if given) receives the number of bounces
// before t_s.
template <typename T, typename Time>
Eigen::Matrix<T, 3, 1> BallPosition(const T* q, const ModelConstants& c, const Time& t_s,
                                    int* bounces = nullptr) {
  using std::sqrt;
  const T g(c.gravity_mps2);
  Eigen::Matrix<T, 3, 1> p(q[0], q[1], q[2]);
  Eigen::Matrix<T, 3, 1> v(q[3], q[4], q[5]);
  T t0(0.0);
  int k = 0;
  for (; k < kModelBounces; ++k) {
    // time of flight to the contact height (descending root)
    T tau;
    if (k == 0) {
      T dz = p.z() - T(c.contact_z_m);
      if (dz < T(0.0)) dz = T(0.0);
      const T disc = v.z() * v.z() + T(2.0) * g * dz;
      tau = (v.z() + sqrt(disc + T(1e-12))) / g;
    } else {
      tau = T(2.0) * v.z() / g;
    }
    if (tau <= T(0.0) || T(t_s) < t0 + tau) break;
    p += v * tau;
    p.z() = T(c.contact_z_m);
    v.z() -= g * tau;
    v.z() = -q[6 + k] * v.z();
    const T keep = T(1.0) - q[6 + kModelBounces + k];
    v.x() *= keep;
    v.y() *= keep;
    t0 += tau;
  }
  if (bounces != nullptr) *bounces = k;
  const T dt = T(t_s) - t0;
  p += v * dt;
  p.z() -= T(0.5) * g * dt * dt;
  return p;
}

// Camera-to-world rotation (columns: camera x, y, z in the world) of camera parameters `cam`.
template <typename T>
Eigen::Matrix<T, 3, 3> CameraRotation(const T* cam) {
  using std::cos;
  using std::sin;
  const T yaw = cam[3], pitch = cam[4], roll = cam[5];
  const Eigen::Matrix<T, 3, 1> z(cos(pitch) * cos(yaw), cos(pitch) * sin(yaw), sin(pitch));
  // LookAt: x = z x up, normalised; y = z x x
  const Eigen::Matrix<T, 3, 1> x(sin(yaw), -cos(yaw), T(0.0));
  const Eigen::Matrix<T, 3, 1> y = z.cross(x);
  Eigen::Matrix<T, 3, 3> R;
  R.col(0) = cos(roll) * x + sin(roll) * y;
  R.col(1) = -sin(roll) * x + cos(roll) * y;
  R.col(2) = z;
  return R;
}

// Image coordinates (u, v) of world point p; returns false behind the camera.
template <typename T>
bool ProjectPoint(const T* cam, const ModelConstants& c, const Eigen::Matrix<T, 3, 1>& p, T* u,
                  T* v) {
  const Eigen::Matrix<T, 3, 1> eye(cam[0], cam[1], cam[2]);
  const Eigen::Matrix<T, 3, 1> pc = CameraRotation(cam).transpose() * (p - eye);
  if (pc.z() <= T(1e-6)) return false;
  const T x = pc.x() / pc.z(), y = pc.y() / pc.z();
  const auto& d = c.distortion;
  const T r2 = x * x + y * y;
  const T radial = T(1.0) + cam[7] * r2 + cam[8] * r2 * r2 + T(d[4]) * r2 * r2 * r2;
  const T p1 = cam[9], p2 = cam[10];
  const T xd = x * radial + T(2.0) * p1 * x * y + p2 * (r2 + T(2.0) * x * x);
  const T yd = y * radial + p1 * (r2 + T(2.0) * y * y) + T(2.0) * p2 * x * y;
  *u = cam[6] * xd + cam[11];
  *v = cam[6] * T(c.fy_over_fx) * yd + cam[12];
  return true;
}

// Nodes of the midpoint rule over a tracker window (TrackedPoint).
inline constexpr int kWindowNodes = 6;

// The point a centre-of-mass tracker reports at t_s: the mean of the projected ball over the
// trailing window [t_s - window_s, t_s] its queue of events spans (stamped with the newest
// event), by the midpoint rule over kWindowNodes nodes. In free flight the window is a lag the
// throw's state absorbs; at a bounce it rounds the V (the recorded tracks' "rounding"). A
// window of 0 is the plain projection. Returns false when a node is behind the camera.
template <typename T>
bool TrackedPoint(const T* q, const T* cam, const T& window_s, const ModelConstants& c, double t_s,
                  T* u, T* v) {
  *u = T(0.0);
  *v = T(0.0);
  for (int k = 0; k < kWindowNodes; ++k) {
    const T t = T(t_s) - window_s * T((k + 0.5) / kWindowNodes);
    T uk, vk;
    if (!ProjectPoint(cam, c, BallPosition(q, c, t), &uk, &vk)) return false;
    *u += uk;
    *v += vk;
  }
  *u /= T(kWindowNodes);
  *v /= T(kWindowNodes);
  return true;
}

}  // namespace evtraj::calib

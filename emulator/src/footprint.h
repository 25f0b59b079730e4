// Where a ball and its shadows can appear in the image: exact bounds of the sphere's image and of
// its shadow ellipses, shared by BallFootprint (renderer.cc) and the OSMesa module, which draws
// each ball's impostor quad over its sphere bound. Both renderers cast the same rays at the exact
// sphere and shadows, so every bound holds for both, with a margin for float rounding.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "evtraj/emulator/region.h"
#include "evtraj/scene/scene.h"
#include "shading.h"

namespace evtraj::emulator::footprint {

// Pixels of margin around every bound: rasterisation rules and float rounding (pixel centres are
// at integer coordinates).
constexpr int kMarginPx = 2;
// World margin added to shadow ellipses and taken off the table for the occlusion test, m.
constexpr double kMarginM = 2e-3;

// A box of image coordinates (u0, v0, u1, v1), continuous.
struct ImageBox {
  double u0 = std::numeric_limits<double>::infinity();
  double v0 = std::numeric_limits<double>::infinity();
  double u1 = -std::numeric_limits<double>::infinity();
  double v1 = -std::numeric_limits<double>::infinity();
  void Add(double u, double v) {
    u0 = std::min(u0, u);
    v0 = std::min(v0, v);
    u1 = std::max(u1, u);
    v1 = std::max(v1, v);
  }
  // The pixels whose centres are within kMarginPx of the box, clipped to the image.
  PixelRect Pixels(int width, int height) const {
    if (!(u0 <= u1 && v0 <= v1)) return {};
    const auto lo = [](double x) { return static_cast<int>(std::max(-1e6, std::floor(x))) - 2; };
    const auto hi = [](double x) { return static_cast<int>(std::min(1e6, std::ceil(x))) + 3; };
    return PixelRect{lo(u0), lo(v0), hi(u1), hi(v1)}.Clipped(width, height);
  }
};

// The camera-side geometry every bound needs. Boxes are in the undistorted (pinhole) image;
// with lens distortion, DistortedTiles maps them to pixels.
struct View {
  const scene::SceneModel* scene = nullptr;
  Eigen::Isometry3d T_camera_world;
  Eigen::Vector3d eye;
  Eigen::Vector3d light_dir;  // unit, from the light into the scene
  bool shadows = false;       // the light comes from above
  bool distorted = false;

  static View Of(const scene::SceneModel& s) {
    View v;
    for (double d : s.camera.distortion) v.distorted = v.distorted || d != 0;
    v.scene = &s;
    v.T_camera_world = s.camera.T_world_camera.inverse();
    v.eye = s.camera.T_world_camera.translation();
    v.light_dir = s.lighting.direction.normalized();
    v.shadows = v.light_dir.z() < -1e-9;
    return v;
  }

  // Adds the image of world point p; false when p is too close to or behind the camera plane.
  bool Add(const Eigen::Vector3d& p, ImageBox* box) const {
    const Eigen::Vector3d q = T_camera_world * p;
    if (q.z() < 1e-3) return false;
    const auto& cam = scene->camera;
    box->Add(cam.fx_px * q.x() / q.z() + cam.cx_px, cam.fy_px * q.y() / q.z() + cam.cy_px);
    return true;
  }

  // The image box of the sphere (centre c, radius r): its tangent planes through the camera
  // centre. False when the sphere reaches the camera plane.
  bool AddSphere(const Eigen::Vector3d& c, double r, ImageBox* box) const {
    const Eigen::Vector3d q = T_camera_world * c;
    const double den = q.z() * q.z() - r * r;
    if (q.z() - r < 1e-3 || den <= 0) return false;
    // planes x = k z tangent to the sphere: k^2 den - 2 k qx qz + qx^2 - r^2 = 0 (same for y)
    const auto& cam = scene->camera;
    const auto extent = [&](double a, double f, double centre, double* lo, double* hi) {
      const double root = r * std::sqrt(std::max(0.0, a * a + q.z() * q.z() - r * r));
      *lo = f * (a * q.z() - root) / den + centre;
      *hi = f * (a * q.z() + root) / den + centre;
    };
    double ulo, uhi, vlo, vhi;
    extent(q.x(), cam.fx_px, cam.cx_px, &ulo, &uhi);
    extent(q.y(), cam.fy_px, cam.cy_px, &vlo, &vhi);
    box->Add(ulo, vlo);
    box->Add(uhi, vhi);
    return true;
  }

  // The shadow of the sphere on the plane z = h (the ellipse cut from the light's cylinder
  // through the ball), as its bounding rectangle on the plane: centre and half sizes, m.
  void ShadowRect(const Eigen::Vector3d& c, double r, double h, Eigen::Vector2d* centre,
                  Eigen::Vector2d* half) const {
    const Eigen::Vector3d& d = light_dir;
    const Eigen::Vector3d p0 = c + d * ((h - c.z()) / d.z());
    *centre = p0.head<2>();
    *half = Eigen::Vector2d(r * std::sqrt(1 + d.x() * d.x() / (d.z() * d.z())),
                            r * std::sqrt(1 + d.y() * d.y() / (d.z() * d.z()))) +
            Eigen::Vector2d::Constant(kMarginM);
  }

  // True when the segment from the eye to p passes through the table box shrunk by kMarginM: p
  // is hidden behind the table.
  bool HiddenByTable(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d lo = TableMin(scene->table) + Eigen::Vector3d::Constant(kMarginM);
    const Eigen::Vector3d hi = TableMax(scene->table) - Eigen::Vector3d::Constant(kMarginM);
    const Eigen::Vector3d d = p - eye;
    double t0 = 0, t1 = 1;
    for (int k = 0; k < 3; ++k) {
      if (std::abs(d[k]) < 1e-12) {
        if (eye[k] < lo[k] || eye[k] > hi[k]) return false;
        continue;
      }
      double a = (lo[k] - eye[k]) / d[k], b = (hi[k] - eye[k]) / d[k];
      if (a > b) std::swap(a, b);
      t0 = std::max(t0, a);
      t1 = std::min(t1, b);
    }
    return t0 < t1;
  }

  // The image box of the ball's shadow on the floor (receiver 0) or the table top (receiver 1)
  // where that receiver can show it: nothing when the ball is not above the receiver, when the
  // shadow misses the table top, or when the floor shadow lies wholly behind the table (the set
  // of floor points the table hides is convex, so its corners decide). False when it cannot be
  // bounded (near or behind the camera plane).
  bool AddShadow(const Eigen::Vector3d& c, double r, int receiver, ImageBox* box) const {
    if (!shadows) return true;
    const double h = receiver == 0 ? 0.0 : scene->table.top_center_m.z();
    if (c.z() <= h) return true;
    Eigen::Vector2d centre, half;
    ShadowRect(c, r, h, &centre, &half);
    Eigen::Vector2d lo = centre - half, hi = centre + half;
    if (receiver == 1) {
      // only on the table top
      lo = lo.cwiseMax(TableMin(scene->table).head<2>());
      hi = hi.cwiseMin(TableMax(scene->table).head<2>());
      if (lo.x() >= hi.x() || lo.y() >= hi.y()) return true;
    }
    const Eigen::Vector3d corners[4] = {
        {lo.x(), lo.y(), h}, {hi.x(), lo.y(), h}, {hi.x(), hi.y(), h}, {lo.x(), hi.y(), h}};
    if (receiver == 0 && std::all_of(std::begin(corners), std::end(corners),
                                     [&](const Eigen::Vector3d& p) { return HiddenByTable(p); })) {
      return true;
    }
    for (const Eigen::Vector3d& p : corners) {
      if (!Add(p, box)) return false;
    }
    return true;
  }

  // The undistorted image box of everything the ball (centre c, radius r) can change: the
  // sphere and its visible shadows. False when it cannot be bounded.
  bool AddBall(const Eigen::Vector3d& c, double r, ImageBox* box) const {
    return AddSphere(c, r, box) && AddShadow(c, r, 0, box) && AddShadow(c, r, 1, box);
  }
};

// For a distorted camera: the undistorted normalised coordinates every pixel's ray has (the
// analytic renderer's rays, shading.h's Undistort), bounded per tile of kTilePx x kTilePx
// pixels. The pixels whose rays can meet an undistorted box are then those of the tiles whose
// bounds meet it. Pixels where Undistort did not converge (beyond the radius the distortion
// model folds back, in the image corners of a strong barrel) have rays far from their
// neighbours': they are tested one by one, and one with a non-finite coordinate always counts.
class DistortedTiles {
 public:
  static constexpr int kTilePx = 8;

  explicit DistortedTiles(const scene::CameraModel& cam)
      : cam_(cam),
        nx_((cam.width_px + kTilePx - 1) / kTilePx),
        ny_((cam.height_px + kTilePx - 1) / kTilePx),
        tiles_(static_cast<size_t>(nx_) * ny_) {
    const auto& d = cam.distortion;
    for (int v = 0; v < cam.height_px; ++v) {
      for (int u = 0; u < cam.width_px; ++u) {
        const Eigen::Vector2d xy = Undistort(cam, u, v);
        // distort back (the model Undistort inverts) to see whether it converged
        const double x = xy.x(), y = xy.y(), r2 = x * x + y * y;
        const double radial = 1 + d[0] * r2 + d[1] * r2 * r2 + d[4] * r2 * r2 * r2;
        const double xd = x * radial + 2 * d[2] * x * y + d[3] * (r2 + 2 * x * x);
        const double yd = y * radial + d[2] * (r2 + 2 * y * y) + 2 * d[3] * x * y;
        const double error_px =
            std::hypot(cam.fx_px * xd + cam.cx_px - u, cam.fy_px * yd + cam.cy_px - v);
        if (!(error_px < 0.25)) {
          loose_.push_back({u, v, xy});
          continue;
        }
        Tile& t = tiles_[static_cast<size_t>(v / kTilePx) * nx_ + u / kTilePx];
        t.lo = t.lo.cwiseMin(xy);
        t.hi = t.hi.cwiseMax(xy);
      }
    }
  }

  // The pixels whose rays can pass through `box` (undistorted image coordinates) widened by
  // kMarginPx, clipped to the image.
  PixelRect Pixels(const ImageBox& box) const {
    if (!(box.u0 <= box.u1 && box.v0 <= box.v1)) return {};
    const Eigen::Vector2d lo((box.u0 - kMarginPx - cam_.cx_px) / cam_.fx_px,
                             (box.v0 - kMarginPx - cam_.cy_px) / cam_.fy_px);
    const Eigen::Vector2d hi((box.u1 + kMarginPx - cam_.cx_px) / cam_.fx_px,
                             (box.v1 + kMarginPx - cam_.cy_px) / cam_.fy_px);
    const auto meets = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
      return a.x() <= hi.x() && b.x() >= lo.x() && a.y() <= hi.y() && b.y() >= lo.y();
    };
    PixelRect out;
    for (int ty = 0; ty < ny_; ++ty) {
      for (int tx = 0; tx < nx_; ++tx) {
        const Tile& t = tiles_[static_cast<size_t>(ty) * nx_ + tx];
        if (meets(t.lo, t.hi)) {
          out = out.United(
              PixelRect{tx * kTilePx, ty * kTilePx, (tx + 1) * kTilePx, (ty + 1) * kTilePx});
        }
      }
    }
    for (const Loose& p : loose_) {
      const bool finite = std::isfinite(p.xy.x()) && std::isfinite(p.xy.y());
      if (!finite || meets(p.xy, p.xy)) out = out.United(PixelRect{p.u, p.v, p.u + 1, p.v + 1});
    }
    return out.Clipped(cam_.width_px, cam_.height_px);
  }

 private:
  struct Tile {
    Eigen::Vector2d lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
    Eigen::Vector2d hi = Eigen::Vector2d::Constant(-std::numeric_limits<double>::infinity());
  };
  struct Loose {
    int u, v;
    Eigen::Vector2d xy;
  };
  scene::CameraModel cam_;
  int nx_, ny_;
  std::vector<Tile> tiles_;
  std::vector<Loose> loose_;
};

}  // namespace evtraj::emulator::footprint

#include "evtraj/emulator/analytic_renderer.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "evtraj/core/util/error.h"
#include "shading.h"

namespace evtraj::emulator {
AnalyticRenderer::AnalyticRenderer(const scene::SceneModel& scene) : scene_(scene) {
  const auto& cam = scene_.camera;
  EVTRAJ_CHECK(cam.width_px > 0 && cam.height_px > 0 && cam.fx_px > 0 && cam.fy_px > 0,
               "renderer: camera needs a positive size and focal lengths, got ", cam.width_px, "x",
               cam.height_px, " fx=", cam.fx_px, " fy=", cam.fy_px);
  const size_t n = static_cast<size_t>(cam.width_px) * cam.height_px;
  ray_.resize(n);
  surface_.assign(n, Surface::kNone);
  hit_.assign(n, Eigen::Vector3f::Zero());
  depth_.assign(n, std::numeric_limits<float>::infinity());
  lit_.assign(n, 0.f);
  ambient_.assign(n, 0.f);
  nearest_.assign(n, 0.f);
  eye_ = cam.T_world_camera.translation();
  to_light_ = ToLight(scene_.lighting);
  const auto& light = scene_.lighting;
  const Eigen::Vector3d box_min = TableMin(scene_.table);
  const Eigen::Vector3d box_max = TableMax(scene_.table);

  // the static part of the image: nearest of floor and table along every pixel's ray
  for (int v = 0; v < cam.height_px; ++v) {
    for (int u = 0; u < cam.width_px; ++u) {
      const size_t i = static_cast<size_t>(v) * cam.width_px + u;
      const Eigen::Vector2d xy = Undistort(cam, u, v);
      const Eigen::Vector3d d =
          (cam.T_world_camera.linear() * Eigen::Vector3d(xy.x(), xy.y(), 1)).normalized();
      ray_[i] = d.cast<float>();
      double best = std::numeric_limits<double>::infinity();
      Surface surface = Surface::kNone;
      Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
      if (d.z() < 0 && eye_.z() > 0) {
        best = -eye_.z() / d.z();
        surface = Surface::kFloor;
      }
      // slab test against the table box
      double t_near = -std::numeric_limits<double>::infinity();
      double t_far = std::numeric_limits<double>::infinity();
      int axis = -1;
      double sign = 0;
      bool miss = false;
      for (int k = 0; k < 3 && !miss; ++k) {
        if (std::abs(d[k]) < 1e-15) {
          miss = eye_[k] < box_min[k] || eye_[k] > box_max[k];
          continue;
        }
        double t0 = (box_min[k] - eye_[k]) / d[k];
        double t1 = (box_max[k] - eye_[k]) / d[k];
        double s = -1;  // entering through the min face: outward normal -axis
        if (t0 > t1) {
          std::swap(t0, t1);
          s = 1;
        }
        if (t0 > t_near) {
          t_near = t0;
          axis = k;
          sign = s;
        }
        t_far = std::min(t_far, t1);
      }
      if (!miss && axis >= 0 && t_near <= t_far && t_near > 0 && t_near < best) {
        best = t_near;
        normal = Eigen::Vector3d::Zero();
        normal[axis] = sign;
        surface = (axis == 2 && sign > 0) ? Surface::kTableTop : Surface::kTableSide;
      }
      if (surface == Surface::kNone) continue;
      const Eigen::Vector3d p = eye_ + best * d;
      const scene::Appearance& a =
          surface == Surface::kFloor ? scene_.floor.appearance : scene_.table.appearance;
      double checker;
      if (surface == Surface::kFloor || surface == Surface::kTableTop || axis == 2) {
        checker = CheckerFactor(a, p.x(), p.y());
      } else if (axis == 0) {
        checker = CheckerFactor(a, p.y(), p.z());
      } else {
        checker = CheckerFactor(a, p.x(), p.z());
      }
      const double albedo = light.exposure * a.albedo * checker;
      surface_[i] = surface;
      hit_[i] = p.cast<float>();
      depth_[i] = static_cast<float>(best);
      ambient_[i] = static_cast<float>(albedo * light.ambient);
      lit_[i] =
          static_cast<float>(albedo * (light.ambient + light.directional_intensity *
                                                           std::max(0.0, normal.dot(to_light_))));
    }
  }
}

void AnalyticRenderer::DrawRegion(const scene::SceneSnapshot& snapshot, std::span<float> luminance,
                                  const PixelRect& region) {
  const int w = scene_.camera.width_px;
  const auto& light = scene_.lighting;
  const Eigen::Vector3f to_light = to_light_.cast<float>();
  const Eigen::Vector3f eye = eye_.cast<float>();
  const float floor_z = 0.f;
  const float top_z = static_cast<float>(scene_.table.top_center_m.z());
  // rows of the region: [begin, end) of each, in pixel indices
  const auto row_begin = [&](int y) { return static_cast<size_t>(y) * w + region.x0; };
  const size_t row_len = static_cast<size_t>(region.x1 - region.x0);
  for (int y = region.y0; y < region.y1; ++y) {
    std::copy_n(lit_.begin() + row_begin(y), row_len, luminance.begin() + row_begin(y));
  }

  // the part of the region a ball's test can pass in (the others keep the static image)
  const auto within = [&](const PixelRect& r) {
    const PixelRect c{std::max(r.x0, region.x0), std::max(r.y0, region.y0),
                      std::min(r.x1, region.x1), std::min(r.y1, region.y1)};
    return c.empty() ? PixelRect{} : c;
  };

  // shadows on the planar receivers
  for (size_t b = 0; b < scene_.balls.size(); ++b) {
    const Eigen::Vector3f c = snapshot.balls[b].position_m.cast<float>();
    const float r = static_cast<float>(scene_.balls[b].radius_m);
    const bool over_floor = c.z() > floor_z;
    const bool over_top = c.z() > top_z;
    const PixelRect part =
        within(ShadowPixels(snapshot.balls[b].position_m, scene_.balls[b].radius_m));
    for (int y = part.y0; y < part.y1; ++y) {
      const size_t begin = static_cast<size_t>(y) * w + part.x0;
      for (size_t i = begin, end = begin + (part.x1 - part.x0); i < end; ++i) {
        const Surface s = surface_[i];
        if ((s == Surface::kFloor && over_floor) || (s == Surface::kTableTop && over_top)) {
          if (InBallShadow(hit_[i], c, r, to_light)) luminance[i] = ambient_[i];
        }
      }
    }
  }
  // the balls, nearest first along each ray
  for (int y = region.y0; y < region.y1; ++y) {
    std::copy_n(depth_.begin() + row_begin(y), row_len, nearest_.begin() + row_begin(y));
  }
  for (size_t b = 0; b < scene_.balls.size(); ++b) {
    const Eigen::Vector3f c = snapshot.balls[b].position_m.cast<float>();
    const float r = static_cast<float>(scene_.balls[b].radius_m);
    const float albedo = static_cast<float>(light.exposure * scene_.balls[b].appearance.albedo);
    const float ambient = albedo * static_cast<float>(light.ambient);
    const float directional = albedo * static_cast<float>(light.directional_intensity);
    const Eigen::Vector3f oc = eye - c;
    const float oc2 = oc.squaredNorm() - r * r;
    const PixelRect part =
        within(SpherePixels(snapshot.balls[b].position_m, scene_.balls[b].radius_m));
    for (int y = part.y0; y < part.y1; ++y) {
      const size_t begin = static_cast<size_t>(y) * w + part.x0;
      for (size_t i = begin, end = begin + (part.x1 - part.x0); i < end; ++i) {
        const float half_b = oc.dot(ray_[i]);
        const float disc = half_b * half_b - oc2;
        if (disc < 0) continue;
        const float t = -half_b - std::sqrt(disc);
        if (t <= 0 || t >= nearest_[i]) continue;
        nearest_[i] = t;
        const Eigen::Vector3f normal = (eye + t * ray_[i] - c) / r;
        luminance[i] = ambient + directional * std::max(0.f, normal.dot(to_light));
      }
    }
  }
}

}  // namespace evtraj::emulator

#include "evtraj/emulator/renderer.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "evtraj/core/util/error.h"
#include "evtraj/emulator/analytic_renderer.h"
#include "evtraj/emulator/osmesa_renderer.h"
#include "footprint.h"

namespace evtraj::emulator {

void Renderer::CheckSizes(const scene::SceneSnapshot& snapshot, std::span<float> luminance) const {
  const size_t n = static_cast<size_t>(width()) * height();
  EVTRAJ_CHECK(luminance.size() == n, "renderer: output has ", luminance.size(),
               " values, expected ", n);
  EVTRAJ_CHECK(snapshot.balls.size() == scene().balls.size(),
               "renderer: snapshot at t=", snapshot.t_us, " us has ", snapshot.balls.size(),
               " balls, the scene has ", scene().balls.size());
}

void Renderer::Remember(const scene::SceneSnapshot& snapshot, std::span<float> luminance) {
  last_buffer_ = luminance.data();
  last_positions_.resize(snapshot.balls.size());
  for (size_t b = 0; b < snapshot.balls.size(); ++b) {
    last_positions_[b] = snapshot.balls[b].position_m;
  }
}

void Renderer::Render(const scene::SceneSnapshot& snapshot, std::span<float> luminance) {
  CheckSizes(snapshot, luminance);
  DrawRegion(snapshot, luminance, PixelRect{0, 0, width(), height()});
  Remember(snapshot, luminance);
}

PixelRect Renderer::Bound(const Eigen::Vector3d& c, double r, int what) {
  const auto& cam = scene().camera;
  const PixelRect whole{0, 0, cam.width_px, cam.height_px};
  const footprint::View view = footprint::View::Of(scene());
  footprint::ImageBox box;
  const bool bounded = what == 2    ? view.AddBall(c, r, &box)
                       : what == -1 ? view.AddSphere(c, r, &box)
                                    : view.AddShadow(c, r, what, &box);
  if (!bounded) return whole;
  if (!view.distorted) return box.Pixels(cam.width_px, cam.height_px);
  // a distorted camera: map the undistorted bound to pixels through the rays' tiles
  if (!tiles_) tiles_ = std::make_shared<const footprint::DistortedTiles>(cam);
  return tiles_->Pixels(box);
}

PixelRect Renderer::Footprint(const Eigen::Vector3d& c, double r) { return Bound(c, r, 2); }

PixelRect Renderer::SpherePixels(const Eigen::Vector3d& c, double r) { return Bound(c, r, -1); }

PixelRect Renderer::ShadowPixels(const Eigen::Vector3d& c, double r) {
  return Bound(c, r, 0).United(Bound(c, r, 1));
}

PixelRect Renderer::RenderChanged(const scene::SceneSnapshot& snapshot,
                                  std::span<float> luminance) {
  CheckSizes(snapshot, luminance);
  if (luminance.data() != last_buffer_ || last_positions_.size() != snapshot.balls.size()) {
    Render(snapshot, luminance);
    return {0, 0, width(), height()};
  }
  PixelRect region;
  const auto& balls = scene().balls;
  for (size_t b = 0; b < balls.size(); ++b) {
    const Eigen::Vector3d& now = snapshot.balls[b].position_m;
    if (now == last_positions_[b]) continue;  // a resting ball changes nothing
    region = region.United(Footprint(last_positions_[b], balls[b].radius_m));
    region = region.United(Footprint(now, balls[b].radius_m));
  }
  if (!region.empty()) DrawRegion(snapshot, luminance, region);
  Remember(snapshot, luminance);
  return region;
}

PixelRect BallFootprint(const scene::SceneModel& scene, const Eigen::Vector3d& c, double r) {
  const auto& cam = scene.camera;
  const PixelRect whole{0, 0, cam.width_px, cam.height_px};
  const footprint::View view = footprint::View::Of(scene);
  // the sphere's image and its shadows' images where their receivers can show them, each
  // bounded exactly (footprint.h), then their bounding rectangle
  footprint::ImageBox box;
  if (view.distorted || !view.AddBall(c, r, &box)) return whole;
  return box.Pixels(cam.width_px, cam.height_px);
}

std::string RendererName(RendererKind kind) {
  return kind == RendererKind::kOsmesa ? "osmesa" : "analytic";
}

RendererKind ParseRendererName(const std::string& name) {
  if (name == "osmesa") return RendererKind::kOsmesa;
  if (name == "analytic") return RendererKind::kAnalytic;
  Fail("unknown renderer '", name, "': expected 'osmesa' or 'analytic'");
}

std::unique_ptr<Renderer> MakeRenderer(RendererKind kind, const scene::SceneModel& scene) {
  if (kind == RendererKind::kOsmesa) return std::make_unique<OsmesaRenderer>(scene);
  return std::make_unique<AnalyticRenderer>(scene);
}

}  // namespace evtraj::emulator

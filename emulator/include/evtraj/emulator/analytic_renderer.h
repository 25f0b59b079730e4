// The GL-free renderer: one ray per pixel against the floor, the table box and the balls.
// The test oracle of the OSMesa renderer and a fast renderer for tests. Handles lens
// distortion exactly (rays of the distorted pixel grid).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "evtraj/emulator/renderer.h"

namespace evtraj::emulator {

// Thread-safety: as every Renderer, one instance per thread.
class AnalyticRenderer : public Renderer {
 public:
  explicit AnalyticRenderer(const scene::SceneModel& scene);

  int width() const override { return scene_.camera.width_px; }
  int height() const override { return scene_.camera.height_px; }
  const scene::SceneModel& scene() const override { return scene_; }

 protected:
  void DrawRegion(const scene::SceneSnapshot& snapshot, std::span<float> luminance,
                  const PixelRect& region) override;

 private:
  enum class Surface : uint8_t { kNone, kFloor, kTableTop, kTableSide };
  scene::SceneModel scene_;
  Eigen::Vector3d eye_;
  Eigen::Vector3d to_light_;
  // per pixel: unit ray direction (world), and the static hit without balls
  std::vector<Eigen::Vector3f> ray_;
  std::vector<Surface> surface_;
  std::vector<Eigen::Vector3f> hit_;
  std::vector<float> depth_;
  std::vector<float> lit_;
  std::vector<float> ambient_;
  // scratch: nearest hit per pixel while drawing the balls
  std::vector<float> nearest_;
};

}  // namespace evtraj::emulator

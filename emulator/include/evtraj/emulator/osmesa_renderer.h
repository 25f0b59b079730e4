// The OSMesa off-screen renderer (legacy fixed-function GL, no display, no GPU): the
// realistic-path renderer of `evtraj emulate`. Same world and rules as the analytic renderer
// (renderer.h); shadows are planar projections of the balls, masked with the stencil buffer.
// Lens distortion is not modelled (MakeRenderer refuses a distorted camera for it).
#pragma once

#include <memory>

#include "evtraj/emulator/renderer.h"

namespace evtraj::emulator {

class OsmesaRenderer : public Renderer {
 public:
  // Creates the GL context (throws evtraj::Error if OSMesa cannot).
  explicit OsmesaRenderer(const scene::SceneModel& scene);
  ~OsmesaRenderer() override;

  void Render(const scene::SceneSnapshot& snapshot, std::span<float> luminance) override;
  int width() const override;
  int height() const override;

  // The GL projection matrix (column-major) for the camera's intrinsics: maps the camera's
  // pixel centre (u, v) to GL window coordinates (u + 0.5, height - v - 0.5).
  static std::array<double, 16> ProjectionMatrix(const scene::CameraModel& camera, double near_m,
                                                 double far_m);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace evtraj::emulator
